"""Execution: load and connect the instances, initialise, and step on an integer-tick clock.

Time is t_n = t0 + n·h with an integer n, so a long run never drifts and the
end point is exact. Initialisation propagates start values through the
connections (a fixed-point iteration in initialisation mode) before the first
step. If an instance fails a step, the run stops cleanly: observers keep what
was recorded and :class:`SimulationFailed` says which instance failed, when and
with which status.
"""

from __future__ import annotations

import contextlib
import fnmatch
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .algorithms import BoundInput, InputPlan, make_algorithm
from .errors import ConfigError, FmiCallError, FmuLoadError
from .observers import Observer, PeakObserver
from .slave import FmuModel, SlaveAdapter
from .system import MAX_DER_ORDER, System, der_name

#: Fixed-point passes to propagate start values through the connections.
INIT_PASSES = 8


class SimulationFailed(RuntimeError):
    """A slave failed during the run; ``result`` holds what was done until then."""

    def __init__(self, error: FmiCallError, result: RunResult) -> None:
        self.error = error
        self.result = result
        super().__init__(str(error))


@dataclass
class RunResult:
    """What a run did: steps completed, timing and, on failure, the error."""

    steps_done: int
    steps: int
    step: float
    algorithm: str
    setup_time_s: float
    wall_time_s: float
    end_time: float
    status: str = "ok"
    error: dict | None = None
    peaks: dict[str, float] = field(default_factory=dict)


