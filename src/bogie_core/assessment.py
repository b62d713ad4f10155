"""Assessment of running behaviour from time series (docs/model.md §10), EN 14363 style.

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

import functools
import math
from collections import OrderedDict, deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .discrete import augmented_matrix, step_maps
from .spectral import welch_csd

#: EN 14363: low-pass of the track shift force before the 2 m sliding mean, Hz.
LOWPASS_HZ = 20.0
#: Sliding-mean window of the track shift force, m.
WINDOW_M = 2.0
#: Sliding-rms window of the instability indicator, m.
RMS_WINDOW_M = 100.0
#: Half width of the band-pass of the instability indicator, Hz.
BAND_HALF_WIDTH_HZ = 2.0
FILTER_ORDER = 4


#: Coefficients of the normalised 4th-order Butterworth polynomial s⁴ + a₁s³ + a₂s² + a₁s + 1.
BUTTER4_A1 = math.sqrt(4.0 + 2.0 * math.sqrt(2.0))
BUTTER4_A2 = 2.0 + math.sqrt(2.0)
#: Filter maps kept per piece length (least recently used dropped first).
_MAPS_CACHE = 16


class ExactLowPass:
    """The analog 4th-order Butterworth low-pass at ``cutoff`` (Hz) of a signal given piecewise as cubic Hermites.

    State [w, ẇ, ẅ, w⃛, I]: w⁗ = ω_c⁴ (x − w) − a₁ω_c³ẇ − a₂ω_c²ẅ − a₁ω_c w⃛, İ = w, with w the
    filtered signal and I its time integral. Each piece advances by the exact map of the
    linear filter for the cubic input through (x, ẋ) at both ends (:mod:`bogie_core.discrete`),
    so the result does not depend on how the signal is cut into pieces beyond the cubic's
    own interpolation error. This is the EN 14363 low-pass of the track shift force computed
    inside the WheelRail unit (fmus/README.md, "In-step extrema").
    """

    def __init__(self, cutoff: float = LOWPASS_HZ) -> None:
        wc = 2.0 * math.pi * cutoff
        A = np.zeros((5, 5))
        A[0, 1] = A[1, 2] = A[2, 3] = 1.0
        A[3, :4] = (-wc**4, -BUTTER4_A1 * wc**3, -BUTTER4_A2 * wc**2, -BUTTER4_A1 * wc)
        A[4, 0] = 1.0
        E = np.zeros((5, 1))
        E[3, 0] = wc**4
        self._aug = augmented_matrix(A, E)
        self._maps: OrderedDict[float, tuple[np.ndarray, np.ndarray]] = OrderedDict()
        self.x = np.zeros(5)

    @property
    def augmented(self) -> np.ndarray:
        """The augmented matrix [[A, E], [0, N]] (9 × 9) the piece maps are the exponential of."""
        return self._aug

    def reset(self, x0: float) -> None:
        """Steady state for the constant input x0."""
        self.x = np.array([x0, 0.0, 0.0, 0.0, 0.0])

    @property
    def value(self) -> float:
        """The filtered signal w."""
        return float(self.x[0])

    @property
    def integral(self) -> float:
        """∫ w dt since the start (signal unit · s)."""
        return float(self.x[4])

    def maps(self, tau: float) -> tuple[np.ndarray, np.ndarray]:
        """(Φ (5 × 5), Γ (5 × 4)) of a piece of τ (s): x ← Φ x + Γ f for the cubic's Taylor coefficients f."""
        maps = self._maps.get(tau)
        if maps is None:
            maps = step_maps(self._aug, 5, tau)
            self._maps[tau] = maps
            if len(self._maps) > _MAPS_CACHE:
                self._maps.popitem(last=False)
        return maps

    def advance(self, tau: float, x0: float, d0: float, x1: float, d1: float) -> None:
        """Advance by τ (s) with the input the cubic through value x0, rate d0 at the start, x1, d1 at the end."""
        if not tau > 0.0:
            return
        Phi, Gam = self.maps(tau)
        f = np.array((x0, d0, 2.0 * (3.0 * (x1 - x0) / tau - 2.0 * d0 - d1) / tau,
                      6.0 * (2.0 * (x0 - x1) / tau + d0 + d1) / (tau * tau)))
        self.x = Phi @ self.x + Gam @ f


