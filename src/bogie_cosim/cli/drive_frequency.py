"""``bogie-cosim drive-frequency``: suspension frequency of a physical drive unit (eq. 12, paper Figs. 18/19)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from bogie_core.parameters import DRIVE_PRESETS

from ..analysis.drive_frequency import drive_from_args, frequency_record, write_sweep
from .commands import add_command


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "drive-frequency")
    p.add_argument("--drive", choices=sorted(DRIVE_PRESETS), required=True, help="Table 2 drive unit")
    p.add_argument("--h", type=float, default=None, metavar="M", help="swing-rod length h, m (default: Table 2)")
    p.add_argument("--kc", type=float, default=None, metavar="N_PER_M",
                   help="hollow-shaft coupling stiffness k_c, N/m (default: Table 2, 0.34e6)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="also write f_y against h (0-0.5 m) for k_c = 0 and k_c as CSV and PNG")
    p.set_defaults(func=run, native_json=True)


def run(args: argparse.Namespace) -> int:
    d = drive_from_args(args.drive, args.h, args.kc)
    record = frequency_record(args.drive, d)
    if args.json:
        print(json.dumps(record, indent=2, allow_nan=False))
    elif d.rigid:
        print(f"drive {args.drive}: h = 0, non-elastic connection: no swing mode (f_y infinite)")
    else:
        print(f"drive {args.drive}: h = {d.h:g} m, k_c = {d.k_c:g} N/m: f_y = {record['f_y_hz']:.4f} Hz "
              f"(eq. 12), {record['f_y_approx_hz']:.4f} Hz (approximation), xi_y = {record['xi_y']:.3f}")
    if args.out is not None:
        for path in write_sweep(args.drive, d, args.out):
            print(path, file=sys.stderr if args.json else sys.stdout)  # keep stdout pure JSON
    return 0
