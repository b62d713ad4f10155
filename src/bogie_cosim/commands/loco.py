"""Locomotive commands (paper §5): verification against the monolithic model and the Figs. 21–27 studies.

* ``loco-verify SCENARIO``: co-simulated hunting growth rate against the monolithic eigenvalue;
* ``loco-h SCENARIO --out DIR``: max track shift force and frame displacement against h, per k_c;
* ``loco-cy SCENARIO --out DIR``: the same against the drive's lateral damper c_y;
* ``loco-critical SCENARIO --out DIR``: nonlinear (and linear) critical speed against h;
* ``loco-reduction --out DIR``: the cut of max track shift force at the best h against h = 0.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
from pathlib import Path
from typing import Any

from bogie_core.linear import critical_speed

from ..io import atomic_write_text, savefig, write_json
from ..locomotive import decay_rate, locomotive_of
from ..progress import ProgressBar
from ..scenario import load_scenario
from ..studies.loco_critical import METHOD, critical_speed_vs_h
from ..studies.loco_sweep import (
    CY_VALUES,
    H_VALUES,
    cy_points,
    h_points,
    reductions,
    run_points,
    track_overrides,
)

#: The paper's §5 reductions of max track shift force, flexible against non-elastic, percent.
PAPER_REDUCTION = {"locomotive1": 45.0, "locomotive2": 34.0}
DEFAULT_SCENARIOS = [Path("scenarios/locomotive1.toml"), Path("scenarios/locomotive2.toml")]


def _common(p: argparse.ArgumentParser, scenario: bool = True) -> None:
    if scenario:
        p.add_argument("scenario", type=Path, help="locomotive scenario (TOML)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by its dotted path (repeatable)")
    p.add_argument("--stop", type=float, default=None, help="stop time of every run, s")
    p.add_argument("--fmu-dir", type=Path, default=Path("fmus"), help="directory of the FMUs (default fmus/)")


def _study(p: argparse.ArgumentParser) -> None:
    p.add_argument("--track-file", type=Path, default=None,
                   help="track alignment CSV (distance_m, alignment_m) for every wheelset (default: the "
                        "scenario's track, ideal)")
    p.add_argument("--out", type=Path, required=True, help="output directory")


def register(sub: argparse._SubParsersAction) -> None:
    v = sub.add_parser("loco-verify", help="locomotive co-simulation against the monolithic eigenvalues")
    _common(v)
    v.add_argument("--json", action="store_true", help="print JSON")
    v.set_defaults(func=run_verify)
    h = sub.add_parser("loco-h", help="track shift force and frame displacement against h (Figs. 21/22/24/25)")
    _common(h)
    _study(h)
    h.add_argument("--h", dest="hs", type=float, nargs="+", default=list(H_VALUES), help="swing-rod lengths, m")
    h.add_argument("--kc", dest="kcs", type=float, nargs="+", default=[0.0, 0.34e6],
                   help="hollow-shaft coupling stiffnesses, N/m (default 0 and 0.34e6)")
    h.set_defaults(func=run_h)
    c = sub.add_parser("loco-cy", help="track shift force and displacements against c_y (Figs. 23/26)")
    _common(c)
    _study(c)
    c.add_argument("--cy", dest="cys", type=float, nargs="+", default=list(CY_VALUES),
                   help="lateral damper values, N s/m")
    c.set_defaults(func=run_cy)
    k = sub.add_parser("loco-critical", help="nonlinear critical speed against h (Fig. 27)")
    _common(k)
    k.add_argument("--out", type=Path, required=True, help="output directory")
    k.add_argument("--h", dest="hs", type=float, nargs="+", default=list(H_VALUES), help="swing-rod lengths, m")
    k.add_argument("--vmin-kmh", type=float, default=100.0)
    k.add_argument("--vmax-kmh", type=float, default=400.0)
    k.add_argument("--tol-kmh", type=float, default=5.0)
    k.add_argument("--y0", type=float, default=5e-3, help="initial lateral displacement of wheelset 1, m")
    k.set_defaults(func=run_critical)
    r = sub.add_parser("loco-reduction", help="cut of max track shift force at the best h against h = 0")
    _common(r, scenario=False)
    _study(r)
    r.add_argument("--scenarios", type=Path, nargs="+", default=DEFAULT_SCENARIOS)
    r.add_argument("--h", dest="hs", type=float, nargs="+", default=list(H_VALUES), help="swing-rod lengths, m")
    r.set_defaults(func=run_reduction)


def _overrides(args: argparse.Namespace) -> list[str]:
    out = list(args.overrides)
    if args.stop is not None:
        if not args.stop > 0:
            raise ValueError(f"--stop = {args.stop:g}: expected a time > 0 s")
        out.append(f"simulation.stop={args.stop}")
    return out + track_overrides(getattr(args, "track_file", None))


def _write_rows(path: Path, rows: list[dict[str, Any]]) -> None:
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=keys, restval="")
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def _bar(total: int, desc: str) -> tuple[ProgressBar, Any]:
    bar = ProgressBar(total, desc, unit="run")
    return bar, bar.update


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


def _plot_h(rows: list[dict[str, Any]], title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.5))
    for kc in sorted({r["k_c"] for r in rows}):
        sel = sorted((r for r in rows if r["k_c"] == kc), key=lambda r: r["h"])
        h = [r["h"] for r in sel]
        label = f"k_c = {kc / 1e6:g} kN/mm"
        for key, style in (("bogie1_front_H_kN", "o-"), ("bogie1_rear_H_kN", "s--"),
                           ("bogie2_front_H_kN", "^-"), ("bogie2_rear_H_kN", "v--")):
            ax1.plot(h, [r.get(key, math.nan) for r in sel], style, ms=4, label=f"{key.split('_H')[0]}, {label}")
        ax2.plot(h, [r.get("max_frame_y_rel_mm", math.nan) for r in sel], "o-", ms=4, label=label)
    ax1.set_xlabel("swing-rod length h, m")
    ax1.set_ylabel("max |track shift force|, kN")
    ax2.set_xlabel("swing-rod length h, m")
    ax2.set_ylabel("max |frame lateral rel. to track|, mm")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title)
    savefig(fig, path)


def run_h(args: argparse.Namespace) -> int:
    if any(h < 0 for h in args.hs) or any(k < 0 for k in args.kcs):
        raise ValueError("--h and --kc must be >= 0")
    points = h_points(args.hs, args.kcs)
    bar, update = _bar(len(points), "loco-h")
    rows = run_points(args.scenario, points, _overrides(args), args.fmu_dir, progress=update)
    bar.close()
    _write_rows(args.out / "loco_h.csv", rows)
    write_json(args.out / "reduction.json", {"scenario": str(args.scenario), "reductions": reductions(rows)})
    _plot_h(rows, f"{args.scenario.stem}: against the swing-rod length", args.out / "loco_h.png")
    for r in reductions(rows):
        print(f"k_c = {r['k_c']:g} N/m: best h = {r['best_h']:g} m, max |H| {r['best_value']:.2f} kN against "
              f"{r['h0_value']:.2f} kN at h = 0: cut {r['reduction_percent']:.1f} %")
    print(args.out / "loco_h.csv")
    return 0


def run_cy(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if any(c < 0 for c in args.cys):
        raise ValueError("--cy must be >= 0")
    points = cy_points(args.cys)
    bar, update = _bar(len(points), "loco-cy")
    rows = run_points(args.scenario, points, _overrides(args), args.fmu_dir, progress=update)
    bar.close()
    _write_rows(args.out / "loco_cy.csv", rows)
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    cy = [r["c_y"] / 1e3 for r in rows]
    for key in ("bogie1_front_H_kN", "bogie1_rear_H_kN", "bogie2_front_H_kN", "bogie2_rear_H_kN"):
        axes[0].plot(cy, [r.get(key, math.nan) for r in rows], "o-", ms=4, label=key.split("_H")[0])
    axes[1].plot(cy, [r.get("max_frame_y_rel_mm", math.nan) for r in rows], "o-", ms=4)
    axes[2].plot(cy, [r.get("max_drive_rel_mm", math.nan) for r in rows], "o-", ms=4)
    for ax, label in zip(axes, ("max |track shift force|, kN", "max |frame lateral rel. to track|, mm",
                                "max |drive relative to frame|, mm")):
        ax.set_xlabel("lateral damper c_y, kN s/m")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{args.scenario.stem}: against the drive's lateral damper")
    savefig(fig, args.out / "loco_cy.png")
    print(args.out / "loco_cy.csv")
    return 0


def run_critical(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if not 3.6 <= args.vmin_kmh < args.vmax_kmh or not args.tol_kmh > 0:
        raise ValueError("expected 3.6 <= --vmin-kmh < --vmax-kmh and --tol-kmh > 0")
    if any(h < 0 for h in args.hs):
        raise ValueError("--h must be >= 0")
    overrides = _overrides(args)
    stop = {"stop": args.stop} if args.stop is not None else {}
    rows = critical_speed_vs_h(args.scenario, args.hs, args.vmin_kmh, args.vmax_kmh, args.tol_kmh, overrides,
                               args.fmu_dir, progress=print, y0=args.y0, **stop)
    _write_rows(args.out / "loco_critical.csv", rows)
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
    table = []
    overrides = _overrides(args)
    for path in args.scenarios:
        name = load_scenario(path, overrides, fmu_dir=args.fmu_dir).system.name
        points = [{"parameters.h": float(h)} for h in args.hs]
        bar, update = _bar(len(points), name)
        rows = run_points(path, points, overrides, args.fmu_dir, progress=update)
        bar.close()
        _write_rows(args.out / f"{name}_h.csv", rows)
        for red in reductions(rows):
            table.append({"scenario": name, **red, "paper_percent": PAPER_REDUCTION.get(name)})
    write_json(args.out / "reduction.json", {"track_file": str(args.track_file) if args.track_file else None,
                                             "overrides": overrides, "rows": table})
    print(f"{'scenario':14s} {'best h m':>9s} {'H(h=0) kN':>10s} {'H(best) kN':>11s} {'cut %':>7s} {'paper %':>8s}")
    for t in table:
        print(f"{t['scenario']:14s} {t['best_h']:9.2f} {t['h0_value']:10.2f} {t['best_value']:11.2f} "
              f"{t['reduction_percent']:7.1f} {t['paper_percent'] or float('nan'):8.1f}")
    print(args.out / "reduction.json")
    return 0
