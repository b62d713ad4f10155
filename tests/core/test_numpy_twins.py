"""The numpy twins of scipy routines that the reproduce stages use, against scipy itself: Brent's method
(bit for bit), Welch's cross spectral density (to 1e-12 relative), the trailing sliding maximum and
Spearman's rank correlation (exactly)."""

import math

import numpy as np
import pytest
from scipy import optimize, signal, stats
from scipy.ndimage import maximum_filter1d

from bogie_core.assessment import cross_phase, sliding_amplitude, trailing_max
from bogie_core.irregularity import welch_psd
from bogie_core.roots import brentq
from bogie_core.spectral import welch_csd
from bogie_cosim.analysis.rank_correlation import average_ranks, spearman


def _functions(rng: np.random.Generator, count: int):
    """(f, a, b) with a sign change on [a, b]: polynomials with a sine, some steep, some flat."""
    found = 0
    while found < count:
        c = rng.normal(size=int(rng.integers(2, 7))) * 10.0 ** rng.uniform(-3, 3)
        def f(x, c=c):
            return float(np.polyval(c, x)) + math.sin(3 * x) * c[0]
        a, b = sorted(rng.uniform(-3, 3, 2))
        if np.sign(f(a)) != np.sign(f(b)):
            found += 1
            yield f, a, b


def test_brentq_finds_scipys_root_bit_for_bit():
    rng = np.random.default_rng(0)
    for f, a, b in _functions(rng, 400):
        xtol = 10.0 ** rng.uniform(-14, -2)
        assert brentq(f, a, b, xtol=xtol) == optimize.brentq(f, a, b, xtol=xtol)
        assert brentq(f, b, a, xtol=xtol) == optimize.brentq(f, b, a, xtol=xtol)


def test_brentq_ends_and_errors_as_scipy():
    assert brentq(lambda x: x - 1.0, 1.0, 2.0) == 1.0  # a root at an end is returned as it is
    with pytest.raises(ValueError, match="different signs"):
        brentq(lambda x: x * x + 1.0, -1.0, 1.0)
    with pytest.raises(ValueError, match="NaN"):
        brentq(lambda x: math.nan if x > 0.5 else x - 0.7, 0.0, 1.0)
    with pytest.raises(RuntimeError, match="no convergence"):
        brentq(lambda x: x ** 7 - 2.0, 0.0, 3.0, maxiter=3)
    with pytest.raises(RuntimeError):  # scipy gives up there too
        optimize.brentq(lambda x: x ** 7 - 2.0, 0.0, 3.0, maxiter=3)


@pytest.mark.parametrize("n, nperseg, fs", [(1000, 256, 200.0), (4001, 400, 500.0), (999, 333, 1.0),
                                            (517, 517, 3.0), (1200, 17, 10.0)])
def test_welch_csd_is_scipys_csd(n, nperseg, fs):
    rng = np.random.default_rng(n)
    x = rng.normal(size=n).cumsum() + 3.0
    y = np.roll(x, 5) + rng.normal(size=n)
    f_ref, S_ref = signal.csd(x, y, fs=fs, nperseg=nperseg, detrend="constant")
    f, S = welch_csd(x, y, fs, nperseg)
    np.testing.assert_array_equal(f, f_ref)
    assert S.shape == S_ref.shape
    assert np.max(np.abs(S - S_ref)) <= 1e-12 * np.max(np.abs(S_ref))


def test_welch_psd_is_scipys_welch():
    s = np.arange(5000) * 0.25
    y = np.random.default_rng(7).normal(size=s.size).cumsum() * 1e-4
    omega, S = welch_psd(s, y)
    f_ref, G_ref = signal.welch(y, fs=4.0, window="hann", nperseg=1600, detrend="constant")
    np.testing.assert_array_equal(omega, 2 * math.pi * f_ref)
    assert np.max(np.abs(S - G_ref / (2 * math.pi))) <= 1e-12 * np.max(G_ref / (2 * math.pi))


def test_cross_phase_of_a_delayed_sine():
    """b lags a by a quarter period: -90 deg at the sine's frequency (independent of any estimator)."""
    dt, f0 = 0.01, 2.5
    t = np.arange(4000) * dt
    a, b = np.sin(2 * math.pi * f0 * t), np.sin(2 * math.pi * f0 * t - math.pi / 2)
    f, phase = cross_phase(dt, a, b, (1.0, 5.0))
    assert f == pytest.approx(f0, abs=0.25)
    assert phase == pytest.approx(-90.0, abs=0.5)


def test_trailing_max_is_scipys_shifted_maximum_filter():
    rng = np.random.default_rng(2)
    for _ in range(600):
        n, window = int(rng.integers(1, 300)), int(rng.integers(1, 60))
        y = np.round(rng.normal(size=n), int(rng.integers(0, 3)))  # ties too
        ref = maximum_filter1d(y, size=window, mode="nearest", origin=(window - 1) // 2)
        np.testing.assert_array_equal(trailing_max(y, window), ref)
    y = rng.normal(size=50)
    np.testing.assert_array_equal(sliding_amplitude(y, 7), [np.abs(y[max(0, i - 6):i + 1]).max() for i in range(50)])


def test_spearman_is_scipys_statistic_exactly():
    rng = np.random.default_rng(3)
    for _ in range(600):
        n = int(rng.integers(3, 40))
        x = np.round(rng.normal(size=n), int(rng.integers(0, 3)))
        y = np.round(x * rng.normal() + rng.normal(size=n), int(rng.integers(0, 3)))
        ref = float(stats.spearmanr(x, y).statistic)
        assert spearman(x, y) == ref or (math.isnan(ref) and math.isnan(spearman(x, y)))


def test_average_ranks_share_ties_and_degenerate_input_is_nan():
    np.testing.assert_array_equal(average_ranks([3.0, 1.0, 3.0, 2.0, 3.0]), [4.0, 1.0, 4.0, 2.0, 4.0])
    assert math.isnan(spearman([1.0, 1.0, 1.0], [1.0, 2.0, 3.0]))
    assert math.isnan(spearman([1.0, math.nan, 2.0], [1.0, 2.0, 3.0]))
    assert spearman([1.0, 2.0, 3.0, 4.0], [10.0, 9.0, 2.0, 1.0]) == -1.0
