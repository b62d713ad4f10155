"""Common base of the bogie FMUs: a thin :class:`pythonfmu.Fmi2Slave` over a core unit.

It adds what pythonfmu 0.7 leaves out, so that every FMU passes ``fmpy validate``
and behaves under any FMI 2.0 importer:

* variables registered with unit and description; UnitDefinitions,
  ModelStructure/InitialUnknowns and a DefaultExperiment in the model description;
* the FMI state machine (instantiated → initialisation → stepping → terminated):
  calls out of order, fixed parameters set after initialisation and
  non-finite inputs raise, which pythonfmu reports as fmi2Error;
* a complete FMU state (every variable and the unit's internal state) for
  fmi2GetFMUstate/fmi2SetFMUstate, so a restored state continues bit for bit;
* fast batched fmi2GetReal/fmi2SetReal over a flat value list;
* a step that fails physically (a diverging state) returns fmi2Discard with a log message.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from typing import Any, ClassVar

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from .unit_definitions import unit_definitions_xml

INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED = "instantiated", "initialization", "stepping", "terminated"

_PARAMETER, _INPUT, _OUTPUT, _CALCULATED = 0, 1, 2, 3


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
        self._start_time = 0.0

    # -- registration ---------------------------------------------------------------------
    def _register(self, var: Any, kind: int, unit: str | None, start: Any = 0.0, tunable: bool = False) -> int:
        vr = len(self.vars)
        self._r.append(float(start) if isinstance(var, Real) else 0.0)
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
        if self._kind[vr] == _PARAMETER and self._mode not in (INSTANTIATED, INITIALIZATION) \
                and not self._tunable[vr]:
            raise ValueError(f"{name} is a fixed parameter and cannot be set after initialisation")
        if self._mode == TERMINATED:
            raise ValueError(f"cannot set {name} after fmi2Terminate")

    def _set_parameter(self, vr: int, value: float) -> None:
        self._check_settable(vr)
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"{self.vars[vr].name} = {value}: must be finite")
        self._r[vr] = value

    def _set_string(self, vr: int, value: str) -> None:
        self._check_settable(vr)
        self._strings[vr] = str(value)

    def _set_integer(self, vr: int, value: int) -> None:
        self._check_settable(vr)
        self._ints[vr] = int(value)

    def _set_input(self, vr: int, value: float) -> None:
        if value - value != 0.0:  # NaN or inf
            raise ValueError(f"input {self.vars[vr].name} = {value}: must be finite")
        if self._mode == TERMINATED:
            raise ValueError(f"cannot set {self.vars[vr].name} after fmi2Terminate")
        self._r[vr] = float(value)

    # -- fast batched access -----------------------------------------------------------------
    def get_real(self, vrs: list[int]) -> list[float]:
        if self._mode == INITIALIZATION:
            self._refresh()
        r = self._r
        return [r[vr] for vr in vrs]

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        r, kind = self._r, self._kind
        for vr, x in zip(vrs, values):
            if kind[vr] == _INPUT and x - x == 0.0 and self._mode != TERMINATED:
                r[vr] = x
            elif self.vars[vr].setter is not None:
                self.vars[vr].setter(x)  # raises with the reason
            else:
                self._check_settable(vr)

    # -- life cycle ---------------------------------------------------------------------------
    def build_unit(self) -> Any:  # pragma: no cover - abstract
        """The core unit for the current parameter values, with its initial state."""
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
        out = self._unit.start(self._r[self._in])
        self._r[self._out] = out.tolist()

    def setup_experiment(self, start_time: float, stop_time: float | None = None,
                         tolerance: float | None = None) -> None:
        if self._mode != INSTANTIATED:
            raise RuntimeError(f"fmi2SetupExperiment called in mode {self._mode}")
        self._start_time = float(start_time)

    def enter_initialization_mode(self) -> None:
        if self._mode != INSTANTIATED:
            raise RuntimeError(f"fmi2EnterInitializationMode called in mode {self._mode}")
        self._mode = INITIALIZATION

    def exit_initialization_mode(self) -> None:
        if self._mode != INITIALIZATION:
            raise RuntimeError(f"fmi2ExitInitializationMode called in mode {self._mode}")
        self._refresh()
        self._mode = STEPPING

    def terminate(self) -> None:
        if self._mode not in (STEPPING, INITIALIZATION):
            raise RuntimeError(f"fmi2Terminate called in mode {self._mode}")
        self._mode = TERMINATED

    def do_step(self, current_time: float, step_size: float) -> bool:
        if self._mode != STEPPING:
            raise RuntimeError(f"fmi2DoStep called in mode {self._mode}")
        if not (step_size > 0.0 and math.isfinite(step_size)):
            raise ValueError(f"communication step size {step_size} must be positive and finite")
        try:
            out = self._unit.step(self._r[self._in], step_size)
        except (ArithmeticError, RuntimeError, ValueError) as e:
            self.log(f"step from t = {current_time} s by {step_size} s refused: {e}", Fmi2Status.discard)
            return False
        self._r[self._out] = out.tolist()
        return True

    # -- FMU state ----------------------------------------------------------------------------------
    def _get_fmu_state(self) -> dict[str, Any]:
        return {"r": list(self._r), "strings": {str(k): v for k, v in self._strings.items()},
                "ints": {str(k): v for k, v in self._ints.items()}, "mode": self._mode,
                "unit": self._unit.state_dict() if self._unit is not None else None,
                "start_time": self._start_time}

    def _set_fmu_state(self, state: dict[str, Any]) -> None:
        self._r = list(state["r"])
        self._strings = {int(k): v for k, v in state["strings"].items()}
        self._ints = {int(k): v for k, v in state["ints"].items()}
        self._mode = state["mode"]
        self._start_time = state["start_time"]
        if state["unit"] is not None:
            key = self._parameter_values()
            if key != self._built_from:
                self._unit = self.build_unit()
                self._built_from = key
            self._unit.load_state(state["unit"])

    # -- model description ---------------------------------------------------------------------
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
        position = list(root).index(cosim) + 1
        root.insert(position, unit_definitions_xml(sorted(set(self._units.values()))))
        structure = root.find("ModelStructure")
        outputs = structure.find("Outputs")
        initial = ET.SubElement(structure, "InitialUnknowns")
        if outputs is not None:
            for unknown in outputs:
                ET.SubElement(initial, "Unknown", attrib=dict(unknown.attrib))
        return root
