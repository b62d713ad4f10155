"""Locomotive commands (paper §5): verification against the monolithic model and the Figs. 21–27 studies.

* ``loco-verify SCENARIO``: co-simulated hunting growth rate against the monolithic eigenvalue;
* ``loco-h SCENARIO --out DIR``: max track shift force and frame displacement against h, per k_c;
* ``loco-cy SCENARIO --out DIR``: the same against the drive's lateral damper c_y;
* ``loco-critical SCENARIO --out DIR``: nonlinear (and linear) critical speed against h (ideal track);
* ``loco-reduction --out DIR``: the cut of max track shift force at the best h against h = 0.

loco-h, loco-cy and loco-reduction run on DB-high track over seeds 1–5 by default
(:mod:`~bogie_cosim.studies.track_seeds`) and write every run (``*_runs.csv``) and
the mean and spread over the seeds (``*.csv``).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from bogie_core.linear import critical_speed

from ..analysis.locomotive import decay_rate
from ..output.figures import plot_setup
from ..output.files import savefig, write_json
from ..output.progress import ProgressBar
from ..scenario.core_model import locomotive_of
from ..scenario.load import load_scenario
from ..studies.common import errorbar, write_csv
from ..studies.loco_critical import METHOD, critical_speed_vs_h
from ..studies.loco_sweep import (
    CY_VALUES,
    LOCO_H_VALUES,
    cy_points,
    h_points,
    loco_seed_means,
    run_loco_points,
    with_track,
)
from ..studies.reduction import describe, reductions
from ..studies.track_seeds import TrackSpec, as_overrides, check_no_track_overrides, leading_wheelset_at_rest
from ._track import add_track_arguments, track_spec
from .commands import add_command
from .options import add_fmu_dir, add_out

#: The paper's §5 reductions of max track shift force, flexible against non-elastic, percent.
PAPER_REDUCTION = {"locomotive1": 45.0, "locomotive2": 34.0}
DEFAULT_SCENARIOS = [Path("scenarios/locomotive1.toml"), Path("scenarios/locomotive2.toml")]


def _common(p: argparse.ArgumentParser, scenario: bool = True) -> None:
    if scenario:
        p.add_argument("scenario", type=Path, help="locomotive scenario (TOML)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by its dotted path (repeatable)")
    p.add_argument("--stop", type=float, default=None, help="stop time of every run, s")
    add_fmu_dir(p)


def _study(p: argparse.ArgumentParser) -> None:
    add_track_arguments(p)
    add_out(p, "CSV and PNG")


def register(sub: argparse._SubParsersAction) -> None:
    v = add_command(sub, "loco-verify")
    _common(v)
    v.set_defaults(func=run_verify, native_json=True)
    h = add_command(sub, "loco-h")
    _common(h)
    _study(h)
    h.add_argument("--h", dest="hs", type=float, nargs="+", default=list(LOCO_H_VALUES), help="swing-rod lengths, m")
    h.add_argument("--kc", dest="kcs", type=float, nargs="+", default=[0.0, 0.34e6],
                   help="hollow-shaft coupling stiffnesses, N/m (default 0 and 0.34e6)")
    h.set_defaults(func=run_h)
    c = add_command(sub, "loco-cy")
    _common(c)
    _study(c)
    c.add_argument("--cy", dest="cys", type=float, nargs="+", default=list(CY_VALUES),
                   help="lateral damper values, N s/m")
    c.set_defaults(func=run_cy)
    k = add_command(sub, "loco-critical")
    _common(k)
    add_out(k, "CSV and PNG")
    k.add_argument("--h", dest="hs", type=float, nargs="+", default=list(LOCO_H_VALUES), help="swing-rod lengths, m")
    k.add_argument("--vmin-kmh", type=float, default=100.0, help="lowest speed of the bisection, km/h (default 100)")
    k.add_argument("--vmax-kmh", type=float, default=400.0, help="highest speed of the bisection, km/h (default 400)")
    k.add_argument("--tol-kmh", type=float, default=5.0, help="bisection tolerance, km/h (default 5)")
    k.add_argument("--y0", type=float, default=5e-3, help="initial lateral displacement of wheelset 1, m")
    k.set_defaults(func=run_critical)
    r = add_command(sub, "loco-reduction")
    _common(r, scenario=False)
    _study(r)
    r.add_argument("--scenario-files", "--scenarios", dest="scenarios", type=Path, nargs="+",
                   default=DEFAULT_SCENARIOS, metavar="TOML",
                   help="locomotive scenario files (default: locomotive1 and locomotive2; --scenarios: deprecated)")
    r.add_argument("--h", dest="hs", type=float, nargs="+", default=list(LOCO_H_VALUES), help="swing-rod lengths, m")
    r.set_defaults(func=run_reduction)


def _overrides(args: argparse.Namespace, track: TrackSpec | None = None) -> list[str]:
    """The user's --set overrides and --stop; for a study on ``track``, first the leading wheelset
    starts centred on a track (a --set of its y0 still wins), and --set may not choose the track."""
    out = list(args.overrides)
    if args.stop is not None:
        if not args.stop > 0:
            raise ValueError(f"--stop = {args.stop:g}: expected a time > 0 s")
        out.append(f"simulation.stop={args.stop}")
    if track is None:
        return out
    check_no_track_overrides(args.overrides)
    return as_overrides(leading_wheelset_at_rest(track, "wheelset_1")) + out


def _bar(total: int, desc: str) -> tuple[ProgressBar, Any]:
    bar = ProgressBar(total, desc, unit="run")
    return bar, bar.update


def _cuts(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The reductions of max |H| and of the max 2 m sliding mean, per k_c."""
    return [r for metric in ("max_H_kN", "max_H2m_kN") for r in reductions(rows, metric)]


