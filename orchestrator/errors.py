"""Errors of the co-simulation master.

Configuration problems subclass ``ValueError`` (the CLI reports them in one line
and exits with status 2); FMI call failures carry the instance, the function,
the FMI status and the simulation time, as fmpy's ``FMICallException`` does.
"""

from __future__ import annotations

STATUS_NAMES = ("ok", "warning", "discard", "error", "fatal", "pending")


class ConfigError(ValueError):
    """A scenario, system or command-line value is invalid. ``key`` is its dotted path."""

    def __init__(self, key: str, message: str) -> None:
        self.key = key
        super().__init__(f"{key}: {message}" if key else message)


class FmuLoadError(ValueError):
    """An FMU is missing, corrupt, or does not have the expected ports."""


class FmiCallError(RuntimeError):
    """An FMI function returned a status worse than fmi2Warning."""

    def __init__(self, instance: str, function: str, status: int, time: float | None = None,
                 log: list[str] | None = None) -> None:
        self.instance = instance
        self.function = function
        self.status = status
        self.time = time
        self.log = list(log or [])
        label = STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else f"illegal status {status}"
        at = f" at t = {time:.6g} s" if time is not None else ""
        detail = f": {' '.join(self.log[-1].split())}" if self.log else ""  # one line
        super().__init__(f"{instance}: {function} returned fmi2{label.capitalize()}{at}{detail}")

    @property
    def status_name(self) -> str:
        """'discard', 'error', 'fatal', ..."""
        return STATUS_NAMES[self.status] if 0 <= self.status < len(STATUS_NAMES) else str(self.status)
