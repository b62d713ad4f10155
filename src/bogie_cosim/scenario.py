"""Bogie scenarios: a system description (orchestrator TOML) plus bogie sections.

A scenario file may ``include`` another (paths relative to the including file;
tables merge, arrays of tables concatenate, values override) and adds:

* ``[speed]``: ``kmh`` or ``ms`` for a constant running speed, or a ramp
  (``from_kmh``, ``to_kmh``, ``start_s``, ``duration_s``) applied to every
  input ``v`` of the wheel–rail instances.

``--set dotted.key=VALUE`` overrides are applied to the merged table before it
is validated, exactly like values in the file.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from orchestrator import config as C
from orchestrator.errors import ConfigError
from orchestrator.system import System, system_from_dict

from bogie_core.parameters import V_MIN

MAX_INCLUDE_DEPTH = 8
BOGIE_SECTIONS = ("speed", "include")


@dataclass
class Scenario:
    """A loaded scenario: the system to run and the merged table it came from."""

    system: System
    data: dict[str, Any]
    path: Path | None = None
    speed_ms: float | None = None
    notes: list[str] = field(default_factory=list)


def merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    """Deep merge: tables recursively, arrays of tables concatenated, other values replaced."""
    out = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = merge(out[key], value)
        elif isinstance(value, list) and isinstance(out.get(key), list) and all(isinstance(v, dict) for v in value):
            out[key] = out[key] + copy.deepcopy(value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def read_with_includes(path: Path, depth: int = 0) -> dict[str, Any]:
    """The TOML table of ``path`` merged over its ``include`` chain."""
    if depth > MAX_INCLUDE_DEPTH:
        raise ConfigError(str(path), f"more than {MAX_INCLUDE_DEPTH} nested includes")
    data = C.load_toml(path)
    inc = data.pop("include", None)
    if inc is None:
        return data
    if not isinstance(inc, str):
        raise ConfigError(f"{path}: include", f"expected a file name, got {inc!r}")
    inc_path = (path.parent / inc).resolve()
    return merge(read_with_includes(inc_path, depth + 1), data)


def apply_speed(data: dict[str, Any]) -> float | None:
    """Turn ``[speed]`` into the input ``v`` (m/s) or a ramp manipulator; returns the initial speed."""
    speed = data.pop("speed", None)
    if speed is None:
        return None
    if not isinstance(speed, dict):
        raise ConfigError("speed", "expected a table")
    C.check_keys(speed, ("kmh", "ms", "from_kmh", "to_kmh", "start_s", "duration_s"), "speed")
    if "from_kmh" in speed or "to_kmh" in speed:
        v0 = C.number(speed, "from_kmh", "speed", positive=True) / 3.6
        v1 = C.number(speed, "to_kmh", "speed", positive=True) / 3.6
        start = C.number(speed, "start_s", "speed", 0.0, nonneg=True)
        duration = C.number(speed, "duration_s", "speed", positive=True)
        data.setdefault("manipulators", []).append(
            {"type": "ramp", "target": "*.v", "start": start, "duration": duration,
             "from_value": v0, "to_value": v1})
        v = v0
        checked = (("speed.from_kmh", v0), ("speed.to_kmh", v1))
    elif "kmh" in speed:
        v = C.number(speed, "kmh", "speed", positive=True) / 3.6
        checked = (("speed.kmh", v),)
    else:
        v = C.number(speed, "ms", "speed", positive=True)
        checked = (("speed.ms", v),)
    for key, value in checked:
        if value < V_MIN:
            raise ConfigError(key, f"{value * 3.6:g} km/h is below the minimum {V_MIN * 3.6:g} km/h "
                                   "for the linear creep model")
    data.setdefault("inputs", {})["v"] = v
    return v


def load_scenario(path: str | Path, overrides: list[str] = (), fmu_dir: str | Path | None = None,
                  changes: dict[str, Any] | None = None) -> Scenario:
    """Read, merge and validate a scenario; ``overrides`` are 'dotted.key=VALUE' strings.

    ``changes`` maps dotted keys to values (used by sweeps) and is applied after
    the overrides. FMUs named by model identifier are looked up in ``fmu_dir``.
    """
    path = Path(path)
    data = read_with_includes(path)
    for text in overrides:
        parts, value = C.parse_override(text)
        C.apply_override(data, parts, value)
    for key, value in (changes or {}).items():
        C.apply_override(data, key.split("."), value)
    speed = apply_speed(data)
    system = system_from_dict(data, path.parent, Path(fmu_dir) if fmu_dir is not None else None)
    return Scenario(system, data, path, speed)