#: Track-shift-force curves of the study plots: row key, line style.
CURVES = (("bogie1_front_H_kN", "o-"), ("bogie1_rear_H_kN", "s--"), ("bogie2_front_H_kN", "^-"),
          ("bogie2_rear_H_kN", "v--"), ("max_H2m_kN", "d:"))


def _curve_label(key: str) -> str:
    return "2 m sliding mean, max" if key == "max_H2m_kN" else "max |H| " + key.split("_H")[0]


def run_verify(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario, _overrides(args), fmu_dir=args.fmu_dir)
    rate, mode = decay_rate(scenario)
    from orchestrator.execution import Simulation

    with Simulation(scenario.system) as sim:
        cs = critical_speed(locomotive_of(sim), 600 / 3.6)
    record = {"scenario": scenario.system.name, "speed_kmh": scenario.speed_ms * 3.6,
              "instances": len(scenario.system.instances), "step_s": scenario.system.step,
              "cosim_decay_rate_1_per_s": rate, "eigenvalue_real_1_per_s": mode.eigenvalue.real,
              "difference_1_per_s": rate - mode.eigenvalue.real, "hunting_frequency_hz": mode.frequency_hz,
              "mode": mode.label, "linear_critical_speed_kmh": cs.speed_kmh}
    if args.json:
        print(json.dumps(record, indent=2))
    else:
        print(f"{record['scenario']} at {record['speed_kmh']:g} km/h ({record['instances']} instances, "
              f"step {record['step_s']:g} s): co-simulated growth rate {rate:+.5f} 1/s, "
              f"Re λ {mode.eigenvalue.real:+.5f} 1/s (difference {rate - mode.eigenvalue.real:+.1e}), "
              f"{mode.label} at {mode.frequency_hz:.3f} Hz; linear critical speed "
              f"{'stable to 600' if cs.speed_kmh is None else f'{cs.speed_kmh:.1f}'} km/h")
    return 0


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


def run_h(args: argparse.Namespace) -> int:
    if any(h < 0 for h in args.hs) or any(k < 0 for k in args.kcs):
        raise ValueError("--h and --kc must be >= 0")
    track = track_spec(args)
    overrides = _overrides(args, track)
    points = with_track(h_points(args.hs, args.kcs), track)
    bar, update = _bar(len(points), "loco-h")
    rows = run_loco_points(args.scenario, points, overrides, args.fmu_dir, progress=update)
    bar.close()
    write_csv(args.out / "loco_h_runs.csv", rows)
    means = loco_seed_means(rows, ["k_c", "h"])
    write_csv(args.out / "loco_h.csv", means)
    write_json(args.out / "reduction.json", {"scenario": str(args.scenario), "track": track.describe(),
                                             "overrides": overrides, "reductions": _cuts(rows)})
    _plot_h(means, f"{args.scenario.stem}: against the swing-rod length, {track.title()}", args.out / "loco_h.png")
    for r in _cuts(rows):
        print(describe(r))
    print(args.out / "loco_h.csv")
    return 0


