"""Shared pieces of the drive-unit studies: run one scenario case, stop a diverging run early.

A case is a scenario file plus dotted-key changes (exactly what ``--set``
does), so every study point can be rerun by hand with ``bogie-cosim run``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.execution import SimulationFailed
from orchestrator.observers import MemoryRecorder, Observer

from ..run.runner import run_scenario
from ..scenario.load import load_scenario

#: Lateral frame displacement (m) beyond which a co-simulation counts as diverged and is stopped.
DIVERGED_M = 0.05


class Diverged(RuntimeError):
    """Raised by :class:`DivergenceGuard` to stop a run whose signals blew up."""


class DivergenceGuard(Observer):
    """Stops the run (raises :class:`Diverged`) once |signal| exceeds ``limit`` or is not finite."""

    def __init__(self, names: list[str], limit: float = DIVERGED_M) -> None:
        self.wanted, self.limit = names, limit

    def start(self, layout) -> None:
        names, indices = layout.recorded_names, layout.recorded_indices
        self._idx = np.array([indices[names.index(n)] for n in self.wanted if n in names], dtype=np.intp)

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        x = signals[self._idx]
        if not np.all(np.abs(x) <= self.limit):
            raise Diverged(f"|x| > {self.limit:g} at t = {t:.4g} s")


def run_case(scenario: str | Path, changes: dict[str, Any], fmu_dir: str | Path,
             memory: bool = False, guard: list[str] = ("frame.y",)) -> tuple[dict[str, Any], MemoryRecorder | None]:
    """Co-simulate ``scenario`` with ``changes``; returns (summary, recorder or None).

    A run that diverges (see :class:`DivergenceGuard`) or that an FMU refuses
    (e.g. a state beyond the physical bounds, fmi2Discard) returns a summary
    with status "diverged" or "failed" instead of raising.
    """
    sc = load_scenario(scenario, fmu_dir=fmu_dir, changes=changes)
    try:
        _, summary, mem = run_scenario(sc, None, progress=False, memory=memory,
                                       extra=[DivergenceGuard(list(guard))])
    except Diverged as e:
        return {"status": "diverged", "error": str(e), "step_s": sc.system.step,
                "algorithm": sc.system.algorithm}, None
    except SimulationFailed as e:
        return {"status": "failed", "error": str(e), "step_s": sc.system.step,
                "algorithm": sc.system.algorithm}, None
    return summary, mem


def scenario_for(drive: str, scenarios_dir: str | Path = "scenarios") -> Path:
    """The physical-drive scenario of Table 2 drive ``drive`` (scenarios/physical_drive_<drive>.toml)."""
    path = Path(scenarios_dir) / f"physical_drive_{drive}.toml"
    if not path.is_file():
        raise ValueError(f"{path}: no such scenario (run from the repository root or pass --scenarios)")
    return path
