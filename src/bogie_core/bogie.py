"""Assembly of the paper's bogie (MODEL.md §4–6) as a :class:`~bogie_core.multibody.Model`.

Bodies are named ``wheelset_front``, ``wheelset_rear``, ``frame``, ``drive_front``,
``drive_rear``; the prescribed rails ``rail_front``/``rail_rear`` carry the track
alignment at each axle. The car body is fixed (the ground), as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from .contact import ContactLaw
from .multibody import Body, Contact, Element, LateralLink, Model, YawLink
from .parameters import BogieParams, Drive, ModalDrive, PhysicalDrive

Case = Literal["none", "rigid", "single", "flexible"]
CASES: tuple[Case, ...] = ("none", "rigid", "single", "flexible")
AXLES = ("front", "rear")


@dataclass(frozen=True)
class Configuration:
    """One of the configurations of MODEL.md §6."""

    number: int
    case: Case
    label: str
    front: ModalDrive | None = None
    rear: ModalDrive | None = None


#: The six configurations of the paper's §1.2 (MODEL.md §6).
CONFIGURATIONS: dict[int, Configuration] = {
    1: Configuration(1, "none", "no drive system"),
    2: Configuration(2, "rigid", "drive fixed non-flexibly to the frame"),
    3: Configuration(3, "single", "single wheelset with elastic positioning"),
    4: Configuration(4, "flexible", "flexible, f_y = 3 Hz, xi_y = 1.0", ModalDrive(3.0, 1.0), ModalDrive(3.0, 1.0)),
    5: Configuration(5, "flexible", "flexible, f_y = 3 Hz, xi_y = 0.3", ModalDrive(3.0, 0.3), ModalDrive(3.0, 0.3)),
    6: Configuration(6, "flexible", "flexible, f_y = 4 Hz, xi_y = 0.3", ModalDrive(4.0, 0.3), ModalDrive(4.0, 0.3)),
}


def primary_elements(p: BogieParams, wheelset: str, x: float, frame: str | None) -> list[Element]:
    """Primary suspension (MODEL.md §4) between ``wheelset`` at x (m) and ``frame``."""
    return [
        LateralLink(wheelset, frame, x, p.k_py, p.c_py),
        YawLink(wheelset, frame, p.k_px * p.l_1**2, p.c_px * p.l_1**2),
    ]


def wheelset_elements(p: BogieParams, axle: str, x: float, frame: str | None) -> tuple[list[Body], list[Element]]:
    """Wheelset ``axle`` at x (m): its body, contact on ``rail_<axle>`` and primary suspension."""
    ws, rail = f"wheelset_{axle}", f"rail_{axle}"
    elements: list[Element] = [Contact(ws, rail, ContactLaw.from_params(p))]
    return [Body(ws, x, p.m_w, p.I_w)], elements + primary_elements(p, ws, x, frame)


def secondary_elements(p: BogieParams, frame: str = "frame", carbody: str | None = None,
                       x: float = 0.0) -> list[Element]:
    """Secondary suspension between the frame (centre at x) and the car body (ground if None)."""
    return [
        LateralLink(frame, carbody, x, p.k_sy, p.c_sy),
        YawLink(frame, carbody, p.k_sx * p.l_2**2, p.c_sx * p.l_2**2),
    ]


def drive_elements(drive: Drive, axle: str, x: float, frame: str = "frame") -> tuple[list[Body], list[Element]]:
    """The drive unit at axle x (m): its body and its links to the frame and wheelset.

    A physical drive with h = 0 has no body of its own; the caller lumps its
    mass into the frame (see :func:`lumped_drive_inertia`) and only the
    hollow-shaft coupling to the wheelset remains.
    """
    name, ws = f"drive_{axle}", f"wheelset_{axle}"
    if isinstance(drive, ModalDrive):
        return [Body(name, x, drive.m_d, drive.I_d)], [
            LateralLink(name, frame, x, drive.k_y, drive.c_y),
            YawLink(name, frame, drive.k_psi, drive.c_psi),
        ]
    coupling = [LateralLink(ws, frame if drive.rigid else name, x, drive.k_c)] if drive.k_c > 0 else []
    if drive.rigid:
        return [], coupling
    body = Body(name, x + drive.offset(drive.l_2), drive.m_d, drive.I_d)
    return [body], [
        LateralLink(name, frame, x + drive.offset(0.0), drive.k_j),
        LateralLink(name, frame, x + drive.offset(drive.l), drive.k_h),
        LateralLink(name, frame, x + drive.offset(drive.l_1), 0.0, drive.c_y),
        *coupling,
    ]


def lumped_drive_inertia(drive: Drive, x: float) -> tuple[float, float]:
    """Mass (kg) and yaw inertia about the frame centre (kg m²) of a drive fixed to the frame."""
    x_g = x + (drive.offset(drive.l_2) if isinstance(drive, PhysicalDrive) else 0.0)
    return drive.m_d, drive.I_d + drive.m_d * x_g**2


def bogie_model(p: BogieParams | None = None, case: Case = "flexible",
                front: Drive | None = None, rear: Drive | None = None) -> Model:
    """The bogie of MODEL.md §6 as a model, car body fixed.

    ``case``: "none" (6 DOF), "rigid" (drives lumped into the frame, 6 DOF),
    "single" (one elastically positioned wheelset, frame fixed, 2 DOF) or
    "flexible" (drives ``front``/``rear`` as bodies, 10 DOF). ``front`` defaults to
    the Table 1 modal drive at 3 Hz, ξ = 0.3; ``rear`` defaults to ``front``.
    """
    p = p or BogieParams()
    if case not in CASES:
        raise ValueError(f"case = {case!r}: expected one of {', '.join(CASES)}")
    front = front or ModalDrive()
    rear = rear or front
    drives = {"front": front, "rear": rear}
    x_axle = {"front": p.b, "rear": -p.b}
    rails = [Body(f"rail_{a}", x_axle[a], 1.0, 1.0) for a in AXLES]

    if case == "single":
        bodies, elements = wheelset_elements(p, "front", p.b, None)
        return Model(bodies, elements, prescribed=rails[:1])

    m_f, I_f = p.m_f, p.I_f
    bodies: list[Body] = []
    elements: list[Element] = []
    for a in AXLES:
        b, e = wheelset_elements(p, a, x_axle[a], "frame")
        bodies += b
        elements += e
    drive_bodies: list[Body] = []
    for a in AXLES:
        d = drives[a]
        lump = case == "rigid" or (isinstance(d, PhysicalDrive) and d.rigid)
        if case == "flexible" and not lump:
            b, e = drive_elements(d, a, x_axle[a])
            drive_bodies += b
            elements += e
        elif lump:
            dm, dI = lumped_drive_inertia(d, x_axle[a])
            m_f, I_f = m_f + dm, I_f + dI
            if isinstance(d, PhysicalDrive):
                elements += drive_elements(d, a, x_axle[a])[1]
    bodies.append(Body("frame", 0.0, m_f, I_f))
    elements += secondary_elements(p)
    return Model(bodies + drive_bodies, elements, prescribed=rails)
