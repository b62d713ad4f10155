"""``bogie-cosim reproduce``: regenerate the paper's figures and claims into one report."""

from __future__ import annotations

import argparse
from pathlib import Path

from .commands import add_command


def register(sub: argparse._SubParsersAction) -> None:
    from ..reproduce.stages import STAGES  # here: the stages import the commands package

    p = add_command(sub, "reproduce")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--quick", action="store_true",
                   help="coarse grids, one track seed, short runs, no locomotive stages (a few minutes)")
    p.add_argument("--stages", nargs="+", default=None, metavar="STAGE",
                   help=f"run only these stages ({', '.join(STAGES)}; 'loco' = the locomotive stages, 'all')")
    p.add_argument("--workers", type=int, default=2, help="local worker processes (default 2; 1: in this process)")
    p.add_argument("--scenarios", type=Path, default=Path("scenarios"), help="scenario directory (default scenarios/)")
    p.add_argument("--fmu-dir", type=Path, default=Path("fmus"),
                   help="directory of the FMUs (default fmus/; built there if missing or stale)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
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
