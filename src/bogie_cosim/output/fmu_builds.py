"""Whether a bogie FMU of ours was built from the installed sources, and a warning when not.

A folder of FMUs outlives an upgrade or a checkout of other sources: its FMUs then still load
and run, with the physics (or the speed) of the sources they were built from. Each FMU of ours
records the hash of its sources (pythonfmu: in its slave module name; native: in
``resources/built_from.txt``); an FMU that records none (another tool's) is not judged.
"""

from __future__ import annotations

import functools
import os
import warnings
from collections.abc import Iterable
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from bogie_fmu_base.build import FMUS, recorded_build, source_hash


class StaleFMU(UserWarning):
    """FMUs were built from other sources than this installation's."""


@functools.cache
def _current(kind: str, identifier: str) -> str:
    if kind == "native":
        from bogie_native.provenance import native_source_hash

        return native_source_hash(identifier)
    return source_hash(identifier)


@functools.cache
def _build(path: str, size: int, mtime_ns: int, identifier: str) -> dict[str, Any] | None:
    built = recorded_build(Path(path))
    if identifier not in FMUS or built is None:
        return None
    kind, recorded = built
    return {"kind": kind, "sources": recorded, "current": recorded == _current(kind, identifier)}


def build_record(path: str | Path, identifier: str | None) -> dict[str, Any] | None:
    """{"kind": "pythonfmu" | "native", "sources": hash it records, "current": built from the installed
    sources} for a bogie FMU of ours, None for another FMU (cached per file, size and mtime)."""
    st = os.stat(path)
    return _build(str(path), st.st_size, st.st_mtime_ns, identifier or "")


def rebuild_command(folder: Path, kind: str) -> str:
    """The command that rebuilds the FMUs of ``kind`` in ``folder``."""
    if kind == "pythonfmu":
        return f"bogie-cosim build --kind pythonfmu --out {folder}"
    if folder.name == "native":  # the build writes native FMUs into OUT/native
        return f"bogie-cosim build --kind native --out {folder.parent}"
    return "bogie-cosim build --kind native --out DIR (it writes DIR/native)"


def warn_stale_builds(models: Iterable[Any]) -> None:
    """One :class:`StaleFMU` warning per folder and kind of stale FMUs among ``models`` (objects with
    ``path`` and ``identifier``), once per process."""
    stale: dict[tuple[Path, str], list[str]] = {}
    for model in models:
        record = build_record(model.path, model.identifier)
        if record is not None and not record["current"]:
            names = stale.setdefault((Path(model.path).parent, record["kind"]), [])
            if Path(model.path).name not in names:
                names.append(Path(model.path).name)
    for (folder, kind), names in stale.items():
        _warn_once(f"{', '.join(str(folder / n) for n in names)} {'was' if len(names) == 1 else 'were'} built "
                   f"from other sources than this bogie-cosim's; rebuild: {rebuild_command(folder, kind)}")


def warn_stale_folder(folder: Path) -> None:
    """:func:`warn_stale_builds` over the bogie FMUs in ``folder``."""
    warn_stale_builds(SimpleNamespace(path=folder / f"{m}.fmu", identifier=m) for m in FMUS
                      if (folder / f"{m}.fmu").is_file())


@functools.cache
def _warn_once(message: str) -> None:
    warnings.warn(message, StaleFMU, stacklevel=3)
