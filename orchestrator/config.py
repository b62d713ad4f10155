"""Small helpers to read and validate TOML tables with precise error messages.

Every error names the dotted key and the expected form, and unknown keys get a
"did you mean" suggestion. Nothing here executes code from the file.
"""

from __future__ import annotations

import errno
import math
import os
import stat
import tomllib
from collections.abc import Iterable
from difflib import get_close_matches
from pathlib import Path
from typing import Any

from .errors import ConfigError

MAX_CONFIG_BYTES = 4 * 1024 * 1024
#: deepest nesting of arrays and tables accepted in a TOML file or a ``--set`` value
MAX_DEPTH = 32


def read_regular_file(path: str | Path, max_bytes: int, key: str | None = None,
                      link_refusal: str | None = None) -> bytes:
    """The bytes of ``path``, a regular file of at most ``max_bytes``; else :class:`ConfigError` naming
    ``key`` (default: the path; another key is followed by the path where the file cannot be opened).
    A FIFO, device or directory is refused without being opened for reading (a FIFO would block,
    ``/dev/zero`` never ends). With ``link_refusal`` (its message) a symbolic link is refused too: it
    is checked before the open and, where the platform has ``O_NOFOLLOW``, by the open itself (no
    window in which a link could be swapped in)."""
    where = "" if key is None or key == str(path) else f"{path}: "
    key = key or str(path)
    flags = os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0)
    if link_refusal is not None:
        try:
            link = stat.S_ISLNK(os.lstat(path).st_mode)
        except OSError as e:
            raise ConfigError(key, f"{where}cannot read the file ({e.strerror})") from None
        if link:
            raise ConfigError(key, link_refusal)
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except OSError as e:
        if link_refusal is not None and e.errno == errno.ELOOP:  # became a link after the check
            raise ConfigError(key, link_refusal) from None
        raise ConfigError(key, f"{where}cannot read the file ({e.strerror})") from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):
            raise ConfigError(key, f"{path} is not a regular file")
        if st.st_size > max_bytes:
            raise ConfigError(key, f"{path}: file larger than {max_bytes} bytes")
        data = _read_to_end(fd, max_bytes + 1, st.st_size)
    except OSError as e:
        raise ConfigError(key, f"cannot read the file ({e.strerror})") from None
    finally:
        os.close(fd)
    if len(data) > max_bytes:  # grew while read
        raise ConfigError(key, f"{path}: file larger than {max_bytes} bytes")
    return data


#: the smallest read of :func:`read_regular_file`, bytes
READ_CHUNK = 64 * 1024


def _read_to_end(fd: int, limit: int, size: int) -> bytes:
    """At most ``limit`` bytes from ``fd``, up to its end: reads of the file's size (``size``, from
    fstat) plus one byte, at least :data:`READ_CHUNK`, until the end or the limit, so a file that
    grew or reports no size (procfs) is still read on (a buffered read of ``limit`` bytes would
    allocate all of them: 4 MiB per TOML file)."""
    parts, left = [], limit
    chunk = max(size + 1, READ_CHUNK)
    while left > 0:
        part = os.read(fd, min(left, chunk))
        if not part:
            break
        parts.append(part)
        left -= len(part)
    return parts[0] if len(parts) == 1 else b"".join(parts)


def nesting_depth(value: Any, limit: int = MAX_DEPTH) -> int:
    """Depth of nested tables/arrays of ``value`` (a scalar is 0), counted up to ``limit + 1`` only."""
    deepest, stack = 0, [(value, 0)]
    while stack:
        item, depth = stack.pop()
        if depth > limit:
            return depth
        deepest = max(deepest, depth)
        if isinstance(item, dict):
            stack += [(v, depth + 1) for v in item.values()]
        elif isinstance(item, list):
            stack += [(v, depth + 1) for v in item]
    return deepest


#: text -> its parsed table, so a sweep's points parse their scenario files once per process (callers get copies)
_PARSED: dict[str, dict[str, Any]] = {}


