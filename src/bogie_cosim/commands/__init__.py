"""Subcommands of ``bogie-cosim``; each module has ``register(subparsers)``."""

from . import build, rootlocus, run, stability, study, track

COMMANDS = [build, run, stability, rootlocus, track, study]
