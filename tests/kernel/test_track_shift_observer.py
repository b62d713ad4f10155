"""The track-shift observer's maxima (max |H|, the 2 m mean, over the run and over the assessed
section) from the units' in-step extremes, fed in blocks, against a row-by-row reference."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from bogie_core.assessment import WINDOW_M
from bogie_cosim.run.observers import BLOCK, TrackShiftObserver

AXLES = ("ws_front", "ws_rear")
OUTPUTS = ("H", "H_max", "H_min", "H_lp", "H_2m_max", "H_2m_min", "v")
DT = 0.005


def _observer(assess_from: float) -> TrackShiftObserver:
    names = [f"{a}.{o}" for a in AXLES for o in OUTPUTS]
    sim = SimpleNamespace(system=SimpleNamespace(step=DT), index={n: k for k, n in enumerate(names)})
    ws = {"x": 1.3, "P_0": 110e3, "lambda_e": 0.15, "r_0": 0.625, "l_0": 0.75}
    vehicle = SimpleNamespace(wheelsets=list(AXLES), values={a: dict(ws, x=(-1) ** k * 1.3)
                                                             for k, a in enumerate(AXLES)})
    return TrackShiftObserver(sim, vehicle, 40.0, assess_from)


def _rows(steps: int, seed: int) -> np.ndarray:
    """Signals after steps 0..steps-1: extremes of either sign over decades, a speed of 20-60 m/s."""
    rng = np.random.default_rng(seed)
    rows = rng.standard_normal((steps, len(AXLES) * len(OUTPUTS))) * 10.0 ** rng.integers(2, 5, (steps, 14))
    for j in range(len(AXLES)):
        rows[:, j * len(OUTPUTS) + OUTPUTS.index("v")] = rng.uniform(20.0, 60.0, steps)
    return rows


def _reference(rows: np.ndarray, assess_from: float) -> dict[str, list[float]]:
    """Row by row in Python floats: the distance run after each row (0 at n = 0, then v·dt added),
    max |H| from |H_max|, |H_min| (every row; the assessed ones: run > assess_from), the 2 m mean's
    max from |H_2m_max|, |H_2m_min| over the rows with a full window (else over those without one)."""
    k = len(OUTPUTS)
    col = {o: [j * k + OUTPUTS.index(o) for j in range(len(AXLES))] for o in OUTPUTS}
    run, out = 0.0, {key: [0.0] * len(AXLES) for key in ("abs", "full", "partial", "abs_assessed", "2m_assessed")}
    for n, row in enumerate(rows):
        if n:
            run += float(row[col["v"][0]]) * DT
        full = run >= WINDOW_M * (1.0 - 1e-12)
        for j in range(len(AXLES)):
            h = max(abs(float(row[col["H_max"][j]])), abs(float(row[col["H_min"][j]])))
            m2 = max(abs(float(row[col["H_2m_max"][j]])), abs(float(row[col["H_2m_min"][j]])))
            picks = [("abs", h, True), ("full" if full else "partial", m2, True),
                     ("abs_assessed", h, run > assess_from), ("2m_assessed", m2, run > assess_from and full)]
            for key, value, counts in picks:
                if counts:
                    out[key][j] = max(out[key][j], value)
    out["run"] = [run]
    return out


@pytest.mark.parametrize("blocks", [[1, 255, 256, 7, 300, 2100, 180], [BLOCK + 700]])
def test_the_block_maxima_are_those_of_the_rows(blocks):
    """Blocks across the observer's own buffer (BLOCK rows), the 2 m window filling within the first
    block and the assessed section starting in the middle of one: every maximum equals the row-by-row
    one (max is exact, so bit for bit), as does the distance run."""
    assess_from = 50.0
    rows = _rows(1 + sum(blocks), seed=len(blocks))
    obs = _observer(assess_from)
    assert obs.fine
    obs.observe(0, 0.0, rows[0])
    n = 1
    for size in blocks:
        obs.observe_block(n, np.arange(n, n + size) * DT, rows[n:n + size])
        n += size
    obs.finish(True)
    want = _reference(rows, assess_from)
    assert want["run"][0] - assess_from > 0.0  # the section starts inside the run
    assert obs._run == want["run"][0]
    summary = obs.summary()
    assert obs._abs_max.tolist() == want["abs"]
    assert obs._2m_full.tolist() == want["full"]
    assert obs._2m_partial.tolist() == want["partial"]
    assert summary["max_abs_track_shift_force_assessed_kN"] == [v / 1e3 for v in want["abs_assessed"]]
    assert summary["track_shift_force_2m_max_assessed_kN"] == [v / 1e3 for v in want["2m_assessed"]]
    assert summary["track_shift_force_2m_max_kN"] == [v / 1e3 for v in want["full"]]
