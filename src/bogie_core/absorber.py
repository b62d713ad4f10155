"""The drive unit as a dynamic vibration absorber (paper §2, Fig. 10, eqs. 7–10; docs/model.md §8).

Two lateral degrees of freedom, the frame y_f (equivalent mass m_fe) and the
drive y_d (m_de), excited by a harmonic wheelset motion y_w = Y e^{iωt}:

    m_fe ÿ_f + (k_sye + k_py + k_y) y_f - k_y y_d = k_py y_w      (+ c_y (ẏ_f - ẏ_d))
    m_de ÿ_d + (k_y + k_ce) y_d - k_y y_f = k_ce y_w               (+ c_y (ẏ_d - ẏ_f))

The damper c_y between drive and frame enters as the complex stiffness
k_y + iωc_y, so eq. (7) carries over to the damped ratio. Frequencies are
circular (rad/s) unless a name ends in ``_hz``. The drive's suspension
frequency follows eq. (4): k_y = (2π f_y)² m_de, c_y = 2 ξ_y m_de 2π f_y.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .parameters import BogieParams, _check, param

#: Table 2 stiffness of the hollow-shaft coupling, N/m (the default k_ce, docs/model.md §8).
K_C_TABLE2 = 0.34e6


@dataclass(frozen=True)
class AbsorberParams:
    """Equivalent parameters of Fig. 10. Defaults (docs/model.md §8, assumption): m_fe = m_f,
    m_de = m_d (Table 1), k_sye = k_sy, k_py of Table 1, k_ce = k_c (Table 2)."""

    m_fe: float = param(7186.0, "kg", "equivalent frame mass")
    m_de: float = param(1765.0, "kg", "equivalent mass of the flexibly suspended drive")
    k_py: float = param(6e6, "N/m", "primary lateral stiffness, wheelset to frame")
    k_sye: float = param(0.8e6, "N/m", "equivalent secondary lateral stiffness, frame to ground", "nonneg")
    k_ce: float = param(K_C_TABLE2, "N/m", "equivalent hollow-shaft stiffness, drive to wheelset", "nonneg")

    def __post_init__(self) -> None:
        _check(self)

    @classmethod
    def from_bogie(cls, p: BogieParams, m_de: float = 1765.0, k_ce: float = K_C_TABLE2) -> AbsorberParams:
        """The docs/model.md §8 equivalents of a Table 1 bogie ``p``."""
        return cls(m_fe=p.m_f, m_de=m_de, k_py=p.k_py, k_sye=p.k_sy, k_ce=k_ce)

    def with_(self, **changes: float) -> AbsorberParams:
        """A copy with some fields changed."""
        return replace(self, **changes)


def _numerator(a: AbsorberParams, omega, k_y):
    return a.k_py * (k_y + a.k_ce - a.m_de * omega**2) + a.k_ce * k_y


def _denominator(a: AbsorberParams, omega, k_y):
    return (a.k_sye + a.k_py + k_y - a.m_fe * omega**2) * (k_y + a.k_ce - a.m_de * omega**2) - k_y * k_y


def transfer_g11(a: AbsorberParams, omega, k_y, c_y=0.0):
    """Complex y_f / y_w at circular frequency ω (rad/s) for drive stiffness k_y (N/m) and damper c_y (N s/m).

    With c_y = 0 this is eq. (7) with its sign; |·| is the amplitude ratio.
    """
    k = np.asarray(k_y) + 1j * np.asarray(omega) * np.asarray(c_y)
    with np.errstate(invalid="ignore"):  # nan stiffness (no admissible k_y) stays nan
        return _numerator(a, omega, k) / _denominator(a, omega, k)


def g11_undamped(a: AbsorberParams, omega, k_y):
    """|G11(ω)| of eq. (7): the undamped amplitude ratio |y_f / y_w|."""
    return np.abs(_numerator(a, omega, k_y) / _denominator(a, omega, k_y))


def antiresonance(a: AbsorberParams, k_y: float) -> float:
    """ω_n (rad/s) solving eq. (8), k_py (k_y + k_ce - m_de ω_n²) + k_ce k_y = 0: the frame stands still."""
    return math.sqrt((a.k_py * (k_y + a.k_ce) + a.k_ce * k_y) / (a.k_py * a.m_de))


def optimal_k_y(a: AbsorberParams, omega0: float) -> float:
    """Eq. (9): the k_y (N/m) whose anti-resonance is the hunting frequency ω0 (rad/s).

    Negative when m_de ω0² < k_ce: then no real spring tunes the absorber to ω0.
    """
    return a.k_py / (a.k_py + a.k_ce) * (a.m_de * omega0**2 - a.k_ce)


def optimal_k_y_approx(a: AbsorberParams, omega0: float) -> float:
    """Eq. (10), for k_ce ≪ k_py: k_y ≈ m_de ω0² - k_ce (N/m)."""
    return a.m_de * omega0**2 - a.k_ce


#: How f_y relates to the drive's stiffness in :func:`amplitude_ratio`.
DEFINITIONS = ("modal", "natural")


def drive_stiffness(a: AbsorberParams, omega_y, definition: str = "modal"):
    """k_y (N/m) of a drive suspension frequency ω_y (rad/s).

    "modal" is eq. (4): k_y = m_de ω_y². "natural" takes ω_y as the drive's own
    natural frequency with frame and wheelset fixed, as §4 defines f_y (eq. 12
    includes k_c): k_y = m_de ω_y² - k_ce, nan where that is negative.
    """
    if definition not in DEFINITIONS:
        raise ValueError(f"definition = {definition!r}: expected one of {', '.join(DEFINITIONS)}")
    k = a.m_de * np.asarray(omega_y, dtype=float) ** 2
    if definition == "modal":
        return k
    k = k - a.k_ce
    return np.where(k >= 0, k, np.nan)


def amplitude_ratio(a: AbsorberParams, f_hunting_hz: float, frequency_ratio, xi_y: float,
                    definition: str = "modal"):
    """|y_f / y_w| at the hunting frequency against f_y / f_hunting (Fig. 11).

    The drive's suspension is tuned to f_y = ratio · f_hunting; its stiffness
    follows :func:`drive_stiffness` and its damper eq. (4): c_y = 2 ξ_y m_de (2π f_y).
    """
    omega0 = 2.0 * math.pi * f_hunting_hz
    omega_y = np.asarray(frequency_ratio, dtype=float) * omega0
    k_y = drive_stiffness(a, omega_y, definition)
    return np.abs(transfer_g11(a, omega0, k_y, 2.0 * xi_y * a.m_de * omega_y))


def optimal_ratio(a: AbsorberParams, f_hunting_hz: float, definition: str = "modal") -> float:
    """f_y / f_hunting of the undamped optimum (eq. 9); nan if eq. (9) has no positive k_y."""
    omega0 = 2.0 * math.pi * f_hunting_hz
    k_y = optimal_k_y(a, omega0)
    if k_y <= 0:
        return math.nan
    k = k_y if definition == "modal" else k_y + a.k_ce
    return math.sqrt(k / a.m_de) / omega0
