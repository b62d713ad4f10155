"""Step-size control on a bogie run: the physical drives A (h = 0.1 m) after a 1 mm displacement,
controlled from a 0.5 ms tick up to 8 ms, against the core's monolithic model: max |H| per axle
within 1 %, the steps recorded in summary.json, flange events left to the FMUs."""

import json

import pytest

from bogie_cosim.analysis.monolithic_reference import monolithic_reference, relative_errors
from bogie_cosim.cli import main
from bogie_cosim.scenario import load_scenario

SETS = ["drives.drive_front.h=0.1", "drives.drive_rear.h=0.1", "simulation.stop=0.4"]


def test_controlled_run_meets_one_percent_against_the_monolithic_model(fmu_dir, scenarios, tmp_path):
    path = scenarios / "physical_drive_A.toml"
    args = ["run", str(path), "--fmu-dir", str(fmu_dir), "--out", str(tmp_path), "--no-plots", "--quiet",
            "--step", "0.0005", "--tolerance", "5e-2", "--max-step", "0.008"]
    for s in SETS:
        args += ["--set", s]
    assert main(args) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    control = summary["step_control"]
    assert control["accepted"] == summary["macro_steps"] == sum(control["histogram"].values())
    assert control["max_step_s"] >= 0.002 > control["min_step_s"]  # grown from the tick to the scenario's 2 ms
    assert summary["end_time_s"] == pytest.approx(0.4)
    ref = monolithic_reference(load_scenario(path, SETS, fmu_dir=fmu_dir))
    errors = relative_errors(summary["max_abs_track_shift_force_kN"], ref)
    assert max(abs(e) for e in errors) < 1.0, errors