class DistanceWindowMean:
    """Mean over the last ``window`` m of a signal given per interval as (length d, integral ∫x ds).

    The oldest interval in the window counts with the fraction of its length inside it; while
    less than ``window`` has been run, the mean is over the distance run.
    """

    def __init__(self, window: float = WINDOW_M) -> None:
        if not window > 0:
            raise ValueError(f"window = {window!r}: expected a length > 0 m")
        self.window = window
        self._items: deque[tuple[float, float]] = deque()
        self._d = 0.0
        self._J = 0.0
        self.distance = 0.0

    @property
    def full(self) -> bool:
        """True once ``window`` m have been run."""
        return self.distance >= self.window * (1.0 - 1e-12)

    def push(self, d: float, J: float) -> None:
        """Add an interval of length d (m) with the integral J of the signal over it."""
        if not d > 0.0:
            return
        self._items.append((d, J))
        self._d += d
        self._J += J
        self.distance += d
        while len(self._items) > 1 and self._d - self._items[0][0] >= self.window:
            d0, J0 = self._items.popleft()
            self._d -= d0
            self._J -= J0

    def mean(self, fallback: float) -> float:
        """The windowed mean (``fallback`` before anything was run)."""
        if not self._items:
            return fallback
        if self._d <= self.window:
            return self._J / self._d
        d0, J0 = self._items[0]
        return (self._J - J0 * (self._d - self.window) / d0) / self.window

    def state(self) -> dict:
        """JSON-serialisable state."""
        return {"items": [list(i) for i in self._items], "d": self._d, "J": self._J, "distance": self.distance}

    def load(self, state: dict) -> None:
        """Restore :meth:`state`."""
        self._items = deque((float(a), float(b)) for a, b in state["items"])
        self._d, self._J, self.distance = float(state["d"]), float(state["J"]), float(state["distance"])


#: Distance (m) of a run on an irregular track that is its start transient (initial state, track entry),
#: not assessed: a convention of about two wavelengths of the bogie's hunting oscillation (2.00 Hz at
#: 200 km/h for λ_e = 0.15, docs/track.md §8: 27.8 m).
START_TRANSIENT_M = 50.0


def prudhomme_limit(P_0: float, alpha: float = 1.0) -> float:
    """Prud'homme limit α (10 + P_0/3) kN for the static axle load P_0, in N (P_0 in N)."""
    return alpha * (10.0 + P_0 / 1e3 / 3.0) * 1e3


