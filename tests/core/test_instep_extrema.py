"""In-step extrema, the exact 20 Hz low-pass and the 2 m window of the units (fmus/README.md, "In-step extrema")."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import signal

from bogie_core.assessment import DistanceWindowMean, ExactLowPass
from bogie_core.irregularity import generated_track
from bogie_core.parameters import BogieParams, ModalDrive
from bogie_core.partition import hermite_extrema
from bogie_core.units import DriveUnitModel, FrameUnit, WheelsetUnit

P = BogieParams()
V = 55.6
TRACK = generated_track("DB-high", 1, 200.0)


def run_wheelset(h: float, stop: float, **kw) -> tuple[WheelsetUnit, dict[str, np.ndarray]]:
    """A wheelset on the DB-high track with the frame held: every output at every step."""
    unit = WheelsetUnit(P, P.b, TRACK, **kw)
    ports = [V] + [0.0] * 8
    rows = [unit.start(ports).copy()]
    for _ in range(round(stop / h)):
        rows.append(unit.step(ports, h).copy())
    data = np.array(rows)
    return unit, {name: data[:, k] for k, name in enumerate(unit.OUTPUTS)}


@pytest.fixture(scope="module")
def dense():
    """The same run at 0.1 ms: its samples are the signal to 1e-4 of its peaks."""
    return run_wheelset(1e-4, 2.0)[1]


def test_hermite_extrema_of_a_cubic_are_exact():
    # p(t) = t^3 - t on [0, 2]: minimum -2/(3 sqrt 3) at t = 1/sqrt 3, maximum 6 at t = 2
    lo, hi = hermite_extrema(0.0, -1.0, 6.0, 11.0, 2.0)
    assert lo == pytest.approx(-2.0 / (3.0 * math.sqrt(3.0)), rel=1e-12)
    assert hi == pytest.approx(6.0, rel=1e-12)


@pytest.mark.parametrize("h", [2e-3, 5e-3, 10e-3])
def test_step_extrema_find_the_peaks_between_the_samples(dense, h):
    unit, out = run_wheelset(h, 2.0)
    assert unit.substeps(V, h) == math.ceil(h / (1.0 / (8 * V)) - 1e-9)
    for name in ("H", "y", "y_r"):
        peak = np.abs(dense[name]).max()
        found = max(np.abs(out[f"{name}_max"]).max(), np.abs(out[f"{name}_min"]).max())
        assert found == pytest.approx(peak, rel=2e-4), name
        # and the extremes bracket the value at every step end
        assert np.all(out[f"{name}_min"] <= out[name] + 1e-12 * peak)
        assert np.all(out[f"{name}_max"] >= out[name] - 1e-12 * peak)
    # the samples alone miss the peaks of H by more than the tolerance at 5 and 10 ms
    if h >= 5e-3:
        assert np.abs(out["H"]).max() < (1 - 5e-3) * np.abs(dense["H"]).max()


def test_window_mean_does_not_move_with_the_step(dense):
    ref = max(np.abs(dense["H_2m_max"][1:]).max(), np.abs(dense["H_2m_min"][1:]).max())
    for h in (2e-3, 10e-3):
        _, out = run_wheelset(h, 2.0)
        found = max(np.abs(out["H_2m_max"][1:]).max(), np.abs(out["H_2m_min"][1:]).max())
        assert found == pytest.approx(ref, rel=2e-3), h


def test_lowpass_matches_the_analog_butterworth():
    """ExactLowPass on a signal given by values and rates against scipy's analog filter (lsim)."""
    t = np.linspace(0.0, 0.5, 5001)
    x = np.sin(2 * np.pi * 7.0 * t) + 0.5 * np.sin(2 * np.pi * 45.0 * t + 0.3) + 1.0
    dx = 2 * np.pi * 7.0 * np.cos(2 * np.pi * 7.0 * t) + 0.5 * 2 * np.pi * 45.0 * np.cos(2 * np.pi * 45.0 * t + 0.3)
    b, a = signal.butter(4, 2 * np.pi * 20.0, analog=True)
    sys = signal.lti(b, a)
    # lsim from the steady state of x(0): start the reference with x(0) held long before
    t_pre = np.linspace(-2.0, 0.0, 20001)
    _, _, state = signal.lsim(sys, np.full_like(t_pre, x[0]), t_pre - t_pre[0])
    _, ref, _ = signal.lsim(sys, x, t, X0=state[-1])
    f = ExactLowPass()
    f.reset(x[0])
    got = [f.value]
    for k in range(0, len(t) - 1, 10):  # pieces of 1 ms: 22 per period of the 45 Hz part
        f.advance(t[k + 10] - t[k], x[k], dx[k], x[k + 10], dx[k + 10])
        got.append(f.value)
    assert np.abs(np.array(got) - ref[::10]).max() <= 1e-4 * np.abs(ref).max()
    # the integral state is the integral of the output
    assert f.integral == pytest.approx(np.trapezoid(ref, t), rel=1e-5)


