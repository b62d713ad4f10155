"""Safe extraction of FMU and SSP archives from untrusted sources.

Rejects entries with absolute paths, ``..`` components, backslashes, drive
letters or symlink mode bits, and enforces limits on the number of entries,
the total uncompressed size and the compression ratio (zip bombs).
"""

from __future__ import annotations

import stat
import zipfile
from pathlib import Path, PurePosixPath

from .errors import FmuLoadError

#: Limits for archives we read.
MAX_ENTRIES = 10_000
MAX_TOTAL_BYTES = 512 * 1024 * 1024
MAX_RATIO = 200


def check_member(info: zipfile.ZipInfo) -> PurePosixPath:
    """The safe relative path of a zip entry; raises :class:`FmuLoadError` otherwise."""
    name = info.filename
    if "\\" in name or name.startswith("/") or (len(name) > 1 and name[1] == ":"):
        raise FmuLoadError(f"archive entry {name!r} has an absolute or non-POSIX path")
    path = PurePosixPath(name)
    if any(part == ".." for part in path.parts):
        raise FmuLoadError(f"archive entry {name!r} escapes the extraction directory")
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        raise FmuLoadError(f"archive entry {name!r} is a symbolic link")
    return path


def extract_fmu(archive: str | Path, dest: str | Path) -> None:
    """Extract ``archive`` into ``dest`` after checking every entry and the size limits."""
    try:
        zf = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError) as e:
        raise FmuLoadError(f"{archive}: not a valid zip archive ({e})") from e
    with zf:
        infos = zf.infolist()
        if len(infos) > MAX_ENTRIES:
            raise FmuLoadError(f"{archive}: {len(infos)} entries exceed the limit of {MAX_ENTRIES}")
        total = sum(i.file_size for i in infos)
        if total > MAX_TOTAL_BYTES:
            raise FmuLoadError(f"{archive}: {total} bytes uncompressed exceed the limit of {MAX_TOTAL_BYTES}")
        for info in infos:
            check_member(info)
            if info.compress_size and info.file_size / info.compress_size > MAX_RATIO and info.file_size > 1 << 20:
                raise FmuLoadError(f"{archive}: entry {info.filename!r} has a suspicious compression ratio")
        dest = Path(dest)
        root = dest.resolve()
        for info in infos:
            target = (dest / info.filename).resolve()
            if root != target and root not in target.parents:
                raise FmuLoadError(f"archive entry {info.filename!r} escapes the extraction directory")
            zf.extract(info, dest)
