"""Bifurcation diagram of a scenario's hunting: limit-cycle amplitude of the leading wheelset against speed.

The method (docs/studies.md, "Bifurcation diagram of a scenario"), for any scenario whose vehicle has wheelsets:

* every point is a constant-speed run of the scenario (its own track, step and units) with the
  leading wheelset (the largest axle position) started at an initial lateral displacement y0;
* a run is measured over its last part, the **window** (the last third of the run, at least
  :data:`MIN_WINDOW_S`): the amplitude is max |y| of the leading wheelset there, the rate the slope of
  ln(peak |y|) there (:func:`bogie_core.decay.envelope_decay_rate`, 1/s, negative = decaying). A run
  whose rate is below −:data:`RATE_TOL` **decays** (amplitude reported 0, with its rate), above
  +RATE_TOL it still **grows** at its end (the amplitude is a lower bound), else it is on a **limit cycle**;
* the **large** branch is a continuation from the top speed down: the top speed starts from the large
  disturbance (the leading wheelset's flange clearance), each lower speed from the full state its
  neighbour ended on (every body's displacement, yaw and their rates: wheelsets, frames, car body and
  drives, :mod:`~bogie_cosim.scenario.end_state`), so it starts on the neighbour's limit cycle;
  once a speed decays the branch has ended and the lower speeds start from the large disturbance
  again, all at once;
* the **small** branch starts every speed from a small disturbance (the centred running's stability);
* where the large branch persists and the small one decays, the two attractors coexist (a subcritical
  bifurcation) and the **unstable** branch lies between them: the initial displacement that separates
  decay from the limit cycle is bracketed between the small and the large disturbance by bisection
  (geometric, :data:`UNSTABLE_STEPS` rounds; a run goes to the cycle when its envelope still rises at
  its end or it reached 90 % of the cycle);
* the **nonlinear critical speed** is the lowest speed of the grid on which an oscillation persists
  (limit cycle or growth), bracketed by the grid speed below it;
* **ramp-down** (the EN 14363 check): from the top speed after the large disturbance and
  :data:`SETTLE_S` on the limit cycle, the speed falls at a constant rate to the lowest speed; the
  speed where the oscillation dies is where its amplitude over the last second falls below half the
  large branch's limit cycle at the top speed (or, if that run still grows, half the amplitude at the
  end of the settling).

Beside them the linear critical speed and, at every speed, the real part of the least-damped
oscillatory eigenvalue of the scenario's core model (the ``stability`` command's code path).
The runs are points on the sweep engine (:func:`~.study_points.run_study`), one sweep per round.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bogie_core.assessment import ramp_down_critical_speed, sliding_amplitude
from bogie_core.decay import envelope_decay_rate
from bogie_core.linear import least_damped_oscillatory
from orchestrator.execution import SimulationFailed

from ..analysis.linear import STABILITY_VMAX_KMH, stability_record
from ..scenario.core_model import linear_model
from ..scenario.end_state import end_state, state_variables
from ..scenario.load import Scenario, load_scenario
from .study_points import StudyPoint, run_study, shared_workers

#: |rate| below this (1/s) is a limit cycle: it changes the amplitude by less than 1 % per second.
RATE_TOL = 0.01
#: The shortest measuring window, s; the window is the last third of the run, at least this.
MIN_WINDOW_S = 1.0
#: Shortest constant-speed run, s.
MIN_STOP_S = 3.0
#: The small disturbance, m (well inside any flange clearance: the linear response of the centred running).
SMALL_Y0 = 0.5e-3
#: The large disturbance of a wheelset without a flange clearance parameter, m.
LARGE_Y0 = 8e-3
#: Bisection rounds on the initial displacement between the branches (each halves the bracket's log).
UNSTABLE_STEPS = 4
#: s on the limit cycle before the ramp starts.
SETTLE_S = 3.0
#: The ramp-down's amplitude is max |y| over this trailing window, s.
RAMP_WINDOW_S = 1.0
#: The coarsest sampling of the leading wheelset's y, s (a 2 Hz hunting has 25 samples a period): a scenario
#: whose output interval is coarser is recorded at the largest multiple of its step below this.
MAX_SAMPLE_S = 0.02
#: Samples of the ramp-down trace kept for the CSV and the plot (every this many seconds).
TRACE_DT = 0.05

LIMIT_CYCLE, DECAYS, GROWS = "limit cycle", "decays", "grows"


def window_of(stop_s: float) -> float:
    """The measuring window of a run of ``stop_s`` seconds: its last third, at least MIN_WINDOW_S, s."""
    return max(MIN_WINDOW_S, stop_s / 3.0)


@dataclass(frozen=True)
class Measured:
    """One run's end: ``state`` (limit cycle, decays, grows), amplitude max |y| over the window (m;
    0 for a decaying run), the envelope's rate (1/s; NaN without an oscillation or drift to fit), the
    raw max |y| over the window (m) and y at the run's end (m)."""

    state: str
    amplitude: float
    rate: float
    peak: float
    last: float

    @property
    def persists(self) -> bool:
        return self.state != DECAYS


