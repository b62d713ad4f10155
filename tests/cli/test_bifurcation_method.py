"""The bifurcation diagram's method on signals with known answers (no co-simulation): the measure of a
run's window, and the continuation on the normal form of a subcritical Hopf bifurcation, whose stable and
unstable limit cycles and fold are known in closed form."""

import itertools
import math

import numpy as np
import pytest

from bogie_cosim.studies.bifurcation import (
    DECAYS,
    GROWS,
    LIMIT_CYCLE,
    RATE_TOL,
    Probe,
    continuation,
    measure,
)

DT, F_HZ = 0.005, 2.0


def test_measure_reads_rate_and_amplitude_of_the_window():
    t = np.arange(0.0, 6.0 + DT / 2, DT)
    sigma = -0.3
    decaying = measure(t, 4e-3 * np.exp(sigma * t) * np.cos(2 * math.pi * F_HZ * t), 2.0)
    assert decaying.state == DECAYS and decaying.amplitude == 0.0
    assert decaying.rate == pytest.approx(sigma, abs=2e-3)
    steady = measure(t, 8e-3 * np.cos(2 * math.pi * F_HZ * t + 0.3), 2.0)
    assert steady.state == LIMIT_CYCLE and abs(steady.rate) < RATE_TOL
    assert steady.amplitude == pytest.approx(8e-3, rel=1e-3)
    growing = measure(t, 1e-3 * np.exp(0.1 * t) * np.cos(2 * math.pi * F_HZ * t), 2.0)
    assert growing.state == GROWS and growing.rate == pytest.approx(0.1, abs=2e-3)
    # only the window counts: a run that decayed before it and is steady in it is on a limit cycle
    y = np.where(t < 3.0, 1 + np.exp(-2 * t), 1.0) * 5e-3 * np.cos(2 * math.pi * F_HZ * t)
    assert measure(t, y, 2.0).state == LIMIT_CYCLE


# the normal form dr/dt = S r (mu + (r/R)^2 - (r/R)^4), mu = (v - V_LIN)/SCALE: the centred running loses its
# stability at V_LIN; the limit cycles r_s (stable) and r_u (unstable) are born at the fold mu = -1/4
R, S, V_LIN, SCALE = 4e-3, 1.0, 221.0, 40.0
V_FOLD = V_LIN - SCALE / 4


def mu(v: float) -> float:
    return (v - V_LIN) / SCALE


def cycles(v: float) -> tuple[float, float]:
    """(stable, unstable) limit-cycle radius at v, m (unstable NaN above V_LIN)."""
    root = math.sqrt(1 + 4 * mu(v))
    return R * math.sqrt((1 + root) / 2), R * math.sqrt((1 - root) / 2) if mu(v) < 0 else math.nan


def normal_form_run(probe: Probe, stop: float) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) of the normal form from the probe's end state r (a continued run) or from r = y0."""
    t = np.arange(0.0, stop + DT / 2, DT)
    r = np.empty_like(t)
    r[0] = dict(probe.start).get("r", probe.y0)
    m = mu(probe.speed_kmh)
    for k in range(1, len(t)):  # RK2 on a step far below the normal form's time scale
        def f(x):
            q = (x / R) ** 2
            return S * x * (m + q - q * q)
        half = r[k - 1] + 0.5 * DT * f(r[k - 1])
        r[k] = r[k - 1] + DT * f(half)
    return t, r * np.cos(2 * math.pi * F_HZ * t), r[-1]


