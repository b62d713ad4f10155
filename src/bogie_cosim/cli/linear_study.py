"""``bogie-cosim fy-sweep`` and ``bogie-cosim hunting-frequency``: linear studies (CSV + PNG)."""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path

import numpy as np

from ..analysis.linear import default_fy_grid, fy_sweep, hunting_frequency_map, limits
from ..output.files import atomic_write_text, savefig
from ..output.progress import ProgressBar
from ..studies.common import label_axes
from ._model import params_from_args
from .commands import add_command


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "fy-sweep")
    p.add_argument("--xi", dest="xis", type=float, nargs="+", default=[0.1, 0.3, 1.0],
                   help="damping ratios (default 0.1 0.3 1)")
    p.add_argument("--fy", dest="fys", type=float, nargs="+", default=None, help="frequencies, Hz (default 0.5-15)")
    p.add_argument("--conicity", type=float, default=None)
    p.add_argument("--config", default=None, metavar="FILE.toml")
    p.add_argument("--vmax-kmh", type=float, default=720.0)
    p.add_argument("--out", type=Path, required=True)
    p.set_defaults(func=run_fy_sweep, fy=None, xi=None, fy_rear=None, xi_rear=None, case="flexible")
    q = add_command(sub, "hunting-frequency")
    q.add_argument("--conicities", type=float, nargs="+", default=[0.05, 0.1, 0.15, 0.25, 0.35])
    q.add_argument("--vmax-kmh", type=float, default=300.0)
    q.add_argument("--config", default=None, metavar="FILE.toml")
    q.add_argument("--out", type=Path, required=True)
    q.set_defaults(func=run_hunting, conicity=None, fy=None, xi=None, fy_rear=None, xi_rear=None, case="none")


def _write_csv(path: Path, rows: list[dict]) -> None:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(path, buf.getvalue())


def run_fy_sweep(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p, _, _ = params_from_args(args)
    fys = np.array(args.fys) if args.fys else default_fy_grid()
    if np.any(fys <= 0) or any(x < 0 for x in args.xis):
        raise ValueError("--fy must be > 0 Hz and --xi >= 0")
    v_max = args.vmax_kmh / 3.6
    bar = ProgressBar(len(fys) * len(args.xis), "fy-sweep", unit="model")
    rows = fy_sweep(p, args.xis, fys, v_max, progress=bar.update)
    bar.close()
    lim = limits(p, v_max)
    _write_csv(args.out / "fy_sweep.csv", rows)
    fig, ax = plt.subplots(figsize=(8, 5))
    for xi in args.xis:
        sel = [r for r in rows if r["xi_y"] == xi]
        ax.plot([r["f_y_hz"] for r in sel], [r["critical_speed_kmh"] or np.nan for r in sel], "o-", ms=3,
                label=f"flexible, ξ_y = {xi:g}")
    for case, style in (("none", "k--"), ("rigid", "k:")):
        if lim[case] is not None:
            ax.axhline(lim[case], ls=style[1:], color="k", label=f"{case}: {lim[case]:.0f} km/h")
    ax.set_xscale("log")
    label_axes(ax, "drive suspension frequency f_y, Hz", "linear critical speed, km/h",
               "Critical speed against the drive suspension frequency", grid="both")
    savefig(fig, args.out / "fy_sweep.png")
    print(args.out / "fy_sweep.csv")
    print(args.out / "fy_sweep.png")
    return 0


def run_hunting(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    p, _, _ = params_from_args(args)
    if any(c <= 0 for c in args.conicities) or args.vmax_kmh <= 10:
        raise ValueError("--conicities must be > 0 and --vmax-kmh > 10")
    speeds = np.linspace(10.0, args.vmax_kmh, 30)
    rows = hunting_frequency_map(p, speeds, args.conicities)
    _write_csv(args.out / "hunting_frequency.csv", rows)
    fig, ax = plt.subplots(figsize=(8, 5))
    for lam in args.conicities:
        sel = [r for r in rows if r["lambda_e"] == lam]
        line, = ax.plot([r["speed_kmh"] for r in sel], [r["hunting_hz"] for r in sel], label=f"λ_e = {lam:g}")
        ax.plot([r["speed_kmh"] for r in sel], [r["klingel_bogie_hz"] for r in sel], ":", color=line.get_color())
    ax.set_xlabel("speed, km/h")
    ax.set_ylabel("hunting frequency, Hz")
    ax.set_title("Hunting frequency (solid: eigenvalue, no-drive bogie; dotted: Klingel rigid bogie)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    savefig(fig, args.out / "hunting_frequency.png")
    print(args.out / "hunting_frequency.csv")
    print(args.out / "hunting_frequency.png")
    return 0
