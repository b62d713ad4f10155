"""The core model of a scenario, rebuilt from the parameter values the master sets on its FMUs.

:func:`bogie_of` (a bogie scenario) and :func:`locomotive_of` (a locomotive scenario) build
the monolithic :mod:`bogie_core` model from the FMUs' start values, so a co-simulation and
its eigenvalues use one parameter object. :func:`bogie_of_scenario` and
:func:`locomotive_of_scenario` build the same model without loading an FMU: the scenario's
values over the core's defaults of each unit (:func:`scenario_values`). The drives are read back with the core's own
constructor (:func:`bogie_core.parameters.drive_from_values`, the one the DriveUnit uses).
"""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path
from typing import Any

from bogie_core.bogie import RigidFrame, bogie_model
from bogie_core.locomotive import (
    CARBODY,
    CARBODY_FIELDS,
    CarBodyParams,
    Locomotive,
    carbody_parameter_defaults,
    frame_name,
    locomotive_model,
    lumped_frame,
)
from bogie_core.multibody import Model
from bogie_core.parameters import (
    BogieParams,
    ModalDrive,
    PhysicalDrive,
    drive_from_values,
    drive_parameter_defaults,
    frame_parameter_defaults,
    wheelset_parameter_defaults,
)
from orchestrator.execution import Simulation

from .load import Scenario

_BOGIE_FIELDS = {f.name for f in fields(BogieParams)}


def instance_values(sim: Simulation, instance: str) -> dict[str, Any]:
    """Every parameter of an instance at the value the master sets on it (name -> value)."""
    model = sim.slaves[instance].model
    return {name: sim.start_value(instance, name) for name in model.names("parameter")}


def instance_drive(values: dict[str, Any]) -> ModalDrive | PhysicalDrive:
    """The drive of a DriveUnit instance from its parameter values (:func:`instance_values`)."""
    return drive_from_values(values.get("parameterization", "modal"), values)


#: The core's defaults of each unit's parameters that the core model reads, by FMU name.
UNIT_DEFAULTS = {"WheelRail": wheelset_parameter_defaults, "BogieFrame": frame_parameter_defaults,
                 "DriveUnit": drive_parameter_defaults, "CarBody": carbody_parameter_defaults}

Values = dict[str, dict[str, Any]]


def simulation_values(sim: Simulation) -> Values:
    """instance -> every parameter at the value the master sets (the FMUs loaded)."""
    return {name: instance_values(sim, name) for name in sim.slaves}


def scenario_values(scenario: Scenario) -> Values:
    """instance -> the parameters of :data:`UNIT_DEFAULTS` at the values the master will set, without
    loading an FMU (:func:`start_values`; the unit is the FMU file's name, e.g. WheelRail.fmu)."""
    out = {}
    for name, inst in scenario.system.instances.items():
        unit = Path(inst.fmu).stem
        if unit not in UNIT_DEFAULTS:
            raise ValueError(f"instance {name}: FMU {inst.fmu} is none of {', '.join(UNIT_DEFAULTS)}; "
                             "the core model needs the project's units")
        out[name] = start_values(scenario, name, UNIT_DEFAULTS[unit]())
    return out


def bogie_of(sim: Simulation) -> Model:
    """The monolithic core model with the parameters the master sets on the scenario's FMUs.

    Expects the instance names of ``scenarios/systems/bogie*.toml``.
    """
    return bogie_from_values(simulation_values(sim))


def bogie_of_scenario(scenario: Scenario) -> Model:
    """:func:`bogie_of` from the scenario's start values, without loading an FMU."""
    return bogie_from_values(scenario_values(scenario))


def bogie_from_values(values: Values) -> Model:
    """The bogie's core model from its instances' parameter values (:func:`bogie_of`)."""
    wheel = values["wheelset_front"]
    frame = values["frame"]
    merged = {**{k: v for k, v in wheel.items() if k in _BOGIE_FIELDS},
              **{k: v for k, v in frame.items() if k in _BOGIE_FIELDS}}
    for key in _BOGIE_FIELDS & set(wheel) & set(frame):
        if float(wheel[key]) != float(frame[key]):
            raise ValueError(f"{key} differs between frame ({frame[key]}) and wheelset ({wheel[key]})")
    b = float(frame["x_axle1"])
    p = BogieParams(**{k: float(v) for k, v in merged.items()}, b=b)
    if "drive_front" in values:
        front, rear = (instance_drive(values[f"drive_{a}"]) for a in ("front", "rear"))
        # h = 0 drives are already lumped into the frame's parameters (bogie_cosim.scenario.drives)
        lumped = any(isinstance(d, PhysicalDrive) and d.rigid for d in (front, rear))
        body = RigidFrame(p.m_f, float(frame.get("x_cm", 0.0)), p.I_f) if lumped else None
        return bogie_model(p, "flexible", front, rear, frame=body)
    return bogie_model(p, "none")