def measure(t: np.ndarray, y: np.ndarray, window_s: float) -> Measured:
    """The :class:`Measured` of a lateral displacement ``y`` (m) sampled at ``t`` (s) over its last ``window_s``.

    The rate is the envelope's (:func:`~bogie_core.decay.envelope_decay_rate`: y oscillates about the
    centre line). A window with fewer than three peaks holds no oscillation: a drift away from the centre
    that grows faster than RATE_TOL (the slope of ln |y| over the window) grows, anything else (a return,
    an offset at rest) decays."""
    t0 = float(t[-1]) - window_s
    window = t >= t0
    peak, last = float(np.abs(y[window]).max()), float(y[-1])
    try:
        rate = envelope_decay_rate(t, y, t0=t0)
    except ValueError:  # fewer than 3 peaks
        yw = np.abs(y[window])
        drift = float(np.polyfit(t[window], np.log(yw), 1)[0]) if yw.min() > 0 else math.nan
        if drift > RATE_TOL:
            return Measured(GROWS, peak, drift, peak, last)
        return Measured(DECAYS, 0.0, math.nan, peak, last)
    state = DECAYS if rate < -RATE_TOL else GROWS if rate > RATE_TOL else LIMIT_CYCLE
    return Measured(state, 0.0 if state == DECAYS else peak, rate, peak, last)


# -- the continuation, on any way of running points ----------------------------------------------------
#: A run's end state: (name, value) pairs that start another run on it (the runner's names: the
#: scenario's initial-state changes, :func:`~bogie_cosim.scenario.end_state.end_state`).
End = tuple[tuple[str, float], ...]


@dataclass(frozen=True)
class Probe:
    """A run asked for: ``branch`` (large, small, unstable; ramp-down: from this speed down), speed km/h,
    the leading wheelset's initial displacement y0, m; a continued run also starts every body on the end
    state of the run at ``from_kmh`` (``start``: its :data:`End`), every other run from the scenario's
    initial values with the leading wheelset at y0."""

    branch: str
    speed_kmh: float
    y0: float
    start: End = ()
    from_kmh: float | None = None


#: Runs a round of probes (the round's name, its probes) and returns each one's row in order: a
#: constant-speed run's {"status": "ok", "state", "amplitude", "rate", "peak", "last"} (:func:`measure`)
#: with "end", its end state ({name: value}, what :attr:`Probe.start` takes), a ramp-down's
#: :func:`ramp_row`, or {"status": "failed", "error": ...}.
RoundRunner = Callable[[str, Sequence[Probe]], list[dict[str, Any]]]


def measured_of(row: dict[str, Any]) -> Measured | None:
    """The :class:`Measured` of a constant-speed run's row (None: the run failed)."""
    if row.get("status") != "ok":
        return None
    return Measured(row["state"], row["amplitude"], _nan(row["rate"]), row["peak"], row["last"])


def _nan(x: float | None) -> float:
    return math.nan if x is None else float(x)


@dataclass
class BranchPoint:
    """One row of the diagram: the probe, what its run ended on, and (unstable branch) the bracket of y0
    (m): the largest that decayed, the smallest that persisted."""

    probe: Probe
    measured: Measured | None
    error: str = ""
    bracket: tuple[float, float | None] | None = None
    end: End = ()

    @classmethod
    def of(cls, probe: Probe, row: dict[str, Any]) -> BranchPoint:
        ok = row.get("status") == "ok"
        return cls(probe, measured_of(row), "" if ok else str(row.get("error", "")),
                   end=tuple(row.get("end", {}).items()) if ok else ())

    def row(self) -> dict[str, Any]:
        m = self.measured
        lo, hi = self.bracket or (None, None)
        return {"speed_kmh": self.probe.speed_kmh, "branch": self.probe.branch,
                "initial_displacement_mm": self.probe.y0 * 1e3, "started_from_kmh": self.probe.from_kmh,
                "amplitude_mm": None if m is None else m.amplitude * 1e3,
                "decay_rate_1_per_s": None if m is None or math.isnan(m.rate) else m.rate,
                "state": ("failed" if self.error else "bracket") if m is None else m.state,
                "peak_in_window_mm": None if m is None else m.peak * 1e3,
                "decays_from_mm": None if lo is None else lo * 1e3,
                "persists_from_mm": None if hi is None else hi * 1e3,
                "error": self.error}


