"""Paper §1.3, Figs. 6, 7 and 9: the drive suspension frequency f_y and damping ξ_y on AAR5 track.

Every run: the bogie of docs/model.md §6 with both drives at (f_y, ξ_y), 200 km/h (the
linear model's hunting frequency there is 2.0 Hz), FRA class 5 alignment over
1–80 m, conicity 0.15, starting centred. Results per run are the maxima over the run
(after the 10 m fade-in of the track); a study averages them over the track seeds.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bogie_core.assessment import cross_phase

from ..analysis.rank_correlation import spearman
from ..output.figures import label_axes, plot_setup
from ..output.files import savefig
from .common import (
    NO_DRIVE,
    RIGID,
    TRACK,
    Claim,
    Run,
    StudyOptions,
    assessment_row,
    flexible,
    hunting_frequency,
    mean_over_seeds,
    ok,
    run_all,
    write_claims,
    write_csv,
)
from .places import FRAME, FRONT_WHEELSET, REAR_WHEELSET, Signal

SPEED_KMH = 200.0
METRICS = ["H_front_kN", "H_rear_kN", "H_max_kN", "H2m_max_kN", "frame_y_mm", "frame_rel_track_mm",
           "frame_psi_mrad", "drive_rel_mm"]
#: Signals kept in memory per run (decimated to 10 ms) for the frame relative to the track and the phase.
FRAME_Y, FRAME_PSI = Signal(FRAME, "y"), Signal(FRAME, "psi")
TRACK_FRONT, TRACK_REAR = Signal(FRONT_WHEELSET, "y_track"), Signal(REAR_WHEELSET, "y_track")
RECORD = (FRAME_Y, FRAME_PSI, TRACK_FRONT, TRACK_REAR)


def grid(quick: bool) -> list[float]:
    """f_y values of the sweep, Hz."""
    if quick:
        return [1.0, 1.5, 2.0, 2.5, 3.0, 4.0]
    return [0.5, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 2.75, 3.0, 3.5, 4.0, 5.0, 6.0]


def seeds(quick: bool) -> tuple[int, ...]:
    """Track seeds (every configuration runs on the same tracks)."""
    return (1,) if quick else (1, 2, 3)


def duration(quick: bool) -> float:
    """Run length, s (200 km/h: 55.6 m/s)."""
    return 8.0 if quick else 15.0


def _row(run: Run, summary: dict[str, Any], mem) -> dict[str, Any]:
    cfg = run.config
    f_y, xi = cfg.front if cfg.front else (float("nan"), float("nan"))
    # the frame centre relative to the mean track alignment under its two axles (10 ms samples)
    rel = mem[FRAME_Y] - 0.5 * (mem[TRACK_FRONT] + mem[TRACK_REAR])
    return {"case": cfg.case, "f_y_Hz": f_y, "xi_y": xi, "seed": run.seed, **assessment_row(summary),
            "frame_rel_track_mm": float(abs(rel).max() * 1e3)}


def _runs(configs, opts: StudyOptions) -> list[Run]:
    return [Run(c, SPEED_KMH, duration(opts.quick), irregularity=TRACK, seed=s, record=RECORD)
            for c in configs for s in seeds(opts.quick)]


def _references(rows: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    means = mean_over_seeds([r for r in rows if r["case"] != "flexible"], METRICS, ["case"])
    return {m["case"]: m for m in means}


# -- Fig. 6 -------------------------------------------------------------------------------
def fig6(opts: StudyOptions) -> list[Claim]:
    """Track shift force and frame displacement against f_y (ξ_y = 0.3), with the no-drive and rigid references."""
    configs = [NO_DRIVE, RIGID, *(flexible(f, 0.3) for f in grid(opts.quick))]
    rows = run_all(_runs(configs, opts), opts, "fig6", _row, memory=True)
    write_csv(opts.out / "fig6_runs.csv", rows)
    flex = sorted(mean_over_seeds([r for r in rows if r["case"] == "flexible"], METRICS,
                                  ["case", "f_y_Hz", "xi_y"]), key=lambda r: r["f_y_Hz"])
    refs = _references(rows)
    write_csv(opts.out / "fig6.csv", [*refs.values(), *flex])
    f_h = hunting_frequency(NO_DRIVE, SPEED_KMH)
    _plot_fy(flex, refs, f_h, opts.out / "fig6.png", "Fig. 6: FRA5 track, 200 km/h, xi_y = 0.3")
    best = min(flex, key=lambda r: r["H_max_kN"])
    best_frame = min(flex, key=lambda r: r["frame_y_mm"])
    best_rel = min(flex, key=lambda r: r["frame_rel_track_mm"])
    none, rigid = refs["none"], refs["rigid"]
    claims = [
        Claim("6", "track shift force is lowest when f_y is close to the hunting frequency",
              f"min of max|H| {best['H_max_kN']:.2f} kN at f_y = {best['f_y_Hz']:g} Hz; hunting frequency "
              f"{f_h:.2f} Hz (no drive {none['H_max_kN']:.2f} kN, rigid {rigid['H_max_kN']:.2f} kN)",
              "|f_y(min) - f_hunting| <= 0.5 Hz and min < no drive",
              abs(best["f_y_Hz"] - f_h) <= 0.5 and best["H_max_kN"] < none["H_max_kN"],
              {"f_y_at_min_Hz": best["f_y_Hz"], "H_min_kN": best["H_max_kN"], "hunting_Hz": f_h,
               "H_none_kN": none["H_max_kN"], "H_rigid_kN": rigid["H_max_kN"]}),
        Claim("6", "frame displacement is lowest when f_y is close to the hunting frequency",
              f"min of max|y_frame| {best_frame['frame_y_mm']:.2f} mm at f_y = {best_frame['f_y_Hz']:g} Hz "
              f"(no drive {none['frame_y_mm']:.2f} mm, rigid {rigid['frame_y_mm']:.2f} mm)",
              "|f_y(min) - f_hunting| <= 0.5 Hz",
              abs(best_frame["f_y_Hz"] - f_h) <= 0.5,
              {"f_y_at_min_Hz": best_frame["f_y_Hz"], "frame_min_mm": best_frame["frame_y_mm"],
               "frame_none_mm": none["frame_y_mm"], "frame_rigid_mm": rigid["frame_y_mm"]}),
        Claim("6", "(same claim, frame measured relative to the track under its axles)",
              f"min of max|y_frame - y_track| {best_rel['frame_rel_track_mm']:.2f} mm at f_y = "
              f"{best_rel['f_y_Hz']:g} Hz (no drive {none['frame_rel_track_mm']:.2f} mm, rigid "
              f"{rigid['frame_rel_track_mm']:.2f} mm)", "|f_y(min) - f_hunting| <= 0.5 Hz",
              abs(best_rel["f_y_Hz"] - f_h) <= 0.5,
              {"f_y_at_min_Hz": best_rel["f_y_Hz"], "frame_rel_min_mm": best_rel["frame_rel_track_mm"],
               "frame_rel_none_mm": none["frame_rel_track_mm"], "frame_rel_rigid_mm": rigid["frame_rel_track_mm"]}),
        Claim("6", "the flexible suspension reduces the track shift force against the rigid connection",
              f"{best['H_max_kN']:.2f} kN (best f_y) vs {rigid['H_max_kN']:.2f} kN rigid "
              f"({100 * (1 - best['H_max_kN'] / rigid['H_max_kN']):.0f} % lower)",
              "min over f_y < rigid", best["H_max_kN"] < rigid["H_max_kN"],
              {"reduction_percent": 100 * (1 - best["H_max_kN"] / rigid["H_max_kN"])}),
    ]
    write_claims(opts.out / "fig6_claims.json", claims)
    return claims


#: fig6.png's panels: (curves as (column, legend), the column the references are drawn for, y label).
#: max |H| over both axles is the upper of the two axle curves, so it is not drawn as a third one.
FY_PANELS = (
    ((("H_front_kN", "front axle"), ("H_rear_kN", "rear axle")), ("H_max_kN", "larger axle"), "max |H|, kN"),
    ((("frame_y_mm", "frame"), ("frame_rel_track_mm", "frame rel. to the track")), ("frame_y_mm", "frame"),
     "max |y_frame|, mm"),
    ((("frame_psi_mrad", "frame yaw"),), ("frame_psi_mrad", "frame yaw"), "max |psi_frame|, mrad"),
)
REFERENCE_NAMES = {"none": "no drive", "rigid": "rigid drive"}


def _plot_fy(flex, refs, f_h, path: Path, title: str) -> Path:
    plt = plot_setup()
    f = [r["f_y_Hz"] for r in flex]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for ax, (curves, (ref_key, ref_what), unit) in zip(axes, FY_PANELS):
        for key, legend in curves:
            ax.plot(f, [r[key] for r in flex], "o-", label=legend)
        for case, style in (("none", "--"), ("rigid", ":")):
            if case in refs:
                ax.axhline(refs[case][ref_key], color="k", ls=style, lw=1,
                           label=f"{REFERENCE_NAMES[case]}" + (f", {ref_what}" if len(curves) > 1 else ""))
        ax.axvline(f_h, color="grey", lw=0.8)
        label_axes(ax, "f_y, Hz (grey: hunting frequency)", unit)
    fig.suptitle(title)
    return savefig(fig, path)


# -- Fig. 7 -------------------------------------------------------------------------------
def xi_values(quick: bool) -> list[float]:
    return [0.1, 0.3, 1.0] if quick else [0.1, 0.2, 0.3, 0.6, 1.0]


def fig7_grid(quick: bool) -> list[float]:
    return [1.5, 2.0, 2.5, 3.0] if quick else [1.0, 1.5, 1.75, 2.0, 2.25, 2.5, 3.0, 4.0]


def fig7(opts: StudyOptions) -> list[Claim]:
    """Track shift force against f_y for several ξ_y."""
    configs = [NO_DRIVE, *(flexible(f, xi) for xi in xi_values(opts.quick) for f in fig7_grid(opts.quick))]
    rows = run_all(_runs(configs, opts), opts, "fig7", _row, memory=True)
    write_csv(opts.out / "fig7_runs.csv", rows)
    flex = mean_over_seeds([r for r in rows if r["case"] == "flexible"], METRICS, ["case", "f_y_Hz", "xi_y"])
    none = _references(rows)["none"]
    write_csv(opts.out / "fig7.csv", [none, *sorted(flex, key=lambda r: (r["xi_y"], r["f_y_Hz"]))])
    f_h = hunting_frequency(NO_DRIVE, SPEED_KMH)
    plt = plot_setup()
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    by_xi: dict[float, list[dict[str, Any]]] = {}
    for r in flex:
        by_xi.setdefault(r["xi_y"], []).append(r)
    for xi, rs in sorted(by_xi.items()):
        rs.sort(key=lambda r: r["f_y_Hz"])
        ax.plot([r["f_y_Hz"] for r in rs], [r["H_max_kN"] for r in rs], "o-", label=f"xi_y = {xi:g}")
    ax.axhline(none["H_max_kN"], color="k", ls="--", lw=1, label="no drive")
    ax.axvline(f_h, color="grey", lw=0.8)
    label_axes(ax, "f_y, Hz (grey: hunting frequency)", "max |H| (max over axles), kN", "Fig. 7: FRA5, 200 km/h")
    savefig(fig, opts.out / "fig7.png")
    # at the f_y nearest the hunting frequency (narrow band of hunting frequencies): H against ξ
    f_near = min(fig7_grid(opts.quick), key=lambda f: abs(f - f_h))
    at = {xi: next(r["H_max_kN"] for r in rs if r["f_y_Hz"] == f_near) for xi, rs in by_xi.items()}
    xis = sorted(at)
    widths = {xi: sum(1 for r in rs if r["H_max_kN"] < none["H_max_kN"]) for xi, rs in by_xi.items()}
    tuned = {xi: min(rs, key=lambda r: r["H_max_kN"]) for xi, rs in by_xi.items()}
    claims = [
        Claim("7", "when the range of hunting frequency is small, a smaller xi_y reduces the track shift force "
                   "(read: f_y at the hunting frequency)",
              f"max|H| at f_y = {f_near:g} Hz: "
              + ", ".join(f"xi {xi:g}: {at[xi]:.2f} kN" for xi in xis),
              f"H(xi={xis[0]:g}) < H(xi={xis[-1]:g}) at the f_y nearest the hunting frequency ({f_h:.2f} Hz)",
              at[xis[0]] < at[xis[-1]],
              {"f_y_Hz": f_near, "H_by_xi_kN": at, "points_below_no_drive_by_xi": widths}),
        Claim("7", "(same claim, read: f_y tuned to the best value for each xi_y)",
              "min over f_y of max|H|: " + ", ".join(
                  f"xi {xi:g}: {tuned[xi]['H_max_kN']:.2f} kN at {tuned[xi]['f_y_Hz']:g} Hz" for xi in xis),
              f"min over f_y for xi={xis[0]:g} < for xi={xis[-1]:g}",
              tuned[xis[0]]["H_max_kN"] < tuned[xis[-1]]["H_max_kN"],
              {"H_min_by_xi_kN": {xi: r["H_max_kN"] for xi, r in tuned.items()},
               "f_y_at_min_by_xi_Hz": {xi: r["f_y_Hz"] for xi, r in tuned.items()}}),
    ]
    write_claims(opts.out / "fig7_claims.json", claims)
    return claims


# -- Fig. 9 -------------------------------------------------------------------------------
def _row9(run: Run, summary: dict[str, Any], mem) -> dict[str, Any]:
    row = _row(run, summary, mem)
    f_h = hunting_frequency(NO_DRIVE, SPEED_KMH)
    sel = mem.time >= 1.0  # after the track's fade-in
    dt = float(mem.time[1] - mem.time[0])
    f, phase = cross_phase(dt, mem[FRAME_Y][sel], mem[FRAME_PSI][sel], (0.5 * f_h, 2.0 * f_h))
    row.update({"H_ratio_rear_front": row["H_rear_kN"] / row["H_front_kN"], "phase_psi_y_deg": phase,
                "phase_at_Hz": f})
    return row


def fig9(opts: StudyOptions) -> list[Claim]:
    """Ratio of rear to front track shift force and phase of frame yaw against frame lateral, against f_y."""
    configs = [NO_DRIVE, *(flexible(f, 0.3) for f in grid(opts.quick))]
    rows = run_all(_runs(configs, opts), opts, "fig9", _row9, memory=True)
    write_csv(opts.out / "fig9_runs.csv", rows)
    keys = [*METRICS, "H_ratio_rear_front", "phase_psi_y_deg"]
    flex = sorted(mean_over_seeds([r for r in rows if r["case"] == "flexible"], keys, ["case", "f_y_Hz"]),
                  key=lambda r: r["f_y_Hz"])
    none = mean_over_seeds([r for r in rows if r["case"] == "none"], keys, ["case"])[0]
    write_csv(opts.out / "fig9.csv", [none, *flex])
    plt = plot_setup()
    fig, ax = plt.subplots(figsize=(7.5, 4.5))
    f = [r["f_y_Hz"] for r in flex]
    ax.plot(f, [r["H_ratio_rear_front"] for r in flex], "o-", label="H_rear / H_front")
    ax.axhline(none["H_ratio_rear_front"], color="k", ls="--", lw=1, label="no drive")
    ax.set_xlabel("f_y, Hz")
    ax.set_ylabel("ratio of max |H|, rear / front")
    ax2 = ax.twinx()
    ax2.plot(f, [r["phase_psi_y_deg"] for r in flex], "s-", color="tab:red", label="phase psi_f - y_f")
    ax2.set_ylabel("phase of frame yaw vs lateral, deg", color="tab:red")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="upper right", fontsize=8)
    ax.set_title("Fig. 9: FRA5, 200 km/h, xi_y = 0.3")
    savefig(fig, opts.out / "fig9.png")
    ratios = np.array([r["H_ratio_rear_front"] for r in flex])
    dev = np.abs(ratios - 1.0)
    rho = spearman(f, dev) if len(f) > 2 else float("nan")
    phase_dev = np.abs(np.abs([r["phase_psi_y_deg"] for r in flex]) - 90.0)
    rho_phase = spearman(phase_dev, dev) if len(f) > 2 else float("nan")
    all_runs = ok(rows)
    rear_bigger = sum(1 for r in all_runs if r["H_rear_kN"] > r["H_front_kN"]) / max(1, len(all_runs))
    claims = [
        Claim("9", "the rear wheelset's track shift force is usually bigger than the front's",
              f"rear > front in {100 * rear_bigger:.0f} % of the runs; ratio {ratios.min():.2f}-{ratios.max():.2f}",
              "rear > front in more than half of the runs", rear_bigger > 0.5, {"share_rear_bigger": rear_bigger}),
        Claim("9", "a smaller drive stiffness (lower f_y) balances the front and rear track shift forces",
              f"|ratio - 1| = {dev[0]:.2f} at f_y = {f[0]:g} Hz, {dev[-1]:.2f} at {f[-1]:g} Hz; "
              f"Spearman(f_y, |ratio-1|) = {rho:.2f}",
              "Spearman rank correlation of f_y and |ratio - 1| > 0", rho > 0,
              {"spearman_fy_vs_imbalance": rho}),
        Claim("9", "the ratio follows the phase of frame yaw and lateral (equal forces at 90 deg)",
              f"Spearman(|phase| - 90 deg, |ratio - 1|) = {rho_phase:.2f}; phase "
              f"{min(r['phase_psi_y_deg'] for r in flex):.0f} to {max(r['phase_psi_y_deg'] for r in flex):.0f} deg",
              "rank correlation of ||phase|-90| and |ratio-1| > 0 (the paper: trend roughly consistent)",
              rho_phase > 0, {"spearman_phase_vs_imbalance": rho_phase}),
    ]
    write_claims(opts.out / "fig9_claims.json", claims)
    return claims
