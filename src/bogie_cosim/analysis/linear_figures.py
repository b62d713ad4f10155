"""Figures of the linear studies: critical speed against f_y (paper Fig. 2) and hunting frequency (Fig. 12).

:func:`write_fy_sweep` and :func:`write_hunting_frequency` write a CSV and a PNG each; they are what
``bogie-cosim fy-sweep`` / ``hunting-frequency`` and the reproduce stages run.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from bogie_core.multibody import Model
from bogie_core.parameters import BogieParams, Drive, ModalDrive

from ..output.figures import label_axes
from ..output.files import atomic_write_text, savefig
from ..output.progress import ProgressBar
from .linear import default_fy_grid, fy_sweep, hunting_frequency_map, limits

#: Defaults of the f_y sweep (Fig. 2): damping ratios and the upper end of the critical-speed search, km/h.
FY_SWEEP_XIS, FY_SWEEP_VMAX_KMH = (0.1, 0.3, 1.0), 720.0
#: Defaults of the hunting-frequency map (Fig. 12): conicities and the top speed, km/h.
HUNTING_CONICITIES, HUNTING_VMAX_KMH = (0.05, 0.1, 0.15, 0.25, 0.35), 300.0


def _write_csv(path: Path, rows: list[dict]) -> Path:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
    return atomic_write_text(path, buf.getvalue())


def write_fy_sweep(p: BogieParams, out: Path, xis: Sequence[float] = FY_SWEEP_XIS,
                   fys: Sequence[float] | None = None, vmax_kmh: float = FY_SWEEP_VMAX_KMH,
                   drives: tuple[Drive, Drive] = (ModalDrive(), ModalDrive()),
                   linearise: Callable[[Model], Model] | None = None, contact: str = "") -> tuple[Path, Path]:
    """fy_sweep.csv/.png in ``out``: the linear critical speed against f_y (Hz; default 0.5-15) per ξ_y (Fig. 2)
    of the bogie ``p`` with ``drives`` (their masses and inertias kept, :func:`~.linear.fy_sweep`);
    ``linearise`` and ``contact``: a profile contact's linearisation and its label (in the title)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fys = np.array(fys) if fys is not None else default_fy_grid()
    if np.any(fys <= 0) or any(x < 0 for x in xis):
        raise ValueError("--fy must be > 0 Hz and --xi >= 0")
    v_max = vmax_kmh / 3.6
    bar = ProgressBar(len(fys) * len(xis), "fy-sweep", unit="model")
    rows = fy_sweep(p, xis, fys, v_max, progress=bar.update, drives=drives, linearise=linearise)
    bar.close()
    lim = limits(p, v_max, drives, linearise)
    csv_path = _write_csv(out / "fy_sweep.csv", rows)
    fig, ax = plt.subplots(figsize=(8, 5))
    for xi in xis:
        sel = [r for r in rows if r["xi_y"] == xi]
        ax.plot([r["f_y_hz"] for r in sel], [r["critical_speed_kmh"] or np.nan for r in sel], "o-", ms=3,
                label=f"flexible, ξ_y = {xi:g}")
    for case, style in (("none", "k--"), ("rigid", "k:")):
        if lim[case] is not None:
            ax.axhline(lim[case], ls=style[1:], color="k", label=f"{case}: {lim[case]:.0f} km/h")
    ax.set_xscale("log")
    label_axes(ax, "drive suspension frequency f_y, Hz", "linear critical speed, km/h",
               "Critical speed against the drive suspension frequency" + (f"\n{contact}" if contact else ""),
               grid="both")
    return csv_path, savefig(fig, out / "fy_sweep.png")


def write_hunting_frequency(p: BogieParams, out: Path, conicities: Sequence[float] = HUNTING_CONICITIES,
                            vmax_kmh: float = HUNTING_VMAX_KMH) -> tuple[Path, Path]:
    """hunting_frequency.csv/.png in ``out``: the no-drive bogie's hunting frequency against speed per λ_e (Fig. 12)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if any(c <= 0 for c in conicities) or vmax_kmh <= 10:
        raise ValueError("--conicities must be > 0 and --vmax-kmh > 10")
    speeds = np.linspace(10.0, vmax_kmh, 30)
    rows = hunting_frequency_map(p, speeds, conicities)
    csv_path = _write_csv(out / "hunting_frequency.csv", rows)
    fig, ax = plt.subplots(figsize=(8, 5))
    for lam in conicities:
        sel = [r for r in rows if r["lambda_e"] == lam]
        line, = ax.plot([r["speed_kmh"] for r in sel], [r["hunting_hz"] for r in sel], label=f"λ_e = {lam:g}")
        ax.plot([r["speed_kmh"] for r in sel], [r["klingel_bogie_hz"] for r in sel], ":", color=line.get_color())
    ax.set_xlabel("speed, km/h")
    ax.set_ylabel("hunting frequency, Hz")
    ax.set_title("Hunting frequency (solid: eigenvalue, no-drive bogie; dotted: Klingel rigid bogie)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return csv_path, savefig(fig, out / "hunting_frequency.png")
