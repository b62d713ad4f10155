"""Generated irregularities for native FMUs: the same track, as a file (docs/native.md).

The native WheelRail reads track files only. When a scenario with a generated
irregularity is loaded for a directory of native FMUs, the track that the
pythonfmu WheelRail would generate (:func:`bogie_core.irregularity.generated_track`
with the scenario's spectrum, seed, length, band and taper) is written once, at
full precision, to a cache file and given as ``track_file``: both kinds see the
same samples. The file carries the generator's shortest wavelength (``# wavelength_min_m``,
:func:`bogie_core.track.track_csv_text`), so the WheelRail takes the same sub-steps on it as
on the generated track.

The cache is ``$BOGIE_TRACK_CACHE``, else the user's cache folder (``$XDG_CACHE_HOME/bogie-cosim/tracks``,
default ``~/.cache/bogie-cosim/tracks``; ``%LOCALAPPDATA%`` on Windows). It is made with mode 0700, and a
folder owned by another user or writable by group or others is refused. Each file ends with
a ``# content_sha256 = <hex>`` line, the digest of the lines above it: a file whose content does not
match is generated again, never used. Files are written under an unpredictable temporary name
(``O_EXCL``) and renamed into place.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import stat
import tempfile
import zipfile
from pathlib import Path
from typing import Any

#: version of the cache files' content, part of their names (2: with the ``# wavelength_min_m`` line,
#: 3: with the ``# content_sha256`` line)
CACHE_FORMAT = 3
#: generationTool prefix of the native FMUs' model descriptions (bogie_native.pack).
NATIVE_TOOL = "bogie_native"


@functools.lru_cache(maxsize=32)
def _generation_tool(path: str, mtime: float) -> str:
    from xml.etree import ElementTree as ET

    with zipfile.ZipFile(path) as zf:
        return ET.fromstring(zf.read("modelDescription.xml")).get("generationTool", "")


def is_native(fmu_dir: Path) -> bool:
    """True if ``fmu_dir/WheelRail.fmu`` is a native FMU."""
    fmu = Path(fmu_dir) / "WheelRail.fmu"
    return fmu.is_file() and _generation_tool(str(fmu), fmu.stat().st_mtime).startswith(NATIVE_TOOL)


def cached_track_file(params: dict[str, Any]) -> Path:
    """The CSV of the generated track of WheelRail ``params`` (written on first use)."""
    from bogie_core.irregularity import generated_track
    from bogie_core.track import track_csv_text

    keys = ("irregularity", "seed", "track_length_m", "wavelength_min_m", "wavelength_max_m", "track_taper_m")
    spec = {k: params[k] for k in keys}
    digest = hashlib.sha256(json.dumps({**spec, "format": CACHE_FORMAT}, sort_keys=True).encode()).hexdigest()[:16]
    cache = track_cache()
    path = cache / f"{spec['irregularity']}_seed{spec['seed']}_{digest}.csv"
    if not _intact(path):
        track = generated_track(spec["irregularity"], spec["seed"], spec["track_length_m"], spec["wavelength_min_m"],
                                spec["wavelength_max_m"], spec["track_taper_m"])
        text = track_csv_text(track.s, track.y, track.wavelength_min)
        write_cache_file(path, text + _digest_line(text))
    return path


def write_cache_file(path: Path, text: str) -> None:
    """Write ``text`` to the cache file ``path`` under an unpredictable temporary name (``O_EXCL``, 0600)
    in its folder, renamed into place: atomic, so concurrent workers writing the same bytes cannot clash."""
    fd, partial = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(partial, path)
    except BaseException:
        Path(partial).unlink(missing_ok=True)
        raise


def user_cache_root() -> Path:
    """The platform's per-user cache folder (``$XDG_CACHE_HOME``, ``~/.cache``; ``%LOCALAPPDATA%``)."""
    if os.name == "nt":
        return Path(os.environ.get("LOCALAPPDATA") or Path.home() / "AppData" / "Local")
    xdg = os.environ.get("XDG_CACHE_HOME")
    return Path(xdg) if xdg and Path(xdg).is_absolute() else Path.home() / ".cache"


def track_cache() -> Path:
    """The track cache folder (made 0700); raises :class:`ConfigError` for one another user could write."""
    from orchestrator.errors import ConfigError

    env = os.environ.get("BOGIE_TRACK_CACHE")
    cache = Path(env) if env else user_cache_root() / "bogie-cosim" / "tracks"
    try:
        cache.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = os.stat(cache)
    except OSError as e:
        raise ConfigError(str(cache), f"cannot make the track cache folder ({e.strerror}); set BOGIE_TRACK_CACHE "
                                      "to a folder of your own") from None
    if os.name != "nt":
        if st.st_uid != os.getuid():
            raise ConfigError(str(cache), f"the track cache folder belongs to user {st.st_uid}, not to you; set "
                                          "BOGIE_TRACK_CACHE to a folder of your own")
        if st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
            raise ConfigError(str(cache), f"the track cache folder is writable by others (mode "
                                          f"{stat.S_IMODE(st.st_mode):o}); chmod 700 it or set BOGIE_TRACK_CACHE")
    return cache


#: last line of a cache file: the digest of the text above it
DIGEST_KEY = "# content_sha256 = "


def _digest_line(text: str) -> str:
    return f"{DIGEST_KEY}{hashlib.sha256(text.encode()).hexdigest()}\n"


def _intact(path: Path) -> bool:
    """True if ``path`` is a regular file whose last line is the digest of the lines above it."""
    try:
        st = os.lstat(path)
        if not stat.S_ISREG(st.st_mode):
            return False
        data = path.read_text()
    except (OSError, UnicodeDecodeError):
        return False
    body, sep, last = data.rstrip("\n").rpartition("\n")
    return bool(sep) and last + "\n" == _digest_line(body + "\n")


def as_track_file(data: dict[str, Any], track: dict[str, Any], fmu_dir: Path) -> dict[str, Any]:
    """For native FMUs, replace a generated irregularity in ``data`` by its track file; the new track params."""
    if not track.get("irregularity") or not is_native(fmu_dir):
        return track
    changed = {"track_file": str(cached_track_file(track)), "irregularity": ""}
    data.setdefault("parameters", {}).update(changed)
    return {**track, **changed}
