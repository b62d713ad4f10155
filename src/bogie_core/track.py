"""Track alignment seen by the wheelsets (MODEL.md §3, §9).

A track gives the lateral alignment y_t(s) (m) and its first two derivatives
along the track coordinate s (m). Outside the range of its data the track is
ideal (y_t = 0), so every wheelset, at its own s_i = v·t + x_i, sees the same
track.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline


class Track:
    """Ideal straight track: y_t ≡ 0. Base class of all tracks."""

    def alignment(self, s: np.ndarray | float) -> np.ndarray:
        """y_t(s), m."""
        return np.zeros_like(np.asarray(s, dtype=float))

    def derivatives(self, s: float) -> tuple[float, float, float]:
        """(y_t, dy_t/ds, d²y_t/ds²) at s (m), in m, 1, 1/m."""
        return 0.0, 0.0, 0.0

    @property
    def is_ideal(self) -> bool:
        """True if the track is ideal everywhere."""
        return True


@dataclass
class SampledTrack(Track):
    """Alignment given at distances ``s`` (m, increasing) with values ``y`` (m).

    Interpolated by a cubic spline; zero outside [s[0], s[-1]].
    """

    s: np.ndarray
    y: np.ndarray

    def __post_init__(self) -> None:
        self.s = np.asarray(self.s, dtype=float)
        self.y = np.asarray(self.y, dtype=float)
        if self.s.ndim != 1 or self.s.shape != self.y.shape or len(self.s) < 4:
            raise ValueError("track needs at least 4 samples of distance and alignment of equal length")
        if not np.all(np.isfinite(self.s)) or not np.all(np.isfinite(self.y)):
            raise ValueError("track distance and alignment must be finite")
        if not np.all(np.diff(self.s) > 0):
            raise ValueError("track distances must be strictly increasing")
        self._spline = CubicSpline(self.s, self.y)
        self._d1 = self._spline.derivative(1)
        self._d2 = self._spline.derivative(2)
        self._lo, self._hi = float(self.s[0]), float(self.s[-1])

    def alignment(self, s: np.ndarray | float) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        inside = (s >= self._lo) & (s <= self._hi)
        return np.where(inside, self._spline(np.clip(s, self._lo, self._hi)), 0.0)

    def derivatives(self, s: float) -> tuple[float, float, float]:
        if s < self._lo or s > self._hi:
            return 0.0, 0.0, 0.0
        return float(self._spline(s)), float(self._d1(s)), float(self._d2(s))

    @property
    def is_ideal(self) -> bool:
        return False


def read_track_csv(path: str) -> SampledTrack:
    """Measured alignment from a CSV with columns ``distance_m, alignment_m`` (header optional)."""
    import csv

    rows: list[tuple[float, float]] = []
    with open(path, newline="") as fh:
        for k, row in enumerate(csv.reader(fh)):
            if not row or row[0].lstrip().startswith("#"):
                continue
            try:
                rows.append((float(row[0]), float(row[1])))
            except (ValueError, IndexError):
                if k == 0 or not rows:
                    continue  # header
                raise ValueError(f"{path}: line {k + 1}: expected two numbers 'distance_m, alignment_m'") from None
    if len(rows) < 4:
        raise ValueError(f"{path}: expected at least 4 rows of 'distance_m, alignment_m'")
    s, y = zip(*rows)
    return SampledTrack(np.array(s), np.array(y))
