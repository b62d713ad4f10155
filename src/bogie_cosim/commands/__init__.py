"""Subcommands of ``bogie-cosim``; each module has ``register(subparsers)``."""

from . import build, convergence, export_ssp, fmu_docs, linear_study, rootlocus, run, stability, study, track

COMMANDS = [build, run, stability, rootlocus, linear_study, convergence, track, study, export_ssp, fmu_docs]
