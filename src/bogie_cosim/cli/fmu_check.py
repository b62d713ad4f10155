"""``bogie-cosim fmu-check X.fmu [--python PATH]``: can this Python run the FMU? (exit 0 or 2)."""

from __future__ import annotations

import argparse
from pathlib import Path

from bogie_fmu_base.check import check_fmu, report_lines

from .commands import add_command


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "fmu-check")
    p.add_argument("fmu", type=Path, help="the .fmu file")
    p.add_argument("--python", default=None,
                   help="the Python to check (default: $BOGIE_FMU_PYTHON, else python3 on PATH)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    result = check_fmu(args.fmu, args.python)
    for line in report_lines(args.fmu, result):
        print(line)
    return 0 if result.ok else 2
