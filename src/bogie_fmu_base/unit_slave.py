"""Common base of the bogie FMUs: a thin :class:`pythonfmu.Fmi2Slave` over a core unit.

It adds what pythonfmu 0.7 leaves out, so that every FMU passes ``fmpy validate``
and behaves under any FMI 2.0 importer:

* variables registered with unit and description; UnitDefinitions,
  ModelStructure/InitialUnknowns and a DefaultExperiment in the model description;
* the FMI state machine (instantiated → initialisation → stepping → terminated,
  plus the error and step-failed states): calls out of order, fixed parameters
  set after initialisation, non-finite inputs, a non-positive or non-finite step
  and invalid parameter values are refused with fmi2Error and a log message
  naming the variable or call;
* a complete FMU state (every variable and the unit's internal state) for
  fmi2GetFMUstate/fmi2SetFMUstate, so a restored state continues bit for bit;
* fast batched fmi2GetReal/fmi2SetReal over a flat value list;
* between steps, the outputs that an input reaches directly (``resources/feedthrough.json``,
  written by the builder) are recomputed when the input has been set to a new value;
* a step that fails physically (a state beyond :mod:`bogie_core.limits`, a
  non-finite result) returns fmi2Discard with a log message.

Statuses: pythonfmu 0.7 turns a Python exception into fmi2Fatal and may crash
on the next call (docs/reliability.md). When the FMU carries the status shim
(:mod:`bogie_fmu_base.status_shim`), no exception leaves an FMI entry point:
the reason is logged with fmi2Error and the shim returns that status. Without
the shim the exception propagates as before.
"""

from __future__ import annotations

import functools
import math
import sys
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any, ClassVar

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from bogie_core import extrapolation
from bogie_core.errors import ParameterError
from bogie_core.limits import body_violation
from bogie_core.numeric import PLAIN, Numbers

from .unit_definitions import unit_definitions_xml

INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED = "instantiated", "initialization", "stepping", "terminated"
#: FMI 2.0 "error" state (after fmi2Error) and "stepFailed" state (after fmi2Discard from fmi2DoStep).
ERROR, STEP_FAILED = "error", "step failed"
_INPUT_MODES = frozenset((INSTANTIATED, INITIALIZATION, STEPPING))
_READ_MODES = frozenset((INITIALIZATION, STEPPING, TERMINATED, ERROR, STEP_FAILED))
#: Resource file written by the status shim (lists the platforms whose binary is the shim).
SHIM_MARKER = "status_shim.txt"
#: The parameter telling a unit that its inputs are set to their values at the end of the step.
TIMING_PARAMETER = "inputs_at_step_end"
#: Resource file written by the builder: {input: [outputs it reaches directly after initialisation]}.
FEEDTHROUGH = "feedthrough.json"

_PARAMETER, _INPUT, _OUTPUT, _CALCULATED = 0, 1, 2, 3


def _platform() -> str:
    return "linux64" if sys.platform.startswith("linux") else ("win64" if sys.platform == "win32" else sys.platform)


def fmi_call(function: str, on_error: Callable[..., Any] = lambda self, *args: None) -> Callable:
    """Decorate an FMI entry point: an exception becomes a logged fmi2Error (with the shim).

    ``on_error(self, *args)`` gives the value returned to pythonfmu instead
    (value lists of the right length for the getters, False for fmi2DoStep).
    """

    def decorate(method: Callable) -> Callable:
        @functools.wraps(method)
        def call(self, *args):
            try:
                return method(self, *args)
            except Exception as e:
                return self._refused(function, e, on_error(self, *args))

        return call

    return decorate


@dataclass(frozen=True)
class Declared:
    """One registered variable of a unit slave: its value reference, name, type ('R' Real, 'I' Integer,
    'S' String), kind ('p' parameter, 'i' input, 'o' output), current value (0.0 for an output) and
    whether it is tunable."""

    vr: int
    name: str
    type: str
    kind: str
    value: Any
    tunable: bool


def _values(default: Any) -> Callable[..., list]:
    return lambda self, vrs, *rest: [default] * len(vrs)


