"""Streaming assessment of a co-simulation run (MODEL.md §10) for summary.json.

:class:`TrackShiftObserver` sees the track shift force H of every axle at
every macro step (undecimated) and feeds the core's causal, bounded-memory
:class:`~bogie_core.assessment.TrackShiftAssessor` in blocks, so a run of any
length is assessed in constant memory.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from bogie_core.assessment import TrackShiftAssessor, band, prudhomme_limit
from bogie_core.linear import klingel_frequency
from bogie_core.parameters import BogieParams
from orchestrator.execution import Simulation
from orchestrator.observers import Observer

BLOCK = 2048


def hunting_frequency_estimate(sim: Simulation, wheelset: str, v: float, b: float) -> float | None:
    """Klingel's rigid-bogie frequency (Hz) at speed v (m/s) from a wheelset's parameters, half wheel base b (m);
    None without conicity (no kinematic oscillation)."""
    values = {k: float(sim.start_value(wheelset, k)) for k in ("lambda_e", "r_0", "l_0")}
    if not values["lambda_e"] > 0:
        return None
    return klingel_frequency(BogieParams(**values, b=b), v, bogie=True)


class TrackShiftObserver(Observer):
    """Assessment of H per axle: max |H|, 2 m sliding mean, sliding-rms instability indicator."""

    def __init__(self, sim: Simulation, axles: list[str], speed: float | None) -> None:
        self.axles = axles
        self.dt = sim.system.step
        self._h = np.array([sim.index[f"{a}.H"] for a in axles], dtype=np.intp)
        v_name = f"{axles[0]}.v" if axles else None
        self._v_index = sim.index.get(v_name) if v_name else None
        self._v0 = speed if speed is not None else (float(sim.start_value(axles[0], "v")) if axles else 0.0)
        xs = [abs(float(sim.start_value(a, "x"))) for a in axles]
        b = max(xs) if xs and max(xs) > 0 else BogieParams().b
        self.f0 = hunting_frequency_estimate(sim, axles[0], self._v0, b) if axles and self._v0 > 0 else None
        self.P_0 = float(sim.start_value(axles[0], "P_0")) if axles else BogieParams().P_0
        self._assessors = [TrackShiftAssessor(self.dt, self.f0) for _ in axles]
        self._buf = np.zeros((BLOCK, len(axles)))
        self._vbuf = np.zeros(BLOCK)
        self._k = 0

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        if not len(self._h):
            return
        self._buf[self._k] = signals[self._h]
        self._vbuf[self._k] = signals[self._v_index] if self._v_index is not None else self._v0
        self._k += 1
        if self._k == BLOCK:
            self._flush()

    def _flush(self) -> None:
        for j, a in enumerate(self._assessors):
            a.push(self._buf[:self._k, j], self._vbuf[:self._k])
        self._k = 0

    def finish(self, ok: bool, end=None) -> None:
        self._flush()

    def summary(self) -> dict[str, Any]:
        """The summary.json entries of the assessment (kN)."""
        if not self.axles:
            return {}  # no wheelset: no track shift force to assess
        res = [a.result() for a in self._assessors]
        limit = prudhomme_limit(self.P_0)
        out: dict[str, Any] = {
            "track_shift_force_2m_max_kN": [r.sliding_2m_max / 1e3 for r in res],
            "prudhomme_limit_kN": limit / 1e3,
            "axle_load_kN": self.P_0 / 1e3,
        }
        if self.f0 is not None:
            out["instability_rms_max_kN"] = [r.instability_rms_max / 1e3 for r in res]
            out["instability_band_hz"] = list(band(self.f0))
            out["instability_limit_kN"] = 0.5 * limit / 1e3
        return out
