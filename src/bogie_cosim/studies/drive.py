"""Studies with the Table 2 drives A and B on the Table 1 bogie (paper §5, Figs. 21–27, in spirit).

The bogie is Table 1 (docs/model.md §2) and the drives are Table 2 (§5b): a hybrid
of the paper's two tables, since its locomotives 1 and 2 (Table 3) are only
partly specified. Both axles carry the same drive, σ = +1.

* :func:`critical_speed_sweep`: the linear critical speed (docs/model.md §7) against
  the swing-rod length h or the damper c_y, for several k_c (h = 0 lumps the
  drive into the frame);
* :func:`time_sweep`: co-simulated max |H| per axle and max frame and drive
  displacements against h (Figs. 21, 22, 24, 25) or c_y (Figs. 23, 26) on a
  generated track over several seeds (default DB-high, :mod:`.track_seeds`), a
  track file, or after an initial disturbance on ideal track;
  :func:`drive_seed_means` gives the mean and spread over the seeds.

Each point is the physical-drive scenario plus typed changes, run on the sweep
engine, so a point can be rerun with ``bogie-cosim run --set`` of its results.csv columns.

The physical-drive studies (Table 2 drives on the Table 1 bogie) as library functions.

:func:`run_drive_study` runs one of :data:`STUDIES` into a directory, as ``bogie-cosim drive-study``:

* ``vcrit``: the linear critical speed against h (per k_c) or c_y;
* ``h`` / ``cy``: co-simulated max track shift force and displacements against h / c_y
  (:func:`~bogie_cosim.studies.drive.time_sweep`, on the sweep engine);
* ``step``: the co-simulation error against the macro step
  (:func:`~bogie_cosim.studies.drive_step.step_study`, on the sweep engine).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from bogie_core.bogie import bogie_model
from bogie_core.drive_frequency import suspension_damping_ratio, suspension_frequency
from bogie_core.linear import critical_speed
from bogie_core.parameters import DRIVE_PRESETS, BogieParams
from orchestrator.observers import Observer

from ..output.figures import plot_setup
from ..output.files import savefig, write_json
from ..scenario.load import Scenario
from .common import errorbar, mean_over_seeds, write_csv
from .drive_common import FRAME_Y, divergence_guard, failed_summary, scenario_for
from .drive_step import STEPS, joint_frequency_hz, step_study
from .places import FRONT_WHEELSET, REAR_WHEELSET, PlacedMemory, Signal, drives, names, placed, vehicle_of_file
from .reduction import describe, reductions
from .study_points import StudyPoint, run_study
from .track_seeds import TrackSpec, leading_wheelset_at_rest

DRIVE_H_VALUES = (0.0, 0.025, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5)
K_C_VALUES = (0.0, 0.34e6)
C_Y_VALUES = (0.0, 5e3, 10e3, 20e3, 40e3, 60e3, 80e3)
PARAMETERS = ("h", "c_y")


def _finite(x: float) -> float | None:
    return x if math.isfinite(x) else None


def critical_speed_sweep(drive: str, values=DRIVE_H_VALUES, k_c_values=K_C_VALUES, p: BogieParams | None = None,
                         v_max_kmh: float = 600.0, parameter: str = "h") -> list[dict[str, Any]]:
    """Linear critical speed against ``parameter`` ('h' in m or 'c_y' in N s/m), for each k_c.

    Rows {drive, h_m, k_c_N_per_m, c_y_N_s_per_m, f_y_hz, xi_y, critical_speed_kmh,
    hunting_frequency_hz (of the mode that goes unstable), unstable_mode}.
    """
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter = {parameter!r}: expected one of {', '.join(PARAMETERS)}")
    p = p or BogieParams()
    rows = []
    for k_c in k_c_values:
        for value in values:
            d = replace(DRIVE_PRESETS[drive], **{parameter: float(value)}, k_c=float(k_c))
            cs = critical_speed(bogie_model(p, "flexible", d, d), v_max_kmh / 3.6)
            rows.append({"drive": drive, "h_m": d.h, "k_c_N_per_m": d.k_c, "c_y_N_s_per_m": d.c_y,
                         "f_y_hz": _finite(suspension_frequency(d)), "xi_y": suspension_damping_ratio(d),
                         "critical_speed_kmh": cs.speed_kmh,
                         "hunting_frequency_hz": cs.mode.frequency_hz if cs.mode else None,
                         "unstable_mode": cs.mode.label if cs.mode else None})
    return rows


#: Per-run numbers of :func:`time_sweep` that :func:`drive_seed_means` averages (kN, mm).
TIME_METRICS = ("H_front_kN", "H_rear_kN", "H_max_kN", "H2m_front_kN", "H2m_rear_kN", "H2m_max_kN",
                "H_rms_front_kN", "H_rms_rear_kN", "frame_mm", "frame_rel_track_mm", "drive_rel_mm")
#: Columns that identify a study point (shared by its runs over the track seeds).
POINT_KEYS = ("drive", "parameter", "value", "h_m", "k_c_N_per_m", "c_y_N_s_per_m", "f_y_hz", "xi_y",
              "speed_kmh")


@dataclass(frozen=True)
class DriveRunReducer:
    """The numbers of one drive-study run (on the worker), with the divergence guard on ``guard``."""

    guard: tuple[Signal, ...] = (FRAME_Y,)
    memory: bool = True

    def observers(self, scenario: Scenario) -> list[Observer]:
        return [divergence_guard(names(self.guard, scenario.vehicle))]

    def reduce(self, changes, scenario, result, summary, mem, observers) -> dict[str, Any]:
        return drive_run_numbers(summary, placed(mem, scenario.vehicle))

    def failed(self, changes, scenario, error, observers) -> dict[str, Any] | None:
        summary = failed_summary(scenario, error)
        return None if summary is None else drive_run_numbers(summary, None)


def drive_run_numbers(summary: dict[str, Any], mem: PlacedMemory | None) -> dict[str, Any]:
    """status, max |H| and 2 m mean per axle, rms of H, frame (absolute and relative to the track under the
    bogie centre: the mean alignment at the two axles) and drive displacements, and the step of a run."""
    ok = summary["status"] == "ok"
    rel, rms = None, [None, None]
    if ok:
        track_y = 0.5 * (mem[Signal(FRONT_WHEELSET, "y_track")] + mem[Signal(REAR_WHEELSET, "y_track")])
        rel = float(np.abs(mem[FRAME_Y] - track_y).max()) * 1e3
        rms = [float(np.sqrt(np.mean(mem[Signal(w, "H")] ** 2))) / 1e3 for w in (FRONT_WHEELSET, REAR_WHEELSET)]
    h_max = summary["max_abs_track_shift_force_kN"] if ok else [None, None]
    h_2m = summary["track_shift_force_2m_max_kN"] if ok else [None, None]
    return {
        "status": summary["status"],
        "H_front_kN": h_max[0], "H_rear_kN": h_max[1], "H_max_kN": max(h_max) if ok else None,
        "H2m_front_kN": h_2m[0], "H2m_rear_kN": h_2m[1], "H2m_max_kN": max(h_2m) if ok else None,
        "H_rms_front_kN": rms[0], "H_rms_rear_kN": rms[1],
        "frame_mm": summary.get("max_abs_frame_lateral_mm") if ok else None,
        "frame_rel_track_mm": rel,
        "drive_rel_mm": summary.get("max_abs_drive_relative_mm") if ok else None,
        "step_s": summary.get("step_s"),
    }


def time_sweep(drive: str, parameter: str, values, scenario: str | Path, fmu_dir: str | Path,
               k_c_values=(None,), speed_kmh: float = 200.0, stop_s: float = 10.0,
               track: TrackSpec | None = None, out: str | Path = ".", workers: int = 1, resume: bool = False,
               progress: bool = True) -> list[dict[str, Any]]:
    """Co-simulate drive ``drive`` on both axles for each value of ``parameter`` ('h' or 'c_y').

    ``k_c_values``: hollow-shaft stiffnesses to repeat the sweep with (None:
    Table 2). ``track``: the track of every point (None: DB-high, seeds 1–5,
    see :mod:`.track_seeds`); on a track the front wheelset starts centred, on
    ideal track the scenario's 1 mm disturbance is the only excitation. One row
    per run (point × seed) with the point and :func:`drive_run_numbers`: max |H| per
    axle (kN, every macro step), the max of the 2 m sliding mean per axle (kN,
    docs/track.md §7), the rms of H (kN, on the 0.01 s output grid), max |y_frame|
    and max drive displacement relative to the frame (mm), the frame's
    displacement relative to the track under the bogie centre (mm), and the run
    status. The runs go on the sweep engine (:func:`~.engine.run_study`, into
    ``<out>/sweeps/drive_<parameter>_<drive>/``, ``workers`` processes, ``resume``).
    """
    if parameter not in PARAMETERS:
        raise ValueError(f"parameter = {parameter!r}: expected one of {', '.join(PARAMETERS)}")
    track = track or TrackSpec()
    vehicle = vehicle_of_file(scenario)
    idents, points = [], []
    for k_c, value, seed, track_changes in ((k_c, v, seed, tc) for k_c in k_c_values for v in values
                                            for seed, tc in track.samples()):
        changes: dict[str, Any] = {"speed.kmh": speed_kmh, "simulation.stop": stop_s,
                                   **leading_wheelset_at_rest(track, FRONT_WHEELSET.instance(vehicle)), **track_changes}
        d = replace(DRIVE_PRESETS[drive], **{parameter: float(value)})
        for inst in (place.instance(vehicle) for place in drives(vehicle)):
            changes[f"drives.{inst}.preset"] = drive
            changes[f"drives.{inst}.{parameter}"] = float(value)
            if k_c is not None:
                changes[f"drives.{inst}.k_c"] = float(k_c)
        if k_c is not None:
            d = replace(d, k_c=float(k_c))
        points.append(StudyPoint.of(scenario, changes))
        idents.append({"drive": drive, "parameter": parameter, "value": float(value), "h_m": d.h,
                       "k_c_N_per_m": d.k_c, "c_y_N_s_per_m": d.c_y, "f_y_hz": _finite(suspension_frequency(d)),
                       "xi_y": suspension_damping_ratio(d), "speed_kmh": speed_kmh, "seed": seed})
    runs = run_study(f"drive_{parameter}_{drive}", points, DriveRunReducer(), out, fmu_dir, workers=workers,
                     resume=resume, progress=progress)
    return [{**ident, **run} for ident, run in zip(idents, runs)]


def drive_seed_means(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """:func:`time_sweep` rows reduced to one row per point: mean, sd, min and max over the seeds.

    ``n_seeds`` counts the runs that completed; a point whose runs all
    diverged has no row.
    """
    return mean_over_seeds(rows, TIME_METRICS, POINT_KEYS, spread=True)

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
    plot: bool = True  # h/cy: the figure of each drive (a check of a few points may go without)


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
        if not args.plot:
            continue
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
