"""The one option vocabulary of every command (docs/cli.md, "Options"), and the deprecated spellings.

* ``--out DIR`` is always a folder the command owns (:mod:`bogie_cosim.output.folder`);
* ``--track-file CSV`` an alignment file, ``--scenarios DIR`` a folder of scenarios;
* ``--no-plots`` skips the PNGs, ``--quiet`` the progress output;
* ``--workers N`` defaults everywhere to :func:`default_workers` (the CPUs this process may use);
* ``--json`` prints the result as one JSON object instead of text.

An old spelling still works for one release, with a warning on stderr (:data:`DEPRECATED`).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from .shipped import scenario_path

#: Old spelling -> the option that replaces it (accepted for one release, with a warning).
DEPRECATED: dict[str, str] = {
    "--no-plot": "--no-plots",  # sweep
    "--track": "--track-file",  # drive-study
    "--scenarios": "--scenario-files",  # loco-reduction: a list of files (elsewhere --scenarios is a folder)
}
#: Commands where an old spelling is deprecated (elsewhere it may be the current name).
DEPRECATED_IN: dict[str, tuple[str, ...]] = {"--scenarios": ("loco-reduction",)}

def default_workers() -> int:
    """The default of every ``--workers``: the CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0)) or 1
    except AttributeError:  # pragma: no cover - not on every platform
        return os.cpu_count() or 1


def add_out(p: argparse.ArgumentParser, what: str = "results", required: bool = True) -> None:
    """``--out DIR``: the folder the command owns (its earlier outputs are replaced)."""
    p.add_argument("--out", type=Path, required=required, default=None, metavar="DIR",
                   help=f"output folder for the {what}: new, empty or written by bogie-cosim before "
                        "(its earlier outputs of this command are replaced)")


def add_workers(p: argparse.ArgumentParser, what: str = "points") -> None:
    """``--workers N`` with the one default."""
    p.add_argument("--workers", type=int, default=default_workers(), metavar="N",
                   help=f"local worker processes for the {what} (default: the CPUs available, "
                        f"here {default_workers()}; 1: in this process)")


def add_resume(p: argparse.ArgumentParser) -> None:
    """``--resume``: keep the points an earlier, interrupted run into the same ``--out`` finished."""
    p.add_argument("--resume", action="store_true",
                   help="keep the points that an earlier, interrupted run into the same --out finished "
                        "(checked row by row) and run only the rest")


def add_study_engine(p: argparse.ArgumentParser) -> None:
    """``--workers`` and ``--resume`` of a study that runs its points on the sweep engine."""
    add_workers(p, "study's runs")
    add_resume(p)


def add_no_plots(p: argparse.ArgumentParser, what: str = "the PNG plots") -> None:
    p.add_argument("--no-plots", action="store_true", help=f"skip {what}")


def add_quiet(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quiet", action="store_true",
                   help="no progress bar (on a terminal) or heartbeat lines (off a terminal)")


def add_json(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print the result as one JSON object instead of text")


def json_results(p: argparse.ArgumentParser, *files: str) -> None:
    """With --json, the command's result values are these files of its --out folder (a CSV table or a
    JSON file): the JSON object gives them under ``results`` (file -> rows, numbers as numbers)."""
    p.set_defaults(json_results=files)


def add_fmu_dir(p: argparse.ArgumentParser, default: Path | None = Path("fmus"), extra: str = "") -> None:
    p.add_argument("--fmu-dir", type=Path, default=default, metavar="DIR",
                   help=f"folder of the FMUs (default {default or 'fmus'}/{extra})")


def add_scenarios(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenarios", type=scenario_path, default="scenarios", metavar="DIR",
                   help="folder of the scenario files (default scenarios/, else the shipped ones)")


def warn_deprecated(command: str | None, argv: Sequence[str], out: Path | None = None,
                    file_suffix: str | None = None) -> None:
    """One warning line on stderr per deprecated spelling used in ``argv`` (and for ``--out`` naming
    a file with ``file_suffix`` where --out is now a folder)."""
    if out is not None and file_suffix and Path(out).suffix == file_suffix:
        print(f"bogie-cosim: warning: --out {out}: a file name is deprecated; --out is a folder "
              f"(the command writes its files into it)", file=sys.stderr)
    for arg in argv:
        old = arg.split("=", 1)[0]
        if old in DEPRECATED and command in DEPRECATED_IN.get(old, (command,)):
            print(f"bogie-cosim: warning: {old} is deprecated and will be removed; use {DEPRECATED[old]}",
                  file=sys.stderr)
