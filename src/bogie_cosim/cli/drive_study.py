"""``bogie-cosim drive-study``: the physical-drive studies (critical speed, h and c_y sweeps, step size)."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from bogie_core.parameters import DRIVE_PRESETS

from ..output.figures import plot_setup
from ..output.files import savefig, write_json
from ..output.progress import ProgressBar
from ..studies.common import errorbar, write_csv
from ..studies.drive_common import scenario_for
from ..studies.drive_step import STEPS, joint_frequency_hz, step_study
from ..studies.drive_sweeps import (
    C_Y_VALUES,
    DRIVE_H_VALUES,
    K_C_VALUES,
    critical_speed_sweep,
    drive_seed_means,
    time_sweep,
)
from ..studies.reduction import describe, reductions
from ._track import add_track_arguments, track_spec
from .commands import add_command
from .options import add_fmu_dir, add_out, add_quiet, add_scenarios

STUDIES = ("vcrit", "h", "cy", "step")


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "drive-study")
    p.add_argument("study", choices=STUDIES, help="vcrit: linear critical speed against h; h / cy: co-simulated "
                                                  "max track shift force and displacements against h / c_y; "
                                                  "step: co-simulation error against the macro step")
    p.add_argument("--drive", choices=sorted(DRIVE_PRESETS), nargs="+", default=sorted(DRIVE_PRESETS),
                   help="Table 2 drive units to study (default: all)")
    p.add_argument("--vs", choices=("h", "c_y"), default="h", help="vcrit: sweep h (default) or c_y")
    add_out(p, "CSV and PNG")
    p.add_argument("--speed-kmh", type=float, default=None,
                   help="running speed, km/h (default 200 for h/cy, 160 for step)")
    p.add_argument("--stop", type=float, default=10.0, help="simulated time per point, s (h/cy; default 10)")
    add_track_arguments(p, aliases=("--track",))
    p.add_argument("--values", type=float, nargs="+", default=None,
                   help="h (m) or c_y (N s/m) values (default: the study's grid)")
    p.add_argument("--kj", type=float, default=None, help="step study: joint stiffness k_j, N/m (default 1e8)")
    add_scenarios(p)
    add_fmu_dir(p)
    add_quiet(p)
    p.set_defaults(func=run)


def _nan(x):
    return math.nan if x is None else x


def run_vcrit(args: argparse.Namespace) -> list[Path]:
    plt = plot_setup()
    parameter = args.vs
    values = args.values or (DRIVE_H_VALUES if parameter == "h" else C_Y_VALUES)
    k_cs = K_C_VALUES if parameter == "h" else (DRIVE_PRESETS["A"].k_c,)
    rows = [r for d in args.drive for r in critical_speed_sweep(d, values, k_cs, parameter=parameter)]
    key, scale, label = (("h_m", 1.0, "swing-rod length h, m (h = 0: drive lumped into the frame)")
                         if parameter == "h" else ("c_y_N_s_per_m", 1e-3, "lateral damper c_y, kN s/m"))
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for d in args.drive:
        for k_c, ls in zip(k_cs, ("-", "--")):
            sel = [r for r in rows if r["drive"] == d and r["k_c_N_per_m"] == k_c]
            ax.plot([r[key] * scale for r in sel], [_nan(r["critical_speed_kmh"]) for r in sel], ls, marker="o",
                    label=f"drive {d}, k_c = {k_c / 1e6:g} kN/mm")
    ax.set_xlabel(label)
    ax.set_ylabel("linear critical speed, km/h")
    ax.set_title("Table 1 bogie with two Table 2 drives")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    name = "drive_vcrit_" + ("" if parameter == "h" else "c_y_") + "".join(args.drive)
    return [write_csv(args.out / f"{name}.csv", rows), savefig(fig, args.out / f"{name}.png")]


def run_time(args: argparse.Namespace, parameter: str) -> list[Path]:
    plt = plot_setup()
    track = track_spec(args)
    speed = args.speed_kmh or 200.0
    values = args.values or (DRIVE_H_VALUES if parameter == "h" else C_Y_VALUES)
    k_cs = K_C_VALUES if parameter == "h" else (None,)
    written = []
    for d in args.drive:
        bar = ProgressBar(len(values) * len(k_cs) * len(track.samples()), f"drive {d}: {parameter}",
                          enabled=not args.quiet, unit="run")
        runs = time_sweep(d, parameter, values, scenario_for(d, args.scenarios), args.fmu_dir, k_cs, speed,
                          args.stop, track, progress=bar.update)
        bar.close()
        name = f"drive_{parameter}_{d}"
        points = drive_seed_means(runs)
        written += [write_csv(args.out / f"{name}_runs.csv", runs), write_csv(args.out / f"{name}.csv", points)]
        if parameter == "h":
            cuts = [r for m in ("H_max_kN", "H2m_max_kN")
                    for r in reductions(runs, m, h_key="h_m", kc_key="k_c_N_per_m")]
            written.append(write_json(args.out / f"{name}_reduction.json",
                                      {"drive": d, "speed_kmh": speed, "track": track.describe(), "reductions": cuts}))
            for r in cuts:
                print(f"drive {d}, {describe(r)}")
        fig, axes = plt.subplots(1, 3 if parameter == "c_y" else 2, figsize=(13, 4.2))
        scale, unit = (1.0, "m") if parameter == "h" else (1e-3, "kN s/m")
        for i, k_c in enumerate(k_cs):
            sel = sorted((r for r in points if k_c is None or r["k_c_N_per_m"] == k_c), key=lambda r: r["value"])
            tag, c = ("" if k_c is None else f", k_c = {k_c / 1e6:g} kN/mm"), f"C{i}"
            errorbar(axes[0], sel, "value", "H_front_kN", "o-", f"max |H| front axle{tag}", scale, c)
            errorbar(axes[0], sel, "value", "H_rear_kN", "s--", f"max |H| rear axle{tag}", scale, c)
            errorbar(axes[0], sel, "value", "H2m_max_kN", "d:", f"2 m sliding mean, max{tag}", scale, c)
            errorbar(axes[1], sel, "value", "frame_mm", "o-", f"frame{tag}", scale, c)
            errorbar(axes[1], sel, "value", "frame_rel_track_mm", "^:", f"frame - track{tag}", scale, c)
            if parameter == "c_y":
                errorbar(axes[2], sel, "value", "drive_rel_mm", "o-", f"drive relative to frame{tag}", scale, c)
        axes[0].set_ylabel("track shift force, kN")
        axes[1].set_ylabel("max |frame lateral displacement|, mm")
        if parameter == "c_y":
            axes[2].set_ylabel("max |drive - frame| at the drive's centre, mm")
        for ax in axes:
            ax.set_xlabel(f"{'swing-rod length h' if parameter == 'h' else 'lateral damper c_y'}, {unit}")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.suptitle(f"Drive {d} on the Table 1 bogie, {speed:g} km/h, {track.title()}", fontsize=10)
        written.append(savefig(fig, args.out / f"{name}.png"))
    return written


def run_step(args: argparse.Namespace) -> list[Path]:
    plt = plot_setup()
    speed = args.speed_kmh or 160.0
    steps = args.values or STEPS
    written = []
    for d in args.drive:
        cases = step_study(d, scenario_for(d, args.scenarios), args.fmu_dir, steps, k_j=args.kj, speed_kmh=speed)
        f_j = joint_frequency_hz(d, args.kj)
        rows = [{"drive": c.drive, "k_j_N_per_m": c.k_j, "joint_mode_hz": f_j, "algorithm": c.algorithm,
                 "order": c.order, "step_s": c.step_s, "omega_j_step": 2 * math.pi * f_j * c.step_s,
                 "stable": c.stable, "accurate": c.accurate, "err_frame_y": c.err_frame_y,
                 "err_H_front": c.err_H_front} for c in cases]
        name = f"drive_step_{d}" + ("" if args.kj is None else f"_kj{args.kj:g}")
        written.append(write_csv(args.out / f"{name}.csv", rows))
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for alg, order in sorted({(c.algorithm, c.order) for c in cases}):
            sel = [c for c in cases if (c.algorithm, c.order) == (alg, order)]
            ax.semilogy([c.step_s * 1e3 for c in sel if c.stable], [c.err_frame_y for c in sel if c.stable],
                        "o-", label=f"{alg}, {order} order")
            bad = [c.step_s * 1e3 for c in sel if not c.stable]
            if bad:
                ax.plot(bad, [1.0] * len(bad), "x", ms=10, label=f"{alg}, {order}: unstable")
        ax.set_xlabel("macro step, ms")
        ax.set_ylabel("max |frame y - exact| / max |exact|")
        ax.set_title(f"Drive {d}, k_j = {cases[0].k_j:g} N/m (joint mode {f_j:.0f} Hz), {speed:g} km/h",
                     fontsize=10)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
        written.append(savefig(fig, args.out / f"{name}.png"))
        for r in rows:
            state = "unstable" if not r["stable"] else f"err y_f {r['err_frame_y']:.2e}, H {r['err_H_front']:.2e}"
            print(f"drive {d} {r['algorithm']:12s} {r['order']:12s} step {r['step_s'] * 1e3:5.2f} ms "
                  f"(omega_j h = {r['omega_j_step']:.2f}): {state}")
    return written


def run(args: argparse.Namespace) -> int:
    if args.speed_kmh is not None and not args.speed_kmh >= 3.6:
        raise ValueError(f"--speed-kmh = {args.speed_kmh:g}: expected at least 3.6 km/h")
    if not args.stop > 0:
        raise ValueError(f"--stop = {args.stop:g}: expected a time > 0 s")
    args.out.mkdir(parents=True, exist_ok=True)
    if args.study == "vcrit":
        written = run_vcrit(args)
    elif args.study == "step":
        written = run_step(args)
    else:
        written = run_time(args, "h" if args.study == "h" else "c_y")
    write_json(args.out / f"drive_study_{args.study}.json", {"study": args.study, "drives": args.drive,
                                                             "files": [p.name for p in written]})
    for p in written:
        print(p)
    return 0
