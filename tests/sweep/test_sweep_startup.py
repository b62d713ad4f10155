"""A new sweep starts its workers on points at once, the first point's task running the probe before
the point: the rows of points that finish before the probe's answer are written once the file is
open, none lost and none twice, and results.csv holds the same rows (timing apart) with one worker
and with two."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path

from bogie_cosim.sweep import worker
from bogie_cosim.sweep.backends import LocalProcesses
from bogie_cosim.sweep.definition import load_sweep
from bogie_cosim.sweep.engine import SweepRunner
from bogie_cosim.sweep.results import read_results
from bogie_cosim.sweep.worker import PointTask, run_point

from .conftest import FRONT, REAR

F_Y = [1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0]
#: points that finish before the first point's task may (:func:`held_probe`)
EARLY = 3
TIMING = ("point_time_s", "setup_s", "worker")
#: a folder the held first task watches (set before the workers fork, so they inherit it)
GATE: dict[str, Path | None] = {"dir": None}


def held_probe(task: PointTask) -> dict:
    """run_point, but the first point's task (with the probe) starts only once EARLY other points have
    finished (each leaves a file in GATE["dir"]): the others finish before the probe's answer."""
    gate = GATE["dir"]
    if task.with_probe:
        deadline = time.monotonic() + 120
        while len(list(gate.iterdir())) < EARLY and time.monotonic() < deadline:
            time.sleep(0.01)
        return run_point(task)
    record = run_point(task)
    (gate / task.point_id).touch()
    return record


def sweep_rows(path: Path) -> tuple[list[str], list[list]]:
    """(header, rows in file order) of a results.csv."""
    header, rows = read_results(path)
    return header, [[r[c] for c in header] for r in rows]


def text_without_timing(path: Path) -> list[str]:
    """results.csv's lines with the timing cells cut, the rows sorted by point index."""
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    keep = [k for k, c in enumerate(header) if c not in TIMING]
    cut = [",".join(line.split(",")[k] for k in keep) for line in lines]
    return [cut[0], *sorted(cut[1:], key=lambda line: int(line.split(",")[1]))]


def run(sweep, out: Path, fmu_dir: Path, workers: int, fn=run_point):
    backend = LocalProcesses(workers, fn=fn)
    try:
        return SweepRunner(sweep, out, fmu_dir, progress=False).run(plot=False, backend=backend)
    finally:
        backend.close()


def test_rows_of_points_finished_before_the_probe_are_kept_once_and_equal_on_one_and_two_workers(
        write_sweep, native_dir, tmp_path):
    sweep = load_sweep(write_sweep([{"path": [FRONT, REAR], "values": F_Y}], stop=0.05,
                                   metrics=["max_abs_track_shift_force_kN", "max_abs_frame_lateral_mm"]))
    ids = [p.id for p in sweep.points()]
    GATE["dir"] = tmp_path / "gate"
    GATE["dir"].mkdir()
    try:
        two = run(sweep, tmp_path / "two", native_dir, 2, fn=held_probe)
    finally:
        GATE["dir"] = None
    one = run(sweep, tmp_path / "one", native_dir, 1)
    header, rows = sweep_rows(tmp_path / "two" / "results.csv")
    order = [r[header.index("point_id")] for r in rows]
    assert sorted(order) == sorted(ids) and len(order) == len(ids)  # every point once
    assert order.index(ids[0]) >= EARLY  # the points finished before the probe's answer came first
    assert two.computed == one.computed == len(ids) and two.ok == len(ids)
    assert text_without_timing(tmp_path / "two" / "results.csv") == text_without_timing(
        tmp_path / "one" / "results.csv")
    assert "max_abs_track_shift_force_kN[wheelset_front]" in header  # the probe's per-axle columns


def test_the_first_points_task_gives_the_probe_and_the_point_of_separate_tasks(scenarios, native_dir, monkeypatch):
    monkeypatch.setattr(worker, "STATS", {"loads": 0, "reuses": 0})
    task = PointTask("a", str(scenarios / "paper_bogie.toml"), str(native_dir),
                     {"simulation.stop": 0.2, FRONT: 2.5}, ("max_abs_track_shift_force_kN", "max_abs_frame_lateral_mm"))
    try:
        both = run_point(replace(task, with_probe=True))
        probe = run_point(replace(task, probe=True))
        alone = run_point(task)
    finally:
        worker.drop_cached(models=True)
    first = both.pop("probe")

    def steady(record: dict) -> dict:
        return {k: v for k, v in record.items()
                if k not in ("point_time_s", "point_cpu_s", "setup_s", "run_wall_s", "loads", "reuses", "reused")}

    assert steady(first) == steady(probe) and steady(both) == steady(alone)
    frame = "max_abs_frame_lateral_mm"
    assert both["metrics"][frame] > first["metrics"][frame]  # the point ran 0.2 s, the probe one step


PRELOAD_CHECK = """
import json, sys
from bogie_cosim.sweep import engine  # noqa: F401  (the runner's modules)
from bogie_cosim.sweep.worker import PointTask, preload, run_point
preload()
before = set(sys.modules)
task = PointTask("0", sys.argv[1], sys.argv[2], {"simulation.stop": 0.1, sys.argv[3]: 2.0},
                 ("max_abs_track_shift_force_kN",), with_probe=True)
record = run_point(task)
print(json.dumps([record["status"], sorted(set(sys.modules) - before)]))
"""


def test_preload_imports_what_a_point_needs(tmp_path, scenarios, native_dir):
    """After :func:`preload` (before workers fork), a native point imports none of the package's
    modules, numpy's, fmpy's or the XML parsers': each forked worker inherits them. Nor does it import
    ``importlib.metadata`` (about 25 ms of each worker's first point with the version lookup)."""
    import json
    import subprocess
    import sys

    done = subprocess.run([sys.executable, "-c", PRELOAD_CHECK, str(scenarios / "paper_bogie.toml"), str(native_dir),
                           FRONT], capture_output=True, text=True, cwd=tmp_path, check=True)
    status, new = json.loads(done.stdout.strip().splitlines()[-1])
    assert status == "ok"
    ours = [m for m in new if m.split(".")[0] in {"bogie_cosim", "bogie_core", "bogie_native", "orchestrator",
                                                   "numpy", "fmpy", "lxml", "defusedxml", "threadpoolctl",
                                                   "importlib", "email"}]
    assert ours == []
