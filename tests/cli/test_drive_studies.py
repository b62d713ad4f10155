"""The drive studies: the stand-in track, a short time sweep, and (slow) the co-simulation on track
against the monolithic reference and the step-size study's stability limits."""

import csv
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import quad

from bogie_core.bogie import bogie_model
from bogie_core.monolithic import simulate
from bogie_core.parameters import DRIVE_PRESETS, BogieParams
from bogie_core.track import read_track_csv
from bogie_cosim.cli import main
from bogie_cosim.studies.drive_common import run_case
from bogie_cosim.studies.drive_step import step_study
from bogie_cosim.studies.drive_track import db_high_psd, stand_in_track, sum_of_cosines


def test_stand_in_track_has_the_psd_variance():
    """Away from the tapers the sample's variance is ∫S dΩ over the 1–80 m band (within 15 %:
    one sample), and the tapered ends start and stop at zero."""
    s, y = sum_of_cosines(3000.0, seed=4)
    var, _ = quad(db_high_psd, 2 * np.pi / 80, 2 * np.pi / 1, limit=200)
    inner = y[(s > 20) & (s < 2980)]
    assert np.var(inner) == pytest.approx(var, rel=0.15)
    assert y[0] == 0.0 and abs(y[-1]) < 1e-12
    _, y2 = sum_of_cosines(3000.0, seed=4)
    np.testing.assert_array_equal(y, y2)


def test_short_cy_sweep_on_ideal_track(tmp_path, scenarios, fmu_dir, capsys):
    argv = ["drive-study", "cy", "--drive", "A", "--values", "10000", "40000", "--stop", "1", "--ideal-track",
            "--scenarios", str(scenarios), "--fmu-dir", str(fmu_dir), "--out", str(tmp_path), "--quiet"]
    assert main(argv) == 0
    rows = list(csv.DictReader((tmp_path / "drive_c_y_A.csv").read_text().splitlines()))
    assert [float(r["c_y_N_s_per_m"]) for r in rows] == [10000.0, 40000.0]
    assert all(r["status"] == "ok" and float(r["H_front_kN"]) > 0.5 for r in rows)
    assert float(rows[0]["xi_y"]) < float(rows[1]["xi_y"])
    assert (tmp_path / "drive_c_y_A.png").is_file()


@pytest.mark.slow
def test_cosim_on_track_equals_monolithic(tmp_path, scenarios, fmu_dir):
    """Drive A, h = 0.1 m, 200 km/h, 3 s on the stand-in track: max |H| per axle within 0.2 %."""
    track = stand_in_track(tmp_path / "track.csv", 200.0, 3.0)
    d = replace(DRIVE_PRESETS["A"], h=0.1)
    changes = {"speed.kmh": 200.0, "simulation.stop": 3.0, "instances.wheelset_front.parameters.y0": 0.0,
               "parameters.track_file": str(track), "drives.drive_front.h": 0.1, "drives.drive_rear.h": 0.1}
    _, mem = run_case(scenarios / "physical_drive_A.toml", changes, fmu_dir, memory=True)
    ref = simulate(bogie_model(BogieParams(), "flexible", d, d), 200 / 3.6, 3.0, 0.01,
                   track=read_track_csv(str(track)), rtol=1e-8, atol=1e-11)
    for k, w in enumerate(("wheelset_front", "wheelset_rear")):
        got, exp = np.abs(mem[f"{w}.H"]).max(), np.abs(ref.H[:, k]).max()
        assert got == pytest.approx(exp, rel=2e-3)


@pytest.mark.slow
def test_step_study_limits(scenarios, fmu_dir):
    """The measured stability limits that set the physical scenarios' 2 ms (docs/drive.md §3)."""
    cases = step_study("A", scenarios / "physical_drive_A.toml", fmu_dir, steps=(0.002, 0.005))
    by = {(c.algorithm, c.order, c.step_s): c for c in cases}
    assert all(by[(a, o, 0.002)].accurate for a, o in (("gauss-seidel", "default"), ("gauss-seidel", "drives-first"),
                                                       ("jacobi", "default")))
    assert not by[("gauss-seidel", "default", 0.005)].stable and not by[("jacobi", "default", 0.005)].stable
