"""Subcommands of ``bogie-cosim``; each module has ``register(subparsers)``."""

from . import build, convergence, linear_study, loco, rootlocus, run, stability

COMMANDS = [build, run, stability, rootlocus, linear_study, convergence, loco]
