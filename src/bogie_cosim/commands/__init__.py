"""Subcommands of ``bogie-cosim``; each module has ``register(subparsers)``."""

from . import build, convergence, linear_study, rootlocus, run, stability, sweep

COMMANDS = [build, run, stability, rootlocus, linear_study, convergence, sweep]
