"""Per-doStep cost of the pythonfmu WheelRail before and after the composed macro step, side by side in one run.

The old WheelRail is built from ``--old-rev`` (default: the commit before bogie_core/macro_step.py
was added) into a temporary directory; the new one is ``fmus/WheelRail.fmu`` (``make fmus``).
Both load into one process (their bundled modules have content-hashed names).

1. Per doStep (µs, medians of interleaved repeats) of one WheelRail instance driven through fmpy on
   DB-high (seed 1) at 200 km/h with macro steps of 2, 5 and 10 ms; the frame input either
   ±1 mm at 3 Hz (no flange contact) or 10 ± 3 mm (on and off the flange, events located).
2. Whole-run real-time factor, new / old pythonfmu WheelRail (every other FMU the same), for the
   paper bogie with physical drives A (h = 0.1 m) and locomotive 1, DB-high, 200 km/h: Gauss–Seidel
   2 ms and implicit-hermite 5 and 10 ms (bench/bench_coupling.py's cases).

The machine load is printed before and after. ``--stop`` sets the simulated time (s) of part 2.
"""

from __future__ import annotations

import argparse
import functools
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import FMU_DIR, ROOT, interleaved, load, median
from bench_coupling import SYSTEMS, run
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from bogie_core.units import WheelsetUnit

V = 200.0 / 3.6
STEPS = (0.002, 0.005, 0.01)
#: frame input cases: (offset m, amplitude m) at 3 Hz
INPUTS = {"free running": (0.0, 1e-3), "on/off flange": (10e-3, 3e-3)}
SCHEMES = (("gauss-seidel", 0.002), ("implicit-hermite", 0.005), ("implicit-hermite", 0.01))
RUN_SYSTEMS = ("physical drives A, h = 0.1 m", "locomotive 1")


def default_old_rev() -> str:
    """The parent of the commit that added src/bogie_core/macro_step.py."""
    added = subprocess.run(["git", "-C", str(ROOT), "log", "--diff-filter=A", "--format=%H", "--",
                            "src/bogie_core/macro_step.py"], capture_output=True, text=True, check=True)
    commits = added.stdout.split()
    if not commits:
        raise SystemExit("bench_wheelrail_step: no commit adds src/bogie_core/macro_step.py; give --old-rev")
    return commits[-1] + "^"


def build_old_wheelrail(rev: str, work: Path) -> Path:
    """WheelRail.fmu built from the sources of ``rev`` (in a subprocess that imports them)."""
    src = work / "old_src"
    src.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "src"], capture_output=True, check=True)
    subprocess.run(["tar", "-x", "-C", str(src)], input=archive.stdout, check=True)
    out = work / "old_fmus"
    out.mkdir()
    env = {**os.environ, "PYTHONPATH": str(src / "src")}
    code = ("import sys, bogie_fmu_base.build as b; from pathlib import Path; "
            "assert Path(b.__file__).is_relative_to(Path(sys.argv[1])), b.__file__; "
            "b.build_fmu('WheelRail', Path(sys.argv[2]))")
    subprocess.run([sys.executable, "-c", code, str(src), str(out)], env=env, check=True, cwd=work)
    return out / "WheelRail.fmu"


