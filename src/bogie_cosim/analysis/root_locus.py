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

#: Where a critical-point label may sit: (offset from the star in points, ha, va), in order of preference:
#: up and left of the star, higher, further left, below and left.
LABEL_PLACES = (((-16, 18), "right", "bottom"), ((-16, 62), "right", "bottom"), ((-70, 30), "right", "bottom"),
                ((-16, -18), "right", "top"), ((-70, -40), "right", "top"))


def covered(ax, note, points: np.ndarray, margin: float = 3.0) -> int:
    """How many of ``points`` (data units) the label ``note`` hides, its box grown by ``margin`` px;
    a box that leaves the axes counts as hiding every point."""
    from matplotlib.text import Text

    box = Text.get_window_extent(note).padded(margin)  # the text and its pad, not the arrow
    frame = ax.get_window_extent()
    if box.x0 < frame.x0 or box.x1 > frame.x1 or box.y0 < frame.y0 or box.y1 > frame.y1:
        return len(points)
    xy = ax.transData.transform(points)
    return int(np.count_nonzero((xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0)
                                & (xy[:, 1] <= box.y1)))


def place_clear(ax, note, points: np.ndarray) -> None:
    """Put ``note`` at the first of :data:`LABEL_PLACES` that hides the fewest locus ``points``."""
    best = None
    for k, (offset, ha, va) in enumerate(LABEL_PLACES):
        note.set_position(offset)
        note.set_ha(ha)
        note.set_va(va)
        hidden = covered(ax, note, points)
        if best is None or hidden < best[0]:
            best = (hidden, k)
        if hidden == 0:
            return
    offset, ha, va = LABEL_PLACES[best[1]]
    note.set_position(offset)
    note.set_ha(ha)
    note.set_va(va)


def place_labels(fig, labels: list) -> None:
    """Place each (axes, label, locus points) of ``labels`` by :func:`place_clear`, in the figure's final
    layout (no layout engine: the axes are where subplots_adjust and the colorbar put them). The labels'
    offsets are anchored to their stars in display units, without drawing the figure."""
    renderer = fig.canvas.get_renderer()
    for ax, note, points in labels:
        note.update_positions(renderer)  # the offset's transform from the star, as a draw sets it
        place_clear(ax, note, points)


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
    labels = []  # (axes, critical-point label, the locus points (real part, Hz)) of every panel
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
            # the label on a white box with an arrow to the star, placed once the layout is final
            note = ax.annotate(f"{cs.speed_kmh:.0f} km/h, {cs.mode.frequency_hz:.2f} Hz\n{cs.mode.label}",
                               (0.0, cs.mode.frequency_hz), xytext=LABEL_PLACES[0][0], textcoords="offset points",
                               ha="right", va="bottom", color="r", fontsize=8,
                               bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "r", "alpha": 0.85},
                               arrowprops={"arrowstyle": "-", "color": "r", "lw": 0.8})
            labels.append((ax, note, pts[:, 1:]))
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
    place_labels(fig, labels)
    return atomic_write_text(out / "rootlocus.csv", buf.getvalue()), savefig(fig, out / "rootlocus.png")
