"""``bogie-cosim export-ssp``: write a scenario as an SSP 1.0 archive (SSD + FMUs)."""

from __future__ import annotations

import argparse
from pathlib import Path

from orchestrator.ssp import export_ssp

from ..scenario.load import load_scenario
from .commands import add_command


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "export-ssp")
    p.add_argument("scenario", type=Path, help="scenario file (TOML)")
    p.add_argument("-o", "--out", type=Path, required=True, help="archive to write (.ssp)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by its dotted path (repeatable)")
    p.add_argument("--fmu-dir", type=Path, default=Path("fmus"), help="directory of the FMUs (default fmus/)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.out.suffix != ".ssp":
        raise ValueError(f"--out {args.out}: expected a file name ending in .ssp")
    scenario = load_scenario(args.scenario, args.overrides, fmu_dir=args.fmu_dir)
    path = export_ssp(scenario.system, args.out)
    print(path)
    return 0
