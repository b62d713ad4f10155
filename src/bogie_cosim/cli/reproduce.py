"""``bogie-cosim reproduce``: regenerate the paper's figures and claims into one report."""

from __future__ import annotations

import argparse

from .commands import add_command
from .options import add_fmu_dir, add_out, add_quiet, add_scenarios, add_workers


def register(sub: argparse._SubParsersAction) -> None:
    from ..reproduce.stages import STAGES  # the table only: the stage modules load where a stage runs

    p = add_command(sub, "reproduce")
    add_out(p, "report, claims and figures")
    p.add_argument("--quick", action="store_true",
                   help="coarse grids, one track seed, short runs, no locomotive stages (a few minutes)")
    p.add_argument("--stages", nargs="+", default=None, metavar="STAGE",
                   help=f"run only these stages ({', '.join(STAGES)}; 'loco' = the locomotive stages, 'all')")
    add_workers(p, "stages")
    add_scenarios(p)
    add_fmu_dir(p, extra="; built there if missing or stale")
    add_quiet(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..reproduce import reproduce

    record = reproduce(args.out, quick=args.quick, stages=args.stages, workers=args.workers,
                       scenarios=args.scenarios, fmu_dir=args.fmu_dir, progress=not args.quiet)
    c = record["claims"]
    print(f"{args.out / 'report.html'}: {c['holds']} claims hold, {c['does not hold']} do not, {c['reported']} "
          f"reported; {record['wall_s']:.0f} s")
    if record["failed_stages"]:
        print(f"failed stages: {', '.join(record['failed_stages'])} (see their log.txt)")
        return 1
    return 0
