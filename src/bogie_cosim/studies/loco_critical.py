"""Nonlinear critical speed of a locomotive scenario against the swing-rod length h (paper Fig. 27).

Method (docs/model.md §10, the second one): bisection on constant-speed runs on
ideal track after a large initial disturbance y0 of the leading wheelset. A run
counts as hunting when the largest wheelset lateral amplitude over the last
``window`` seconds is still at least 10 % of y0 and has fallen by less than 5 %
against the ``window`` seconds before (an envelope decay rate above
ln(0.95)/window ≈ -0.026 1/s for 2 s): a growing oscillation or a limit cycle;
or when it is still at least y0 (an oscillation in flange contact whose amplitude
wanders by more than 5 % between the windows has not decayed).
The linear critical speed of the same parameter object (monolithic
eigenvalues) is reported beside it.
"""

from __future__ import annotations

import itertools
import math
import tempfile
from collections.abc import Callable, Generator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bogie_core.linear import OperatingPoint, critical_speed, operating_point
from bogie_core.multibody import Model
from orchestrator.execution import SimulationFailed
from orchestrator.observers import Observer

from ..output.figures import plot_setup
from ..output.files import savefig
from ..run.peaks import Peak, PeakTracker
from ..scenario.changes import ChangesLike, ScenarioChanges
from ..scenario.core_model import linear_model
from ..scenario.load import Scenario, load_scenario
from .common import write_csv
from .loco import LOCO_H_VALUES, Point, lumped_point
from .places import FRONT_WHEELSET, Signal, names, parameter, vehicle_of_file, wheelsets
from .study_points import StudyPoint, run_study

METHOD = "bisection on constant-speed runs after an initial disturbance (ideal track)"
#: Hunting: the last window keeps this share of the amplitude of the window before ...
SUSTAINED = 0.95
#: ... and at least this share of the initial disturbance.
FLOOR = 0.1
#: How a bracket starts whose top speed is still stable (its critical speed is above the search).
STABLE_UP_TO = "stable up to"


@dataclass(frozen=True)
class Trial:
    """One constant-speed run: speed (km/h), early and late amplitude (m), verdict."""

    speed_kmh: float
    early_m: float
    late_m: float
    hunting: bool


@dataclass(frozen=True)
class TrialReducer:
    """The amplitudes of a hunting trial over the last two windows of ``window`` s before ``stop`` s."""

    stop: float
    window: float
    memory: bool = False

    def observers(self, scenario: Scenario) -> list[Observer]:
        a, w = self.stop, self.window
        lateral = tuple(names([Signal(p, "y") for p in wheelsets(scenario.vehicle)], scenario.vehicle))
        return [PeakTracker([Peak("early", lateral, window=(a - 2 * w, a - w)),
                              Peak("late", lateral, window=(a - w, a + 1.0))])]

    def reduce(self, changes, scenario, result, summary, mem, observers) -> dict[str, Any]:
        return {"early_m": observers[0].peak["early"], "late_m": observers[0].peak["late"]}

    def failed(self, changes, scenario, error, observers) -> dict[str, Any] | None:
        if not isinstance(error, SimulationFailed) or not observers:
            return None
        return {"early_m": observers[0].peak["early"], "late_m": math.inf}


def _verdict(speed_kmh: float, row: dict[str, Any], y0: float) -> Trial:
    early, late = row.get("early_m"), row.get("late_m")
    if early is None or late is None:
        raise RuntimeError(f"hunting trial at {speed_kmh:g} km/h: {row.get('error', 'no result')}")
    if math.isinf(late):
        return Trial(float(speed_kmh), early, late, True)
    return Trial(float(speed_kmh), early, late, late >= y0 or (late >= SUSTAINED * early and late >= FLOOR * y0))


def _bisection(lo_kmh: float, hi_kmh: float, tol_kmh: float) -> Generator[float, bool, tuple[float | None, str]]:
    """Yields the speeds to try, is sent whether each hunts; returns (critical speed or None, bracket)."""
    if (yield lo_kmh):
        return None, f"hunting already at {lo_kmh:g} km/h"
    if not (yield hi_kmh):
        return None, f"{STABLE_UP_TO} {hi_kmh:g} km/h"
    while hi_kmh - lo_kmh > tol_kmh:
        mid = 0.5 * (lo_kmh + hi_kmh)
        if (yield mid):
            hi_kmh = mid
        else:
            lo_kmh = mid
    return 0.5 * (lo_kmh + hi_kmh), "bracketed"


