"""Step-size control on the physical drives A: steps taken and max |H| error against the monolithic model.

The paper bogie with physical drives A (h = 0.1 m) on DB-high (seed 1) at 200 km/h for ``--stop``
s, the accuracy case of ``coupling_accuracy.py``. Each controlled run (``[simulation] tolerance``)
estimates its error either on the interface outputs (the default) or on the signals named by
``simulation.tolerance_signals``; the table gives the accepted steps, the rejected ones, the step
histogram, the worst per-axle max |H| error against the core's monolithic model (tolerance 1 %)
and the wall time, next to fixed-step runs of the same scheme (output every 40 ms in all runs, so
the output grid does not cap the steps). Native FMUs by default. Long
(minutes): run under ``nice``.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import ROOT, load
from coupling_accuracy import PEAK_SYSTEMS, scenario

#: Output interval, s: a controlled stretch never crosses a sample (max |H| is the in-step maximum).
OUTPUT = 0.04
#: (label, algorithm, base tick s, max step s, tolerance, tolerance_signals); tolerance None: fixed step.
CASES = (
    ("GS fixed 2 ms", "gauss-seidel", 0.002, None, None, []),
    ("GS fixed 5 ms", "gauss-seidel", 0.005, None, None, []),
    ("GS 0.5-8 ms, tol 1e-2, interface", "gauss-seidel", 0.0005, 0.008, 1e-2, []),
    ("GS 0.5-8 ms, tol 5e-2, interface", "gauss-seidel", 0.0005, 0.008, 5e-2, []),
    ("GS 0.5-8 ms, tol 1e-3, wheelset H", "gauss-seidel", 0.0005, 0.008, 1e-3, ["wheelset_*.H"]),
    ("GS 0.5-8 ms, tol 1e-2, wheelset H", "gauss-seidel", 0.0005, 0.008, 1e-2, ["wheelset_*.H"]),
    ("GS 0.5-8 ms, tol 1e-2, body positions", "gauss-seidel", 0.0005, 0.008, 1e-2, ["*.y", "*.psi"]),
    ("hermite fixed 5 ms", "implicit-hermite", 0.005, None, None, []),
    ("hermite fixed 10 ms", "implicit-hermite", 0.01, None, None, []),
    ("hermite 1.25-10 ms, tol 1e-2, interface", "implicit-hermite", 0.00125, 0.01, 1e-2, []),
    ("hermite 1.25-10 ms, tol 1e-2, wheelset H", "implicit-hermite", 0.00125, 0.01, 1e-2, ["wheelset_*.H"]),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=3.0, help="simulated time, s")
    ap.add_argument("--fmu-dir", type=Path, default=ROOT / "fmus" / "native")
    ap.add_argument("--only", help="run only the cases whose label contains this text")
    args = ap.parse_args()
    from bogie_cosim.analysis.monolithic_reference import monolithic_reference, relative_errors
    from bogie_cosim.run.runner import run_scenario

    path, changes = PEAK_SYSTEMS["physical drives A"]
    print(f"FMUs: {args.fmu_dir}; {load()}", flush=True)
    ref = monolithic_reference(scenario(path, changes, args.fmu_dir, stop=args.stop))
    print(f"monolithic max |H| = {[round(x, 4) for x in ref.max_abs_H_kN]} kN ({ref.wall_s:.0f} s)", flush=True)
    print("| case | accepted steps | rejected | steps taken (ms: count) | worst max \\|H\\| error | wall s |")
    print("|---|---|---|---|---|---|")
    for label, alg, tick, max_step, tol, signals in CASES:
        if args.only and args.only not in label:
            continue
        control = {} if tol is None else {"simulation.tolerance": tol, "simulation.max_step": max_step,
                                          "simulation.tolerance_signals": signals}
        sc = scenario(path, {**changes, **control, "output.interval": OUTPUT}, args.fmu_dir, alg, tick, args.stop)
        t0 = time.perf_counter()
        try:
            _, summary, _ = run_scenario(sc, None, progress=False)
        except Exception as e:  # an unstable run: a discarded step at the base tick
            print(f"| {label} | failed: {type(e).__name__} | | | | {time.perf_counter() - t0:.1f} |", flush=True)
            continue
        wall = time.perf_counter() - t0
        err = max(abs(e) for e in relative_errors(summary["max_abs_track_shift_force_kN"], ref))
        sc_ = summary.get("step_control")
        if sc_ is None:
            row = f"| {label} | {summary['macro_steps']} | – | {1e3 * tick:g}: all |"
        else:
            hist = ", ".join(f"{1e3 * float(k):g}: {v}" for k, v in sc_["histogram"].items())
            row = f"| {label} | {sc_['accepted']} | {sc_['rejected']} | {hist} |"
        print(f"{row} {err:.3f} % | {wall:.1f} |", flush=True)
    print(load())


if __name__ == "__main__":
    main()
