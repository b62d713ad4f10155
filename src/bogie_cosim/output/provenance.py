"""Provenance of a result: package versions, the git commit, FMU files with GUID and content hash."""

from __future__ import annotations

import hashlib
import os
import platform
import subprocess
from pathlib import Path
from typing import Any

#: The packages the numbers depend on.
PACKAGES = ("bogie-cosim", "numpy", "scipy", "matplotlib", "fmpy", "pythonfmu")


def sha256(path: str | Path) -> str:
    """Hex SHA-256 of a file's content."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def versions() -> dict[str, Any]:
    """Versions of Python, the packages the numbers depend on, the machine and the checkout
    (``git_commit``, ``git_dirty``; None outside a git checkout)."""
    from importlib import metadata

    out: dict[str, Any] = {"python": platform.python_version(), "platform": platform.platform(),
                           "cpus": os.cpu_count()}
    for pkg in PACKAGES:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    out["git_commit"], out["git_dirty"] = None, None
    repo = Path(__file__).resolve().parents[3]
    if (repo / ".git").exists():
        try:
            out["git_commit"] = subprocess.run(["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True,
                                               text=True, timeout=10, check=True).stdout.strip()
            dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=repo,
                                   capture_output=True, text=True, timeout=10).stdout.strip()
            out["git_dirty"] = bool(dirty)
        except (OSError, subprocess.SubprocessError):
            pass
    return out


def fmu_record(path: str | Path, guid: str | None = None, identifier: str | None = None) -> dict[str, Any]:
    """An FMU file: absolute path, model identifier, GUID (instantiation token) and SHA-256."""
    path = Path(path).resolve()
    return {"file": str(path), "model_identifier": identifier, "guid": guid, "sha256": sha256(path)}


def fmu_records(sim: Any) -> dict[str, dict[str, Any]]:
    """model identifier -> :func:`fmu_record` of every FMU a simulation loaded (``sim.slaves``)."""
    out: dict[str, dict[str, Any]] = {}
    for slave in sim.slaves.values():
        model = slave.model
        if model.identifier not in out:
            out[model.identifier] = fmu_record(model.path, model.description.guid, model.identifier)
    return out


def resolved_parameters(sim: Any) -> dict[str, dict[str, Any]]:
    """instance -> {parameter: value it started with} over every parameter of every instance: the
    values of the scenario and its overrides where given, else the FMU's defaults."""
    return {name: {p: sim.start_value(name, p) for p in slave.model.names("parameter")}
            for name, slave in sim.slaves.items()}
