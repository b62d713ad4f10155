"""Subcommands of ``bogie-cosim``; each module has ``register(subparsers)``."""

from . import build, rootlocus, run, stability

COMMANDS = [build, run, stability, rootlocus]
