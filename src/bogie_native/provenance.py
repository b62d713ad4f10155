"""What a native FMU was generated from: one hash over its unit's Python sources, the generator
and the C runtime, written into the FMU (``resources/built_from.txt``) so a run can tell a build
of older sources from a current one."""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from bogie_fmu_base.build import source_hash

HERE = Path(__file__).parent


@functools.cache
def native_source_hash(name: str) -> str:
    """Hash (10 hex digits) of everything the native ``name``.fmu is generated and compiled from."""
    digest = hashlib.sha256(source_hash(name).encode())
    for path in [*sorted(HERE.glob("*.py")), *sorted((HERE / "c").iterdir())]:
        if path.is_file():
            digest.update(path.name.encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:10]
