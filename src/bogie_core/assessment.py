"""Assessment of running behaviour from time series (MODEL.md §10), EN 14363 style.

* Track shift force ΣY = H per axle: max |H|, and the 2 m sliding mean of H
  low-pass filtered at 20 Hz (Butterworth, 4th order, causal).
* Instability indicator: the sliding rms (over 100 m) of H band-passed around
  the hunting frequency f_0 (f_0 ± 2 Hz, Butterworth, 4th order).
* Prud'homme limit (ΣY)_lim = α (10 + P_0/3) kN, P_0 the static axle load in kN.

Windows are in distance: a sample taken after the vehicle ran ds contributes
with weight ds, so a speed ramp is handled. Every filter is causal and keeps
only its state and the samples of the current window, so the streaming classes
(:class:`SlidingDistanceMean`, :class:`TrackShiftAssessor`) run over arbitrarily
long runs in bounded memory, fed block by block; the functions on whole arrays
feed them once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

#: EN 14363: low-pass of the track shift force before the 2 m sliding mean, Hz.
LOWPASS_HZ = 20.0
#: Sliding-mean window of the track shift force, m.
WINDOW_M = 2.0
#: Sliding-rms window of the instability indicator, m.
RMS_WINDOW_M = 100.0
#: Half width of the band-pass of the instability indicator, Hz.
BAND_HALF_WIDTH_HZ = 2.0
FILTER_ORDER = 4


def prudhomme_limit(P_0: float, alpha: float = 1.0) -> float:
    """Prud'homme limit α (10 + P_0/3) kN for the static axle load P_0, in N (P_0 in N)."""
    return alpha * (10.0 + P_0 / 1e3 / 3.0) * 1e3