@dataclass
class Diagram:
    """The branches of a bifurcation diagram, each by ascending speed."""

    large: list[BranchPoint] = field(default_factory=list)
    small: list[BranchPoint] = field(default_factory=list)
    unstable: list[BranchPoint] = field(default_factory=list)

    def rows(self) -> list[BranchPoint]:
        return [*self.large, *self.small, *self.unstable]

    def critical_speed(self) -> tuple[float | None, float | None]:
        """(nonlinear critical speed: the lowest speed on which an oscillation persists on either
        branch; the grid speed below it, where none does), km/h; None: none persists / no speed below."""
        runs = [*self.large, *self.small]
        speeds = sorted({p.probe.speed_kmh for p in runs})
        persist = {p.probe.speed_kmh for p in runs if p.measured and p.measured.persists}
        for k, v in enumerate(speeds):
            if v in persist:
                return v, speeds[k - 1] if k else None
        return None, None


def continuation(speeds_kmh: Sequence[float], run_round: RoundRunner, large_y0: float, small_y0: float = SMALL_Y0,
                 unstable_steps: int = UNSTABLE_STEPS, first: Sequence[Probe] = (),
                 progress: Callable[[str], None] | None = None) -> tuple[Diagram, list[dict[str, Any]]]:
    """The :class:`Diagram` over ``speeds_kmh`` (the method of the module's docstring) and the rows of
    ``first``, extra probes run in the first round (the ramp-down)."""
    speeds = sorted(float(v) for v in speeds_kmh)
    say = progress or (lambda _: None)
    top = Probe("large", speeds[-1], large_y0)
    small = [Probe("small", v, small_y0) for v in speeds]
    rows = run_round("round_00", [*first, top, *small])
    extra, rows = rows[:len(first)], rows[len(first):]
    diagram = Diagram(small=[BranchPoint.of(p, r) for p, r in zip(small, rows[1:])])
    large = {speeds[-1]: BranchPoint.of(top, rows[0])}
    say(f"round 0: small disturbance at {len(speeds)} speeds, large at {speeds[-1]:g} km/h")
    k, rnd = len(speeds) - 2, 1
    while k >= 0:
        prev = large[speeds[k + 1]]
        if prev.measured is not None and prev.measured.persists:  # follow the branch down from where it ended
            probe = Probe("large", speeds[k], prev.measured.last, prev.end, speeds[k + 1])
            large[speeds[k]] = BranchPoint.of(probe, run_round(f"round_{rnd:02d}", [probe])[0])
            say(f"round {rnd}: large branch at {speeds[k]:g} km/h from the end state at {speeds[k + 1]:g} km/h")
            k -= 1
        else:  # the branch has ended: the speeds below from the large disturbance, all in one round
            rest = [Probe("large", v, large_y0) for v in speeds[:k + 1]]
            for p, r in zip(rest, run_round(f"round_{rnd:02d}", rest)):
                large[p.speed_kmh] = BranchPoint.of(p, r)
            say(f"round {rnd}: large disturbance at {len(rest)} speeds below the branch's end")
            k = -1
        rnd += 1
    diagram.large = [large[v] for v in speeds]
    diagram.unstable = _unstable_branch(diagram, run_round, (small_y0, large_y0), unstable_steps, rnd, say)
    return diagram, extra


