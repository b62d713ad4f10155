"""Co-simulation algorithms: Jacobi and Gauss–Seidel over a shared signal vector.

``signals`` holds every bound output of every instance (and, at its end, the
values that manipulators command). Each instance has an input plan: the signal
index of each of its bound inputs. At the start of a macro step ``prev`` is a
copy of ``signals`` (the values at t_n).

* Jacobi: every instance gets the values at t_n; all step; then all outputs
  are read.
* Gauss–Seidel: instances step in order and read their outputs at once. An
  input whose source has already stepped is interpolated: for a derivative
  chain (x, der(x), der(x,2)) the lower members keep their values at t_n and
  the highest member is chosen so that the input polynomial over the step
  reaches the source's new value x(t_n+1) at the step end. For a plain value
  (no chain) that is the new value itself, as in textbook Gauss–Seidel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .slave import SlaveAdapter


@dataclass
class BoundInput:
    """One bound input: its source signal index and its place in a derivative chain."""

    src: int  # signal index of the source (value of the same derivative order)
    order: int = 0  # derivative order of this input in its chain
    top: int = 0  # highest derivative order connected in the chain
    chain: tuple[int, ...] = ()  # signal indices of the source's chain members 0..top
    source: str | None = None  # source instance (None for manipulated constants)


@dataclass
class InputPlan:
    """The bound inputs of one instance and its buffers."""

    slave: SlaveAdapter
    inputs: list[BoundInput]
    buf: np.ndarray
    src: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.src = np.array([b.src for b in self.inputs], dtype=np.intp)


class Jacobi:
    """All instances step from the values at t_n."""

    name = "jacobi"

    def prepare(self, plans: list[InputPlan], signals: np.ndarray, prev: np.ndarray) -> None:
        """Bind the plans (in stepping order) and the signal vectors."""
        self.plans, self.signals, self.prev = plans, signals, prev

    def step(self, t: float, h: float) -> None:
        """One macro step from t by h (s)."""
        prev = self.prev
        np.copyto(prev, self.signals)
        for p in self.plans:
            if p.inputs:
                np.take(prev, p.src, out=p.buf)
                p.slave.set_inputs()
            p.slave.do_step(t, h)
        for p in self.plans:
            p.slave.get_outputs()


@dataclass
class _Interpolation:
    """Inputs of one plan whose chain top is interpolated (vectorised per order)."""

    dst: np.ndarray  # positions in the plan's buffer
    pos: np.ndarray  # source value signal
    vel: np.ndarray  # source first-derivative signal (order 2 only)


class GaussSeidel:
    """Instances step in order; inputs from instances that already stepped are interpolated."""

    name = "gauss-seidel"

    def prepare(self, plans: list[InputPlan], signals: np.ndarray, prev: np.ndarray) -> None:
        """Bind the plans (in stepping order) and precompute the interpolated inputs."""
        self.plans, self.signals, self.prev = plans, signals, prev
        self._interp: list[dict[int, _Interpolation]] = []
        stepped: set[str] = set()
        for p in plans:
            groups: dict[int, list[tuple[int, int, int]]] = {}
            for j, b in enumerate(p.inputs):
                if b.source in stepped and b.order == b.top:
                    vel = b.chain[1] if b.top >= 2 else -1
                    groups.setdefault(b.top, []).append((j, b.chain[0], vel))
            self._interp.append({
                k: _Interpolation(*(np.array(col, dtype=np.intp) for col in zip(*rows)))
                for k, rows in groups.items()
            })
            stepped.add(p.slave.name)

    def step(self, t: float, h: float) -> None:
        """One macro step from t by h (s)."""
        cur, prev = self.signals, self.prev
        np.copyto(prev, cur)
        for p, interp in zip(self.plans, self._interp):
            if p.inputs:
                buf = p.buf
                np.take(prev, p.src, out=buf)
                for k, g in interp.items():
                    if k == 0:
                        buf[g.dst] = cur[g.pos]
                    elif k == 1:
                        buf[g.dst] = (cur[g.pos] - prev[g.pos]) / h
                    else:
                        buf[g.dst] = (cur[g.pos] - prev[g.pos] - h * prev[g.vel]) * (2.0 / (h * h))
                p.slave.set_inputs()
            p.slave.do_step(t, h)
            p.slave.get_outputs()


def make_algorithm(name: str) -> Jacobi | GaussSeidel:
    """The algorithm called ``name`` ('jacobi' or 'gauss-seidel')."""
    return {"jacobi": Jacobi, "gauss-seidel": GaussSeidel}[name]()
