"""The locomotive scenarios (``scenarios/locomotive*.toml``) against the core's monolithic assembly.

:func:`locomotive_of` rebuilds :func:`bogie_core.locomotive.locomotive_model`
from the parameter values the master sets on the 15 FMUs, so the co-simulation
and the eigenvalues use one parameter object; :func:`hunting_mode` is the mode
whose decay rate the verification compares (the least-damped oscillatory mode
below 5 Hz: the drives' rubber-joint modes near 60 Hz are lightly damped too).
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any

from bogie_core.linear import Mode, least_damped_oscillatory
from bogie_core.locomotive import (
    CARBODY,
    CarBodyParams,
    Locomotive,
    frame_name,
    locomotive_model,
    lumped_frame,
)
from bogie_core.multibody import Model
from bogie_core.parameters import BogieParams, PhysicalDrive
from orchestrator.execution import Simulation

from .scenario import Scenario
from .verify import _drive, _values, cosim_response, linear_growth_rate

_BOGIE_FIELDS = {f.name for f in fields(BogieParams)}
_CARBODY_FIELDS = [f.name for f in fields(CarBodyParams)]
#: Hunting is looked for below this frequency, Hz.
HUNTING_MAX_HZ = 5.0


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
    values = {name: _values(sim, name) for name in sim.slaves}
    frames = [frame_name(j) for j in (1, 2)]
    n = int(values[frames[0]]["n_axles"])
    x_axles = tuple(float(values[frames[0]][f"x_axle{i}"]) for i in range(1, n + 1))
    for f in frames[1:]:
        other = tuple(float(values[f][f"x_axle{i}"]) for i in range(1, int(values[f]["n_axles"]) + 1))
        if other != x_axles:
            raise ValueError(f"{f} has axles at {other} m, {frames[0]} at {x_axles} m: the bogies must be equal")
    wheelsets = [f"wheelset_{k}" for k in range(1, 2 * n + 1)]
    p = BogieParams(**_common(values, [*wheelsets, *frames]))
    carbody = CarBodyParams(**{k: float(values[CARBODY][k]) for k in _CARBODY_FIELDS})
    loco = Locomotive(p, x_axles, carbody,
                      tuple(_drive(values[f"drive_{k}"]) if f"drive_{k}" in values else None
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


def rigid_drive_changes(scenario: Scenario) -> dict[str, float]:
    """Frame parameter changes that lump the scenario's rigid (h = 0) drives into the frames.

    The non-elastic connection (MODEL.md §5b, h = 0) has no drive body: like
    configuration 2, the drive's mass and inertia join the frame
    (:func:`bogie_core.locomotive.lumped_frame`); the DriveUnit then only
    carries the hollow-shaft coupling. Empty if no drive is rigid.
    """
    with Simulation(scenario.system) as sim:
        loco = locomotive_params_of(sim)
    changes: dict[str, float] = {}
    for j in (1, 2):
        drives = loco.bogie_drives(j)
        if any(isinstance(d, PhysicalDrive) and d.rigid for d in drives):
            rf = lumped_frame(loco.bogie, loco.x_axles, drives)
            changes |= {f"instances.{frame_name(j)}.parameters.m_f": rf.mass,
                        f"instances.{frame_name(j)}.parameters.I_f": rf.inertia,
                        f"instances.{frame_name(j)}.parameters.x_cm": rf.x_cm}
    return changes


def hunting_mode(model: Model, v: float) -> Mode:
    """The least-damped oscillatory mode below :data:`HUNTING_MAX_HZ` at v (m/s)."""
    return least_damped_oscillatory(model, v, f_max_hz=HUNTING_MAX_HZ)


def decay_rate(scenario: Scenario, t0: float = 1.0, model: Model | None = None) -> tuple[float, Mode]:
    """(co-simulated growth rate of the hunting mode, 1/s; the monolithic model's hunting mode).

    Modal projection of the co-simulated states onto the left eigenvector of
    the hunting mode of ``model`` (default :func:`locomotive_of` the scenario;
    :func:`bogie_core.decay.modal_decay_rate`), fitted from t0 (s) on ideal
    track until a wheelset nears its flange (:func:`~bogie_cosim.verify.linear_growth_rate`).
    """
    r = cosim_response(scenario, model or locomotive_of)
    mode = hunting_mode(r.model, r.speed)
    return linear_growth_rate(r, mode, t0), mode