def _unstable_branch(diagram: Diagram, run_round: RoundRunner, bounds: tuple[float, float], steps: int, rnd: int,
                     say: Callable[[str], None]) -> list[BranchPoint]:
    """Bisect the initial displacement between decay (small) and the limit cycle (large) where both coexist,
    within ``bounds`` (the small and the large disturbance, m).

    A run goes to the cycle when its envelope still rises at its end or it has reached 90 % of the large
    branch's amplitude: near the unstable cycle the motion is slow, and only the sign of the rate tells
    which side of it a run started on (a rate within RATE_TOL would read as a cycle of its own). Where the
    large branch's run was continued from its neighbour's state, the large disturbance alone was not run:
    if no run of the bisection goes to the cycle, the bracket's upper end is unknown (None)."""
    brackets: dict[float, tuple[float, float]] = {}
    cycle: dict[float, float] = {}
    known: dict[float, bool] = {}  # a start from the upper bound alone is known to persist
    for lg, sm in zip(diagram.large, diagram.small):
        if lg.measured and sm.measured and lg.measured.persists and not sm.measured.persists:
            v = lg.probe.speed_kmh
            brackets[v], cycle[v], known[v] = bounds, lg.measured.peak, lg.probe.from_kmh is None
    if not brackets:
        return []
    for step in range(steps):
        probes = [Probe("unstable", v, math.sqrt(lo * hi)) for v, (lo, hi) in brackets.items()]
        for p, row in zip(probes, run_round(f"round_{rnd + step:02d}", probes)):
            lo, hi = brackets[p.speed_kmh]
            m = measured_of(row)
            if m is not None:
                to_cycle = m.rate > 0 or m.peak >= 0.9 * cycle[p.speed_kmh]
                brackets[p.speed_kmh] = (lo, p.y0) if to_cycle else (p.y0, hi)
                known[p.speed_kmh] |= to_cycle
        say(f"round {rnd + step}: unstable branch, bisection {step + 1}/{steps} at {len(probes)} speeds")
    return [BranchPoint(Probe("unstable", v, math.sqrt(lo * hi) if known[v] else lo), None,
                        bracket=(lo, hi if known[v] else None))
            for v, (lo, hi) in sorted(brackets.items())]


# -- the scenario's runs on the sweep engine ---------------------------------------------------------------
@dataclass(frozen=True)
class Lead:
    """The leading wheelset of a scenario: its instance, the variable of its lateral displacement, its flange
    clearance (m)."""

    instance: str
    clearance: float

    @property
    def variable(self) -> str:
        return f"{self.instance}.y"


def leading_wheelset(scenario: Scenario) -> Lead:
    """The wheelset with the largest axle position of the scenario's vehicle (ValueError: none)."""
    vehicle = scenario.vehicle
    if not vehicle.wheelsets:
        raise ValueError(f"scenario {scenario.system.name}: no wheelset (WheelRail instance) to follow")
    name = vehicle.wheelsets[0]
    return Lead(name, float(vehicle.values[name].get("delta", LARGE_Y0)))


@dataclass(frozen=True)
class Reducer:
    """The study's :class:`~bogie_cosim.sweep.worker.PointReducer`: a constant-speed run's :func:`measure` of
    the leading wheelset with its end state ("end": the initial-state changes of ``state``, change path ->
    output variable, at the run's last output), or a ramp-down's :func:`ramp_row`."""

    variable: str
    window_s: float
    state: tuple[tuple[str, str], ...] = ()
    memory: bool = True

    def observers(self, scenario) -> list:
        return []

    def reduce(self, changes, scenario, result, summary, mem, observers) -> dict[str, Any]:
        t, y = np.asarray(mem.time), np.asarray(mem[self.variable])
        if "speed.from_kmh" in changes:
            return ramp_row(t, y, tuple(float(changes[f"speed.{k}"]) for k in RAMP_KEYS))
        m = measure(t, y, self.window_s)
        final = {v: mem[v][-1] for _, v in self.state}
        return {"status": "ok", "state": m.state, "amplitude": m.amplitude,
                "rate": None if math.isnan(m.rate) else m.rate, "peak": m.peak, "last": m.last,
                "end": end_state(dict(self.state), final)}

    def failed(self, changes, scenario, error, observers) -> dict[str, Any] | None:
        return {"status": "failed", "error": str(error)} if isinstance(error, SimulationFailed) else None


RAMP_KEYS = ("from_kmh", "to_kmh", "start_s", "duration_s")


