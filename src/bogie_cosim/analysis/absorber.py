"""The drive unit as a dynamic vibration absorber (docs/model.md §8, paper Fig. 11): amplitude ratio, CSV + PNG."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from bogie_core.absorber import (
    K_C_TABLE2,
    AbsorberParams,
    amplitude_ratio,
    antiresonance,
    optimal_k_y,
    optimal_k_y_approx,
    optimal_ratio,
)
from bogie_core.parameters import BogieParams

from ..output.files import atomic_write_text, savefig, write_json

#: f_y / f_hunting grid of the plot.
RATIOS = np.round(np.linspace(0.2, 2.0, 1801), 6)
DEFAULT_XI = (0.0, 0.05, 0.1, 0.2, 0.3)


def _check(f_hunting: float, xis: Sequence[float]) -> None:
    if not (math.isfinite(f_hunting) and f_hunting > 0):
        raise ValueError(f"--f-hunting = {f_hunting:g}: expected a frequency > 0 Hz")
    for xi in xis:
        if not (math.isfinite(xi) and xi >= 0):
            raise ValueError(f"--xi = {xi:g}: expected a damping ratio >= 0")


def panel_summary(a: AbsorberParams, f_hunting: float, xis: list[float], definition: str = "modal") -> dict:
    """Eq. (9)/(10) optimum and, per ξ_y, the minimum of the amplitude ratio on the grid."""
    omega0 = 2 * math.pi * f_hunting
    k_opt = optimal_k_y(a, omega0)
    minima = []
    for xi in xis:
        g = amplitude_ratio(a, f_hunting, RATIOS, xi, definition)
        k = int(np.nanargmin(g))
        interior = 0 < k < len(RATIOS) - 1 and not np.isnan(g[k - 1])
        minima.append({"xi_y": xi, "min_frequency_ratio": float(RATIOS[k]), "min_amplitude_ratio": float(g[k]),
                       "interior_minimum": interior})
    return {
        "k_ce_N_per_m": a.k_ce, "m_de_kg": a.m_de, "m_fe_kg": a.m_fe, "k_py_N_per_m": a.k_py,
        "k_sye_N_per_m": a.k_sye, "f_hunting_hz": f_hunting,
        "optimal_k_y_N_per_m": k_opt, "optimal_k_y_approx_N_per_m": optimal_k_y_approx(a, omega0),
        "fy_definition": definition,
        "optimal_frequency_ratio": None if math.isnan(r := optimal_ratio(a, f_hunting, definition)) else r,
        "antiresonance_hz": antiresonance(a, k_opt) / (2 * math.pi) if k_opt > 0 else None,
        "minima": minima,
    }


def write_absorber(out: Path, xis: Sequence[float] = DEFAULT_XI, f_hunting: float = 2.0,
                   kces: Sequence[float] = (K_C_TABLE2, 0.0), m_de: float | None = None,
                   definition: str = "modal") -> tuple[list[Path], list[dict]]:
    """absorber.csv, absorber_summary.json and absorber.png in ``out``: |y_f / y_w| against f_y / f_hunting
    (Hz) per ξ_y, one panel per k_ce (N/m), m_de (kg; default m_d of Table 1). Returns (paths, panel summaries)."""
    _check(f_hunting, xis)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = AbsorberParams.from_bogie(BogieParams())
    if m_de is not None:
        base = base.with_(m_de=m_de)
    panels = [base.with_(k_ce=k) for k in kces]  # validated on construction
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["k_ce_N_per_m", "xi_y", "frequency_ratio", "amplitude_ratio"])
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 4.8), squeeze=False)
    summary = []
    for ax, a in zip(axes[0], panels):
        for xi in xis:
            g = amplitude_ratio(a, f_hunting, RATIOS, xi, definition)
            for r, v in zip(RATIOS, g):
                if not np.isnan(v):
                    w.writerow([f"{a.k_ce:g}", f"{xi:g}", f"{r:.6g}", f"{v:.8g}"])
            ax.plot(RATIOS, g, label=f"ξ_y = {xi:g}", lw=1.2)
        s = panel_summary(a, f_hunting, xis, definition)
        summary.append(s)
        if s["optimal_frequency_ratio"] is not None:
            ax.axvline(s["optimal_frequency_ratio"], color="gray", ls=":", lw=0.8, label="eq. (9) optimum")
        ax.axvline(1.0, color="k", lw=0.5)
        ax.set_xlabel(f"f_y / f_hunting (f_y: {definition} definition)")
        ax.set_ylabel("|y_f / y_w| at the hunting frequency")
        ax.set_title(f"k_ce = {a.k_ce / 1e6:g} kN/mm, m_de = {a.m_de:g} kg, f_hunting = {f_hunting:g} Hz",
                     fontsize=9)
        ax.set_ylim(0.0, 2.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    paths = [atomic_write_text(out / "absorber.csv", buf.getvalue()),
             write_json(out / "absorber_summary.json", {"panels": summary}),
             savefig(fig, out / "absorber.png")]
    return paths, summary
