"""The reported peaks do not move with the macro step (issue 15, fmus/README.md "In-step extrema").

The paper bogie (configuration 5) at 200 km/h on a generated DB-high track (seed 1,
no initial disturbance): max |H| per axle, the 2 m sliding mean (EN 14363 ΣY_2m),
the frame, wheelset and drive maxima at macro steps of 2, 5 and 10 ms agree with a
0.5 ms run within 1 %. Before the units reported their in-step extremes, the
maxima were taken over macro-step samples: at 5 ms max |H| read low by 8.2 % (front)
and 4.9 % (rear), the 2 m mean at 10 ms by 2.0 % and 2.5 % (3 s runs).

3 s of running (167 m): the track's 10 m fade-in and many peaks of the 1–80 m waves.
"""

from __future__ import annotations

import pytest

from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario

STOP = 3.0
REFERENCE_STEP = 0.5e-3
STEPS = (2e-3, 5e-3, 10e-3)
REL_TOL = 0.01
#: summary entries compared (lists are per axle)
METRICS = ("max_abs_track_shift_force_kN", "track_shift_force_2m_max_kN", "max_abs_wheelset_lateral_mm",
           "max_abs_frame_lateral_mm", "max_abs_drive_relative_mm")


def summary_at(scenarios, fmu_dir, step: float) -> dict:
    scenario = load_scenario(scenarios / "paper_bogie.toml", [], fmu_dir=fmu_dir, changes={
        "simulation.step": step, "simulation.stop": STOP, "track.irregularity": "DB-high", "track.seed": 1,
        "instances.wheelset_front.parameters.y0": 0.0})
    _, summary, _ = run_scenario(scenario, None, progress=False)
    assert summary["status"] == "ok"
    return summary


@pytest.fixture(scope="module")
def reference(scenarios, fmu_dir) -> dict:
    return summary_at(scenarios, fmu_dir, REFERENCE_STEP)


def as_list(value) -> list[float]:
    return list(value) if isinstance(value, list) else [value]


@pytest.mark.parametrize("step", STEPS)
def test_peaks_agree_with_a_fine_step(scenarios, fmu_dir, reference, step):
    summary = summary_at(scenarios, fmu_dir, step)
    errors = {}
    for key in METRICS:
        for k, (a, ref) in enumerate(zip(as_list(summary[key]), as_list(reference[key]))):
            errors[f"{key}[{k}]"] = a / ref - 1.0
    worst = max(errors, key=lambda k: abs(errors[k]))
    assert abs(errors[worst]) <= REL_TOL, (
        f"h = {step * 1e3:g} ms: {worst} off by {100 * errors[worst]:+.2f} % of the 0.5 ms run; "
        + ", ".join(f"{k} {100 * e:+.2f} %" for k, e in errors.items()))
