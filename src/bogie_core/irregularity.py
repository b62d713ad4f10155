"""Track alignment irregularity (docs/model.md §9): target spectra and deterministic samples.

Spectra are one-sided PSDs S(Ω) in m²/(rad/m) of the alignment, Ω in rad/m, so that
σ² = ∫ S dΩ:

* FRA / AAR classes 1–6 (Garg & Dukkipati form)
  S = k A_a Ω_c² / (Ω² (Ω² + Ω_c²)), k = 0.25, Ω_c = 0.8245 rad/m, A_a in cm²·rad/m;
* German / ERRI B176 ("DB") low and high disturbance
  S = A_a Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)), Ω_c = 0.8246, Ω_r = 0.0206 rad/m, A_a in m·rad.

A sample over a wavelength band is a sum of cosines
y_t(s) = Σ a_k cos(Ω_k s + φ_k) on the uniform frequency grid Ω_k = k ΔΩ, ΔΩ = 2π/L
(L the sample length), with phases φ_k uniform in [0, 2π) from a seeded generator
and amplitudes a_k = sqrt(2 P_k), P_k = ∫ S dΩ over the part of the band in bin k
(→ sqrt(2 S(Ω_k) ΔΩ) of docs/model.md §9 as ΔΩ → 0, and exact in variance: the sample's
mean square is ∫ S dΩ over the band). The sum is evaluated at once on a uniform
distance grid by an inverse real FFT, which is the same sum of cosines.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass

import numpy as np

from .spectral import welch_csd
from .track import SampledTrack, Track, read_track_csv

#: FRA/AAR alignment roughness A_a per class, cm²·rad/m (Garg & Dukkipati 1984, Table 2.5, after the
#: FRA track geometry data; classes 4–6 as in docs/model.md §9). See docs/track.md.
FRA_ALIGNMENT_A = {1: 3.3634, 2: 1.2107, 3: 0.4128, 4: 0.3027, 5: 0.0762, 6: 0.0339}
FRA_K = 0.25
FRA_OMEGA_C = 0.8245  # rad/m
#: ERRI B176 alignment: A_a (m·rad) for low and high disturbance, Ω_c, Ω_r in rad/m.
DB_ALIGNMENT_A = {"low": 2.119e-7, "high": 6.125e-7}
DB_OMEGA_C = 0.8246
DB_OMEGA_R = 0.0206

#: Default wavelength band of a sample, m (docs/model.md §9 assumption).
WAVELENGTH_MIN = 1.0
WAVELENGTH_MAX = 80.0
#: Default length of the raised-cosine fade at both ends of a generated track, m.
TAPER = 10.0


@dataclass(frozen=True)
class Spectrum:
    """A target alignment PSD: FRA form (``omega_r`` = 0) or DB form (``omega_r`` > 0).

    ``A`` is the numerator constant in SI: k·A_a·1e-4 m²·rad/m (FRA) or A_a m·rad (DB).
    """

    name: str
    A: float
    omega_c: float
    omega_r: float = 0.0

    def psd(self, omega: np.ndarray | float) -> np.ndarray:
        """S(Ω), m²/(rad/m), for Ω (rad/m) > 0."""
        w2 = np.asarray(omega, dtype=float) ** 2
        return self.A * self.omega_c**2 / ((w2 + self.omega_r**2) * (w2 + self.omega_c**2))

    def _primitive(self, omega: np.ndarray) -> np.ndarray:
        """An antiderivative of S (partial fractions)."""
        wc, wr = self.omega_c, self.omega_r
        if wr == 0.0:
            return self.A * (-1.0 / omega - np.arctan(omega / wc) / wc)
        return self.A * wc**2 / (wc**2 - wr**2) * (np.arctan(omega / wr) / wr - np.arctan(omega / wc) / wc)

    def power(self, omega_lo: np.ndarray | float, omega_hi: np.ndarray | float) -> np.ndarray:
        """∫ S dΩ from ``omega_lo`` to ``omega_hi`` (rad/m, > 0), m²; zero where hi <= lo."""
        lo, hi = np.asarray(omega_lo, dtype=float), np.asarray(omega_hi, dtype=float)
        hi = np.maximum(hi, lo)
        return self._primitive(hi) - self._primitive(lo)

    def rms(self, wavelength_min: float = WAVELENGTH_MIN, wavelength_max: float = WAVELENGTH_MAX) -> float:
        """Standard deviation (m) of the alignment over the wavelength band (m)."""
        return math.sqrt(float(self.power(2 * math.pi / wavelength_max, 2 * math.pi / wavelength_min)))


def _spectra() -> dict[str, Spectrum]:
    out = {}
    for cls, a in FRA_ALIGNMENT_A.items():
        out[f"FRA{cls}"] = Spectrum(f"FRA{cls}", FRA_K * a * 1e-4, FRA_OMEGA_C)
    for level, a in DB_ALIGNMENT_A.items():
        out[f"DB-{level}"] = Spectrum(f"DB-{level}", a, DB_OMEGA_C, DB_OMEGA_R)
    return out


#: Every named spectrum: FRA1..FRA6 and DB-low, DB-high.
SPECTRA: dict[str, Spectrum] = _spectra()
_ALIASES = {**{f"AAR{c}": f"FRA{c}" for c in FRA_ALIGNMENT_A}, "ERRI-LOW": "DB-low", "ERRI-HIGH": "DB-high"}


def spectrum(name: str) -> Spectrum:
    """The spectrum called ``name``: FRA1–FRA6 (alias AAR1–AAR6), DB-low, DB-high (alias ERRI-low/high).

    Case and the separators '-', '_', ' ' are ignored. Raises ValueError naming the choices.
    """
    key = "".join(ch for ch in str(name).upper() if ch not in "-_ ")
    table = {k.upper().replace("-", ""): v for k, v in SPECTRA.items()}
    table.update({k.replace("-", ""): SPECTRA[v] for k, v in _ALIASES.items()})
    if key in table:
        return table[key]
    choices = [*SPECTRA, *_ALIASES]
    close = difflib.get_close_matches(str(name), choices, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ValueError(f"irregularity = {name!r}: expected one of {', '.join(choices)}{hint}")


def check_band(wavelength_min: float, wavelength_max: float) -> tuple[float, float]:
    """(Ω_min, Ω_max) in rad/m of a wavelength band (m); raises ValueError for a bad band."""
    if not (math.isfinite(wavelength_min) and wavelength_min > 0):
        raise ValueError(f"wavelength_min_m = {wavelength_min!r}: expected a wavelength > 0 m")
    if not (math.isfinite(wavelength_max) and wavelength_max > wavelength_min):
        raise ValueError(f"wavelength_max_m = {wavelength_max!r}: expected a wavelength > "
                         f"wavelength_min_m = {wavelength_min:g} m")
    return 2 * math.pi / wavelength_max, 2 * math.pi / wavelength_min


def default_spacing(wavelength_min: float) -> float:
    """Distance grid of a sample, m: ten points per shortest wavelength, at most 0.1 m."""
    return min(0.1, wavelength_min / 10.0)


def sample(spec: Spectrum, length: float, seed: int, wavelength_min: float = WAVELENGTH_MIN,
           wavelength_max: float = WAVELENGTH_MAX, ds: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """A sample of ``spec`` over [0, ≥length] m on a uniform grid: (s, y) in m.

    Deterministic for a given seed, band and length. The sample is periodic in
    its length, so y at the last point equals y at s = 0.
    """
    omega_min, omega_max = check_band(wavelength_min, wavelength_max)
    if not (math.isfinite(length) and length > 0):
        raise ValueError(f"track_length_m = {length!r}: expected a length > 0 m")
    ds = default_spacing(wavelength_min) if ds is None else float(ds)
    if not ds > 0:
        raise ValueError(f"ds = {ds!r}: expected a spacing > 0 m")
    n = max(8, 2 * math.ceil(length / ds / 2))  # even number of intervals
    period = n * ds
    d_omega = 2 * math.pi / period
    k = np.arange(n // 2 + 1)
    centre = k * d_omega
    lo = np.clip(centre - 0.5 * d_omega, omega_min, omega_max)
    hi = np.clip(centre + 0.5 * d_omega, omega_min, omega_max)
    power = np.where(hi > lo, spec.power(np.maximum(lo, 1e-300), hi), 0.0)
    power[0] = power[-1] = 0.0  # Ω = 0 and the Nyquist line carry no cosine of their own here
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2 * math.pi, size=k.size)
    spectrum_coeff = 0.5 * n * np.sqrt(2.0 * power) * np.exp(1j * phase)
    y = np.fft.irfft(spectrum_coeff, n=n)
    s = np.arange(n + 1) * ds
    return s, np.append(y, y[0])


def taper(s: np.ndarray, y: np.ndarray, length: float) -> np.ndarray:
    """``y`` faded in and out with raised cosines over ``length`` m at both ends of ``s``."""
    if length <= 0:
        return y.copy()
    w = np.ones_like(y)
    d = np.minimum(s - s[0], s[-1] - s)
    ramp = d < length
    w[ramp] = 0.5 * (1.0 - np.cos(np.pi * d[ramp] / length))
    return y * w


def generated_track(irregularity: str, seed: int, length: float, wavelength_min: float = WAVELENGTH_MIN,
                    wavelength_max: float = WAVELENGTH_MAX, taper_length: float = TAPER) -> SampledTrack:
    """The track of a named spectrum: a tapered sample from s = 0 (ideal track outside)."""
    if not (math.isfinite(taper_length) and taper_length >= 0):
        raise ValueError(f"track_taper_m = {taper_length!r}: expected a length >= 0 m")
    s, y = sample(spectrum(irregularity), length, seed, wavelength_min, wavelength_max)
    if 2 * taper_length > s[-1]:
        raise ValueError(f"track_taper_m = {taper_length:g}: longer than half the track ({s[-1]:g} m)")
    return SampledTrack(s, taper(s, y, taper_length), wavelength_min)


#: A jump's slope is more than this many times that of each neighbouring interval of samples.
JUMP_ISOLATION = 3.0


def jump_warning(track: SampledTrack, f_eta: float, P_0: float) -> str | None:
    """Where a track's samples jump beyond what the physics allows, in one line (None: nowhere).

    An interval between two samples (Δs, Δy) is a jump when (i) its slope alone makes a lateral creep
    force 2 f_η |Δy/Δs| (N; the rail's lateral velocity v Δy/Δs under a wheelset running at v, linear
    creep, f_η per wheel) above the Prud'homme limit 10 kN + P_0/3 (P_0 in N), and (ii) that slope is
    more than :data:`JUMP_ISOLATION` times each neighbouring interval's: the alignment turns within one
    sample spacing, a step rather than content that the samples resolve.
    """
    from .assessment import prudhomme_limit

    ds, dy = np.diff(track.s), np.diff(track.y)
    slope = np.abs(dy / ds)
    neighbour = np.maximum(np.append(slope[1:], 0.0), np.insert(slope[:-1], 0, 0.0))
    force = 2.0 * f_eta * slope
    limit = prudhomme_limit(P_0)
    jumps = np.flatnonzero((force > limit) & (slope > JUMP_ISOLATION * neighbour))
    if not jumps.size:
        return None
    i = int(jumps[np.argmax(force[jumps])])
    more = f"; {jumps.size - 1} more such jump{'s' if jumps.size > 2 else ''}" if jumps.size > 1 else ""
    return (f"the alignment jumps by {1e3 * dy[i]:+.3g} mm between s = {track.s[i]:.6g} and {track.s[i + 1]:.6g} m: "
            f"its slope alone makes a creep force 2 f_eta |dy/ds| = {force[i] / 1e3:.3g} kN, above the Prud'homme "
            f"limit {limit / 1e3:.3g} kN{more}")


def faded(track: SampledTrack, length: float) -> SampledTrack:
    """``track`` faded in and out with raised cosines over ``length`` m at both ends (0: unchanged)."""
    if not (math.isfinite(length) and length >= 0):
        raise ValueError(f"track_fade_in_m = {length!r}: expected a length >= 0 m")
    if length == 0:
        return track
    if 2 * length > track.s[-1] - track.s[0]:
        raise ValueError(f"track_fade_in_m = {length:g}: longer than half the track "
                         f"({track.s[-1] - track.s[0]:g} m)")
    return SampledTrack(track.s, taper(track.s, track.y, length), track.wavelength_min)


def track_from_parameters(irregularity: str = "", file: str = "", seed: int = 1, length: float = 1000.0,
                          wavelength_min: float = WAVELENGTH_MIN, wavelength_max: float = WAVELENGTH_MAX,
                          taper_length: float = TAPER, fade_in: float = 0.0) -> Track:
    """The track described by the WheelRail parameters: ideal, generated or read from a CSV file
    (faded in and out over ``fade_in`` m; 0, the default, reads it as it is)."""
    if irregularity and file:
        raise ValueError(f"irregularity = {irregularity!r} and track_file = {file!r}: give one of them, not both")
    if file:
        return faded(read_track_csv(file), fade_in)
    if irregularity:
        return generated_track(irregularity, seed, length, wavelength_min, wavelength_max, taper_length)
    return Track()


def welch_psd(s: np.ndarray, y: np.ndarray, segment: float = 400.0) -> tuple[np.ndarray, np.ndarray]:
    """One-sided Welch PSD of an alignment on a uniform grid: (Ω in rad/m, S in m²/(rad/m)).

    Hann segments of about ``segment`` m with 50 % overlap; the PSD per cycle/m is
    divided by 2π to give it per rad/m.
    """
    ds = float(s[1] - s[0])
    nper = min(len(y), max(16, round(segment / ds)))
    f, G = welch_csd(y, y, 1.0 / ds, nper)
    return 2 * math.pi * f, G.real / (2 * math.pi)
