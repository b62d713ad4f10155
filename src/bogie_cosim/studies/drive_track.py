"""A stand-in track for the drive studies: a DB-high-like alignment as a sum of cosines (MODEL.md §9).

Until the track-irregularity generator of the track issue is available, the
time-domain drive studies run on a CSV (``distance_m, alignment_m``) made
here: y_t(s) = Σ_k sqrt(2 S(Ω_k) ΔΩ) cos(Ω_k s + φ_k) with the German "high
disturbance" alignment PSD S(Ω) = A Ω_c² / ((Ω² + Ω_r²)(Ω² + Ω_c²)),
A = 6.125e-7 m rad, Ω_c = 0.8246, Ω_r = 0.0206 rad/m, over wavelengths of
1–80 m, φ_k uniform from ``seed``, and a cosine taper over the first and last
``taper_m`` so that the wheelsets meet no step where the data start and end.
The file is read by the WheelRail FMU's ``track_file`` parameter, the same
input a ``[track]`` section will feed later.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import atomic_write_text

A_DB_HIGH = 6.125e-7  # m rad
OMEGA_C, OMEGA_R = 0.8246, 0.0206  # rad/m


def db_high_psd(omega: np.ndarray) -> np.ndarray:
    """One-sided alignment PSD of the DB high disturbance, m²/(rad/m), at Ω (rad/m)."""
    omega = np.asarray(omega, dtype=float)
    return A_DB_HIGH * OMEGA_C**2 / ((omega**2 + OMEGA_R**2) * (omega**2 + OMEGA_C**2))


def sum_of_cosines(length_m: float, seed: int, ds: float = 0.1, wavelength_min_m: float = 1.0,
                   wavelength_max_m: float = 80.0, n_waves: int = 400,
                   taper_m: float = 20.0) -> tuple[np.ndarray, np.ndarray]:
    """(s, y_t) in m of a DB-high-like alignment sample over [0, length_m]."""
    if not (length_m > 2 * taper_m and ds > 0 and 0 < wavelength_min_m < wavelength_max_m):
        raise ValueError("expected length_m > 2 taper_m, ds > 0 and 0 < wavelength_min_m < wavelength_max_m")
    rng = np.random.default_rng(seed)
    edges = np.linspace(2 * np.pi / wavelength_max_m, 2 * np.pi / wavelength_min_m, n_waves + 1)
    omega = 0.5 * (edges[1:] + edges[:-1])
    amp = np.sqrt(2.0 * db_high_psd(omega) * np.diff(edges))
    phase = rng.uniform(0.0, 2 * np.pi, n_waves)
    s = np.arange(0.0, length_m + 0.5 * ds, ds)
    y = (amp[None, :] * np.cos(np.outer(s, omega) + phase[None, :])).sum(axis=1)
    w = np.ones_like(s)
    ramp = s < taper_m
    w[ramp] = 0.5 * (1 - np.cos(np.pi * s[ramp] / taper_m))
    ramp = s > length_m - taper_m
    w[ramp] = 0.5 * (1 - np.cos(np.pi * (length_m - s[ramp]) / taper_m))
    return s, y * w


def write_track_csv(path: str | Path, s: np.ndarray, y: np.ndarray) -> Path:
    """Write ``distance_m, alignment_m`` rows atomically."""
    lines = ["distance_m,alignment_m", *(f"{a:.4f},{b:.9e}" for a, b in zip(s, y))]
    return atomic_write_text(path, "\n".join(lines) + "\n")


def stand_in_track(path: str | Path, speed_kmh: float, stop_s: float, seed: int = 1) -> Path:
    """Write the stand-in track long enough for a run of ``stop_s`` at ``speed_kmh`` (plus margins)."""
    length = speed_kmh / 3.6 * stop_s + 60.0
    s, y = sum_of_cosines(length, seed)
    return write_track_csv(path, s, y)
