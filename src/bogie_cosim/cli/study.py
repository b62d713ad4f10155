"""``bogie-cosim study``: the paper's time-domain studies (co-simulated), each writing CSV, PNG and claims."""

from __future__ import annotations

import argparse

from ..output.files import atomic_write_text
from ..studies import STUDIES, StudyOptions, claims_table
from .commands import add_command
from .options import add_fmu_dir, add_out, add_quiet, add_study_engine
from .shipped import scenario_path


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "study")
    p.add_argument("name", choices=[*STUDIES, "all"], help="which study ('all': every one)")
    add_out(p, "CSV and PNG")
    p.add_argument("--quick", action="store_true", help="fewer points, one track seed, shorter runs")
    p.add_argument("--scenarios", type=scenario_path, default="scenarios", metavar="DIR",
                   help="folder with systems/bogie.toml and systems/bogie_no_drive.toml (default scenarios/)")
    add_fmu_dir(p)
    add_quiet(p)
    add_study_engine(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    for system in ("systems/bogie.toml", "systems/bogie_no_drive.toml"):
        if not (args.scenarios / system).is_file():
            raise ValueError(f"--scenarios {args.scenarios}: {system} not found")
    args.out.mkdir(parents=True, exist_ok=True)
    opts = StudyOptions(args.out, args.scenarios, args.fmu_dir, args.quick, not args.quiet, args.workers, args.resume)
    names = list(STUDIES) if args.name == "all" else [args.name]
    claims = []
    for name in names:
        claims += STUDIES[name](opts)
        print(f"{name}: wrote {args.out}/{name.replace('-', '_')}*.csv, .png, _claims.json")
    table = claims_table(claims)
    suffix = "" if args.name == "all" else f"_{args.name.replace('-', '_')}"
    atomic_write_text(args.out / f"claims{suffix}.md", table)
    print(table)
    return 0
