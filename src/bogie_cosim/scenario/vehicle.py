"""The vehicle of a scenario, typed: which units, where, connected how, with the core's parameters.

A scenario file describes its vehicle in a ``[vehicle]`` table::

    [vehicle.bogies.frame]                              # a BogieFrame instance "frame"
    wheelsets = ["wheelset_front", "wheelset_rear"]     # on its axle slots 1, 2 (front first)
    drives = ["drive_front", "drive_rear"]              # on the same slots (optional)

    [vehicle]
    carbody = "carbody"     # a CarBody on the bogies' secondary suspensions (bogie j at pivot j)
    wheelsets = ["wheelset_front"]                      # wheelsets on a fixed frame (no bogie)

:func:`vehicle_section` reads it into a :class:`Vehicle`, and :func:`generate_system` writes the
FMI system from it: the instances (wheelsets, frames, car body, drives, in that order; an instance's
``fmu`` defaults to its unit) and the connections between them (fmus/README.md). A system written
as instances and connections only (another tool's SSP, a hand-written file) declares its units by
their FMU files: :func:`declared_vehicle` reads those. Either way the vehicle is built once, when
the scenario is loaded, and :meth:`Vehicle.with_values` gives it the values the master sets: the
core's defaults of each unit, then the system's shared parameters, then the instance's own (the
rule of :func:`orchestrator.wiring.start_values`). The units' parameter values are checked once, on
the scenario table (:func:`check_unit_values`, with the range table :func:`model_parameter_units`),
and a ``[vehicle]`` table's vehicle takes them straight from that table (:func:`vehicle_of_table`).
The core model and the run's summary are made
from the vehicle (:mod:`bogie_cosim.scenario.core_model`), never from instance names or FMUs.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from functools import cache
from pathlib import PurePath
from typing import Any

from bogie_core.absorber import AbsorberParams
from bogie_core.locomotive import CarBodyParams, carbody_parameter_defaults
from bogie_core.parameters import (
    DRIVE_SETTINGS,
    MAX_SCENARIO_MAGNITUDE,
    MODAL_DRIVE_FIELDS,
    PHYSICAL_DRIVE_FIELDS,
    BogieParams,
    Drive,
    ModalDrive,
    PhysicalDrive,
    drive_from_values,
    drive_parameter_defaults,
    frame_parameter_defaults,
    wheelset_parameter_defaults,
)
from orchestrator import config as C
from orchestrator.errors import ConfigError

WHEELSET, FRAME, DRIVE, CARBODY = "WheelRail", "BogieFrame", "DriveUnit", "CarBody"
#: unit -> the core's defaults of its parameters (the ones the core model reads)
UNIT_DEFAULTS = {WHEELSET: wheelset_parameter_defaults, FRAME: frame_parameter_defaults,
                 DRIVE: drive_parameter_defaults, CARBODY: carbody_parameter_defaults}
#: Most axles a BogieFrame carries.
MAX_AXLES = 3

Values = dict[str, dict[str, Any]]
#: a frame's input port from a wheelset or drive on its slot i: wheelset<i>.y, drive<i>.F, ...
_SLOT = re.compile(r"(wheelset|drive)(\d+)\.")


@dataclass(frozen=True)
class Bogie:
    """A frame, its wheelsets on slots 1.. (front first) and the drive on each slot (None: none)."""

    frame: str
    wheelsets: tuple[str, ...]
    drives: tuple[str | None, ...]

    def slots(self) -> list[tuple[int, str, str | None]]:
        """(slot, wheelset, drive) of each axle, slot 1 in front."""
        return [(i, w, d) for i, (w, d) in enumerate(zip(self.wheelsets, self.drives), 1)]


@dataclass(frozen=True)
class Vehicle:
    """The units of a scenario and how they are assembled.

    ``units``: instance -> unit (:data:`UNIT_DEFAULTS`' keys), in the system's order; ``bogies``
    front first; ``carbody`` the car body's instance (None: fixed); ``lone_wheelsets``: the wheelsets
    on a fixed frame. ``values``: instance -> parameters at the values the master sets (:meth:`with_values`).
    """

    units: dict[str, str]
    bogies: tuple[Bogie, ...] = ()
    carbody: str | None = None
    lone_wheelsets: tuple[str, ...] = ()
    values: Values = field(default_factory=dict)

    def of(self, unit: str) -> list[str]:
        """The instances of ``unit``, in the system's order."""
        return [n for n, u in self.units.items() if u == unit]

    @property
    def wheelsets(self) -> list[str]:
        """Every wheelset, front first (largest axle position ``x``)."""
        names = self.of(WHEELSET)
        return sorted(names, key=lambda n: -float(self.values.get(n, {}).get("x", 0.0)))

    @property
    def drives(self) -> list[str]:
        """Every drive, in the system's order."""
        return self.of(DRIVE)

    def drive(self, name: str) -> Drive:
        """The core's drive of the DriveUnit ``name`` at its values."""
        values = self.values[name]
        return drive_from_values(values.get("parameterization", "modal"), values)

    def summary(self) -> dict[str, dict[str, list[str]]]:
        """frame -> its "wheelsets" (front first) and "drives" (system order), for summary.json."""
        order = {n: k for k, n in enumerate(self.units)}
        return {b.frame: {"wheelsets": list(b.wheelsets),
                          "drives": sorted((d for d in b.drives if d is not None), key=order.get)}
                for b in self.bogies}

    def with_values(self, shared: Mapping[str, Any], own: Mapping[str, Mapping[str, Any]]) -> Vehicle:
        """This vehicle with each unit's parameters at the values the master sets: the core's defaults
        of the unit, then ``shared`` (the system's parameters) it has, then ``own[instance]``."""
        return replace(self, values={name: resolve(unit_defaults(unit), shared, own.get(name, {}))
                                     for name, unit in self.units.items()})


@cache
def _defaults(unit: str) -> tuple[tuple[str, Any], ...]:
    return tuple(UNIT_DEFAULTS[unit]().items())


def unit_defaults(unit: str) -> dict[str, Any]:
    """``UNIT_DEFAULTS[unit]()``, made once per process (the core's constant defaults, numbers and
    strings): a new dict at every call, in the same order."""
    return dict(_defaults(unit))


def resolve(defaults: Mapping[str, Any], shared: Mapping[str, Any], own: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters ``defaults`` at the values the master sets: ``shared`` (the system's parameters)
    over the defaults, then the instance's ``own``, each where the defaults have the name."""
    return {**defaults, **{k: v for k, v in shared.items() if k in defaults},
            **{k: v for k, v in own.items() if k in defaults}}


def vehicle_of(system: Any) -> Vehicle:
    """The system's :func:`declared_vehicle` at the values the system's master sets."""
    own = {n: inst.parameters for n, inst in system.instances.items()}
    return declared_vehicle(system).with_values(system.shared_parameters, own)


def vehicle_of_table(vehicle: Vehicle, data: dict[str, Any]) -> Vehicle:
    """``vehicle`` at the values the scenario table ``data`` sets (checked by :func:`check_unit_values`
    and the system): its shared ``[parameters]``, then each instance's own.

    A ``[vehicle]`` table's frames must have as many axles (``n_axles``) as it puts wheelsets on them."""
    own = {n: spec.get("parameters", {}) for n, spec in data["instances"].items()}
    vehicle = vehicle.with_values(data.get("parameters", {}), own)
    for b in vehicle.bogies:
        n = vehicle.values[b.frame]["n_axles"]
        if type(n) is int and n != len(b.wheelsets):  # another type is refused as the FMU's parameter
            own_value = "n_axles" in own.get(b.frame, {})
            raise ConfigError(f"instances.{b.frame}.parameters.n_axles" if own_value else "parameters.n_axles",
                              f"{n} axles, but vehicle.bogies.{b.frame}.wheelsets puts {len(b.wheelsets)} "
                              "wheelsets on the frame")
    return vehicle


def _names(table: dict[str, Any], key: str, where: str, optional: bool = False) -> list[Any]:
    """A list of instance names (strings; None allowed with ``optional``)."""
    value = table.get(key, [])
    ok = isinstance(value, list) and all(isinstance(v, str) or (optional and v is None) for v in value)
    if not ok:
        raise ConfigError(f"{where}.{key}", f"expected a list of instance names, got {value!r}")
    return value


def vehicle_section(section: Any) -> Vehicle:
    """The :class:`Vehicle` of a scenario's ``[vehicle]`` table (module docstring)."""
    if not isinstance(section, dict):
        raise ConfigError("vehicle", "expected a table")
    C.check_keys(section, ("bogies", "carbody", "wheelsets"), "vehicle")
    tables = section.get("bogies", {})
    if not isinstance(tables, dict):
        raise ConfigError("vehicle.bogies", "expected a table of bogies by frame instance")
    bogies = []
    for frame, spec in tables.items():
        where = f"vehicle.bogies.{frame}"
        if not isinstance(spec, dict):
            raise ConfigError(where, "expected a table")
        C.check_keys(spec, ("wheelsets", "drives"), where)
        wheelsets = _names(spec, "wheelsets", where)
        if not 1 <= len(wheelsets) <= MAX_AXLES:
            raise ConfigError(f"{where}.wheelsets", f"expected 1 to {MAX_AXLES} wheelsets, got {len(wheelsets)}")
        drives = _names(spec, "drives", where, optional=True) or [None] * len(wheelsets)
        if len(drives) != len(wheelsets):
            raise ConfigError(f"{where}.drives", f"expected one drive per wheelset ({len(wheelsets)}), "
                                                 f"got {len(drives)}")
        bogies.append(Bogie(frame, tuple(wheelsets), tuple(drives)))
    carbody = section.get("carbody")
    if carbody is not None and not isinstance(carbody, str):
        raise ConfigError("vehicle.carbody", f"expected an instance name, got {carbody!r}")
    if carbody is not None and len(bogies) != 2:
        raise ConfigError("vehicle.carbody", f"a car body rests on two bogies, the vehicle has {len(bogies)}")
    lone = _names(section, "wheelsets", "vehicle")
    units = {w: WHEELSET for b in bogies for w in b.wheelsets}
    units |= {w: WHEELSET for w in lone}
    units |= {b.frame: FRAME for b in bogies}
    if carbody is not None:
        units[carbody] = CARBODY
    units |= {d: DRIVE for b in bogies for d in b.drives if d is not None}
    given = [*(w for b in bogies for w in b.wheelsets), *lone, *(b.frame for b in bogies),
             *([carbody] if carbody else []), *(d for b in bogies for d in b.drives if d is not None)]
    if len(given) != len(units):
        twice = sorted({n for n in given if given.count(n) > 1})
        raise ConfigError("vehicle", f"{', '.join(twice)} named for more than one place")
    if not units:
        raise ConfigError("vehicle", "no units: give bogies or wheelsets")
    return Vehicle(units, tuple(bogies), carbody, tuple(lone))


def connections(vehicle: Vehicle) -> list[tuple[str, str]]:
    """(from, to) of every connection between the vehicle's units (ports of fmus/README.md)."""
    out = []
    for b in vehicle.bogies:
        f = b.frame
        for i, w, _ in b.slots():  # primary suspension, both sides
            out += [(f"{f}.axle{i}.y", f"{w}.frame.y"), (f"{f}.psi", f"{w}.frame.psi"),
                    (f"{w}.y", f"{f}.wheelset{i}.y"), (f"{w}.psi", f"{f}.wheelset{i}.psi")]
    for b in vehicle.bogies:
        f = b.frame
        for i, w, d in b.slots():  # drive suspension on the frame, hollow shaft to the wheelset
            if d is not None:
                out += [(f"{f}.axle{i}.y", f"{d}.frame.y"), (f"{f}.psi", f"{d}.frame.psi"),
                        (f"{w}.y", f"{d}.wheelset.y"), (f"{d}.F_frame", f"{f}.drive{i}.F"),
                        (f"{d}.M_frame", f"{f}.drive{i}.M"), (f"{d}.F_wheelset", f"{w}.F_drive")]
    if vehicle.carbody is not None:
        c = vehicle.carbody
        for j, b in enumerate(vehicle.bogies, 1):  # secondary suspension at pivot j
            f = b.frame
            out += [(f"{f}.carbody.F", f"{c}.bogie{j}.F"), (f"{f}.carbody.M", f"{c}.bogie{j}.M"),
                    (f"{c}.pivot{j}.y", f"{f}.carbody.y"), (f"{c}.psi", f"{f}.carbody.psi")]
    return out


def generate_system(data: dict[str, Any], vehicle: Vehicle) -> None:
    """Write the vehicle's instances and connections into the scenario table ``data``.

    The instances come first, in the vehicle's order, each with ``fmu`` = its unit unless the file
    names another FMU; instances the file adds beside the vehicle follow. The vehicle's connections
    come before the file's own."""
    given = data.get("instances", {})
    if not isinstance(given, dict):
        raise ConfigError("instances", "expected a table")
    instances = {}
    for name, unit in vehicle.units.items():
        spec = given.get(name, {})
        if not isinstance(spec, dict):
            raise ConfigError(f"instances.{name}", "expected a table")
        instances[name] = {"fmu": unit, **spec}
    data["instances"] = {**instances, **{k: v for k, v in given.items() if k not in instances}}
    own = data.get("connections", [])
    if not isinstance(own, list):
        raise ConfigError("connections", "expected an array of tables")
    data["connections"] = [{"from": a, "to": b} for a, b in connections(vehicle)] + own


def unit_of(fmu: Any) -> str | None:
    """The unit an instance's FMU file is, by its name (``WheelRail``, ``.../WheelRail.fmu``), or None."""
    stem = PurePath(str(fmu)).stem
    return stem if stem in UNIT_DEFAULTS else None


def declared_vehicle(system: Any) -> Vehicle:
    """The vehicle of a system given as instances and connections (no ``[vehicle]`` table): the units
    its instances' FMU files declare, each frame with the wheelsets and drives connected to its slots
    (``<frame>.wheelset<i>.y``, ``<frame>.drive<i>.F``), the car body connected to the frames."""
    units = {n: u for n, inst in system.instances.items() if (u := unit_of(inst.fmu)) is not None}
    slots: dict[str, dict[str, dict[int, str]]] = {n: {"wheelset": {}, "drive": {}}
                                                   for n, u in units.items() if u == FRAME}
    carbody = None
    for c in system.connections:
        (src, _), (dst, port) = c.src, c.dst
        if dst not in slots:
            continue
        slot = _SLOT.match(port)
        if slot and units.get(src) in (WHEELSET, DRIVE):
            slots[dst][slot.group(1)].setdefault(int(slot.group(2)), src)
        elif port.startswith("carbody.") and units.get(src) == CARBODY:
            carbody = src
    bogies = []
    for frame, found in slots.items():
        n = max(found["wheelset"], default=0)
        axles = [i for i in range(1, n + 1) if i in found["wheelset"]]
        bogies.append(Bogie(frame, tuple(found["wheelset"][i] for i in axles),
                            tuple(found["drive"].get(i) for i in axles)))
    on_frames = {w for b in bogies for w in b.wheelsets}
    lone = tuple(n for n, u in units.items() if u == WHEELSET and n not in on_frames)
    return Vehicle(units, tuple(bogies), carbody, lone)


#: Every model parameter of the DriveUnit, in its order.
DRIVE_PARAMETERS = (*MODAL_DRIVE_FIELDS, *PHYSICAL_DRIVE_FIELDS, "sigma")
#: DriveUnit parameters each parameterisation ignores (m_d, I_d and x are used by both).
UNUSED_BY = {"modal": (*PHYSICAL_DRIVE_FIELDS, "sigma"),
             "physical": tuple(n for n in MODAL_DRIVE_FIELDS if n not in ("m_d", "I_d"))}


@cache
def model_parameter_units() -> dict[str, str]:
    """The range table: parameter name -> SI unit of every field of the core's parameter objects
    (each bounded by :data:`~bogie_core.parameters.MAX_SCENARIO_MAGNITUDE` in that unit)."""
    units: dict[str, str] = {}
    for cls in (BogieParams, ModalDrive, PhysicalDrive, CarBodyParams, AbsorberParams):
        for f in fields(cls):
            if "unit" in f.metadata:
                units.setdefault(f.name, f.metadata["unit"])
    return units


def parameter_tables(data: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(dotted key, table) of the scenario's shared ``[parameters]`` and of each instance's."""
    tables = [("parameters", data.get("parameters"))]
    instances = data.get("instances")
    if isinstance(instances, dict):
        tables += [(f"instances.{name}.parameters", spec.get("parameters"))
                   for name, spec in instances.items() if isinstance(spec, dict)]
    return [(where, table) for where, table in tables if isinstance(table, dict)]


def check_unit_values(data: dict[str, Any], given: set[str],
                      presets: Mapping[str, Mapping[str, Any]] | None = None) -> list[str]:
    """Check the units' parameter values of the scenario table ``data`` once, before anything uses
    them; returns notes. ``presets``: instance -> the DriveUnit parameters its ``[drives]`` entry sets
    (:func:`~bogie_cosim.scenario.drives.drive_parameters`). Refused in one :class:`ConfigError` naming
    the key:

    * a DriveUnit parameter its parameterisation ignores (``c_y`` of a modal drive, ``f_y`` of a
      physical one) where ``given`` (the dotted paths set by ``--set`` or typed changes) sets it: it
      would change nothing. Such a value from the scenario file is reported in a note instead;
    * a model parameter (shared or an instance's) whose magnitude exceeds
      :data:`~bogie_core.parameters.MAX_SCENARIO_MAGNITUDE` in its SI unit (:func:`model_parameter_units`).

    A value the unit's own rules refuse (a mass <= 0, ...) is refused by the unit when the master sets
    it (a sweep records that point as failed and runs the others)."""
    presets = presets or {}
    notes = _check_drive_parameterisation(data, given, presets)
    units = model_parameter_units()
    for where, table in parameter_tables(data):
        for name, raw in table.items():
            value = C.real_or_none(raw)
            if name not in units or value is None or not math.isfinite(value):
                continue
            if abs(value) > MAX_SCENARIO_MAGNITUDE:
                unit = f" {units[name]}" if units[name] else ""
                raise ConfigError(f"{where}.{name}", f"{value:g}{unit} is beyond the model's range "
                                                     f"(magnitude at most {MAX_SCENARIO_MAGNITUDE:g} in SI units)")
    return notes


def _check_drive_parameterisation(data: dict[str, Any], given: set[str],
                                  presets: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """The DriveUnit part of :func:`check_unit_values`: one note per drive given ignored values."""
    instances = data.get("instances")
    shared = data.get("parameters") if isinstance(data.get("parameters"), dict) else {}
    notes: list[str] = []
    if not isinstance(instances, dict):
        return notes
    for inst, spec in instances.items():
        if not isinstance(spec, dict) or unit_of(spec.get("fmu")) != DRIVE:
            continue
        own = spec.get("parameters")
        if not isinstance(own, dict) and inst not in presets:
            continue
        params = {**(own if isinstance(own, dict) else {}), **presets.get(inst, {})}
        kind = params.get("parameterization", shared.get("parameterization", DRIVE_SETTINGS["parameterization"]))
        unused = [name for name in UNUSED_BY.get(kind, ()) if name in params]
        for name in unused:
            if f"instances.{inst}.parameters.{name}" in given:
                other = "physical" if kind == "modal" else "modal"
                raise ConfigError(f"instances.{inst}.parameters.{name}",
                                  f"not used by a {kind} drive (only by a {other} one), so it would change "
                                  f"nothing; the {kind} drive uses "
                                  f"{', '.join(n for n in DRIVE_PARAMETERS if n not in UNUSED_BY[kind])}")
        if unused:
            notes.append(f"{inst}: {', '.join(unused)} not used by its {kind} parameterisation (ignored)")
    return notes
