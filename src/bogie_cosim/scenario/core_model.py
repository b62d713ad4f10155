"""The core model of a scenario, made from its vehicle (:class:`~bogie_cosim.scenario.vehicle.Vehicle`).

:func:`bogie_of_scenario` (a bogie) and :func:`locomotive_of_scenario` (a locomotive: two bogies
under a car body) build the monolithic :mod:`bogie_core` model from the vehicle's units at the
values the master sets on them, so a co-simulation, the monolithic reference and the eigenvalues
use one parameter object. No FMU is loaded and no instance is found by its name: the vehicle says
which units make a bogie. The drives come from the core's own constructor
(:func:`bogie_core.parameters.drive_from_values`, the one the DriveUnit uses).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any

from bogie_core.bogie import RigidFrame, bogie_model
from bogie_core.locomotive import CARBODY_FIELDS, CarBodyParams, Locomotive, locomotive_model, lumped_frame
from bogie_core.multibody import Model
from bogie_core.parameters import BogieParams, Drive, PhysicalDrive
from bogie_core.saturation import MU, CreepSaturation, creep_law
from bogie_core.wheelrail import settings as contact_settings

from .load import Scenario
from .vehicle import Bogie, Vehicle, resolve

_BOGIE_FIELDS = {f.name for f in fields(BogieParams)}


def _common(vehicle: Vehicle, names: list[str]) -> dict[str, float]:
    """BogieParams fields set on the instances ``names``; every instance must agree."""
    merged: dict[str, tuple[float, str]] = {}
    for name in names:
        for key, value in vehicle.values[name].items():
            if key not in _BOGIE_FIELDS:
                continue
            if key in merged and merged[key][0] != float(value):
                raise ValueError(f"{key} differs between {merged[key][1]} ({merged[key][0]:g}) "
                                 f"and {name} ({float(value):g})")
            merged.setdefault(key, (float(value), name))
    return {k: v for k, (v, _) in merged.items()}


def _x_axles(vehicle: Vehicle, bogie: Bogie) -> tuple[float, ...]:
    """The frame's axle positions ahead of the bogie centre (m), front first; one per wheelset."""
    frame = vehicle.values[bogie.frame]
    n = int(frame["n_axles"])
    if n != len(bogie.wheelsets):
        raise ValueError(f"{bogie.frame}.n_axles = {n}, but the vehicle puts {len(bogie.wheelsets)} "
                         "wheelsets on it")
    return tuple(float(frame[f"x_axle{i}"]) for i in range(1, n + 1))


@dataclass(frozen=True)
class BogieParts:
    """The core's parameter objects of a vehicle of one two-axle bogie on a fixed car body.

    ``params``: the wheelsets' and frame's :class:`~bogie_core.parameters.BogieParams` (``b`` from
    the frame's front axle); ``drives``: (front, rear) at their values, or None for a bogie without
    drives; ``frame``: the frame body when a rigid (h = 0) drive is lumped into the frame's
    parameters (bogie_cosim.scenario.drives), else None."""

    params: BogieParams
    drives: tuple[Drive, Drive] | None
    frame: RigidFrame | None = None


def bogie_parts(vehicle: Vehicle) -> BogieParts:
    """The :class:`BogieParts` of a vehicle of one two-axle bogie and no car body (ValueError otherwise)."""
    if len(vehicle.bogies) != 1 or len(vehicle.bogies[0].wheelsets) != 2 or vehicle.carbody is not None:
        raise ValueError("the bogie's core model needs a vehicle of one two-axle bogie (or one wheelset) "
                         "and no car body")
    bogie = vehicle.bogies[0]
    frame = vehicle.values[bogie.frame]
    b = _x_axles(vehicle, bogie)[0]
    p = BogieParams(**_common(vehicle, [*bogie.wheelsets, bogie.frame]), b=b)
    if not any(bogie.drives):
        return BogieParts(p, None)
    if not all(bogie.drives):
        raise ValueError(f"the bogie's core model needs a drive on both axles or none, {bogie.frame} has one")
    front, rear = (vehicle.drive(d) for d in bogie.drives)
    lumped = any(isinstance(d, PhysicalDrive) and d.rigid for d in (front, rear))
    return BogieParts(p, (front, rear), RigidFrame(p.m_f, float(frame.get("x_cm", 0.0)), p.I_f) if lumped else None)


