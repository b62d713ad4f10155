"""A point that kills its worker process is identified, recorded as failed, and the sweep completes."""

from __future__ import annotations

import os

from bogie_cosim.sweep.backends import LocalProcesses
from bogie_cosim.sweep.definition import load_sweep
from bogie_cosim.sweep.engine import SweepRunner
from bogie_cosim.sweep.results import read_results
from bogie_cosim.sweep.worker import PointTask, run_point

from .conftest import FRONT

DEADLY = 2.5


def crashing_run_point(task: PointTask) -> dict:
    """run_point, but the process dies at f_y = 2.5 Hz (as if an FMU crashed the process)."""
    if task.changes.get(FRONT) == DEADLY and not task.probe:
        os._exit(3)
    return run_point(task)


def test_a_point_that_kills_its_worker_fails_alone(write_sweep, fmu_dir, tmp_path):
    sweep = load_sweep(write_sweep([{"path": FRONT, "values": [2.0, DEADLY, 3.0, 3.5]}], stop=0.05))
    backend = LocalProcesses(2, fn=crashing_run_point)
    try:
        outcome = SweepRunner(sweep, tmp_path, fmu_dir, progress=False).run(plot=False, backend=backend)
    finally:
        backend.close()
    rows = {r[FRONT]: r for r in read_results(tmp_path / "results.csv")[1]}
    assert sorted(rows) == [2.0, DEADLY, 3.0, 3.5] and outcome.computed == 4
    assert rows[DEADLY]["status"] == "failed" and "died running this point alone" in rows[DEADLY]["error"]
    assert all(rows[f]["status"] == "ok" for f in (2.0, 3.0, 3.5))  # the others, lost with it, ran again
