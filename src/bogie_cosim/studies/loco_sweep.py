"""Locomotive studies of the paper's §5 (Figs. 21–26) as plain co-simulation runs.

Each study is a list of *points* (dotted-key changes of a locomotive scenario,
the form a sweep point takes) and :func:`run_loco_points` runs them on the sweep
engine, one table row per point (:class:`LocoRunReducer`): max track shift force per axle, per bogie and overall
(kN), max lateral displacement of each frame (absolute and relative to the
track) and of each wheelset relative to the track, max drive displacement
relative to the frame (mm), and any further assessment numbers the summary
carries: the max of the 2 m sliding mean per axle and overall (docs/track.md §7)
and the Prud'homme limit.

* :func:`h_points`: swing-rod length h for several k_c (Figs. 21, 22, 24, 25);
* :func:`cy_points`: lateral damper c_y (Figs. 23, 26);
* :func:`with_track`: every point on every sample of a
  :class:`~bogie_cosim.studies.track_seeds.TrackSpec` (default DB-high, seeds 1–5);
* :func:`loco_seed_means`: mean and spread of the rows over the track seeds;
* :func:`~bogie_cosim.studies.reduction.reductions`: the cut of the max track
  shift force at the best h against the non-elastic connection h = 0 (the
  paper's 45 % / 34 %).

h = 0 lumps the drives into the frames (:func:`~bogie_cosim.scenario.core_model.rigid_drive_changes`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from orchestrator.execution import SimulationFailed
from orchestrator.observers import Observer

from ..run.observers import signal_peaks
from ..run.peaks import Peak, PeakTracker
from ..scenario.changes import ChangesLike, ScenarioChanges
from ..scenario.core_model import rigid_drive_changes
from ..scenario.load import Scenario, load_scenario
from .common import mean_over_seeds
from .engine import StudyPoint, run_study
from .track_seeds import TrackSpec

#: Swing-rod lengths of Figs. 21–27, m (0 = non-elastic connection).
LOCO_H_VALUES = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)
#: Hollow-shaft coupling stiffnesses of Figs. 21/22 and 24/25, N/m.
KC_VALUES = (0.0, 0.34e6)
#: Lateral damper values of Figs. 23/26, N s/m.
CY_VALUES = (0.0, 5e3, 10e3, 20e3, 40e3, 60e3, 80e3)
#: Per-run numbers that :func:`loco_seed_means` averages (kN, mm).
METRICS = ("max_H_kN", "max_H2m_kN", "bogie1_front_H_kN", "bogie1_rear_H_kN", "bogie2_front_H_kN",
           "bogie2_rear_H_kN", "max_frame_y_mm", "frame_1_y_rel_mm", "frame_2_y_rel_mm", "max_frame_y_rel_mm",
           "max_drive_rel_mm")

Point = dict[str, Any]


def _relative_pairs(n_wheelsets: int) -> dict[str, tuple[str, list[str]]]:
    per = n_wheelsets // 2
    pairs = {f"wheelset_{k}_y_rel_mm": (f"wheelset_{k}.y", [f"wheelset_{k}.y_track"])
             for k in range(1, n_wheelsets + 1)}
    for j in (1, 2):
        pairs[f"frame_{j}_y_rel_mm"] = (f"frame_{j}.y", [f"wheelset_{k}.y_track"
                                                         for k in range((j - 1) * per + 1, j * per + 1)])
    return pairs


def h_points(hs: Sequence[float] = LOCO_H_VALUES, kcs: Sequence[float] = KC_VALUES) -> list[Point]:
    """Changes for every (k_c, h) pair, k_c outer."""
    return [{"parameters.k_c": float(kc), "parameters.h": float(h)} for kc in kcs for h in hs]


def cy_points(cys: Sequence[float] = CY_VALUES) -> list[Point]:
    """Changes for every lateral damper value c_y (N s/m)."""
    return [{"parameters.c_y": float(c)} for c in cys]


def with_track(points: Sequence[Point], track: TrackSpec) -> list[Point]:
    """Every point on every track sample of ``track`` (seeds inner), as further dotted changes."""
    return [{**point, **changes} for point in points for _, changes in track.samples()]


def loco_seed_means(rows: Sequence[dict[str, Any]], by: Sequence[str]) -> list[dict[str, Any]]:
    """Rows of the runs that completed, one per value of the ``by`` columns (e.g. k_c, h):
    the mean of :data:`METRICS` with ``_sd``, ``_min``, ``_max`` over the seeds, and ``n_seeds``."""
    return mean_over_seeds(list(rows), METRICS, by, spread=True)


def relative_peaks(n_wheelsets: int) -> PeakTracker:
    """Max |x − mean(track alignment at the references)| per row key, m (absolute on ideal track);
    for a frame the references are the ``y_track`` outputs of its wheelsets, whose mean stands in
    for the alignment under the frame centre."""
    return PeakTracker([Peak(key, [sig], refs) for key, (sig, refs) in _relative_pairs(n_wheelsets).items()])


def _wheelsets(scenario: Scenario) -> int:
    return sum(1 for name in scenario.system.instances if name.startswith("wheelset_"))


@dataclass(frozen=True)
class LocoRunReducer:
    """One row of a locomotive study table from a run (on the worker); ``label`` are the dotted paths
    of the point whose values start the row (by their last part: k_c, h, seed, ...)."""

    label: tuple[str, ...]
    memory: bool = False

    def _row(self, changes: dict[str, Any], scenario: Scenario) -> dict[str, Any]:
        row: dict[str, Any] = {k.rsplit(".", 1)[-1]: changes[k] for k in self.label}
        row["speed_kmh"] = scenario.speed_ms * 3.6 if scenario.speed_ms else None
        return row

    def observers(self, scenario: Scenario) -> list[Observer]:
        return [relative_peaks(_wheelsets(scenario))]

    def failed(self, changes, scenario, error, observers) -> dict[str, Any] | None:
        if not isinstance(error, SimulationFailed):
            return None
        return {**self._row(changes, scenario), "status": "failed", "error": str(error), "max_H_kN": math.nan}

    def reduce(self, changes, scenario, result, summary, mem, observers) -> dict[str, Any]:
        relative = observers[0]
        n_wheelsets = _wheelsets(scenario)
        peaks = signal_peaks(result.peaks)
        forces = summary["max_abs_track_shift_force_kN"]
        per_bogie = len(forces) // 2
        row = self._row(changes, scenario) | {
            "status": "ok",
            "max_H_kN": max(forces),
            **{f"H_{k}_kN": f for k, f in enumerate(forces, start=1)},
            "bogie1_front_H_kN": forces[0], "bogie1_rear_H_kN": forces[per_bogie - 1],
            "bogie2_front_H_kN": forces[per_bogie], "bogie2_rear_H_kN": forces[-1],
            "frame_1_y_mm": peaks.get("frame_1.y", math.nan) * 1e3,
            "frame_2_y_mm": peaks.get("frame_2.y", math.nan) * 1e3,
            "max_frame_y_mm": summary["max_abs_frame_lateral_mm"],
            **{k: v * 1e3 for k, v in relative.peak.items()},
            # a wheelset against the track under it: from its in-step extremes of y - y_track where it has them
            **{f"wheelset_{k}_y_rel_mm": peaks[f"wheelset_{k}.y_r"] * 1e3
               for k in range(1, n_wheelsets + 1) if f"wheelset_{k}.y_r" in peaks},
            "max_frame_y_rel_mm": 1e3 * max(relative.peak["frame_1_y_rel_mm"], relative.peak["frame_2_y_rel_mm"]),
            "max_drive_rel_mm": summary["max_abs_drive_relative_mm"],
            "wall_time_s": summary["wall_time_s"],
        }
        sliding = summary["track_shift_force_2m_max_kN"]
        row |= {"max_H2m_kN": max(sliding), **{f"H2m_{k}_kN": f for k, f in enumerate(sliding, start=1)},
                "prudhomme_limit_kN": summary["prudhomme_limit_kN"]}
        return row


def lumped_point(path: str | Path, point: Point, fixed: ChangesLike = None, fmu_dir: str | Path = "fmus",
                 cache: dict | None = None) -> StudyPoint:
    """The study point of ``point`` on the scenario ``path``: a rigid drive (h = 0) lumped into the
    frames (:func:`~bogie_cosim.scenario.core_model.rigid_drive_changes`, after ``fixed``); ``cache``
    (a dict shared by the points of a study) keeps the lumping of equal drive changes."""
    drive = {k: v for k, v in point.items() if not k.startswith("track.")}
    key = (str(path), repr(sorted(drive.items())))
    if cache is None or key not in cache:
        lumping = rigid_drive_changes(load_scenario(path, fmu_dir=fmu_dir, changes=ScenarioChanges.of(fixed) | point))
        if cache is not None:
            cache[key] = lumping
    else:
        lumping = cache[key]
    return StudyPoint.of(path, {**point, **lumping})


def run_loco_points(path: str | Path, points: Sequence[Point], fixed: ChangesLike = None,
                    fmu_dir: str | Path = "fmus", out: str | Path = ".", name: str = "loco", workers: int = 1,
                    resume: bool = False, progress: bool = True) -> list[dict[str, Any]]:
    """Co-simulate the scenario ``path`` with ``fixed`` and then each point's changes, on the sweep engine
    (into ``<out>/sweeps/<name>/``); one row of the study table per point.

    A rigid drive (h = 0) is lumped into the frames. A failed run gives status "failed" and NaN results.
    """
    if not points:
        return []
    cache: dict = {}
    study = [lumped_point(path, p, fixed, fmu_dir, cache) for p in points]
    reducer = LocoRunReducer(tuple(points[0]))
    return run_study(name, study, reducer, out, fmu_dir, fixed, workers=workers, resume=resume, progress=progress)
