"""The core's monolithic model of a scenario, integrated at tight tolerance on the scenario's track.

The yardstick of the coupling schemes (docs/coupling.md, "Accuracy against the monolithic
reference"): the same parameter object as the FMUs (:mod:`bogie_cosim.scenario.core_model`),
the same track file (a generated irregularity read back from the CSV that the native FMUs are
given, :func:`~bogie_cosim.scenario.native_tracks.cached_track_file`), the same initial state
and speed, integrated in one piece by :func:`bogie_core.monolithic.simulate` with the located
extrema of H, so max |H| is the signal's maximum. The wheelsets' saturated creep
(``creep_model``) and profile contact (``contact_model = "profile"``) are the reference's too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bogie_core.monolithic import TimeResponse, simulate
from bogie_core.multibody import Model
from bogie_core.track import Track, read_track_csv

from ..scenario.core_model import core_model, creep_saturation, profile_law, start_values
from ..scenario.end_state import STATE_OUTPUTS
from ..scenario.load import Scenario
from ..scenario.native_tracks import cached_track_file
from ..scenario.vehicle import WHEELSET

#: solve_ivp tolerances of the reference (relative, absolute in m and rad).
RTOL, ATOL = 1e-10, 1e-13
#: The initial-state parameters of every unit at their defaults (bogie_fmu_base.unit_slave.initial_state_parameters).
INITIAL_STATE = dict.fromkeys(STATE_OUTPUTS, 0.0)


@dataclass
class Reference:
    """The monolithic response and max |H| per axle (kN), front axle first (summary.json's ``axles``)."""

    response: TimeResponse
    model: Model
    axles: list[str]
    max_abs_H_kN: list[float]
    wall_s: float


def scenario_model(scenario: Scenario) -> Model:
    """The core model of the scenario's vehicle (a bogie, or a locomotive with its car body)."""
    return core_model(scenario.vehicle)


def scenario_track(scenario: Scenario) -> Track:
    """The track the scenario's WheelRail units run on: its file, or the generated irregularity's file."""
    params = scenario.track or {}
    if params.get("track_file"):
        return read_track_csv(params["track_file"])
    if params.get("irregularity"):
        return read_track_csv(str(cached_track_file(params)))
    return Track()


def initial_state(scenario: Scenario, model: Model) -> tuple[dict[str, float], dict[str, float]]:
    """(q0, q̇0) by coordinate name from the instances' y0, psi0, vy0, vpsi0 (instance = body name).

    Only a wheelset's reference point is its body's; any other instance with a non-zero
    initial state is refused rather than guessed."""
    q0, qd0 = {}, {}
    bodies = {name.split(".")[0] for name in model.dof_names}
    for name in scenario.system.instances:
        values = start_values(scenario, name, INITIAL_STATE)
        if not any(float(values[k]) for k in INITIAL_STATE):
            continue
        if name not in bodies or name not in scenario.vehicle.of(WHEELSET):
            raise ValueError(f"instance {name}: a non-zero initial state is supported on wheelsets only")
        q0 |= {f"{name}.y": float(values["y0"]), f"{name}.psi": float(values["psi0"])}
        qd0 |= {f"{name}.y": float(values["vy0"]), f"{name}.psi": float(values["vpsi0"])}
    return q0, qd0


def monolithic_reference(scenario: Scenario, dt_out: float = 0.01, rtol: float = RTOL, atol: float = ATOL) -> Reference:
    """Integrate the scenario's monolithic model from its start to its stop time at constant speed."""
    import time

    model = scenario_model(scenario)
    system = scenario.system
    if scenario.speed_ms is None:
        raise ValueError(f"{scenario.path}: the monolithic reference needs a constant speed.kmh")
    q0, qd0 = initial_state(scenario, model)
    t0 = time.perf_counter()
    r = simulate(model, float(scenario.speed_ms), system.stop - system.start, dt_out, q0=q0, qd0=qd0,
                 track=scenario_track(scenario), rtol=rtol, atol=atol, extrema=True,
                 saturation=creep_saturation(scenario), profile=profile_law(scenario))
    wall = time.perf_counter() - t0
    order = np.argsort([-model.body(c).x for c in r.contacts], kind="stable")
    return Reference(r, model, [r.contacts[k] for k in order], [float(r.H_peak[k]) / 1e3 for k in order], wall)


def relative_errors(peaks_kN: list[float], reference: Reference) -> list[float]:
    """Per-axle relative error (%) of co-simulated max |H| (summary.json order) against the reference."""
    return [100.0 * (a / b - 1.0) for a, b in zip(peaks_kN, reference.max_abs_H_kN)]


def state_errors(t: np.ndarray, states: np.ndarray, reference: Reference) -> dict[str, float]:
    """{coordinate: max |co-simulated − monolithic| over the common samples / the monolithic range} of the
    states [q, q̇] sampled at the times ``t`` (s) (core order, as :func:`~bogie_cosim.analysis.verify.cosim_response`
    gives them), for the positions q; a coordinate that does not move has range 1."""
    r = reference.response
    ref = np.column_stack([np.interp(t, r.t, column) for column in r.state().T])
    n = reference.model.n
    spread = np.ptp(ref[:, :n], axis=0)
    spread[spread == 0] = 1.0
    worst = np.max(np.abs(states[:, :n] - ref[:, :n]), axis=0) / spread
    return dict(zip(reference.model.dof_names, worst.tolist()))