def test_distance_window_mean_is_the_mean_over_the_last_window():
    rng = np.random.default_rng(3)
    d = rng.uniform(0.01, 0.3, 400)
    x = rng.normal(size=400)  # constant value on each interval
    w = DistanceWindowMean(2.0)
    s_end = np.cumsum(d)
    for k in range(400):
        w.push(d[k], x[k] * d[k])
        s = s_end[k]
        lo = max(0.0, s - 2.0)
        starts = s_end - d
        overlap = np.clip(np.minimum(s_end[:k + 1], s) - np.maximum(starts[:k + 1], lo), 0.0, None)
        expected = float(overlap @ x[:k + 1]) / (s - lo)
        assert w.mean(0.0) == pytest.approx(expected, rel=1e-9, abs=1e-12)
    assert w.full


def test_frame_and_drive_extremes_bracket_their_outputs():
    frame = FrameUnit(P)
    drive = DriveUnitModel(ModalDrive(), P.b)
    for unit, name in ((frame, "y"), (frame, "psi"), (drive, "y_rel")):
        ports = np.zeros(len(unit.INPUTS))
        out = dict(zip(unit.OUTPUTS, unit.start(ports)))
        assert out[f"{name}_max"] == out[f"{name}_min"] == out[name]
    # a drive excited by a frame oscillating at 8 Hz, at 10 ms steps; the reference steps a copy
    # 100 times per step with the same input polynomials re-expanded (the exact solution, densely)
    omega, h, n = 2 * np.pi * 8.0, 1e-2, 100
    coarse, fine = DriveUnitModel(ModalDrive(), P.b), DriveUnitModel(ModalDrive(), P.b)
    coarse.start(np.zeros(9))
    fine.start(np.zeros(9))
    found = dense_peak = 0.0
    for k in range(100):
        t = k * h
        ports = np.zeros(9)
        ports[:3] = 1e-3 * np.sin(omega * t), 1e-3 * omega * np.cos(omega * t), -1e-3 * omega**2 * np.sin(omega * t)
        out = dict(zip(coarse.OUTPUTS, coarse.step(ports, h)))
        found = max(found, abs(out["y_rel_max"]), abs(out["y_rel_min"]))
        for j in range(n):
            tau = j * h / n
            shifted = ports.copy()
            shifted[0] = ports[0] + tau * (ports[1] + 0.5 * tau * ports[2])
            shifted[1] = ports[1] + tau * ports[2]
            o = dict(zip(fine.OUTPUTS, fine.step(shifted, h / n)))
            dense_peak = max(dense_peak, abs(o["y_rel"]))
    assert found == pytest.approx(dense_peak, rel=1e-4)


def test_state_round_trip_keeps_the_filter_and_window():
    unit, _ = run_wheelset(5e-3, 0.3)
    state = unit.state_dict()
    ports = [V] + [0.0] * 8
    a = [unit.step(ports, 5e-3).copy() for _ in range(20)]
    unit.load_state(state)
    b = [unit.step(ports, 5e-3).copy() for _ in range(20)]
    assert np.array_equal(np.array(a), np.array(b))
