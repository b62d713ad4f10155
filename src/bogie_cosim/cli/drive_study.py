"""``bogie-cosim drive-study``: the physical-drive studies (critical speed, h and c_y sweeps, step size)."""

from __future__ import annotations

import argparse
from pathlib import Path

from bogie_core.parameters import DRIVE_PRESETS

from ..studies.drive_studies import STUDIES, DriveStudy, run_drive_study
from ._track import add_track_arguments, track_spec
from .commands import add_command


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "drive-study")
    p.add_argument("study", choices=STUDIES, help="vcrit: linear critical speed against h; h / cy: co-simulated "
                                                  "max track shift force and displacements against h / c_y; "
                                                  "step: co-simulation error against the macro step")
    p.add_argument("--drive", choices=sorted(DRIVE_PRESETS), nargs="+", default=sorted(DRIVE_PRESETS))
    p.add_argument("--vs", choices=("h", "c_y"), default="h", help="vcrit: sweep h (default) or c_y")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--speed-kmh", type=float, default=None,
                   help="running speed, km/h (default 200 for h/cy, 160 for step)")
    p.add_argument("--stop", type=float, default=10.0, help="simulated time per point, s (h/cy; default 10)")
    add_track_arguments(p, "--track")
    p.add_argument("--values", type=float, nargs="+", default=None,
                   help="h (m) or c_y (N s/m) values (default: the study's grid)")
    p.add_argument("--kj", type=float, default=None, help="step study: joint stiffness k_j, N/m (default 1e8)")
    p.add_argument("--scenarios", type=Path, default=Path("scenarios"), help="scenario directory")
    p.add_argument("--fmu-dir", type=Path, default=Path("fmus"), help="directory of the FMUs (default fmus/)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    study = DriveStudy(args.study, args.out, args.drive, args.vs, args.speed_kmh, args.stop,
                       track_spec(args) if args.study in ("h", "cy") else None, args.values, args.kj, args.scenarios,
                       args.fmu_dir, args.quiet)
    for p in run_drive_study(study):
        print(p)
    return 0
