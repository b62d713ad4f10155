"""The master's roles as typed protocols, as libcosim names them: slave, algorithm, observer, manipulator.

The execution (:class:`~orchestrator.execution.Simulation`) talks to each role only
through these protocols; they are ``runtime_checkable``, so ``isinstance(obj, Slave)``
tells whether an object has the members (not their signatures).

* :class:`Slave`: one instance stepped by the master (the FMI 2.0 and 3.0 adapters of
  :mod:`orchestrator.slave` and :mod:`orchestrator.slave3`, or a test's mock slave);
  :class:`StatefulSlave` also saves and restores its state (retries, the implicit
  coupling and step control need it; a slave without it makes them fall back).
* :class:`Algorithm`: the coupling step over the signal vector (:mod:`orchestrator.algorithms`,
  :mod:`orchestrator.implicit`), made by name by :mod:`orchestrator.registry`.
* :class:`Observer`: sees the signals after initialisation and every macro step, or a block
  of steps at once from the compiled loop.
* :class:`Manipulator`: writes unconnected inputs before every macro step.

Optional members, looked up with ``getattr`` where they exist: a slave's ``used_outputs``,
``termination_requests``, ``use_input_buffer``, ``keep_state``, ``kernel_ports`` (the compiled
loop) and ``can_save_state``/``can_vary_step`` (a test double's capability flags,
:mod:`orchestrator.capabilities`); an algorithm's ``stats`` (its counts in summary.json);
a manipulator's ``quiet_until``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

if TYPE_CHECKING:
    from .algorithms import InputPlan
    from .vartypes import StringCodes
    from .wiring import SignalLayout


class ModelLike(Protocol):
    """What the master needs of an FMU's description: its variables by name."""

    variables: Mapping[str, Any]

    def variable(self, name: str) -> Any: ...


@runtime_checkable
class Slave(Protocol):
    """One instance stepped by the master, in the FMI life cycle:
    instantiate → setup → set_values → enter/exit_initialization → (set_inputs, do_step,
    get_outputs)* → terminate → free; ``reset`` returns it to after instantiate."""

    name: str
    model: ModelLike

    def instantiate(self) -> None:
        """Create the instance (fmi2Instantiate); raises :class:`~orchestrator.errors.FmiCallError`."""

    def setup(self, start_time: float, stop_time: float | None = None) -> None:
        """The experiment's start and stop time (s)."""

    def set_values(self, values: dict[str, float | int | bool | str]) -> None:
        """Set parameters and start values by name (typed Python values)."""

    def enter_initialization(self) -> None:
        """Enter initialisation mode."""

    def exit_initialization(self) -> None:
        """Exit initialisation mode."""

    def bind(self, inputs: Sequence[str], outputs: Sequence[str], out_buffer: np.ndarray,
             codes: StringCodes | None = None) -> np.ndarray:
        """Bind the ports: ``get_outputs`` writes ``outputs`` into ``out_buffer`` (the instance's
        slice of the signal vector); returns the input buffer ``set_inputs`` reads, in ``inputs`` order."""

    def set_inputs(self) -> None:
        """Set the inputs from the input buffer."""

    def do_step(self, t: float, h: float) -> None:
        """One communication step from t by h (s)."""

    def get_outputs(self) -> None:
        """Write the outputs into the bound output buffer."""

    def reset(self) -> None:
        """Back to the instantiated state (fmi2Reset)."""

    def terminate(self) -> None:
        """End the simulation of the instance (fmi2Terminate)."""

    def free(self) -> None:
        """Release the instance (idempotent)."""


@runtime_checkable
class StatefulSlave(Slave, Protocol):
    """A :class:`Slave` that saves and restores its state (fmi2GetFMUstate/SetFMUstate)."""

    def save_state(self) -> Any:
        """A new saved state of the instance."""

    def restore_state(self, state: Any) -> None:
        """Back to ``state``."""

    def free_state(self, state: Any) -> None:
        """Release ``state``."""


@runtime_checkable
class Algorithm(Protocol):
    """A coupling step: ``prepare`` once per run, then ``step`` for every macro step.

    ``signals`` and ``prev`` are the two halves of one array: the signals at the current point and
    the copy the step makes of them at t_n. ``name`` is what summary.json reports."""

    name: str

    def prepare(self, plans: list[InputPlan], signals: np.ndarray, prev: np.ndarray, h: float) -> None:
        """Bind the input plans (in stepping order) and the signal vectors for steps of h (s)."""

    def step(self, t: float, h: float) -> None:
        """One macro step from t by h (s): copy ``signals`` to ``prev``, set inputs, step, read outputs."""


class EndPoint(NamedTuple):
    """The last consistent macro step of a run, as an observer's ``finish`` gets it."""

    n: int
    t: float  # s
    signals: np.ndarray


@runtime_checkable
class Observer(Protocol):
    """Sees the signals: ``start(layout)`` once, ``observe`` after initialisation and every macro
    step, ``finish`` at the end; and the block interface of the compiled loop (:mod:`orchestrator.kernel`):
    if every observer of a run has ``takes_blocks`` true, the loop calls only :meth:`observe_block`,
    which must give the same result as ``observe`` step by step.

    Subclass it for the defaults: no-ops, ``takes_blocks`` False and ``observe_block`` step by step."""

    #: True if :meth:`observe_block` is its own (vectorised, same result as step by step)
    takes_blocks: bool = False

    def start(self, layout: SignalLayout) -> None:
        """Called once before the run with the :class:`~orchestrator.wiring.SignalLayout`."""

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        """Called after step n (n = 0: after initialisation) at time t (s); read ``signals``, never write."""

    def observe_block(self, n_first: int, times: np.ndarray, rows: np.ndarray) -> None:
        """The signals ``rows[j]`` after step n_first + j at ``times[j]`` (s), j = 0, 1, ..."""
        for j, row in enumerate(rows):
            self.observe(n_first + j, float(times[j]), row)

    def finish(self, ok: bool, end: EndPoint | None = None) -> None:
        """Called once at the end; ``ok`` is False if the run failed; ``end`` is the last
        consistent point (None if unknown)."""


@runtime_checkable
class Manipulator(Protocol):
    """Changes unconnected inputs during a run: a ``target`` glob ("<instance>.<input>"),
    ``start(layout, indices)``, ``before_step(n, t, signals)``."""

    target: str

    def start(self, layout: SignalLayout, indices: list[int]) -> None:
        """Called once before initialisation with the layout and the signal indices of the targets."""

    def before_step(self, n: int, t: float, signals: np.ndarray) -> None:
        """Called before macro step n from t (s); writes into ``signals`` at its indices (typed
        values encoded as the layout says: :func:`orchestrator.vartypes.encode`).

        A manipulator may also have ``quiet_until(n, t_of) -> int | None``: the first tick after n
        at which it may write other values (None: never). Without it, the compiled loop
        (:mod:`orchestrator.kernel`) calls ``before_step`` before every macro step, as the Python loop does.
        And it may have ``block_values(n, end, t_of) -> ndarray | None``: the values ``before_step``
        would write at each tick n .. end - 1 (rows, one column per index), which depend on the tick
        alone; the compiled loop then writes them itself, without ending its block at each tick.
        """
