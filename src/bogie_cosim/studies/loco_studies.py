"""The locomotive studies of the paper's §5 as library functions: tables, plots and JSON into a directory.

* :func:`loco_h`: max track shift force and frame displacement against h, per k_c (Figs. 21, 22, 24, 25);
* :func:`loco_cy`: the same against the drive's lateral damper c_y (Figs. 23, 26);
* :func:`loco_critical`: nonlinear (and linear) critical speed against h, ideal track (Fig. 27);
* :func:`loco_reduction`: the cut of max track shift force at the best h against h = 0, per locomotive.

The runs go on the sweep engine (:func:`~bogie_cosim.studies.loco_sweep.run_loco_points`);
``changes`` are the caller's typed changes of every run (``bogie-cosim loco-* --set``, ``--stop``).
On a track the leading wheelset starts centred (a change of its y0 still wins) and the changes may
not choose the track (the study's :class:`~bogie_cosim.studies.track_seeds.TrackSpec` does).
loco-h, loco-cy and loco-reduction write every run (``*_runs.csv``) and the mean and spread over
the seeds (``*.csv``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..output.figures import plot_setup
from ..output.files import savefig, write_json
from ..scenario.changes import ChangesLike, ScenarioChanges
from ..scenario.load import load_scenario
from .common import errorbar, write_csv
from .loco_critical import METHOD, critical_speed_vs_h
from .loco_sweep import (
    CY_VALUES,
    KC_VALUES,
    LOCO_H_VALUES,
    cy_points,
    h_points,
    loco_seed_means,
    run_loco_points,
    with_track,
)
from .reduction import describe, reductions
from .track_seeds import TrackSpec, check_no_track_overrides, leading_wheelset_at_rest

#: The paper's §5 reductions of max track shift force, flexible against non-elastic, percent.
PAPER_REDUCTION = {"locomotive1": 45.0, "locomotive2": 34.0}
DEFAULT_SCENARIOS = (Path("scenarios/locomotive1.toml"), Path("scenarios/locomotive2.toml"))


def study_changes(changes: ChangesLike, track: TrackSpec | None) -> ScenarioChanges:
    """``changes`` of every run of a study on ``track``: first the leading wheelset at rest on a track
    (so a change of its y0 still wins); the changes may not choose the track."""
    changes = ScenarioChanges.of(changes)
    if track is None:
        return changes
    check_no_track_overrides(changes)
    return ScenarioChanges.of(leading_wheelset_at_rest(track, "wheelset_1")) | changes


def _cuts(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The reductions of max |H| and of the max 2 m sliding mean, per k_c."""
    return [r for metric in ("max_H_kN", "max_H2m_kN") for r in reductions(rows, metric)]


#: Track-shift-force curves of the study plots: row key, line style.
CURVES = (("bogie1_front_H_kN", "o-"), ("bogie1_rear_H_kN", "s--"), ("bogie2_front_H_kN", "^-"),
          ("bogie2_rear_H_kN", "v--"), ("max_H2m_kN", "d:"))


def _curve_label(key: str) -> str:
    return "2 m sliding mean, max" if key == "max_H2m_kN" else "max |H| " + key.split("_H")[0]


def _plot_h(points: list[dict[str, Any]], title: str, path: Path) -> None:
    plt = plot_setup()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for kc in sorted({r["k_c"] for r in points}):
        sel = sorted((r for r in points if r["k_c"] == kc), key=lambda r: r["h"])
        label = f"k_c = {kc / 1e6:g} kN/mm"
        for key, style in CURVES:
            errorbar(ax1, sel, "h", key, style, f"{_curve_label(key)}, {label}")
        errorbar(ax2, sel, "h", "max_frame_y_rel_mm", "o-", label)
    ax1.set_xlabel("swing-rod length h, m")
    ax1.set_ylabel("track shift force, kN")
    ax2.set_xlabel("swing-rod length h, m")
    ax2.set_ylabel("max |frame lateral rel. to track|, mm")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    savefig(fig, path)


def loco_h(scenario: Path, out: Path, hs: Sequence[float] = LOCO_H_VALUES, kcs: Sequence[float] = KC_VALUES,
           track: TrackSpec | None = None, changes: ChangesLike = None, fmu_dir: Path = Path("fmus"),
           workers: int = 1, resume: bool = False, progress: bool = True,
           say: Callable[[str], None] = print) -> list[dict[str, Any]]:
    """loco_h_runs.csv, loco_h.csv (seed means), reduction.json and loco_h.png in ``out``; the cuts."""
    if any(h < 0 for h in hs) or any(k < 0 for k in kcs):
        raise ValueError("--h and --kc must be >= 0")
    track = track or TrackSpec()
    fixed = study_changes(changes, track)
    points = with_track(h_points(hs, kcs), track)
    rows = run_loco_points(scenario, points, fixed, fmu_dir, out, "loco_h", workers, resume, progress)
    write_csv(out / "loco_h_runs.csv", rows)
    means = loco_seed_means(rows, ["k_c", "h"])
    write_csv(out / "loco_h.csv", means)
    cuts = _cuts(rows)
    write_json(out / "reduction.json", {"scenario": str(scenario), "track": track.describe(),
                                        "changes": fixed.as_dict(), "reductions": cuts})
    _plot_h(means, f"{scenario.stem}: against the swing-rod length, {track.title()}", out / "loco_h.png")
    for r in cuts:
        say(describe(r))
    return cuts


