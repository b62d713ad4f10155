"""The assessment's Butterworth sections without importing scipy.signal at every run.

scipy.signal takes about 1.5 s CPU to import, most of a run's start-up, for filters whose design
depends only on the cutoff, the band and the sampling rate. :class:`StoredSections` keeps each
design scipy.signal made (``butter`` as second-order sections and ``sosfilt_zi``) in the user's
cache folder, ``bogie-cosim/filters`` beside the track cache (``$XDG_CACHE_HOME``, ``~/.cache``),
as the exact floats (``float.hex``) under a key that names scipy's and numpy's versions, and runs
the sections in the compiled library (:mod:`orchestrator.kernel.sections`, scipy's arithmetic).
The results are scipy's bit for bit; scipy.signal is imported only for a design not stored yet, or
where the compiled library is not available. A folder that is not the user's own, or a file that
does not hold its key and well-formed sections, is not used (the design is made again).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import stat
import tempfile
from pathlib import Path

import numpy as np

from bogie_core.assessment import FILTER_ORDER, SCIPY_SECTIONS, Sections
from orchestrator.kernel.sections import SectionFilter, section_filter

from ..scenario.native_tracks import user_cache_root

#: version of the stored files' layout, part of every key
FORMAT = 1


def filter_cache() -> Path:
    """The folder of the stored designs (not created)."""
    return user_cache_root() / "bogie-cosim" / "filters"


def _private(folder: Path) -> bool:
    """Make ``folder`` (mode 0700) if needed; True if it is a folder of this user that others cannot write."""
    try:
        folder.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = os.lstat(folder)
    except OSError:
        return False
    if not stat.S_ISDIR(st.st_mode):
        return False
    return os.name == "nt" or (st.st_uid == os.getuid() and not st.st_mode & (stat.S_IWGRP | stat.S_IWOTH))


class StoredSections(Sections):
    """scipy.signal's designs kept in ``folder`` (default :func:`filter_cache`), run by ``run_in``
    (default: the compiled library's, else scipy's)."""

    def __init__(self, folder: Path | None = None, run_in: SectionFilter | None = None) -> None:
        self.folder = folder if folder is not None else filter_cache()
        self._run = run_in if run_in is not None else section_filter()
        self._designs: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._states: dict[bytes, np.ndarray] = {}
        self._versions = f"scipy {scipy_version()} numpy {np.__version__}"

    def key(self, cutoff: float | tuple[float, float], btype: str, fs: float) -> str:
        """What a design depends on: its arguments, the layout and the versions of scipy and numpy."""
        cut = [float(c).hex() for c in cutoff] if isinstance(cutoff, tuple) else float(cutoff).hex()
        return json.dumps({"format": FORMAT, "order": FILTER_ORDER, "cutoff": cut, "btype": btype,
                           "fs": float(fs).hex(), "versions": self._versions}, sort_keys=True)

    def design(self, cutoff: float | tuple[float, float], btype: str, fs: float) -> np.ndarray:
        key = self.key(cutoff, btype, fs)
        if key not in self._designs:
            found = self._read(key)
            if found is None:
                sos = SCIPY_SECTIONS.design(cutoff, btype, fs)
                found = sos, np.array(SCIPY_SECTIONS.steady_state(sos))
                self._write(key, *found)
            found[1].flags.writeable = False
            self._designs[key] = found
            self._states[found[0].tobytes()] = found[1]
        return self._designs[key][0].copy()

    def steady_state(self, sos: np.ndarray) -> np.ndarray:
        zi = self._states.get(np.ascontiguousarray(sos, dtype=np.float64).tobytes())
        return zi if zi is not None else SCIPY_SECTIONS.steady_state(sos)

    def run(self, sos: np.ndarray, x: np.ndarray, zi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._run(sos, x, zi) if self._run is not None else SCIPY_SECTIONS.run(sos, x, zi)

    def _path(self, key: str) -> Path:
        return self.folder / f"butter-{hashlib.sha256(key.encode()).hexdigest()[:32]}.json"

    def _read(self, key: str) -> tuple[np.ndarray, np.ndarray] | None:
        """The stored (sos, zi) of ``key``, or None if there is none or it is not well formed."""
        path = self._path(key)
        try:
            if not _private(self.folder) or not stat.S_ISREG(os.lstat(path).st_mode):
                return None
            data = json.loads(path.read_text())
            sos = np.array([float.fromhex(v) for v in data["sos"]], dtype=np.float64).reshape(-1, 6)
            zi = np.array([float.fromhex(v) for v in data["zi"]], dtype=np.float64).reshape(-1, 2)
        except (OSError, ValueError, TypeError, KeyError, AttributeError):
            return None
        ok = data.get("key") == key and len(sos) == len(zi) > 0 and np.isfinite(sos).all() and np.isfinite(zi).all()
        return (sos, zi) if ok and (sos[:, 3] == 1.0).all() else None

    def _write(self, key: str, sos: np.ndarray, zi: np.ndarray) -> None:
        """Store a design (under a temporary name, then renamed: concurrent workers write the same bytes)."""
        if not _private(self.folder):
            return
        text = json.dumps({"key": key, "sos": [float(v).hex() for v in sos.ravel()],
                           "zi": [float(v).hex() for v in zi.ravel()]})
        try:
            fd, partial = tempfile.mkstemp(prefix=".butter-", suffix=".part", dir=self.folder)
            try:
                with os.fdopen(fd, "w") as fh:
                    fh.write(text)
                os.replace(partial, self._path(key))
            finally:
                Path(partial).unlink(missing_ok=True)
        except OSError:
            pass  # a cache that cannot be written: the design is made again next time


#: the version literal of scipy's generated ``scipy/version.py`` (``version = "1.17.1"``)
_VERSION_LINE = re.compile(r"""^version\s*(?::\s*str\s*)?=\s*['"]([^'"]+)['"]""", re.MULTILINE)


def scipy_version() -> str:
    """The installed scipy's version without importing scipy or ``importlib.metadata`` (about 25 ms of a
    run's first assessment): the literal of the package's ``version.py``, else the installed
    distribution's metadata, else "unknown"."""
    import importlib.util

    with contextlib.suppress(ImportError, ValueError, OSError, AttributeError, TypeError):
        spec = importlib.util.find_spec("scipy")
        if spec is not None and spec.origin:
            found = _VERSION_LINE.search(Path(spec.origin).with_name("version.py").read_text(encoding="utf-8"))
            if found:
                return found.group(1)
    from importlib import metadata

    try:
        return metadata.version("scipy")
    except metadata.PackageNotFoundError:
        return "unknown"


_SHARED: list[StoredSections] = []


def run_sections() -> StoredSections:
    """The process's stored sections (made on first use)."""
    if not _SHARED:
        _SHARED.append(StoredSections())
    return _SHARED[0]
