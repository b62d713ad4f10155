"""Observers: recorders that see the signals after every macro step.

``CsvRecorder`` streams rows to ``<path>.part`` in blocks and renames it to
``<path>`` only when the run completes, so an interrupted run never leaves a
truncated CSV that looks complete; a run that fails is kept as
``<path stem>.partial.csv``. ``MemoryRecorder`` keeps decimated rows in memory
(for the library and tests), ``PeakObserver`` tracks max |x| of chosen
signals at every macro step, undecimated, ``RangeObserver`` the min and max of
every recorded output.

The observer protocol (:class:`orchestrator.interfaces.Observer`, importable from here too):
``start(layout)`` once before the run with the
:class:`~orchestrator.wiring.SignalLayout` (names, indices, types, recorded
signals, decimation); ``observe(n, t, signals)`` after initialisation (n = 0)
and after every macro step; ``finish(ok, end)`` once at the end, where ``end``
is the last consistent point ``(n, t, signals)`` (None if there is none). An observer with
``takes_blocks`` true also takes ``observe_block(n_first, times, rows)``: the signals after steps
n_first, n_first + 1, ... at once (the compiled loop's blocks, :mod:`orchestrator.kernel.blocks`), with
the same result as step by step.
"""

from __future__ import annotations

import contextlib
import csv
import os
import signal
from pathlib import Path

import numpy as np

from .interfaces import EndPoint, Observer
from .kernel.csvtext import row_text
from .outfiles import check_writable, make_folder, open_text
from .vartypes import decode

BLOCK_ROWS = 2048
#: Rows formatted and written at a time.
WRITE_ROWS = 256
_DEFERRED = {signal.SIGINT, signal.SIGTERM}
#: FMI 2.0 and 3.0 types written as integers in the CSV.
INTEGER_TYPES = frozenset({"Integer", "Boolean", "Enumeration", "Int8", "UInt8", "Int16", "UInt16", "Int32",
                           "UInt32", "Int64", "UInt64"})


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


class _Decimated(Observer):
    takes_blocks = True

    def start(self, layout) -> None:
        self.layout = layout
        self.names, self.indices, self.decimation = layout.recorded_names, layout.recorded_indices, layout.decimation
        self.types = [layout.types[k] for k in self.indices]
        self._block = np.empty((BLOCK_ROWS, len(self.indices) + 1))
        self._rows = 0
        self._last_n = -1

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        if n % self.decimation:
            return
        self._append(n, t, signals)

    def observe_block(self, n_first: int, times: np.ndarray, rows: np.ndarray) -> None:
        """The rows on the output grid, copied into the block and written at the same rows as by :meth:`observe`."""
        first = -n_first % self.decimation
        picked = slice(first, len(rows), self.decimation)
        times, rows = times[picked], rows[picked]
        done = 0
        while done < len(rows):
            k = min(len(rows) - done, BLOCK_ROWS - self._rows)
            block = self._block[self._rows:self._rows + k]
            block[:, 0] = times[done:done + k]
            np.take(rows[done:done + k], self.indices, axis=1, out=block[:, 1:])
            self._rows += k
            done += k
            self._last_n = n_first + first + (done - 1) * self.decimation
            if self._rows == BLOCK_ROWS:
                self._flush()
                self._rows = 0

    def _append(self, n: int, t: float, signals: np.ndarray) -> None:
        row = self._block[self._rows]
        row[0] = t
        np.take(signals, self.indices, out=row[1:])
        self._rows += 1
        self._last_n = n
        if self._rows == BLOCK_ROWS:
            self._flush()
            self._rows = 0

    def _end_point(self, end: EndPoint | None) -> None:
        """Record the final point even if it is not on the output grid."""
        if end is not None and self._last_n != end[0]:
            self._append(*end)

    def _flush(self) -> None:  # pragma: no cover - abstract
        raise NotImplementedError


