"""The subcommands of ``bogie-cosim``: name -> (module of :mod:`bogie_cosim.cli`, one-line help).

The table is all that ``bogie-cosim --help`` needs. A command's module (numpy, scipy, fmpy,
matplotlib behind it) is imported only when that command runs: :func:`build_parser` registers
the chosen command's module in full (``register(subparsers)``) and every other command as a
stub with its help line.
"""

from __future__ import annotations

import argparse
import contextlib
import gc
import importlib
from collections.abc import Iterator, Sequence

COMMANDS: dict[str, tuple[str, str]] = {
    "build": ("build", "build the FMUs: pythonfmu (fmus/) and native C (fmus/native/)"),
    "run": ("run", "co-simulate a scenario (TOML) and write results, summary and plots"),
    "stability": ("stability", "linear critical speed (eigenvalues, docs/model.md §7)"),
    "rootlocus": ("rootlocus", "root locus over a speed range (CSV + PNG)"),
    "fy-sweep": ("linear_study", "linear critical speed against f_y for several xi_y (paper Fig. 2)"),
    "hunting-frequency": ("linear_study", "hunting frequency against speed and conicity (paper Fig. 12)"),
    "convergence": ("convergence", "decay-rate and time-history error against the macro step"),
    "track": ("track", "generate a track alignment sample (docs/model.md §9): CSV, plot and PSD plot"),
    "contact": ("contact", "wheel-rail contact geometry of a profile pair and its equivalent conicity (CSV + PNG)"),
    "bifurcation": ("bifurcation", "bifurcation diagram: limit-cycle amplitude against speed, nonlinear and "
                                   "linear critical speeds (CSV + PNG)"),
    "study": ("study", "run a study of the paper (Figs. 6, 7, 9, 13-15, nonlinear critical speed)"),
    "drive-frequency": ("drive_frequency", "suspension frequency f_y of a physical drive unit (eq. 12)"),
    "absorber": ("absorber", "frame/wheelset amplitude ratio of the vibration-absorber model "
                             "against f_y / f_hunting (CSV + PNG)"),
    "drive-study": ("drive_study", "physical drive units A/B on the Table 1 bogie: critical speed, h and c_y "
                                   "sweeps, co-simulation step size (CSV + PNG)"),
    "loco-verify": ("loco", "locomotive co-simulation against the monolithic eigenvalues"),
    "loco-h": ("loco", "track shift force and frame displacement against h (Figs. 21/22/24/25)"),
    "loco-cy": ("loco", "track shift force and displacements against c_y (Figs. 23/26)"),
    "loco-critical": ("loco", "nonlinear critical speed against h (Fig. 27)"),
    "loco-reduction": ("loco", "cut of max track shift force at the best h against h = 0"),
    "sweep": ("sweep", "run a parameter sweep (TOML) and stream one row per point to results.csv"),
    "reproduce": ("reproduce", "regenerate the paper's analysis: PNG + CSV per figure, report.html with "
                               "the claims table, claims.json, reproduce.json"),
    "export-ssp": ("export_ssp", "export a scenario as an SSP 1.0 archive (for libcosim and other tools)"),
    "bundle": ("bundle", "a scenario for other tools: FMUs of both kinds, SSP, parameter sheet, port docs"),
    "fmu-check": ("fmu_check", "tell whether a Python can run a bogie FMU, and the pip line that fixes it"),
    "docs": ("docs", "print a shipped document (docs/model.md, docs/sweeps.md, fmus/README.md, ...) or list them"),
    "fmu-docs": ("fmu_docs", "regenerate the port tables of fmus/README.md (and the cross-check files)"),
}


def add_command(sub: argparse._SubParsersAction, name: str) -> argparse.ArgumentParser:
    """The subparser of command ``name`` with its help line from :data:`COMMANDS`."""
    from .options import add_json

    p = sub.add_parser(name, help=COMMANDS[name][1])
    add_json(p)  # every command prints its result as JSON on request (cli/main.py wraps the text ones)
    return p


@contextlib.contextmanager
def collection_paused() -> Iterator[None]:
    """The cyclic garbage collector off while a command's modules are imported (numpy, fmpy, this
    package: about 40 000 objects that live as long as the process, which the collector would
    otherwise traverse about 90 times on the way, 15-20 ms of every start); on again afterwards,
    also after an import that failed, unless it was off before."""
    was = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was:
            gc.enable()


def register_commands(sub: argparse._SubParsersAction, argv: Sequence[str]) -> None:
    """Register every command: the one named in ``argv`` in full, the others as help-only stubs."""
    chosen = next((a for a in argv if not a.startswith("-")), None)  # the top level has flags only
    module = COMMANDS[chosen][0] if chosen in COMMANDS else None
    if module is not None:
        with collection_paused():
            imported = importlib.import_module(f"{__package__}.{module}")
        imported.register(sub)
    for name, (owner, _) in COMMANDS.items():
        if owner != module:
            add_command(sub, name)
