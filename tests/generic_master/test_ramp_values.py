"""A ramp's values for a block of ticks (``ScheduledChange.block_values``, which the compiled loop
writes before each step) are those its ``before_step`` writes at each of the ticks, bit for bit, and
it gives none where ``before_step`` writes nothing or where its values no longer change."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from orchestrator.manipulators import ScheduledChange
from orchestrator.system import ScheduledChangeSpec

N_SIG = 5
TARGETS = [1, 3, 4]


def _started(spec: ScheduledChangeSpec) -> ScheduledChange:
    layout = SimpleNamespace(types=["Real"] * N_SIG, names=[f"s{k}" for k in range(N_SIG)], codes=None)
    change = ScheduledChange(spec)
    change.start(layout, TARGETS)
    return change


def _written(change: ScheduledChange, m: int, t_of) -> np.ndarray:
    signals = np.full(N_SIG, np.nan)
    change.before_step(m, t_of(m), signals)
    return signals[TARGETS]


CASES = [  # (t0, h, start, duration, from, to): float and int values, ticks that miss the ends
    (0.0, 0.002, 2.0, 3.7, 200 / 3.6, 130 / 3.6),
    (0.3, 0.005, 1.001, 0.25, 0, 7),
    (0.0, 1e-3, 0.0, 1.0, -1.5, 2.25),
    (-0.7, 0.01, 0.123456789, 2.0, 1e5, -3e-4),
    (0.0, 0.25, 1.0, 0.5, 0.7, 0.1),  # a tick at the ramp's end, where its formula would not give 0.1
]


@pytest.mark.parametrize("t0, h, start, duration, v_from, v_to", CASES)
def test_a_ramps_block_values_are_what_it_writes_before_each_step(t0, h, start, duration, v_from, v_to):
    change = _started(ScheduledChangeSpec("ramp", "x.v", start, duration, v_from, v_to))

    def t_of(m: int) -> float:
        return t0 + m * h

    first = next(m for m in range(10**6) if t_of(m) >= start)
    last = next(m for m in range(first, 10**7) if t_of(m) >= start + duration)  # the first tick after the ramp
    assert change.block_values(first - 1, first + 5, t_of) is None  # before_step writes nothing at first - 1
    assert change.block_values(last, last + 5, t_of) is None  # nor anything new after the ramp
    mid = (first + last) // 2
    for n, end in ((first, first + 7), (mid, last), (max(first, last - 4), last + 9), (first, last + 1)):
        got = change.block_values(n, end, t_of)
        want = np.array([_written(change, m, t_of) for m in range(n, end)])
        assert got.shape == want.shape == (end - n, len(TARGETS)) and got.dtype == np.float64
        assert got.flags.c_contiguous
        assert np.array_equal(got.view(np.int64), want.view(np.int64)), (n, end)


def test_a_step_gives_no_block_values():
    change = _started(ScheduledChangeSpec("step", "x.v", 1.0, 0.0, 0.0, 3.0))
    assert all(change.block_values(n, n + 10, lambda m: m * 0.01) is None for n in (0, 100, 150))
