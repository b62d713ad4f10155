"""CPU of one `bogie-cosim sweep` by phase (this checkout, in this process): where a sweep's fixed
cost goes and what its points cost, to read its scaling on two workers against the Amdahl bound.

The sweep is the one of ``bench_sweep_points.py`` (the paper bogie with native FMUs, ``--points``
points of ``--stop`` s over the drives' f_y, ``--no-plots``), run through the command line's
``main`` in this process, with the runner's phases timed: the interpreter and the imports before
the workers fork, the runner's own work while the workers start (the axes' check, sweep.json's
provenance), the loop that writes the rows, and the workers' CPU (the first point of each worker,
which loads its FMUs, and the median of the others).

    .venv/bin/python bench/profile_sweep_phases.py [--workers 2] [--points 200] [--stop 2]
"""

from __future__ import annotations

import argparse
import resource
import sys
import tempfile
import time
from pathlib import Path

T0_CPU = time.process_time()  # the interpreter's start-up, before this script's imports


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--stop", type=float, default=2.0)
    ap.add_argument("--fmu-dir", type=Path, default=Path(__file__).parents[1] / "fmus" / "native")
    args = ap.parse_args()
    cpu: dict[str, float] = {}

    def mark(key: str) -> None:
        cpu.setdefault(key, time.process_time())

    mark("start")
    from bogie_cosim.cli.main import main as cli
    from bogie_cosim.sweep import backends, engine

    mark("imported")
    sys.path.insert(0, str(Path(__file__).parent))
    from bench_sweep_points import definition  # after the timed imports (it imports the sweep's modules)

    def timed(name: str):
        method = getattr(engine.SweepRunner, name)

        def call(*a, **k):
            mark(f"> {name}")
            try:
                return method(*a, **k)
            finally:
                mark(f"< {name}")
        return call

    for name in ("validate", "_prepare_provenance", "_start_points", "_loop"):
        if hasattr(engine.SweepRunner, name):  # an older checkout (PYTHONPATH) may lack some
            setattr(engine.SweepRunner, name, timed(name))
    records: list[dict] = []
    result = backends.LocalProcesses.result

    def kept(self, future):
        out = result(self, future)
        for r in out if isinstance(out, list) else [out]:
            records.extend([r, r["probe"]] if "probe" in r else [r])  # the probe's record is taken later
        return out

    backends.LocalProcesses.result = kept
    with tempfile.TemporaryDirectory(prefix="profile_sweep_") as tmp:
        sweep = definition(Path(tmp) / "points.toml", args.points, args.stop)
        t = time.perf_counter()
        cli(["sweep", str(sweep), "--workers", str(args.workers), "--fmu-dir", str(args.fmu_dir), "--no-plots",
             "--quiet", "--out", str(Path(tmp) / "out")])
        wall = time.perf_counter() - t
    own = resource.getrusage(resource.RUSAGE_SELF)
    workers = resource.getrusage(resource.RUSAGE_CHILDREN)

    def ms(a: str, b: str) -> float:
        return (cpu[b] - cpu[a]) * 1e3 if a in cpu and b in cpu else float("nan")

    key = "point_cpu_s" if any("point_cpu_s" in r for r in records) else "point_time_s"  # older: wall only
    first = sorted(r[key] * 1e3 for r in records if not r.get("reused") and key in r)
    steady = sorted(r[key] * 1e3 for r in records if r.get("reused") and key in r)
    print(f"{args.points} points x {args.stop:g} s on {args.workers} worker(s): {wall:.2f} s wall (the command)")
    print(f"runner CPU {(own.ru_utime + own.ru_stime) * 1e3:.0f} ms: interpreter {T0_CPU * 1e3:.0f}, imports "
          f"{ms('start', 'imported'):.0f}, while the workers start {ms('> _start_points', '< _start_points'):.0f} "
          f"(axes {ms('> validate', '< validate'):.0f}, provenance "
          f"{ms('> _prepare_provenance', '< _prepare_provenance'):.0f}), rows {ms('> _loop', '< _loop'):.0f}")
    print(f"workers CPU {(workers.ru_utime + workers.ru_stime) * 1e3:.0f} ms: the run that loads a worker's FMUs "
          f"{', '.join(f'{x:.0f}' for x in first)} ms (one is the probe), the other {len(steady)} points "
          f"{steady[len(steady) // 2]:.2f} ms each (median), {sum(steady):.0f} ms in all")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
