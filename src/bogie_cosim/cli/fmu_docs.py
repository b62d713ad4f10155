"""``bogie-cosim fmu-docs``: regenerate the FMU documentation that is derived from code.

* the port tables in ``fmus/README.md`` (between its PORTS markers), from the
  modelDescription.xml of the built FMUs;
* with ``--crosscheck``, the cross-check files ``<FMU>_in.csv``,
  ``<FMU>_ref.csv``, ``<FMU>_ref.opt`` in ``src/<pkg>/doc/`` (bundled into the
  FMUs by the next build), from the independent reference of
  :mod:`bogie_cosim.analysis.crosscheck`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from bogie_fmu_base.build import FMUS, package_dir
from bogie_fmu_base.portdoc import update_readme

from ..analysis.crosscheck import CASES, files
from ..output.files import atomic_write_text
from .commands import add_command
from .options import add_fmu_dir


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "fmu-docs")
    add_fmu_dir(p)
    p.add_argument("--readme", type=Path, default=None, help="README to update (default: FMU_DIR/README.md)")
    p.add_argument("--crosscheck", action="store_true",
                   help="also recompute <FMU>_in.csv, _ref.csv, _ref.opt in src/<pkg>/doc/")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    readme = args.readme or args.fmu_dir / "README.md"
    fmus = {model: args.fmu_dir / f"{model}.fmu" for model in FMUS}
    for path in fmus.values():
        if not path.is_file():
            raise ValueError(f"--fmu-dir {args.fmu_dir}: {path.name} not found; run bogie-cosim build first")
    try:
        text = readme.read_text()
    except OSError as e:
        raise ValueError(f"--readme {readme}: cannot read it ({e.strerror})") from None
    atomic_write_text(readme, update_readme(text, fmus))
    print(readme)
    if args.crosscheck:
        for case in CASES:
            doc = package_dir(case.package) / "doc"
            for name, content in files(case).items():
                print(atomic_write_text(doc / name, content))
    return 0