def nonlinear_critical_speeds(path: str | Path, points: Sequence[Point], lo_kmh: float, hi_kmh: float,
                              tol_kmh: float = 5.0, overrides: ChangesLike = None, fmu_dir: str | Path = "fmus",
                              y0: float = 5e-3, stop: float = 10.0, window: float = 2.0, out: str | Path = ".",
                              workers: int = 1, progress: bool = False,
                              name: str = "loco_critical") -> list[tuple[float | None, str, list[Trial]]]:
    """(critical speed km/h or None, how it was bracketed, the trials) of each point, by bisection in [lo, hi].

    A trial runs at constant speed after y0 (m) on the leading wheelset and asks whether the
    oscillation is sustained (``early_m``/``late_m``: the amplitudes over the two last windows).
    'below' / 'above': already hunting at lo / still stable at hi (speed None). The bisections
    advance together: each round runs the next trial of every point as one study on the sweep
    engine (``<out>/sweeps/<name>_<round>/``).
    """
    if not stop >= 2 * window + 0.5:
        raise ValueError(f"stop = {stop:g} s: expected at least 2 windows of {window:g} s after 0.5 s")
    fixed = ScenarioChanges.of(overrides)
    lumped = [lumped_point(path, p, fixed, fmu_dir).changes.as_dict() for p in points]
    leading = parameter(FRONT_WHEELSET, vehicle_of_file(path), "y0")
    searches = [_bisection(lo_kmh, hi_kmh, tol_kmh) for _ in points]
    trials: list[list[Trial]] = [[] for _ in points]
    results: list[tuple[float | None, str] | None] = [None] * len(points)
    speeds = {k: next(g) for k, g in enumerate(searches)}
    reducer = TrialReducer(float(stop), float(window))
    for n in itertools.count():
        if not speeds:
            break
        todo = list(speeds.items())
        study = [StudyPoint.of(path, {**points[k], "speed.kmh": float(v), "simulation.stop": float(stop),
                                      leading: float(y0), **lumped[k]})
                 for k, v in todo]
        rows = run_study(f"{name}_{n}", study, reducer, out, fmu_dir, fixed, workers=workers, progress=progress)
        speeds = {}
        for (k, v), row in zip(todo, rows):
            trials[k].append(_verdict(v, row, y0))
            try:
                speeds[k] = searches[k].send(trials[k][-1].hunting)
            except StopIteration as done:
                results[k] = done.value
    return [(*r, t) for r, t in zip(results, trials)]


def trial(path: str | Path, speed_kmh: float, point: Point, overrides: ChangesLike = None,
          fmu_dir: str | Path = "fmus", y0: float = 5e-3, stop: float = 10.0, window: float = 2.0) -> Trial:
    """One hunting trial at ``speed_kmh`` after y0 (m) on the leading wheelset (on the sweep engine,
    in a temporary directory): is the oscillation sustained?"""
    if not stop >= 2 * window + 0.5:
        raise ValueError(f"stop = {stop:g} s: expected at least 2 windows of {window:g} s after 0.5 s")
    fixed = ScenarioChanges.of(overrides)
    changes = {**point, "speed.kmh": float(speed_kmh), "simulation.stop": float(stop),
               parameter(FRONT_WHEELSET, vehicle_of_file(path), "y0"): float(y0)}
    with tempfile.TemporaryDirectory() as out:
        row = run_study("trial", [lumped_point(path, changes, fixed, fmu_dir)],
                        TrialReducer(float(stop), float(window)), out, fmu_dir, fixed, progress=False)[0]
    return _verdict(speed_kmh, row, y0)


def linear_critical_speed_kmh(path: str | Path, point: Point, overrides: ChangesLike = None,
                              fmu_dir: str | Path = "fmus", v_max_kmh: float = 600.0) -> float | None:
    """Linear critical speed (km/h) of the monolithic model with the scenario's parameters."""
    return critical_speed(linear_model_of(path, point, overrides, fmu_dir)[0], v_max_kmh / 3.6).speed_kmh


def linear_model_of(path: str | Path, point: Point, overrides: ChangesLike = None,
                    fmu_dir: str | Path = "fmus") -> tuple[Model, str]:
    """The monolithic model of the scenario ``path`` with ``point``'s changes (a rigid drive lumped), from its
    start values (no FMU is loaded), and the note of its contact linearisation: a profile contact is
    linearised at the equivalent conicity of 3 mm (:func:`~bogie_cosim.scenario.core_model.linear_model`)."""
    fixed = ScenarioChanges.of(overrides)
    scenario = load_scenario(path, fmu_dir=fmu_dir, changes=fixed | lumped_point(path, point, fixed, fmu_dir).changes)
    return linear_model(scenario)


