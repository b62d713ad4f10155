"""The co-simulated paper bogie with ``contact_model = "profile"`` on both WheelRail units (S1002 on
60E1 1:40, Polach) against the monolithic profile model of the same parameters (docs/contact.md §8):
max |H| per axle within 1 % on DB-high at 200 km/h, the hunting decay rate within 0.005 1/s below
the critical speed; and the peaks' independence of the macro step."""

from __future__ import annotations

import numpy as np
import pytest

from bogie_core.decay import envelope_decay_rate
from bogie_core.monolithic import simulate
from bogie_core.parameters import BogieParams
from bogie_core.saturation import MU
from bogie_core.wheelrail.geometry import Track
from bogie_core.wheelrail.profiles import rail_60e1, s1002
from bogie_core.wheelrail.wheelset import ProfileContactLaw
from bogie_cosim.analysis.monolithic_reference import initial_state, scenario_model, scenario_track
from bogie_cosim.analysis.verify import cosim_response
from bogie_cosim.cli import main
from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario

P = BogieParams()
PROFILE = {"parameters.contact_model": "profile"}  # the WheelRail units' parameter (the others lack it)
STOP = 3.0


@pytest.fixture(scope="module")
def law() -> ProfileContactLaw:
    """The law the WheelRail FMU builds from its defaults (S1002, 60E1, 1:40, 1435/1360 mm, Polach, mu)."""
    return ProfileContactLaw.from_track(Track(s1002(), rail_60e1(), 1.435, 1.360, 1.0 / 40.0, P.r_0), P.P_0,
                                        creep="polach", mu=MU)


def _reference(scenario, law, dt_out: float = 0.005):
    model = scenario_model(scenario)
    q0, qd0 = initial_state(scenario, model)
    r = simulate(model, float(scenario.speed_ms), STOP, dt_out, q0=q0, qd0=qd0, track=scenario_track(scenario),
                 rtol=1e-8, atol=1e-11, extrema=True, profile=law)
    return model, r


def test_cosimulated_profile_bogie_max_H_matches_the_monolithic_model(scenarios, fmu_dir, law):
    changes = {**PROFILE, "track.irregularity": "DB-high", "track.seed": 1, "speed.kmh": 200.0,
               "simulation.stop": STOP}
    scenario = load_scenario(scenarios / "paper_bogie.toml", [], fmu_dir=fmu_dir, changes=changes)
    _, summary, _ = run_scenario(scenario, None, progress=False)
    assert summary.get("status", "ok") == "ok", summary.get("status")
    got = summary["max_abs_track_shift_force_kN"]
    model, r = _reference(scenario, law)
    order = np.argsort([-model.body(c).x for c in r.contacts], kind="stable")  # front axle first
    ref = [float(r.H_peak[k]) / 1e3 for k in order]
    assert max(ref) > 20.0  # a run with real guidance forces
    for a, b in zip(got, ref):
        assert a == pytest.approx(b, rel=0.01)


def test_cosimulated_profile_bogie_decays_at_the_monolithic_rate(scenarios, fmu_dir, law):
    """150 km/h on ideal track after 3 mm on the front wheelset: below the profile model's critical speed."""
    changes = {**PROFILE, "speed.kmh": 150.0, "simulation.stop": STOP, "instances.wheelset_front.parameters.y0": 3e-3}
    scenario = load_scenario(scenarios / "paper_bogie.toml", [], fmu_dir=fmu_dir, changes=changes)
    cosim = cosim_response(scenario)
    model, r = _reference(scenario, law)
    k = model.dof_names.index("wheelset_front.y")
    rate = envelope_decay_rate(cosim.t, cosim.states[:, k], t0=0.3)
    ref = envelope_decay_rate(r.t, r.coordinate("wheelset_front.y"), t0=0.3)
    assert ref < -0.1  # decaying
    assert rate == pytest.approx(ref, abs=0.005)


@pytest.fixture(scope="module")
def fine_run(scenarios, fmu_dir) -> dict:
    return _db_high_summary(scenarios, fmu_dir, 0.5e-3)


def _db_high_summary(scenarios, fmu_dir, step: float) -> dict:
    changes = {**PROFILE, "simulation.step": step, "simulation.stop": STOP, "track.irregularity": "DB-high",
               "track.seed": 1, "instances.wheelset_front.parameters.y0": 0.0}
    _, summary, _ = run_scenario(load_scenario(scenarios / "paper_bogie.toml", [], fmu_dir=fmu_dir, changes=changes),
                                 None, progress=False)
    assert summary["status"] == "ok"
    return summary


@pytest.mark.parametrize("step,mean_tol", [(2e-3, 0.01), (5e-3, 0.01), (10e-3, 0.015)])
def test_profile_peaks_do_not_move_with_the_macro_step(scenarios, fmu_dir, fine_run, step, mean_tol):
    """The step-independence guarantee of tests/fmu/test_step_independence.py with profiles: max |H| per
    axle at 2, 5 and 10 ms within 1 % of a 0.5 ms run (measured: at most 0.7 %); the 2 m mean within
    1 % at 2 and 5 ms, 1.5 % at 10 ms (measured −0.11/−0.17 %, −0.31/−0.40 %, −1.00/−0.90 %; the
    conicity unit keeps it within 1 % here)."""
    got = _db_high_summary(scenarios, fmu_dir, step)
    for key, tol in (("max_abs_track_shift_force_kN", 0.01), ("track_shift_force_2m_max_kN", mean_tol)):
        for a, b in zip(got[key], fine_run[key]):
            assert a == pytest.approx(b, rel=tol), key


@pytest.mark.parametrize("sets,key,fragment", [
    (['parameters.contact_model="bogus"'], "parameters.contact_model",
     "contact_model = 'bogus': expected 'conicity' or 'profile'"),
    (['parameters.contact_model="profile"', 'parameters.wheel_profile="missing.csv"'], "parameters.wheel_profile",
     "missing.csv': expected a usable wheel profile ("),  # the path made absolute against the current folder
    (['parameters.contact_model="profile"', 'parameters.profile_creep="fastsim"'], "parameters.profile_creep",
     "profile_creep = 'fastsim': expected 'linear' or 'polach'"),
])
def test_bad_profile_parameters_are_one_line_exit_2(scenarios, fmu_dir, tmp_path, capsys, sets, key, fragment):
    args = ["run", str(scenarios / "paper_bogie.toml"), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir),
            "--quiet", "--no-plots", "--stop", "0.02"]
    for item in sets:
        args += ["--set", item]
    code = main(args)
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"bogie-cosim: error: {key}: "), err
    assert fragment in err, err
