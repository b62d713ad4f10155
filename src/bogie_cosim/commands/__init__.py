"""Subcommands of ``bogie-cosim``; each module has ``register(subparsers)``."""

from . import build, export_ssp, fmu_docs, rootlocus, run, stability

COMMANDS = [build, run, stability, rootlocus, export_ssp, fmu_docs]
