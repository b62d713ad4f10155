"""The runner reads its base scenarios' model descriptions and build records before its workers
fork: a forked worker's first point reads neither again (each did, about 25 ms per worker)."""

from __future__ import annotations

import pytest

from bogie_cosim.output import fmu_builds
from bogie_cosim.sweep.backends import START_METHOD, LocalProcesses
from bogie_cosim.sweep.definition import load_sweep
from bogie_cosim.sweep.engine import SweepRunner
from bogie_cosim.sweep.worker import PointTask, drop_cached, run_point
from orchestrator.slave import FmuDescription

from .conftest import FRONT

pytestmark = pytest.mark.skipif(START_METHOD != "fork", reason="only forked workers inherit the runner's reads")


def _refuse(*args, **kwargs):
    raise AssertionError("read again in the worker")


def first_point_without_reading(task: PointTask) -> dict:
    """In the worker: run the point with the description parser and the build check refused."""
    FmuDescription._parse = _refuse
    fmu_builds.recorded_build = _refuse
    try:
        return run_point(task)
    finally:
        drop_cached(models=True)


def test_a_forked_worker_reads_no_description_or_build_again(write_sweep, native_dir, tmp_path):
    sweep = load_sweep(write_sweep([{"path": FRONT, "values": [2.0]}], stop=0.02))
    runner = SweepRunner(sweep, tmp_path / "out", native_dir, progress=False)
    runner.read_fmus()
    backend = LocalProcesses(1, fn=first_point_without_reading)
    try:
        record = backend.result(backend.submit(runner.task(runner.points[0])))
    finally:
        backend.close()
    assert record["status"] == "ok", record["error"]
    assert record["loads"] == 1 and not record["reused"]  # it loaded the FMUs itself
