"""The scenario files shipped with the package, found by name from anywhere.

A wheel install carries ``scenarios/`` and ``sweeps/`` as package data (``bogie_cosim/data/``;
in the repository these are links to the top-level folders). A copied scenario keeps its
``include = "systems/bogie.toml"`` and a copied sweep its ``scenario = "../scenarios/..."``:
when such a relative path does not exist beside the copy, the shipped file of that name is used
(a file beside the copy always wins).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from .. import DATA


def shipped_file(name: str) -> Path | None:
    """The shipped scenario file a relative ``name`` refers to, or None.

    Leading ``..`` and ``.`` parts are dropped, then ``name`` is looked up under the shipped
    ``scenarios/`` and under the shipped data (``systems/bogie.toml``,
    ``../scenarios/paper_bogie.toml``)."""
    rel = Path(name)
    if rel.is_absolute():
        return None
    parts = [p for p in rel.parts if p not in ("..", ".")]
    if not parts:
        return None
    for candidate in (DATA / "scenarios" / Path(*parts), DATA / Path(*parts)):
        if candidate.is_file():
            return candidate.resolve()
    return None


def locate(base_dir: Path, name: str, where: str) -> Path:
    """``base_dir / name`` (resolved) if it exists, else the shipped file of that name (noted on
    stderr), else ``base_dir / name`` (whose reading then fails with the usual message: a link that
    loops too). ``where`` names the referring file for the note."""
    local = Path(os.path.realpath(base_dir / name))  # Path.resolve: one stat more, and a loop raises
    if os.path.exists(local):
        return local
    found = shipped_file(name)
    if found is None:
        return local
    print(f"bogie-cosim: {where}: {name} is not beside it; using the one shipped with bogie-cosim ({found})",
          file=sys.stderr)
    return found
