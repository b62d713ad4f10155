"""``bogie-cosim fy-sweep`` and ``bogie-cosim hunting-frequency``: linear studies (CSV + PNG)."""

from __future__ import annotations

import argparse

from ..analysis.linear_figures import (
    FY_SWEEP_VMAX_KMH,
    FY_SWEEP_XIS,
    HUNTING_CONICITIES,
    HUNTING_VMAX_KMH,
    write_fy_sweep,
    write_hunting_frequency,
)
from ._model import params_from_args
from .commands import add_command
from .options import add_out, json_results


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "fy-sweep")
    p.add_argument("--xi", dest="xis", type=float, nargs="+", default=list(FY_SWEEP_XIS),
                   help=f"damping ratios (default {' '.join(map(str, FY_SWEEP_XIS))})")
    p.add_argument("--fy", dest="fys", type=float, nargs="+", default=None, help="frequencies, Hz (default 0.5-15)")
    p.add_argument("--conicity", type=float, default=None, help="equivalent conicity lambda_e (default: Table 1)")
    p.add_argument("--config", default=None, metavar="FILE.toml",
                   help="bogie parameters from this file (default: Table 1)")
    p.add_argument("--vmax-kmh", type=float, default=FY_SWEEP_VMAX_KMH,
                   help=f"highest speed searched, km/h (default {FY_SWEEP_VMAX_KMH:g})")
    add_out(p, "CSV and PNG")
    json_results(p, "fy_sweep.csv")
    p.set_defaults(func=run_fy_sweep, fy=None, xi=None, fy_rear=None, xi_rear=None, case="flexible")
    q = add_command(sub, "hunting-frequency")
    q.add_argument("--conicities", type=float, nargs="+", default=list(HUNTING_CONICITIES),
                   help="equivalent conicities lambda_e, one curve each")
    q.add_argument("--vmax-kmh", type=float, default=HUNTING_VMAX_KMH,
                   help=f"highest speed, km/h (default {HUNTING_VMAX_KMH:g})")
    q.add_argument("--config", default=None, metavar="FILE.toml",
                   help="bogie parameters from this file (default: Table 1)")
    add_out(q, "CSV and PNG")
    json_results(q, "hunting_frequency.csv")
    q.set_defaults(func=run_hunting, conicity=None, fy=None, xi=None, fy_rear=None, xi_rear=None, case="none")


def run_fy_sweep(args: argparse.Namespace) -> int:
    p, _, _ = params_from_args(args)
    for path in write_fy_sweep(p, args.out, args.xis, args.fys, args.vmax_kmh):
        print(path)
    return 0


def run_hunting(args: argparse.Namespace) -> int:
    p, _, _ = params_from_args(args)
    for path in write_hunting_frequency(p, args.out, args.conicities, args.vmax_kmh):
        print(path)
    return 0
