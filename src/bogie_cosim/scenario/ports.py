"""The port set the bogie systems need from each of the four bogie FMUs.

An FMU whose model identifier is WheelRail, BogieFrame, DriveUnit or CarBody must have
every port of the corresponding core unit (:mod:`bogie_core.units`) as a Real (FMI 2.0)
or Float64 (FMI 3.0) with the right causality; the runner also reads the axle position ``x`` of a
WheelRail. A stale or foreign FMU under one of these names is refused before
the run instead of failing (or silently mis-wiring) later.
"""

from __future__ import annotations

from pathlib import Path

from bogie_core.units import CarBodyUnit, DriveUnitModel, FrameUnit, WheelsetUnit
from orchestrator.errors import ConfigError
from orchestrator.execution import Simulation
from orchestrator.vartypes import is_real

from ..output.fmu_builds import rebuild_command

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


def check_bogie_ports(sim: Simulation) -> None:
    """Raise :class:`ConfigError` (key ``instances.<name>.fmu``) for a bogie FMU without its ports."""
    for name, slave in sim.slaves.items():
        model = slave.model
        problems = missing_ports(model.variables, model.identifier)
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
