"""The whole locomotive of the paper's §5 as one monolithic model: no new physics, only assembly.

A rigid car body (lateral y and yaw ψ, centre at x = 0) rests on two bogies
whose centres (and pivots) sit at x = +a (bogie 1, front) and x = -a; each bogie
is the frame of docs/model.md §4 with its wheelsets (§3) and drive units (§5) at the
axle positions ``x_axles`` relative to its centre. The secondary suspension of
§4 acts on the relative motion of frame and car body at the pivot. Everything is
built from the element constructors of :mod:`bogie_core.bogie`.

Bodies are named ``carbody``, ``frame_1``/``frame_2``, ``wheelset_k`` and
``drive_k`` (k = 1..2n from the front), rails ``rail_k``; these are also the
instance names of the co-simulation (``scenarios/systems/locomotive.toml``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, fields
from typing import Any

from .bogie import RigidFrame, drive_elements, rigid_frame, secondary_elements, wheelset_elements
from .errors import ParameterError
from .multibody import Body, Element, Model
from .parameters import BogieParams, Drive, PhysicalDrive, _check, param

#: Body names of the car body and of the frame of bogie j (1 = front).
CARBODY = "carbody"


def frame_name(j: int) -> str:
    """Body (and instance) name of the frame of bogie j = 1 (front) or 2."""
    return f"frame_{j}"


@dataclass(frozen=True)
class CarBodyParams:
    """Rigid car body in lateral and yaw, SI units (defaults: locomotive 1 of docs/locomotive.md).

    ``x_pivot1``/``x_pivot2`` are the longitudinal positions of the two bogie
    pivots relative to the car body's centre of mass (front bogie first).
    """

    m_c: float = param(61932.0, "kg", "car body mass")
    I_c: float = param(2.5556e6, "kg.m2", "car body yaw inertia about its centre of mass")
    x_pivot1: float = param(6.525, "m", "position of the front bogie pivot ahead of the car body centre", "any")
    x_pivot2: float = param(-6.525, "m", "position of the rear bogie pivot ahead of the car body centre", "any")

    def __post_init__(self) -> None:
        _check(self)
        if not self.x_pivot1 > self.x_pivot2:
            raise ParameterError("x_pivot1", self.x_pivot1, f"a position ahead of x_pivot2 = {self.x_pivot2} m")

    @property
    def pivots(self) -> tuple[float, float]:
        """(x_pivot1, x_pivot2), m."""
        return self.x_pivot1, self.x_pivot2


#: CarBodyParams fields (all of them): the CarBody FMU's parameters.
CARBODY_FIELDS = tuple(f.name for f in fields(CarBodyParams))


def carbody_parameter_defaults() -> dict[str, Any]:
    """The CarBody's parameters (initial state aside) at their defaults: :data:`CARBODY_FIELDS`
    of :class:`CarBodyParams`."""
    c = CarBodyParams()
    return {k: getattr(c, k) for k in CARBODY_FIELDS}


@dataclass(frozen=True)
class Locomotive:
    """A locomotive on two equal bogies.

    ``bogie``: wheelset, contact and suspension parameters (docs/model.md §2 symbols;
    ``m_f``/``I_f`` are those of one frame, ``b`` is not used); ``x_axles``: axle
    positions ahead of the bogie centre, front first (m); ``drives``: one drive
    per axle, front to rear over both bogies (``None``: no drive on that axle),
    or a single drive used on every axle.
    """

    bogie: BogieParams
    x_axles: tuple[float, ...]
    carbody: CarBodyParams
    drives: tuple[Drive | None, ...]
    x_cm: tuple[float, float] = (0.0, 0.0)  # frames' centres of mass ahead of the bogie centres, m

    def __post_init__(self) -> None:
        if not 1 <= len(self.x_axles) <= 3:
            raise ParameterError("x_axles", self.x_axles, "1 to 3 axle positions")
        if list(self.x_axles) != sorted(self.x_axles, reverse=True) or len(set(self.x_axles)) != len(self.x_axles):
            raise ParameterError("x_axles", self.x_axles, "distinct positions, front (largest) first")
        if len(self.drives) != 2 * len(self.x_axles):
            raise ParameterError("drives", len(self.drives), f"{2 * len(self.x_axles)} drives (one per axle)")

    @classmethod
    def with_drive(cls, bogie: BogieParams, x_axles: Sequence[float], carbody: CarBodyParams,
                   drive: Drive | None) -> Locomotive:
        """The same ``drive`` on every axle."""
        return cls(bogie, tuple(x_axles), carbody, (drive,) * (2 * len(x_axles)))

    @property
    def n_axles(self) -> int:
        """Axles per bogie."""
        return len(self.x_axles)

    def axle_positions(self) -> list[float]:
        """Longitudinal positions of all axles relative to the car body centre, front first (m)."""
        return [xb + xi for xb in self.carbody.pivots for xi in self.x_axles]


    def bogie_drives(self, j: int) -> tuple[Drive | None, ...]:
        """The drives of bogie j = 1 (front) or 2, front axle first."""
        n = self.n_axles
        return self.drives[(j - 1) * n:j * n]


def lumped_frame(p: BogieParams, x_axles: Sequence[float], drives: Sequence[Drive | None]) -> RigidFrame:
    """The frame with its rigid (physical h = 0) drives lumped in (:func:`~bogie_core.bogie.rigid_frame`).

    Drives at the axles ``x_axles`` (m ahead of the bogie centre); the frame's
    centre of mass moves to ``x_cm`` when the drives' centres are not symmetric.
    """
    rigid = [(d, x) for x, d in zip(x_axles, drives) if isinstance(d, PhysicalDrive) and d.rigid]
    return rigid_frame(p.m_f, p.I_f, rigid)


def locomotive_model(loco: Locomotive, lump: bool = True) -> Model:
    """The monolithic model: 1 car body, 2 frames, 2n wheelsets, and the drive bodies.

    A physical drive with h = 0 has no body; with ``lump`` its mass is added
    to its frame (:func:`lumped_frame`, as :func:`~bogie_core.bogie.bogie_model`
    does); pass ``lump=False`` when ``bogie.m_f``/``I_f`` already include it
    (a co-simulation scenario lumps it into the BogieFrame's parameters). Its
    hollow-shaft coupling then joins wheelset and frame.
    """
    p = loco.bogie
    wheelsets: list[Body] = []
    frames: list[Body] = []
    drives: list[Body] = []
    rails: list[Body] = []
    elements: list[Element] = []
    k = 0
    for j, x_b in enumerate(loco.carbody.pivots, start=1):
        frame = frame_name(j)
        rf = (lumped_frame(p, loco.x_axles, loco.bogie_drives(j)) if lump
              else RigidFrame(p.m_f, loco.x_cm[j - 1], p.I_f))
        for x_i in loco.x_axles:
            k += 1
            axle, x = str(k), x_b + x_i
            bodies, elems = wheelset_elements(p, axle, x, frame)
            wheelsets += bodies
            elements += elems
            rails.append(Body(f"rail_{axle}", x, 1.0, 1.0))
            drive = loco.drives[k - 1]
            if drive is not None:
                bodies, elems = drive_elements(drive, axle, x, frame)
                drives += bodies
                elements += elems
        frames.append(Body(frame, x_b + rf.x_cm, rf.mass, rf.inertia))
        elements += secondary_elements(p, frame, CARBODY, x_b)
    carbody = Body(CARBODY, 0.0, loco.carbody.m_c, loco.carbody.I_c)
    return Model(wheelsets + frames + [carbody] + drives, elements, prescribed=rails)


def rigid_bogie_wavelength(p: BogieParams, x_axles: Sequence[float]) -> float:
    """Kinematic (Klingel) wavelength of a rigid bogie with axles at ``x_axles`` (m).

    λ = 2π √((r_0 l_0/λ_e)(1 + (f_η/f_ξ) ⟨x²⟩/l_0²)), ⟨x²⟩ the mean square of
    the axle positions about their centroid. For two axles at ±b this is the
    exact two-axle result of docs/deviations.md (Klingel's formula when f_η = f_ξ).
    """
    x = [float(v) for v in x_axles]
    mean = sum(x) / len(x)
    x2 = sum((v - mean) ** 2 for v in x) / len(x)
    return 2 * math.pi * math.sqrt(p.r_0 * p.l_0 / p.lambda_e * (1 + p.f_eta / p.f_xi * x2 / p.l_0**2))


def conicity_for_frequency(p: BogieParams, x_axles: Sequence[float], v: float, f_hz: float) -> float:
    """The equivalent conicity at which the rigid bogie's kinematic hunting frequency is ``f_hz`` at v (m/s)."""
    wavelength = v / f_hz
    return p.lambda_e * (rigid_bogie_wavelength(p, x_axles) / wavelength) ** 2


def gravitational_stiffnesses(p: BogieParams, lambda_e: float) -> tuple[float, float]:
    """(k_gy, k_gψ) for conicity λ_e and axle load P_0: P_0 λ_e / l_0 and -P_0 λ_e l_0.

    Both relations reproduce Table 1's 41.4 kN/m and -23 kN m/rad at λ_e = 0.15
    within 0.3 % (docs/locomotive.md).
    """
    return p.P_0 * lambda_e / p.l_0, -p.P_0 * lambda_e * p.l_0