class SlidingDistanceMean:
    """Streaming mean over the last ``window`` metres: sample k has weight ds_k (m run before it).

    ``push(x, ds)`` takes blocks (arrays of equal length) and returns the windowed
    means of the block. While less than ``window`` has been run, the mean is over
    what has been run (and :attr:`full` says from which sample on it is a full window).
    ``x`` may hold several signals run over the same distance, one per column (samples
    along axis 0): each column's means are those it gets alone, bit for bit (the sums
    are the same sequential cumulative sums), for one computation of the window.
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
        if len(self._x) == 0 and self._x.shape[1:] != x.shape[1:]:
            self._x = np.zeros((0, *x.shape[1:]))  # the columns of the first block
        xs = np.concatenate([self._x, x])
        ws = np.concatenate([self._w, ds])
        cw = np.concatenate([[0.0], np.cumsum(ws)])
        wide = ws if xs.ndim == 1 else ws[:, None]
        cx = np.concatenate([np.zeros((1, *xs.shape[1:])), np.cumsum(xs * wide, axis=0)])
        n_old = len(self._x)
        end = np.arange(n_old + 1, len(xs) + 1)  # cumulative index after each new sample
        # sample j covers the distance (cw[j], cw[j+1]]; the window is (P, cw[end]], P = cw[end] - window;
        # the first sample in it counts with the part of its interval inside the window
        # (cw[end] is the slice cw[n_old + 1:], and np.take picks rows faster than fancy indexing)
        cw_end = cw[n_old + 1:]
        P = cw_end - self.window
        start = np.minimum(np.maximum(np.searchsorted(cw, P, side="right") - 1, 0), end - 1)
        cw_start = np.take(cw, start)
        cut = np.maximum(P - cw_start, 0.0)
        weight = cw_end - cw_start - cut
        if xs.ndim > 1:
            cut, weight = cut[:, None], weight[:, None]
        total = cx[n_old + 1:] - np.take(cx, start, axis=0) - np.take(xs, start, axis=0) * cut
        safe = np.where(weight > 0, weight, 1.0)
        means = np.where(weight > 0, total / safe, xs[n_old:])
        run = self.distance + np.cumsum(ds)
        full = run >= self.window * (1.0 - 1e-12)
        self.distance = float(run[-1]) if len(run) else self.distance
        keep = int(np.searchsorted(cw, cw[-1] - self.window, side="right")) - 1
        keep = max(0, min(keep, len(xs) - 1))
        self._x, self._w = xs[keep:], ws[keep:]
        return means, full


class Sections:
    """Where the Butterworth second-order sections come from and how they run: scipy.signal.

    ``design`` gives ``butter(FILTER_ORDER, cutoff, btype, fs=fs, output="sos")``, ``steady_state``
    ``sosfilt_zi(sos)`` and ``run`` ``sosfilt(sos, x, zi=zi)`` (y and the final state). Another source
    (stored designs, a compiled ``run``) must give the same floats bit for bit.
    """

    def design(self, cutoff: float | tuple[float, float], btype: str, fs: float) -> np.ndarray:
        """The sections (a fresh array the caller owns) of the filter at ``cutoff`` (Hz) and rate ``fs`` (Hz)."""
        return _butter_sos(cutoff, btype, fs).copy()

    def steady_state(self, sos: np.ndarray) -> np.ndarray:
        """The sections' state (sections, 2) in the steady state of a unit input (read-only)."""
        return _steady_state(sos.tobytes(), sos.shape)

    def run(self, sos: np.ndarray, x: np.ndarray, zi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(the filtered ``x``, the final state) from the state ``zi``."""
        from scipy import signal  # imported where a filter runs: it costs a second of start-up

        return signal.sosfilt(sos, x, zi=zi)


#: the default source of the sections
SCIPY_SECTIONS = Sections()


class _CausalFilter:
    """A Butterworth filter (second-order sections) that keeps its state across blocks."""

    def __init__(self, sos: np.ndarray, sections: Sections = SCIPY_SECTIONS) -> None:
        self.sos = sos
        self._sections = sections
        self._zi: np.ndarray | None = None

    def push(self, x: np.ndarray) -> np.ndarray:
        if len(x) == 0:
            return x
        if self._zi is None:  # start in the steady state of the first sample
            self._zi = self._sections.steady_state(self.sos) * x[0]
        y, self._zi = self._sections.run(self.sos, x, self._zi)
        return y


@functools.lru_cache(maxsize=64)
def _steady_state(sos: bytes, shape: tuple[int, int]) -> np.ndarray:
    """``signal.sosfilt_zi`` of the sections with these float64 bytes, kept per filter (a sweep's
    points start the same filters; scipy takes milliseconds for each). Read-only: callers scale it."""
    from scipy import signal

    zi = signal.sosfilt_zi(np.frombuffer(sos, dtype=np.float64).reshape(shape))
    zi.flags.writeable = False
    return zi


@functools.lru_cache(maxsize=64)
def _butter_sos(cutoff: float | tuple[float, float], btype: str, fs: float) -> np.ndarray:
    """``signal.butter`` of FILTER_ORDER as second-order sections, kept per arguments (every run
    of a sweep builds the same filters; scipy takes milliseconds for each). Callers get copies."""
    from scipy import signal

    return signal.butter(FILTER_ORDER, list(cutoff) if isinstance(cutoff, tuple) else cutoff, btype=btype, fs=fs,
                         output="sos")


def lowpass_sos(fs: float, cutoff: float = LOWPASS_HZ, sections: Sections = SCIPY_SECTIONS) -> np.ndarray | None:
    """4th-order Butterworth low-pass at ``cutoff`` (Hz) for sampling rate fs (Hz); None if fs ≤ 2·cutoff."""
    if fs <= 2.0 * cutoff:
        return None
    return sections.design(cutoff, "low", fs)


def band(f0: float, half_width: float = BAND_HALF_WIDTH_HZ) -> tuple[float, float]:
    """Pass band (Hz) of the instability indicator around f0: f0 ± half_width, the lower edge at least f0/2."""
    if not f0 > 0:
        raise ValueError(f"hunting frequency {f0!r}: expected a frequency > 0 Hz")
    return max(f0 - half_width, 0.5 * f0), f0 + half_width


def bandpass_sos(fs: float, f0: float, half_width: float = BAND_HALF_WIDTH_HZ,
                 sections: Sections = SCIPY_SECTIONS) -> np.ndarray:
    """4th-order Butterworth band-pass around f0 (Hz) at sampling rate fs (Hz)."""
    lo, hi = band(f0, half_width)
    hi = min(hi, 0.45 * fs)
    if not lo < hi:
        raise ValueError(f"band {lo:g}-{hi:g} Hz is empty at a sampling rate of {fs:g} Hz")
    return sections.design((lo, hi), "band", fs)


@dataclass
class AxleAssessment:
    """Results for one axle (N): max |H|, max |ΣY_2m|, max sliding rms of the band-passed H."""

    max_abs: float
    sliding_2m_max: float
    instability_rms_max: float | None


class InstabilityIndicator:
    """Streaming instability indicator of ``columns`` axles sampled every ``dt`` (s) together: each
    axle's H band-passed around ``f0`` (Hz, :func:`bandpass_sos`), its sliding rms over
    ``rms_window`` m, and the maximum of that (over partial windows while none was complete).

    The axles run the same distance, so the window is computed once for all of them (one
    :class:`SlidingDistanceMean` over a column per axle); each axle's numbers are those it gets
    alone, bit for bit.
    """

    def __init__(self, dt: float, f0: float, columns: int = 1, rms_window: float = RMS_WINDOW_M,
                 sections: Sections = SCIPY_SECTIONS) -> None:
        sos = bandpass_sos(1.0 / dt, f0, sections=sections)
        self._bands = [_CausalFilter(sos.copy(), sections) for _ in range(columns)]
        self._rms = SlidingDistanceMean(rms_window)
        self._full_max = [0.0] * columns
        self._partial_max = [0.0] * columns

    def push(self, H: np.ndarray, ds: np.ndarray) -> None:
        """Add a block: H (N; samples x columns) and the distance run before each sample (m)."""
        if not len(H):
            return
        banded = np.empty(H.shape)
        for j, band_filter in enumerate(self._bands):
            banded[:, j] = band_filter.push(H[:, j])
        ms, full = self._rms.push(banded ** 2, ds)
        rms = np.sqrt(np.maximum(ms, 0.0))
        any_full = full.any()
        for j in range(len(self._bands)):
            column = rms[:, j]
            if any_full:
                self._full_max[j] = max(self._full_max[j], float(column[full].max()))
            self._partial_max[j] = max(self._partial_max[j], float(column.max()))

    def result(self) -> list[float]:
        """Each axle's max sliding rms (N), over partial windows if no window was ever complete."""
        return list(self._full_max if self._rms.distance >= self._rms.window else self._partial_max)


class TrackShiftAssessor:
    """Streaming assessment of the track shift force of one axle sampled every ``dt`` (s).

    ``f0`` (Hz) is the centre of the instability band; None skips the indicator. ``sections``
    designs and runs the filters (scipy.signal by default).
    Feed blocks with :meth:`push` (H in N, speed in m/s per sample). ``maxima`` False: the caller
    has max |H| and the 2 m mean's maximum from elsewhere (the units' in-step extrema), and only the
    instability indicator is computed; :meth:`result` then gives NaN for those two.
    """

    def __init__(self, dt: float, f0: float | None = None, window: float = WINDOW_M,
                 rms_window: float = RMS_WINDOW_M, sections: Sections = SCIPY_SECTIONS,
                 maxima: bool = True) -> None:
        if not dt > 0:
            raise ValueError(f"dt = {dt!r}: expected a sampling interval > 0 s")
        self.dt = dt
        self.maxima = maxima
        sos = lowpass_sos(1.0 / dt, sections=sections) if maxima else None
        self._low = _CausalFilter(sos, sections) if sos is not None else None
        self._mean = SlidingDistanceMean(window)
        self._indicator = InstabilityIndicator(dt, f0, 1, rms_window, sections) if f0 else None
        self.max_abs = 0.0
        self.sliding_max = 0.0
        self._sliding_partial = 0.0

    def push(self, H: np.ndarray, v: np.ndarray | float) -> None:
        """Add a block of samples: H (N) and the speed (m/s) at each sample."""
        H = np.asarray(H, dtype=float)
        if not len(H):
            return
        ds = np.broadcast_to(np.asarray(v, dtype=float) * self.dt, H.shape)
        if self.maxima:
            self.max_abs = max(self.max_abs, float(np.abs(H).max()))
            low = self._low.push(H) if self._low is not None else H
            means, full = self._mean.push(low, ds)
            a = np.abs(means)
            if full.any():
                self.sliding_max = max(self.sliding_max, float(a[full].max()))
            self._sliding_partial = max(self._sliding_partial, float(a.max()))
        if self._indicator is not None:
            self._indicator.push(H[:, None], ds)

    def result(self) -> AxleAssessment:
        """The maxima so far (over partial windows if no window was ever complete)."""
        sliding = self.sliding_max if self._mean.distance >= self._mean.window else self._sliding_partial
        rms = self._indicator.result()[0] if self._indicator is not None else None
        if not self.maxima:
            return AxleAssessment(math.nan, math.nan, rms)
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


def cross_phase(dt: float, a: np.ndarray, b: np.ndarray, band_hz: tuple[float, float],
                segment_s: float = 4.0) -> tuple[float, float]:
    """(frequency Hz, phase of b relative to a in degrees, (-180, 180]) at the peak of the cross spectrum.

    Welch cross-spectral density (Hann segments of ``segment_s``, 50 % overlap) of
    signals sampled every dt (s); the peak of |S_ab| is searched in ``band_hz``.
    A positive phase means b leads a.
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    nper = min(len(a), max(16, round(segment_s / dt)))
    f, S = welch_csd(a, b, 1.0 / dt, nper)
    sel = (f >= band_hz[0]) & (f <= band_hz[1])
    if not sel.any():
        raise ValueError(f"no spectral line in {band_hz} Hz for {len(a)} samples of {dt:g} s")
    k = np.flatnonzero(sel)[int(np.argmax(np.abs(S[sel])))]
    # the cross spectrum is conj(A)·B: its angle is the phase of b relative to a
    return float(f[k]), math.degrees(float(np.angle(S[k])))


# -- nonlinear critical speed (docs/model.md §10) --------------------------------------------------
def sliding_amplitude(y: np.ndarray, window: int) -> np.ndarray:
    """max |y| over the last ``window`` samples (fewer at the start): the oscillation amplitude."""
    y = np.abs(np.asarray(y, dtype=float))
    if window <= 1:
        return y
    return trailing_max(y, window)


def trailing_max(y: np.ndarray, window: int) -> np.ndarray:
    """max of ``y`` over the last ``window`` samples (fewer at the start), in O(n): the running maxima
    within blocks of ``window`` samples, forwards and backwards, give every window's maximum as the
    larger of two (van Herk / Gil–Werman). Equal to scipy.ndimage.maximum_filter1d with a trailing
    window (``mode="nearest"``, ``origin=(window - 1) // 2``)."""
    y = np.asarray(y, dtype=float)
    if window <= 1 or len(y) == 0:
        return y.copy()
    n = len(y)
    padded = np.concatenate([np.full(window - 1, y[0]), y])  # the window at i covers padded[i:i + window]
    blocks = -(-len(padded) // window)
    grid = np.concatenate([padded, np.full(blocks * window - len(padded), -np.inf)]).reshape(blocks, window)
    ahead = np.maximum.accumulate(grid, axis=1).ravel()  # max from the block's start to here
    behind = np.maximum.accumulate(grid[:, ::-1], axis=1)[:, ::-1].ravel()  # max from here to the block's end
    return np.maximum(behind[:n], ahead[window - 1:window - 1 + n])


def ramp_down_critical_speed(t: np.ndarray, v: np.ndarray, amplitude: np.ndarray, threshold: float,
                             t_from: float) -> float | None:
    """Speed (as ``v``) at the first time t ≥ ``t_from`` at which ``amplitude`` falls below ``threshold``.

    Ramp-down method: the vehicle starts on a limit cycle and the speed is lowered
    slowly; the oscillation dies where its amplitude drops below the threshold.
    None if it never does.
    """
    sel = np.flatnonzero((np.asarray(t) >= t_from) & (np.asarray(amplitude) < threshold))
    return float(v[sel[0]]) if len(sel) else None


def is_decaying(t: np.ndarray, amplitude: np.ndarray, early: tuple[float, float], late: float,
                ratio: float = 0.9) -> bool:
    """True if the amplitude over the last ``late`` s is below ``ratio`` times that over ``early`` (s)."""
    t, a = np.asarray(t), np.asarray(amplitude)
    a_early = a[(t >= early[0]) & (t <= early[1])].max()
    a_late = a[t >= t[-1] - late].max()
    return bool(a_late < ratio * a_early)


def bisect_speed(stable: Callable[[float], bool], lo: float, hi: float, tol: float
                 ) -> tuple[float | None, list[tuple[float, bool]]]:
    """Lowest unstable speed between ``lo`` (expected stable) and ``hi`` (expected unstable) to ``tol``.

    Returns (the midpoint of the final bracket, or None if the bracket ends do not
    behave as expected; the (speed, stable) history).
    """
    history = []
    for v in (lo, hi):
        history.append((v, stable(v)))
    if not history[0][1] or history[1][1]:
        return None, history
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        s = stable(mid)
        history.append((mid, s))
        if s:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi), history
