"""``bogie-cosim build``: build the FMUs (pythonfmu into OUT/, native C into OUT/native/)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bogie_fmu_base.build import FMUS, build_fmu

from .commands import add_command

KINDS = ("both", "pythonfmu", "native")


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "build")
    p.add_argument("--out", type=Path, default=Path("fmus"), metavar="DIR",
                   help="folder for the built FMUs (default: fmus/)")
    p.add_argument("--kind", choices=KINDS, default="both",
                   help="both kinds (default): pythonfmu FMUs into OUT/ and native C FMUs into OUT/native "
                        "(docs/native.md); or only pythonfmu or only native")
    p.add_argument("models", nargs="*", default=[], metavar="MODEL",
                   help=f"FMUs to build (default: all of {', '.join(FMUS)})")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    models = args.models or list(FMUS)
    if args.kind in ("both", "pythonfmu"):
        for model in models:
            print(build_fmu(model, args.out))
    refused = 0
    if args.kind in ("both", "native"):
        from bogie_native.pack import build_native_fmu, refusal

        for model in models:
            reason = refusal(model) if model in FMUS else None
            if reason is None:
                print(build_native_fmu(model, args.out / "native"))
            else:
                refused += 1
                print(f"bogie-cosim: note: {reason}", file=sys.stderr)
    # an explicit --kind native that builds nothing it was asked for is an error
    return 2 if args.kind == "native" and refused == len(models) else 0
