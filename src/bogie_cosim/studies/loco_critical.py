"""Nonlinear critical speed of a locomotive scenario against the swing-rod length h (paper Fig. 27).

Method (docs/model.md §10, the second one): bisection on constant-speed runs on
ideal track after a large initial disturbance y0 of the leading wheelset. A run
counts as hunting when the largest wheelset lateral amplitude over the last
``window`` seconds is still at least 10 % of y0 and has fallen by less than 5 %
against the ``window`` seconds before (an envelope decay rate above
ln(0.95)/window ≈ -0.026 1/s for 2 s): a growing oscillation or a limit cycle.
The linear critical speed of the same parameter object (monolithic
eigenvalues) is reported beside it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bogie_core.linear import OperatingPoint, critical_speed, operating_point
from orchestrator.execution import Simulation, SimulationFailed
from orchestrator.observers import Observer

from ..run.runner import run_scenario
from ..scenario.core_model import locomotive_of
from ..scenario.load import load_scenario
from .loco_sweep import LOCO_H_VALUES, Point, rigid_drive_changes

METHOD = "bisection on constant-speed runs after an initial disturbance (ideal track)"
#: Hunting: the last window keeps this share of the amplitude of the window before ...
SUSTAINED = 0.95
#: ... and at least this share of the initial disturbance.
FLOOR = 0.1


class WindowPeaks(Observer):
    """Largest |x| over the recorded signals accepted by ``select`` in the time windows [a, b) (s)."""

    def __init__(self, select: Callable[[str], bool], windows: list[tuple[float, float]]) -> None:
        self.select, self.windows = select, windows
        self.peaks = [0.0] * len(windows)

    def start(self, layout) -> None:
        names, indices = layout.recorded_names, layout.recorded_indices
        self._idx = np.array([i for n, i in zip(names, indices) if self.select(n)], dtype=np.intp)

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        for k, (a, b) in enumerate(self.windows):
            if a <= t < b:
                self.peaks[k] = max(self.peaks[k], float(np.abs(signals[self._idx]).max()))


def _wheelset_lateral(name: str) -> bool:
    return name.startswith("wheelset_") and name.endswith(".y")


@dataclass(frozen=True)
class Trial:
    """One constant-speed run: speed (km/h), early and late amplitude (m), verdict."""

    speed_kmh: float
    early_m: float
    late_m: float
    hunting: bool


def trial(path: str | Path, speed_kmh: float, point: Point, overrides: Sequence[str] = (),
          fmu_dir: str | Path = "fmus", y0: float = 5e-3, stop: float = 10.0, window: float = 2.0) -> Trial:
    """Run at ``speed_kmh`` after y0 (m) on the leading wheelset; is the oscillation sustained?

    ``early_m``/``late_m`` of the result are the amplitudes over the two last windows.
    """
    changes = {**point, "speed.kmh": float(speed_kmh), "simulation.stop": float(stop),
               "instances.wheelset_1.parameters.y0": float(y0)}
    scenario = load_scenario(path, list(overrides), fmu_dir=fmu_dir, changes=changes)
    extra = rigid_drive_changes(scenario)
    if extra:
        scenario = load_scenario(path, list(overrides), fmu_dir=fmu_dir, changes={**changes, **extra})
    if not stop >= 2 * window + 0.5:
        raise ValueError(f"stop = {stop:g} s: expected at least 2 windows of {window:g} s after 0.5 s")
    obs = WindowPeaks(_wheelset_lateral, [(stop - 2 * window, stop - window), (stop - window, stop + 1.0)])
    try:
        run_scenario(scenario, None, progress=False, extra=[obs])
    except SimulationFailed:
        return Trial(float(speed_kmh), obs.peaks[0], float("inf"), True)
    early, late = obs.peaks
    return Trial(float(speed_kmh), early, late, late >= SUSTAINED * early and late >= FLOOR * y0)


def nonlinear_critical_speed(path: str | Path, point: Point, lo_kmh: float, hi_kmh: float, tol_kmh: float = 5.0,
                             overrides: Sequence[str] = (), fmu_dir: str | Path = "fmus",
                             **trial_kw: Any) -> tuple[float | None, str, list[Trial]]:
    """(critical speed km/h or None, how it was bracketed, the trials) by bisection in [lo, hi].

    'below' / 'above': already hunting at lo / still stable at hi (speed None).
    """
    trials: list[Trial] = []

    def hunts(v: float) -> bool:
        trials.append(trial(path, v, point, overrides, fmu_dir, **trial_kw))
        return trials[-1].hunting

    if hunts(lo_kmh):
        return None, f"hunting already at {lo_kmh:g} km/h", trials
    if not hunts(hi_kmh):
        return None, f"stable up to {hi_kmh:g} km/h", trials
    while hi_kmh - lo_kmh > tol_kmh:
        mid = 0.5 * (lo_kmh + hi_kmh)
        if hunts(mid):
            hi_kmh = mid
        else:
            lo_kmh = mid
    return 0.5 * (lo_kmh + hi_kmh), "bracketed", trials


def linear_critical_speed_kmh(path: str | Path, point: Point, overrides: Sequence[str] = (),
                              fmu_dir: str | Path = "fmus", v_max_kmh: float = 600.0) -> float | None:
    """Linear critical speed (km/h) of the monolithic model with the scenario's parameters."""
    return critical_speed(_linear_model(path, point, overrides, fmu_dir), v_max_kmh / 3.6).speed_kmh


def _linear_model(path: str | Path, point: Point, overrides: Sequence[str], fmu_dir: str | Path):
    """The monolithic model of the scenario ``path`` with ``point``'s changes (a rigid drive lumped)."""
    scenario = load_scenario(path, list(overrides), fmu_dir=fmu_dir, changes=point)
    extra = rigid_drive_changes(scenario)
    if extra:
        scenario = load_scenario(path, list(overrides), fmu_dir=fmu_dir, changes={**point, **extra})
    with Simulation(scenario.system) as sim:
        return locomotive_of(sim)


def linear_operating_point(path: str | Path, point: Point, speed_kmh: float, overrides: Sequence[str] = (),
                           fmu_dir: str | Path = "fmus", v_max_kmh: float = 600.0) -> OperatingPoint:
    """The monolithic model's operating point at ``speed_kmh``: linear critical speed and least damping."""
    return operating_point(_linear_model(path, point, overrides, fmu_dir), speed_kmh / 3.6, v_max_kmh / 3.6)


def critical_speed_vs_h(path: str | Path, hs: Sequence[float] = LOCO_H_VALUES, lo_kmh: float = 100.0,
                        hi_kmh: float = 400.0, tol_kmh: float = 5.0, overrides: Sequence[str] = (),
                        fmu_dir: str | Path = "fmus", progress: Callable[[str], None] | None = None,
                        **trial_kw: Any) -> list[dict[str, Any]]:
    """Rows {h, nonlinear_critical_speed_kmh, bracket, linear_critical_speed_kmh, trials, method}."""
    rows = []
    for h in hs:
        point = {"parameters.h": float(h)}
        v, bracket, trials = nonlinear_critical_speed(path, point, lo_kmh, hi_kmh, tol_kmh, overrides, fmu_dir,
                                                      **trial_kw)
        rows.append({"h": float(h), "nonlinear_critical_speed_kmh": v, "bracket": bracket,
                     "linear_critical_speed_kmh": linear_critical_speed_kmh(path, point, overrides, fmu_dir),
                     "trials": len(trials), "method": METHOD})
        if progress:
            progress(f"h = {h:g} m: {bracket}, v_crit = {v} km/h")
    return rows