def bogie_of_vehicle(vehicle: Vehicle) -> Model:
    """The core model of a vehicle of one two-axle bogie on a fixed car body (:func:`bogie_parts`), or of
    one wheelset on a fixed frame (configuration 3)."""
    if not vehicle.bogies and len(vehicle.lone_wheelsets) == 1 and vehicle.carbody is None:
        wheelset = vehicle.lone_wheelsets[0]
        x = float(vehicle.values[wheelset]["x"])
        return bogie_model(BogieParams(**_common(vehicle, [wheelset]), b=x), "single")
    parts = bogie_parts(vehicle)
    if parts.drives is None:
        return bogie_model(parts.params, "none")
    return bogie_model(parts.params, "flexible", *parts.drives, frame=parts.frame)


def locomotive_of_vehicle(vehicle: Vehicle) -> Locomotive:
    """The :class:`~bogie_core.locomotive.Locomotive` of a vehicle of two bogies under a car body.

    The wheelsets and frames must agree on every shared parameter, the two frames on their axle
    positions, and the wheelsets' positions must equal the pivots plus the frames' axle positions
    (the track delay)."""
    if vehicle.carbody is None:
        raise ValueError("the locomotive's core model needs a vehicle with a car body on two bogies")
    first, second = vehicle.bogies
    x_axles, other = _x_axles(vehicle, first), _x_axles(vehicle, second)
    if other != x_axles:
        raise ValueError(f"{second.frame} has axles at {other} m, {first.frame} at {x_axles} m: "
                         "the bogies must be equal")
    wheelsets = [w for b in vehicle.bogies for w in b.wheelsets]
    p = BogieParams(**_common(vehicle, [*wheelsets, first.frame, second.frame]))
    carbody = CarBodyParams(**{k: float(vehicle.values[vehicle.carbody][k]) for k in CARBODY_FIELDS})
    loco = Locomotive(p, x_axles, carbody,
                      tuple(vehicle.drive(d) if d is not None else None for b in vehicle.bogies for d in b.drives),
                      tuple(float(vehicle.values[b.frame].get("x_cm", 0.0)) for b in vehicle.bogies))
    for name, x in zip(wheelsets, loco.axle_positions()):
        if abs(float(vehicle.values[name]["x"]) - x) > 1e-9:
            raise ValueError(f"{name}.x = {vehicle.values[name]['x']} m, but the pivot and frame put its axle "
                             f"at {x:g} m")
    return loco


def core_model(vehicle: Vehicle) -> Model:
    """The monolithic model of a vehicle: a locomotive's (with a car body) or a bogie's.

    A rigid (h = 0) drive of a locomotive must be lumped into its frame's parameters by the
    scenario (:func:`rigid_drive_changes`), so no lumping is added here."""
    if vehicle.carbody is not None:
        return locomotive_model(locomotive_of_vehicle(vehicle), lump=False)
    return bogie_of_vehicle(vehicle)


def bogie_of_scenario(scenario: Scenario) -> Model:
    """:func:`bogie_of_vehicle` of the scenario's vehicle."""
    return bogie_of_vehicle(scenario.vehicle)


def locomotive_of_scenario(scenario: Scenario) -> Model:
    """The monolithic model of a locomotive scenario (:func:`core_model`)."""
    return locomotive_model(locomotive_of_vehicle(scenario.vehicle), lump=False)


def start_values(scenario: Scenario, instance: str, defaults: dict[str, Any]) -> dict[str, Any]:
    """The parameters ``defaults`` of ``instance`` at the values the master will set, without loading its FMU
    (:func:`~bogie_cosim.scenario.vehicle.resolve`, the rule of :func:`orchestrator.wiring.start_values`)."""
    system = scenario.system
    return resolve(defaults, system.shared_parameters, system.instances[instance].parameters)


def rigid_drive_changes(scenario: Scenario) -> dict[str, float]:
    """Frame parameter changes that lump the scenario's rigid (h = 0) drives into the frames.

    The non-elastic connection (docs/model.md §5b, h = 0) has no drive body: like
    configuration 2, the drive's mass and inertia join the frame
    (:func:`bogie_core.locomotive.lumped_frame`); the DriveUnit then only
    carries the hollow-shaft coupling. Empty if no drive is rigid.
    """
    vehicle = scenario.vehicle
    changes: dict[str, float] = {}
    for bogie in vehicle.bogies:
        frame = vehicle.values[bogie.frame]
        drives = [vehicle.drive(d) if d is not None else None for d in bogie.drives]
        if any(isinstance(d, PhysicalDrive) and d.rigid for d in drives):
            p = BogieParams(m_f=float(frame["m_f"]), I_f=float(frame["I_f"]))
            rf = lumped_frame(p, _x_axles(vehicle, bogie), drives)
            changes |= {f"instances.{bogie.frame}.parameters.m_f": rf.mass,
                        f"instances.{bogie.frame}.parameters.I_f": rf.inertia,
                        f"instances.{bogie.frame}.parameters.x_cm": rf.x_cm}
    return changes