def ramp_row(t: np.ndarray, y: np.ndarray, ramp: tuple[float, ...]) -> dict[str, Any]:
    """The trace of a ramp-down (``ramp``: from km/h, to km/h, start s, duration s) of a lateral displacement
    ``y`` (m): from the ramp's start every TRACE_DT, the time (s), speed (km/h) and max |y| over the trailing
    RAMP_WINDOW_S (m); and that amplitude at the end of the settling ("settled", m)."""
    v0, v1, start, duration = ramp
    dt = float(t[1] - t[0])
    a = sliding_amplitude(y, max(1, round(RAMP_WINDOW_S / dt)))
    v = v0 + (v1 - v0) * np.clip((t - start) / duration, 0.0, 1.0)
    first = int(np.flatnonzero(t >= start)[0])
    kept = slice(first, None, max(1, round(TRACE_DT / dt)))
    return {"status": "ok", "settled": float(a[first]), "trace_t": [round(float(x), 6) for x in t[kept]],
            "trace_v": [round(float(x), 4) for x in v[kept]], "trace_a": [float(x) for x in a[kept]]}


def ramp_down(row: dict[str, Any], ramp: tuple[float, ...], cycle: float | None) -> dict[str, Any]:
    """The ramp-down's result from its :func:`ramp_row`: the speed where the oscillation dies, i.e. where the
    trailing amplitude first falls below half the limit cycle ``cycle`` (m; None: the settled amplitude),
    within the ramp (km/h, None: not before its end); with the cycle and the threshold (m)."""
    if row.get("status") != "ok":
        return row
    cycle = row["settled"] if cycle is None else cycle
    t, v, a = (np.asarray(row[k]) for k in ("trace_t", "trace_v", "trace_a"))
    on_ramp = t <= ramp[2] + ramp[3] + 1e-9  # a crossing after the ramp's end is no speed of the ramp
    v_crit = ramp_down_critical_speed(t[on_ramp], v[on_ramp], a[on_ramp], 0.5 * cycle, ramp[2]) if cycle > 0 else None
    return {**row, "v_crit_kmh": v_crit, "limit_cycle": cycle, "threshold": 0.5 * cycle}


@dataclass(frozen=True)
class Settings:
    """What a diagram runs: constant-speed runs of ``stop_s`` at ``speeds_kmh``; the ramp-down at
    ``ramp_rate`` km/h/s from the highest to the lowest speed."""

    speeds_kmh: tuple[float, ...]
    stop_s: float = 8.0
    ramp_rate: float = 2.0
    small_y0: float = SMALL_Y0
    unstable_steps: int = UNSTABLE_STEPS

    @property
    def window_s(self) -> float:
        return window_of(self.stop_s)

    def ramp(self) -> tuple[float, float, float, float]:
        """(from km/h, to km/h, start s, duration s) of the ramp-down."""
        hi, lo = max(self.speeds_kmh), min(self.speeds_kmh)
        return hi, lo, SETTLE_S, (hi - lo) / self.ramp_rate

    def check(self) -> None:
        """ValueError naming the option of a value the method cannot use."""
        if len(self.speeds_kmh) < 2:
            raise ValueError(f"--speeds: {len(self.speeds_kmh)} speed(s); the diagram needs at least 2")
        bad = [v for v in self.speeds_kmh if not (v > 0 and math.isfinite(v))]
        if bad:
            raise ValueError(f"--speeds: {bad[0]:g} km/h is not a positive speed")
        if len(set(self.speeds_kmh)) != len(self.speeds_kmh):
            raise ValueError("--speeds: a speed is given twice")
        if not (self.stop_s >= MIN_STOP_S and math.isfinite(self.stop_s)):
            raise ValueError(f"--stop {self.stop_s:g}: expected at least {MIN_STOP_S:g} s (its last third is "
                             "measured)")
        if not (self.ramp_rate > 0 and math.isfinite(self.ramp_rate)):
            raise ValueError(f"--ramp-rate {self.ramp_rate:g}: expected a positive rate in km/h/s")


