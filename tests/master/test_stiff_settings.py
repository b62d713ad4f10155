"""The implicit settings docs/coupling.md ("Settings for the stiff scenarios") gives for the stiff scenarios
stay within 1 % on max |H| per axle against a tight reference: Gauss–Seidel at 0.5 ms of the same
FMUs on DB-high (seed 1) at 200 km/h, the physical drives at h = 0.1 m, at c_y = 0 (the c_y studies' low end,
where a 10 ms step is 2–8 % off). Slow (a 0.5 ms locomotive run).
"""

from __future__ import annotations

import pytest

from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario

TOL = 0.01
STOP = 3.0  # the 10 ms errors build up over the run (1.5 s: under 1 %)
TRACK = {"track.irregularity": "DB-high", "track.seed": 1, "speed.kmh": 200.0, "simulation.stop": STOP}
PHYSICAL = {"drives.drive_front.h": 0.1, "drives.drive_rear.h": 0.1, "instances.wheelset_front.parameters.y0": 0.0}


def _peaks(path, fmu_dir, changes: dict) -> list[float]:
    _, summary, _ = run_scenario(load_scenario(path, [], fmu_dir=fmu_dir, changes={**TRACK, **changes}), None,
                                 progress=False)
    return list(summary["max_abs_track_shift_force_kN"])


@pytest.mark.slow
@pytest.mark.parametrize("name,extra,block", [
    ("physical_drive_B", {**PHYSICAL, "drives.drive_front.c_y": 0.0, "drives.drive_rear.c_y": 0.0},
     ["drive_*", "frame"]),
    # the low end of the c_y studies: the hardest case at 10 ms
    ("locomotive1", {"parameters.c_y": 0.0}, ["drive_*", "frame_*"]),
])
def test_implicit_hermite_at_5_ms_keeps_max_H_within_one_percent(scenarios, fmu_dir, name, extra, block):
    path = scenarios / f"{name}.toml"
    setting = {"simulation.algorithm": "implicit-hermite", "simulation.step": 0.005,
               "simulation.implicit_block": block}
    got = _peaks(path, fmu_dir, {**extra, **setting})
    ref = _peaks(path, fmu_dir, {**extra, "simulation.algorithm": "gauss-seidel", "simulation.step": 0.0005})
    worst = max(abs(a / b - 1) for a, b in zip(got, ref))
    assert worst < TOL, f"{name}: max |H| {100 * worst:.2f} % off the 0.5 ms reference"
