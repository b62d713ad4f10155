"""The studies on the sweep engine: a study's rows from the engine's workers are the rows of
the same runs done in this process, bit for bit; an interrupted study resumes; a failed point is kept;
the one peak observer against hand-computed peaks."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

from bogie_cosim.run.peaks import LimitExceeded, Peak, PeakTracker
from bogie_cosim.studies.drive import drive_run_numbers, time_sweep
from bogie_cosim.studies.drive_common import run_case
from bogie_cosim.studies.places import placed, vehicle_of_file
from bogie_cosim.studies.study_points import StudyPoint, run_study
from bogie_cosim.studies.track_seeds import TrackSpec


def test_drive_sweep_on_the_engine_equals_runs_in_this_process(tmp_path, scenarios, fmu_dir):
    """Worker processes, the reuse of loaded FMUs between points, the JSON cell of the study row:
    none changes a number (every float compared exactly, not to a tolerance)."""
    path = scenarios / "physical_drive_A.toml"
    track = TrackSpec(seeds=(2,))
    rows = time_sweep("A", "h", [0.0, 0.2], path, fmu_dir, k_c_values=(0.34e6,), stop_s=0.2, track=track,
                      out=tmp_path, progress=False)
    assert [r["h_m"] for r in rows] == [0.0, 0.2] and all(r["status"] == "ok" for r in rows)
    for row in rows:
        changes = {"speed.kmh": 200.0, "simulation.stop": 0.2, "instances.wheelset_front.parameters.y0": 0.0,
                   "track.irregularity": "DB-high", "track.seed": 2}
        for inst in ("drive_front", "drive_rear"):
            changes |= {f"drives.{inst}.preset": "A", f"drives.{inst}.h": row["h_m"], f"drives.{inst}.k_c": 0.34e6}
        summary, mem = run_case(path, changes, fmu_dir, memory=True)
        direct = drive_run_numbers(summary, placed(mem, vehicle_of_file(path)))
        assert {k: row[k] for k in direct} == direct
    results = (tmp_path / "sweeps" / "drive_h_A" / "results.csv").read_text().splitlines()
    assert len(results) == 3 and "drives.drive_front.h" in results[0]


def test_a_study_resumes_and_keeps_its_failed_point(tmp_path, scenarios, fmu_dir):
    path = scenarios / "physical_drive_B.toml"
    base = {"simulation.stop": 0.05, "speed.kmh": 160.0}
    points = [StudyPoint.of(path, base), StudyPoint.of(path, {**base, "instances.frame.parameters.m_f": -1.0}),
              StudyPoint.of(path, {**base, "speed.kmh": 120.0})]
    from bogie_cosim.studies.drive import DriveRunReducer

    first = run_study("s", points, DriveRunReducer(), tmp_path, fmu_dir, progress=False)
    assert [r["status"] for r in first] == ["ok", "failed", "ok"]
    assert "m_f" in first[1]["error"]
    again = run_study("s", points, DriveRunReducer(), tmp_path, fmu_dir, resume=True, progress=False)
    assert again == first
    runs = json.loads((tmp_path / "sweeps" / "s" / "sweep.json").read_text())["runs"]
    assert [r["skipped"] for r in runs] == [0, 3] and runs[-1]["computed"] == 0


def test_a_study_is_the_same_sweep_after_a_restart():
    """--resume compares the study's digest with sweep.json's: a reducer holding a function (at another address
    in the next process) must give the same digest, or every resume is refused as 'changed'."""
    from bogie_cosim.studies.common import RunReducer
    from bogie_cosim.studies.study_points import StudySweep, reducer_name

    def make():
        def _row(run, summary, mem):
            return {}
        return _row

    first, restarted = RunReducer(make(), {}), RunReducer(make(), {})
    assert repr(first) != repr(restarted)  # the same function, at another address
    assert (StudySweep("s", [], {}, reducer_name(first)).base_digest()
            == StudySweep("s", [], {}, reducer_name(restarted)).base_digest())
    other = RunReducer(make(), {}, memory=True)
    assert reducer_name(other) != reducer_name(first)  # a different reducer is still a different study


def _layout(names):
    return SimpleNamespace(recorded_names=list(names), recorded_indices=list(range(len(names))))


def test_peak_observer_against_hand_computed_peaks():
    names = ["frame.y", "ws_1.y_track", "ws_2.y_track", "ws_1.y", "other"]
    obs = PeakTracker([Peak("rel", ["frame.y"], ["ws_1.y_track", "ws_2.y_track"]),
                        Peak("early", lambda n: n.startswith("ws_") and n.endswith(".y"), window=(0.0, 0.2)),
                        Peak("late", ["ws_1.y", "frame.y"], window=(0.2, 1.0))])
    obs.start(_layout(names))
    samples = [(0.0, [1.0, 0.0, 4.0, -0.5, 9.0]), (0.1, [-2.0, 1.0, 1.0, 0.25, 9.0]),
               (0.2, [0.5, 0.0, 0.0, -0.75, 9.0]), (0.3, [0.1, 0.0, 0.0, 0.2, 9.0])]
    for n, (t, x) in enumerate(samples):
        obs.observe(n, t, np.array(x))
    # |frame - mean(track)|: |1 - 2|, |-2 - 1|, |0.5 - 0|, |0.1 - 0|
    assert obs.peak == {"rel": 3.0, "early": 0.5, "late": 0.75}


@pytest.mark.parametrize("bad", [0.051, math.nan, -math.inf])
def test_peak_observer_limit_stops_the_run(bad):
    obs = PeakTracker([Peak("guard", ["frame.y"])], limit=0.05)
    obs.start(_layout(["frame.y"]))
    obs.observe(0, 0.0, np.array([0.05]))
    with pytest.raises(LimitExceeded, match=r"\|x\| > 0.05 at t = 0.01 s"):
        obs.observe(1, 0.01, np.array([bad]))


def _three_studies(scenarios):
    """Three short studies of the paper bogie at several speeds (one structure: the FMUs load once)."""
    path = scenarios / "paper_bogie.toml"
    return {f"s{k}": [StudyPoint.of(path, {"simulation.stop": 0.3, "speed.kmh": v}) for v in speeds]
            for k, speeds in enumerate([(150.0, 210.0), (180.0,), (240.0, 120.0)])}


def test_sweeps_in_a_shared_workers_block_reuse_one_worker_and_give_the_same_rows(tmp_path, scenarios, native_dir):
    """The sweeps of a block (as a reproduce stage runs its studies) run on one worker process, which
    loads the FMUs once; their rows equal those of sweeps that each start their own worker, bit for bit."""
    from bogie_cosim.studies.drive import DriveRunReducer
    from bogie_cosim.studies.study_points import shared_workers

    studies = _three_studies(scenarios)

    def run_all(where):
        return {n: run_study(n, p, DriveRunReducer(), where, native_dir, progress=False) for n, p in studies.items()}

    alone = run_all(tmp_path / "alone")
    with shared_workers():
        shared = run_all(tmp_path / "shared")
    assert shared == alone and all(r["status"] == "ok" for rows in shared.values() for r in rows)

    def loads(where):
        return [json.loads((where / "sweeps" / n / "sweep.json").read_text())["runs"][-1]["fmu_loads_by_worker"]
                for n in studies]

    assert len({w for by_worker in loads(tmp_path / "shared") for w in by_worker}) == 1  # one worker process
    assert [sum(b.values()) for b in loads(tmp_path / "shared")] == [1, 1, 1]  # loaded by the first probe only
    assert len({w for by_worker in loads(tmp_path / "alone") for w in by_worker}) == 3


def test_sweeps_in_a_points_here_block_run_in_this_process_and_give_the_rows_of_workers(tmp_path, scenarios,
                                                                                         native_dir):
    """The sweeps of a points_here block (a reproduce stage on native FMUs) run their points in this
    process, on FMUs loaded once for the block; their rows equal those of sweeps on worker processes,
    bit for bit, with the points in the same order."""
    from bogie_cosim.studies.drive import DriveRunReducer
    from bogie_cosim.studies.study_points import points_here
    from bogie_cosim.sweep.results import read_results
    from bogie_cosim.sweep.worker import STATS, worker_name

    studies = _three_studies(scenarios)

    def run_all(where):
        return {n: run_study(n, p, DriveRunReducer(), where, native_dir, progress=False) for n, p in studies.items()}

    alone = run_all(tmp_path / "alone")
    loads = STATS["loads"]
    with points_here():
        here = run_all(tmp_path / "here")
    assert here == alone and all(r["status"] == "ok" for rows in here.values() for r in rows)
    assert STATS["loads"] - loads <= 1  # one structure: loaded at most once (not at all if this process had it)
    for name in studies:
        rows = {w: read_results(tmp_path / w / "sweeps" / name / "results.csv")[1] for w in ("alone", "here")}
        assert {r["worker"] for r in rows["here"]} == {worker_name()}
        assert worker_name() not in {r["worker"] for r in rows["alone"]}
        assert [r["point_id"] for r in rows["here"]] == [r["point_id"] for r in rows["alone"]]