def linear_operating_point(path: str | Path, point: Point, speed_kmh: float, overrides: ChangesLike = None,
                           fmu_dir: str | Path = "fmus", v_max_kmh: float = 600.0) -> OperatingPoint:
    """The monolithic model's operating point at ``speed_kmh``: linear critical speed and least damping."""
    return operating_point(linear_model_of(path, point, overrides, fmu_dir)[0], speed_kmh / 3.6, v_max_kmh / 3.6)


def critical_speed_vs_h(path: str | Path, hs: Sequence[float] = LOCO_H_VALUES, lo_kmh: float = 100.0,
                        hi_kmh: float = 400.0, tol_kmh: float = 5.0, overrides: ChangesLike = None,
                        fmu_dir: str | Path = "fmus", progress: Callable[[str], None] | None = None,
                        out: str | Path = ".", workers: int = 1, **trial_kw: Any) -> list[dict[str, Any]]:
    """Rows {h, nonlinear_critical_speed_kmh, bracket, linear_critical_speed_kmh, trials, method}."""
    points = [{"parameters.h": float(h)} for h in hs]
    found = nonlinear_critical_speeds(path, points, lo_kmh, hi_kmh, tol_kmh, overrides, fmu_dir, out=out,
                                      workers=workers, **trial_kw)
    rows = []
    for h, point, (v, bracket, trials) in zip(hs, points, found):
        rows.append({"h": float(h), "nonlinear_critical_speed_kmh": v, "bracket": bracket,
                     "linear_critical_speed_kmh": linear_critical_speed_kmh(path, point, overrides, fmu_dir),
                     "trials": len(trials), "method": METHOD})
        if progress:
            progress(f"h = {h:g} m: {bracket}, v_crit = {v} km/h")
    return rows


def loco_critical(scenario: Path, out: Path, hs: Sequence[float] = LOCO_H_VALUES, vmin_kmh: float = 100.0,
                  vmax_kmh: float = 400.0, tol_kmh: float = 5.0, y0: float = 5e-3, stop: float | None = None,
                  changes: ChangesLike = None, fmu_dir: Path = Path("fmus"), workers: int = 1,
                  progress: Callable[[str], None] | None = print) -> list[dict[str, Any]]:
    """loco_critical.csv and loco_critical.png in ``out`` (ideal track); the rows."""
    plt = plot_setup()
    if not 3.6 <= vmin_kmh < vmax_kmh or not tol_kmh > 0:
        raise ValueError("expected 3.6 <= --vmin-kmh < --vmax-kmh and --tol-kmh > 0")
    if any(h < 0 for h in hs):
        raise ValueError("--h must be >= 0")
    trial_kw: dict[str, Any] = {"y0": y0, **({"stop": stop} if stop is not None else {})}
    rows = critical_speed_vs_h(scenario, hs, vmin_kmh, vmax_kmh, tol_kmh, ScenarioChanges.of(changes), fmu_dir,
                               progress=progress, out=out, workers=workers, **trial_kw)
    write_csv(out / "loco_critical.csv", rows)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    h = [r["h"] for r in rows]
    ax.plot(h, [r["nonlinear_critical_speed_kmh"] or math.nan for r in rows], "o-", label="nonlinear (co-simulation)")
    note = linear_model_of(scenario, {"parameters.h": float(hs[0])}, changes, fmu_dir)[1] if hs else ""
    ax.plot(h, [r["linear_critical_speed_kmh"] or math.nan for r in rows], "s--",
            label="linear (eigenvalues" + (f"; {note})" if note else ")"))
    ax.set_xlabel("swing-rod length h, m")
    ax.set_ylabel("critical speed, km/h")
    ax.set_title(f"{scenario.stem}: critical speed against h\n({METHOD})", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    savefig(fig, out / "loco_critical.png")
    return rows


def optimal_rods(rows: Sequence[dict[str, Any]], hi_kmh: float, tol_kmh: float) -> tuple[list[float], float | None]:
    """(the swing-rod lengths h of the highest nonlinear critical speed, that speed in km/h) of
    :func:`critical_speed_vs_h`'s rows: every h within ``tol_kmh`` (the bisection's resolution) of the
    highest, since the bisection cannot order them. A row stable up to the search's top counts as ``hi_kmh``
    (a lower bound); a row hunting already at its bottom, or failed, has no speed. ([], None): no speed."""
    speeds = {}
    for r in rows:
        v = r.get("nonlinear_critical_speed_kmh")
        if v is None and str(r.get("bracket", "")).startswith(STABLE_UP_TO):
            v = hi_kmh
        if isinstance(v, (int, float)) and math.isfinite(v):
            speeds[float(r["h"])] = float(v)
    if not speeds:
        return [], None
    best = max(speeds.values())
    return sorted(h for h, v in speeds.items() if v >= best - tol_kmh), best
