"""Parameter objects of the bogie model (docs/model.md §2, §5), in SI units.

All objects are frozen dataclasses that validate themselves on construction and
raise :class:`~bogie_core.errors.ParameterError` naming the bad field.
Distances are stored as the half values used by the equations: ``b`` is half the
wheel base (2b = 2.5 m), ``l_0``, ``l_1``, ``l_2`` are half the lateral spacings.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from typing import Any, Literal

from .errors import ParameterError, SpeedError

#: Gravitational acceleration, m/s².
G = 9.81
#: Lowest running speed accepted by the creep model, m/s.
V_MIN = 1.0
#: Highest running speed a scenario may give, m/s: 600 km/h, above the wheel-rail speed record
#: (574.8 km/h, 2007); beyond it the model (and its irregularity band) means nothing.
V_MAX = 600.0 / 3.6
#: Largest magnitude of a model parameter (a field below) that a scenario may give, in the
#: field's SI unit: 10^4 times the stiffest spring of the model (k_j = 1e8 N/m). A larger value
#: is a typing error; 1e300 overflows the force products to inf and NaN. (Studies that take a
#: rigid limit, e.g. k_j = 1e13, build the parameter objects directly and are not bounded.)
MAX_SCENARIO_MAGNITUDE = 1e12

# Validation rules per field: "pos" (> 0), "nonneg" (>= 0), "any" (finite, any sign).
_Rule = Literal["pos", "nonneg", "any"]


def param(default: float, unit: str, doc: str, rule: _Rule = "pos") -> Any:
    """A dataclass field carrying its unit, description and validation rule."""
    return field(default=default, metadata={"unit": unit, "doc": doc, "rule": rule})


def describe(cls: type) -> dict[str, tuple[str, str]]:
    """{field: (unit, description)} of a parameter dataclass."""
    return {f.name: (f.metadata.get("unit", ""), f.metadata.get("doc", "")) for f in fields(cls)}


@functools.cache
def _rules(cls: type) -> tuple[tuple[str, str, str], ...]:
    """(field, rule, " in UNIT" or "") of the fields of a parameter dataclass that carry a rule."""
    rules = []
    for f in fields(cls):
        rule = f.metadata.get("rule")
        if rule is not None:
            unit = f.metadata.get("unit", "")
            rules.append((f.name, rule, f" in {unit}" if unit else ""))
    return tuple(rules)


def _check(obj: Any) -> None:
    for name, rule, where in _rules(type(obj)):
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(name, value, f"a number{where}")
        if not math.isfinite(value):
            raise ParameterError(name, value, f"a finite number{where}")
        if rule == "pos" and value <= 0:
            raise ParameterError(name, value, f"a value > 0{where}")
        if rule == "nonneg" and value < 0:
            raise ParameterError(name, value, f"a value >= 0{where}")


def check_speed(v: float) -> float:
    """Return ``v`` (m/s) if the creep model holds there, else raise :class:`SpeedError`."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SpeedError("v", v, "a finite speed in m/s")
    if v < V_MIN:
        raise SpeedError("v", v, f"a speed >= {V_MIN} m/s (linear creep is meaningless below)")
    return float(v)


@dataclass(frozen=True)
class BogieParams:
    """Table 1 of the paper (docs/model.md §2), SI units, half distances.

    ``k_gpsi`` is the only stiffness allowed to be negative (it is, by default):
    the gravitational angular stiffness destabilises the wheelset yaw.
    """

    m_w: float = param(3085.0, "kg", "wheelset mass")
    I_w: float = param(2024.0, "kg.m2", "wheelset yaw inertia")
    m_f: float = param(7186.0, "kg", "frame mass incl. the non-flexible part of the drives")
    I_f: float = param(9751.0, "kg.m2", "frame yaw inertia incl. the non-flexible part of the drives")
    k_px: float = param(40e6, "N/m", "primary longitudinal stiffness per axle")
    k_py: float = param(6e6, "N/m", "primary lateral stiffness per axle")
    c_px: float = param(0.0, "N.s/m", "primary longitudinal damping per axle", "nonneg")
    c_py: float = param(0.0, "N.s/m", "primary lateral damping per axle", "nonneg")
    k_sx: float = param(0.8e6, "N/m", "secondary longitudinal stiffness per bogie", "nonneg")
    k_sy: float = param(0.8e6, "N/m", "secondary lateral stiffness per bogie", "nonneg")
    c_sx: float = param(1.0e6, "N.s/m", "secondary longitudinal damping per bogie", "nonneg")
    c_sy: float = param(60e3, "N.s/m", "secondary lateral damping per bogie", "nonneg")
    b: float = param(1.25, "m", "half wheel base (2b = 2.5 m)")
    l_0: float = param(0.7465, "m", "half distance of the contact points (2l_0 = 1.493 m)")
    l_1: float = param(1.1, "m", "half lateral spacing of the primary springs")
    l_2: float = param(1.1, "m", "half lateral spacing of the secondary springs")
    r_0: float = param(0.625, "m", "rolling radius")
    lambda_e: float = param(0.15, "1", "equivalent conicity", "nonneg")
    f_xi: float = param(8.624e6, "N", "longitudinal creep coefficient per wheel", "nonneg")
    f_eta: float = param(8.144e6, "N", "lateral creep coefficient per wheel", "nonneg")
    k_gy: float = param(41.4e3, "N/m", "gravitational stiffness", "nonneg")
    k_gpsi: float = param(-23e3, "N.m/rad", "gravitational angular stiffness (may be negative)", "any")
    k_r: float = param(50e6, "N/m", "flange contact stiffness")
    delta: float = param(0.008, "m", "flange clearance (assumption)", "nonneg")
    c_r: float = param(0.0, "N.s/m", "flange contact damping (assumption)", "nonneg")
    P_0: float = param(21e3 * G, "N", "static axle load (21 t)")

    def __post_init__(self) -> None:
        _check(self)

    def with_(self, **changes: float) -> BogieParams:
        """A copy with some fields changed (validated again)."""
        return replace(self, **changes)


