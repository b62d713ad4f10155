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
import os
import time
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from difflib import get_close_matches
from pathlib import Path
from typing import Any

import numpy as np

from . import single_threaded_blas
from .algorithms import InputPlan
from .errors import (
    ConfigError,
    FmiCallError,
    FmuLoadError,
    FmuRefusal,
    NonFiniteOutput,
    SimulationFailed,
    SimulationInterrupted,
    VariableError,
)
from .feedthrough import propagating
from .interfaces import Algorithm, EndPoint, Manipulator, Observer, Slave
from .interrupts import InterruptLatch, LatchedInterrupt
from .manipulators import ScheduledChange
from .me_adapter import model_exchange_adapter
from .me_group import ModelExchangeGroup, grouped_plans
from .notes import collecting, note
from .registry import make_algorithm
from .retry import RetryingStep, retrying_or_fallback
from .slave import FmuModel, SlaveAdapter
from .slave3 import Slave3Adapter
from .step_control import StepController, controller_or_fallback
from .system import System
from .termination import SimulationTerminated, TerminationRequest, end_time
from .vartypes import KINDS, encode
from .wiring import layout_signals, start_values

#: Fixed-point passes to propagate start values through the connections.
INIT_PASSES = 8


def _parsed(var_type: str, start: object) -> float | int | bool | str:
    """A start value from a model description (text) or a system (typed) as its Python value."""
    k = KINDS.get(var_type, "float")
    if not isinstance(start, str) or k == "string":
        return "" if start is None and k == "string" else (start if start is not None else 0)
    if k == "float":
        return float(start)
    if k == "boolean":
        return start.strip() in ("true", "1")
    return int(start)


def start_value(model: Any, values: Mapping[str, Any], name: str) -> float | int | bool | str | None:
    """The value variable ``name`` of ``model`` starts with: its value in ``values`` (what the system
    sets, :func:`~orchestrator.wiring.start_values`), else the model description's start (None if none)."""
    if name in values:
        return values[name]
    var = model.variable(name)
    if var.start is None:
        return None
    try:
        return _parsed(var.type, var.start)
    except ValueError:
        return var.start


def instantiate_reason(log: list[str]) -> str:
    """What an FMU logged when it refused to be instantiated, in one line (fmpy's own generic
    'Failed to instantiate model' last)."""
    generic = "Failed to instantiate model"
    reasons = [" ".join(m.split()) for m in log if m.strip() and not m.startswith(generic)]
    return reasons[-1] if reasons else "it returned NULL and logged no reason"


def _check_once_per_process(model: FmuModel, name: str, others: list[str]) -> None:
    """Raise :class:`ConfigError` if ``model`` declares canBeInstantiatedOnlyOncePerProcess and the
    instances ``others`` of this process use it already."""
    cs = model.description.coSimulation
    if others and getattr(cs, "canBeInstantiatedOnlyOncePerProcess", False):
        raise ConfigError(f"instances.{name}.fmu", f"{model.path.name} can be instantiated only once per process "
                                                   f"(canBeInstantiatedOnlyOncePerProcess) and instance "
                                                   f"{others[0]} uses it already")


class _EndRequested(Exception):
    """Raised by the step-controlled loop after the step in which an instance asked to terminate."""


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
    peaks: dict[str, float] = field(default_factory=dict)  # filled by the caller from its PeakObserver
    retried_steps: int = 0  # (sub)steps retried after an fmi2Discard, see orchestrator.retry
    coupling: dict | None = None  # the implicit coupling's counts (orchestrator.implicit), else None
    step_control: dict | None = None  # the steps taken under a tolerance (orchestrator.step_control)
    simulated_time_s: float | None = None  # end_time - start (set by every run)
    #: what the master did differently from what the system asked, and why (fallbacks, outputs left out)
    master_notes: list[str] = field(default_factory=list)


