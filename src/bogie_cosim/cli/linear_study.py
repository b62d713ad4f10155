"""``bogie-cosim fy-sweep`` and ``bogie-cosim hunting-frequency``: linear studies of a scenario's bogie (CSV + PNG)."""

from __future__ import annotations

import argparse

from orchestrator.errors import ConfigError

from ..analysis.linear_figures import (
    FY_SWEEP_VMAX_KMH,
    FY_SWEEP_XIS,
    HUNTING_CONICITIES,
    HUNTING_VMAX_KMH,
    write_fy_sweep,
    write_hunting_frequency,
)
from ._model import add_scenario_arguments, scenario_bogie
from .commands import add_command
from .options import add_out, json_results


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "fy-sweep")
    add_scenario_arguments(p, several=False)
    p.add_argument("--xi", dest="xis", type=float, nargs="+", default=list(FY_SWEEP_XIS), metavar="XI",
                   help=f"damping ratios swept (default {' '.join(map(str, FY_SWEEP_XIS))})")
    p.add_argument("--fy", dest="fys", type=float, nargs="+", default=None, metavar="HZ",
                   help="frequencies swept, Hz (default 0.5-15)")
    p.add_argument("--vmax-kmh", type=float, default=FY_SWEEP_VMAX_KMH,
                   help=f"highest speed searched, km/h (default {FY_SWEEP_VMAX_KMH:g})")
    add_out(p, "CSV and PNG")
    json_results(p, "fy_sweep.csv")
    p.set_defaults(func=run_fy_sweep)
    q = add_command(sub, "hunting-frequency")
    add_scenario_arguments(q, several=False)
    q.add_argument("--conicities", type=float, nargs="+", default=list(HUNTING_CONICITIES), metavar="LAMBDA_E",
                   help="equivalent conicities lambda_e, one curve each (in place of the scenario's)")
    q.add_argument("--vmax-kmh", type=float, default=HUNTING_VMAX_KMH,
                   help=f"highest speed, km/h (default {HUNTING_VMAX_KMH:g})")
    add_out(q, "CSV and PNG")
    json_results(q, "hunting_frequency.csv")
    q.set_defaults(func=run_hunting)


def run_fy_sweep(args: argparse.Namespace) -> int:
    """The scenario's bogie with both drives swept over f_y and xi_y (their masses and inertias kept); a profile
    contact linearised at --amplitude-mm."""
    bogie = scenario_bogie(args)
    parts = bogie.parts
    if parts.drives is None or parts.frame is not None:
        raise ConfigError(str(args.scenarios[0]), "fy-sweep needs a bogie with a flexibly suspended drive on "
                                                  "each axle (e.g. paper_bogie)")
    for path in write_fy_sweep(parts.params, args.out, args.xis, args.fys, args.vmax_kmh, parts.drives,
                               bogie.linearise, bogie.contact):
        print(path)
    return 0


def run_hunting(args: argparse.Namespace) -> int:
    """The hunting frequency of the scenario's bogie, which has no drives (paper Fig. 12), at conicities of the
    conicity model (a scenario on the profile contact model is refused: its λ_e follows from its profiles)."""
    bogie = scenario_bogie(args)
    parts = bogie.parts
    if bogie.linearise is not None:
        raise ConfigError(str(args.scenarios[0]), "hunting-frequency maps the conicity model at --conicities; "
                                                  "this scenario's wheelsets run contact_model = \"profile\" "
                                                  "(use rootlocus: its linearisation, at --amplitude-mm)")
    if parts.drives is not None:
        raise ConfigError(str(args.scenarios[0]), "hunting-frequency maps a bogie without drives "
                                                  "(e.g. config1_no_drive)")
    for path in write_hunting_frequency(parts.params, args.out, args.conicities, args.vmax_kmh):
        print(path)
    return 0
