"""FMI variable types as the master sees them: kinds, connection rules, value checks.

FMI 2.0 has Real, Integer, Boolean, String and Enumeration; FMI 3.0 has
Float32/64, Int8..Int64, UInt8..UInt64, Boolean, String, Binary, Enumeration
and Clock. The master groups them into kinds (``float``, ``integer``,
``boolean``, ``string``, ``enumeration``). Every value travels in the one
float64 signal vector: numbers as themselves (integers exactly up to 2**53),
Booleans as 0/1 and strings as codes of a per-simulation :class:`StringCodes`
table, so Jacobi and Gauss–Seidel treat every type alike.
"""

from __future__ import annotations

from typing import Any

KINDS = {
    "Real": "float", "Float64": "float", "Float32": "float",
    "Integer": "integer", "Int8": "integer", "Int16": "integer", "Int32": "integer", "Int64": "integer",
    "UInt8": "integer", "UInt16": "integer", "UInt32": "integer", "UInt64": "integer",
    "Boolean": "boolean", "String": "string", "Enumeration": "enumeration",
}
#: Types the master cannot exchange, with the reason.
UNSUPPORTED = {"Binary": "Binary variables are not supported by this master",
               "Clock": "clocks (FMI 3.0 scheduled execution) are not supported by this master"}
#: Largest integer a float64 holds exactly.
EXACT_INT = 2 ** 53
#: (source kind, destination kind) pairs a connection may join besides equal kinds (as SSP allows).
WIDENING = {("integer", "float"), ("boolean", "float"), ("enumeration", "float"),
            ("enumeration", "integer"), ("integer", "enumeration")}
_INT_RANGE = {"Int8": (-2 ** 7, 2 ** 7 - 1), "Int16": (-2 ** 15, 2 ** 15 - 1), "Int32": (-2 ** 31, 2 ** 31 - 1),
              "Integer": (-2 ** 31, 2 ** 31 - 1), "Enumeration": (-2 ** 31, 2 ** 31 - 1),
              "Int64": (-2 ** 63, 2 ** 63 - 1), "UInt8": (0, 2 ** 8 - 1), "UInt16": (0, 2 ** 16 - 1),
              "UInt32": (0, 2 ** 32 - 1), "UInt64": (0, 2 ** 64 - 1)}


def kind(var_type: str) -> str:
    """The kind of an FMI type name ('float', 'integer', ...); ValueError for unsupported types."""
    try:
        return KINDS[var_type]
    except KeyError:
        raise ValueError(UNSUPPORTED.get(var_type, f"variables of type {var_type} are not supported")) from None


def is_real(var_type: str) -> bool:
    """True for the float64 types the hot path exchanges without conversion (Real, Float64)."""
    return var_type in ("Real", "Float64")


def connection_refusal(src_type: str, dst_type: str) -> str | None:
    """Why an output of ``src_type`` cannot feed an input of ``dst_type``, or None if it can."""
    for t in (src_type, dst_type):
        if t not in KINDS:
            return UNSUPPORTED.get(t, f"variables of type {t} are not supported")
    a, b = KINDS[src_type], KINDS[dst_type]
    if a == b or (a, b) in WIDENING:
        return None
    if (a, b) == ("float", "integer"):
        return f"a {src_type} output cannot feed an {dst_type} input (it would be truncated)"
    return f"a {src_type} output cannot feed a{'n' if dst_type[0] in 'AEIOU' else ''} {dst_type} input"


_EXPECTED = {"float": "a number", "integer": "an integer", "enumeration": "an integer",
             "boolean": "true or false", "string": "a string"}


def value_refusal(var_type: str, value: Any) -> str | None:
    """Why ``value`` cannot be a value of ``var_type`` ("expected ..."), or None if it can."""
    if var_type not in KINDS:
        return UNSUPPORTED.get(var_type, f"variables of type {var_type} are not supported")
    k = KINDS[var_type]
    if k == "float":
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif k in ("integer", "enumeration"):
        ok = isinstance(value, int) and not isinstance(value, bool)
        if ok:
            lo, hi = _INT_RANGE[var_type]
            if not lo <= value <= hi:
                return f"expected {_EXPECTED[k]} from {lo} to {hi}, got {value!r}"
    elif k == "boolean":
        ok = isinstance(value, bool)
    else:
        ok = isinstance(value, str)
    return None if ok else f"expected {_EXPECTED[k]}, got {value!r}"


class StringCodes:
    """Strings as float codes in the signal vector: ``code(s)`` interns, ``text(c)`` decodes."""

    def __init__(self) -> None:
        self._texts: list[str] = [""]
        self._codes: dict[str, int] = {"": 0}

    def code(self, text: str) -> float:
        """The code of ``text`` (a new one on first use)."""
        c = self._codes.get(text)
        if c is None:
            c = self._codes[text] = len(self._texts)
            self._texts.append(text)
        return float(c)

    def text(self, code: float) -> str:
        """The string of ``code``."""
        return self._texts[int(code)]


def encode(var_type: str, value: Any, codes: StringCodes) -> float:
    """``value`` of ``var_type`` as its signal-vector float."""
    if KINDS.get(var_type) == "string":
        return codes.code(str(value))
    return float(value)


def decode(var_type: str, signal: float, codes: StringCodes) -> float | int | bool | str:
    """The value of ``var_type`` that the signal-vector float ``signal`` stands for."""
    k = KINDS.get(var_type, "float")
    if k == "float":
        return float(signal)
    if k == "boolean":
        return bool(signal)
    if k == "string":
        return codes.text(signal)
    return int(signal)
