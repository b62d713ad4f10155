"""Native C FMUs against the pythonfmu FMUs, side by side in one run (docs/native.md).

* paper bogie and locomotive: µs per macro step and real-time factor, native and
  pythonfmu, same scenario, same step, interleaved runs (targets: paper bogie
  native RTF >= 5x pythonfmu);
* a C loop around the native WheelRail away from flange contact: µs per
  fmi2DoStep and per macro step (set inputs, step, get outputs); target <= 3 µs;
* ``--reproduce``: ``bogie-cosim reproduce --quick --workers 1`` with the pythonfmu and the
  native FMUs of this checkout, both started together (target: native >= 3x faster), with the
  load sampled while they run, the stage times side by side and the two claims files compared;
  ``--alternate``: each stage once per kind, one after the other, alternating which goes first
  (fairer on a machine whose load changes: both kinds of a stage see about the same load).

Needs ``make fmus`` (builds fmus/*.fmu and fmus/native/*.fmu). The C loop reports CPU time.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import fmpy
from _common import FMU_DIR, ROOT, interleaved, load, median
from _reproduce import Variant, compare_claims, reproduce_alternating
from fmpy import read_model_description

from bogie_cosim.scenario import load_scenario
from orchestrator.execution import Simulation

NATIVE_DIR = FMU_DIR / "native"
CASES = {"paper bogie": (ROOT / "scenarios" / "paper_bogie.toml", 5.0),
         "locomotive": (ROOT / "scenarios" / "locomotive1.toml", 2.0)}


def run(scenario: Path, stop: float, fmu_dir: Path) -> tuple[float, float]:
    """(µs per macro step, real-time factor) of one run without recording."""
    sc = load_scenario(scenario, [f"simulation.stop={stop}"], fmu_dir=fmu_dir)
    with Simulation(sc.system) as sim:
        result = sim.run([])
    return result.wall_time_s / result.steps * 1e6, result.steps * result.step / result.wall_time_s


def c_loop(tmp: Path, steps: int = 200_000) -> str:
    """Build bench/native_loop.c and time the native WheelRail in it."""
    cc = shutil.which("cc") or shutil.which("gcc")
    exe = tmp / "native_loop"
    subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", f"-I{Path(fmpy.__file__).parent / 'c-code'}",
                    str(ROOT / "bench" / "native_loop.c"), "-o", str(exe), "-ldl"], check=True)
    fmu = NATIVE_DIR / "WheelRail.fmu"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(tmp / "wr")
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    args = [str(exe), str(tmp / "wr/binaries/linux64/WheelRail.so"), md.guid, str(steps), "-r", f"{vr['v']}=55.0",
            "-r", f"{vr['y0']}=0.0"]
    args += [x for v in md.modelVariables if v.causality == "input" and v.name != "v"
             for x in ("-in", str(v.valueReference))]
    args += [x for v in md.modelVariables if v.causality == "output" for x in ("-out", str(v.valueReference))]
    return subprocess.run(args, capture_output=True, text=True, check=True).stdout.strip()


def reproduce_quick(out: Path, kinds: dict[str, Path], nice: int = 0) -> dict[str, dict]:
    """``reproduce --quick --workers 1`` for every kind at once; {kind: reproduce.json} plus 'load' samples."""
    procs = {}
    loads = []
    with contextlib.ExitStack() as stack:
        for kind, fmu_dir in kinds.items():
            cmd = [sys.executable, "-m", "bogie_cosim.cli", "reproduce", "--quick", "--workers", "1", "--quiet",
                   "--fmu-dir", str(fmu_dir), "--out", str(out / kind)]
            log = stack.enter_context(open(out / f"{kind}.log", "w"))  # the stage lines as they finish
            procs[kind] = subprocess.Popen(["nice", "-n", str(nice), *cmd] if nice else cmd, cwd=ROOT,
                                           stdout=log, stderr=subprocess.STDOUT, text=True)
        while any(p.poll() is None for p in procs.values()):
            loads.append(os.getloadavg()[0])
            time.sleep(5.0)
    records: dict[str, dict] = {}
    for kind, p in procs.items():
        if p.returncode:
            tail = (out / f"{kind}.log").read_text().strip()[-500:]
            raise SystemExit(f"reproduce with {kind} FMUs failed ({p.returncode}): {tail}")
        records[kind] = json.loads((out / kind / "reproduce.json").read_text())
    records["load"] = {"samples": loads}
    return records


def main_reproduce(keep: Path | None, nice: int, alternate: bool = False) -> None:
    """Print the reproduce --quick ratio native : pythonfmu, measured side by side."""
    how = "stage by stage, alternating which kind goes first" if alternate else "both started together"
    print(f"reproduce --quick --workers 1, pythonfmu and native {how}; {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        out = keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        kinds = {"pythonfmu": FMU_DIR, "native": NATIVE_DIR}
        t0 = time.perf_counter()
        if alternate:
            from bogie_cosim.reproduce.stages import select

            variants = {k: Variant(d) for k, d in kinds.items()}
            rec = reproduce_alternating(out, variants, select(None, quick=True), quick=True, nice=nice)
        else:
            rec = reproduce_quick(out, kinds, nice)
        if alternate:
            loads = [s["load"] for k in kinds for s in rec[k]["stages"]]
            rec["load"] = {"samples": loads}
            print(f"  (sum of the stages' own wall times; {time.perf_counter() - t0:.0f} s in all)")
        py, nat = rec["pythonfmu"], rec["native"]
        stages = {s["name"]: s["wall_s"] for s in py["stages"]}
        print(f"  {'stage':16s} {'pythonfmu s':>11s} {'native s':>9s} {'ratio':>6s}")
        for s in nat["stages"]:
            t_py = stages[s["name"]]
            print(f"  {s['name']:16s} {t_py:11.1f} {s['wall_s']:9.1f} {t_py / s['wall_s']:5.1f}x")
        ratio = py["wall_s"] / nat["wall_s"]
        samples = rec["load"]["samples"]
        print(f"  total            {py['wall_s']:11.1f} {nat['wall_s']:9.1f} {ratio:5.2f}x  "
              f"(target >= 3x: {'met' if ratio >= 3 else 'NOT met'})")
        note = ("at each stage start" if alternate else
                "while both ran; the native run ends first and leaves the cores to the pythonfmu one, which "
                "favours pythonfmu")
        print(f"  load average (1 min) {note}: {min(samples):.2f}-{max(samples):.2f}, mean "
              f"{sum(samples) / len(samples):.2f}")
        print(f"  claims: {compare_claims(out / 'pythonfmu' / 'claims.json', out / 'native' / 'claims.json')}")
        print(f"  {load()}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reproduce", action="store_true", help="time reproduce --quick with both kinds instead")
    ap.add_argument("--keep", type=Path, help="with --reproduce: write both reports into this folder")
    ap.add_argument("--nice", type=int, default=0, help="with --reproduce: run both under nice -n N")
    ap.add_argument("--alternate", action="store_true",
                    help="with --reproduce: stage by stage, alternating which kind goes first (default: both at once)")
    args = ap.parse_args()
    if args.reproduce:
        main_reproduce(args.keep, args.nice, args.alternate)
        return
    from bogie_native.pack import refusal

    reasons = [r for name in ("WheelRail", "BogieFrame", "DriveUnit") if (r := refusal(name))]
    if reasons:  # the native runtime does not reproduce the current units yet (docs/native.md, 'Status')
        print("bench_native: skipped: " + "; ".join(reasons))
        return
    if not (NATIVE_DIR / "WheelRail.fmu").exists():
        raise SystemExit("fmus/native/*.fmu missing: run bogie-cosim build --kind native")
    print(f"Native against pythonfmu FMUs, default step, no recording; {load()}")
    for name, (scenario, stop) in CASES.items():
        values = interleaved({"pythonfmu": lambda s=scenario, t=stop: run(s, t, FMU_DIR),
                              "native": lambda s=scenario, t=stop: run(s, t, NATIVE_DIR)}, repeats=3)
        us = {k: median([x[0] for x in v]) for k, v in values.items()}
        rtf = {k: median([x[1] for x in v]) for k, v in values.items()}
        ratio = rtf["native"] / rtf["pythonfmu"]
        verdict = f"  target >= 5x: {'met' if ratio >= 5 else 'NOT met'}" if name == "paper bogie" else ""
        print(f"  {name:12s} pythonfmu {us['pythonfmu']:8.1f} µs/step RTF {rtf['pythonfmu']:7.1f} | "
              f"native {us['native']:8.1f} µs/step RTF {rtf['native']:7.1f} | RTF ratio {ratio:5.1f}x{verdict}")
    with tempfile.TemporaryDirectory() as tmp:
        text = c_loop(Path(tmp))
    step_us = float(text.split()[0].split("=")[1])
    print(f"  C loop, native WheelRail away from flange contact: {text} "
          f"(target doStep <= 3 µs: {'met' if step_us <= 3 else 'NOT met'})")
    print(f"  {load()}")


if __name__ == "__main__":
    main()
