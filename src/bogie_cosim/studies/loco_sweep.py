"""Locomotive studies of the paper's §5 (Figs. 21–26) as plain co-simulation runs.

Each study is a list of *points* (dotted-key changes of a locomotive scenario,
the form a sweep runner takes) and :func:`run_point` runs one of them and
returns one table row: max track shift force per axle, per bogie and overall
(kN), max lateral displacement of each frame (absolute and relative to the
track) and of each wheelset relative to the track, max drive displacement
relative to the frame (mm), and any further assessment numbers the summary
carries (e.g. the 2 m sliding mean of issue 4) under their summary keys.

* :func:`h_points`: swing-rod length h for several k_c (Figs. 21, 22, 24, 25);
* :func:`cy_points`: lateral damper c_y (Figs. 23, 26);
* :func:`reductions`: the cut of the max track shift force at the best h
  against the non-elastic connection h = 0 (the paper's 45 % / 34 %).

h = 0 lumps the drives into the frames (:func:`~bogie_cosim.locomotive.rigid_drive_changes`).
The track is the scenario's (ideal, with its initial disturbance) unless a
track file is given (``track_file`` of every WheelRail instance) or the
overrides select one.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.execution import SimulationFailed
from orchestrator.observers import Observer

from ..locomotive import rigid_drive_changes
from ..runner import run_scenario
from ..scenario import load_scenario

#: Swing-rod lengths of Figs. 21–27, m (0 = non-elastic connection).
H_VALUES = (0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5)
#: Hollow-shaft coupling stiffnesses of Figs. 21/22 and 24/25, N/m.
KC_VALUES = (0.0, 0.34e6)
#: Lateral damper values of Figs. 23/26, N s/m.
CY_VALUES = (0.0, 5e3, 10e3, 20e3, 40e3, 60e3, 80e3)
#: Summary entries copied into the rows when present (scalars, kN or mm as named).
EXTRA_SUMMARY_KEYS = ("track_shift_force_2m_max_kN", "prudhomme_limit_kN")

Point = dict[str, Any]


class TrackRelativePeaks(Observer):
    """Max |x − mean(track alignment at the references)| per signal, m (absolute on ideal track).

    ``pairs`` maps a row key to (signal, reference signals); for a frame the
    references are the ``y_track`` outputs of its wheelsets, whose mean stands
    in for the alignment under the frame centre.
    """

    def __init__(self, pairs: dict[str, tuple[str, list[str]]]) -> None:
        self.pairs = pairs
        self.peak = dict.fromkeys(pairs, 0.0)

    def start(self, names: list[str], indices: np.ndarray, decimation: int) -> None:
        where = dict(zip(names, indices))
        self._idx = [(key, where[sig], np.array([where[r] for r in refs], dtype=np.intp))
                     for key, (sig, refs) in self.pairs.items()]

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        for key, i, refs in self._idx:
            value = abs(signals[i] - signals[refs].mean())
            if value > self.peak[key]:
                self.peak[key] = value


def _relative_pairs(n_wheelsets: int) -> dict[str, tuple[str, list[str]]]:
    per = n_wheelsets // 2
    pairs = {f"wheelset_{k}_y_rel_mm": (f"wheelset_{k}.y", [f"wheelset_{k}.y_track"])
             for k in range(1, n_wheelsets + 1)}
    for j in (1, 2):
        pairs[f"frame_{j}_y_rel_mm"] = (f"frame_{j}.y", [f"wheelset_{k}.y_track"
                                                         for k in range((j - 1) * per + 1, j * per + 1)])
    return pairs


def h_points(hs: Sequence[float] = H_VALUES, kcs: Sequence[float] = KC_VALUES) -> list[Point]:
    """Changes for every (k_c, h) pair, k_c outer."""
    return [{"parameters.k_c": float(kc), "parameters.h": float(h)} for kc in kcs for h in hs]


def cy_points(cys: Sequence[float] = CY_VALUES) -> list[Point]:
    """Changes for every lateral damper value c_y (N s/m)."""
    return [{"parameters.c_y": float(c)} for c in cys]


def track_overrides(track_file: str | Path | None) -> list[str]:
    """``--set`` overrides that put every wheelset on the track CSV ``track_file`` (none: as the scenario)."""
    if track_file is None:
        return []
    path = Path(track_file)
    if not path.is_file():
        raise ValueError(f"track file {path}: no such file")
    return [f'parameters.track_file="{path.resolve()}"']


def run_point(path: str | Path, point: Point, overrides: Sequence[str] = (),
              fmu_dir: str | Path = "fmus") -> dict[str, Any]:
    """Co-simulate the scenario ``path`` with ``point``'s changes; one row of the study table.

    A rigid drive (h = 0) is lumped into the frames. A failed run gives
    status "failed" and NaN results.
    """
    scenario = load_scenario(path, list(overrides), fmu_dir=fmu_dir, changes=point)
    extra = rigid_drive_changes(scenario)
    if extra:
        scenario = load_scenario(path, list(overrides), fmu_dir=fmu_dir, changes={**point, **extra})
    row: dict[str, Any] = {k.rsplit(".", 1)[-1]: v for k, v in point.items()}
    row["speed_kmh"] = scenario.speed_ms * 3.6 if scenario.speed_ms else None
    n_wheelsets = sum(1 for name in scenario.system.instances if name.startswith("wheelset_"))
    relative = TrackRelativePeaks(_relative_pairs(n_wheelsets))
    try:
        result, summary, _ = run_scenario(scenario, None, progress=False, extra=[relative])
    except SimulationFailed as e:
        return {**row, "status": "failed", "error": str(e), "max_H_kN": math.nan}
    forces = summary["max_abs_track_shift_force_kN"]
    per_bogie = len(forces) // 2
    row |= {
        "status": "ok",
        "max_H_kN": max(forces),
        **{f"H_{k}_kN": f for k, f in enumerate(forces, start=1)},
        "bogie1_front_H_kN": forces[0], "bogie1_rear_H_kN": forces[per_bogie - 1],
        "bogie2_front_H_kN": forces[per_bogie], "bogie2_rear_H_kN": forces[-1],
        "frame_1_y_mm": result.peaks.get("frame_1.y", math.nan) * 1e3,
        "frame_2_y_mm": result.peaks.get("frame_2.y", math.nan) * 1e3,
        "max_frame_y_mm": summary["max_abs_frame_lateral_mm"],
        **{k: v * 1e3 for k, v in relative.peak.items()},
        "max_frame_y_rel_mm": 1e3 * max(relative.peak["frame_1_y_rel_mm"], relative.peak["frame_2_y_rel_mm"]),
        "max_drive_rel_mm": summary["max_abs_drive_relative_mm"],
        "wall_time_s": summary["wall_time_s"],
    }
    row |= {k: summary[k] for k in EXTRA_SUMMARY_KEYS if k in summary}
    return row


def run_points(path: str | Path, points: Sequence[Point], overrides: Sequence[str] = (),
               fmu_dir: str | Path = "fmus",
               progress: Callable[[int, int], None] | None = None) -> list[dict[str, Any]]:
    """:func:`run_point` for every point, in order (one process; a sweep runner may map instead)."""
    rows = []
    for k, point in enumerate(points, start=1):
        rows.append(run_point(path, point, overrides, fmu_dir))
        if progress:
            progress(k, len(points))
    return rows


def reductions(rows: Sequence[dict[str, Any]], metric: str = "max_H_kN") -> list[dict[str, Any]]:
    """Per k_c: the best h > 0 (smallest ``metric``) and its cut against h = 0, percent.

    ``rows`` are :func:`h_points` rows (rows without ``k_c``, the scenario's
    value, form one group with k_c None). The paper's figures are 45 %
    (locomotive 1) and 34 % (locomotive 2), at 200 km/h on DB-high track.
    """
    out = []
    for kc in sorted({r.get("k_c") for r in rows}, key=lambda k: -1.0 if k is None else k):
        sel = [r for r in rows if r.get("k_c") == kc and r.get("status") == "ok"]
        rigid = [r for r in sel if r["h"] == 0.0]
        flexible = [r for r in sel if r["h"] > 0.0]
        if not rigid or not flexible:
            continue
        best = min(flexible, key=lambda r: r[metric])
        ref = rigid[0][metric]
        out.append({"k_c": kc, "metric": metric, "h0_value": ref, "best_h": best["h"], "best_value": best[metric],
                    "reduction_percent": 100.0 * (1.0 - best[metric] / ref) if ref > 0 else math.nan})
    return out
