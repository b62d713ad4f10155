"""A forked sweep worker inherits the runner's cached simulation and extracted FMUs (a process
that ran points itself, as a study does, then starts workers): it must neither reuse nor remove
them. Before, the workers' exit removed the runner's extracted folders, and the runner's next
instantiation from its kept FMUs failed ("Cannot find shared library")."""

from __future__ import annotations

import os

from bogie_cosim.sweep import worker
from bogie_cosim.sweep.backends import LocalProcesses
from bogie_cosim.sweep.definition import load_sweep
from bogie_cosim.sweep.engine import SweepRunner
from bogie_cosim.sweep.worker import PointTask, run_point
from orchestrator.slave import EXTRACTED

from .conftest import FRONT


def test_the_runners_extracted_fmus_survive_its_workers(write_sweep, scenarios, native_dir, tmp_path):
    task = PointTask("a", str(scenarios / "paper_bogie.toml"), str(native_dir), {"simulation.stop": 0.02},
                     ("max_abs_frame_lateral_mm",))
    try:
        assert run_point(task)["status"] == "ok"  # this process extracts and keeps the FMUs
        mine = sorted(EXTRACTED)
        assert mine and all(os.path.isdir(d) for d in mine)
        sweep = load_sweep(write_sweep([{"path": FRONT, "values": [2.0, 3.0]}], stop=0.02))
        backend = LocalProcesses(1)
        try:
            outcome = SweepRunner(sweep, tmp_path / "out", native_dir, progress=False).run(plot=False, backend=backend)
        finally:
            backend.close()  # the worker exits and removes what it extracted itself
        assert outcome.ok == 2
        assert all(os.path.isdir(d) for d in mine)
        worker.drop_cached()  # a new structure: fresh instances from the FMUs this process kept
        again = run_point(PointTask("b", task.scenario, task.fmu_dir, {**task.changes, FRONT: 2.5}, task.metrics))
        assert again["status"] == "ok", again["error"]
        assert again["loads"] >= 2 and not again["reused"]
    finally:
        worker.drop_cached(models=True)
