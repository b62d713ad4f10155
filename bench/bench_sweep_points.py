"""A sweep of many short native points as `bogie-cosim sweep` runs it: this checkout on 2 and on 1
worker, and optionally an older checkout on 2 workers, side by side.

The sweep is the paper bogie with native FMUs, ``--points`` points (default 200) of ``--stop`` s
(default 2 s) over the drives' f_y (log grid 1–8 Hz), ``--no-plots``. Each measurement is a fresh
``python -m bogie_cosim.cli sweep`` process (start-up, probe, workers, points, results.csv):
wall time, and CPU of the process and its workers. The runs alternate (older, 2 workers, 1 worker,
then again), and the load (``uptime``) is printed with each. It prints the ratios asked of a sweep
(the median of the repeats' ratios, with their range):
older / this with 2 workers, and this on 1 worker / on 2; beside them the machine's capacity at that
moment (two independent CPU-bound processes against one; 2.0 on two idle cores, measured after each
repeat), which bounds the second ratio. Beside the command's ratio it prints the runner's own (from
reading the FMUs to the last row: sweep.json's ``elapsed_s``), the start-up outside it, and the
ratio the command would reach were its start-up only the floor of any Python process that steps
FMUs through fmpy (the interpreter and ``import numpy, fmpy``, timed here). On a loaded machine the
CPU ratio (of the process and its workers, medians) is the steadier figure; it is printed beside the
wall ratio. Each checkout
sweeps its own copy of the scenario (the scenario files' format may differ between them). The rows
of the two checkouts are compared (equal, apart from the timing columns).

    .venv/bin/python bench/bench_sweep_points.py [--points 200] [--stop 2] [--repeat 1]
        [--fmu-dir fmus/native] [--against OLD_CHECKOUT --against-fmu-dir OLD_CHECKOUT/fmus/native]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import FMU_DIR, ROOT, SCENARIO, median
from bench_sweep_scaling import capacity

FRONT, REAR = "instances.drive_front.parameters.f_y", "instances.drive_rear.parameters.f_y"
TIMING = {"point_time_s", "setup_s", "worker", "wall_time_s", "real_time_factor", "setup_time_s", "reused"}


def definition(path: Path, points: int, stop: float, scenario: Path = SCENARIO) -> Path:
    path.write_text(f'name = "points{points}"\nscenario = "{scenario}"\nset = ["simulation.stop = {stop}"]\n'
                    f'[[axes]]\npath = ["{FRONT}", "{REAR}"]\n'
                    f'grid = {{ start = 1.0, stop = 8.0, num = {points}, scale = "log" }}\n'
                    '[metrics]\ncollect = ["max_abs_track_shift_force_kN", "track_shift_force_2m_max_kN", '
                    '"max_abs_frame_lateral_mm"]\n')
    return path


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True, check=False).stdout.strip()


def sweep(tree: Path | None, fmu_dir: Path, sweep_file: Path, workers: int, out: Path) -> tuple[float, float]:
    """(wall s, CPU s of the process and its workers) of one ``bogie-cosim sweep`` of ``tree``'s code
    (None: this checkout)."""
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(tree / "src"), str(tree)])
    command = [sys.executable, "-m", "bogie_cosim.cli", "sweep", str(sweep_file), "--workers", str(workers),
               "--fmu-dir", str(fmu_dir), "--no-plots", "--quiet", "--out", str(out)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, env=env, check=False)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"sweep of {tree or 'this checkout'} failed ({done.returncode}): {done.stderr[-800:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def elapsed(out: Path) -> float:
    """The runner's own time of the sweep in ``out`` (sweep.json's last run), s."""
    return float(json.loads((out / "sweep.json").read_text())["runs"][-1]["elapsed_s"])


def floor() -> float:
    """Wall time of the interpreter with numpy and fmpy imported (BLAS on one thread, as a sweep's), s:
    the least start-up of a Python process that steps FMUs through fmpy (best of 5)."""
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1")
    best = float("inf")
    for _ in range(5):
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import numpy, fmpy"], check=True, env=env)
        best = min(best, time.perf_counter() - t)
    return best


def rows(out: Path) -> dict[str, dict[str, str]]:
    with open(out / "results.csv", newline="") as fh:
        lines = [line for line in fh if not line.startswith("#")]
    return {r["point_id"]: {k: v for k, v in r.items() if k not in TIMING} for r in csv.DictReader(lines)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--stop", type=float, default=2.0, help="simulated time per point, s")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--fmu-dir", type=Path, default=FMU_DIR / "native")
    ap.add_argument("--against", type=Path, help="an older checkout, run on 2 workers with its own code")
    ap.add_argument("--against-fmu-dir", type=Path, help="its native FMUs (default AGAINST/fmus/native)")
    args = ap.parse_args()
    cases: dict[str, tuple[Path | None, Path, int]] = {}
    if args.against:
        cases["older, 2 workers"] = (args.against.resolve(), args.against_fmu_dir or args.against / "fmus" / "native",
                                     2)
    cases["this, 2 workers"] = (None, args.fmu_dir, 2)
    cases["this, 1 worker"] = (None, args.fmu_dir, 1)
    print(f"{args.points} points x {args.stop:g} s, paper bogie, native FMUs, f_y 1-8 Hz; {os.cpu_count()} CPUs")
    walls: dict[str, list[float]] = {k: [] for k in cases}
    cpus: dict[str, list[float]] = {k: [] for k in cases}
    runner: dict[str, list[float]] = {k: [] for k in cases}
    floors: list[float] = []
    with tempfile.TemporaryDirectory(prefix="bench_points_") as tmp:
        sweep_files = {label: definition(Path(tmp) / f"points{k}.toml", args.points, args.stop,
                                         SCENARIO if tree is None else tree / SCENARIO.relative_to(ROOT))
                       for k, (label, (tree, _, _)) in enumerate(cases.items())}
        seen: dict[str, dict] = {}
        caps: list[float] = []
        for r in range(args.repeat):
            for label, (tree, fmu_dir, workers) in cases.items():
                out = Path(tmp) / f"{label.replace(' ', '_').replace(',', '')}_{r}"
                load_before = uptime()
                wall, cpu = sweep(tree, fmu_dir, sweep_files[label], workers, out)
                walls[label].append(wall)
                cpus[label].append(cpu)
                runner[label].append(elapsed(out))
                seen[label] = rows(out)
                print(f"  {label:18s} {wall:7.2f} s wall {cpu:7.2f} s CPU ({wall / args.points * 1e3:6.1f} ms per "
                      f"point), runner {runner[label][-1]:5.2f} s   before: {load_before}")
            caps.append(capacity())
            floors.append(floor())
            this = walls["this, 2 workers"][-1]
            older = (f"older / this, 2 workers {walls['older, 2 workers'][-1] / this:.2f}x; "
                     if args.against else "")
            print(f"  repeat {r + 1}: {older}1 worker / 2 workers {walls['this, 1 worker'][-1] / this:.2f}x; "
                  f"machine capacity {caps[-1]:.2f}x")
        print(f"  after: {uptime()}")
    first = next(iter(seen.values()))
    print("rows of all cases equal (timing columns apart):", all(v == first for v in seen.values()))
    def ratios(a: list[float], b: list[float]) -> str:
        """The median of the repeats' ratios a / b and their range."""
        r = [x / y for x, y in zip(a, b, strict=True)]
        return f"{median(r):.2f}x ({min(r):.2f}-{max(r):.2f})"

    one, two = "this, 1 worker", "this, 2 workers"
    print(f"medians of the {args.repeat} repeat(s)' ratios (their range):")
    if args.against:
        older = "older, 2 workers"
        print(f"older / this, 2 workers: {ratios(walls[older], walls[two])} (target >= 3x); CPU (process and "
              f"workers) {ratios(cpus[older], cpus[two])}")
    print(f"this, 1 worker / 2 workers: {ratios(walls[one], walls[two])} (target >= 1.6x); machine capacity "
          f"{median(caps):.2f}x ({min(caps):.2f}-{max(caps):.2f}; 2 CPU-bound processes against 1, after each repeat)")
    print(f"  the runner alone (FMUs read, workers, points, rows): {ratios(runner[one], runner[two])}; start-up and "
          f"exit outside it: {median([w - e for w, e in zip(walls[one], runner[one], strict=True)]):.2f} and "
          f"{median([w - e for w, e in zip(walls[two], runner[two], strict=True)]):.2f} s")
    floored = [(f + e1) / (f + e2) for f, e1, e2 in zip(floors, runner[one], runner[two], strict=True)]
    print(f"  with a start-up of only the interpreter and `import numpy, fmpy` ({median(floors):.2f} s): "
          f"{median(floored):.2f}x ({min(floored):.2f}-{max(floored):.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