class SlidingDistanceMean:
    """Streaming mean over the last ``window`` metres: sample k has weight ds_k (m run before it).

    ``push(x, ds)`` takes blocks (arrays of equal length) and returns the windowed
    means of the block. While less than ``window`` has been run, the mean is over
    what has been run (and :attr:`full` says from which sample on it is a full window).
    """

    def __init__(self, window: float) -> None:
        if not window > 0:
            raise ValueError(f"window = {window!r}: expected a length > 0 m")
        self.window = window
        self._x = np.zeros(0)
        self._w = np.zeros(0)
        self.distance = 0.0

    def push(self, x: np.ndarray, ds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(means, full) for the block: ``full[k]`` is True where the window was complete."""
        x, ds = np.asarray(x, dtype=float), np.asarray(ds, dtype=float)
        xs = np.concatenate([self._x, x])
        ws = np.concatenate([self._w, ds])
        cw = np.concatenate([[0.0], np.cumsum(ws)])
        cx = np.concatenate([[0.0], np.cumsum(xs * ws)])
        n_old = len(self._x)
        end = np.arange(n_old + 1, len(xs) + 1)  # cumulative index after each new sample
        # sample j covers the distance (cw[j], cw[j+1]]; the window is (P, cw[end]], P = cw[end] - window;
        # the first sample in it counts with the part of its interval inside the window
        P = cw[end] - self.window
        start = np.clip(np.searchsorted(cw, P, side="right") - 1, 0, end - 1)
        cut = np.maximum(P - cw[start], 0.0)
        weight = cw[end] - cw[start] - cut
        total = cx[end] - cx[start] - xs[start] * cut
        safe = np.where(weight > 0, weight, 1.0)
        means = np.where(weight > 0, total / safe, xs[end - 1])
        run = self.distance + np.cumsum(ds)
        full = run >= self.window * (1.0 - 1e-12)
        self.distance = float(run[-1]) if len(run) else self.distance
        keep = int(np.searchsorted(cw, cw[-1] - self.window, side="right")) - 1
        keep = max(0, min(keep, len(xs) - 1))
        self._x, self._w = xs[keep:], ws[keep:]
        return means, full


class _CausalFilter:
    """A Butterworth filter (second-order sections) that keeps its state across blocks."""

    def __init__(self, sos: np.ndarray) -> None:
        self.sos = sos
        self._zi: np.ndarray | None = None

    def push(self, x: np.ndarray) -> np.ndarray:
        if len(x) == 0:
            return x
        if self._zi is None:  # start in the steady state of the first sample
            self._zi = signal.sosfilt_zi(self.sos) * x[0]
        y, self._zi = signal.sosfilt(self.sos, x, zi=self._zi)
        return y


def lowpass_sos(fs: float, cutoff: float = LOWPASS_HZ) -> np.ndarray | None:
    """4th-order Butterworth low-pass at ``cutoff`` (Hz) for sampling rate fs (Hz); None if fs ≤ 2·cutoff."""
    if fs <= 2.0 * cutoff:
        return None
    return signal.butter(FILTER_ORDER, cutoff, btype="low", fs=fs, output="sos")


def band(f0: float, half_width: float = BAND_HALF_WIDTH_HZ) -> tuple[float, float]:
    """Pass band (Hz) of the instability indicator around f0: f0 ± half_width, the lower edge at least f0/2."""
    if not f0 > 0:
        raise ValueError(f"hunting frequency {f0!r}: expected a frequency > 0 Hz")
    return max(f0 - half_width, 0.5 * f0), f0 + half_width


def bandpass_sos(fs: float, f0: float, half_width: float = BAND_HALF_WIDTH_HZ) -> np.ndarray:
    """4th-order Butterworth band-pass around f0 (Hz) at sampling rate fs (Hz)."""
    lo, hi = band(f0, half_width)
    hi = min(hi, 0.45 * fs)
    if not lo < hi:
        raise ValueError(f"band {lo:g}-{hi:g} Hz is empty at a sampling rate of {fs:g} Hz")
    return signal.butter(FILTER_ORDER, [lo, hi], btype="band", fs=fs, output="sos")


@dataclass
class AxleAssessment:
    """Results for one axle (N): max |H|, max |ΣY_2m|, max sliding rms of the band-passed H."""

    max_abs: float
    sliding_2m_max: float
    instability_rms_max: float | None


class TrackShiftAssessor:
    """Streaming assessment of the track shift force of one axle sampled every ``dt`` (s).

    ``f0`` (Hz) is the centre of the instability band; None skips the indicator.
    Feed blocks with :meth:`push` (H in N, speed in m/s per sample).
    """

    def __init__(self, dt: float, f0: float | None = None, window: float = WINDOW_M,
                 rms_window: float = RMS_WINDOW_M) -> None:
        if not dt > 0:
            raise ValueError(f"dt = {dt!r}: expected a sampling interval > 0 s")
        self.dt = dt
        sos = lowpass_sos(1.0 / dt)
        self._low = _CausalFilter(sos) if sos is not None else None
        self._mean = SlidingDistanceMean(window)
        self._band = _CausalFilter(bandpass_sos(1.0 / dt, f0)) if f0 else None
        self._rms = SlidingDistanceMean(rms_window) if f0 else None
        self.max_abs = 0.0
        self.sliding_max = 0.0
        self._sliding_partial = 0.0
        self.rms_max = 0.0
        self._rms_partial = 0.0

    def push(self, H: np.ndarray, v: np.ndarray | float) -> None:
        """Add a block of samples: H (N) and the speed (m/s) at each sample."""
        H = np.asarray(H, dtype=float)
        if not len(H):
            return
        ds = np.broadcast_to(np.asarray(v, dtype=float) * self.dt, H.shape)
        self.max_abs = max(self.max_abs, float(np.abs(H).max()))
        low = self._low.push(H) if self._low is not None else H
        means, full = self._mean.push(low, ds)
        a = np.abs(means)
        if full.any():
            self.sliding_max = max(self.sliding_max, float(a[full].max()))
        self._sliding_partial = max(self._sliding_partial, float(a.max()))
        if self._band is not None:
            ms, full = self._rms.push(self._band.push(H) ** 2, ds)
            rms = np.sqrt(np.maximum(ms, 0.0))
            if full.any():
                self.rms_max = max(self.rms_max, float(rms[full].max()))
            self._rms_partial = max(self._rms_partial, float(rms.max()))

    def result(self) -> AxleAssessment:
        """The maxima so far (over partial windows if no window was ever complete)."""
        sliding = self.sliding_max if self._mean.distance >= self._mean.window else self._sliding_partial
        rms = None
        if self._rms is not None:
            rms = self.rms_max if self._rms.distance >= self._rms.window else self._rms_partial
        return AxleAssessment(self.max_abs, sliding, rms)


def assess_track_shift_force(H: np.ndarray, dt: float, v: np.ndarray | float,
                             f0: float | None = None) -> AxleAssessment:
    """Assessment of one axle's H (N) sampled every dt (s) at speed v (m/s, scalar or per sample)."""
    a = TrackShiftAssessor(dt, f0)
    a.push(H, v)
    return a.result()


def sliding_mean_2m(H: np.ndarray, dt: float, v: np.ndarray | float, window: float = WINDOW_M) -> np.ndarray:
    """ΣY_2m as a time series: H (N) low-passed at 20 Hz, then the sliding mean over ``window`` m."""
    H = np.asarray(H, dtype=float)
    sos = lowpass_sos(1.0 / dt)
    low = _CausalFilter(sos).push(H) if sos is not None else H
    means, _ = SlidingDistanceMean(window).push(low, np.broadcast_to(np.asarray(v, dtype=float) * dt, H.shape))
    return means


def dominant_phase(t: np.ndarray, a: np.ndarray, b: np.ndarray, f_range: tuple[float, float] = (0.3, 15.0)
                   ) -> tuple[float, float]:
    """(frequency Hz, phase of b relative to a in degrees, in (-180, 180]) at the spectral peak of a.

    The peak is searched in ``f_range``; the phase is that of the cross spectrum
    conj(A)·B at the peak (Hann window, mean removed).
    """
    t, a, b = np.asarray(t), np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    dt = float(t[1] - t[0])
    w = np.hanning(len(a))
    A = np.fft.rfft((a - a.mean()) * w)
    B = np.fft.rfft((b - b.mean()) * w)
    f = np.fft.rfftfreq(len(a), dt)
    sel = (f >= f_range[0]) & (f <= f_range[1])
    if not sel.any():
        raise ValueError(f"no spectral line in {f_range} Hz for {len(a)} samples of {dt:g} s")
    k = np.flatnonzero(sel)[int(np.argmax(np.abs(A[sel])))]
    return float(f[k]), math.degrees(float(np.angle(np.conj(A[k]) * B[k])))
