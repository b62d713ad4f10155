"""Subcommands of ``bogie-cosim``; each module has ``register(subparsers)``."""

from . import (
    absorber,
    build,
    convergence,
    drive_frequency,
    drive_study,
    export_ssp,
    fmu_check,
    fmu_docs,
    linear_study,
    loco,
    reproduce,
    rootlocus,
    run,
    stability,
    study,
    sweep,
    track,
)

COMMANDS = [build, run, stability, rootlocus, linear_study, convergence, track, study, drive_frequency, absorber,
            drive_study, loco, sweep, reproduce, export_ssp, fmu_docs,
            fmu_check]
