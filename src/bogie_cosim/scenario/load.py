"""Bogie scenarios: a system description (orchestrator TOML) plus bogie sections.

A scenario file may ``include`` another (paths relative to the including file, else the
shipped file of that name, :mod:`bogie_cosim.scenario.shipped`; tables merge, arrays of
tables concatenate, values override) and adds:

* ``[speed]``: ``kmh`` or ``ms`` for a constant running speed, or a ramp
  (``from_kmh``, ``to_kmh``, ``start_s``, ``duration_s``) applied to every
  input ``v`` of the wheel–rail instances;
* ``[track]``: ``irregularity`` (a spectrum name, docs/model.md §9) or ``file``
  (CSV ``distance_m, alignment_m``, relative to the scenario file), ``seed``,
  ``wavelength_min_m``, ``wavelength_max_m``, ``length`` (m, default: the
  distance run plus a margin) and ``taper_m``, set on every wheel–rail instance.
* ``[vehicle]``: the bogies, wheelsets, drives and car body and how they are assembled; the
  system's instances and connections between them are generated from it
  (:mod:`bogie_cosim.scenario.vehicle`);
* ``[drives.<instance>]``: a Table 2 drive unit by preset (``preset = "A"``
  plus overrides), turned into that instance's parameters
  (:mod:`bogie_cosim.scenario.drives`).

``--set dotted.key=VALUE`` overrides are applied to the merged table before it
is validated, exactly like values in the file.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestrator import config as C
from orchestrator.errors import ConfigError
from orchestrator.system import TOP_KEYS, System, system_from_dict

from .carried import absolute_files
from .changes import SPEED_REPLACES, ChangesLike, ScenarioChanges
from .checks import check_scenario
from .drives import apply_drives
from .shipped import locate
from .vehicle import DRIVE, Vehicle, generate_system, unit_of, vehicle_of, vehicle_of_table, vehicle_section

MAX_INCLUDE_DEPTH = 8
BOGIE_SECTIONS = ("speed", "track", "drives", "include", "vehicle")
TRACK_KEYS = ("irregularity", "file", "seed", "wavelength_min_m", "wavelength_max_m", "length", "taper_m",
              "fade_in_m", "assess_from_m")
#: Generated track beyond the distance the front axle runs (m), when ``[track] length`` is not given.
TRACK_MARGIN = 50.0


#: Scenario files :func:`load_scenario` read in this process (resolved paths, in first-load order):
#: ``reproduce`` clears it before a stage and records the stage's base scenarios from it.
LOADED: dict[Path, None] = {}


@dataclass
class Scenario:
    """A loaded scenario: the system to run, its vehicle and the merged table it came from."""

    system: System
    data: dict[str, Any]
    vehicle: Vehicle
    path: Path | None = None
    speed_ms: float | None = None
    notes: list[str] = field(default_factory=list)
    track: dict[str, Any] | None = None
    #: the ``--set`` overrides and the typed changes as given (recorded in summary.json)
    overrides: list[str] = field(default_factory=list)
    changes: dict[str, Any] = field(default_factory=dict)


def merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """Deep merge: tables recursively, arrays of tables concatenated, other values replaced."""
    out = C.plain_copy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        elif isinstance(value, list) and isinstance(out.get(key), list) and all(isinstance(v, dict) for v in value):
            out[key] = out[key] + C.plain_copy(value)
        else:
            out[key] = C.plain_copy(value)
    return out


#: the texts of an include chain (file, text; the including file first) -> its merged table
_MERGED: dict[tuple[tuple[str, str], ...], dict[str, Any]] = {}


def read_with_includes(path: Path) -> dict[str, Any]:
    """The TOML table of ``path`` merged over its ``include`` chain (the caller owns it).

    The files are read at every call; a chain of the same files with the same texts is merged once
    per process."""
    chain = include_chain(Path(path))
    key = tuple((str(p), text) for p, text in chain)
    merged = _MERGED.get(key)
    if merged is None:
        merged = _merge_chain(chain)
        if len(_MERGED) > 32:
            _MERGED.clear()
        _MERGED[key] = merged
    return C.plain_copy(merged)


def include_chain(path: Path) -> list[tuple[Path, str]]:
    """(file, text) of ``path`` and of the files it includes, one after the other."""
    chain: list[tuple[Path, str]] = []
    while True:
        if len(chain) > MAX_INCLUDE_DEPTH:
            raise ConfigError(str(path), f"more than {MAX_INCLUDE_DEPTH} nested includes")
        text = C.read_toml_text(path)
        chain.append((path, text))
        inc = C.parse_toml_shared(text, str(path)).get("include")
        if inc is None:
            return chain
        if not isinstance(inc, str):
            raise ConfigError(f"{path}: include", f"expected a file name, got {inc!r}")
        path = locate(path.parent, inc, f"{path.name}: include")


def _merge_chain(chain: list[tuple[Path, str]]) -> dict[str, Any]:
    """Each file's table merged over the tables of the files it includes (``chain``: the including
    file first); a file's speed spelling replaces its include's."""
    base: dict[str, Any] | None = None
    for path, text in reversed(chain):
        data = C.parse_toml_text(text, str(path))
        data.pop("include", None)
        if base is None:
            base = data
            continue
        speed, included = data.get("speed"), base.get("speed")
        if isinstance(speed, dict) and isinstance(included, dict):
            for key in speed:
                for other in SPEED_REPLACES.get(key, ()):
                    if other not in speed:
                        included.pop(other, None)
        base = merge(base, data)
    return base


def apply_speed(data: dict[str, Any]) -> float | None:
    """Turn ``[speed]`` into the input ``v`` (m/s) or a ramp manipulator; returns the initial speed.
    Its range is checked by :func:`~bogie_cosim.scenario.checks.check_scenario`."""
    speed = data.pop("speed", None)
    if speed is None:
        return None
    if not isinstance(speed, dict):
        raise ConfigError("speed", "expected a table")
    C.check_keys(speed, ("kmh", "ms", "from_kmh", "to_kmh", "start_s", "duration_s"), "speed")
    given = [k for k in ("kmh", "ms", "from_kmh") if k in speed]
    if len(given) > 1 or ("to_kmh" in speed and given and given[0] != "from_kmh"):
        raise ConfigError("speed", f"sets both {' and '.join(given if len(given) > 1 else [*given, 'to_kmh'])}: "
                                   "give one of kmh, ms or a ramp (from_kmh, to_kmh)")
    if "from_kmh" in speed or "to_kmh" in speed:
        v0 = C.number(speed, "from_kmh", "speed", positive=True) / 3.6
        v1 = C.number(speed, "to_kmh", "speed", positive=True) / 3.6
        start = C.number(speed, "start_s", "speed", 0.0, nonneg=True)
        duration = C.number(speed, "duration_s", "speed", positive=True)
        data.setdefault("manipulators", []).append(
            {"type": "ramp", "target": "*.v", "start": start, "duration": duration,
             "from_value": v0, "to_value": v1})
        v = v0
    elif "kmh" in speed:
        v = C.number(speed, "kmh", "speed", positive=True) / 3.6
    else:
        v = C.number(speed, "ms", "speed", positive=True)
    data.setdefault("inputs", {})["v"] = v
    return v


def _max_speed(data: dict[str, Any]) -> float | None:
    """Highest speed (m/s) of ``[speed]`` or ``[inputs] v``, if it can be read."""
    speed = data.get("speed")
    values = []
    if isinstance(speed, dict):
        values += [speed[k] / 3.6 for k in ("kmh", "from_kmh", "to_kmh") if isinstance(speed.get(k), (int, float))]
        if isinstance(speed.get("ms"), (int, float)):
            values.append(speed["ms"])
    v = data.get("inputs", {}).get("v") if isinstance(data.get("inputs"), dict) else None
    if isinstance(v, (int, float)):
        values.append(v)
    values = [float(x) for x in values if not isinstance(x, bool) and x > 0]
    return max(values) if values else None


def default_track_length(data: dict[str, Any]) -> float:
    """Distance run at the highest speed over the run, plus ``TRACK_MARGIN`` (m); 1000 m if unknown."""
    sim = data.get("simulation", {}) if isinstance(data.get("simulation"), dict) else {}
    v, stop, start = _max_speed(data), sim.get("stop"), sim.get("start", 0.0)
    if v is None or not all(is_real(x) for x in (stop, start)):
        return 1000.0
    return math.ceil(v * max(float(stop) - float(start), 0.0) + TRACK_MARGIN)


def apply_track(data: dict[str, Any], base: Path) -> dict[str, Any] | None:
    """Turn ``[track]`` into WheelRail parameters (shared: every instance that has them); returns them."""
    from bogie_core.assessment import START_TRANSIENT_M
    from bogie_core.irregularity import check_band, faded, jump_warning, spectrum
    from bogie_core.parameters import BogieParams
    from bogie_core.track import read_track_csv

    track = data.pop("track", None)
    if track is None:
        return None
    if not isinstance(track, dict):
        raise ConfigError("track", "expected a table")
    C.check_keys(track, TRACK_KEYS, "track")
    name = C.string(track, "irregularity", "track", "")
    file = C.string(track, "file", "track", "")
    if name and file:
        raise ConfigError("track", "give either 'irregularity' or 'file', not both")
    if name:
        try:
            name = spectrum(name).name
        except ValueError as e:
            raise ConfigError("track.irregularity", str(e).split(": ", 1)[-1]) from None
    fade_in = C.number(track, "fade_in_m", "track", 0.0, nonneg=True)
    warning = None
    if file:
        path = Path(file) if Path(file).is_absolute() else (base / file)
        path = path.resolve()
        try:
            sampled = faded(read_track_csv(str(path)), fade_in)
        except (OSError, ValueError) as e:
            raise ConfigError("track.fade_in_m" if "fade_in" in str(e) else "track.file", str(e)) from None
        shared = data.get("parameters", {}) if isinstance(data.get("parameters"), dict) else {}
        law = {k: float(shared[k]) if isinstance(shared.get(k), (int, float)) else getattr(BogieParams, k)
               for k in ("f_eta", "P_0")}
        warning = jump_warning(sampled, law["f_eta"], law["P_0"])
        file = str(path)
    seed = track.get("seed", 1)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**31:
        raise ConfigError("track.seed", f"expected an integer 0 <= seed < 2**31, got {seed!r}")
    wl_min = C.number(track, "wavelength_min_m", "track", 1.0, positive=True)
    wl_max = C.number(track, "wavelength_max_m", "track", 80.0, positive=True)
    try:
        check_band(wl_min, wl_max)
    except ValueError as e:
        raise ConfigError("track.wavelength_max_m", str(e)) from None
    length = C.number(track, "length", "track", default_track_length(data), positive=True)
    taper = C.number(track, "taper_m", "track", 10.0, nonneg=True)
    if name and 2 * taper > length:
        raise ConfigError("track.taper_m", f"{taper:g} m is longer than half the track ({length:g} m)")
    params = {"irregularity": name, "track_file": file, "seed": seed, "wavelength_min_m": wl_min,
              "wavelength_max_m": wl_max, "track_length_m": length, "track_taper_m": taper, "track_fade_in_m": fade_in}
    data.setdefault("parameters", {}).update(params)
    params = {**params, "assess_from_m": C.number(track, "assess_from_m", "track", START_TRANSIENT_M, nonneg=True)}
    if warning:
        params["warning"] = f"track.file {Path(file).name}: {warning}"
    return params


def load_scenario(path: str | Path, overrides: list[str] = (), fmu_dir: str | Path | None = None,
                  changes: ChangesLike = None) -> Scenario:
    """Read, merge and validate a scenario; ``overrides`` are 'dotted.key=VALUE' strings.

    ``changes`` (typed: :class:`~bogie_cosim.scenario.changes.ScenarioChanges`, or a mapping
    dotted key -> value) is applied after the overrides. FMUs named by model identifier are
    looked up in ``fmu_dir``.
    """
    path = Path(path)
    data = read_with_includes(path)
    LOADED.setdefault(Path(os.path.realpath(path)), None)  # as path.resolve(), read already
    replaced, declared, checked = _validated(data, overrides, changes)
    absolute_files(data)
    track = apply_track(data, path.parent)
    if track and fmu_dir is not None:  # native FMUs take a generated irregularity as its track file
        from .native_tracks import as_track_file

        track = as_track_file(data, track, Path(fmu_dir))
    speed = apply_speed(data)
    notes = replaced + apply_drives(data, checked.drives) + checked.notes
    if track and track.get("warning"):
        warning = track.pop("warning")
        notes.append(f"warning: {warning}")
        print(f"warning: {warning}", file=sys.stderr)
    system = system_from_dict(data, path.parent, Path(fmu_dir) if fmu_dir is not None else None)
    vehicle = vehicle_of(system) if declared is None else vehicle_of_table(declared, data)
    if fmu_dir is not None:  # native FMUs take the profile contact law as its table file
        from .native_contact import as_law_tables

        if as_law_tables(data, vehicle, Path(fmu_dir)):
            system = system_from_dict(data, path.parent, Path(fmu_dir))
            vehicle = vehicle_of(system) if declared is None else vehicle_of_table(declared, data)
    return Scenario(system, data, vehicle, path, speed, notes, track=track,
                    overrides=list(overrides), changes=changes_record(changes))


def _validated(data: dict[str, Any], overrides: list[str], changes: ChangesLike) -> tuple[list[str], Any, Any]:
    """The first part of a load, on the merged table ``data`` (in place): the overrides and changes
    applied, the ``[vehicle]`` written into instances, the one validation pass
    (:func:`~.checks.check_scenario`). Returns (notes of replaced values, the declared vehicle or
    None, what the pass found)."""
    typed = ScenarioChanges.parse(overrides), ScenarioChanges.of(changes)
    replaced = typed[0].apply(data) + typed[1].apply(data)
    C.check_keys(data, (*TOP_KEYS, *BOGIE_SECTIONS), "")
    section = data.pop("vehicle", None)
    declared = vehicle_section(section) if section is not None else None
    if declared is not None:
        generate_system(data, declared)
    return replaced, declared, check_scenario(data, {*typed[0].paths(), *typed[1].paths()}, declared)


def checked_alone(scenario: Scenario, paths: Iterable[str]) -> bool:
    """True if a real number at each of ``paths`` is checked by the validation pass and the system's
    value rule alone (:func:`check_values`), in ``scenario`` loaded with a real number there: the
    parameters of a drive unit (DriveUnit instance). Nothing after the pass derives other values from
    them; a wheelset's feed its profile law, a frame's the lumped h = 0 drives, shared ones the track."""
    instances = scenario.data.get("instances", {})
    for dotted in paths:
        parts = dotted.split(".")
        if len(parts) != 4 or parts[0] != "instances" or parts[2] != "parameters":
            return False
        spec = instances.get(parts[1])
        if not isinstance(spec, dict) or unit_of(spec.get("fmu")) != DRIVE:
            return False
        if not is_real(spec.get("parameters", {}).get(parts[3])):
            return False
    return True


def is_real(value: Any) -> bool:
    """An int or float (not a bool)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def check_values(path: str | Path, changes: Mapping[str, Any], merged: dict[str, Any] | None = None) -> None:
    """Refuse ``changes`` (dotted path -> value) of the scenario file ``path`` as :func:`load_scenario`
    would, for values :func:`checked_alone` admits (real numbers at drive-unit parameters): its
    validation pass, then the system's rule for a parameter value (a finite number). ``merged``: the
    file's merged table, read once by the caller (:func:`read_with_includes`; copied here)."""
    data = C.plain_copy(merged) if merged is not None else read_with_includes(Path(path))
    _validated(data, [], changes)
    for dotted, value in changes.items():
        if is_real(value):
            C.scalar(value, dotted)


def changes_record(changes: Any) -> dict[str, Any]:
    """The typed changes as given, as dotted key -> value (for summary.json): a mapping, or an object
    with ``as_dict()`` (typed changes)."""
    if not changes:
        return {}
    return dict(changes.as_dict()) if hasattr(changes, "as_dict") else dict(changes)
