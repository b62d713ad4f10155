"""The profile contact model's cost against the conicity model's, per WheelRail doStep, side by side.

One pythonfmu WheelRail instance (``fmus/WheelRail.fmu``) driven through fmpy on DB-high (seed 1) at
200 km/h with ``contact_model = "conicity"`` and ``"profile"`` (S1002 on 60E1 1:40, Polach), macro
steps of 2, 5 and 10 ms, the frame input ±1 mm at 3 Hz (no flange contact); the time of set inputs
+ doStep + get outputs, medians of interleaved repeats (bench_wheelrail_step.Instance). Target:
the profile model at most 3× the conicity model. ``--clock cpu`` takes the process's CPU time
instead of the wall time (the FMUs run in this process): on a loaded machine the wall time also
counts the other processes' time slices. ``--where`` adds where the profile unit's time goes
(cProfile of the core unit at 10 ms, by function); ``--old REV`` adds the profile model of the
WheelRail built from the sources of git revision REV, interleaved with the others, and with ``--bits``
the outputs of both over 4 s runs (free running, flange contact, a speed ramp; 2, 5 and 10 ms)
compared bit for bit. The native WheelRail's ratio is bench/bench_native_profile.py's.

    .venv/bin/python bench/bench_profile_wheelrail.py [--repeats 5] [--clock wall|cpu] [--where] [--old REV [--bits]]
"""

from __future__ import annotations

import argparse
import cProfile
import functools
import io
import math
import pstats
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import FMU_DIR, interleaved, load, median
from bench_wheelrail_step import STEPS, Instance, V, build_old_wheelrail

TARGET = 3.0
CLOCKS = {"wall": time.perf_counter, "cpu": time.process_time}


def where_the_time_goes(h: float = 0.01, duration: float = 1.0, rows: int = 14) -> str:
    """cProfile of the core profile unit (the FMU's) stepping ``duration`` s at h, by own time."""
    from bogie_core.irregularity import generated_track
    from bogie_core.parameters import BogieParams
    from bogie_core.units import WheelsetUnit
    from bogie_core.wheelrail.settings import ProfileSettings, profile_law

    p = BogieParams()
    law = profile_law(ProfileSettings(), p.P_0, p.r_0, p.l_0, p.f_xi, p.f_eta)
    unit = WheelsetUnit(p, 1.25, generated_track("DB-high", 1, 300.0), profile=law)
    v, w = 200 / 3.6, 2 * math.pi * 3.0
    ports = [v] + [0.0] * 8
    unit.start(ports)
    unit.step(ports, h)  # the matrix exponentials, once

    def run() -> None:
        for k in range(round(duration / h)):
            s, c = math.sin(w * k * h), math.cos(w * k * h)
            ports[1:4] = [1e-3 * s, 1e-3 * w * c, -1e-3 * w * w * s]
            unit.step(ports, h)

    prof = cProfile.Profile()
    prof.runcall(run)
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(rows)
    return f"halvings per sub-step {unit.halvings / (unit.substeps(v, h) * round(duration / h)):.2f}\n" + out.getvalue()


#: cases of the bit comparison: (frame offset m, amplitude m, speed lost per second m/s): free running,
#: on the flange, a speed ramp down from 200 km/h
BIT_CASES = {"free running": (0.0, 1e-3, 0.0), "flange contact": (12e-3, 3e-3, 0.0),
             "speed ramp": (0.0, 1e-3, 10 / 3.6)}


def outputs_over(inst: Instance, h: float, case: tuple[float, float, float], duration: float) -> list[list[float]]:
    """Every output after every step of ``duration`` s from the initial state (frame at 3 Hz, F_drive)."""
    offset, amp, ramp = case
    inst.fmu.setFMUstate(inst.state)
    w, f, rows = 2 * math.pi * 3.0, inst.fmu, []
    for k in range(round(duration / h)):
        t = k * h
        s, c = math.sin(w * t), math.cos(w * t)
        f.setReal(inst.inputs, [V - ramp * t, offset + amp * s, amp * w * c, -amp * w * w * s, 1e-4 * c, -1e-4 * w * s,
                                -1e-4 * w * w * c, 300.0 * s, 300.0 * w * c])
        f.doStep(t, h)
        rows.append(f.getReal(inst.outputs))
    return rows


def compare_bits(new: Instance, old: Instance, rev: str, duration: float = 4.0) -> bool:
    """Print whether the profile WheelRail of this tree and of ``rev`` give the same outputs bit for bit."""
    same = True
    for name, case in BIT_CASES.items():
        for h in STEPS:
            a, b = outputs_over(new, h, case, duration), outputs_over(old, h, case, duration)
            diff = next((k for k, (x, y) in enumerate(zip(a, b)) if x != y), None)
            same &= diff is None
            y_r = max(abs(row[new.outputs.index(new.vr["y_r"])]) for row in a)
            print(f"  bits, {name:14s} {h * 1e3:4g} ms, {len(a)} steps (max |y_r| {y_r * 1e3:.2f} mm): "
                  + ("identical" if diff is None else f"differ from step {diff} on (at {rev})"), flush=True)
    return same


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--clock", choices=tuple(CLOCKS), default="wall")
    ap.add_argument("--where", action="store_true", help="where the profile unit's time goes (cProfile)")
    ap.add_argument("--old", metavar="REV", help="add the profile model of the WheelRail of git revision REV")
    ap.add_argument("--bits", action="store_true", help="with --old: compare every output of 4 s runs bit for bit")
    args = ap.parse_args()
    if args.bits and not args.old:
        ap.error("--bits needs --old REV")
    fmu = FMU_DIR / "WheelRail.fmu"
    clock = CLOCKS[args.clock]
    print(f"per doStep of one pythonfmu WheelRail (set + doStep + get), DB-high, 200 km/h, µs ({args.clock} "
          f"time); {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        inst = {model: Instance(fmu, Path(tmp), model, {"contact_model": model}) for model in ("conicity", "profile")}
        if args.old:
            old = build_old_wheelrail(args.old, Path(tmp))
            inst["old"] = Instance(old, Path(tmp), "old", {"contact_model": "profile"})
        worst = 0.0
        for h in STEPS:
            for i in inst.values():  # warm the caches (step matrices, the contact table)
                i.per_step(h, 0.0, 1e-3, 0.2)
            vals = interleaved({k: functools.partial(i.per_step, h, 0.0, 1e-3, clock=clock) for k, i in inst.items()},
                               args.repeats)
            c, p = median(vals["conicity"]), median(vals["profile"])
            worst = max(worst, p / c)
            line = f"  {h * 1e3:4g} ms: conicity {c:8.1f}  profile {p:8.1f}  profile/conicity {p / c:6.2f}"
            if args.old:
                o = median(vals["old"])
                line += f"  profile at {args.old} {o:8.1f} ({o / c:.2f}×, {o / p:.2f}× this one)"
            print(line, flush=True)
        if args.bits:
            compare_bits(inst["profile"], inst["old"], args.old)
    print(f"  worst ratio {worst:.2f} (target ≤ {TARGET:g}: {'met' if worst <= TARGET else 'NOT met'}); {load()}")
    if args.where:
        print(where_the_time_goes())


if __name__ == "__main__":
    main()
