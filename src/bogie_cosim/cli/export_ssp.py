"""``bogie-cosim export-ssp``: write a scenario as an SSP 1.0 archive (SSD + FMUs, the files its units
name carried inside the FMUs: :mod:`bogie_cosim.scenario.carried`)."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from orchestrator.ssp import export_ssp

from ..scenario.carried import carry_files
from ..scenario.load import load_scenario
from .commands import add_command
from .options import add_fmu_dir
from .shipped import SHIPPED, scenario_path


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "export-ssp")
    p.add_argument("scenario", type=scenario_path, help=f"scenario file (TOML) or a shipped one by name ({SHIPPED})")
    p.add_argument("-o", "--out", type=Path, required=True, metavar="DIR",
                   help="folder for the archive <scenario name>.ssp")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by its dotted path (repeatable)")
    add_fmu_dir(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario, args.overrides, fmu_dir=args.fmu_dir)
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".carried-", dir=args.out) as work:  # the FMU copies, inside --out
        path = export_ssp(carry_files(scenario.system, Path(work)), args.out / f"{args.scenario.stem}.ssp")
    print(path)
    return 0
