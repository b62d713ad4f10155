"""The sliding mean and the instability indicator over several axles at once (one window for all,
a column per axle) give each axle the numbers it gets alone, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import bogie_core.assessment as A

DT, F0 = 0.005, 2.3
BLOCKS = [(0, 7), (7, 1500), (1500, 1501), (1501, 4000)]


def _signals(columns: int, n: int = 4000, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """(H: n x columns, N; the distance run before each sample at a varying speed, m)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * DT
    H = np.stack([8e3 * np.sin(2 * np.pi * F0 * t + c) + 1e3 * rng.normal(size=n) for c in range(columns)], axis=1)
    return H, (50.0 + 8.0 * np.sin(0.4 * t)) * DT


def test_the_columns_of_a_sliding_mean_are_the_one_signal_means():
    H, ds = _signals(3)
    together = A.SlidingDistanceMean(2.0)
    alone = [A.SlidingDistanceMean(2.0) for _ in range(3)]
    for a, b in BLOCKS:
        means, full = together.push(H[a:b], ds[a:b])
        assert means.shape == (b - a, 3)
        for j, m in enumerate(alone):
            want, want_full = m.push(np.ascontiguousarray(H[a:b, j]), ds[a:b])
            assert means[:, j].tobytes() == want.tobytes()
            assert np.array_equal(full, want_full)
    assert together.distance == alone[0].distance
    assert together._x.shape[1:] == (3,) and len(together._x) == len(alone[0]._x)  # the same window kept


def _one_axle_indicator(H: np.ndarray, ds: np.ndarray) -> float:
    """One axle alone, in the same blocks: scipy's band-pass with its state carried, the squares'
    sliding mean over 100 m of one signal, the max of its root over the full windows."""
    sos = A.bandpass_sos(1.0 / DT, F0)
    zi = A.SCIPY_SECTIONS.steady_state(sos) * H[0]
    mean, best = A.SlidingDistanceMean(A.RMS_WINDOW_M), 0.0
    for a, b in BLOCKS:
        y, zi = A.SCIPY_SECTIONS.run(sos, H[a:b], zi)
        ms, full = mean.push(y ** 2, ds[a:b])
        rms = np.sqrt(np.maximum(ms, 0.0))
        if full.any():
            best = max(best, float(rms[full].max()))
    assert mean.distance >= A.RMS_WINDOW_M
    return best


@pytest.mark.parametrize("columns", [1, 2, 4])
def test_the_indicator_of_several_axles_is_each_axles_own(columns):
    H, ds = _signals(columns, seed=columns)
    indicator = A.InstabilityIndicator(DT, F0, columns)
    for a, b in BLOCKS:
        indicator.push(H[a:b], ds[a:b])
    got = indicator.result()
    want = [_one_axle_indicator(np.ascontiguousarray(H[:, j]), ds) for j in range(columns)]
    assert got == want
    assert len(set(got)) == columns and min(got) > 1e3  # the axles differ, each oscillates
