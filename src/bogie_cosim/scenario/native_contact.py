"""The profile contact model for native FMUs: the law as a table file (docs/native.md).

The native WheelRail computes no wheel–rail geometry: its profile model reads the law as a table
(``contact_table``, :meth:`bogie_core.wheelrail.wheelset.ProfileContactLaw.to_csv`). When a scenario
whose WheelRail units run ``contact_model = "profile"`` without a ``contact_table`` is loaded for a
directory of native FMUs, the law that the pythonfmu WheelRail would build from the same parameters
(:func:`bogie_core.wheelrail.settings.profile_law`) is written once, at full precision, to the track
cache (:func:`.native_tracks.track_cache`) and given to that unit as ``contact_table``, with the law's
lever arm and rolling radius as ``l_0`` and ``r_0`` (the profiles' half contact distance and centred
rolling radius, which the pythonfmu unit takes from the profiles): both kinds step the same law.

A table's file name is the digest of its text; a file whose text does not match its name is written
again, never used.
"""

from __future__ import annotations

import hashlib
import os
import stat
from pathlib import Path
from typing import Any

from .native_tracks import is_native, track_cache, write_cache_file

#: the ``contact_model`` value of the profile contact model
PROFILE = "profile"


def as_law_tables(data: dict[str, Any], vehicle: Any, fmu_dir: Path) -> list[str]:
    """For native FMUs, give every wheelset of ``vehicle`` (a :class:`~.vehicle.Vehicle` at its values) on
    the profile model without a ``contact_table`` its law's table file, in the scenario table ``data``;
    the names of the wheelsets given one."""
    if not is_native(fmu_dir):
        return []
    owns = {name: data["instances"][name].setdefault("parameters", {}) for name in vehicle.wheelsets}
    if not any({**data.get("parameters", {}), **own}.get("contact_model") == PROFILE for own in owns.values()):
        return []  # the units' default is the conicity model (tested): the profile law is not imported
    from bogie_core.wheelrail.settings import parameter_defaults

    contact = parameter_defaults()  # the contact parameters, which the vehicle's values do not type
    given = []
    for name, own in owns.items():
        set_here = {**data.get("parameters", {}), **own}
        values = {**vehicle.values[name], **contact, **{k: v for k, v in set_here.items() if k in contact}}
        if values["contact_model"] != PROFILE or values["contact_table"]:
            continue
        law = _law(name, values, own)
        own.update({"contact_table": str(cached_law_table(law.to_csv_text())), "l_0": law.l_0, "r_0": law.r_0})
        given.append(name)
    return given


def _law(name: str, values: dict[str, Any], instance_values: dict[str, Any]):
    """The profile law the pythonfmu WheelRail builds from its parameter ``values`` (``instance_values``
    those of the instance itself); a bad one as ConfigError naming the scenario key."""
    from bogie_core import parameters
    from bogie_core.wheelrail import settings
    from orchestrator.errors import ConfigError

    try:
        p = parameters.BogieParams(**{k: values[k] for k in parameters.WHEELSET_FIELDS if k in values})
        return settings.profile_law(settings.settings_of(values), p.P_0, p.r_0, p.l_0, p.f_xi, p.f_eta)
    except parameters.ParameterError as e:
        where = f"instances.{name}.parameters" if e.field in instance_values else "parameters"
        raise ConfigError(f"{where}.{e.field}", str(e)) from None


def cached_law_table(text: str) -> Path:
    """The cache file holding ``text`` (a law table), written on first use (:func:`.native_tracks.write_cache_file`)."""
    digest = hashlib.sha256(text.encode()).hexdigest()
    cache = track_cache()
    path = cache / f"law_{digest[:24]}.csv"
    if not _holds(path, digest):
        write_cache_file(path, text)
    return path


def _holds(path: Path, digest: str) -> bool:
    """True if ``path`` is a regular file whose text has the SHA-256 ``digest``."""
    try:
        if not stat.S_ISREG(os.lstat(path).st_mode):
            return False
        return hashlib.sha256(path.read_bytes()).hexdigest() == digest
    except OSError:
        return False