class Simulation:
    """A loaded, connected co-simulation of a :class:`System`.

    ``manipulators`` are added to the system's scheduled changes (any
    :class:`~orchestrator.interfaces.Manipulator`). ``slaves`` supplies instances by
    name instead of loading their FMUs: any :class:`~orchestrator.interfaces.Slave`
    (a :class:`~orchestrator.interfaces.StatefulSlave` for retries, step control and
    the implicit coupling), such as the tests' mock slaves. Creating it limits BLAS
    to one thread (:func:`orchestrator.single_threaded_blas`).
    """

    def __init__(self, system: System, models: dict | None = None, manipulators: Iterable[Manipulator] = (),
                 slaves: Mapping[str, Slave] | None = None) -> None:
        single_threaded_blas()
        t0 = time.perf_counter()
        self.system = system
        self._extra_manipulators = list(manipulators)
        self._own_models = models is None
        self.models: dict = {} if models is None else models
        self.slaves: dict[str, Slave] = dict(slaves or {})
        # the state of the last run (or none yet)
        self._resolve_notes: list[str] = []
        self._run_notes: list[str] = []
        self.algorithm: Algorithm | None = None
        self._retrying: RetryingStep | None = None
        self._controller: StepController | None = None  # set by run() when simulation.tolerance is given
        self._terminations: list[TerminationRequest] = []
        self._done = 0
        self.model_exchange_group: ModelExchangeGroup | None = None
        self._kept_loop = None  # the compiled loop of the last run, reused while it fits (kernel.compiled_loop)
        try:
            exchange = set(system.model_exchange_members())
            for name, inst in system.instances.items():
                if name in self.slaves:
                    continue  # given (e.g. a mock slave): any Slave
                key = str(inst.fmu)
                if key not in self.models:
                    try:
                        self.models[key] = FmuModel(inst.fmu)
                    except FmuLoadError as e:
                        raise ConfigError(f"instances.{name}.fmu", str(e)) from None
                model = self.models[key]
                _check_once_per_process(model, name, [n for n, i in system.instances.items()
                                                      if n in self.slaves and str(i.fmu) == key])
                adapter = Slave3Adapter if model.fmi_version.startswith("3") else SlaveAdapter
                if name in exchange:
                    adapter = model_exchange_adapter(model, name)
                cwd = os.getcwd()
                try:
                    self.slaves[name] = adapter(model, name)
                except Exception as e:  # fmpy: a missing or unloadable binary, as a bare Exception
                    os.chdir(cwd)  # fmpy changes into the binary's folder and does not come back on failure
                    raise ConfigError(f"instances.{name}.fmu", f"{inst.fmu}: cannot load the FMU's binary "
                                      f"({' '.join(str(e).split())})") from None
            self._resolve()
            for name, slave in self.slaves.items():
                try:
                    slave.instantiate()
                except FmiCallError as e:
                    raise ConfigError(f"instances.{name}.fmu", f"{system.instances[name].fmu}: "
                                      f"{e.function} failed: {instantiate_reason(e.log)}") from None
        except BaseException:
            self.close()
            raise
        self.setup_time_s = time.perf_counter() - t0

    # -- wiring --------------------------------------------------------------------------
    def _notes(self) -> list[str]:
        return [*self._resolve_notes, *self._run_notes]

    def _resolve(self) -> None:
        """Lay out the signals (:func:`~orchestrator.wiring.layout_signals`), bind every slave's
        ports to its slices of the signal vector, and work out parameters and start values. The
        layout and the bindings of the last call are kept when the system's wiring is the same
        (:meth:`_wiring`: a sweep point that changes parameters only)."""
        self._resolve_notes: list[str] = []
        with collecting(self._resolve_notes):
            self._resolve_layout()

    def _wiring(self) -> tuple:
        """What the layout and the bindings depend on besides the loaded instances: the connections,
        the manipulators' targets, the record patterns and the decimation."""
        sys_ = self.system
        return (tuple((c.src, c.dst, c.chain) for c in sys_.connections), tuple(m.target for m in self.manipulators),
                tuple(sys_.record), sys_.decimation)

    def _resolve_layout(self) -> None:
        sys_ = self.system
        models = {n: s.model for n, s in self.slaves.items()}
        self.manipulators: list[Manipulator] = [ScheduledChange(m, f"manipulators[{k}]")
                                                for k, m in enumerate(sys_.manipulators)]
        self.manipulators += self._extra_manipulators
        wiring = self._wiring()
        kept = getattr(self, "_wired", None)
        if kept is not None and kept[0] == wiring:
            self._resolve_notes += kept[1]  # the layout's notes, as a new layout gives them
        else:
            self._wired = None
            with collecting([]) as notes:
                self._lay_out(models)
            self._resolve_notes += notes
            self._wired = (wiring, notes)
        layout = self.layout
        connected = {(n, var) for n, b in layout.inputs.items() for var, bi in b.items() if bi.source is not None}
        self._start_values = start_values(sys_, models, connected)
        members = sys_.model_exchange_members()
        self.model_exchange_group = None if not members else ModelExchangeGroup(
            [self.slaves[n] for n in members], [self.plans[n] for n in members], layout, self.signals,
            sys_.model_exchange_method, sys_.model_exchange_rtol)
        self._estimate = None if sys_.tolerance is None else self._estimated_signals()  # validated before a run
        self._controller = None
        self._initial_signals()

    def _lay_out(self, models: dict) -> None:
        """The signal layout, the signal vectors and every slave's bindings to them."""
        sys_ = self.system
        self.layout = layout = layout_signals(sys_, models, [m.target for m in self.manipulators])
        k = len(layout.names)
        self._stacked = np.zeros(2 * k)  # [signals at the current point, signals at t_n]
        self.signals = self._stacked[:k]
        self.prev = self._stacked[k:]
        self._n_outputs = layout.n_outputs
        self.plans: dict[str, InputPlan] = {}
        for name, slave in self.slaves.items():
            outs = layout.outputs[name]
            out_view = self.signals[layout.offsets[name]:layout.offsets[name] + len(outs)]
            try:
                buf = slave.bind(list(layout.inputs[name]), outs, out_view, layout.codes)
            except VariableError as e:
                raise ConfigError(f"instances.{name}", str(e)) from None
            self.plans[name] = InputPlan(slave, list(layout.inputs[name].values()), buf,
                                         slice(layout.offsets[name], layout.offsets[name] + len(outs)))
        self._mark_used_outputs()

    def _mark_used_outputs(self) -> None:
        """Tell each slave which of its outputs feed an input or are recorded (the master's exactness
        limit on 64-bit integers applies to those only)."""
        layout = self.layout
        used = {int(k) for k in layout.recorded_indices}
        for bi in (bi for b in layout.inputs.values() for bi in b.values() if bi.source is not None):
            used |= {bi.src, *bi.chain}
        for name, slave in self.slaves.items():
            if hasattr(slave, "used_outputs"):
                lo = layout.offsets[name]
                slave.used_outputs({out for k, out in enumerate(layout.outputs[name]) if lo + k in used})

    @property
    def index(self) -> dict[str, int]:
        """Signal index of every "<instance>.<variable>" of the layout."""
        return self.layout.index

    @property
    def outputs(self) -> dict[str, list[str]]:
        """Output names per instance, in signal order."""
        return self.layout.outputs

    def _initial_signals(self) -> None:
        """Outputs zero, manipulated inputs at their instance's start value (before every run)."""
        self.signals[:] = 0.0
        self.prev[:] = 0.0
        layout = self.layout
        for name, slave in self.slaves.items():
            for var, b in layout.inputs[name].items():
                if b.source is None:
                    v = slave.model.variables[var]
                    start = self._start_values[name].get(var, v.start)
                    self.signals[b.src] = encode(v.type, _parsed(v.type, start), layout.codes)

    # -- initialisation ---------------------------------------------------------------------
    def _refusal(self, error: FmiCallError) -> FmuRefusal:
        """An FMU's refusal during initialisation, keyed by the value the system set that it names."""
        name = error.instance
        inst = self.system.instances[name]
        candidates = [(var, f"instances.{name}.parameters.{var}") for var in inst.parameters]
        candidates += [(var, f"instances.{name}.inputs.{var}") for var in inst.inputs]
        candidates += [(var, f"parameters.{var}") for var in self.system.shared_parameters]
        candidates += [(var, f"inputs.{var}") for var in self.system.shared_inputs]
        return FmuRefusal(error, dict(candidates[::-1]))

    def initialize(self) -> None:
        """Set parameters and start values, propagate through the connections, exit init mode.

        A value an FMU refuses becomes a :class:`~orchestrator.errors.FmuRefusal` (a
        :class:`ConfigError`) naming its dotted key; a value of the wrong type a
        :class:`ConfigError` naming the variable and its type.
        """
        sys_ = self.system
        try:
            for name, slave in self.slaves.items():
                slave.setup(sys_.start, sys_.stop)
                slave.set_values(self._start_values[name])
            for slave in self.slaves.values():
                slave.enter_initialization()
            plans = [self.plans[n] for n in sys_.execution_order()]
            for p in plans:  # every input starts from its source's initial output, never from a zero
                p.slave.get_outputs()
            for _ in range(INIT_PASSES):
                before = self.signals.copy()
                for p in plans:
                    if p.inputs:
                        np.take(self.signals, p.src, out=p.buf)
                        p.slave.set_inputs()
                    p.slave.get_outputs()
                if np.array_equal(before, self.signals):
                    break
            for p in plans:
                p.slave.exit_initialization()
                p.slave.get_outputs()
        except FmiCallError as e:
            raise self._refusal(e) from None
        except VariableError as e:
            raise ConfigError(f"instances.{e.instance}", str(e)) from None

    def start_value(self, instance: str, name: str) -> float | int | bool | str | None:
        """The value a parameter or input of ``instance`` starts with (set by the system or the FMU default)."""
        return start_value(self.slaves[instance].model, self._start_values[instance], name)

    # -- running -------------------------------------------------------------------------------
    def recorded_names(self) -> list[str]:
        """'<instance>.<output>' names that match the system's record patterns."""
        return list(self.layout.recorded_names)

    def run(self, observers: Iterable[Observer] = (), progress: Callable[[int, int], None] | None = None,
            progress_every: int = 0) -> RunResult:
        """Initialise and run to the stop time.

        Raises :class:`SimulationFailed` if a slave fails a step and
        :class:`SimulationInterrupted` on KeyboardInterrupt; both carry the
        :class:`RunResult` so far, and the observers have been finished with
        the last completed macro step as their end point.
        """
        with InterruptLatch() as latch:
            return self._run(list(observers), progress, progress_every, latch)

    def _run(self, observers: list[Observer], progress: Callable[[int, int], None] | None, progress_every: int,
             latch: InterruptLatch) -> RunResult:
        sys_ = self.system
        plans = grouped_plans([self.plans[n] for n in sys_.execution_order()], self.model_exchange_group)
        if self.model_exchange_group is not None:
            self.model_exchange_group.evaluations = 0  # counted per run
        self._run_notes = []
        self._terminations = []  # the instances append their requests to end
        for slave in self.slaves.values():
            if hasattr(slave, "termination_requests"):
                slave.termination_requests = self._terminations
        with collecting(self._run_notes):
            # an implicit algorithm falls back to Gauss–Seidel (one warning) if the FMUs cannot save their state
            self.algorithm = algorithm = make_algorithm(sys_.algorithm, plans, sys_.implicit_block,
                                                        sys_.implicit_jacobian)
            algorithm.prepare(plans, self.signals, self.prev, sys_.step)
            if sys_.feedthrough == "propagate":  # not a Jacobi or GaussSeidel: the compiled loop declines it
                algorithm = propagating(algorithm, plans, self.layout, self.signals)
            step = algorithm.step
            self._retrying = None
            if sys_.retries:
                self._retrying = retrying_or_fallback(algorithm, list(self.slaves.values()), self.signals,
                                                      self.prev, sys_.retries)
                step = self._retrying or step
        for m, indices in zip(self.manipulators, self.layout.manipulated):
            m.start(self.layout, indices)
        self.initialize()
        t0, h, steps = sys_.start, sys_.step, sys_.steps
        if not np.isfinite(self.signals[:self._n_outputs]).all():  # never a NaN/inf row in the results
            raise self._non_finite(t0, "after initialisation")
        for obs in observers:
            obs.start(self.layout)
        for obs in observers:
            obs.observe(0, t0, self.signals)
        manipulators = self.manipulators
        signals = self.signals
        outputs = self.signals[:self._n_outputs]
        every = progress_every or max(1, steps // 100)
        wall0 = time.perf_counter()
        done = self._done = 0  # macro steps (with step control: ticks) completed and observed
        with collecting(self._run_notes):
            self._controller = control = self._step_controller(step)
        terminations = self._terminations
        loop = None
        if control is None and steps:
            from .kernel import compiled_loop

            with collecting(self._run_notes):
                loop = compiled_loop(algorithm, plans, self._stacked, self._n_outputs, self._retrying,
                                     self._kept_loop)
            self._kept_loop = loop if getattr(loop, "signature", None) is not None else None
        try:
            if loop is not None:
                from .kernel.blocks import run_blocks

                try:
                    run_blocks(self, loop, observers, progress, every, latch)
                finally:
                    done = self._done  # the last step observed, also when a step failed
            elif control is None:
                for n in range(steps):
                    t = t0 + n * h
                    for m in manipulators:
                        m.before_step(n, t, signals)
                    step(t, h)
                    if not np.isfinite(outputs).all():
                        raise self._non_finite(t)
                    t_next = t0 + (n + 1) * h if not terminations else end_time(terminations, t0 + (n + 1) * h)
                    for obs in observers:
                        obs.observe(n + 1, t_next, self.signals)
                    done = n + 1
                    if terminations:
                        break
                    if progress is not None and done % every == 0:
                        progress(done, steps)
                    latch.check()
            else:
                try:
                    done = self._controlled(control, observers, progress, latch)
                finally:
                    done = self._done  # the last tick observed, also when a step failed
        except FmiCallError as e:
            # Raised inside algorithm.step, after it copied the consistent values at t_n to ``prev``
            # (mid-step, ``signals`` mixes t_n and t_n+1 values): that is the end point.
            t = t0 + done * h  # the step that failed started here (fmi2SetReal/GetReal do not know it)
            if not isinstance(e, NonFiniteOutput) and not np.isfinite(outputs).all():
                e = self._non_finite(t)  # the cause: an earlier instance's non-finite output
            elif e.time != t:
                e = FmiCallError(e.instance, e.function, e.status, t, e.log)
            result = self._stop(observers, done, wall0, "failed",
                                {"instance": e.instance, "function": e.function, "status": e.status_name,
                                 "time_s": e.time, "message": str(e)}, self.prev)
            raise SimulationFailed(e, result) from None
        except VariableError as e:  # the master's own limit (e.g. an integer beyond 2**53), mid-step
            result = self._stop(observers, done, wall0, "failed",
                                {"instance": e.instance, "variable": e.variable, "type": e.type,
                                 "time_s": t0 + done * h, "message": str(e)}, self.prev)
            raise SimulationFailed(e, result) from None
        except KeyboardInterrupt as e:
            # A latched signal is raised after step ``done`` completed: ``signals`` are consistent. Any
            # other KeyboardInterrupt could come from anywhere: keep exactly what the observers recorded.
            end = self.signals if isinstance(e, LatchedInterrupt) else None
            result = self._stop(observers, done, wall0, "interrupted", {"message": f"interrupted ({e})"}, end)
            raise SimulationInterrupted(result) from None
        except OSError as e:  # an observer could not write (disk full, file-size limit): a fault of the run
            result = self._stop(observers, done, wall0, "failed",
                                {"time_s": t0 + done * h, "message": f"writing the results failed: {e}"}, None)
            raise SimulationFailed(e, result) from None
        except BaseException:
            self._stop(observers, done, wall0, "failed", None, None)
            raise
        wall = time.perf_counter() - wall0
        steps, t_end = self._steps_taken(steps), t0 + sys_.steps * h  # the tick grid's end, also under control
        end_n, planned = sys_.steps, steps
        if terminations:  # an instance asked to end the run: it ends normally at the step that asked
            end_n, t_end = done, end_time(terminations, t0 + done * h)
            steps = self._steps_taken(done)
            with collecting(self._run_notes):
                for r in terminations:
                    note(SimulationTerminated(r.note()))
        try:
            self._finish(observers, end_n, t_end, self.signals, ok=True)
        except OSError as e:  # the last rows could not be written (disk full, file-size limit)
            error = {"time_s": t_end, "message": f"writing the results failed: {e}"}
            result = self._result(steps, planned, algorithm.name, wall, t_end, "failed", error)
            raise SimulationFailed(e, result) from None
        return self._result(steps, planned, algorithm.name, wall, t_end)

    def _result(self, steps_done: int, steps: int, algorithm: str, wall_time_s: float, end_time: float,
                status: str = "ok", error: dict | None = None) -> RunResult:
        """The :class:`RunResult` of the run so far (every run's result is made here)."""
        sys_ = self.system
        return RunResult(steps_done, steps, sys_.step, algorithm, self.setup_time_s, wall_time_s, end_time, status,
                         error, retried_steps=self._retried(), coupling=self._coupling(), master_notes=self._notes(),
                         step_control=self._control_facts(), simulated_time_s=end_time - sys_.start)

    def _step_controller(self, step: Callable[[float, float], None]) -> StepController | None:
        """The step controller of a run with ``simulation.tolerance`` (None: fixed steps). Its error
        estimate is taken on the interface: every output that feeds an input as a value, not as a
        derivative member of a chain (a force rate carries the stiff joint's mode far above the force's)."""
        sys_ = self.system
        if sys_.tolerance is None:
            return None
        return controller_or_fallback(list(self.slaves.values()), step=step, signals=self.signals, prev=self.prev,
                                      tick=sys_.step, max_ticks=sys_.max_ticks, tolerance=sys_.tolerance,
                                      interface=self._estimate)

    def _estimated_signals(self) -> np.ndarray:
        """Signal indices of the step controller's error estimate: the outputs matching
        ``simulation.tolerance_signals`` (globs of "<instance>.<output>"; a glob matching none is a
        :class:`ConfigError`), by default the interface outputs."""
        patterns = self.system.tolerance_signals
        real = [KINDS[t] == "float" for t in self.layout.types]  # an error estimate of integers, Booleans
        if not patterns:                                         # or string codes would mean nothing
            return np.array(sorted({b.src for p in self.plans.values() for b in p.inputs
                                    if b.source is not None and b.order == 0 and b.src < self._n_outputs
                                    and real[b.src]}), dtype=np.intp)
        outputs = self.layout.names[:self._n_outputs]
        hits: set[int] = set()
        for k, pattern in enumerate(patterns):
            matched = {i for i, name in enumerate(outputs) if fnmatch.fnmatchcase(name, pattern)}
            if not matched:
                near = get_close_matches(pattern, outputs, n=3)
                hint = f"; close: {', '.join(near)}" if near else " (outputs are named <instance>.<output>)"
                raise ConfigError(f"simulation.tolerance_signals[{k}]", f"{pattern!r} matches no output{hint}")
            if not any(real[i] for i in matched):
                raise ConfigError(f"simulation.tolerance_signals[{k}]",
                                  f"{pattern!r} matches no floating-point output, only "
                                  f"{', '.join(sorted({self.layout.types[i] for i in matched}))} ones")
            hits |= {i for i in matched if real[i]}
        return np.array(sorted(hits), dtype=np.intp)

    def _controlled(self, control: StepController, observers: list[Observer],
                    progress: Callable[[int, int], None] | None, latch: InterruptLatch) -> int:
        """Run to the stop time under step control; ``self._done`` tracks the tick observed last.
        Returns the ticks done. Each stretch ends on the output grid (every ``decimation`` ticks)."""
        sys_ = self.system
        t0, tick, ticks, grid = sys_.start, sys_.step, sys_.steps, sys_.decimation
        outputs = self.signals[:self._n_outputs]

        def t_of(n: int) -> float:
            return t0 + n * tick

        def before(n: int, t: float) -> None:
            for m in self.manipulators:
                m.before_step(n, t, self.signals)

        def after(n: int, t: float, signals: np.ndarray) -> None:
            if not np.isfinite(signals[:self._n_outputs]).all():
                np.copyto(outputs, signals[:self._n_outputs])
                raise self._non_finite(t_of(self._done))
            terminated = bool(self._terminations)
            for obs in observers:
                obs.observe(n, end_time(self._terminations, t) if terminated else t, signals)
            self._done = n
            if terminated:
                raise _EndRequested

        reported = 0
        while self._done < ticks:
            n = self._done
            boundary = ticks if grid == 1 else min(ticks, (n // grid + 1) * grid)
            try:
                control.advance(n, boundary - n, t_of, before, after)
            except _EndRequested:
                break
            if progress is not None and self._done * 100 // ticks > reported:
                reported = self._done * 100 // ticks
                progress(self._done, ticks)
            latch.check()
        return self._done

    def _steps_taken(self, steps: int) -> int:
        """Macro steps done: ``steps`` with fixed steps, the accepted ones under step control."""
        control = self._controller
        return steps if control is None else sum(control.taken.values())

    def _control_facts(self) -> dict | None:
        control = self._controller
        if control is None:
            return None
        facts = control.summary()
        facts["base_tick_s"] = self.system.step
        facts["max_step_limit_s"] = self.system.max_ticks * self.system.step
        return facts

    def _coupling(self) -> dict | None:
        stats = getattr(self.algorithm, "stats", None)  # an algorithm's optional counts
        if self.model_exchange_group is not None:  # and the Model Exchange group's
            stats = {**(stats or {}), **self.model_exchange_group.stats}
        return dict(stats) if stats is not None else None

    def _retried(self) -> int:
        return self._retrying.retried if self._retrying is not None else 0

    def _non_finite(self, t: float, when: str | None = None) -> NonFiniteOutput:
        """The error for the first non-finite output: which instance, which variable, when."""
        k = int(np.flatnonzero(~np.isfinite(self.signals[:self._n_outputs]))[0])
        name = next(n for n, i in self.index.items() if i == k)
        inst, var = name.split(".", 1)
        return NonFiniteOutput(inst, var, float(self.signals[k]), t, when)

    def _stop(self, observers: list[Observer], done: int, wall0: float, status: str,
              error: dict | None, end_signals: np.ndarray | None) -> RunResult:
        """Finish the observers of an aborted run (end point ``end_signals`` at step ``done``, if given)."""
        sys_ = self.system
        wall = time.perf_counter() - wall0
        t_end = sys_.start + done * sys_.step
        with contextlib.suppress(OSError):  # the run's own failure is the reason reported
            self._finish(observers, done, t_end, end_signals, ok=False)
        planned = sys_.steps if self._controller is None else self._steps_taken(done)
        return self._result(self._steps_taken(done), planned, sys_.algorithm, wall, t_end, status, error)

    def _finish(self, observers: list[Observer], n: int, t: float, signals: np.ndarray | None, ok: bool) -> None:
        """Finish every observer and terminate the instances; then raise the first OSError of an
        observer's finish, if any (each observer is finished whatever the others did)."""
        end = EndPoint(n, t, signals) if signals is not None else None
        errors: list[OSError] = []
        for obs in observers:
            try:
                obs.finish(ok, end)
            except OSError as e:
                errors.append(e)
        for slave in self.slaves.values():
            with contextlib.suppress(FmiCallError):
                slave.terminate()
        if errors:
            raise errors[0]

    def reset(self) -> None:
        """fmi2Reset every instance and restore the initial signals, so the next :meth:`run`
        repeats a fresh simulation bit for bit (parameters are set again by :meth:`initialize`)."""
        for slave in self.slaves.values():
            slave.reset()
        self._initial_signals()

    def reconfigure(self, system: System) -> None:
        """Reset and rewire the loaded instances for ``system``, which must have the same instances
        (names and FMU files); parameters, connections, manipulators and timing may differ."""
        mine, theirs = self.system.instances, system.instances
        same = list(mine) == list(theirs) and all(
            str(theirs[n].fmu) == str(mine[n].fmu) or Path(theirs[n].fmu).resolve() == Path(mine[n].fmu).resolve()
            for n in mine)
        if not same:
            raise ValueError("reconfigure needs a system with the same instances and FMU files")
        for slave in self.slaves.values():
            slave.reset()
        self.system = system
        self._resolve()  # a ConfigError leaves the simulation unusable: close it

    def close(self) -> None:
        """Free the instances and remove extracted FMUs (idempotent)."""
        self._kept_loop = None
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
