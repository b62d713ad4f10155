"""``bogie-cosim rootlocus``: all eigenvalues against speed, as CSV and a picture."""

from __future__ import annotations

import argparse
import csv
import io
from pathlib import Path

import numpy as np

from bogie_core.linear import critical_speed, modes

from ..io import atomic_write_text, savefig
from ._model import add_model_arguments, models_from_args


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("rootlocus", help="root locus over a speed range (CSV + PNG)")
    add_model_arguments(p)
    p.add_argument("--vmin-kmh", type=float, default=20.0, help="lowest speed, km/h (default 20)")
    p.add_argument("--vmax-kmh", type=float, default=500.0, help="highest speed, km/h (default 500)")
    p.add_argument("--points", type=int, default=60, help="number of speeds (default 60)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not 3.6 <= args.vmin_kmh < args.vmax_kmh:
        raise ValueError(f"--vmin-kmh/--vmax-kmh = {args.vmin_kmh:g}/{args.vmax_kmh:g}: expected "
                         "3.6 <= vmin < vmax")
    if args.points < 2:
        raise ValueError(f"--points = {args.points}: expected at least 2")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    speeds = np.linspace(args.vmin_kmh, args.vmax_kmh, args.points) / 3.6
    fig, ax = plt.subplots(figsize=(8, 5.5))
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["configuration", "speed_kmh", "real_1_per_s", "imag_rad_per_s", "frequency_hz",
                     "damping_ratio", "mode", "dominant_body"])
    markers = "osv^D<>"
    for k, (_case, label, model) in enumerate(models_from_args(args)):
        pts = []
        for v in speeds:
            for m in modes(model, v):
                writer.writerow([label, f"{v * 3.6:.3f}", f"{m.eigenvalue.real:.6g}", f"{m.eigenvalue.imag:.6g}",
                                 f"{m.frequency_hz:.6g}", f"{m.damping_ratio:.6g}", m.label, m.dominant_body])
                pts.append((v * 3.6, m.eigenvalue.real, m.frequency_hz))
        pts = np.array(pts)
        sc = ax.scatter(pts[:, 1], pts[:, 2], c=pts[:, 0], s=10, cmap="viridis", marker=markers[k % 7],
                        label=label)
        cs = critical_speed(model, speeds[-1], v_min=speeds[0])
        if cs.speed is not None:
            ax.plot([0.0], [cs.mode.frequency_hz], "r*", ms=14)
            ax.annotate(f"  v_crit = {cs.speed_kmh:.0f} km/h\n  {cs.mode.label}",
                        (0.0, cs.mode.frequency_hz), color="r", fontsize=8)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlabel("real part of eigenvalue, 1/s")
    ax.set_ylabel("frequency, Hz")
    ax.set_xlim(left=max(ax.get_xlim()[0], -40.0))
    ax.set_ylim(0.0, 12.0)
    ax.set_title("Root locus (colour: speed, km/h; star: critical point)")
    fig.colorbar(sc, ax=ax, label="speed, km/h")
    ax.legend(fontsize=7, loc="upper left")
    out = args.out
    atomic_write_text(out / "rootlocus.csv", buf.getvalue())
    savefig(fig, out / "rootlocus.png")
    print(out / "rootlocus.csv")
    print(out / "rootlocus.png")
    return 0
