"""Observers: recorders that see the signals after every macro step.

``CsvRecorder`` streams rows to ``<path>.part`` in blocks and renames it to
``<path>`` only when the run completes, so an interrupted run never leaves a
truncated CSV that looks complete; a run that fails is kept as
``<path stem>.partial.csv``. ``MemoryRecorder`` keeps decimated rows in memory
(for the library and tests), ``PeakObserver`` tracks max |x| of chosen
signals at every macro step, undecimated.
"""

from __future__ import annotations

import contextlib
import csv
import os
import signal
from pathlib import Path

import numpy as np

BLOCK_ROWS = 2048
#: Rows formatted and written at a time.
WRITE_ROWS = 256
_DEFERRED = {signal.SIGINT, signal.SIGTERM}


@contextlib.contextmanager
def signals_deferred():
    """Hold SIGINT/SIGTERM back (this thread) for a short critical section; they arrive after it."""
    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:
        yield
        return
    old = mask(signal.SIG_BLOCK, _DEFERRED)
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, old)


class Observer:
    """Base observer: ``start`` once, ``observe`` after init and every step, ``finish`` at the end."""

    def start(self, names: list[str], indices: np.ndarray, decimation: int) -> None:
        """Called once before the run with the recorded names and their signal indices."""

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        """Called after step n (n = 0: after initialisation) at time t (s)."""

    def finish(self, ok: bool) -> None:
        """Called once at the end; ``ok`` is False if the run failed."""


class _Decimated(Observer):
    def start(self, names: list[str], indices: np.ndarray, decimation: int) -> None:
        self.names, self.indices, self.decimation = names, indices, decimation
        self._block = np.empty((BLOCK_ROWS, len(indices) + 1))
        self._rows = 0
        self._last_n = -1

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        if n % self.decimation:
            return
        self._append(n, t, signals)

    def _append(self, n: int, t: float, signals: np.ndarray) -> None:
        row = self._block[self._rows]
        row[0] = t
        np.take(signals, self.indices, out=row[1:])
        self._rows += 1
        self._last_n = n
        if self._rows == BLOCK_ROWS:
            self._flush()
            self._rows = 0

    def end_point(self, n: int, t: float, signals: np.ndarray) -> None:
        """Record the final point even if it is not on the output grid."""
        if self._last_n != n:
            self._append(n, t, signals)

    def _flush(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError


class CsvRecorder(_Decimated):
    """Stream recorded signals to a CSV file: ``time`` then quoted ``<instance>.<variable>``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        self.final_path: Path | None = None

    def start(self, names: list[str], indices: np.ndarray, decimation: int) -> None:
        super().start(names, indices, decimation)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fh = open(self.part, "w", newline="")  # noqa: SIM115 - closed in finish()
        self._row_format = ",".join(["%.17g"] * (len(indices) + 1)) + "\n"  # as np.savetxt(fmt="%.17g")
        self._written = 0  # rows of the current block already in the file
        csv.writer(self._fh, quoting=csv.QUOTE_ALL).writerow(["time", *names])

    def _flush(self) -> None:
        """Write the pending rows in chunks. Each chunk's write and its bookkeeping happen with
        SIGINT/SIGTERM held back, so an interrupt never writes a row twice nor loses one."""
        fmt, rows = self._row_format, self._block[:self._rows]
        while self._written < self._rows:
            chunk = rows[self._written:self._written + WRITE_ROWS].tolist()
            text = "".join([fmt % tuple(row) for row in chunk])
            with signals_deferred():
                self._fh.write(text)
                self._written += len(chunk)
        self._rows = self._written = 0

    def finish(self, ok: bool) -> None:
        self._flush()
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._fh.close()
        self.final_path = self.path if ok else self.path.with_name(self.path.stem + ".partial.csv")
        os.replace(self.part, self.final_path)


class MemoryRecorder(_Decimated):
    """Keep the recorded rows in memory: ``time`` (N,) and ``values`` (N, k)."""

    def start(self, names: list[str], indices: np.ndarray, decimation: int) -> None:
        super().start(names, indices, decimation)
        self._chunks: list[np.ndarray] = []

    def _flush(self) -> None:
        self._chunks.append(self._block[:self._rows].copy())

    def finish(self, ok: bool) -> None:
        self._flush()
        self._rows = 0
        data = np.vstack(self._chunks) if self._chunks else np.empty((0, len(self.names) + 1))
        self.time, self.values = data[:, 0], data[:, 1:]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[:, self.names.index(name)]


class PeakObserver(Observer):
    """Largest |value| of chosen signals over every macro step (undecimated)."""

    def __init__(self, names: list[str]) -> None:
        self.wanted = list(names)
        self.peak: dict[str, float] = {}

    def bind(self, index_of: dict[str, int]) -> None:
        """Resolve the wanted names to signal indices (called by the execution)."""
        self._names = [n for n in self.wanted if n in index_of]
        self._idx = np.array([index_of[n] for n in self._names], dtype=np.intp)
        self._max = np.zeros(len(self._idx))

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        np.maximum(self._max, np.abs(signals[self._idx]), out=self._max)

    def finish(self, ok: bool) -> None:
        self.peak = dict(zip(self._names, self._max.tolist()))