def test_continuation_finds_both_branches_and_the_fold_of_a_subcritical_hopf_bifurcation():
    stop, window = 12.0, 4.0
    asked: list[Probe] = []

    def run_round(name, probes):
        asked.extend(probes)
        rows = []
        for p in probes:
            t, y, r_end = normal_form_run(p, stop)
            m = measure(t, y, window)
            rows.append({"status": "ok", "state": m.state, "amplitude": m.amplitude, "rate": m.rate, "peak": m.peak,
                         "last": m.last, "end": {"r": r_end}})
        return rows

    speeds = np.arange(195.0, 235.1, 5.0)
    diagram, _ = continuation(speeds, run_round, large_y0=6e-3, small_y0=0.2e-3, unstable_steps=6)
    grid = speeds[1] - speeds[0]
    v_nl, below = diagram.critical_speed()
    # the nonlinear critical speed is the fold, below the linear one by a quarter of SCALE, to the grid's step
    assert below < V_FOLD <= v_nl and v_nl - below == grid
    assert v_nl < V_LIN - grid
    for p in diagram.large:
        v = p.probe.speed_kmh
        if v > V_FOLD:  # on the stable cycle within 1 %
            assert p.measured.state == LIMIT_CYCLE and p.measured.amplitude == pytest.approx(cycles(v)[0], rel=0.01)
        else:
            assert p.measured.state == DECAYS and p.measured.amplitude == 0.0
    # the continuation: below the top, each large run starts on its neighbour's end state (while it persists)
    large = sorted(diagram.large, key=lambda p: -p.probe.speed_kmh)
    for upper, lower in itertools.pairwise(large):
        if upper.measured.persists:
            assert lower.probe.start == upper.end and lower.probe.from_kmh == upper.probe.speed_kmh
            assert lower.probe.y0 == upper.measured.last
    # the unstable branch lies between the initial displacements that decay and persist, where both coexist
    bistable = [v for v in speeds if V_FOLD < v < V_LIN]
    assert [p.probe.speed_kmh for p in diagram.unstable] == bistable
    for p in diagram.unstable:
        lo, hi = p.bracket
        assert lo < cycles(p.probe.speed_kmh)[1] < hi and hi / lo < 1.2
    # the small disturbance decays exactly where the centred running is linearly stable
    assert [p.probe.speed_kmh for p in diagram.small if p.measured.persists] == [v for v in speeds if v > V_LIN]
    assert {p.branch for p in asked} == {"large", "small", "unstable"}


def test_a_window_without_peaks_decays_unless_it_drifts_away():
    """An overdamped return that has settled at an offset before the window holds no oscillation: it decays
    (amplitude 0, no rate), though its |y| is as large at the window's end as at its start; a divergence
    without oscillation grows at its rate."""
    t = np.arange(0.0, 6.0 + DT / 2, DT)
    settled = measure(t, 1e-3 + 4e-3 * np.exp(-3.0 * t), 2.0)
    assert settled.state == DECAYS and settled.amplitude == 0.0 and math.isnan(settled.rate)
    diverging = measure(t, 1e-4 * np.exp(0.5 * t), 2.0)
    assert diverging.state == GROWS and diverging.rate == pytest.approx(0.5, rel=0.02)


def test_the_unstable_bracket_of_a_continued_speed_has_no_upper_end_until_a_start_persists():
    """Runs of a model where only a continued start (on the neighbour's end state) or the top speed's large
    disturbance reach the cycle: a start from y0 alone, other bodies at rest, decays below the top speed.
    The continued speed's bracket then has no upper end: the large disturbance alone was never run there,
    and a signed end displacement (y < 0 at the end) does not enter the bisection."""
    top, lower, large_y0, small_y0 = 250.0, 240.0, 8e-3, 0.5e-3

    def run_round(name, probes):
        rows = []
        for p in probes:
            persists = bool(p.start) or (p.speed_kmh == top and p.y0 >= 4e-3)
            state, amp = ("limit cycle", 8.5e-3) if persists else ("decays", 0.0)
            rows.append({"status": "ok", "state": state, "amplitude": amp, "rate": 0.0 if persists else -0.5,
                         "peak": 8.5e-3 if persists else 1e-5, "last": -7.9e-3, "end": {"r": p.speed_kmh}})
        return rows

    diagram, _ = continuation([lower, top], run_round, large_y0, small_y0, unstable_steps=4)
    assert [p.probe.from_kmh for p in diagram.large] == [top, None]
    assert diagram.large[0].probe.y0 == -7.9e-3 and diagram.large[0].probe.start == (("r", top),)
    brackets = {p.probe.speed_kmh: p.bracket for p in diagram.unstable}
    lo, hi = brackets[top]
    assert lo < 4e-3 <= hi and hi / lo < 1.2  # the top speed: bracketed within the disturbances
    assert brackets[lower][1] is None and brackets[lower][0] > large_y0 / 1.2  # every start decayed
