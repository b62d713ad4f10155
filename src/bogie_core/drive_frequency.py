"""Suspension frequency of a physically parameterised drive unit (paper §4, eqs. 11–12; docs/model.md §5b).

With the frame and the wheelset held fixed and the rubber joint J a pivot
(k_j → ∞), the drive swings about J; with θ the swing-rod angle (the rods'
lower ends move laterally by h θ) its equation of motion is eq. (11):

    (m_d i_2² h² + I_d h²/l²) θ̈ + c_y i_1² h² θ̇ + (m_d g i_2 h + k_c i_3² h²) θ = 0,   i_k = l_k / l

whose undamped natural frequency is eq. (12). ``h = 0`` (the non-elastic
connection) has no swing mode: its frequency is infinite.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .parameters import G, PhysicalDrive


@dataclass(frozen=True)
class SwingEquation:
    """Coefficients of eq. (11) in the swing angle θ: mass (kg m²), damping (N m s), stiffness (N m)."""

    mass: float
    damping: float
    stiffness: float

    @property
    def omega(self) -> float:
        """Undamped natural circular frequency sqrt(K/M), rad/s (inf for h = 0)."""
        return math.sqrt(self.stiffness / self.mass) if self.mass > 0 else math.inf

    @property
    def damping_ratio(self) -> float:
        """C / (2 sqrt(K M)) (0 for h = 0, where there is no swing mode)."""
        return self.damping / (2.0 * math.sqrt(self.stiffness * self.mass)) if self.mass > 0 else 0.0


def swing_equation(d: PhysicalDrive) -> SwingEquation:
    """The coefficients of eq. (11) for drive ``d``."""
    i_1, i_2, i_3 = d.l_1 / d.l, d.l_2 / d.l, d.l_3 / d.l
    h = d.h
    return SwingEquation(mass=(d.m_d * i_2**2 + d.I_d / d.l**2) * h**2,
                         damping=d.c_y * i_1**2 * h**2,
                         stiffness=d.m_d * G * i_2 * h + d.k_c * i_3**2 * h**2)


def suspension_frequency(d: PhysicalDrive) -> float:
    """f_y of eq. (12), exact form, Hz (inf for h = 0)."""
    if d.rigid:
        return math.inf
    return swing_equation(d).omega / (2.0 * math.pi)


def suspension_frequency_approx(d: PhysicalDrive) -> float:
    """f_y of eq. (12), approximate form sqrt(l g/(l_2 h) + (k_c/m_d)(l_3/l_2)²)/(2π), Hz (inf for h = 0).

    It neglects the yaw inertia I_d, so it is never below the exact value.
    """
    if d.rigid:
        return math.inf
    return math.sqrt(d.l * G / (d.l_2 * d.h) + d.k_c / d.m_d * (d.l_3 / d.l_2) ** 2) / (2.0 * math.pi)


def suspension_damping_ratio(d: PhysicalDrive) -> float:
    """Damping ratio of the swing mode of eq. (11) (the physical drive's equivalent ξ_y)."""
    return 0.0 if d.rigid else swing_equation(d).damping_ratio


def drive_natural_frequencies(d: PhysicalDrive) -> tuple[float, ...]:
    """Undamped natural frequencies (Hz, ascending) of the drive body alone, frame and wheelset fixed.

    Unlike eq. (12) the rubber joint keeps its finite stiffness k_j: the lower
    frequency is the swing mode (→ eq. 12 as k_j → ∞), the upper one the drive
    rocking on the joint, which bounds the co-simulation step (docs/drive.md).
    Empty for h = 0 (no drive body). Built from the same elements as the FMU.
    """
    import numpy as np

    from .bogie import drive_elements
    from .multibody import Body, Model

    bodies, elements = drive_elements(d, "unit", 0.0, frame="frame")
    if not bodies:
        return ()
    model = Model(bodies, elements, prescribed=[Body("frame", 0.0, 1, 1), Body("wheelset_unit", 0.0, 1, 1)])
    lam = np.linalg.eigvals(np.linalg.solve(model.M, model.K))
    return tuple(float(x) for x in np.sort(np.sqrt(lam.real)) / (2.0 * math.pi))
