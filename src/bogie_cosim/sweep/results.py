"""results.csv of a sweep: one row per point, streamed as points finish, safe against a kill.

Each row is encoded to one line and written with a single ``os.write`` on an
``O_APPEND`` descriptor, then fsync'ed; the header is written once, when the
file is created. A runner killed mid-write can therefore leave at most one
incomplete last line (no trailing newline, or a wrong field count), which
:meth:`ResultsFile.open` detects and cuts off on ``--resume``; every complete
row is valid. Rows never contain line breaks (messages are folded to one line).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any

from orchestrator.errors import ConfigError

from ..output.files import atomic_write_text

POINT_ID, STATUS, ERROR, WORKER = "point_id", "status", "error", "worker"
OK, FAILED = "ok", "failed"
#: columns read back as text
TEXT_COLUMNS = (POINT_ID, STATUS, ERROR, WORKER)
#: results.csv = LEADING, the swept paths, STATUS_COLUMNS, the metric columns, TRAILING
LEADING, STATUS_COLUMNS, TRAILING = (POINT_ID, "index"), (STATUS, ERROR), ("point_time_s", "setup_s", WORKER)
RESERVED_COLUMNS = LEADING + STATUS_COLUMNS + TRAILING


def encode(value: Any) -> str:
    """A cell: '' for None/NaN, repr-exact floats, true/false, JSON for tables and lists."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value, sort_keys=True)
    return " ".join(str(value).split("\n")).replace("\r", " ")


def decode(text: str) -> Any:
    """The inverse of :func:`encode` for numbers, booleans and JSON; other text stays a string."""
    if text == "":
        return None
    if text in ("true", "false"):
        return text == "true"
    try:
        return int(text) if text.lstrip("-").isdigit() else float(text)
    except ValueError:
        pass
    if text[0] in "[{":
        try:
            return json.loads(text)
        except ValueError:
            return text
    return text


def _line(cells: list[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(cells)
    line = buf.getvalue()
    if line.count("\n") != 1:  # csv quoting keeps embedded newlines; encode() removed them
        raise ValueError("a results row must be one line")
    return line


def _parse(text: str) -> list[list[str]]:
    return list(csv.reader(io.StringIO(text)))


class ResultsFile:
    """Append-only results.csv with a fixed header."""

    def __init__(self, path: str | Path, header: list[str]) -> None:
        self.path = Path(path)
        self.header = list(header)
        self._fd: int | None = None
        self.discarded = 0  # incomplete trailing lines cut off by open()

    def open(self, resume: bool, retry_failed: bool = False) -> dict[str, dict[str, str]]:
        """Create the file, or (``resume``) validate it and return its rows by point id.

        Without ``resume`` an existing file with rows is an error (finished work is never
        overwritten). ``retry_failed`` removes failed rows so those points run again.
        """
        rows: dict[str, dict[str, str]] = {}
        exists = self.path.is_file() and self.path.stat().st_size > 0
        if not resume:
            self.refuse_overwrite(self.path)
        if exists:
            rows = self._recover(retry_failed)
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(self.path, _line(self.header))
        self._fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        return rows

    @staticmethod
    def refuse_overwrite(path: Path) -> None:
        """Raise if ``path`` holds results (finished work is never overwritten)."""
        if path.is_file() and path.stat().st_size > 0:
            raise ConfigError(str(path), "exists; pass --resume to continue this sweep or choose another --out")

    def _recover(self, retry_failed: bool) -> dict[str, dict[str, str]]:
        data = self.path.read_bytes().decode("utf-8", "replace")
        complete = data[:data.rfind("\n") + 1]  # cut an unterminated last line
        lines = complete.splitlines(keepends=True)
        if not lines:  # killed while writing the header
            atomic_write_text(self.path, _line(self.header))
            self.discarded = 1
            return {}
        header = _parse(lines[0])[0] if _parse(lines[0]) else []
        if header != self.header:
            extra = sorted(set(header) - set(self.header))
            missing = sorted(set(self.header) - set(header))
            raise ConfigError(str(self.path), "its columns differ from this sweep's (not in the sweep: "
                                              f"{extra}, missing: {missing}); use another --out")
        rows: dict[str, dict[str, str]] = {}
        kept = [lines[0]]
        for k, line in enumerate(lines[1:], start=1):
            cells = _parse(line)
            if len(cells) != 1 or len(cells[0]) != len(self.header):
                if k == len(lines) - 1:  # a torn last row: drop it, its point runs again
                    self.discarded += 1
                    continue
                raise ConfigError(str(self.path), f"line {k + 1} is not a complete row; the file is damaged")
            row = dict(zip(self.header, cells[0]))
            if retry_failed and row[STATUS] != OK:
                continue
            rows[row[POINT_ID]] = row
            kept.append(line)
        self.discarded += len(data) > len(complete)
        if len(kept) != len(lines) or len(data) != len(complete):
            atomic_write_text(self.path, "".join(kept))
        return rows

    def append(self, row: dict[str, Any]) -> None:
        """Write one row (cells from :func:`encode`) and flush it to disk."""
        line = _line([encode(row.get(c)) for c in self.header]).encode()
        n = os.write(self._fd, line)
        if n != len(line):  # pragma: no cover - a short write on a regular file (disk full)
            raise OSError(f"{self.path}: short write ({n} of {len(line)} bytes)")
        os.fsync(self._fd)

    def close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> ResultsFile:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def read_results(path: str | Path) -> tuple[list[str], list[dict[str, Any]]]:
    """(header, rows with decoded values) of a results.csv; an incomplete last line is ignored."""
    data = Path(path).read_text()
    lines = _parse(data[:data.rfind("\n") + 1])
    if not lines:
        return [], []
    header = lines[0]
    rows = [{k: (c if k in TEXT_COLUMNS else decode(c)) for k, c in zip(header, cells)}
            for cells in lines[1:] if len(cells) == len(header)]
    return header, rows
