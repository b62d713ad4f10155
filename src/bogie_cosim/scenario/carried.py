"""Files named by unit parameters, carried inside the FMUs of an SSP export or a bundle.

A scenario's file parameters (:data:`bogie_core.resource_files.FILE_PARAMETERS`: track, profile and
contact-table files) are absolute paths once loaded (:func:`absolute_files`). :func:`carry_files`
copies each into the FMU of every instance that names it, as ``resources/files/<name>``, and
rewrites the value to the resource reference ``files/<name>``, which the unit resolves against its
own resources folder (:func:`bogie_core.resource_files.resolve`; the native runtime's twin in
``resource.c``). A file is stored once per FMU however often it is named (by content); two different
files of one name get ``<stem>_2<suffix>``, ... Refused, with one line naming the key and the value: a
symbolic link, a FIFO, a device, a directory, a file larger than :data:`MAX_CARRIED_BYTES`.
"""

from __future__ import annotations

import copy
import hashlib
import os
import re
import shutil
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bogie_core.resource_files import CARRIED, FILE_PARAMETERS, names_file
from bogie_core.track import MAX_TRACK_BYTES
from bogie_fmu_base.archives import replacing
from orchestrator.config import read_regular_file
from orchestrator.system import System

from .record import descriptions
from .vehicle import parameter_tables

#: the largest file carried into an FMU (bytes): the track reader's limit
MAX_CARRIED_BYTES = MAX_TRACK_BYTES


def absolute_files(data: dict[str, Any]) -> None:
    """Make every relative path of a file parameter in the scenario table ``data`` absolute (against the
    current folder, where a unit found it so far), so that no unit takes it for a resource reference."""
    for _, table in parameter_tables(data):
        for name in FILE_PARAMETERS:
            value = table.get(name)
            if names_file(name, value) and not os.path.isabs(value):
                table[name] = os.path.abspath(value)


def check_carried(data: dict[str, Any]) -> None:
    """Refuse, before anything is built, a file parameter of the loaded scenario table ``data`` whose file
    cannot be carried (:func:`read_carried`)."""
    for where, table in parameter_tables(data):
        for name in FILE_PARAMETERS:
            if names_file(name, table.get(name)):
                read_carried(table[name], f"{where}.{name}")


@dataclass(frozen=True)
class Carried:
    """A file to carry: its bytes and the reference the units get (``files/<name>``)."""

    data: bytes
    reference: str


def read_carried(path: str, key: str) -> bytes:
    """The bytes of the regular file ``path`` (the value of ``key``); ConfigError naming both for a
    symbolic link, a FIFO, a device, a directory, a missing or too large file. Never blocks."""
    return read_regular_file(path, MAX_CARRIED_BYTES, key, link_refusal=f"{path} is a symbolic link; give the file "
                                                                         "itself to carry it into the FMU")


def _file_name(path: str) -> str:
    """A portable file name for ``path`` in resources/files/ (its suffix kept: it selects the format)."""
    name = re.sub(r"[^A-Za-z0-9._-]", "_", Path(path).name).lstrip(".")
    return name or "file"


class _Names:
    """Unique names in resources/files/ by content: the same bytes get the same name."""

    def __init__(self) -> None:
        self.by_digest: dict[str, str] = {}
        self.used: set[str] = set()

    def name(self, path: str, data: bytes) -> str:
        digest = hashlib.sha256(data).hexdigest()
        if digest not in self.by_digest:
            base = _file_name(path)
            stem, suffix = os.path.splitext(base)
            name, k = base, 1
            while name in self.used:
                k += 1
                name = f"{stem}_{k}{suffix}"
            self.used.add(name)
            self.by_digest[digest] = name
        return self.by_digest[digest]


def _values(system: System, models: Mapping[str, Any]) -> dict[str, list[tuple[str, str, str]]]:
    """instance -> (key, parameter, path) of each file it is given (shared or its own value)."""
    out: dict[str, list[tuple[str, str, str]]] = {}
    for inst_name, inst in system.instances.items():
        variables = models[inst_name].variables
        given = {p: (f"parameters.{p}", v) for p, v in system.shared_parameters.items() if p in variables}
        given.update({p: (f"instances.{inst_name}.parameters.{p}", v) for p, v in inst.parameters.items()})
        out[inst_name] = [(key, p, os.path.abspath(v)) for p, (key, v) in given.items() if names_file(p, v)]
    return out


def carried_files(system: System) -> dict[str, dict[str, Carried]]:
    """instance -> parameter -> the file to carry for it (the instances that name files only)."""
    names = _Names()
    read: dict[str, bytes] = {}
    out: dict[str, dict[str, Carried]] = {}
    for inst_name, given in _values(system, descriptions(system)).items():
        for key, param, path in given:
            if path not in read:
                read[path] = read_carried(path, key)
            data = read[path]
            out.setdefault(inst_name, {})[param] = Carried(data, f"{CARRIED}/{names.name(path, data)}")
    return out


def add_resources(fmu: Path, target: Path, files: Mapping[str, bytes]) -> Path:
    """Write ``fmu`` with ``files`` (reference -> bytes) added under resources/ to ``target`` (may be
    ``fmu`` itself; replaced atomically); returns ``target``."""
    entries = {f"resources/{ref}": data for ref, data in files.items()}
    with zipfile.ZipFile(fmu) as src, replacing(target) as out, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            if info.filename not in entries:
                with src.open(info) as fh, dst.open(info, "w") as to:
                    shutil.copyfileobj(fh, to)
        for arcname, data in sorted(entries.items()):
            dst.writestr(arcname, data)
    return Path(target)


def carry_files(system: System, dest: Path) -> System:
    """The system with its files carried (module docstring): each FMU whose instances name files is
    written with them to ``dest`` (a folder of its own per FMU file, ``dest/<k>/<Model>.fmu``; ``dest``
    may be the FMU's own folder, then it is rewritten in place) and the values become resource
    references. A system that names no file is returned as it is."""
    files = carried_files(system)
    if not files:
        return system
    out = copy.deepcopy(system)
    by_fmu: dict[Path, dict[str, bytes]] = {}
    for inst_name, inst in system.instances.items():
        by_fmu.setdefault(Path(inst.fmu).resolve(), {})
        for carried in files.get(inst_name, {}).values():
            by_fmu[Path(inst.fmu).resolve()][carried.reference] = carried.data
    written: dict[Path, Path] = {}
    for k, (fmu, carried) in enumerate(by_fmu.items(), start=1):
        if carried:
            folder = dest if fmu.parent == Path(dest).resolve() else Path(dest) / str(k)
            folder.mkdir(parents=True, exist_ok=True)
            written[fmu] = add_resources(fmu, folder / fmu.name, carried)
    for inst_name, inst in out.instances.items():
        inst.fmu = written.get(Path(inst.fmu).resolve(), inst.fmu)
        for param, carried in files.get(inst_name, {}).items():
            inst.parameters[param] = carried.reference
    for param in FILE_PARAMETERS:  # bound per instance above; an instance without it keeps no path
        if names_file(param, out.shared_parameters.get(param)):
            del out.shared_parameters[param]
    return out
