"""The ranges observer's typed final, min and max of every output equal what the layout's own
decoding (SignalLayout.value) gives for that signal: Reals as their float, integers, Booleans and
strings decoded, None where no finite value was observed and for a string's min and max."""

from __future__ import annotations

import math

import numpy as np

from orchestrator.observers import RangeObserver
from orchestrator.vartypes import StringCodes
from orchestrator.wiring import SignalLayout

TYPES = ["Real", "Integer", "Boolean", "String", "Enumeration", "Float32", "Real", "Int64"]


def test_typed_ranges_equal_the_layouts_decoding():
    names = [f"u.s{k}" for k in range(len(TYPES))]
    codes = StringCodes()
    layout = SignalLayout(names, {n: k for k, n in enumerate(names)}, TYPES, len(names), {"u": names}, {"u": 0},
                          {}, [], names, np.arange(len(names), dtype=np.intp), 1, codes)
    rng = np.random.default_rng(7)
    rows = rng.normal(size=(6, len(names))) * 1e3
    rows[:, 1] = np.round(rows[:, 1])  # integers, Booleans and codes hold whole numbers
    rows[:, 2] = rows[:, 2] > 0
    rows[:, 3] = [codes.code(t) for t in ("a", "b", "a", "c", "b", "d")]
    rows[:, 4] = np.round(rows[:, 4])
    rows[:, 7] = np.round(rows[:, 7])
    rows[:, 6] = np.nan  # never finite: None
    rows[-1, 0] = -math.inf  # a final value that is not finite: None; min over the finite ones is not
    ranges = RangeObserver()
    ranges.start(layout)
    for n, row in enumerate(rows):
        ranges.observe(n, 0.1 * n, row.copy())
    ranges.finish(True)

    def reference(column: np.ndarray, strings: bool) -> dict:
        return {name: layout.value(name, column)
                if math.isfinite(column[k]) and (strings or TYPES[k] != "String") else None
                for k, name in enumerate(names)}

    with np.errstate(invalid="ignore"):
        assert ranges.final == reference(rows[-1], True)
        assert ranges.min == reference(np.minimum.reduce(rows, axis=0), False)
        assert ranges.max == reference(np.maximum.reduce(rows, axis=0), False)
    got = [type(v) for v in ranges.final.values()]
    assert got == [type(None), int, bool, str, int, float, type(None), int]