@dataclass(frozen=True)
class ModalDrive:
    """Drive unit in the modal parameterisation of docs/model.md §5a.

    ``f_y`` is the suspension frequency (Hz), ``xi_y`` the damping ratio; the
    lateral and yaw stiffness and damping follow from eq. (4).
    """

    f_y: float = param(3.0, "Hz", "drive suspension frequency")
    xi_y: float = param(0.3, "1", "drive suspension damping ratio", "nonneg")
    m_d: float = param(1765.0, "kg", "mass of the flexibly suspended part of the drive")
    I_d: float = param(1019.0, "kg.m2", "yaw inertia of the flexibly suspended part of the drive")

    def __post_init__(self) -> None:
        _check(self)

    @property
    def omega(self) -> float:
        """Suspension circular frequency 2π f_y, rad/s."""
        return 2.0 * math.pi * self.f_y

    @property
    def k_y(self) -> float:
        """Lateral suspension stiffness (2π f_y)² m_d, N/m."""
        return self.omega**2 * self.m_d

    @property
    def c_y(self) -> float:
        """Lateral suspension damping 2 ξ_y m_d 2π f_y, N s/m."""
        return 2.0 * self.xi_y * self.m_d * self.omega

    @property
    def k_psi(self) -> float:
        """Yaw suspension stiffness (2π f_y)² I_d, N m/rad."""
        return self.omega**2 * self.I_d

    @property
    def c_psi(self) -> float:
        """Yaw suspension damping 2 ξ_y I_d 2π f_y, N m s/rad."""
        return 2.0 * self.xi_y * self.I_d * self.omega


@dataclass(frozen=True)
class PhysicalDrive:
    """Drive unit in the physical parameterisation of docs/model.md §5b (Table 2).

    Positions along the drive axis are measured from the rubber joint J towards
    the swing rods S: rods at ``l``, damper at ``l_1``, centre of mass at ``l_2``,
    hollow-shaft coupling (the axle) at ``l_3``. ``sigma`` = +1 puts S ahead of J.
    ``h`` = 0 is the non-elastic connection (drive fixed to the frame).
    """

    h: float = param(0.47, "m", "swing-rod length (0: non-elastic connection)", "nonneg")
    l: float = param(1.7655, "m", "rubber joint J to the swing rods S")
    l_1: float = param(1.384, "m", "rubber joint J to the lateral damper", "nonneg")
    l_2: float = param(1.078, "m", "rubber joint J to the centre of mass")
    l_3: float = param(0.612, "m", "rubber joint J to the hollow-shaft coupling (the axle)", "nonneg")
    k_c: float = param(0.34e6, "N/m", "lateral stiffness of the hollow-shaft coupling", "nonneg")
    c_y: float = param(40e3, "N.s/m", "lateral damper", "nonneg")
    m_d: float = param(4000.0, "kg", "mass of the flexibly suspended part of the drive")
    I_d: float = param(1070.0, "kg.m2", "yaw inertia of the flexibly suspended part of the drive")
    k_j: float = param(1e8, "N/m", "lateral stiffness of the rubber joint J (assumption)")
    sigma: int = field(default=1, metadata={"unit": "1", "doc": "+1: swing rods ahead of the joint, -1: behind"})

    def __post_init__(self) -> None:
        _check(self)
        if self.sigma not in (1, -1):
            raise ParameterError("sigma", self.sigma, "+1 or -1")

    @property
    def rigid(self) -> bool:
        """True for h = 0: the non-elastic connection."""
        return self.h == 0.0

    @property
    def k_h(self) -> float:
        """Pendulum stiffness of the swing rods m_d g (l_2/l) / h, N/m (inf for h = 0)."""
        return math.inf if self.rigid else self.m_d * G * (self.l_2 / self.l) / self.h

    def offset(self, l_p: float) -> float:
        """Longitudinal offset of the point at distance ``l_p`` from J, from the axle, m."""
        return self.sigma * (l_p - self.l_3)


