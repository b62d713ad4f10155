"""Assessment functions (docs/model.md §10) against brute-force and analytic references."""

import math

import numpy as np
import pytest
from scipy import signal

from bogie_core import assessment as A


def brute_sliding_mean(x, ds, window):
    """Exact distance-weighted mean of the piecewise-constant signal over the last ``window`` m."""
    edges = np.concatenate([[0.0], np.cumsum(ds)])
    out = []
    for k in range(len(x)):
        hi, lo = edges[k + 1], max(edges[k + 1] - window, 0.0)
        w = np.clip(np.minimum(edges[1:k + 2], hi) - np.maximum(edges[:k + 1], lo), 0, None)
        out.append(float(w @ x[:k + 1] / w.sum()))
    return np.array(out)


def test_prudhomme_limit():
    # α (10 + P_0/3) kN with P_0 in kN: 21 t axle load, α = 1
    assert A.prudhomme_limit(206.01e3) == pytest.approx((10 + 206.01 / 3) * 1e3)
    assert A.prudhomme_limit(100e3, alpha=0.85) == pytest.approx(0.85 * (10 + 100 / 3) * 1e3)


def test_sliding_mean_in_blocks_matches_brute_force_with_varying_speed():
    rng = np.random.default_rng(1)
    x = rng.normal(size=600)
    ds = rng.uniform(0.05, 0.4, size=600)  # a varying speed
    ref = brute_sliding_mean(x, ds, 2.0)
    m = A.SlidingDistanceMean(2.0)
    parts = [m.push(x[a:b], ds[a:b])[0] for a, b in ((0, 7), (7, 250), (250, 251), (251, 600))]
    assert np.allclose(np.concatenate(parts), ref, rtol=0, atol=1e-12)
    assert len(m._x) <= int(2.0 / 0.05) + 2  # bounded memory: only the current window is kept


def test_two_metre_mean_removes_a_wave_of_two_metres_and_keeps_the_mean():
    v, dt = 50.0, 0.001
    t = np.arange(0, 2.0, dt)
    H = 5e3 + 3e3 * np.sin(2 * np.pi * (v / 2.0) * t)  # 25 Hz: wavelength 2 m at 50 m/s
    sm = A.sliding_mean_2m(H, dt, v)
    tail = sm[len(t) // 2:]
    # the 20 Hz low-pass and the 2 m mean both remove the 2 m wave
    assert np.abs(tail - 5e3).max() < 0.01 * 3e3


def test_lowpass_is_20_hz():
    sos = A.lowpass_sos(200.0)
    _, h = signal.sosfreqz(sos, worN=[5.0, 20.0, 60.0], fs=200.0)
    gain = np.abs(h)
    assert gain[0] == pytest.approx(1.0, abs=0.01)
    assert gain[1] == pytest.approx(1 / math.sqrt(2), rel=1e-3)
    assert gain[2] < 0.02
    assert A.lowpass_sos(30.0) is None


def test_instability_indicator_of_a_sinusoid_at_the_hunting_frequency():
    v, dt, f0, amp = 55.0, 0.005, 2.2, 10e3
    t = np.arange(0, 20.0, dt)
    H = amp * np.sin(2 * np.pi * f0 * t) + 2e3 * np.sin(2 * np.pi * 15.0 * t)  # 15 Hz is outside the band
    res = A.assess_track_shift_force(H, dt, v, f0)
    assert res.instability_rms_max == pytest.approx(amp / math.sqrt(2), rel=0.03)
    assert res.max_abs == pytest.approx(np.abs(H).max())
    # streaming in blocks gives the same numbers
    s = A.TrackShiftAssessor(dt, f0)
    for k in range(0, len(H), 333):
        s.push(H[k:k + 333], v)
    r2 = s.result()
    assert r2.instability_rms_max == pytest.approx(res.instability_rms_max, rel=1e-12)
    assert r2.sliding_2m_max == pytest.approx(res.sliding_2m_max, rel=1e-12)


def test_indicator_alone_equals_the_full_assessment_bit_for_bit():
    """Without its maxima (a caller with the units' in-step extrema) the assessor gives the same
    instability indicator, bit for bit, at a varying speed and in blocks; its maxima are NaN."""
    dt, f0 = 0.005, 2.0
    t = np.arange(0, 12.0, dt)
    rng = np.random.default_rng(5)
    H = 8e3 * np.sin(2 * np.pi * f0 * t) + 1e3 * rng.normal(size=t.size)
    v = 50.0 + 5.0 * np.sin(0.3 * t)
    full, alone = A.TrackShiftAssessor(dt, f0), A.TrackShiftAssessor(dt, f0, maxima=False)
    for k in range(0, len(H), 700):
        full.push(H[k:k + 700], v[k:k + 700])
        alone.push(H[k:k + 700], v[k:k + 700])
    a, b = full.result(), alone.result()
    assert b.instability_rms_max == a.instability_rms_max
    assert a.instability_rms_max > 1e3
    assert math.isnan(b.max_abs) and math.isnan(b.sliding_2m_max)


def test_cross_phase():
    dt = 0.01
    t = np.arange(0, 30, dt)
    rng = np.random.default_rng(2)
    a = np.sin(2 * np.pi * 2.0 * t) + 0.2 * rng.normal(size=t.size)
    b = 0.5 * np.sin(2 * np.pi * 2.0 * t + 1.2) + 3 * np.sin(2 * np.pi * 7.0 * t)  # 7 Hz is outside the band
    f, ph = A.cross_phase(dt, a, b, (1.0, 4.0))
    assert f == pytest.approx(2.0, abs=0.25)
    assert ph == pytest.approx(math.degrees(1.2), abs=3.0)
    _, ph_back = A.cross_phase(dt, b, a, (1.0, 4.0))
    assert ph_back == pytest.approx(-ph, abs=1e-9)


def test_filters_started_again_equal_scipy_from_the_steady_state_of_their_first_sample():
    """Each filter's initial state is kept per filter: filters of the same shape but other
    coefficients, and the same filter started again, each equal scipy's own start, bit for bit."""
    x = np.sin(np.linspace(0.0, 40.0, 500)) + 0.3
    for fs in (200.0, 500.0, 200.0, 1000.0):
        sos = A.lowpass_sos(fs)
        got = A._CausalFilter(sos).push(x)
        want, _ = signal.sosfilt(sos, x, zi=signal.sosfilt_zi(sos) * x[0])
        assert np.array_equal(got, want), fs
    sos = A.lowpass_sos(200.0)
    f = A._CausalFilter(sos)
    blocks = np.concatenate([f.push(x[:137]), f.push(x[137:])])
    assert np.array_equal(blocks, signal.sosfilt(sos, x, zi=signal.sosfilt_zi(sos) * x[0])[0])
