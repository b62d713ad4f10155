"""The master's notes: what it did differently from what the system asked, and why (a fallback from
the implicit coupling, step-size control or retries; outputs it cannot exchange). Each is a warning
(issued as usual) and, while a :class:`~orchestrator.execution.Simulation` collects them, a line of
its ``RunResult.master_notes`` and of summary.json's ``master_notes``."""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator
from contextvars import ContextVar

_CURRENT: ContextVar[list[str] | None] = ContextVar("master_notes", default=None)


def note(warning: Warning, stacklevel: int = 2) -> None:
    """Issue ``warning`` (from the caller's caller at ``stacklevel`` 2) and collect its message."""
    notes = _CURRENT.get()
    if notes is not None:
        notes.append(str(warning))
    warnings.warn(warning, stacklevel=stacklevel + 1)


@contextlib.contextmanager
def collecting(notes: list[str]) -> Iterator[list[str]]:
    """Append the messages of :func:`note` inside the block to ``notes``."""
    token = _CURRENT.set(notes)
    try:
        yield notes
    finally:
        _CURRENT.reset(token)