def _common(values: dict[str, dict[str, Any]], names: list[str]) -> dict[str, float]:
    """BogieParams fields set on the instances ``names``; every instance must agree."""
    merged: dict[str, tuple[float, str]] = {}
    for name in names:
        for key, value in values[name].items():
            if key not in _BOGIE_FIELDS:
                continue
            if key in merged and merged[key][0] != float(value):
                raise ValueError(f"{key} differs between {merged[key][1]} ({merged[key][0]:g}) "
                                 f"and {name} ({float(value):g})")
            merged.setdefault(key, (float(value), name))
    return {k: v for k, (v, _) in merged.items()}


def locomotive_params_of(sim: Simulation) -> Locomotive:
    """The :class:`~bogie_core.locomotive.Locomotive` the master sets up on a locomotive scenario's FMUs.

    Expects the instance names of ``scenarios/systems/locomotive.toml``. The
    wheel–rail and frame instances must agree on every shared parameter, the
    two frames on their axle positions, and the wheelsets' positions must equal
    the pivots plus the frames' axle positions (the track delay).
    """
    return locomotive_params_from_values(simulation_values(sim))


def locomotive_params_from_values(values: Values) -> Locomotive:
    """:func:`locomotive_params_of` from the instances' parameter values."""
    frames = [frame_name(j) for j in (1, 2)]
    n = int(values[frames[0]]["n_axles"])
    x_axles = tuple(float(values[frames[0]][f"x_axle{i}"]) for i in range(1, n + 1))
    for f in frames[1:]:
        other = tuple(float(values[f][f"x_axle{i}"]) for i in range(1, int(values[f]["n_axles"]) + 1))
        if other != x_axles:
            raise ValueError(f"{f} has axles at {other} m, {frames[0]} at {x_axles} m: the bogies must be equal")
    wheelsets = [f"wheelset_{k}" for k in range(1, 2 * n + 1)]
    p = BogieParams(**_common(values, [*wheelsets, *frames]))
    carbody = CarBodyParams(**{k: float(values[CARBODY][k]) for k in CARBODY_FIELDS})
    loco = Locomotive(p, x_axles, carbody,
                      tuple(instance_drive(values[f"drive_{k}"]) if f"drive_{k}" in values else None
                            for k in range(1, 2 * n + 1)),
                      tuple(float(values[f].get("x_cm", 0.0)) for f in frames))
    for name, x in zip(wheelsets, loco.axle_positions()):
        if abs(float(values[name]["x"]) - x) > 1e-9:
            raise ValueError(f"{name}.x = {values[name]['x']} m, but the pivot and frame put its axle at {x:g} m")
    return loco


def locomotive_of(sim: Simulation) -> Model:
    """The monolithic model of a locomotive scenario, frame masses as the FMUs have them.

    A rigid (h = 0) drive must be lumped into its frame's parameters by the
    scenario (:func:`rigid_drive_changes`), so no lumping is added here.
    """
    return locomotive_model(locomotive_params_of(sim), lump=False)


def locomotive_of_scenario(scenario: Scenario) -> Model:
    """:func:`locomotive_of` from the scenario's start values, without loading an FMU."""
    return locomotive_model(locomotive_params_from_values(scenario_values(scenario)), lump=False)


def start_values(scenario: Scenario, instance: str, defaults: dict[str, Any]) -> dict[str, Any]:
    """The parameters ``defaults`` of ``instance`` at the values the master will set, without loading its FMU:
    the core's defaults of the unit, then the system's shared parameters the unit has, then the
    instance's own (the rule of :func:`orchestrator.wiring.start_values`)."""
    system = scenario.system
    values = dict(defaults)
    values.update({k: v for k, v in system.shared_parameters.items() if k in defaults})
    values.update({k: v for k, v in system.instances[instance].parameters.items() if k in defaults})
    return values


def rigid_drive_changes(scenario: Scenario) -> dict[str, float]:
    """Frame parameter changes that lump the scenario's rigid (h = 0) drives into the frames.

    The non-elastic connection (docs/model.md §5b, h = 0) has no drive body: like
    configuration 2, the drive's mass and inertia join the frame
    (:func:`bogie_core.locomotive.lumped_frame`); the DriveUnit then only
    carries the hollow-shaft coupling. Empty if no drive is rigid. The frames' and
    drives' values are the scenario's over the core's defaults of the units
    (:func:`start_values`; no FMU is loaded).
    """
    changes: dict[str, float] = {}
    instances = scenario.system.instances
    for j in (1, 2):
        frame = start_values(scenario, frame_name(j), frame_parameter_defaults())
        n = int(frame["n_axles"])
        names = [f"drive_{k}" for k in range((j - 1) * n + 1, j * n + 1)]
        drives = [instance_drive(start_values(scenario, d, drive_parameter_defaults())) if d in instances else None
                  for d in names]
        if any(isinstance(d, PhysicalDrive) and d.rigid for d in drives):
            p = BogieParams(m_f=float(frame["m_f"]), I_f=float(frame["I_f"]))
            rf = lumped_frame(p, [float(frame[f"x_axle{i}"]) for i in range(1, n + 1)], drives)
            changes |= {f"instances.{frame_name(j)}.parameters.m_f": rf.mass,
                        f"instances.{frame_name(j)}.parameters.I_f": rf.inertia,
                        f"instances.{frame_name(j)}.parameters.x_cm": rf.x_cm}
    return changes
