"""max |H| per axle against the macro step, per coupling scheme, against a 0.5 ms Gauss–Seidel run.

Runs the physical drives A and B (h = 0.1 m) and locomotives 1 and 2 on DB-high (seed 1) at
200 km/h for ``--stop`` s with Gauss–Seidel (today's scheme) and the implicit couplings at several
steps, writes ``coupling_accuracy.csv`` (system, algorithm, step_s, status, worst_error_percent,
wall_s) into ``--out`` and plots the worst per-axle error against the step (``--plot FILE``;
``--from-csv`` plots an existing CSV without running). The 0.5 ms run stands in for the
monolithic reference: the units integrate their bodies exactly, so at 0.5 ms the coupling error
is far below the 1 % tolerance (docs/coupling.md). Long: run under ``nice``.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import FMU_DIR, ROOT

TRACK = {"track.irregularity": "DB-high", "track.seed": 1, "speed.kmh": 200.0}
DRIVES = {"drives.drive_front.h": 0.1, "drives.drive_rear.h": 0.1, "instances.wheelset_front.parameters.y0": 0.0,
          "simulation.implicit_block": ["drive_*", "frame"]}
LOCO = {"simulation.implicit_block": ["drive_*", "frame_*"]}
SYSTEMS = {"physical drives A": ("physical_drive_A.toml", DRIVES),
           "physical drives B": ("physical_drive_B.toml", DRIVES),
           "locomotive 1": ("locomotive1.toml", LOCO), "locomotive 2": ("locomotive2.toml", LOCO)}
REFERENCE = ("gauss-seidel", 0.0005)
CASES = (("gauss-seidel", 0.002), ("gauss-seidel", 0.005), ("gauss-seidel", 0.01), ("implicit", 0.005),
         ("implicit", 0.01), ("implicit-hermite", 0.005), ("implicit-hermite", 0.01))
FIELDS = ["system", "algorithm", "step_s", "status", "worst_error_percent", "wall_s"]


def peaks(path: str, changes: dict, algorithm: str, step: float, stop: float) -> tuple[list[float] | None, float]:
    """(max |H| per axle in kN, or None if the run failed; wall time s)."""
    from bogie_cosim.run.runner import run_scenario
    from bogie_cosim.scenario import load_scenario

    sc = load_scenario(ROOT / "scenarios" / path, [], fmu_dir=FMU_DIR, changes={
        **TRACK, **changes, "simulation.algorithm": algorithm, "simulation.step": step, "simulation.stop": stop})
    t0 = time.perf_counter()
    try:
        _, summary, _ = run_scenario(sc, None, progress=False)
    except Exception:  # an unstable coupling ends in a discarded step
        return None, time.perf_counter() - t0
    return list(summary["max_abs_track_shift_force_kN"]), time.perf_counter() - t0


def measure(stop: float) -> list[dict]:
    rows = []
    for system, (path, changes) in SYSTEMS.items():
        ref, _ = peaks(path, changes, *REFERENCE, stop)
        for alg, h in CASES:
            H, wall = peaks(path, changes, alg, h, stop)
            worst = None if H is None or ref is None else max(100 * abs(a / b - 1) for a, b in zip(H, ref))
            rows.append({"system": system, "algorithm": alg, "step_s": h, "status": "ok" if H else "unstable",
                         "worst_error_percent": worst, "wall_s": round(wall, 2)})
            print(rows[-1], flush=True)
    return rows


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    systems = list(dict.fromkeys(r["system"] for r in rows))
    fig, axes = plt.subplots(1, len(systems), figsize=(3.2 * len(systems), 3.6), sharey=True)
    for ax, system in zip(axes, systems):
        for alg, marker in (("gauss-seidel", "o-"), ("implicit", "s-"), ("implicit-hermite", "^-")):
            sel = [r for r in rows if r["system"] == system and r["algorithm"] == alg]
            ok = [r for r in sel if r["status"] == "ok"]
            ax.semilogy([1e3 * float(r["step_s"]) for r in ok],
                        [max(float(r["worst_error_percent"]), 1e-3) for r in ok], marker, label=alg)
            for r in sel:
                if r["status"] != "ok":
                    ax.plot(1e3 * float(r["step_s"]), 10.0, "rx", ms=9)
        ax.axhline(1.0, color="r", lw=0.8)
        ax.set_title(system, fontsize=9)
        ax.set_xlabel("macro step, ms")
        ax.grid(True, which="both", alpha=0.4)
    axes[0].set_ylabel("worst max |H| error per axle, %  (x: unstable)")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stop", type=float, default=3.0)
    ap.add_argument("--out", type=Path, default=Path("."))
    ap.add_argument("--plot", type=Path)
    ap.add_argument("--from-csv", type=Path)
    args = ap.parse_args()
    if args.from_csv:
        with open(args.from_csv) as f:
            rows = list(csv.DictReader(f))
    else:
        rows = measure(args.stop)
        args.out.mkdir(parents=True, exist_ok=True)
        with open(args.out / "coupling_accuracy.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=FIELDS)
            w.writeheader()
            w.writerows(rows)
    if args.plot:
        plot(rows, args.plot)
        print(args.plot)


if __name__ == "__main__":
    main()
