"""The port set the bogie systems need from each of the four bogie FMUs.

An FMU in the place of a WheelRail, BogieFrame, DriveUnit or CarBody of the scenario's vehicle
(or, beside it, one with that model identifier) must have every port of the corresponding core
unit (:mod:`bogie_core.units`) as a Real (FMI 2.0) or Float64 (FMI 3.0) with the right causality;
the runner also reads the axle position ``x`` of a WheelRail. A stale or foreign FMU there is
refused before the run instead of failing (or silently mis-wiring) later.
"""

from __future__ import annotations

import weakref
from pathlib import Path

from bogie_core.units import CarBodyUnit, DriveUnitModel, FrameUnit, WheelsetUnit
from orchestrator.errors import ConfigError
from orchestrator.execution import Simulation
from orchestrator.vartypes import is_real

from ..output.fmu_builds import rebuild_command
from .vehicle import Vehicle

#: model identifier -> (inputs, outputs, parameters) it must provide.
REQUIRED_PORTS: dict[str, tuple[list[str], list[str], list[str]]] = {
    "WheelRail": (WheelsetUnit.INPUTS, WheelsetUnit.OUTPUTS, ["x"]),
    "BogieFrame": (FrameUnit.INPUTS, FrameUnit.OUTPUTS, []),
    "DriveUnit": (DriveUnitModel.INPUTS, DriveUnitModel.OUTPUTS, []),
    "CarBody": (CarBodyUnit.INPUTS, CarBodyUnit.OUTPUTS, []),
}


def missing_ports(variables: dict, identifier: str) -> list[str]:
    """Descriptions of the required ports that ``variables`` (name -> Variable) lacks or mistypes."""
    if identifier not in REQUIRED_PORTS:
        return []
    problems = []
    for causality, names in zip(("input", "output", "parameter"), REQUIRED_PORTS[identifier]):
        for name in names:
            v = variables.get(name)
            if v is None:
                problems.append(f"no {causality} {name!r}")
            elif v.causality != causality or not is_real(v.type) or getattr(v, "dimensions", 0):
                shape = " array" if getattr(v, "dimensions", 0) else ""
                problems.append(f"{name!r} is a {v.type}{shape} {v.causality}, expected a Real {causality}")
    return problems


#: loaded model -> {unit: its problems as that unit}, while the model is loaded (a sweep's points check
#: the same models again and again; a model's variables never change once loaded)
_CHECKED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def model_problems(model, unit: str) -> list[str]:
    """:func:`missing_ports` of ``model`` (its ``variables``) as ``unit``, kept per loaded model."""
    try:
        known = _CHECKED.setdefault(model, {})
    except TypeError:  # a model object that takes no weak reference: checked every time
        return missing_ports(model.variables, unit)
    if unit not in known:
        known[unit] = missing_ports(model.variables, unit)
    return list(known[unit])


def check_bogie_ports(sim: Simulation, vehicle: Vehicle) -> None:
    """Raise :class:`ConfigError` (key ``instances.<name>.fmu``) for an FMU without the ports of the unit
    the vehicle puts there (or, for an instance beside the vehicle, of the unit its model identifier names)."""
    for name, slave in sim.slaves.items():
        model = slave.model
        problems = model_problems(model, vehicle.units.get(name, model.identifier))
        if problems:
            shown = "; ".join(problems[:3]) + (f"; and {len(problems) - 3} more" if len(problems) > 3 else "")
            raise ConfigError(f"instances.{name}.fmu", f"{model.path.name} (model {model.identifier}) lacks "
                                                      f"the ports the bogie systems need: {shown}")


def check_bogie_fmus_built(system) -> None:
    """Raise :class:`ConfigError` (key ``instances.<name>.fmu``) for a missing FMU that
    ``bogie-cosim build`` makes, with the command that builds it."""
    from bogie_fmu_base.build import FMUS

    for name, inst in system.instances.items():
        path = Path(inst.fmu)
        if path.suffix == ".fmu" and path.stem in FMUS and not path.is_file():
            kind = "native" if path.parent.name == "native" else "pythonfmu"
            raise ConfigError(f"instances.{name}.fmu",
                              f"FMU not found: {path}; build it: {rebuild_command(path.parent, kind)}")