class UnitSlave(Fmi2Slave):
    """Base class of the bogie FMUs.

    Subclasses register their variables in ``__init__`` with :meth:`parameter`,
    :meth:`inputs` and :meth:`outputs` (inputs and outputs as one contiguous
    block each, in the core unit's port order) and implement :meth:`build_unit`,
    which returns a core unit built from the parameter values (raising the
    core's ``ParameterError`` for bad values).
    """

    #: (start, stop, step) of the DefaultExperiment, s.
    experiment: ClassVar[tuple[float, float, float]] = (0.0, 10.0, 0.005)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._r: list[float] = []
        self._kind: list[int] = []
        self._tunable: list[bool] = []
        self._units: dict[int, str] = {}
        self._names: dict[str, int] = {}
        self._strings: dict[int, str] = {}
        self._ints: dict[int, int] = {}
        self._in = slice(0, 0)
        self._out = slice(0, 0)
        self._mode = INSTANTIATED
        self._unit: Any = None
        self._built_from: tuple | None = None
        #: a parameter was set since the unit was built (then a saved state cannot vouch for the build)
        self._parameters_set = False
        self._start_time = 0.0
        self._real_vrs: set[int] = set()
        self._checked_reads: list[int] = []
        self._checked_writes: list[int] = []
        self._out_index: dict[str, int] = {}
        #: input derivative chains (vr of x, vrs of der(x), der(x,2)); see _extrapolate_inputs
        self._chains: list[tuple[int, tuple[int, ...]]] = []
        self._chain_of: dict[int, int] = {}
        self._given: set[int] = set()
        self._given_list: list[int] = []
        self._given_hit: frozenset[int] = frozenset()
        #: flat [t, [x of each pending chain], t, ...] at the last communication points, oldest first;
        #: the pending chains are those not in ``_pending_of`` (the given chains when they were recorded)
        self._history: list = []
        self._pending_of: set[int] = set()
        self._pending: list[tuple[int, tuple[int, ...]]] = []
        self._timing_vr: int | None = None
        #: input vr -> indices (in the output block) of the outputs it reaches directly; inputs changed since
        #: the outputs were last computed (their outputs are recomputed when read, :meth:`_feed_through`)
        self._reaches: dict[int, list[int]] = {}
        self._changed: set[int] = set()
        resources = kwargs.get("resources")
        self._feedthrough_file = Path(resources) / FEEDTHROUGH if resources else None
        marker = Path(resources) / SHIM_MARKER if resources else None
        self._status_via_log = bool(marker and marker.is_file()
                                    and _platform() in marker.read_text().split())

    # -- registration ---------------------------------------------------------------------
    def _register(self, var: Any, kind: int, unit: str | None, start: Any = 0.0, tunable: bool = False) -> int:
        vr = len(self.vars)
        self._r.append(float(start) if isinstance(var, Real) else 0.0)
        if isinstance(var, Real):
            self._real_vrs.add(vr)
        self._kind.append(kind)
        self._tunable.append(tunable)
        if unit:
            self._units[vr] = unit
        self._names[var.name] = vr
        self.register_variable(var, nested=False)
        return vr

    def parameter(self, name: str, start: float, unit: str, description: str, tunable: bool = False) -> int:
        """Register a Real parameter; returns its value reference."""
        vr = len(self.vars)
        var = Real(name, start=float(start), causality=Fmi2Causality.parameter,
                   variability=Fmi2Variability.tunable if tunable else Fmi2Variability.fixed,
                   description=description,
                   getter=lambda: self._r[vr], setter=lambda value: self._set_parameter(vr, value))
        return self._register(var, _PARAMETER, unit, start, tunable)

    def dataclass_parameters(self, cls: type, names: tuple[str, ...], note: str = "") -> None:
        """Register the fields ``names`` of the parameter dataclass ``cls`` as Real parameters,
        with its defaults, units and descriptions (plus ``note``)."""
        defaults = cls()
        meta = {f.name: f.metadata for f in fields(cls)}
        for name in names:
            self.parameter(name, getattr(defaults, name), meta[name].get("unit", ""),
                           meta[name].get("doc", name) + note)

    def values_of(self, names: tuple[str, ...]) -> dict[str, Any]:
        """{name: current value} of registered parameters."""
        return {name: self.value(name) for name in names}

    def initial_state_parameters(self, body: str, at: str = "") -> None:
        """y0, psi0, vy0, vpsi0: the initial state of ``body`` (lateral motion ``at`` a point), the start
        values of its outputs y, psi, der(y), der(psi)."""
        self.parameter("y0", 0.0, "m", f"initial lateral displacement of {body}{at}")
        self.parameter("psi0", 0.0, "rad", f"initial yaw angle of {body}")
        self.parameter("vy0", 0.0, "m/s", f"initial lateral velocity of {body}{at}")
        self.parameter("vpsi0", 0.0, "rad/s", f"initial yaw rate of {body}")

    def initial_state(self) -> tuple[float, ...]:
        """(y0, psi0, vy0, vpsi0) as registered by :meth:`initial_state_parameters`."""
        return tuple(self.value(n) for n in ("y0", "psi0", "vy0", "vpsi0"))

    def string_parameter(self, name: str, start: str, description: str) -> int:
        """Register a String parameter (fixed); returns its value reference."""
        vr = len(self.vars)
        self._strings[vr] = start
        var = String(name, start=start, causality=Fmi2Causality.parameter,
                     variability=Fmi2Variability.fixed, description=description,
                     getter=lambda: self._strings[vr], setter=lambda value: self._set_string(vr, value))
        return self._register(var, _PARAMETER, None)

    def integer_parameter(self, name: str, start: int, description: str) -> int:
        """Register an Integer parameter (fixed); returns its value reference."""
        vr = len(self.vars)
        self._ints[vr] = int(start)
        var = Integer(name, start=int(start), causality=Fmi2Causality.parameter,
                      variability=Fmi2Variability.fixed, description=description,
                      getter=lambda: self._ints[vr], setter=lambda value: self._set_integer(vr, value))
        return self._register(var, _PARAMETER, None)

    def input_timing_parameter(self) -> None:
        """Register ``inputs_at_step_end`` (Integer, 0 or 1): whether the host sets, before a step, the
        values of the inputs at the end of that step (a sequential master that steps this unit after the
        sources of its inputs). Registered after the outputs, so the other value references stay put."""
        self._timing_vr = self.integer_parameter(
            TIMING_PARAMETER, 0, "1: the inputs set before a step are their values at its end (a sequential host "
            "stepping this unit after its inputs' sources), interpolated over the step; 0: at its start "
            "(extrapolated); used for inputs that get no derivatives")

    def _inputs_at_step_end(self) -> bool:
        return self._timing_vr is not None and self._ints[self._timing_vr] == 1

    def inputs(self, names: list[str], docs: Any, start: dict[str, float] | None = None) -> None:
        """Register the Real inputs ``names`` (a contiguous block) with (unit, doc) from ``docs(name)``."""
        first = len(self.vars)
        for name in names:
            unit, doc = docs(name)
            vr = len(self.vars)
            value = (start or {}).get(name, 0.0)
            var = Real(name, start=value, causality=Fmi2Causality.input,
                       variability=Fmi2Variability.continuous, description=doc,
                       getter=lambda vr=vr: self._r[vr], setter=lambda x, vr=vr: self._set_input(vr, x))
            self._register(var, _INPUT, unit, value)
        self._in = slice(first, len(self.vars))
        self._register_chains(names)

    def _register_chains(self, names: list[str]) -> None:
        """The derivative chains of the inputs ``names``: each ``x`` with ``der(x)`` (and ``der(x,2)``)."""
        for name in names:
            ders = [self._names[d] for d in (f"der({name})", f"der({name},2)") if d in self._names]
            if not name.startswith("der(") and ders:
                for vr in ders:
                    self._chain_of[vr] = len(self._chains)
                self._chains.append((self._names[name], tuple(ders)))

    def outputs(self, names: list[str], docs: Any) -> None:
        """Register the Real outputs ``names`` (a contiguous block)."""
        first = len(self.vars)
        for name in names:
            unit, doc = docs(name)
            vr = len(self.vars)
            var = Real(name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                       initial=Fmi2Initial.calculated, description=doc, getter=lambda vr=vr: self._r[vr])
            self._register(var, _OUTPUT, unit)
        self._out = slice(first, len(self.vars))
        self._out_index = {name: k for k, name in enumerate(names)}
        if self._feedthrough_file is not None and self._feedthrough_file.is_file():
            import json

            table = json.loads(self._feedthrough_file.read_text())
            self._reaches = {self._names[i]: [self._out_index[o] for o in outs] for i, outs in table.items() if outs}

    def declared(self) -> list[Declared]:
        """The registered parameters, inputs and outputs in value-reference order."""
        out = []
        for vr, sv in self.vars.items():
            kind = {_PARAMETER: "p", _INPUT: "i", _OUTPUT: "o"}.get(self._kind[vr])
            if kind is None:
                continue
            typ = "S" if vr in self._strings else "I" if vr in self._ints else type(sv).__name__[0]
            value = self._strings[vr] if typ == "S" else self._ints[vr] if typ == "I" else (
                0.0 if kind == "o" else self._r[vr])
            out.append(Declared(vr, sv.name, typ, kind, value, self._tunable[vr]))
        return out

    def assign(self, vr: int, value: Any) -> None:
        """Store ``value`` as parameter ``vr``'s value as it is: no conversion, no check, whatever the mode.

        For code that builds the unit on numbers of its own (the native exporter's traced numbers,
        :meth:`build_unit` ``numbers``); an FMU's importer sets values through the FMI setters.
        """
        if self._kind[vr] != _PARAMETER:
            raise ValueError(f"value reference {vr} is not a parameter")
        store = self._strings if vr in self._strings else self._ints if vr in self._ints else self._r
        store[vr] = value

    def value(self, name: str) -> Any:
        """Current value of a registered parameter."""
        vr = self._names[name]
        if vr in self._strings:
            return self._strings[vr]
        if vr in self._ints:
            return self._ints[vr]
        return self._r[vr]

    # -- setters with the FMI rules --------------------------------------------------------
    def _check_settable(self, vr: int) -> None:
        name = self.vars[vr].name
        if self._kind[vr] in (_OUTPUT, _CALCULATED):
            raise ValueError(f"{name} is an output and cannot be set")
        if self._mode not in _INPUT_MODES:
            raise ValueError(f"cannot set {name} in the {self._mode} state")
        if self._kind[vr] == _PARAMETER and self._mode == STEPPING and not self._tunable[vr]:
            raise ValueError(f"{name} is a fixed parameter and cannot be set after initialisation")

    def _set_parameter(self, vr: int, value: float) -> None:
        self._check_settable(vr)
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"{self.vars[vr].name} = {value}: must be finite")
        self._r[vr] = value
        self._parameters_set = True

    def _set_string(self, vr: int, value: str) -> None:
        self._check_settable(vr)
        self._strings[vr] = str(value)
        self._parameters_set = True

    def _set_integer(self, vr: int, value: int) -> None:
        self._check_settable(vr)
        self._ints[vr] = int(value)
        self._parameters_set = True

    def _set_input(self, vr: int, value: float) -> None:
        self._check_settable(vr)
        if value - value != 0.0:  # NaN or inf
            raise ValueError(f"input {self.vars[vr].name} = {value}: must be finite")
        if self._r[vr] != value and vr in self._reaches:
            self._changed.add(vr)
        self._r[vr] = float(value)

    def _feed_through(self) -> None:
        """Recompute the outputs that the inputs changed since the last step (or read) reach directly.

        Between steps the state stands still, so they are the unit's outputs at the current state for
        the current inputs (the core's ``outputs_at``); the other outputs keep their values.
        """
        changed, self._changed = self._changed, set()
        if self._mode != STEPPING or self._unit is None:
            return
        rows = sorted({k for vr in changed for k in self._reaches[vr]})
        lin = self._unit.outputs_at(self._r[self._in])
        first = self._out.start
        for k in rows:
            self._r[first + k] = float(lin[k])

    def _refuse(self, function: str, error: Exception) -> None:
        """Enter the FMI error state and log why (one line; '%' escaped for the printf-style logger)."""
        self._mode = ERROR
        text = " ".join(f"{function}: {error}".split()).replace("%", "%%")
        self.log(text, Fmi2Status.error)

    # -- fast batched access -----------------------------------------------------------------
    # The three calls of every macro step catch inline (a decorator's frame costs ~0.6 us per call).
    def get_real(self, vrs: list[int]) -> list[float]:
        try:
            if self._mode not in _READ_MODES:
                self._check_readable(vrs)
            if vrs != self._checked_reads:  # the master asks for the same list every step
                self._check_types(vrs)
                self._checked_reads = list(vrs)
            if self._mode == INITIALIZATION:
                self._refresh()
            elif self._changed:
                self._feed_through()
            r = self._r
            return [r[vr] for vr in vrs]
        except Exception as e:
            return self._refused("fmi2GetReal", e, [math.nan] * len(vrs))

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        try:
            if vrs != self._checked_writes:
                self._check_types(vrs)
                self._checked_writes = list(vrs)
            if vrs != self._given_list:
                self._given_list = list(vrs)
                self._given_hit = frozenset(self._chain_of[vr] for vr in vrs if vr in self._chain_of)
            self._given |= self._given_hit
            r, kind, reaches = self._r, self._kind, self._reaches
            fast = self._mode in _INPUT_MODES
            for vr, x in zip(vrs, values):
                if fast and kind[vr] == _INPUT and x - x == 0.0:
                    if r[vr] != x and vr in reaches:
                        self._changed.add(vr)
                    r[vr] = x
                elif self.vars[vr].setter is not None:
                    self.vars[vr].setter(x)  # raises with the reason
                else:
                    self._check_settable(vr)
        except Exception as e:
            self._refused("fmi2SetReal", e, None)

    def _check_types(self, vrs: list[int]) -> None:
        for vr in vrs:
            if vr not in self._real_vrs:
                raise ValueError(f"value reference {vr} is not a Real variable")

    def _refused(self, function: str, error: Exception, result: Any) -> Any:
        """A refused FMI call: with the shim, log ``error`` (fmi2Error) and return ``result``; else re-raise."""
        if not self._status_via_log:
            raise error
        self._refuse(function, error)
        return result

    @fmi_call("fmi2GetInteger", _values(0))
    def get_integer(self, vrs: list[int]) -> list[int]:
        self._check_readable(vrs)
        return super().get_integer(vrs)

    @fmi_call("fmi2GetBoolean", _values(False))
    def get_boolean(self, vrs: list[int]) -> list[bool]:
        self._check_readable(vrs)
        return super().get_boolean(vrs)

    @fmi_call("fmi2GetString", _values(""))
    def get_string(self, vrs: list[int]) -> list[str]:
        self._check_readable(vrs)
        return super().get_string(vrs)

    @fmi_call("fmi2SetInteger")
    def set_integer(self, vrs: list[int], values: list[int]) -> None:
        super().set_integer(vrs, values)

    @fmi_call("fmi2SetBoolean")
    def set_boolean(self, vrs: list[int], values: list[bool]) -> None:
        super().set_boolean(vrs, values)

    @fmi_call("fmi2SetString")
    def set_string(self, vrs: list[int], values: list[str]) -> None:
        super().set_string(vrs, values)

    def _check_readable(self, vrs: list[int]) -> None:
        """Outputs are readable from initialisation mode on; parameters and inputs always."""
        if self._mode in _READ_MODES:
            return
        for vr in vrs:
            if self._kind[vr] in (_OUTPUT, _CALCULATED):
                raise RuntimeError(f"output {self.vars[vr].name} read in the {self._mode} state")

    # -- life cycle ---------------------------------------------------------------------------
    def violation(self, out: list[float]) -> str | None:
        """Why the outputs ``out`` (OUTPUTS order) show a state beyond :mod:`bogie_core.limits`, or None.

        The unit's own body is the outputs ``y`` and ``psi``; subclasses add their own bounds.
        """
        index = self._out_index
        return body_violation(out[index["y"]], out[index["psi"]])

    def build_unit(self, numbers: Numbers = PLAIN) -> Any:  # pragma: no cover - abstract
        """The core unit for the current parameter values, with its initial state, assembled with ``numbers``
        (:mod:`bogie_core.numeric`; the native exporter traces the assembly with its own)."""
        raise NotImplementedError

    def _parameter_values(self) -> tuple:
        params = tuple(self._r[vr] for vr, k in enumerate(self._kind) if k == _PARAMETER)
        return params + tuple(self._strings.values()) + tuple(self._ints.values())

    def _refresh(self) -> None:
        """(Re)build the unit if parameters changed and compute the outputs at the start time."""
        key = self._parameter_values()
        if key != self._built_from:
            self._unit = self.build_unit()
            self._built_from = key
        self._parameters_set = False
        out = self._unit.start(self._r[self._in])
        self._r[self._out] = out.tolist()
        self._changed.clear()

    @fmi_call("fmi2SetupExperiment")
    def setup_experiment(self, start_time: float, stop_time: float | None = None,
                         tolerance: float | None = None) -> None:
        if self._mode != INSTANTIATED:
            raise RuntimeError(f"called in the {self._mode} state")
        if not math.isfinite(start_time):
            raise ValueError(f"start time {start_time} must be finite")
        self._start_time = float(start_time)

    @fmi_call("fmi2EnterInitializationMode")
    def enter_initialization_mode(self) -> None:
        if self._mode != INSTANTIATED:
            raise RuntimeError(f"called in the {self._mode} state")
        self._mode = INITIALIZATION

    @fmi_call("fmi2ExitInitializationMode")
    def exit_initialization_mode(self) -> None:
        if self._mode != INITIALIZATION:
            raise RuntimeError(f"called in the {self._mode} state")
        if self._timing_vr is not None and self._ints[self._timing_vr] not in (0, 1):
            raise ValueError(f"{TIMING_PARAMETER} = {self._ints[self._timing_vr]}: expected 0 or 1")
        self._refresh()
        violation = self.violation(self._r[self._out])
        if violation:
            raise ValueError(f"initial state out of bounds: {violation}")
        self._history, self._pending_of, self._pending = [], set(), list(self._chains)
        prepare = getattr(self._unit, "prepare", None)
        if prepare is not None:  # the discretisation for the default step, before the first step
            prepare(self.experiment[2])
        self._mode = STEPPING

    @fmi_call("fmi2Terminate")
    def terminate(self) -> None:
        if self._mode not in (STEPPING, STEP_FAILED):
            raise RuntimeError(f"called in the {self._mode} state")
        self._mode = TERMINATED

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            if self._mode != STEPPING:
                raise RuntimeError(f"called in the {self._mode} state")
            if not (step_size > 0.0 and math.isfinite(step_size)):
                raise ValueError(f"communication step size {step_size} must be positive and finite")
            if not math.isfinite(current_time):
                raise ValueError(f"communication point {current_time} must be finite")
            restore = self._extrapolate_inputs(current_time, step_size)
            inputs = self._r[self._in]
            for vr, x in restore:  # the inputs keep the values set; the step starts from the earlier ones
                self._r[vr] = x
            try:
                out = self._unit.step(inputs, step_size).tolist()
                violation = self.violation(out)
            except ParameterError:
                raise  # a bad input (e.g. a speed below the minimum): fmi2Error
            except (ArithmeticError, RuntimeError, ValueError) as e:
                violation = str(e)
        except Exception as e:
            return self._refused("fmi2DoStep", e, False)
        if violation:
            self._mode = STEP_FAILED
            self.log(f"fmi2DoStep: step from t = {current_time:.9g} s by {step_size:.9g} s discarded: "
                     f"{violation}".replace("%", "%%"), Fmi2Status.discard)
            return False
        self._r[self._out] = out
        self._changed.clear()
        return True

    # -- input derivatives for hosts that pass none ------------------------------------------------
    def _extrapolate_inputs(self, t: float, h: float) -> list[tuple[int, float]]:
        """Record the sample at ``t`` of the chained inputs of which no derivative was ever set (port or
        fmi2SetRealInputDerivatives, in any mode), and set their derivatives from the polynomial through
        their last samples (:mod:`bogie_core.extrapolation`). An input given derivatives once keeps them
        as set (inputs hold their values until set again).

        With ``inputs_at_step_end = 1`` the sample is the value at ``t + h``: the input starts the step from
        its previous sample along the line to it. Returns the (vr, value set) to put back once the step
        has read its inputs (none in the default mode)."""
        r, history, given = self._r, self._history, self._given
        if given != self._pending_of:  # the samples belong to the inputs still without derivatives
            self._pending_of = set(given)
            self._pending = [(vr, ders) for k, (vr, ders) in enumerate(self._chains) if k not in given]
            history.clear()
        if not self._pending:
            return []
        if self._inputs_at_step_end():
            xs = [r[vr] for vr, _ in self._pending]
            previous = history[1] if history else xs  # the first step: held
            for (vr, ders), p, x in zip(self._pending, previous, xs, strict=True):
                r[vr], *d = extrapolation.from_step_end(p, x, h)
                for order, dvr in enumerate(ders):
                    r[dvr] = d[order]
            history[:] = [t + h, xs]
            return [(vr, x) for (vr, _), x in zip(self._pending, xs, strict=True)]
        if history and history[-2] == t:
            del history[-2:]  # the same communication point again: the newer values replace it
        xs = [r[vr] for vr, _ in self._pending]
        history += (t, xs)
        del history[:-2 * extrapolation.KEEP]
        samples = history[1::2]
        if all(x == xs for x in samples):  # unchanged inputs: zero derivatives (what the formula gives)
            for _, ders in self._pending:
                for dvr in ders:
                    r[dvr] = 0.0
            return []
        times = history[0::2]
        for j, (_, ders) in enumerate(self._pending):
            d = extrapolation.derivatives(times, [x[j] for x in samples])
            for order, dvr in enumerate(ders):
                r[dvr] = d[order]
        return []

    # -- FMU state ----------------------------------------------------------------------------------
    # A restore re-derives nothing when the state was saved from the unit as built now: the state
    # carries the build's parameter key (the same object, never a copy: a state read back from bytes
    # holds an equal list, not it, and takes the full path), and the unit only loads its state vector.
    @fmi_call("fmi2GetFMUstate")
    def _get_fmu_state(self) -> dict[str, Any]:
        if self._mode == ERROR:
            raise RuntimeError("called in the error state")
        if self._changed:
            self._feed_through()  # the state holds the outputs of its inputs
        return {"r": list(self._r), "strings": {str(k): v for k, v in self._strings.items()},
                "ints": {str(k): v for k, v in self._ints.items()}, "mode": self._mode,
                "unit": self._unit.state_dict() if self._unit is not None else None,
                "start_time": self._start_time,
                "history": list(self._history), "given": sorted(self._given),
                "pending_of": sorted(self._pending_of),
                "built": self._built_from if self._unit is not None and not self._parameters_set else None}

    @fmi_call("fmi2SetFMUstate")
    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        self._changed.clear()
        self._r = list(state["r"])
        self._mode = state["mode"]
        self._start_time = state["start_time"]
        self._history = list(state.get("history", []))
        self._given = set(state.get("given", ()))
        self._pending_of = set(state.get("pending_of", ()))
        self._pending = [(vr, ders) for k, (vr, ders) in enumerate(self._chains) if k not in self._pending_of]
        self._strings = {int(k): v for k, v in state["strings"].items()}
        self._ints = {int(k): v for k, v in state["ints"].items()}
        built = state.get("built")
        if built is not None and built is self._built_from and state["unit"] is not None:
            # saved from this build with no parameter set since: the unit's matrices hold
            self._parameters_set = False
            self._unit.load_state(state["unit"])
            return
        if state["unit"] is not None:
            key = self._parameter_values()
            if key != self._built_from:
                self._unit = self.build_unit()
                self._built_from = key
            self._parameters_set = False
            self._unit.load_state(state["unit"])
        else:  # saved before the unit was built: drop the one that may have advanced since
            self._unit, self._built_from = None, None

    @staticmethod
    def _fmu_state_to_bytes(state: dict[str, Any]) -> bytes:
        """JSON of the state without the in-process build key (pythonfmu's format otherwise)."""
        return Fmi2Slave._fmu_state_to_bytes({k: v for k, v in state.items() if k != "built"})

    # -- model description ---------------------------------------------------------------------
    def max_output_derivative_order(self) -> int:
        """The highest k of the outputs' der(x,k) ports (fmi2GetRealOutputDerivatives reads them)."""
        orders = [1 if n.startswith("der(") else 0 for n in self._out_index]
        orders += [int(n[:-1].rpartition(",")[2]) for n in self._out_index if n.startswith("der(") and "," in n]
        return max(orders, default=0)

    def to_xml(self, model_options: dict[str, str] | None = None) -> ET.Element:
        start, stop, step = self.experiment
        self.default_experiment = DefaultExperiment(start, stop, step)
        root = super().to_xml(model_options or {})
        for sv in root.iter("ScalarVariable"):
            vr = int(sv.get("valueReference"))
            real = sv.find("Real")
            if real is not None and vr in self._units:
                real.set("unit", self._units[vr])
        cosim = root.find("CoSimulation")
        cosim.set("maxOutputDerivativeOrder", str(self.max_output_derivative_order()))
        position = list(root).index(cosim) + 1
        root.insert(position, unit_definitions_xml(sorted(set(self._units.values()))))
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        initial = ET.SubElement(structure, "InitialUnknowns")
        if outputs is not None:
            for unknown in outputs:
                ET.SubElement(initial, "Unknown", attrib=dict(unknown.attrib))
        return root
