"""Domain errors of the physics core.

They subclass built-in exceptions (as python-control does), so callers that only
know ``ValueError`` still catch them, while the CLI can turn them into one-line
messages that name the offending field.
"""

from __future__ import annotations


class ParameterError(ValueError):
    """A parameter value is outside its physical domain.

    ``field`` names the offending parameter (its docs/model.md symbol), ``value`` is
    the value that was given and ``expected`` describes the admissible form.
    """

    def __init__(self, field: str, value: object, expected: str) -> None:
        self.field = field
        self.value = value
        self.expected = expected
        super().__init__(f"{field} = {value!r}: expected {expected}")


class SpeedError(ParameterError):
    """The running speed is below the minimum for which the creep model holds."""


class StabilityRangeError(ValueError):
    """A requested analysis range is empty or inverted."""
