"""Short points go several to a task: every point still gives one row, and a point that kills its
worker inside a chunk fails alone while the other points of its chunk run again and give theirs."""

from __future__ import annotations

import json
import os

import numpy as np

from bogie_cosim.sweep.backends import LocalProcesses
from bogie_cosim.sweep.definition import load_sweep
from bogie_cosim.sweep.engine import SweepRunner
from bogie_cosim.sweep.results import read_results
from bogie_cosim.sweep.worker import PointTask, run_point

from .conftest import FRONT

F_Y = [float(f) for f in np.round(np.linspace(1.5, 6.2, 48), 4)]
DEADLY = F_Y[30]


def crashing_run_point(task: PointTask) -> dict:
    """run_point, but the process dies at f_y = DEADLY (as if an FMU crashed it)."""
    if task.changes.get(FRONT) == DEADLY and not task.probe:
        os._exit(3)
    return run_point(task)


def run(sweep, out, fmu_dir, fn):
    backend = LocalProcesses(2, fn=fn)
    try:
        return SweepRunner(sweep, out, fmu_dir, progress=False).run(plot=False, backend=backend)
    finally:
        backend.close()


def test_short_points_go_several_to_a_task_and_each_gives_one_row(write_sweep, native_dir, tmp_path):
    sweep = load_sweep(write_sweep([{"path": FRONT, "values": F_Y}], stop=0.02, metrics=["max_abs_frame_lateral_mm"]))
    outcome = run(sweep, tmp_path, native_dir, run_point)
    rows = read_results(tmp_path / "results.csv")[1]
    assert sorted(r["point_id"] for r in rows) == sorted(p.id for p in sweep.points())  # each point once
    assert outcome.ok == len(F_Y) and all(r["max_abs_frame_lateral_mm"] > 0 for r in rows)
    tasks = json.loads((tmp_path / "sweep.json").read_text())["runs"][-1]["tasks"]
    assert tasks <= len(F_Y) // 2, tasks  # a point of 0.02 s takes milliseconds: chunks of several


def test_a_point_that_kills_its_worker_in_a_chunk_fails_alone(write_sweep, native_dir, tmp_path):
    sweep = load_sweep(write_sweep([{"path": FRONT, "values": F_Y}], stop=0.02, metrics=["max_abs_frame_lateral_mm"]))
    outcome = run(sweep, tmp_path, native_dir, crashing_run_point)
    rows = read_results(tmp_path / "results.csv")[1]
    assert sorted(r["point_id"] for r in rows) == sorted(p.id for p in sweep.points())  # each point once
    assert outcome.computed == len(F_Y) and outcome.failed == 1
    failed = [r for r in rows if r["status"] != "ok"]
    assert [r[FRONT] for r in failed] == [DEADLY] and "died running this point alone" in failed[0]["error"]
