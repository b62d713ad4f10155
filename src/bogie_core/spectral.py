"""Welch's cross spectral density in numpy: the estimate of scipy.signal.csd with its defaults.

Periodic Hann segments of ``nperseg`` samples, 50 % overlap, each segment's mean removed, density
scaling, one-sided (the bins between 0 and Nyquist doubled) and the mean over segments. It agrees
with ``scipy.signal.csd`` to rounding (about 1e-15 relative); importing scipy.signal costs a process
about a second.
"""

from __future__ import annotations

import numpy as np


def welch_csd(x: np.ndarray, y: np.ndarray, fs: float, nperseg: int) -> tuple[np.ndarray, np.ndarray]:
    """(f in Hz, S_xy in units of x·y/Hz): the one-sided cross spectral density conj(X)·Y of ``x`` and ``y``
    sampled at ``fs`` Hz, by Welch's method on segments of ``nperseg`` samples (see the module)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"x and y: expected two 1-D arrays of one length, got shapes {x.shape} and {y.shape}")
    if not 1 <= nperseg <= len(x):
        raise ValueError(f"nperseg = {nperseg}: expected 1 to {len(x)} (the samples)")
    overlap = nperseg // 2
    hop = nperseg - overlap
    starts = np.arange((len(x) - overlap) // hop) * hop
    window = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(nperseg) / nperseg)  # periodic Hann
    index = starts[:, None] + np.arange(nperseg)

    def spectra(s: np.ndarray) -> np.ndarray:
        seg = s[index]
        return np.fft.rfft((seg - seg.mean(axis=1, keepdims=True)) * window, axis=1)

    S = np.conj(spectra(x)) * spectra(y) / (fs * np.sum(window ** 2))
    S[:, 1:-1 if nperseg % 2 == 0 else None] *= 2
    return np.fft.rfftfreq(nperseg, 1.0 / fs), S.mean(axis=0)
