"""``bogie-cosim build``: build the FMUs (pythonfmu into OUT/, native C into OUT/native/)."""

from __future__ import annotations

import argparse
from pathlib import Path

from bogie_fmu_base.build import FMUS, build_fmu

KINDS = ("both", "pythonfmu", "native")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("build", help="build the FMUs: pythonfmu into OUT/, native C into OUT/native/")
    p.add_argument("--out", type=Path, default=Path("fmus"), help="output directory (default: fmus/)")
    p.add_argument("--kind", choices=KINDS, default="both",
                   help="pythonfmu FMUs, native C FMUs (docs/native.md) or both (default)")
    p.add_argument("models", nargs="*", default=[], metavar="MODEL",
                   help=f"FMUs to build (default: all of {', '.join(FMUS)})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    models = args.models or list(FMUS)
    if args.kind in ("both", "pythonfmu"):
        for model in models:
            print(build_fmu(model, args.out))
    if args.kind in ("both", "native"):
        from bogie_native.pack import build_native_fmu

        for model in models:
            print(build_native_fmu(model, args.out / "native"))
    return 0