@dataclass
class Bifurcation:
    """A bifurcation diagram of the scenario at ``scenario`` (``changes`` made to it first), run with the
    FMUs of ``fmu_dir`` on ``workers`` processes into ``out``/sweeps/. Every round depends only on the rounds
    before it, so ``resume`` repeats an interrupted diagram's rounds from their results.csv and runs the rest."""

    scenario: Path
    settings: Settings
    out: Path
    fmu_dir: Path
    changes: dict[str, Any] = field(default_factory=dict)
    workers: int = 1
    progress: bool = True
    resume: bool = False  # keep the runs an earlier, interrupted diagram into ``out`` finished

    def __post_init__(self) -> None:
        self.settings.check()
        loaded = load_scenario(self.scenario, changes=self.changes or None)
        self.lead = leading_wheelset(loaded)
        self.state = tuple(state_variables(loaded).items())
        self.model, self.linear_note, self.contact_note = None, "", ""
        try:  # a profile contact linearised at the equivalent conicity of 3 mm (the note says which)
            self.model, self.contact_note = linear_model(loaded)
        except ValueError as e:  # the co-simulation runs anyway; the linear side stays empty
            self.linear_note = f"no core model of this vehicle for the eigenvalues: {e}"
        self.name = loaded.system.name
        system = loaded.system
        self.sampling: dict[str, float] = {}  # the output interval where the scenario's is too coarse for the peaks
        if (system.output_interval or system.step) > MAX_SAMPLE_S:
            self.sampling = {"output.interval": max(1, math.floor(MAX_SAMPLE_S / system.step + 1e-9)) * system.step}
        shared = system.shared_parameters
        track = shared.get("irregularity") or shared.get("track_file")
        self.track_note = (f"the runs are on the scenario's irregular track ({track}): the oscillation is forced, "
                           "never dies out, and its rates are not the eigenvalues'; the diagram is meant for "
                           "ideal track") if track else ""

    def _point(self, probe: Probe) -> StudyPoint:
        """The probe as the scenario's changes: duration, the recorded variable, y0 and the speed."""
        s = self.settings
        if probe.branch == RAMP_DOWN:
            ramp = s.ramp()
            speed, stop = dict(zip(RAMP_KEYS, ramp)), ramp[2] + ramp[3] + RAMP_WINDOW_S
        else:
            speed, stop = {"kmh": probe.speed_kmh}, s.stop_s
        recorded = list(dict.fromkeys([self.lead.variable, *(v for _, v in self.state)]))
        return StudyPoint.of(self.scenario, {**self.changes, **self.sampling, "simulation.stop": stop,
                                             "output.variables": recorded,
                                             f"instances.{self.lead.instance}.parameters.y0": probe.y0,
                                             **dict(probe.start), **{f"speed.{k}": v for k, v in speed.items()}})

    def _round(self, name: str, probes: Sequence[Probe]) -> list[dict[str, Any]]:
        reducer = Reducer(self.lead.variable, self.settings.window_s, self.state)
        return run_study(name, [self._point(p) for p in probes], reducer, self.out, self.fmu_dir,
                         workers=self.workers, resume=self.resume, progress=self.progress)

    def run(self, say: Callable[[str], None] | None = None) -> dict[str, Any]:
        """Run every round; the diagram, the ramp-down's row, both critical speeds and the linear rates."""
        s = self.settings
        ramp = Probe(RAMP_DOWN, max(s.speeds_kmh), self.lead.clearance)
        with shared_workers(self.workers):
            diagram, (ramp_result,) = continuation(s.speeds_kmh, self._round, self.lead.clearance, s.small_y0,
                                                   s.unstable_steps, first=[ramp], progress=say)
        v_nl, below = diagram.critical_speed()
        top = diagram.large[-1].measured
        ramp_result = ramp_down(ramp_result, s.ramp(), top.amplitude if top and top.state == LIMIT_CYCLE else None)
        if ramp_result.get("status") == "ok" and not (top and top.persists):
            ramp_result = {**ramp_result, "v_crit_kmh": None,
                           "note": f"no limit cycle at {max(s.speeds_kmh):g} km/h to ramp down from"}
        return {"diagram": diagram, "ramp": ramp_result, "nonlinear_critical_kmh": v_nl, "stable_below_kmh": below,
                **self.linear()}

    def linear(self) -> dict[str, Any]:
        """"linear": the ``stability`` record of the scenario's core model (its critical speed searched up to
        twice the highest speed, at least the command's default), "linear_rates": speed -> real part of the
        least-damped oscillatory eigenvalue, 1/s (both empty without a core model)."""
        if self.model is None:
            return {"linear": {"critical_speed_kmh": None, "hunting_frequency_hz": None, "unstable_mode": None,
                               "note": self.linear_note}, "linear_rates": {}}
        vmax = max(STABILITY_VMAX_KMH, 2 * max(self.settings.speeds_kmh)) / 3.6
        rates = {v: float(least_damped_oscillatory(self.model, v / 3.6).eigenvalue.real)
                 for v in sorted(self.settings.speeds_kmh)}
        record = stability_record("scenario", self.name, self.model, vmax)
        if self.contact_note:
            record["note"] = self.contact_note
        return {"linear": record, "linear_rates": rates}


RAMP_DOWN = "ramp-down"
