"""Wall time of one reused sweep point by phase, in this process: where a native point's fixed
cost goes beside the compiled loop's stepping.

The points are those of ``bench_sweep_points.py`` (the paper bogie with native FMUs, ``--stop`` s,
the drives' f_y over 1-8 Hz), run one after the other by the worker's ``run_point`` on the same
loaded FMUs after a first point that loads them. Each phase's functions are wrapped with a timer;
the phases nest (indented under the phase that calls them), each line the phase's total per
point. Also printed: the median per point (wall and CPU, from the points' records). An older
checkout runs with ``PYTHONPATH=OLD/src:OLD`` (a phase it lacks is left out). On a loaded machine
compare the phases beside the C stepping, whose time moves with the load alone.

    .venv/bin/python bench/profile_point_phases.py [--points 200] [--stop 2] [--fmu-dir fmus/native]
"""

from __future__ import annotations

import argparse
import functools
import statistics
import sys
import time
import warnings
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import SCENARIO

FRONT, REAR = "instances.drive_front.parameters.f_y", "instances.drive_rear.parameters.f_y"
METRICS = ("max_abs_track_shift_force_kN", "track_shift_force_2m_max_kN", "max_abs_frame_lateral_mm")


def timed(spent: Counter, owner, name: str, label: str) -> None:
    """Wrap ``owner.name`` (if it has one) so that its wall time adds to ``spent[label]``."""
    f = getattr(owner, name, None)
    if f is None:
        return

    @functools.wraps(f)
    def call(*a, **k):
        t = time.perf_counter()
        try:
            return f(*a, **k)
        finally:
            spent[label] += time.perf_counter() - t

    setattr(owner, name, call)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--stop", type=float, default=2.0)
    ap.add_argument("--fmu-dir", type=Path, default=Path(__file__).parents[1] / "fmus" / "native")
    args = ap.parse_args()
    warnings.simplefilter("ignore")  # a stale-build warning does not change the timing
    import bogie_cosim.run.observers as O
    import bogie_cosim.run.runner as R
    import bogie_cosim.sweep.worker as W
    import orchestrator.execution as E
    import orchestrator.kernel as K
    import orchestrator.kernel.binding as B
    import orchestrator.kernel.blocks as BL

    spent: Counter = Counter()
    phases = [(W, "load_scenario", "load_scenario"), (W, "cached_simulation", "reuse the loaded FMUs (reconfigure)"),
              (W, "run_scenario", "run_scenario, of which:"), (R, "check_bogie_ports", "  check_bogie_ports"),
              (R, "warn_stale_builds", "  warn_stale_builds"), (R, "TrackShiftObserver", "  TrackShiftObserver()"),
              (E.Simulation, "initialize", "  initialize"), (K, "compiled_loop", "  compiled loop's set-up"),
              (BL, "run_blocks", "  run_blocks, of which:"), (B.KernelLoop, "run", "    C stepping (KernelLoop.run)"),
              (E.Simulation, "_finish", "  observers' finish, of which:"),
              (O.TrackShiftObserver, "finish", "    TrackShiftObserver.finish"), (R, "summarize", "  summarize")]
    for owner, name, label in phases:
        timed(spent, owner, name, label)

    def task(i: int):
        f = 1.0 + 7.0 * i / args.points
        return W.PointTask(str(i), str(SCENARIO.resolve()), str(args.fmu_dir.resolve()),
                           {"simulation.stop": args.stop, FRONT: f, REAR: f}, METRICS)

    first = W.run_point(task(0))
    if first["status"] != "ok":
        raise SystemExit(f"the first point failed: {first['error']}")
    spent.clear()
    t = time.perf_counter()
    records = [W.run_point(task(i)) for i in range(1, args.points + 1)]
    wall = (time.perf_counter() - t) / args.points
    assert all(r["status"] == "ok" and r["reused"] for r in records)
    print(f"{args.points} reused points x {args.stop:g} s (paper bogie, {args.fmu_dir}): {wall * 1e3:.2f} ms each "
          f"with the timers; median {statistics.median(r['point_time_s'] for r in records) * 1e3:.2f} ms wall, "
          f"{statistics.median(r['point_cpu_s'] for r in records) * 1e3:.2f} ms CPU")
    for _, _, label in phases:
        if label in spent:
            print(f"  {label:38s} {spent[label] / args.points * 1e3:6.3f} ms")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
