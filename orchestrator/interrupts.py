"""Interrupts (Ctrl-C, SIGTERM) only between macro steps, never inside an FMU.

A pythonfmu FMU runs its Python code in the host's interpreter, so a
KeyboardInterrupt can be raised inside the FMU's fmi2DoStep, which pythonfmu
turns into fmi2Fatal (and the instance is lost). While a run is going, the
latch replaces the SIGINT and SIGTERM handlers with one that only notes the
signal; the run loop raises :class:`LatchedInterrupt` after the step in
progress, with every instance and the recorded results consistent.
"""

from __future__ import annotations

import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class LatchedInterrupt(KeyboardInterrupt):
    """A signal received during a run, raised between two macro steps."""


class InterruptLatch:
    """Context manager noting SIGINT/SIGTERM; ``pending`` is the signal number or 0.

    Outside the main thread signal handlers cannot be set, and none is needed:
    KeyboardInterrupt is only ever raised in the main thread.
    """

    def __init__(self) -> None:
        self.pending = 0
        self._old: dict[int, object] = {}

    def _note(self, signum: int, frame: object) -> None:
        self.pending = signum

    def check(self) -> None:
        """Raise :class:`LatchedInterrupt` if a signal arrived."""
        if self.pending:
            raise LatchedInterrupt(signal.Signals(self.pending).name)

    def __enter__(self) -> InterruptLatch:
        if threading.current_thread() is threading.main_thread():
            for sig in SIGNALS:
                self._old[sig] = signal.signal(sig, self._note)
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, handler in self._old.items():
            signal.signal(sig, handler)