class CsvRecorder(_Decimated):
    """Stream recorded signals to a CSV file: ``time`` then quoted ``<instance>.<variable>``."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        self.final_path: Path | None = None

    def start(self, layout) -> None:
        super().start(layout)
        make_folder(self.path.parent)
        for name in (self.path, self.path.with_name(self.path.stem + ".partial.csv")):
            check_writable(name)  # the rename at the end must not replace a planted link or FIFO either
        self._fh = open_text(self.part, "w", newline="")  # closed in finish(); never through a link
        # reals as the shortest text that reads back to the same float ("%r": 41.4, not
        # 41.399999999999999), integers and Booleans as 3, 0, 1, strings quoted
        self._strings = [j + 1 for j, t in enumerate(self.types) if t == "String"]
        fields = ["%r"] + ["%d" if t in INTEGER_TYPES else "%s" if t == "String" else "%r" for t in self.types]
        self._row_format = ",".join(fields) + "\n"
        # the same text from C, a block at a time, where the compiled library is there (not for strings)
        self._c_text = None if self._strings else row_text([False, *(t in INTEGER_TYPES for t in self.types)])
        self._written = 0  # rows of the current block already in the file
        self._write_error: OSError | None = None  # the first failed write (disk full, file-size limit)
        csv.writer(self._fh, quoting=csv.QUOTE_ALL).writerow(["time", *self.names])

    def _text_rows(self, chunk: list[list]) -> list[list]:
        codes = self.layout.codes
        for row in chunk:
            for j in self._strings:
                row[j] = '"' + codes.text(row[j]).replace('"', '""') + '"'
        return chunk

    def _flush(self) -> None:
        """Write the pending rows in chunks. Each chunk's write and its bookkeeping happen with
        SIGINT/SIGTERM held back, so an interrupt never writes a row twice nor loses one."""
        fmt, rows = self._row_format, self._block[:self._rows]
        while self._written < self._rows:
            block = rows[self._written:self._written + WRITE_ROWS]
            data = self._c_text.encoded(block) if self._c_text is not None else None
            text = None
            if data is None:
                chunk = block.tolist()
                if self._strings:
                    chunk = self._text_rows(chunk)
                text = "".join([fmt % tuple(row) for row in chunk])
            with signals_deferred():
                try:
                    if data is not None:  # ASCII bytes, behind what the text layer holds
                        self._fh.flush()
                        self._fh.buffer.write(data)
                    else:
                        self._fh.write(text)
                except OSError as e:
                    self._write_error = e
                    raise
                self._written += len(block)
        self._rows = self._written = 0

    def finish(self, ok: bool, end: EndPoint | None = None) -> None:
        """Write the last rows and rename the file: ``results.csv`` if ``ok``, else
        ``results.partial.csv``. After a failed write (raised from :meth:`observe`, or raised here
        once the file is renamed) the partial file ends with the last complete row."""
        error = self._write_error
        new_error = None
        if error is None:
            try:
                self._end_point(end)
                self._flush()
                self._fh.flush()
                os.fsync(self._fh.fileno())
                self._fh.close()
            except OSError as e:
                error = new_error = e
        if error is not None:
            ok = False
            self._cut_after_last_row()
        self.final_path = self.path if ok else self.path.with_name(self.path.stem + ".partial.csv")
        os.replace(self.part, self.final_path)
        if new_error is not None:
            raise new_error

    def _cut_after_last_row(self) -> None:
        """After a failed write (disk full, file-size limit): drop what is still buffered and cut the
        file after its last complete line, so the partial results end with a whole row."""
        with contextlib.suppress(OSError):
            self._fh.close()  # flushing fails again; the buffer is dropped and the file closed
        with open_text(self.part, "r+b") as fh:
            size = fh.seek(0, os.SEEK_END)
            keep, pos = 0, size
            while pos > 0:
                n = min(65536, pos)
                fh.seek(pos - n)
                block = fh.read(n)
                k = block.rfind(b"\n")
                if k >= 0:
                    keep = pos - n + k + 1
                    break
                pos -= n
            fh.truncate(keep)


class MemoryRecorder(_Decimated):
    """Keep the recorded rows in memory: ``time`` (N,) and ``values`` (N, k) as float64 signals;
    ``recorder[name]`` is one column with the dtype of its FMI type (int64, bool, str objects)."""

    def start(self, layout) -> None:
        super().start(layout)
        self._chunks: list[np.ndarray] = []

    def _flush(self) -> None:
        self._chunks.append(self._block[:self._rows].copy())

    def finish(self, ok: bool, end: EndPoint | None = None) -> None:
        self._end_point(end)
        self._chunks.append(self._block[:self._rows])  # the block is not written again: no copy
        self._rows = 0
        data = np.vstack(self._chunks) if len(self._chunks) > 1 else self._chunks[0]
        self.time, self.values = data[:, 0], data[:, 1:]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.layout.column(name, self.values[:, self.names.index(name)])

    def columns(self) -> dict[str, np.ndarray]:
        """``time`` and every recorded signal, each with the dtype of its type."""
        return {"time": self.time, **{n: self[n] for n in self.names}}

    def to_pandas(self):
        """The recording as a pandas DataFrame indexed by time (needs pandas)."""
        import pandas as pd

        columns = self.columns()
        return pd.DataFrame({n: c for n, c in columns.items() if n != "time"}, index=pd.Index(self.time, name="time"))


#: Rows an undecimated reducing observer keeps before it reduces them (one copy per step,
#: the reductions over the block, row after row as before, so the results are the same).
REDUCE_ROWS = 256


class _BlockReducer(Observer):
    """An undecimated observer that copies one row per step into a block of ``REDUCE_ROWS`` rows and
    hands full blocks to :meth:`_reduce_rows` (rows in step order, so reductions equal step-by-step ones)."""

    def _start_block(self, width: int) -> None:
        self._block = np.empty((REDUCE_ROWS, width))
        self._rows = 0

    def _next_row(self) -> np.ndarray:
        """The block row for this step's values (the block is reduced once it is full)."""
        if self._rows == REDUCE_ROWS:
            self._flush()
        row = self._block[self._rows]
        self._rows += 1
        return row

    def _flush(self) -> None:
        if self._rows:
            self._reduce_rows(self._block[:self._rows])
            self._rows = 0

    def _reduce_rows(self, rows: np.ndarray) -> None:
        raise NotImplementedError

    takes_blocks = True

    def _kept(self, rows: np.ndarray) -> np.ndarray:
        """The values this observer keeps of each signal row (rows x width)."""
        raise NotImplementedError

    def observe_block(self, n_first: int, times: np.ndarray, rows: np.ndarray) -> None:
        """Each row's values into the block, reduced at the same rows as step by step."""
        values = self._kept(rows)
        done = 0
        while done < len(values):
            if self._rows == REDUCE_ROWS:
                self._flush()
            k = min(len(values) - done, REDUCE_ROWS - self._rows)
            self._block[self._rows:self._rows + k] = values[done:done + k]
            self._rows += k
            done += k


