"""Native C FMUs against the pythonfmu FMUs, side by side in one run (docs/native.md).

* paper bogie and locomotive: µs per macro step and real-time factor, native and
  pythonfmu, same scenario, same step, interleaved runs (targets: paper bogie
  native RTF >= 5x pythonfmu);
* a C loop around the native WheelRail away from flange contact: µs per
  fmi2DoStep and per macro step (set inputs, step, get outputs); target <= 3 µs.

Needs ``make fmus`` (builds fmus/*.fmu and fmus/native/*.fmu). The C loop reports CPU time.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
import fmpy
from _common import FMU_DIR, ROOT, interleaved, load, median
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


def main() -> None:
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
