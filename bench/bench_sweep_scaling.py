"""Scaling of `bogie-cosim sweep`: the same 16-point sweep on 1 and on 2 local worker processes.

Each measurement is a complete sweep as the command runs it (worker start-up, the probe, FMU
loading once per worker, 16 points of ``--stop`` s each, results.csv), without the plot. The
speed-up is elapsed(1 worker) / elapsed(2 workers). The machine load (1-minute load average)
is printed before and after each measurement: on a shared machine a load above the number of
cores depresses the ratio. To tell the machine's share from the runner's overhead, the script
also measures the *capacity* of the moment: the throughput of two independent CPU-bound processes
relative to one (2.0 on two idle cores).

    .venv/bin/python bench/bench_sweep_scaling.py [--stop 10] [--repeat 1] [--fmu-dir fmus]
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from bogie_cosim.sweep.definition import parse_sweep
from bogie_cosim.sweep.engine import SweepRunner
from bogie_cosim.sweep.results import read_results

ROOT = Path(__file__).resolve().parents[1]
FRONT, REAR = "instances.drive_front.parameters.f_y", "instances.drive_rear.parameters.f_y"
TIMING = {"point_time_s", "setup_s", "worker", "wall_time_s"}


def definition(stop: float):
    return parse_sweep({
        "name": "scaling16", "scenario": "scenarios/paper_bogie.toml", "set": [f"simulation.stop = {stop}"],
        "axes": [{"path": [FRONT, REAR], "grid": {"start": 1.0, "stop": 8.0, "num": 16, "scale": "log"}}],
    }, ROOT)


def measure(stop: float, workers: int, fmu_dir: Path, out: Path) -> tuple[float, dict, list[dict]]:
    load_before = os.getloadavg()[0]
    runner = SweepRunner(definition(stop), out, fmu_dir, workers=workers, progress=False)
    outcome = runner.run(plot=False)
    assert outcome.ok == 16, f"{outcome.failed} points failed"
    stats = {**outcome.stats, "load_before": load_before, "load_after": os.getloadavg()[0]}
    rows = read_results(out / "results.csv")[1]
    return outcome.elapsed_s, stats, rows


BURN = ("import time\nt = time.perf_counter()\nx = 0\nfor i in range(6_000_000):\n    x += i\n"
        "print(time.perf_counter() - t)")


def capacity() -> float:
    """Throughput of 2 concurrent CPU-bound processes relative to 1 (2.0: two free cores)."""
    import subprocess
    import sys

    def burn(n: int) -> list[float]:
        procs = [subprocess.Popen([sys.executable, "-c", BURN], stdout=subprocess.PIPE, text=True) for _ in range(n)]
        return [float(p.communicate()[0]) for p in procs]

    one = burn(1)[0]
    two = max(burn(2))
    return 2 * one / two


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=10.0, help="simulated time per point, s (default 10)")
    ap.add_argument("--repeat", type=int, default=1, help="measure 1 and 2 workers this many times")
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus")
    args = ap.parse_args()
    print(f"16 points x {args.stop:g} s simulated, paper bogie, f_y 1-8 Hz; {os.cpu_count()} CPUs")
    print(f"{'workers':>7s} {'elapsed s':>10s} {'point s':>8s} {'stepping s':>10s} {'worker ovh s':>12s} "
          f"{'dispatch ovh s':>14s} {'load before/after':>18s}")
    results: dict[int, list[float]] = {1: [], 2: []}
    reference = None
    with tempfile.TemporaryDirectory(prefix="bench_sweep_") as tmp:
        for r in range(args.repeat):
            for workers in (1, 2):
                elapsed, s, rows = measure(args.stop, workers, args.fmu_dir, Path(tmp) / f"w{workers}_{r}")
                results[workers].append(elapsed)
                same = {x["point_id"]: {k: v for k, v in x.items() if k not in TIMING} for x in rows}
                assert reference is None or same == reference, "1 and 2 workers gave different rows"
                reference = same
                print(f"{workers:7d} {elapsed:10.2f} {s['mean_point_time_s']:8.3f} {s['mean_run_wall_s']:10.3f} "
                      f"{s['worker_overhead_per_point_s']:12.3f} {s['dispatch_overhead_per_point_s']:14.3f} "
                      f"{s['load_before']:8.2f} / {s['load_after']:5.2f}")
        cap = capacity()
    pairs = ", ".join(f"{a / b:.2f}x" for a, b in zip(results[1], results[2]))
    best1, best2 = min(results[1]), min(results[2])
    print(f"speed-up 1 -> 2 workers: {best1 / best2:.2f}x (best of {args.repeat}; per pair {pairs}; target >= 1.7x "
          f"on 2 idle cores); machine capacity now: {cap:.2f}x (2 independent processes vs 1)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
