"""Never lose finished work: a runner killed midway resumes without recomputing or losing rows;
mistakes in the definition stop the sweep before any point runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from bogie_cosim.cli import main
from bogie_cosim.sweep.definition import load_sweep
from bogie_cosim.sweep.results import read_results

from .conftest import FRONT


def _data_rows(path) -> int:
    try:
        return max(0, path.read_text().count("\n") - 1)
    except FileNotFoundError:
        return 0


def test_killed_runner_resumes_without_recomputing_or_losing_rows(write_sweep, fmu_dir, tmp_path):
    sweep = write_sweep([{"path": FRONT, "values": [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0]}], stop=0.2)
    out = tmp_path / "out"
    results = out / "results.csv"
    argv = [sys.executable, "-m", "bogie_cosim.cli", "sweep", str(sweep), "--out", str(out), "--workers", "1",
            "--fmu-dir", str(fmu_dir), "--quiet", "--no-plots"]
    proc = subprocess.Popen(argv, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    try:
        while _data_rows(results) < 2:
            assert proc.poll() is None, proc.stderr.read().decode()
            assert time.monotonic() < deadline, "no rows within 120 s"
            time.sleep(0.02)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the runner and its worker process
        proc.wait()
    before = results.read_text()
    rows_before = read_results(results)[1]
    assert 2 <= len(rows_before) < 10, "the runner must be killed midway"
    assert json.loads((out / "sweep.json").read_text())["status"] == "running"
    with open(results, "a") as fh:  # what a kill during a write leaves at worst: a torn last line
        fh.write(rows_before[0]["point_id"] + ",0,1.5,ok,,31")
    code = main(["sweep", str(sweep), "--out", str(out), "--resume", "--workers", "1", "--fmu-dir", str(fmu_dir),
                 "--quiet", "--no-plots"])
    assert code == 0
    after = results.read_text()
    assert after.startswith(before)  # the finished rows are kept byte for byte, not recomputed
    rows = read_results(results)[1]
    ids = [p.id for p in load_sweep(sweep).points()]
    assert sorted(r["point_id"] for r in rows) == sorted(ids) and len(rows) == 10  # none lost, none twice
    assert all(r["status"] == "ok" for r in rows)
    runs = json.loads((out / "sweep.json").read_text())["runs"]
    assert runs[-1]["skipped"] == len(rows_before) and runs[-1]["computed"] == 10 - len(rows_before)
    assert json.loads((out / "sweep.json").read_text())["status"] == "complete"
    # a second resume has nothing left to compute
    assert main(["sweep", str(sweep), "--out", str(out), "--resume", "--fmu-dir", str(fmu_dir), "--quiet",
                 "--no-plots"]) == 0
    assert json.loads((out / "sweep.json").read_text())["runs"][-1]["computed"] == 0
    assert results.read_text() == after


def test_unknown_parameter_stops_the_sweep_before_any_point(write_sweep, fmu_dir, tmp_path, capsys):
    sweep = write_sweep([{"path": "instances.drive_front.parameters.f_yy", "values": [2.0, 3.0]}], stop=0.05)
    code = main(["sweep", str(sweep), "--out", str(tmp_path / "out"), "--workers", "1", "--fmu-dir", str(fmu_dir),
                 "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "sweep point 0 (instances.drive_front.parameters.f_yy=2.0)" in err and "did you mean 'f_y'?" in err
    assert not (tmp_path / "out" / "results.csv").exists()


def test_unknown_metric_is_an_error_only_after_no_point_provided_it(write_sweep, fmu_dir, tmp_path, capsys):
    sweep = write_sweep([{"path": "speed.kmh", "values": [200.0]}], stop=0.05,
                        metrics=["max_abs_frame_lateral_m", "linear_critical_speed_kmh"])
    out = tmp_path / "out"
    code = main(["sweep", str(sweep), "--out", str(out), "--workers", "1", "--fmu-dir", str(fmu_dir), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2
    assert "warning: metric 'max_abs_frame_lateral_m' is not in the first point's summary" in err
    assert ("metrics.collect: no point's summary has 'max_abs_frame_lateral_m'; did you mean "
            "'max_abs_frame_lateral_mm'?") in err
    rows = read_results(out / "results.csv")[1]  # the results are kept
    assert len(rows) == 1 and rows[0]["status"] == "ok" and rows[0]["linear_critical_speed_kmh"] > 0
