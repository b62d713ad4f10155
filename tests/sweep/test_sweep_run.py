"""Sweeps end to end: local processes and a real dask cluster give the same rows; a failing point is
recorded and the rest completes; metrics equal fresh runs and the core's eigenvalue analysis."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from bogie_core.bogie import bogie_model
from bogie_core.linear import critical_speed
from bogie_core.parameters import BogieParams, ModalDrive
from bogie_cosim.cli import main
from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario
from bogie_cosim.sweep.results import read_results

from .conftest import FRONT, REAR, write_sweep_file

#: f_y = -1 Hz is refused by the DriveUnit FMU (ParameterError at initialisation)
AXES = [{"path": [FRONT, REAR], "values": [3.0, -1.0, 4.0]}, {"path": "speed.kmh", "values": [180.0, 220.0]}]
TIMING = {"point_time_s", "setup_s", "worker", "wall_time_s"}


def _comparable(rows):
    return {r["point_id"]: {k: v for k, v in r.items() if k not in TIMING} for r in rows}


@pytest.fixture(scope="module")
def local_run(tmp_path_factory, scenarios, fmu_dir):
    """The tiny sweep on one local worker process: (sweep file, out dir, rows)."""
    base = tmp_path_factory.mktemp("local")
    sweep = write_sweep_file(base, scenarios / "paper_bogie.toml", AXES, stop=0.2)
    out = base / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "1", "--fmu-dir", str(fmu_dir),
                 "--quiet"]) == 0
    return sweep, out, read_results(out / "results.csv")[1]


def test_failing_point_is_recorded_and_the_rest_completes(local_run):
    _, out, rows = local_run
    assert len(rows) == 6 and sorted(r["index"] for r in rows) == list(range(6))
    failed = [r for r in rows if r["status"] == "failed"]
    assert sorted(r[FRONT] for r in failed) == [-1.0, -1.0]
    for r in failed:
        assert "f_y = -1.0" in r["error"] and "drive_" in r["error"]
        assert r["linear_critical_speed_kmh"] is None and r["max_abs_frame_lateral_mm"] is None
    ok = [r for r in rows if r["status"] == "ok"]
    assert len(ok) == 4 and all(r["error"] == "" and r["max_abs_frame_lateral_mm"] > 0 for r in ok)
    info = json.loads((out / "sweep.json").read_text())
    run = info["runs"][-1]
    assert info["status"] == "complete" and run["computed"] == 6 and run["ok"] == 4 and run["failed"] == 2
    # one worker: loaded by the probe, reused, reloaded only after each failed point
    assert list(run["fmu_loads_by_worker"].values()) == [1 + 2]
    assert (out / "sweep.png").stat().st_size > 10_000


def test_linear_critical_speed_is_the_core_eigenvalue_analysis_of_the_point(local_run):
    _, _, rows = local_run
    for r in rows:
        if r["status"] == "ok":
            drive = ModalDrive(f_y=r[FRONT], xi_y=0.3)  # paper_bogie.toml: xi_y = 0.3, lambda_e = 0.15
            ref = critical_speed(bogie_model(BogieParams(lambda_e=0.15), "flexible", drive, drive), 600 / 3.6)
            assert r["linear_critical_speed_kmh"] == pytest.approx(ref.speed_kmh, abs=1e-4)
    speeds = {r[FRONT]: r["linear_critical_speed_kmh"] for r in rows if r["status"] == "ok"}
    assert speeds[3.0] != pytest.approx(speeds[4.0], abs=1.0)  # the swept value really reached the model


def test_reused_fmus_give_the_metrics_of_a_fresh_run(local_run, fmu_dir, scenarios):
    _, _, rows = local_run
    for index in (1, 5):  # computed on reused instances (after the probe, after a reload)
        r = next(r for r in rows if r["index"] == index)
        scenario = load_scenario(scenarios / "paper_bogie.toml", ["simulation.stop=0.2"], fmu_dir=fmu_dir,
                                 changes={FRONT: r[FRONT], REAR: r[REAR], "speed.kmh": r["speed.kmh"]})
        _, summary, _ = run_scenario(scenario, None, progress=False)
        forces = summary["max_abs_track_shift_force_kN"]
        assert [r["max_abs_track_shift_force_kN[wheelset_front]"],
                r["max_abs_track_shift_force_kN[wheelset_rear]"]] == forces  # bit for bit
        assert r["max_abs_frame_lateral_mm"] == summary["max_abs_frame_lateral_mm"]
        assert r["max_abs_drive_relative_mm"] == summary["max_abs_drive_relative_mm"]


# -- a real dask cluster on loopback -------------------------------------------------------------------

def _stop(procs: list[subprocess.Popen]) -> None:
    """SIGTERM (SIGKILL after 15 s) to each process group; the workers first, then the scheduler
    (stopping both at once races the workers' shutdown against the scheduler's)."""
    for group in (procs[1:], procs[:1]):
        for p in group:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in group:
            try:
                p.wait(timeout=15)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


@pytest.fixture(scope="module")
def dask_scheduler(tmp_path_factory):
    """A `dask scheduler` and two `dask worker` processes on 127.0.0.1 (random ports); yields the address."""
    dask = Path(sys.executable).with_name("dask")
    assert dask.is_file(), f"{dask} missing: dask[distributed] is a dependency"
    base = tmp_path_factory.mktemp("dask")
    info = base / "scheduler.json"
    procs: list[subprocess.Popen] = []

    def start(*args: str) -> subprocess.Popen:
        log = open(base / f"{args[0]}-{len(procs)}.log", "w")  # noqa: SIM115 - lives as long as the process
        procs.append(subprocess.Popen([str(dask), *args], cwd=base, stdout=log, stderr=subprocess.STDOUT,
                                      start_new_session=True))
        return procs[-1]

    try:
        scheduler = start("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                          "--scheduler-file", str(info), "--idle-timeout", "600")
        deadline = time.monotonic() + 60
        while not (info.is_file() and info.stat().st_size) and scheduler.poll() is None:
            assert time.monotonic() < deadline, "dask scheduler did not start"
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        for k in range(2):
            start("worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard", "--host", "127.0.0.1",
                  "--name", f"w{k}", "--local-directory", str(base / f"w{k}"), "--death-timeout", "60")
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=90)
        yield address
    finally:
        _stop(procs)


def test_dask_cluster_gives_the_rows_of_the_local_runner(local_run, dask_scheduler, fmu_dir, tmp_path):
    sweep, _, local_rows = local_run
    out = tmp_path / "dask"
    assert main(["sweep", str(sweep), "--out", str(out), "--scheduler", dask_scheduler,
                 "--fmu-dir", str(fmu_dir), "--quiet", "--no-plots"]) == 0
    header, rows = read_results(out / "results.csv")
    assert header == read_results(local_run[1] / "results.csv")[0]
    assert _comparable(rows) == _comparable(local_rows)  # every parameter, status, error and metric value
    assert len({r["worker"] for r in rows}) == 2  # both dask workers computed points
    run = json.loads((out / "sweep.json").read_text())["runs"][-1]
    assert run["backend"].startswith(f"dask scheduler {dask_scheduler}") and run["computed"] == 6


def test_local_dask_cluster_gives_the_rows_of_the_local_runner(local_run, fmu_dir, tmp_path):
    sweep, _, local_rows = local_run
    out = tmp_path / "local_cluster"
    assert main(["sweep", str(sweep), "--out", str(out), "--scheduler", "local", "--workers", "1",
                 "--fmu-dir", str(fmu_dir), "--quiet", "--no-plots"]) == 0
    assert _comparable(read_results(out / "results.csv")[1]) == _comparable(local_rows)
    run = json.loads((out / "sweep.json").read_text())["runs"][-1]
    assert run["backend"] == "a local dask cluster (1 worker, 1 thread)"
