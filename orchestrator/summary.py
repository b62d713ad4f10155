"""The facts of a run that hold for any system: steps, timing, algorithm, and per output the
final value, minimum and maximum over every macro step (typed: integers stay integers)."""

from __future__ import annotations

from typing import Any

from .execution import RunResult
from .observers import RangeObserver


def run_facts(result: RunResult, ranges: RangeObserver | None = None) -> dict[str, Any]:
    """summary.json's generic part: ``status``, ``macro_steps``, ``wall_time_s``, ..., ``outputs``
    (name -> {"final", "min", "max"}; min/max None for strings) if ``ranges`` observed the run."""
    facts: dict[str, Any] = {
        "status": result.status,
        "macro_steps": result.steps_done,
        "steps_planned": result.steps,
        "retried_steps": result.retried_steps,
        "step_s": result.step,
        "end_time_s": result.end_time,
        "algorithm": result.algorithm,
        "wall_time_s": result.wall_time_s,
        "setup_time_s": result.setup_time_s,
        "real_time_factor": (_simulated(result) / result.wall_time_s) if result.wall_time_s else None,
    }
    if result.step_control is not None:
        facts["step_control"] = result.step_control
    if result.coupling is not None:
        facts["coupling"] = result.coupling
    if ranges is not None and hasattr(ranges, "final"):
        facts["outputs"] = {name: {"final": ranges.final[name], "min": ranges.min[name], "max": ranges.max[name]}
                            for name in ranges.final}
    if result.master_notes:
        facts["master_notes"] = list(result.master_notes)
    if result.error:
        facts["error"] = result.error
    return facts


def _simulated(result: RunResult) -> float:
    """Simulated time (s) of the steps done (under step control the steps differ in length)."""
    if result.simulated_time_s is not None:
        return result.simulated_time_s
    return result.steps_done * result.step
