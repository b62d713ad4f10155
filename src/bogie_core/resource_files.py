"""Files named by unit parameters, and where a unit finds one (docs/interop.md, "Files named by parameters").

A WheelRail's ``track_file``, ``wheel_profile``, ``rail_profile`` and ``contact_table`` name files
(a profile parameter may instead name a built-in profile, :data:`FILE_PARAMETERS`). A unit finds the
file of such a value by one rule:

* an absolute path is that file;
* a relative path is a *resource reference*: the file of that path inside the FMU's own
  resources folder (its ``fmuResourceLocation``). A reference holds no ``..``, no ``\\``, no ``:``,
  and must stay inside the folder after links are followed.

``bogie-cosim export-ssp`` and ``bundle`` copy each named file into the FMU, under
``resources/`` + :data:`CARRIED`, and bind the reference (``files/<name>``), so the FMU needs no
file of the machine it was exported on. The application makes every relative path of a scenario
absolute (against the current folder) before a unit sees it.
"""

from __future__ import annotations

import os
import stat
from pathlib import PurePosixPath

from .errors import ParameterError
from .track import MAX_TRACK_BYTES
from .wheelrail.profile_files import BUILT_IN

#: parameters that name a file -> the built-in names the parameter also takes (any case)
FILE_PARAMETERS: dict[str, tuple[str, ...]] = {"track_file": (), "wheel_profile": BUILT_IN["wheel"],
                                               "rail_profile": BUILT_IN["rail"], "contact_table": ()}
#: the folder under an FMU's resources/ that holds the files carried in it
CARRIED = "files"
#: the largest file a file parameter may name (bytes)
MAX_FILE_BYTES = MAX_TRACK_BYTES


def names_file(parameter: str, value: object) -> bool:
    """True if ``value`` of ``parameter`` names a file (not empty, not a built-in name)."""
    return (parameter in FILE_PARAMETERS and isinstance(value, str) and bool(value)
            and value.upper() not in FILE_PARAMETERS[parameter])


def reference_problem(reference: str) -> str | None:
    """Why the relative path ``reference`` is no resource reference (None if it is one)."""
    if "\\" in reference or ":" in reference:
        return "no '\\' or ':' (a path relative to the FMU's resources folder, with '/')"
    if ".." in PurePosixPath(reference).parts:
        return "no '..' (a path inside the FMU's resources folder)"
    return None


def resolve(parameter: str, value: str, resources: str | None) -> str:
    """The file a unit reads for ``value`` of ``parameter``, given its FMU's resources folder
    (``None``: a unit outside an FMU). Values that name no file (empty, built-in names) are returned
    unchanged, an absolute path is that file, a resource reference is joined to ``resources``.
    :class:`ParameterError` naming the parameter for a reference that leaves the folder and for a
    file that is no regular file (a FIFO would block the read, /dev/zero never ends) or is larger
    than :data:`MAX_FILE_BYTES`; a missing file is left to its reader."""
    if not names_file(parameter, value):
        return value
    path = value if os.path.isabs(value) else _in_resources(parameter, value, resources)
    try:
        st = os.stat(path)
    except OSError:
        return path
    if not stat.S_ISREG(st.st_mode):
        raise ParameterError(parameter, value, "a file (this is not a regular file)")
    if st.st_size > MAX_FILE_BYTES:
        raise ParameterError(parameter, value, f"a file of at most {MAX_FILE_BYTES} bytes")
    return path


def _in_resources(parameter: str, value: str, resources: str | None) -> str:
    """The file of the resource reference ``value`` in the folder ``resources`` (:func:`resolve`)."""
    problem = reference_problem(value)
    if problem is not None:
        raise ParameterError(parameter, value, f"an absolute path or a path relative to the FMU's resources "
                                               f"folder with {problem}")
    if not resources:
        raise ParameterError(parameter, value, "an absolute path (a relative path is resolved against the FMU's "
                                               "resources folder, and this unit has none)")
    root = os.path.realpath(resources)
    path = os.path.realpath(os.path.join(root, value))
    if os.path.commonpath([root, path]) != root:
        raise ParameterError(parameter, value, "a file inside the FMU's resources folder (this one leaves it "
                                               "through a link)")
    return path
