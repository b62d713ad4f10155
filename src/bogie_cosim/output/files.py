"""File output that never leaves a half-written file behind, and never writes through a link.

Every writer of an output folder goes through here (or :mod:`orchestrator.outfiles`, which this module
re-exports): the target must be absent or a regular file (a symbolic link, FIFO or device at its name
is refused in one line naming the path), and a file is replaced by a rename of a fresh temporary file.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from orchestrator.outfiles import check_writable, folder_refusal, make_folder, open_regular, open_text

__all__ = ["atomic_write_text", "check_writable", "folder_refusal", "jsonable", "make_folder", "open_regular",
           "open_text", "prepare_target", "savefig", "umask", "user_mode", "write_json"]


def umask() -> int:
    """The process's file-mode creation mask (read without changing it for longer than a call)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def user_mode(fd_or_path: int | str | Path) -> None:
    """Give a file made by :func:`tempfile.mkstemp` (mode 0600) the mode of an ``open()``-created file:
    0666 less the user's umask (0644 by default), so a colleague can read what we write."""
    mode = 0o666 & ~umask()
    if isinstance(fd_or_path, int):
        os.fchmod(fd_or_path, mode)
    else:
        os.chmod(fd_or_path, mode)


def prepare_target(path: str | Path) -> Path:
    """``path`` with its folder made, after checking that it is absent or a regular file."""
    path = Path(path)
    make_folder(path.parent)
    check_writable(path)
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` via a temporary file in the same directory and a rename
    (the file gets the user's umask, as with ``open()``)."""
    path = prepare_target(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        user_mode(fd)
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def jsonable(x: Any) -> Any:
    """``x`` with numpy scalars as Python numbers, tuples as lists, non-finite floats as None (for JSON)."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "item"):
        return x.item()
    return x


def write_json(path: str | Path, data: Any) -> Path:
    """Atomically write ``data`` as indented JSON."""
    return atomic_write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")


def savefig(fig: Any, path: str | Path) -> Path:
    """Save a matplotlib figure atomically (PNG at :data:`~bogie_cosim.output.figures.PNG_DPI`, cropped
    to its tight bounding box) and close it. A pyplot figure is saved on a canvas whose renderers share
    the extents of plain text (:mod:`.text_extents`): the same PNG, its texts laid out once."""
    import matplotlib.pyplot as plt
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from .figures import PNG_DPI, tight_bbox
    from .text_extents import SharedExtentsCanvas

    path = prepare_target(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        if type(fig.canvas) is FigureCanvasAgg:  # pyplot's, on the Agg backend (figures.plot_setup)
            SharedExtentsCanvas(fig)  # the figure's canvas from here on
        box = tight_bbox(fig)
        fig.savefig(tmp, dpi=PNG_DPI, bbox_inches="tight" if box is None else box)
        user_mode(tmp)
        os.replace(tmp, path)
    finally:
        Path(tmp).unlink(missing_ok=True)
        plt.close(fig)
    return path