class PeakObserver(_BlockReducer):
    """Largest |value| of chosen signals over every macro step (undecimated)."""

    def __init__(self, names: list[str]) -> None:
        self.wanted = list(names)
        self.peak: dict[str, float] = {}

    def start(self, layout) -> None:
        index_of = layout.index
        self._names = [n for n in self.wanted if n in index_of]
        self._idx = np.array([index_of[n] for n in self._names], dtype=np.intp)
        self._max = np.zeros(len(self._idx))
        self._start_block(len(self._idx))

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        np.take(signals, self._idx, out=self._next_row())

    def _kept(self, rows: np.ndarray) -> np.ndarray:
        return np.take(rows, self._idx, axis=1)

    def _reduce_rows(self, rows: np.ndarray) -> None:
        np.maximum(self._max, np.maximum.reduce(np.abs(rows), axis=0), out=self._max)

    def finish(self, ok: bool, end: EndPoint | None = None) -> None:
        self._flush()
        self.peak = dict(zip(self._names, self._max.tolist()))


class RangeObserver(_BlockReducer):
    """Min, max and final value of every output over every macro step (undecimated), typed."""

    def start(self, layout) -> None:
        self.layout = layout
        n = layout.n_outputs
        self._lo = np.full(n, np.inf)
        self._hi = np.full(n, -np.inf)
        self._last = np.zeros(n)
        self._start_block(n)

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        out = signals[:len(self._lo)]
        self._next_row()[:] = out
        self._last = out

    def _kept(self, rows: np.ndarray) -> np.ndarray:
        self._last = rows[-1, :len(self._lo)].copy()
        return rows[:, :len(self._lo)]

    def _reduce_rows(self, rows: np.ndarray) -> None:
        np.minimum(self._lo, np.minimum.reduce(rows, axis=0), out=self._lo)
        np.maximum(self._hi, np.maximum.reduce(rows, axis=0), out=self._hi)

    def finish(self, ok: bool, end: EndPoint | None = None) -> None:
        self._flush()
        last = self._last if end is None else end[2][:len(self._lo)]
        self.final = self._values(last, strings=True)
        self.min = self._values(self._lo, strings=False)
        self.max = self._values(self._hi, strings=False)

    def _values(self, column: np.ndarray, strings: bool) -> dict[str, float | int | bool | str | None]:
        """Typed values by name; None where there is none (no step observed, or a string's min/max)."""
        layout = self.layout
        n = layout.n_outputs
        finite, values = np.isfinite(column[:n]).tolist(), column[:n].tolist()  # Python floats, as float(x)
        out: dict[str, float | int | bool | str | None] = {}
        for k, name in enumerate(layout.names[:n]):
            kind = layout.types[k]
            if not finite[k] or (not strings and kind == "String"):
                out[name] = None
            else:  # SignalLayout.value without the look-up per name (a Real is its float)
                out[name] = values[k] if kind == "Real" else decode(kind, values[k], layout.codes)
        return out