def loco_cy(scenario: Path, out: Path, cys: Sequence[float] = CY_VALUES, track: TrackSpec | None = None,
            changes: ChangesLike = None, fmu_dir: Path = Path("fmus"), workers: int = 1, resume: bool = False,
            progress: bool = True) -> list[dict[str, Any]]:
    """loco_cy_runs.csv, loco_cy.csv (seed means, by c_y) and loco_cy.png in ``out``; the means."""
    plt = plot_setup()
    if any(c < 0 for c in cys):
        raise ValueError("--cy must be >= 0")
    track = track or TrackSpec()
    points = with_track(cy_points(cys), track)
    rows = run_loco_points(scenario, points, study_changes(changes, track), fmu_dir, out, "loco_cy", workers,
                           resume, progress)
    write_csv(out / "loco_cy_runs.csv", rows)
    means = sorted(loco_seed_means(rows, ["c_y"]), key=lambda r: r["c_y"])
    write_csv(out / "loco_cy.csv", means)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    for key, style in CURVES:
        errorbar(axes[0], means, "c_y", key, style, _curve_label(key), 1e-3)
    errorbar(axes[1], means, "c_y", "max_frame_y_rel_mm", "o-", "frame - track", 1e-3)
    errorbar(axes[2], means, "c_y", "max_drive_rel_mm", "o-", "drive - frame", 1e-3)
    for ax, label in zip(axes, ("track shift force, kN", "max |frame lateral rel. to track|, mm",
                                "max |drive relative to frame|, mm")):
        ax.set_xlabel("lateral damper c_y, kN s/m")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{scenario.stem}: against the drive's lateral damper, {track.title()}", fontsize=10)
    savefig(fig, out / "loco_cy.png")
    return means


def loco_critical(scenario: Path, out: Path, hs: Sequence[float] = LOCO_H_VALUES, vmin_kmh: float = 100.0,
                  vmax_kmh: float = 400.0, tol_kmh: float = 5.0, y0: float = 5e-3, stop: float | None = None,
                  changes: ChangesLike = None, fmu_dir: Path = Path("fmus"), workers: int = 1,
                  progress: Callable[[str], None] | None = print) -> list[dict[str, Any]]:
    """loco_critical.csv and loco_critical.png in ``out`` (ideal track); the rows."""
    plt = plot_setup()
    if not 3.6 <= vmin_kmh < vmax_kmh or not tol_kmh > 0:
        raise ValueError("expected 3.6 <= --vmin-kmh < --vmax-kmh and --tol-kmh > 0")
    if any(h < 0 for h in hs):
        raise ValueError("--h must be >= 0")
    trial_kw: dict[str, Any] = {"y0": y0, **({"stop": stop} if stop is not None else {})}
    rows = critical_speed_vs_h(scenario, hs, vmin_kmh, vmax_kmh, tol_kmh, ScenarioChanges.of(changes), fmu_dir,
                               progress=progress, out=out, workers=workers, **trial_kw)
    write_csv(out / "loco_critical.csv", rows)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    h = [r["h"] for r in rows]
    ax.plot(h, [r["nonlinear_critical_speed_kmh"] or math.nan for r in rows], "o-", label="nonlinear (co-simulation)")
    ax.plot(h, [r["linear_critical_speed_kmh"] or math.nan for r in rows], "s--", label="linear (eigenvalues)")
    ax.set_xlabel("swing-rod length h, m")
    ax.set_ylabel("critical speed, km/h")
    ax.set_title(f"{scenario.stem}: critical speed against h\n({METHOD})", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    savefig(fig, out / "loco_critical.png")
    return rows


def loco_reduction(out: Path, scenarios: Sequence[Path] = DEFAULT_SCENARIOS, hs: Sequence[float] = LOCO_H_VALUES,
                   track: TrackSpec | None = None, changes: ChangesLike = None, fmu_dir: Path = Path("fmus"),
                   workers: int = 1, resume: bool = False, progress: bool = True) -> list[dict[str, Any]]:
    """<name>_h_runs.csv, <name>_h.csv per scenario and reduction.json in ``out``; the table of cuts."""
    if any(h < 0 for h in hs) or 0.0 not in hs or not any(h > 0 for h in hs):
        raise ValueError("--h must include 0 (the non-elastic reference) and at least one h > 0")
    track = track or TrackSpec()
    fixed = study_changes(changes, track)
    table = []
    for path in scenarios:
        name = load_scenario(path, fmu_dir=fmu_dir, changes=fixed).system.name
        points = with_track([{"parameters.h": float(h)} for h in hs], track)
        rows = run_loco_points(path, points, fixed, fmu_dir, out, f"{name}_h", workers, resume, progress)
        write_csv(out / f"{name}_h_runs.csv", rows)
        write_csv(out / f"{name}_h.csv", loco_seed_means(rows, ["h"]))
        table += [{"scenario": name, **red, "paper_percent": PAPER_REDUCTION.get(name)} for red in _cuts(rows)]
    write_json(out / "reduction.json", {"track": track.describe(), "changes": fixed.as_dict(), "rows": table})
    return table