#: The amplitude (m) at which the eigenvalue analysis linearises a profile contact: EN 15302's 3 mm.
LINEARISATION_AMPLITUDE = 3e-3


def _one_law(scenario: Scenario, defaults: dict[str, Any], make: Callable[[str, dict[str, Any]], Any],
             what: str, law: str) -> Any:
    """``make(wheelset, its values of defaults)`` of every wheelset of the scenario, which must give one law
    (equal, or the same object; None for none); ValueError naming ``what`` when they differ."""
    laws = [make(name, start_values(scenario, name, defaults)) for name in scenario.vehicle.wheelsets]
    if any(other != laws[0] for other in laws):
        raise ValueError(f"the wheelsets' {what} differ: the core model takes one {law}")
    return laws[0] if laws else None


def contact_values(scenario: Scenario) -> dict[str, dict[str, Any]]:
    """wheelset -> its contact parameters (``contact_model``, the profiles, inclination, gauge, ...) at the
    values the master sets (the vehicle's values hold the core model's parameters only)."""
    return {name: start_values(scenario, name, contact_settings.parameter_defaults())
            for name in scenario.vehicle.wheelsets}


def profile_law(scenario: Scenario):
    """The profile contact law of the scenario's wheelsets when they run ``contact_model = "profile"``
    (:func:`bogie_core.wheelrail.settings.profile_law` of their parameters, as the WheelRail unit builds
    it), None when they run the conicity model. ValueError when they differ: the core model takes one."""
    def make(name: str, values: dict[str, Any]):
        model = values[contact_settings.CONTACT_MODEL]
        if model not in contact_settings.CONTACT_MODELS:
            raise ValueError(f"{name}.contact_model = {model!r}: expected "
                             f"{' or '.join(map(repr, contact_settings.CONTACT_MODELS))}")
        if model != "profile":
            return None
        p = scenario.vehicle.values[name]
        return contact_settings.profile_law(contact_settings.settings_of(values),
                                            *(float(p[k]) for k in ("P_0", "r_0", "l_0", "f_xi", "f_eta")))

    return _one_law(scenario, contact_settings.parameter_defaults(), make, "contact models or profiles",
                    "contact law")


def creep_saturation(scenario: Scenario) -> CreepSaturation | None:
    """The creep saturation of the scenario's wheelsets (their ``creep_model`` and ``mu``, as the WheelRail
    unit takes them: :func:`bogie_core.saturation.creep_law`), None for linear creep. ValueError when
    they differ."""
    return _one_law(scenario, {"creep_model": "linear", "mu": MU},
                    lambda name, v: creep_law(str(v["creep_model"]), float(v["mu"]),
                                              float(scenario.vehicle.values[name]["P_0"])),
                    "creep models", "creep law")


def linear_model(scenario: Scenario, amplitude: float = LINEARISATION_AMPLITUDE) -> tuple[Model, str]:
    """(the model of the eigenvalue analysis, a note of its contact linearisation): the core model
    (:func:`core_model`), with a profile contact linearised by :func:`profile_linearisation`.
    The note is empty for the conicity model."""
    model = core_model(scenario.vehicle)
    linearise, note = profile_linearisation(scenario, amplitude)
    return (model if linearise is None else linearise(model)), note


def profile_linearisation(scenario: Scenario, amplitude: float = LINEARISATION_AMPLITUDE
                          ) -> tuple[Callable[[Model], Model] | None, str]:
    """(the map of a core model of the scenario's bogie to the same model with the wheelsets' profile
    contact linearised about the centred position at the equivalent conicity of ``amplitude`` (m;
    :func:`bogie_core.monolithic.profile_linearised`), the note of the λ_e that gave); (None, "") for
    the conicity model."""
    from bogie_core.monolithic import profile_linearised

    law = profile_law(scenario)
    if law is None:
        return None, ""
    lam = law.equivalent_conicity(amplitude)
    return (lambda model: profile_linearised(model, law, amplitude)), (
        f"profile contact linearised at lambda_e = {lam:.4f} (EN 15302, amplitude {amplitude * 1e3:g} mm)")
