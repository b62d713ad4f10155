"""``bogie-cosim absorber``: the drive unit as a dynamic vibration absorber (docs/model.md §8, paper Fig. 11)."""

from __future__ import annotations

import argparse

from bogie_core.absorber import DEFINITIONS, K_C_TABLE2

from ..analysis.absorber import DEFAULT_XI, write_absorber
from .commands import add_command
from .options import add_out, json_results


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "absorber")
    p.add_argument("--xi", type=float, nargs="+", default=list(DEFAULT_XI), metavar="XI",
                   help=f"drive damping ratios xi_y (default {' '.join(map(str, DEFAULT_XI))})")
    p.add_argument("--f-hunting", type=float, default=2.0, metavar="HZ",
                   help="hunting frequency, Hz (default 2: the paper's value at 200 km/h)")
    p.add_argument("--kce", type=float, nargs="+", default=[K_C_TABLE2, 0.0], metavar="N_PER_M",
                   help="equivalent hollow-shaft stiffness k_ce, N/m; one panel each "
                        "(default: 0.34e6 = k_c of Table 2, docs/model.md §8, and 0)")
    p.add_argument("--mde", type=float, default=None, metavar="KG",
                   help="equivalent drive mass m_de, kg (default m_d = 1765, Table 1)")
    p.add_argument("--fy-definition", choices=DEFINITIONS, default="modal",
                   help="f_y of the x axis: 'modal' k_y = (2 pi f_y)^2 m_de (eq. 4, default) or 'natural': "
                        "the drive's natural frequency with frame and wheelset fixed, (2 pi f_y)^2 m_de = "
                        "k_y + k_ce (as eq. 12 defines it)")
    add_out(p, "CSV and PNG")
    json_results(p, "absorber_summary.json", "absorber.csv")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    paths, summary = write_absorber(args.out, args.xi, args.f_hunting, args.kce, args.mde, args.fy_definition)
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