class Simulation:
    """A loaded, connected co-simulation of a :class:`System`."""

    def __init__(self, system: System, models: dict | None = None) -> None:
        t0 = time.perf_counter()
        self.system = system
        self._own_models = models is None
        self.models: dict = {} if models is None else models
        self.slaves: dict[str, SlaveAdapter] = {}
        try:
            for name, inst in system.instances.items():
                key = str(inst.fmu)
                if key not in self.models:
                    self.models[key] = FmuModel(inst.fmu)
                self.slaves[name] = SlaveAdapter(self.models[key], name)
            self._resolve()
            for slave in self.slaves.values():
                slave.instantiate()
        except BaseException:
            self.close()
            raise
        self.setup_time_s = time.perf_counter() - t0

    # -- wiring --------------------------------------------------------------------------
    def _variable(self, inst: str, var: str, causality: str, key: str):
        model = self.slaves[inst].model
        try:
            v = model.variable(var)
        except FmuLoadError as e:
            raise ConfigError(key, str(e)) from None
        if v.causality != causality:
            raise ConfigError(key, f"{inst}.{var} is a {v.causality}, expected an {causality}")
        if v.type != "Real":
            raise ConfigError(key, f"{inst}.{var} is {v.type}; only Real signals can be connected")
        return v

    def _resolve(self) -> None:
        """Outputs → signal indices, connected inputs → bound inputs, parameters and start values."""
        sys_ = self.system
        self.outputs: dict[str, list[str]] = {n: s.model.names("output") for n, s in self.slaves.items()}
        self.index: dict[str, int] = {}
        offsets: dict[str, int] = {}
        k = 0
        for name, outs in self.outputs.items():
            offsets[name] = k
            for var in outs:
                self.index[f"{name}.{var}"] = k
                k += 1
        n_outputs = k
        # connections, with derivative chains
        bound: dict[str, dict[str, BoundInput]] = {n: {} for n in self.slaves}
        for c_idx, c in enumerate(sys_.connections):
            key = f"connections[{c_idx}]"
            (si, sv), (di, dv) = c.src, c.dst
            self._variable(si, sv, "output", f"{key}.from")
            self._variable(di, dv, "input", f"{key}.to")
            orders = [0]
            if c.chain:
                for order in range(1, MAX_DER_ORDER + 1):
                    src_model, dst_model = self.slaves[si].model, self.slaves[di].model
                    if der_name(sv, order) in src_model.variables and der_name(dv, order) in dst_model.variables:
                        orders.append(order)
                    else:
                        break
            chain = tuple(self.index[f"{si}.{der_name(sv, o)}"] for o in orders)
            for order in orders:
                dname = der_name(dv, order)
                if dname in bound[di]:
                    raise ConfigError(f"{key}.to", f"input {di}.{dname} is connected twice")
                bound[di][dname] = BoundInput(chain[order], order, orders[-1], chain, si)
        # manipulated inputs: constants at the end of the signal vector
        self._manipulated: list[tuple[int, object]] = []
        for m_idx, m in enumerate(sys_.manipulators):
            hits = 0
            for name, slave in self.slaves.items():
                for var in slave.model.names("input"):
                    if fnmatch.fnmatchcase(f"{name}.{var}", m.target):
                        if var in bound[name] and bound[name][var].source is not None:
                            raise ConfigError(f"manipulators[{m_idx}].target",
                                              f"{name}.{var} is connected; manipulate unconnected inputs only")
                        if var not in bound[name]:
                            bound[name][var] = BoundInput(k, source=None)
                            self.index[f"{name}.{var}"] = k
                            k += 1
                        self._manipulated.append((bound[name][var].src, m))
                        hits += 1
            if not hits:
                raise ConfigError(f"manipulators[{m_idx}].target", f"no input matches {m.target!r}")
        self.signals = np.zeros(k)
        self.prev = np.zeros(k)
        self._n_outputs = n_outputs
        self.plans: dict[str, InputPlan] = {}
        for name, slave in self.slaves.items():
            inputs = list(bound[name])
            outs = self.outputs[name]
            out_view = self.signals[offsets[name]:offsets[name] + len(outs)]
            buf = slave.bind(inputs, outs, out_view)
            self.plans[name] = InputPlan(slave, list(bound[name].values()), buf)
        self._bound = bound
        # parameter values and input start values
        self._start_values: dict[str, dict] = {}
        for name, inst in sys_.instances.items():
            model = self.slaves[name].model
            values: dict = {}
            for pname, value in sys_.shared_parameters.items():
                v = model.variables.get(pname)
                if v is not None and v.causality == "parameter":
                    values[pname] = value
            for pname, value in inst.parameters.items():
                key = f"instances.{name}.parameters.{pname}"
                try:
                    v = model.variable(pname)
                except FmuLoadError as e:
                    raise ConfigError(key, str(e)) from None
                if v.causality != "parameter":
                    raise ConfigError(key, f"{pname} is a {v.causality}, not a parameter")
                values[pname] = value
            for iname, value in sys_.shared_inputs.items():
                v = model.variables.get(iname)
                if v is not None and v.causality == "input" and iname not in bound[name]:
                    values[iname] = value
            for iname, value in inst.inputs.items():
                key = f"instances.{name}.inputs.{iname}"
                self._variable(name, iname, "input", key)
                if iname in bound[name] and bound[name][iname].source is not None:
                    raise ConfigError(key, f"{name}.{iname} is connected; its start value comes from the source")
                values[iname] = value
            self._start_values[name] = values
        for pname in sys_.shared_parameters:
            if not any(pname in vals for vals in self._start_values.values()):
                raise ConfigError(f"parameters.{pname}", "no instance has a parameter of that name")
        self._initial_signals()

    def _initial_signals(self) -> None:
        """Outputs zero, manipulated constants at their instance's start value (before every run)."""
        self.signals[:] = 0.0
        self.prev[:] = 0.0
        for name, slave in self.slaves.items():
            for var, b in self._bound[name].items():
                if b.source is None:
                    start = self._start_values[name].get(var, slave.model.variables[var].start)
                    self.signals[b.src] = float(start or 0.0)

    # -- initialisation ---------------------------------------------------------------------
    def initialize(self) -> None:
        """Set parameters and start values, propagate through the connections, exit init mode."""
        sys_ = self.system
        for name, slave in self.slaves.items():
            slave.setup(sys_.start, sys_.stop)
            try:
                slave.set_values(self._start_values[name])
            except FmiCallError as e:
                raise ConfigError(f"instances.{name}", f"rejected a parameter value: {e.detail}") from None
        for slave in self.slaves.values():
            slave.enter_initialization()
        plans = [self.plans[n] for n in sys_.execution_order()]
        for _ in range(INIT_PASSES):
            before = self.signals.copy()
            for p in plans:
                if p.inputs:
                    np.take(self.signals, p.src, out=p.buf)
                    p.slave.set_inputs()
                try:
                    p.slave.get_outputs()
                except FmiCallError as e:
                    raise ConfigError(f"instances.{p.slave.name}", f"initialisation failed: {e.detail}") from None
            if np.array_equal(before, self.signals):
                break
        for p in plans:
            try:
                p.slave.exit_initialization()
            except FmiCallError as e:
                raise ConfigError(f"instances.{p.slave.name}", f"initialisation failed: {e.detail}") from None
            p.slave.get_outputs()

    def start_value(self, instance: str, name: str) -> float | int | bool | str | None:
        """The value a parameter or input of ``instance`` starts with (set by the system or the FMU default)."""
        values = self._start_values[instance]
        if name in values:
            return values[name]
        start = self.slaves[instance].model.variable(name).start
        try:
            return float(start) if start is not None else None
        except ValueError:
            return start

    # -- running -------------------------------------------------------------------------------
    def recorded_names(self) -> list[str]:
        """'<instance>.<output>' names that match the system's record patterns."""
        return [n for n in self.index if self.index[n] < self._n_outputs and self.system.recorded(n)]

    def run(self, observers: Iterable[Observer] = (), progress: Callable[[int, int], None] | None = None,
            progress_every: int = 0) -> RunResult:
        """Initialise and run to the stop time. Raises :class:`SimulationFailed` if a slave fails."""
        sys_ = self.system
        observers = list(observers)
        names = self.recorded_names()
        indices = np.array([self.index[n] for n in names], dtype=np.intp)
        for obs in observers:
            if isinstance(obs, PeakObserver):
                obs.bind(self.index)
            obs.start(names, indices, sys_.decimation)
        algorithm = make_algorithm(sys_.algorithm)
        algorithm.prepare([self.plans[n] for n in sys_.execution_order()], self.signals, self.prev)
        self.initialize()
        t0, h, steps = sys_.start, sys_.step, sys_.steps
        for obs in observers:
            obs.observe(0, t0, self.signals)
        manipulated = self._manipulated
        every = progress_every or max(1, steps // 100)
        wall0 = time.perf_counter()
        n = 0
        try:
            for n in range(steps):
                t = t0 + n * h
                for idx, m in manipulated:
                    value = m.value(t)
                    if value is not None:
                        self.signals[idx] = value
                algorithm.step(t, h)
                for obs in observers:
                    obs.observe(n + 1, t0 + (n + 1) * h, self.signals)
                if progress is not None and (n + 1) % every == 0:
                    progress(n + 1, steps)
        except FmiCallError as e:
            wall = time.perf_counter() - wall0
            self._finish(observers, n, t0 + n * h, ok=False)
            result = RunResult(n, steps, h, sys_.algorithm, self.setup_time_s, wall, t0 + n * h, "failed",
                               {"instance": e.instance, "function": e.function, "status": e.status_name,
                                "time_s": e.time, "message": str(e)}, self._peaks(observers))
            raise SimulationFailed(e, result) from None
        except BaseException:
            self._finish(observers, n, t0 + n * h, ok=False)
            raise
        wall = time.perf_counter() - wall0
        self._finish(observers, steps, t0 + steps * h, ok=True)
        return RunResult(steps, steps, h, sys_.algorithm, self.setup_time_s, wall, t0 + steps * h,
                         peaks=self._peaks(observers))

    def _finish(self, observers: list[Observer], n: int, t: float, ok: bool) -> None:
        for obs in observers:
            end = getattr(obs, "end_point", None)
            if end is not None:
                end(n, t, self.signals)
            obs.finish(ok)
        for slave in self.slaves.values():
            with contextlib.suppress(FmiCallError):
                slave.terminate()

    @staticmethod
    def _peaks(observers: list[Observer]) -> dict[str, float]:
        peaks: dict[str, float] = {}
        for obs in observers:
            if isinstance(obs, PeakObserver):
                peaks.update(obs.peak)
        return peaks

    def reset(self) -> None:
        """fmi2Reset every instance and restore the initial signals, so the next :meth:`run`
        repeats a fresh simulation bit for bit (parameters are set again by :meth:`initialize`)."""
        for slave in self.slaves.values():
            slave.reset()
        self._initial_signals()

    def reconfigure(self, system: System) -> None:
        """Reset and rewire the loaded instances for ``system``, which must have the same instances
        (names and FMU files); parameters, connections, manipulators and timing may differ."""
        same = [(n, Path(i.fmu).resolve()) for n, i in system.instances.items()] == \
               [(n, Path(i.fmu).resolve()) for n, i in self.system.instances.items()]
        if not same:
            raise ValueError("reconfigure needs a system with the same instances and FMU files")
        for slave in self.slaves.values():
            slave.reset()
        self.system = system
        self._resolve()  # a ConfigError leaves the simulation unusable: close it

    def close(self) -> None:
        """Free the instances and remove extracted FMUs (idempotent)."""
        for slave in self.slaves.values():
            slave.free()
        self.slaves = {}
        if self._own_models:
            for model in self.models.values():
                model.close()
            self.models = {}

    def __enter__(self) -> Simulation:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
