"""Real-time factor of the implicit coupling against today's scheme, side by side in one run.

Cases alternate (interleaved, medians of repeats); each prints its RTF, the ratio to Gauss–Seidel
at 2 ms and max |H| per axle against that run, so speed and accuracy are read together:

* paper bogie with physical drives A at h = 0.1 m, DB-high (seed 1), 200 km/h;
* locomotive 1, DB-high (seed 1), 200 km/h.

Targets (issue 19): locomotive RTF >= 4x, physical drives >= 2.5x today's scheme at 2 ms at equal or
better max |H| error against the monolithic reference. ``--stop`` sets the simulated time (s).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import FMU_DIR, ROOT, interleaved, load, median

from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario

TRACK = {"track.irregularity": "DB-high", "track.seed": 1, "speed.kmh": 200.0}
SYSTEMS = {
    "physical drives A, h = 0.1 m": ("physical_drive_A.toml", {
        "drives.drive_front.h": 0.1, "drives.drive_rear.h": 0.1, "instances.wheelset_front.parameters.y0": 0.0,
        "simulation.implicit_block": ["drive_*", "frame"]}),
    "locomotive 1": ("locomotive1.toml", {"simulation.implicit_block": ["drive_*", "frame_*"]}),
}
SCHEMES = (("gauss-seidel", 0.002), ("implicit", 0.005), ("implicit", 0.01), ("implicit-hermite", 0.01))


def run(path: str, changes: dict, algorithm: str, step: float, stop: float) -> tuple[float, list[float]]:
    """(real-time factor, max |H| per axle in kN) of one run."""
    sc = load_scenario(ROOT / "scenarios" / path, [], fmu_dir=FMU_DIR, changes={
        **TRACK, **changes, "simulation.algorithm": algorithm, "simulation.step": step, "simulation.stop": stop})
    _, summary, _ = run_scenario(sc, None, progress=False)
    return summary["real_time_factor"], list(summary["max_abs_track_shift_force_kN"])


def _case(path: str, changes: dict, alg: str, h: float, stop: float, peaks: dict):
    def go() -> float:
        rtf, H = run(path, changes, alg, h, stop)
        peaks[f"{alg} {h * 1e3:g} ms"] = H
        return rtf
    return go


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=2.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    print(f"Implicit coupling against Gauss-Seidel at 2 ms, {args.stop:g} s, DB-high, 200 km/h; {load()}")
    for title, (path, changes) in SYSTEMS.items():
        peaks: dict[str, list[float]] = {}

        cases = {f"{alg} {h * 1e3:g} ms": _case(path, changes, alg, h, args.stop, peaks) for alg, h in SCHEMES}
        values = interleaved(cases, repeats=args.repeats)
        base_key = next(iter(cases))
        base = median(values[base_key])
        print(f"  {title}")
        for key, v in values.items():
            m = median(v)
            dH = ", ".join(f"{100 * (a / b - 1):+.2f} %" for a, b in zip(peaks[key], peaks[base_key]))
            print(f"    {key:24s} RTF {m:6.2f}  ratio {m / base:5.2f}  max|H| vs GS 2 ms: {dH}"
                  f"  (runs {', '.join(f'{x:.2f}' for x in v)})")
    print(f"  {load()}")


if __name__ == "__main__":
    main()