#: Table 2 presets.
DRIVE_PRESETS: dict[str, PhysicalDrive] = {
    "A": PhysicalDrive(),
    "B": PhysicalDrive(h=0.485, l=1.812, l_1=1.622, l_2=0.808, l_3=1.2,
                       k_c=0.34e6, c_y=40e3, m_d=4146.0, I_d=683.0),
}

Drive = ModalDrive | PhysicalDrive

#: BogieParams fields that belong to a wheelset on track and its primary suspension (the WheelRail FMU's).
WHEELSET_FIELDS = ("m_w", "I_w", "k_px", "k_py", "c_px", "c_py", "l_1", "l_0", "r_0", "lambda_e",
                   "f_xi", "f_eta", "k_gy", "k_gpsi", "k_r", "delta", "c_r", "P_0")
#: BogieParams fields of the frame and its suspensions (the BogieFrame FMU's).
FRAME_FIELDS = ("m_f", "I_f", "k_px", "k_py", "c_px", "c_py", "l_1", "k_sx", "k_sy", "c_sx", "c_sy", "l_2")

#: The DriveUnit's parameters per parameterisation (the FMU registers them; the application reads them
#: back): the modal fields, and the physical fields beside m_d, I_d (shared with the modal set) and sigma.
MODAL_DRIVE_FIELDS = ("f_y", "xi_y", "m_d", "I_d")
PHYSICAL_DRIVE_FIELDS = ("h", "l", "l_1", "l_2", "l_3", "k_c", "c_y", "k_j")
PARAMETERIZATIONS = ("modal", "physical")

#: The BogieFrame's parameters beside FRAME_FIELDS and its initial state, with their defaults
#: (the FMU registers them from here): centre of mass, number of axles, axle positions (m).
FRAME_GEOMETRY: dict[str, Any] = {"x_cm": 0.0, "n_axles": 2, "x_axle1": BogieParams().b, "x_axle2": -BogieParams().b,
                                  "x_axle3": 0.0}
#: The WheelRail's axle position beside WHEELSET_FIELDS, with its default (the FMU registers it from
#: here): m ahead of the bogie centre (the locomotive's wheelsets: ahead of the car body's centre).
WHEELSET_POSITION: dict[str, Any] = {"x": BogieParams().b}
#: The DriveUnit's parameters beside its drive fields and initial state, with their defaults (the FMU
#: registers them from here): parameterisation, axle position (m), swing-rod side.
DRIVE_SETTINGS: dict[str, Any] = {"parameterization": "modal", "x": BogieParams().b, "sigma": 1}


def frame_parameter_defaults() -> dict[str, Any]:
    """The BogieFrame's parameters (initial state aside) at their defaults: FRAME_FIELDS of
    :class:`BogieParams` and :data:`FRAME_GEOMETRY`."""
    p = BogieParams()
    return {**{k: getattr(p, k) for k in FRAME_FIELDS}, **FRAME_GEOMETRY}


def wheelset_parameter_defaults() -> dict[str, Any]:
    """The WheelRail's parameters of the core model at their defaults: WHEELSET_FIELDS of
    :class:`BogieParams` and :data:`WHEELSET_POSITION` (its track, creep-law, sampling and
    initial-state parameters aside)."""
    p = BogieParams()
    return {**{k: getattr(p, k) for k in WHEELSET_FIELDS}, **WHEELSET_POSITION}


def drive_parameter_defaults() -> dict[str, Any]:
    """The DriveUnit's parameters (initial state aside) at their defaults: the modal fields of
    :class:`ModalDrive`, the physical ones of :class:`PhysicalDrive` (Table 2 drive A) and
    :data:`DRIVE_SETTINGS`."""
    modal, physical = ModalDrive(), PhysicalDrive()
    return {**{k: getattr(modal, k) for k in MODAL_DRIVE_FIELDS},
            **{k: getattr(physical, k) for k in PHYSICAL_DRIVE_FIELDS}, **DRIVE_SETTINGS}


def real(x: Any) -> float:
    """x as a float; a float subclass passes unchanged (bogie_native traces the units with one)."""
    return x if isinstance(x, float) else float(x)


def drive_from_values(parameterization: str, values: Mapping[str, Any]) -> Drive:
    """The drive of a DriveUnit from its parameter values (SI; name -> value), in either parameterisation.

    ``values`` holds :data:`MODAL_DRIVE_FIELDS` ("modal"), or :data:`PHYSICAL_DRIVE_FIELDS`,
    ``m_d``, ``I_d`` and optionally ``sigma`` (default +1; "physical").
    """
    if parameterization == "modal":
        return ModalDrive(**{k: real(values[k]) for k in MODAL_DRIVE_FIELDS})
    if parameterization == "physical":
        return PhysicalDrive(**{k: real(values[k]) for k in PHYSICAL_DRIVE_FIELDS}, m_d=real(values["m_d"]),
                             I_d=real(values["I_d"]), sigma=int(values.get("sigma", 1)))
    raise ParameterError("parameterization", parameterization, "'modal' or 'physical'")
