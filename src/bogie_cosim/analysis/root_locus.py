"""Root locus: all eigenvalues of bogie models against speed, as CSV and a picture (paper Figs. 3 and 5)."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from bogie_core.linear import critical_speed, modes
from bogie_core.multibody import Model

from ..output.files import atomic_write_text, savefig
from .linear import ROOTLOCUS_VMAX_KMH, ROOTLOCUS_VMIN_KMH


def write_root_locus(models: list[tuple[str, str, Model]], out: Path, vmin_kmh: float = ROOTLOCUS_VMIN_KMH,
                     vmax_kmh: float = ROOTLOCUS_VMAX_KMH, points: int = 60) -> tuple[Path, Path]:
    """rootlocus.csv (every eigenvalue of each [(case, label, model)] at ``points`` speeds from vmin to vmax,
    km/h) and rootlocus.png (one panel per model, the critical point starred) in ``out``."""
    if not 3.6 <= vmin_kmh < vmax_kmh:
        raise ValueError(f"--vmin-kmh/--vmax-kmh = {vmin_kmh:g}/{vmax_kmh:g}: expected "
                         "3.6 <= vmin < vmax")
    if points < 2:
        raise ValueError(f"--points = {points}: expected at least 2")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    speeds = np.linspace(vmin_kmh, vmax_kmh, points) / 3.6
    cols = min(3, len(models))
    rows_n = -(-len(models) // cols)
    fig, axes = plt.subplots(rows_n, cols, figsize=(5.2 * cols, 4.2 * rows_n), squeeze=False)
    buf = io.StringIO()
    writer = csv.writer(buf)
    writer.writerow(["configuration", "speed_kmh", "real_1_per_s", "imag_rad_per_s", "frequency_hz",
                     "damping_ratio", "mode", "dominant_body"])
    for ax, (_case, label, model) in zip(axes.flat, models):
        pts = []
        for v in speeds:
            for m in modes(model, v):
                lam = m.eigenvalue
                for ev in ((lam, lam.conjugate()) if lam.imag > 0 else (lam,)):  # every eigenvalue
                    writer.writerow([label, f"{v * 3.6:.3f}", f"{ev.real:.9g}", f"{ev.imag:.9g}",
                                     f"{m.frequency_hz:.6g}", f"{m.damping_ratio:.6g}", m.label, m.dominant_body])
                pts.append((v * 3.6, lam.real, m.frequency_hz))
        pts = np.array(pts)
        sc = ax.scatter(pts[:, 1], pts[:, 2], c=pts[:, 0], s=6, cmap="viridis",
                        vmin=vmin_kmh, vmax=vmax_kmh)
        cs = critical_speed(model, speeds[-1], v_min=speeds[0])
        if cs.speed is not None:
            ax.plot([0.0], [cs.mode.frequency_hz], "r*", ms=12)
            # the label sits up and to the left of the star, on a white box, with an arrow to it
            ax.annotate(f"{cs.speed_kmh:.0f} km/h, {cs.mode.frequency_hz:.2f} Hz\n{cs.mode.label}",
                        (0.0, cs.mode.frequency_hz), xytext=(-16, 18), textcoords="offset points",
                        ha="right", va="bottom", color="r", fontsize=8,
                        bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "r", "alpha": 0.85},
                        arrowprops={"arrowstyle": "-", "color": "r", "lw": 0.8})
        ax.axvline(0.0, color="k", lw=0.8)
        ax.set_xlim(-30.0, 6.0)
        ax.set_ylim(0.0, 11.0)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("real part of the eigenvalue, 1/s")
        ax.set_ylabel("frequency, Hz")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(models):]:
        ax.set_visible(False)
    fig.subplots_adjust(hspace=0.35, wspace=0.3)  # before the colorbar, which takes its room from the axes
    fig.colorbar(sc, ax=axes, label="speed, km/h", shrink=0.8)
    fig.suptitle("Root locus (star: critical point)")
    return atomic_write_text(out / "rootlocus.csv", buf.getvalue()), savefig(fig, out / "rootlocus.png")
