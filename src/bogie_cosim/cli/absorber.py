"""``bogie-cosim absorber``: the drive unit as a dynamic vibration absorber (MODEL.md §8, paper Fig. 11)."""

from __future__ import annotations

import argparse
import csv
import io
import math
from pathlib import Path

import numpy as np

from bogie_core.absorber import (
    DEFINITIONS,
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
from .commands import add_command

#: f_y / f_hunting grid of the plot.
RATIOS = np.round(np.linspace(0.2, 2.0, 1801), 6)
DEFAULT_XI = (0.0, 0.05, 0.1, 0.2, 0.3)


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "absorber")
    p.add_argument("--xi", type=float, nargs="+", default=list(DEFAULT_XI), metavar="XI",
                   help=f"drive damping ratios xi_y (default {' '.join(map(str, DEFAULT_XI))})")
    p.add_argument("--f-hunting", type=float, default=2.0, metavar="HZ",
                   help="hunting frequency, Hz (default 2: the paper's value at 200 km/h)")
    p.add_argument("--kce", type=float, nargs="+", default=[K_C_TABLE2, 0.0], metavar="N_PER_M",
                   help="equivalent hollow-shaft stiffness k_ce, N/m; one panel each "
                        "(default: 0.34e6 = k_c of Table 2, MODEL.md §8, and 0)")
    p.add_argument("--mde", type=float, default=None, metavar="KG",
                   help="equivalent drive mass m_de, kg (default m_d = 1765, Table 1)")
    p.add_argument("--fy-definition", choices=DEFINITIONS, default="modal",
                   help="f_y of the x axis: 'modal' k_y = (2 pi f_y)^2 m_de (eq. 4, default) or 'natural': "
                        "the drive's natural frequency with frame and wheelset fixed, (2 pi f_y)^2 m_de = "
                        "k_y + k_ce (as eq. 12 defines it)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    if not (math.isfinite(args.f_hunting) and args.f_hunting > 0):
        raise ValueError(f"--f-hunting = {args.f_hunting:g}: expected a frequency > 0 Hz")
    for xi in args.xi:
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


def run(args: argparse.Namespace) -> int:
    _check(args)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = AbsorberParams.from_bogie(BogieParams())
    if args.mde is not None:
        base = base.with_(m_de=args.mde)
    panels = [base.with_(k_ce=k) for k in args.kce]  # validated on construction
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["k_ce_N_per_m", "xi_y", "frequency_ratio", "amplitude_ratio"])
    fig, axes = plt.subplots(1, len(panels), figsize=(6.5 * len(panels), 4.8), squeeze=False)
    summary = []
    for ax, a in zip(axes[0], panels):
        for xi in args.xi:
            g = amplitude_ratio(a, args.f_hunting, RATIOS, xi, args.fy_definition)
            for r, v in zip(RATIOS, g):
                if not np.isnan(v):
                    w.writerow([f"{a.k_ce:g}", f"{xi:g}", f"{r:.6g}", f"{v:.8g}"])
            ax.plot(RATIOS, g, label=f"ξ_y = {xi:g}", lw=1.2)
        s = panel_summary(a, args.f_hunting, args.xi, args.fy_definition)
        summary.append(s)
        if s["optimal_frequency_ratio"] is not None:
            ax.axvline(s["optimal_frequency_ratio"], color="gray", ls=":", lw=0.8, label="eq. (9) optimum")
        ax.axvline(1.0, color="k", lw=0.5)
        ax.set_xlabel(f"f_y / f_hunting (f_y: {args.fy_definition} definition)")
        ax.set_ylabel("|y_f / y_w| at the hunting frequency")
        ax.set_title(f"k_ce = {a.k_ce / 1e6:g} kN/mm, m_de = {a.m_de:g} kg, f_hunting = {args.f_hunting:g} Hz",
                     fontsize=9)
        ax.set_ylim(0.0, 2.0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    out = args.out
    paths = [atomic_write_text(out / "absorber.csv", buf.getvalue()),
             write_json(out / "absorber_summary.json", {"panels": summary}),
             savefig(fig, out / "absorber.png")]
    for s in summary:
        opt = s["optimal_frequency_ratio"]
        head = (f"k_ce = {s['k_ce_N_per_m']:g} N/m: eq. (9) k_y = {s['optimal_k_y_N_per_m']:.4g} N/m "
                f"(eq. 10: {s['optimal_k_y_approx_N_per_m']:.4g}), ")
        head += f"undamped optimum f_y/f_h = {opt:.3f}" if opt is not None else \
            "no positive k_y tunes the absorber (m_de w0^2 < k_ce)"
        print(head)
        for m in s["minima"]:
            where = "" if m["interior_minimum"] else " (edge of the range: no notch)"
            print(f"  xi_y = {m['xi_y']:g}: minimum {m['min_amplitude_ratio']:.4f} at "
                  f"f_y/f_h = {m['min_frequency_ratio']:.3f}{where}")
    for p in paths:
        print(p)
    return 0
