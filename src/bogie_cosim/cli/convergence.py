"""``bogie-cosim convergence``: co-simulation error against the macro step (Jacobi and Gauss–Seidel)."""

from __future__ import annotations

import argparse
import csv
import io

from ..analysis.verify import convergence_table
from ..output.figures import label_axes
from ..output.files import atomic_write_text, savefig
from .commands import add_command
from .options import add_fmu_dir, add_out, json_results
from .shipped import scenario_path


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "convergence")
    p.add_argument("scenario", type=scenario_path, nargs="?", default="scenarios/paper_bogie.toml",
                   help="scenario file (TOML; default scenarios/paper_bogie.toml)")
    p.add_argument("--speeds-kmh", type=float, nargs="+", default=[180.0, 250.0], metavar="KMH",
                   help="running speeds, km/h (default 180 250)")
    p.add_argument("--steps", type=float, nargs="+", default=[0.001, 0.002, 0.005, 0.01, 0.02], metavar="S",
                   help="macro steps to compare, s (default 0.001 0.002 0.005 0.01 0.02)")
    add_fmu_dir(p)
    add_out(p, "CSV and PNG")
    json_results(p, "convergence.csv")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if any(h <= 0 for h in args.steps):
        raise ValueError("--steps must be > 0 s")
    rows = convergence_table(args.scenario, args.speeds_kmh, sorted(args.steps), fmu_dir=args.fmu_dir, progress=print)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(args.out / "convergence.csv", buf.getvalue())
    fig, ax = plt.subplots(figsize=(7, 5))
    for v in args.speeds_kmh:
        for algorithm, marker in (("jacobi", "s--"), ("gauss-seidel", "o-")):
            sel = [r for r in rows if r["speed_kmh"] == v and r["algorithm"] == algorithm and r["status"] == "ok"]
            ax.loglog([r["step_s"] * 1e3 for r in sel], [abs(r["decay_rate_error_1_per_s"]) for r in sel], marker,
                      label=f"{algorithm}, {v:g} km/h")
    ax.axhline(0.005, color="r", lw=0.8, label="tolerance 0.005 1/s")
    label_axes(ax, "macro step, ms", "|decay rate error|, 1/s", "Hunting decay rate: co-simulation against Re λ",
               grid="both")
    savefig(fig, args.out / "convergence.png")
    print(args.out / "convergence.csv")
    return 0
