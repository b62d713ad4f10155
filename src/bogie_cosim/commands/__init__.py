"""Subcommands of ``bogie-cosim``; each module has ``register(subparsers)``."""

from . import absorber, build, drive_frequency, drive_study, rootlocus, run, stability

COMMANDS = [build, run, stability, rootlocus, drive_frequency, absorber, drive_study]