class Instance:
    """One WheelRail instance through fmpy (``strings``: String parameters besides the DB-high track)."""

    def __init__(self, fmu: Path, work: Path, name: str, strings: dict[str, str] | None = None) -> None:
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), str(work / name)),
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        strings = {"irregularity": "DB-high", **(strings or {})}
        self.fmu.setString([self.vr[k] for k in strings], list(strings.values()))
        self.fmu.setReal([self.vr["x"], self.vr["y0"], self.vr["v"]], [1.25, 1e-3, V])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.inputs = [self.vr[n] for n in WheelsetUnit.INPUTS]
        self.state = self.fmu.getFMUstate()
        self.outputs = [self.vr[n] for n in WheelsetUnit.OUTPUTS]

    def per_step(self, h: float, offset: float, amp: float, duration: float = 1.0,
                 clock: Callable[[], float] = time.perf_counter) -> float:
        """Mean time (µs, wall by default, or of ``clock``) of set inputs + doStep + get outputs over
        ``duration`` s from the initial state."""
        self.fmu.setFMUstate(self.state)
        n = round(duration / h)
        w = 2 * math.pi * 3.0
        f = self.fmu
        t0 = clock()
        for k in range(n):
            t = k * h
            s, c = math.sin(w * t), math.cos(w * t)
            f.setReal(self.inputs, [V, offset + amp * s, amp * w * c, -amp * w * w * s, 0.0, 0.0, 0.0,
                                    300.0 * s, 300.0 * w * c])
            f.doStep(t, h)
            f.getReal(self.outputs)
        return (clock() - t0) / n * 1e6


def per_step_table(old: Path, new: Path, work: Path, repeats: int) -> None:
    print("1. per doStep of one WheelRail (set inputs + doStep + get outputs), DB-high, 200 km/h, µs")
    inst = {"old": Instance(old, work, "old"), "new": Instance(new, work, "new")}
    for title, (offset, amp) in INPUTS.items():
        for h in STEPS:
            cases = {k: functools.partial(i.per_step, h, offset, amp) for k, i in inst.items()}
            for i in inst.values():  # warm the caches (step matrices of the regions met)
                i.per_step(h, offset, amp, 0.2)
            vals = interleaved(cases, repeats)
            o, n = median(vals["old"]), median(vals["new"])
            print(f"   {title:14s} {h * 1e3:4g} ms: old {o:7.1f}  new {n:7.1f}  old/new {o / n:5.2f}", flush=True)


def _run(peaks: dict, key: str, path: str, changes: dict, alg: str, h: float, stop: float, d: Path) -> float:
    rtf, peaks[key] = run(path, changes, alg, h, stop, d)
    return rtf


def rtf_table(old_dir: Path, stop: float, repeats: int) -> None:
    print(f"2. whole-run RTF, pythonfmu, DB-high, 200 km/h, {stop:g} s: new / old WheelRail")
    for title in RUN_SYSTEMS:
        path, changes = SYSTEMS[title]
        for alg, h in SCHEMES:
            peaks: dict[str, list[float]] = {}
            vals = interleaved({key: functools.partial(_run, peaks, key, path, changes, alg, h, stop, d)
                                for key, d in (("old", old_dir), ("new", FMU_DIR))}, repeats)
            o, n = median(vals["old"]), median(vals["new"])
            dH = max(abs(a / b - 1) for a, b in zip(peaks["new"], peaks["old"]))
            print(f"   {title:30s} {alg:16s} {h * 1e3:3g} ms: RTF old {o:5.2f} new {n:5.2f} new/old {n / o:5.2f}"
                  f"  (max |H| per axle new vs old {dH:.1e} relative)", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--old-rev", default=None, help="git revision of the old WheelRail (default: see above)")
    ap.add_argument("--stop", type=float, default=2.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-runs", action="store_true", help="only the per-doStep table")
    args = ap.parse_args()
    rev = args.old_rev or default_old_rev()
    print(f"WheelRail per-doStep cost, old ({rev}) vs new (fmus/); {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        old = build_old_wheelrail(rev, work)
        old_dir = work / "fmus_old"
        old_dir.mkdir()
        for f in FMU_DIR.glob("*.fmu"):
            shutil.copy(f, old_dir / f.name)
        shutil.copy(old, old_dir / "WheelRail.fmu")
        per_step_table(old, FMU_DIR / "WheelRail.fmu", work, args.repeats)
        if not args.skip_runs:
            rtf_table(old_dir, args.stop, args.repeats)
    print(f"  {load()}")


if __name__ == "__main__":
    main()
