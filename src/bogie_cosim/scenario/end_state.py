"""The full state of a scenario's bodies: read from a run's outputs, set as the next run's initial state.

Every unit with a body has the initial-state parameters ``y0`` (m), ``psi0`` (rad), ``vy0`` (m/s) and
``vpsi0`` (rad/s) (fmus/README.md), the start values of its outputs ``y``, ``psi``, ``der(y)`` and
``der(psi)``: a wheelset's, the car body's and a drive's at their centre, a frame's at the bogie centre.
So the outputs of every body at the end of one run, set as those parameters, start another run on the
state the first ended on (a continuation over speeds, :mod:`bogie_cosim.studies.bifurcation`).
A rigid drive (physical, h = 0) has no body of its own and no state.
"""

from __future__ import annotations

from collections.abc import Mapping

from bogie_core.parameters import PhysicalDrive

from .load import Scenario

#: initial-state parameter -> the output it is the start value of
STATE_OUTPUTS = {"y0": "y", "psi0": "psi", "vy0": "der(y)", "vpsi0": "der(psi)"}


def bodies(scenario: Scenario) -> list[str]:
    """The instances with a body of their own: wheelsets, frames, the car body, the elastic drives."""
    vehicle = scenario.vehicle
    rigid = {d for d in vehicle.drives if isinstance(vehicle.drive(d), PhysicalDrive) and vehicle.drive(d).rigid}
    return [name for name in vehicle.units if name not in rigid]


def state_variables(scenario: Scenario) -> dict[str, str]:
    """{change path of an initial-state parameter: the output variable of the same quantity} of every body,
    e.g. ``instances.frame.parameters.vy0`` -> ``frame.der(y)``."""
    return {f"instances.{name}.parameters.{param}": f"{name}.{output}"
            for name in bodies(scenario) for param, output in STATE_OUTPUTS.items()}


def end_state(variables: Mapping[str, str], final: Mapping[str, float]) -> dict[str, float]:
    """The changes that start a run on the state ``final`` (output variable -> its value at a run's end)."""
    return {path: float(final[variable]) for path, variable in variables.items()}
