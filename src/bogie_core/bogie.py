"""Assembly of the paper's bogie (docs/model.md §4–6) as a :class:`~bogie_core.multibody.Model`.

Bodies are named ``wheelset_front``, ``wheelset_rear``, ``frame``, ``drive_front``,
``drive_rear``; the prescribed rails ``rail_front``/``rail_rear`` carry the track
alignment at each axle. The car body is fixed (the ground), as in the paper.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

from .contact import ContactLaw
from .multibody import Body, Contact, Element, LateralLink, Model, YawLink
from .parameters import BogieParams, Drive, ModalDrive, PhysicalDrive

Case = Literal["none", "rigid", "single", "flexible"]
CASES: tuple[Case, ...] = ("none", "rigid", "single", "flexible")
AXLES = ("front", "rear")


@dataclass(frozen=True)
class Configuration:
    """One of the configurations of docs/model.md §6."""

    number: int
    case: Case
    label: str
    front: ModalDrive | None = None
    rear: ModalDrive | None = None


#: The six configurations of the paper's §1.2 (docs/model.md §6).
CONFIGURATIONS: dict[int, Configuration] = {
    1: Configuration(1, "none", "no drive system"),
    2: Configuration(2, "rigid", "drive fixed non-flexibly to the frame"),
    3: Configuration(3, "single", "single wheelset with elastic positioning"),
    4: Configuration(4, "flexible", "flexible, f_y = 3 Hz, xi_y = 1.0", ModalDrive(3.0, 1.0), ModalDrive(3.0, 1.0)),
    5: Configuration(5, "flexible", "flexible, f_y = 3 Hz, xi_y = 0.3", ModalDrive(3.0, 0.3), ModalDrive(3.0, 0.3)),
    6: Configuration(6, "flexible", "flexible, f_y = 4 Hz, xi_y = 0.3", ModalDrive(4.0, 0.3), ModalDrive(4.0, 0.3)),
}


def primary_elements(p: BogieParams, wheelset: str, x: float, frame: str | None) -> list[Element]:
    """Primary suspension (docs/model.md §4) between ``wheelset`` at x (m) and ``frame``."""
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
    mass into the frame (see :func:`rigid_frame`) and only the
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


def drive_centre(drive: Drive, x: float) -> float:
    """Longitudinal position (m) of the drive's centre of mass; the drive's axle is at x."""
    return x + (drive.offset(drive.l_2) if isinstance(drive, PhysicalDrive) else 0.0)


@dataclass(frozen=True)
class RigidFrame:
    """A frame with drives fixed to it: total mass (kg), centre of mass x_cm (m ahead of the
    bogie centre) and yaw inertia about that centre (kg m²)."""

    mass: float
    x_cm: float
    inertia: float


def rigid_frame(m_f: float, I_f: float, drives: list[tuple[Drive, float]], x_f: float = 0.0) -> RigidFrame:
    """Lump ``drives`` [(drive, axle x)] into a frame of mass m_f, inertia I_f about its centre x_f.

    The drives' centres of mass need not be symmetric (a physical drive's sits
    σ(l_2 - l_3) from its axle), so the assembly's centre of mass moves to
    x_cm and its inertia is taken about x_cm (parallel-axis theorem). Keeping
    the body at x_cm keeps the mass matrix diagonal; about any other point it
    would couple lateral and yaw.
    """
    parts = [(m_f, x_f, I_f)] + [(d.m_d, drive_centre(d, x), d.I_d) for d, x in drives]
    mass = sum(m for m, _, _ in parts)
    x_cm = sum(m * xg for m, xg, _ in parts) / mass
    return RigidFrame(mass, x_cm, sum(i + m * (xg - x_cm) ** 2 for m, xg, i in parts))


def bogie_model(p: BogieParams | None = None, case: Case = "flexible",
                front: Drive | None = None, rear: Drive | None = None, *,
                frame: RigidFrame | None = None) -> Model:
    """The bogie of docs/model.md §6 as a model, car body fixed.

    ``case``: "none" (6 DOF), "rigid" (drives lumped into the frame, 6 DOF),
    "single" (one elastically positioned wheelset, frame fixed, 2 DOF) or
    "flexible" (drives ``front``/``rear`` as bodies, 10 DOF). ``front`` defaults to
    the Table 1 modal drive at 3 Hz, ξ = 0.3; ``rear`` defaults to ``front``.
    A physical drive with h = 0 is lumped into the frame like "rigid" does; the
    frame body then sits at the assembly's centre of mass (:func:`rigid_frame`),
    which is off the bogie centre when the drives' centres are not symmetric,
    so ``frame.y`` is the lateral displacement there. ``frame`` gives that
    frame body directly when ``p.m_f``/``p.I_f`` already include the lumped
    drives (a co-simulation scenario lumps them into the BogieFrame's
    parameters, docs/drive.md §2); the hollow-shaft couplings are added either way.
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

    bodies: list[Body] = []
    elements: list[Element] = []
    for a in AXLES:
        b, e = wheelset_elements(p, a, x_axle[a], "frame")
        bodies += b
        elements += e
    drive_bodies: list[Body] = []
    lumped: list[tuple[Drive, float]] = []
    for a in AXLES:
        d = drives[a]
        if case == "rigid" or (case == "flexible" and isinstance(d, PhysicalDrive) and d.rigid):
            lumped.append((d, x_axle[a]))
            if isinstance(d, PhysicalDrive):  # the hollow-shaft coupling stays, now frame to wheelset
                elements += drive_elements(replace(d, h=0.0), a, x_axle[a])[1]
        elif case == "flexible":
            b, e = drive_elements(d, a, x_axle[a])
            drive_bodies += b
            elements += e
    frame = frame or rigid_frame(p.m_f, p.I_f, lumped)
    bodies.append(Body("frame", frame.x_cm, frame.mass, frame.inertia))
    elements += secondary_elements(p)
    return Model(bodies + drive_bodies, elements, prescribed=rails)
