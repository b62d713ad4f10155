"""The WheelRail's composed macro step (bogie_core.macro_step) gives what its sub-step loop gives.

WheelsetUnit.step takes the m sub-steps of a communication step as one product of a cached
composed map and falls back to the sub-step loop (WheelsetUnit.step_substeps, the reference)
when a sub-step may leave its contact region. Over a stretch of DB-high track at 200 km/h that
runs into the flange (events located, steps inside the contact region), with a speed change in
the middle (the loop's interpolated path), every output agrees with the loop to 1e-12 of that
output's largest magnitude over the run, and the saved unit state agrees (the low-pass's internal
derivatives to 1e-10).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bogie_core import irregularity
from bogie_core.macro_step import substep_extrema
from bogie_core.parameters import BogieParams
from bogie_core.partition import hermite_extrema
from bogie_core.units import WheelsetUnit

RTOL = 1e-12
V = 200.0 / 3.6
DURATION = 1.2  # s: about 67 m
TRACK = irregularity.track_from_parameters("DB-high", "", 1, 200.0)


def _ports(t: float, v: float) -> list[float]:
    """Frame motion 10 mm off centre ± 3 mm at 3 Hz (the wheelset runs on the flange, δ = 8 mm, and leaves
    it) and a drive force, as Taylor triples and pairs."""
    w, a = 2 * math.pi * 3.0, 3e-3
    return [v, 10e-3 + a * math.sin(w * t), a * w * math.cos(w * t), -a * w * w * math.sin(w * t),
            0.0, 0.0, 0.0, 300.0 * math.sin(w * t), 300.0 * w * math.cos(w * t)]


def _run(h: float, method: str, track, composed: list | None = None) -> tuple[np.ndarray, WheelsetUnit]:
    unit = WheelsetUnit(BogieParams(), 1.25, track)
    unit.initial_state(y=1e-3)
    if composed is not None:  # record the region of every step the composed path took
        inner = unit._step_composed

        def spy(*args):
            region = unit.stepper.region
            out = inner(*args)
            if out is not None:
                composed.append(region)
            return out

        unit._step_composed = spy
    n = round(DURATION / h)
    outs = [unit.start(_ports(0.0, V)).copy()]
    step = getattr(unit, method)
    for k in range(n):
        v = V if k < n // 2 else 0.97 * V
        outs.append(step(_ports(k * h, v), h).copy())
    return np.array(outs), unit


@pytest.mark.parametrize("h", [0.002, 0.005, 0.01])
@pytest.mark.parametrize("track", [TRACK, None], ids=["DB-high", "ideal"])
def test_composed_step_matches_substep_loop(h, track):
    ref, unit_ref = _run(h, "step_substeps", track)
    composed: list = []
    new, unit_new = _run(h, "step", track, composed)
    assert unit_ref.events > 0, "the run must reach the flange"
    assert unit_new.events == unit_ref.events
    n = len(ref) - 1
    assert len(composed) > 0.6 * n, "most steps take the composed path"
    assert any(r != (0,) for r in composed), "some composed steps run in flange contact"
    scale = np.abs(ref).max(axis=0)
    err = np.abs(new - ref).max(axis=0)
    worst = int(np.argmax(err / np.where(scale > 0, scale, 1.0)))
    assert np.all(err <= RTOL * scale), (WheelsetUnit.OUTPUTS[worst], err[worst], scale[worst])
    a, b = unit_ref.state_dict(), unit_new.state_dict()
    np.testing.assert_allclose(b["vec"], a["vec"], rtol=0, atol=RTOL * np.abs(a["vec"]).max())
    # the low-pass state (w, its three derivatives, ∫w): the derivatives come from the sub-steps' 1/τ³
    # Hermite terms, so their round-off is larger relative to them than the outputs'
    np.testing.assert_allclose(b["lowpass"], a["lowpass"], rtol=1e-10)
    assert b["s"] == a["s"] and b["t"] == a["t"] and b["region"] == a["region"] and b["v_last"] == a["v_last"]
    np.testing.assert_allclose(np.array(b["mean"]["items"]), np.array(a["mean"]["items"]), rtol=1e-9, atol=1e-12)


def test_substep_extrema_is_hermite_extrema():
    """Exactly hermite_extrema's min/max combined with running values, also at the shortcut's edges."""
    rng = np.random.default_rng(5)
    cases = []
    for _ in range(6000):
        p0, p1 = rng.normal(size=2) * 10.0 ** rng.integers(-6, 4)
        tau = 10.0 ** rng.uniform(-4, -2)
        kind = rng.integers(4)
        if kind == 0:  # arbitrary slopes
            m0, m1 = rng.normal(size=2) * abs(p1 - p0) / tau * 10.0 ** rng.uniform(-2, 2)
        elif kind == 1:  # control points just inside or outside the end values (the shortcut's edge)
            m0 = 3.0 * (p1 - p0) / tau * (1.0 + rng.choice([-1, 1]) * 10.0 ** rng.uniform(-15, -1))
            m1 = 3.0 * (p1 - p0) / tau * rng.uniform(0, 1)
        elif kind == 2:  # flat ends
            p1 = p0
            m0, m1 = rng.normal(size=2) * 10.0 ** rng.uniform(-8, 2)
        else:  # zero slope at an end
            m0, m1 = 0.0, rng.normal() * abs(p1 - p0) / tau
        cases.append((p0, m0, p1, m1, tau))
    for p0, m0, p1, m1, tau in cases:
        e_lo, e_hi = hermite_extrema(p0, m0, p1, m1, tau)
        for lo, hi in ((math.inf, -math.inf), (e_lo + abs(e_lo) * 1e-13, e_hi - abs(e_hi) * 1e-13),
                       (min(p0, p1), max(p0, p1))):
            got_lo, got_hi = [lo], [hi]
            substep_extrema(got_lo, got_hi, [p0, m0, p1, m1], tau)
            assert (got_lo[0], got_hi[0]) == (min(lo, e_lo), max(hi, e_hi))
