"""Linear stability analysis (docs/model.md §7): eigenvalues, modes, root locus,
critical speed and hunting frequency.

Pure functions of a :class:`~bogie_core.multibody.Model` and a speed, in the
style of python-control: linearise (the model's M, C(v), K) → eigenvalues.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import StabilityRangeError
from .multibody import Model
from .parameters import V_MIN, BogieParams, check_speed
from .roots import brentq

#: Imaginary part (rad/s) below which an eigenvalue counts as non-oscillatory.
OSCILLATORY_MIN = 1e-3 * 2 * math.pi


@dataclass(frozen=True)
class Mode:
    """One eigenvalue with its frequency (Hz), damping ratio and participation.

    ``shares``/``coord_shares``: kinetic-energy share of each body / coordinate
    (sum 1); ``shape``: complex mode shape of q, largest entry 1; ``speed``: m/s.
    """

    eigenvalue: complex
    frequency_hz: float
    damping_ratio: float
    shares: dict[str, float]
    coord_shares: dict[str, float]
    shape: np.ndarray
    dof_names: tuple[str, ...]
    speed: float

    @property
    def dominant_body(self) -> str:
        """The body with the largest kinetic-energy share."""
        return max(self.shares, key=self.shares.get)

    def kinematic_ratio(self) -> float:
        """|ψ|·v / (|y|·ω) of the wheelset with the largest lateral share (1 for kinematic hunting)."""
        ys = {n: s for n, s in self.coord_shares.items() if n.startswith("wheelset") and n.endswith(".y")}
        omega = abs(self.eigenvalue.imag)
        if not ys or omega == 0:
            return math.nan
        name = max(ys, key=ys.get)
        body = name[:-2]
        y = abs(self.shape[self.dof_names.index(f"{body}.y")])
        psi = abs(self.shape[self.dof_names.index(f"{body}.psi")])
        return psi * self.speed / (y * omega) if y > 0 else math.inf

    @property
    def label(self) -> str:
        """'bogie hunting', 'wheelset hunting', or '<body> lateral|yaw' (Hz range in docs/model.md §7).

        Hunting is the oscillation whose wheelsets roll kinematically (ψ v ≈ ẏ,
        kinematic ratio within 0.5–2) with a substantial wheelset lateral share;
        it is bogie hunting when the frame takes part (share ≥ 10 %; the frames
        ``frame_1``, ``frame_2``... of a locomotive count together).
        """
        lateral_ws = sum(s for n, s in self.coord_shares.items() if n.startswith("wheelset") and n.endswith(".y"))
        ratio = self.kinematic_ratio()
        if self.frequency_hz > 0 and lateral_ws >= 0.1 and 0.5 <= ratio <= 2.0:
            frames = sum(s for b, s in self.shares.items() if b == "frame" or b.startswith("frame_"))
            return "bogie hunting" if frames >= 0.1 else "wheelset hunting"
        body = self.dominant_body
        lateral = self.coord_shares.get(f"{body}.y", 0.0) >= 0.5 * self.shares[body]
        kind = "lateral" if lateral else "yaw"
        return f"{body} {kind}" if self.frequency_hz > 0 else f"{body} {kind} (aperiodic)"


def eigenvalues(model: Model, v: float) -> np.ndarray:
    """All eigenvalues (1/s) of the linear model at speed v (m/s), sorted by real part."""
    lam = np.linalg.eigvals(model.state_matrix(check_speed(v)))
    return lam[np.argsort(-lam.real)]


def modes(model: Model, v: float) -> list[Mode]:
    """Modes (one per conjugate pair, Im λ ≥ 0) at speed v (m/s), least damped first."""
    A = model.state_matrix(check_speed(v))
    lam, vec = np.linalg.eig(A)
    n = model.n
    masses = np.diag(model.M)
    out: list[Mode] = []
    for k in np.argsort(-lam.real):
        l_k = lam[k]
        if l_k.imag < 0:  # LAPACK returns exact conjugate pairs: keep the member with Im λ > 0
            continue
        q = vec[:n, k]
        energy = masses * np.abs(l_k * q) ** 2 if abs(l_k) > 0 else masses * np.abs(q) ** 2
        total = energy.sum() or 1.0
        coord = {name: float(e / total) for name, e in zip(model.dof_names, energy)}
        shares: dict[str, float] = {}
        for name, s in coord.items():
            body = name.rsplit(".", 1)[0]
            shares[body] = shares.get(body, 0.0) + s
        scale = q[np.argmax(np.abs(q))]
        freq = abs(l_k.imag) / (2 * math.pi) if l_k.imag > OSCILLATORY_MIN else 0.0
        zeta = float(-l_k.real / abs(l_k)) if abs(l_k) > 0 else 1.0
        out.append(Mode(complex(l_k), freq, zeta, shares, coord, q / scale if scale != 0 else q,
                        tuple(model.dof_names), float(v)))
    return out


def least_damped_oscillatory(model: Model, v: float, f_max_hz: float = math.inf) -> Mode:
    """The oscillatory mode with the largest real part at speed v (below f_max_hz)."""
    for m in modes(model, v):
        if m.eigenvalue.imag > OSCILLATORY_MIN and m.frequency_hz <= f_max_hz:
            return m
    raise ValueError(f"no oscillatory mode at v = {v} m/s")


def max_real_part(model: Model, v: float) -> float:
    """Largest real part of the eigenvalues at speed v, 1/s."""
    return float(eigenvalues(model, v)[0].real)


def growth_rates(model: Model, speeds: np.ndarray) -> np.ndarray:
    """:func:`max_real_part` (1/s) at each speed (m/s), the state matrices' eigenvalues in one stacked call.

    ``np.linalg.eigvals`` calls LAPACK once per matrix of the stack, so each rate has the bits of
    :func:`max_real_part` at that speed.
    """
    A = np.stack([model.state_matrix(check_speed(v)) for v in speeds])
    re = np.linalg.eigvals(A).real
    first = np.argsort(-re, axis=1)[:, :1]  # eigenvalues' order, as eigenvalues() sorts them
    return np.take_along_axis(re, first, axis=1)[:, 0]


#: Grid speeds whose growth rates critical_speed computes at once, until the first crossing.
GRID_CHUNK = 8


def root_locus(model: Model, speeds: np.ndarray) -> np.ndarray:
    """Eigenvalues at every speed: array (len(speeds), 2n), each row sorted by real part."""
    return np.array([eigenvalues(model, v) for v in speeds])


@dataclass(frozen=True)
class CriticalSpeed:
    """Result of :func:`critical_speed`. ``speed`` is None when stable up to ``v_max``."""

    speed: float | None  # m/s
    v_max: float  # m/s, upper end of the search
    mode: Mode | None  # the mode that becomes unstable, at the critical speed

    @property
    def speed_kmh(self) -> float | None:
        """Critical speed in km/h (None when stable over the range)."""
        return None if self.speed is None else self.speed * 3.6


def critical_speed(model: Model, v_max: float, v_min: float = V_MIN, n_grid: int = 60,
                   xtol: float = 1e-6) -> CriticalSpeed:
    """Lowest speed in [v_min, v_max] (m/s) where max Re λ crosses zero upwards.

    Brackets the crossing on a grid of ``n_grid`` speeds, then refines it with
    Brent's method to ``xtol`` m/s. If the model is already unstable at
    ``v_min`` the critical speed is ``v_min``.
    """
    check_speed(v_min)
    if not v_max > v_min:
        raise StabilityRangeError(f"v_max = {v_max} m/s must exceed v_min = {v_min} m/s")
    grid = np.linspace(v_min, v_max, n_grid)
    growth = growth_rates(model, grid[:1])
    if growth[0] > 0:
        return CriticalSpeed(v_min, v_max, modes(model, v_min)[0])
    bracket = _first_crossing(model, grid, float(growth[0]))
    if bracket is None:
        return CriticalSpeed(None, v_max, None)
    vc = brentq(lambda v: max_real_part(model, v), *bracket, xtol=xtol)
    return CriticalSpeed(vc, v_max, modes(model, vc)[0])


def _first_crossing(model: Model, grid: np.ndarray, g_first: float) -> tuple[float, float] | None:
    """The first grid interval (m/s) where max Re λ goes from ≤ 0 to > 0, or None.

    ``g_first``: the growth rate at grid[0]. The rates are computed :data:`GRID_CHUNK` speeds at a
    time and no further than the crossing.
    """
    g_prev = g_first
    for start in range(1, len(grid), GRID_CHUNK):
        speeds = grid[start:start + GRID_CHUNK]
        for i, g in enumerate(growth_rates(model, speeds), start):
            if g_prev <= 0 < g:
                return float(grid[i - 1]), float(grid[i])
            g_prev = g
    return None


def klingel_wavelength(p: BogieParams, bogie: bool = False) -> float:
    """Klingel's kinematic wavelength (m): free wheelset, or rigid bogie if ``bogie``."""
    lam = 2 * math.pi * math.sqrt(p.r_0 * p.l_0 / p.lambda_e)
    return lam * math.sqrt(1 + p.b**2 / p.l_0**2) if bogie else lam


