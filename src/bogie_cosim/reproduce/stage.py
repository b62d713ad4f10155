"""What a stage of ``bogie-cosim reproduce`` is: its context, its output and its verdicts.

A stage regenerates one figure (or a group) of the paper by calling the study and
analysis functions (never the command line), writes its files into ``<DIR>/<stage>/`` and returns
:class:`StageOutput`: the figures to show, the data files and the paper's claims
with our verdicts (:class:`~bogie_cosim.studies.common.Claim`).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..scenario import load_scenario
from ..studies.common import Claim


@dataclass(frozen=True)
class StageContext:
    """Where a stage writes and how thorough it is (picklable: stages may run in worker processes).

    ``root`` is the report directory; paths are absolute.
    """

    root: Path
    name: str
    quick: bool
    scenarios: Path
    fmu_dir: Path

    @property
    def out(self) -> Path:
        """The stage's own directory, ``<root>/<name>``."""
        return self.root / self.name

    def rel(self, path: str | Path) -> str:
        """``path`` relative to the report directory (POSIX form, for links)."""
        return Path(path).resolve().relative_to(self.root.resolve()).as_posix()


def verdict(id: str, figure: str, paper: str, ours: str, criterion: str, holds: bool | None, explanation: str,
            numbers: dict[str, Any] | None = None, operating_point: str = "", contact: str = "conicity") -> Claim:
    """A stage's :class:`~bogie_cosim.studies.common.Claim` (the one claim type), with its id, the
    sentence why it holds or not and the contact model of its numbers."""
    return Claim(figure, paper, ours, criterion, holds, numbers or {}, id, explanation, operating_point, contact)


@dataclass
class Figure:
    """A PNG of the stage (``path`` relative to the report directory) with its caption."""

    path: str
    caption: str


@dataclass
class StageOutput:
    """What a stage made: figures, data files (relative paths), verdicts and notes on its settings."""

    figures: list[Figure] = field(default_factory=list)
    data: list[str] = field(default_factory=list)
    verdicts: list[Claim] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def coupling(path: str | Path, fmu_dir: str | Path) -> str:
    """The scenario's default coupling for a stage note, e.g. "gauss-seidel 2.5 ms"."""
    system = load_scenario(path, fmu_dir=fmu_dir).system
    return f"{system.algorithm} {system.step * 1e3:g} ms"


def read_csv(path: str | Path) -> list[dict[str, Any]]:
    """Rows of a CSV with numbers parsed (empty fields: None)."""
    with open(path, newline="") as fh:
        return [{k: _value(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def _value(text: str | None) -> Any:
    if text is None or text == "":
        return None
    try:
        return float(text)
    except ValueError:
        return text


def finite(x: Any) -> bool:
    """x is a finite number."""
    return isinstance(x, (int, float)) and math.isfinite(x)


def fmt(x: Any, unit: str = "", digits: int = 0) -> str:
    """A number with its unit, or 'stable' / 'n/a'."""
    if not finite(x):
        return "n/a"
    return f"{x:.{digits}f}{' ' + unit if unit else ''}"


def argbest(rows: Sequence[dict[str, Any]], key: str, largest: bool = False) -> dict[str, Any] | None:
    """The row with the smallest (``largest``: the largest) finite ``row[key]`` (None if there is none)."""
    ok = [r for r in rows if finite(r.get(key))]
    if not ok:
        return None
    return (max if largest else min)(ok, key=lambda r: r[key])
