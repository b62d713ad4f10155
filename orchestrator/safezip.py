"""Safe reading of FMU and SSP archives from untrusted sources.

Rejects entries with absolute paths, ``..`` components, backslashes, drive
letters or symlink mode bits, and enforces limits on the number of entries,
the total uncompressed size and the compression ratio (zip bombs). XML read
from an archive (``modelDescription.xml``, SSP files) is size-limited and
pre-parsed with defusedxml with DTDs forbidden, so no entity expansion (billion
laughs) or external entity ever reaches lxml, which fmpy uses.
"""

from __future__ import annotations

import stat
import zipfile
from pathlib import Path, PurePosixPath
from xml.etree.ElementTree import ParseError

from .errors import FmuLoadError

#: Limits for archives we read.
#: The bogie FMUs have 53 entries and 0.8 MB (0.55 MB compressed); an SSP holds a few of them.
MAX_ENTRIES = 10_000
MAX_TOTAL_BYTES = 256 * 1024 * 1024
#: largest compression ratio of one entry and of the whole archive (uncompressed over file size)
MAX_RATIO = 200
#: Largest XML file read from an archive, bytes.
MAX_XML_BYTES = 16 * 1024 * 1024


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


def open_archive(archive: str | Path) -> zipfile.ZipFile:
    """Open ``archive`` and check every entry and the size limits."""
    try:
        zf = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError) as e:
        raise FmuLoadError(f"{archive}: not a valid zip archive ({e})") from e
    try:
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
        size = Path(archive).stat().st_size
        if total > 1 << 20 and total > MAX_RATIO * max(size, 1):  # a bomb spread over many entries
            raise FmuLoadError(f"{archive}: {total} bytes uncompressed from {size} bytes exceed the limit "
                               f"ratio of {MAX_RATIO} for the whole archive")
    except BaseException:
        zf.close()
        raise
    return zf


def read_xml_member(zf: zipfile.ZipFile, name: str, archive: str | Path) -> bytes:
    """The bytes of the XML entry ``name``, size-limited and checked by :func:`check_xml`."""
    try:
        info = zf.getinfo(name)
    except KeyError:
        raise FmuLoadError(f"{archive}: no {name} in the archive") from None
    if info.file_size > MAX_XML_BYTES:
        raise FmuLoadError(f"{archive}: {name} is larger than {MAX_XML_BYTES} bytes")
    try:
        with zf.open(info) as fh:
            data = fh.read(MAX_XML_BYTES + 1)  # the header's size may lie
    except (zipfile.BadZipFile, OSError, EOFError, ValueError) as e:
        raise FmuLoadError(f"{archive}: cannot read {name} ({e})") from e
    if len(data) > MAX_XML_BYTES:
        raise FmuLoadError(f"{archive}: {name} is larger than {MAX_XML_BYTES} bytes")
    check_xml(data, f"{archive}: {name}")
    return data


def check_xml(data: bytes, what: str) -> None:
    """Parse ``data`` with defusedxml, DTDs forbidden; raises :class:`FmuLoadError` if refused."""
    from defusedxml import DefusedXmlException
    from defusedxml.ElementTree import fromstring

    try:
        fromstring(data, forbid_dtd=True, forbid_entities=True, forbid_external=True)
    except DefusedXmlException as e:
        raise FmuLoadError(f"{what}: refused, declares a DTD or entities ({type(e).__name__})") from None
    except ParseError as e:
        raise FmuLoadError(f"{what}: not well-formed XML ({e})") from None


def check_xml_file(path: Path) -> None:
    """The same guard for a modelDescription.xml on disk (an FMU given as a folder)."""
    try:
        size = path.stat().st_size
        if size > MAX_XML_BYTES:
            raise FmuLoadError(f"{path}: larger than {MAX_XML_BYTES} bytes")
        data = path.read_bytes()
    except OSError as e:
        raise FmuLoadError(f"{path}: cannot read the file ({e.strerror})") from None
    check_xml(data, str(path))


def check_model_description(archive: str | Path) -> None:
    """Check the archive and its ``modelDescription.xml`` before fmpy (lxml) parses it."""
    with open_archive(archive) as zf:
        read_xml_member(zf, "modelDescription.xml", archive)


#: Folders of an FMU that an importer never reads to run it (FMI 2.0/3.0: its documentation and its
#: C sources): :class:`~orchestrator.slave.FmuModel` leaves them in the archive.
NOT_RUN = ("documentation/", "sources/")


def extract_fmu(archive: str | Path, dest: str | Path, skip: tuple[str, ...] = ()) -> None:
    """Extract ``archive`` into ``dest`` after checking every entry and the size limits; entries whose
    path starts with one of ``skip`` (e.g. :data:`NOT_RUN`) are checked but not written."""
    with open_archive(archive) as zf:
        dest = Path(dest)
        root = dest.resolve()
        for info in zf.infolist():
            if info.filename.startswith(skip):
                continue
            target = (dest / info.filename).resolve()
            if root != target and root not in target.parents:
                raise FmuLoadError(f"archive entry {info.filename!r} escapes the extraction directory")
            zf.extract(info, dest)
