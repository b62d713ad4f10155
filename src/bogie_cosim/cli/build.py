"""``bogie-cosim build``: build the FMUs."""

from __future__ import annotations

import argparse
from pathlib import Path

from bogie_fmu_base.build import FMUS, build_fmu

from .commands import add_command


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "build")
    p.add_argument("--out", type=Path, default=Path("fmus"), help="output directory (default: fmus/)")
    p.add_argument("models", nargs="*", default=[], metavar="MODEL",
                   help=f"FMUs to build (default: all of {', '.join(FMUS)})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    for model in args.models or list(FMUS):
        print(build_fmu(model, args.out))
    return 0
