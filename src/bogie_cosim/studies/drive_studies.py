"""The physical-drive studies (Table 2 drives on the Table 1 bogie) as library functions.

:func:`run_drive_study` runs one of :data:`STUDIES` into a directory, as ``bogie-cosim drive-study``:

* ``vcrit``: the linear critical speed against h (per k_c) or c_y;
* ``h`` / ``cy``: co-simulated max track shift force and displacements against h / c_y
  (:func:`~bogie_cosim.studies.drive_sweeps.time_sweep`, on the sweep engine);
* ``step``: the co-simulation error against the macro step
  (:func:`~bogie_cosim.studies.drive_step.step_study`, on the sweep engine).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from bogie_core.parameters import DRIVE_PRESETS

from ..output.figures import plot_setup
from ..output.files import savefig, write_json
from .common import errorbar, write_csv
from .drive_common import scenario_for
from .drive_step import STEPS, joint_frequency_hz, step_study
from .drive_sweeps import C_Y_VALUES, DRIVE_H_VALUES, K_C_VALUES, critical_speed_sweep, drive_seed_means, time_sweep
from .reduction import describe, reductions
from .track_seeds import TrackSpec

STUDIES = ("vcrit", "h", "cy", "step")


@dataclass
class DriveStudy:
    """What to run: the study, the drives, where, and its settings (None: the study's default)."""

    study: str
    out: Path
    drive: Sequence[str] = tuple(sorted(DRIVE_PRESETS))
    vs: str = "h"  # vcrit: sweep h or c_y
    speed_kmh: float | None = None  # default 200 for h/cy, 160 for step
    stop: float = 10.0
    track: TrackSpec | None = None  # h/cy: default DB-high, seeds 1-5
    values: Sequence[float] | None = None
    kj: float | None = None
    scenarios: Path = Path("scenarios")
    fmu_dir: Path = Path("fmus")
    quiet: bool = False
    workers: int = 1
    resume: bool = False
    say: Callable[[str], None] = print


def _nan(x):
    return math.nan if x is None else x


def run_vcrit(args: DriveStudy) -> list[Path]:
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


def run_time(args: DriveStudy, parameter: str) -> list[Path]:
    plt = plot_setup()
    track = args.track or TrackSpec()
    speed = args.speed_kmh or 200.0
    values = args.values or (DRIVE_H_VALUES if parameter == "h" else C_Y_VALUES)
    k_cs = K_C_VALUES if parameter == "h" else (None,)
    written = []
    for d in args.drive:
        runs = time_sweep(d, parameter, values, scenario_for(d, args.scenarios), args.fmu_dir, k_cs, speed,
                          args.stop, track, out=args.out, workers=args.workers, resume=args.resume,
                          progress=not args.quiet)
        name = f"drive_{parameter}_{d}"
        points = drive_seed_means(runs)
        written += [write_csv(args.out / f"{name}_runs.csv", runs), write_csv(args.out / f"{name}.csv", points)]
        if parameter == "h":
            cuts = [r for m in ("H_max_kN", "H2m_max_kN")
                    for r in reductions(runs, m, h_key="h_m", kc_key="k_c_N_per_m")]
            written.append(write_json(args.out / f"{name}_reduction.json",
                                      {"drive": d, "speed_kmh": speed, "track": track.describe(), "reductions": cuts}))
            for r in cuts:
                args.say(f"drive {d}, {describe(r)}")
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


def run_step(args: DriveStudy) -> list[Path]:
    plt = plot_setup()
    speed = args.speed_kmh or 160.0
    steps = args.values or STEPS
    written = []
    for d in args.drive:
        cases = step_study(d, scenario_for(d, args.scenarios), args.fmu_dir, steps, k_j=args.kj, speed_kmh=speed,
                           out=args.out, workers=args.workers, resume=args.resume, progress=not args.quiet)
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
            args.say(f"drive {d} {r['algorithm']:12s} {r['order']:12s} step {r['step_s'] * 1e3:5.2f} ms "
                  f"(omega_j h = {r['omega_j_step']:.2f}): {state}")
    return written


def run_drive_study(args: DriveStudy) -> list[Path]:
    """Run the study ``args.study`` into ``args.out``: its CSV, PNG and JSON files, and
    ``drive_study_<study>.json`` listing them; returns the files written."""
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
    return written
