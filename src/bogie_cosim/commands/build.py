"""``bogie-cosim build``: build the FMUs."""

from __future__ import annotations

import argparse
from pathlib import Path

from bogie_fmu_base.build import FMUS, build_fmu


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("build", help="build the FMUs with pythonfmu")
    p.add_argument("--out", type=Path, default=Path("fmus"), help="output directory (default: fmus/)")
    p.add_argument("models", nargs="*", default=[], metavar="MODEL",
                   help=f"FMUs to build (default: all of {', '.join(FMUS)})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    for model in args.models or list(FMUS):
        print(build_fmu(model, args.out))
    return 0