def plain_copy(value: Any) -> Any:
    """A copy of parsed TOML data: its tables and arrays copied, its scalars (str, int, float, bool,
    dates and times: all immutable) shared. Several times faster than ``copy.deepcopy``."""
    if isinstance(value, dict):
        return {k: plain_copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [plain_copy(v) for v in value]
    return value


def parse_toml_shared(text: str, key: str) -> dict[str, Any]:
    """The parsed table of ``text`` kept for this process and shared by every caller: read it, never
    change it (:func:`parse_toml_text` gives a copy to own)."""
    data = _PARSED.get(text)
    if data is None:
        data = _parse(text, key)
        if len(_PARSED) > 64:
            _PARSED.clear()
        _PARSED[text] = data
    return data


def parse_toml_text(text: str, key: str) -> dict[str, Any]:
    """``tomllib.loads`` with syntax errors, too deep nesting and integers beyond a float as one
    :class:`ConfigError` naming ``key``; the caller owns the table it gets."""
    return plain_copy(parse_toml_shared(text, key))


def _parse(text: str, key: str) -> dict[str, Any]:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(key, f"invalid TOML ({e})") from None
    except RecursionError:
        raise ConfigError(key, f"nested deeper than {MAX_DEPTH} arrays or tables") from None
    if nesting_depth(data) > MAX_DEPTH + 1:  # the top table counts once
        raise ConfigError(key, f"nested deeper than {MAX_DEPTH} arrays or tables")
    return data


def load_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file (a regular file of at most :data:`MAX_CONFIG_BYTES`); missing files, other
    file types, syntax errors and too deep nesting become :class:`ConfigError`."""
    return parse_toml_text(read_toml_text(path), str(path))


def read_toml_text(path: str | Path) -> str:
    """The text of a TOML file (a regular file of at most :data:`MAX_CONFIG_BYTES`, UTF-8), else
    :class:`ConfigError`."""
    data = read_regular_file(path, MAX_CONFIG_BYTES)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(str(path), f"invalid TOML ({e})") from None


def join(where: str, key: str) -> str:
    """Dotted path ``where.key``."""
    return f"{where}.{key}" if where else key


def check_keys(table: dict[str, Any], allowed: Iterable[str], where: str) -> None:
    """Raise for the first key of ``table`` not in ``allowed``, suggesting the closest one."""
    allowed = list(allowed)
    for key in table:
        if key not in allowed:
            hint = get_close_matches(key, allowed, n=1, cutoff=0.6)
            tip = f"; did you mean {hint[0]!r}?" if hint else f"; expected one of {', '.join(sorted(allowed))}"
            raise ConfigError(join(where, key), f"unknown key{tip}")


def table(data: dict[str, Any], key: str, where: str, required: bool = False) -> dict[str, Any]:
    """The sub-table ``data[key]`` ({} if absent and not required)."""
    if key not in data:
        if required:
            raise ConfigError(join(where, key), "missing required table")
        return {}
    value = data[key]
    if not isinstance(value, dict):
        raise ConfigError(join(where, key), f"expected a table, got {type(value).__name__}")
    return value


def number(data: dict[str, Any], key: str, where: str, default: float | None = None,
           positive: bool = False, nonneg: bool = False) -> float:
    """A finite float ``data[key]`` (ints accepted); ``default`` if absent (None: required)."""
    if key not in data:
        if default is None:
            raise ConfigError(join(where, key), "missing required value (a number)")
        return float(default)
    return check_number(data[key], join(where, key), positive, nonneg)


def check_number(value: Any, key: str, positive: bool = False, nonneg: bool = False) -> float:
    """``value`` as a finite float, or :class:`ConfigError` naming ``key``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(key, f"expected a number, got {value!r}")
    try:
        value = float(value)
    except OverflowError:
        raise ConfigError(key, f"expected a finite number, got an integer of {value.bit_length()} bits "
                               "(beyond the range of a float)") from None
    if not math.isfinite(value):
        raise ConfigError(key, f"expected a finite number, got {value}")
    if positive and value <= 0:
        raise ConfigError(key, f"expected a value > 0, got {value:g}")
    if nonneg and value < 0:
        raise ConfigError(key, f"expected a value >= 0, got {value:g}")
    return value


def string(data: dict[str, Any], key: str, where: str, default: str | None = None,
           choices: Iterable[str] | None = None) -> str:
    """A string ``data[key]``, optionally one of ``choices``."""
    if key not in data:
        if default is None:
            raise ConfigError(join(where, key), "missing required value (a string)")
        return default
    value = data[key]
    if not isinstance(value, str):
        raise ConfigError(join(where, key), f"expected a string, got {value!r}")
    if choices is not None and value not in (choices := list(choices)):
        hint = get_close_matches(value, choices, n=1)
        tip = f"; did you mean {hint[0]!r}?" if hint else ""
        raise ConfigError(join(where, key), f"expected one of {', '.join(choices)}, got {value!r}{tip}")
    return value


def string_list(data: dict[str, Any], key: str, where: str, default: list[str] | None = None) -> list[str]:
    """A list of strings ``data[key]``."""
    if key not in data:
        if default is None:
            raise ConfigError(join(where, key), "missing required value (a list of strings)")
        return list(default)
    value = data[key]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ConfigError(join(where, key), f"expected a list of strings, got {value!r}")
    return list(value)


def real_or_none(value: Any) -> float | None:
    """``value`` as a float if it is a real number (not a Boolean) a float can hold, else None
    (left to the type checks that follow)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        return float(value)
    except OverflowError:
        return None


def scalar(value: Any, key: str) -> float | int | bool | str:
    """A parameter value: finite number, bool or string."""
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, int):
        check_number(value, key)  # beyond a float: refused here
        return value
    return check_number(value, key)


def parse_override(text: str) -> tuple[list[str], Any]:
    """``a.b.c=VALUE`` → (['a', 'b', 'c'], value) with VALUE read as a TOML value (or a bare string)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(text, "expected dotted.key=VALUE")
    try:
        value = tomllib.loads(f"v = {raw.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    except RecursionError:
        raise ConfigError(key, f"value nested deeper than {MAX_DEPTH} arrays or tables") from None
    if nesting_depth(value) > MAX_DEPTH:
        raise ConfigError(key, f"value nested deeper than {MAX_DEPTH} arrays or tables")
    parts = [p for p in key.split(".")]
    if any(not p for p in parts):
        raise ConfigError(key, "empty component in dotted key")
    return parts, value


def apply_override(data: dict[str, Any], parts: list[str], value: Any) -> None:
    """Set ``data[parts[0]]...[parts[-1]] = value``, creating tables as needed."""
    node = data
    for i, part in enumerate(parts[:-1]):
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        if not isinstance(nxt, dict):
            raise ConfigError(".".join(parts[:i + 1]), "is a value, not a table")
        node = nxt
    node[parts[-1]] = value