def run_cy(args: argparse.Namespace) -> int:
    plt = plot_setup()
    if any(c < 0 for c in args.cys):
        raise ValueError("--cy must be >= 0")
    track = track_spec(args)
    overrides = _overrides(args, track)
    points = with_track(cy_points(args.cys), track)
    bar, update = _bar(len(points), "loco-cy")
    rows = run_loco_points(args.scenario, points, overrides, args.fmu_dir, progress=update)
    bar.close()
    write_csv(args.out / "loco_cy_runs.csv", rows)
    means = sorted(loco_seed_means(rows, ["c_y"]), key=lambda r: r["c_y"])
    write_csv(args.out / "loco_cy.csv", means)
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
    fig.suptitle(f"{args.scenario.stem}: against the drive's lateral damper, {track.title()}", fontsize=10)
    savefig(fig, args.out / "loco_cy.png")
    print(args.out / "loco_cy.csv")
    return 0


def run_critical(args: argparse.Namespace) -> int:
    plt = plot_setup()
    if not 3.6 <= args.vmin_kmh < args.vmax_kmh or not args.tol_kmh > 0:
        raise ValueError("expected 3.6 <= --vmin-kmh < --vmax-kmh and --tol-kmh > 0")
    if any(h < 0 for h in args.hs):
        raise ValueError("--h must be >= 0")
    overrides = _overrides(args)
    stop = {"stop": args.stop} if args.stop is not None else {}
    rows = critical_speed_vs_h(args.scenario, args.hs, args.vmin_kmh, args.vmax_kmh, args.tol_kmh, overrides,
                               args.fmu_dir, progress=print, y0=args.y0, **stop)
    write_csv(args.out / "loco_critical.csv", rows)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    h = [r["h"] for r in rows]
    ax.plot(h, [r["nonlinear_critical_speed_kmh"] or math.nan for r in rows], "o-", label="nonlinear (co-simulation)")
    ax.plot(h, [r["linear_critical_speed_kmh"] or math.nan for r in rows], "s--", label="linear (eigenvalues)")
    ax.set_xlabel("swing-rod length h, m")
    ax.set_ylabel("critical speed, km/h")
    ax.set_title(f"{args.scenario.stem}: critical speed against h\n({METHOD})", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    savefig(fig, args.out / "loco_critical.png")
    print(args.out / "loco_critical.csv")
    return 0


def run_reduction(args: argparse.Namespace) -> int:
    if any(h < 0 for h in args.hs) or 0.0 not in args.hs or not any(h > 0 for h in args.hs):
        raise ValueError("--h must include 0 (the non-elastic reference) and at least one h > 0")
    track = track_spec(args)
    overrides = _overrides(args, track)
    table = []
    for path in args.scenarios:
        name = load_scenario(path, overrides, fmu_dir=args.fmu_dir).system.name
        points = with_track([{"parameters.h": float(h)} for h in args.hs], track)
        bar, update = _bar(len(points), name)
        rows = run_loco_points(path, points, overrides, args.fmu_dir, progress=update)
        bar.close()
        write_csv(args.out / f"{name}_h_runs.csv", rows)
        write_csv(args.out / f"{name}_h.csv", loco_seed_means(rows, ["h"]))
        table += [{"scenario": name, **red, "paper_percent": PAPER_REDUCTION.get(name)} for red in _cuts(rows)]
    write_json(args.out / "reduction.json", {"track": track.describe(), "overrides": overrides, "rows": table})
    for t in table:
        paper = t["paper_percent"]
        print(f"{t['scenario']} (paper {'?' if paper is None else f'{paper:g}'} %): {describe(t)}")
    print(args.out / "reduction.json")
    return 0