def klingel_frequency(p: BogieParams, v: float, bogie: bool = False) -> float:
    """Kinematic hunting frequency v/λ (Hz) at speed v (m/s)."""
    return v / klingel_wavelength(p, bogie)


#: Upper frequency (Hz) of the modes whose damping describes an operating point (hunting, body modes).
RUNNING_MODES_HZ = 10.0


@dataclass(frozen=True)
class OperatingPoint:
    """Where a run's speed sits against the vehicle's linear critical speed.

    ``damping_ratio`` is that of the least-damped oscillatory mode below :data:`RUNNING_MODES_HZ`
    at the speed (negative: growing): hunting and the suspension modes, not a local drive
    mode at tens of Hz.
    """

    speed_kmh: float
    critical_speed_kmh: float | None  # None: stable up to ``v_max_kmh``
    damping_ratio: float
    v_max_kmh: float

    @property
    def ratio(self) -> float | None:
        """speed / linear critical speed (≥ 1: the linear model hunts); None without a critical speed."""
        return None if self.critical_speed_kmh is None else self.speed_kmh / self.critical_speed_kmh

    def describe(self, label: str) -> str:
        """One clause, e.g. 'h = 0: 0.98 of its linear critical speed 204 km/h, stable (least damping ratio 0.5 %)'."""
        zeta = f"least damping ratio {100 * self.damping_ratio:.1f} % below {RUNNING_MODES_HZ:g} Hz"
        if self.ratio is None:
            return f"{label}: stable up to {self.v_max_kmh:g} km/h ({zeta} at {self.speed_kmh:g} km/h)"
        state = "hunts" if self.ratio >= 1 else "stable"
        return (f"{label}: {self.ratio:.2f} of its linear critical speed {self.critical_speed_kmh:.0f} km/h, "
                f"{state} ({zeta})")


def operating_point(model: Model, v: float, v_max: float = 600.0 / 3.6) -> OperatingPoint:
    """The operating point of ``model`` at speed v (m/s): critical speed up to v_max and the least damping there."""
    cs = critical_speed(model, v_max)
    zeta = least_damped_oscillatory(model, v, RUNNING_MODES_HZ).damping_ratio
    return OperatingPoint(v * 3.6, cs.speed_kmh, float(zeta), v_max * 3.6)
