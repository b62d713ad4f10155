"""Streaming assessment of a co-simulation run (docs/model.md §10) for summary.json.

The maxima are those of the signals, not of their macro-step samples: the units
report the extremes of each assessed output over every step (``x_max``,
``x_min``) and the WheelRail unit filters H on its own sub-steps (``H_lp``,
``H_2m``; fmus/README.md, "In-step extrema"), so no number here moves with the
macro step. :class:`TrackShiftObserver` sees every axle at every macro step
(undecimated): max |H| from ``H_max``/``H_min``, the 2 m sliding mean from
``H_2m_max``/``H_2m_min`` of the steps after the first 2 m, and the instability
indicator from the core's causal, bounded-memory
:class:`~bogie_core.assessment.InstabilityIndicator` fed with the macro samples of
``H_lp`` of every axle in blocks. An FMU without these outputs is assessed from the samples of
``H`` as before (a :class:`~bogie_core.assessment.TrackShiftAssessor` per axle).

The assessed section (EN 14363: the quantities of a track section) starts ``assess_from``
metres into the run, after the start transient (initial state, track entry): the maxima over
it are reported beside those of the whole run, and a note says when a maximum of the whole run
lies in the start transient (:func:`start_transient_notes`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from bogie_core.assessment import (
    WINDOW_M,
    AxleAssessment,
    InstabilityIndicator,
    TrackShiftAssessor,
    band,
    prudhomme_limit,
)
from bogie_core.linear import klingel_frequency
from bogie_core.parameters import BogieParams
from orchestrator.execution import Simulation
from orchestrator.observers import Observer

from ..scenario.vehicle import Vehicle
from .filters import run_sections

BLOCK = 2048
#: Suffixes of the in-step extremes of an output.
EXTREMA = ("_max", "_min")


def with_extrema(names: list[str]) -> list[str]:
    """``names`` each followed by its in-step extremes ``x_max``, ``x_min``."""
    return [m for n in names for m in (n, *(n + e for e in EXTREMA))]


def signal_peaks(peaks: dict[str, float]) -> dict[str, float]:
    """max |x| per signal x from the peaks of x and of its in-step extremes (where recorded)."""
    out: dict[str, float] = {}
    for name, value in peaks.items():
        base = next((name[:-len(e)] for e in EXTREMA if name.endswith(e) and name[:-len(e)] in peaks), name)
        out[base] = max(out.get(base, 0.0), value)
    return out


def hunting_frequency_estimate(wheelset: Mapping[str, Any], v: float, b: float) -> float | None:
    """Klingel's rigid-bogie frequency (Hz) at speed v (m/s) from a wheelset's parameter values
    (``lambda_e``, ``r_0``, ``l_0``), half wheel base b (m); None without conicity (no kinematic oscillation)."""
    values = {k: float(wheelset[k]) for k in ("lambda_e", "r_0", "l_0")}
    if not values["lambda_e"] > 0:
        return None
    return klingel_frequency(BogieParams(**values, b=b), v, bogie=True)


def _masked_max(values: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Per axle, the max of ``values`` (axles, rows; each >= 0 or NaN) over the ``rows`` selected
    (at least one): 0 stands for the unselected ones, which never exceeds a selected value."""
    return np.max(values, axis=1, where=rows, initial=0.0)


class TrackShiftObserver(Observer):
    """Assessment of H per axle: max |H|, 2 m sliding mean, sliding-rms instability indicator; max |H| and
    the 2 m mean also over the assessed section, from ``assess_from`` m of the bogie's run on.

    The axles are the vehicle's wheelsets, front first; the hunting frequency's wheelset parameters, the
    axle positions and the axle load ``P_0`` are the vehicle's values. ``speed`` (m/s) is the speed the
    run starts at; None (the scenario gives none) takes the start value of the front wheelset's input
    ``v`` from the simulation, the one value read back."""

    def __init__(self, sim: Simulation, vehicle: Vehicle, speed: float | None, assess_from: float = 0.0) -> None:
        axles = vehicle.wheelsets
        self.axles = axles
        self.assess_from = float(assess_from)
        self.dt = sim.system.step
        #: True if the WheelRail FMUs report the in-step extremes and the fine-sampled H_lp, H_2m
        self.fine = bool(axles) and all(f"{a}.{n}" in sim.index for a in axles
                                        for n in ("H_max", "H_min", "H_lp", "H_2m_max", "H_2m_min"))
        self._h = np.array([sim.index[f"{a}.H"] for a in axles], dtype=np.intp)
        if self.fine:
            self._lp = np.array([sim.index[f"{a}.H_lp"] for a in axles], dtype=np.intp)
            self._ext = np.array([[sim.index[f"{a}.{n}"] for n in ("H_max", "H_min", "H_2m_max", "H_2m_min")]
                                  for a in axles], dtype=np.intp)
            self._abs_max = np.zeros(len(axles))
            self._2m_full = np.zeros(len(axles))
            self._2m_partial = np.zeros(len(axles))
            self._abs_assessed = np.zeros(len(axles))
            self._2m_assessed = np.zeros(len(axles))
            self._run = 0.0
            self._ebuf = np.zeros((BLOCK, len(axles), 4))
            self._nbuf = np.zeros(BLOCK, dtype=bool)
        v_name = f"{axles[0]}.v" if axles else None
        self._v_index = sim.index.get(v_name) if v_name else None
        self._v0 = speed if speed is not None else (float(sim.start_value(axles[0], "v")) if axles else 0.0)
        values = [vehicle.values[a] for a in axles]
        xs = [abs(float(v["x"])) for v in values]
        b = max(xs) if xs and max(xs) > 0 else BogieParams().b
        self.f0 = hunting_frequency_estimate(values[0], self._v0, b) if axles and self._v0 > 0 else None
        self.P_0 = float(values[0]["P_0"]) if axles else BogieParams().P_0
        # with the units' in-step extrema the maxima are the observer's own, and one indicator over every
        # axle gives the sliding rms; else an assessor per axle gives both from the samples of H
        self._assessors = [] if self.fine else [TrackShiftAssessor(self.dt, self.f0, sections=run_sections())
                                                for _ in axles]
        self._indicator = (InstabilityIndicator(self.dt, self.f0, len(axles), sections=run_sections())
                           if self.fine and self.f0 else None)
        self._buf = np.zeros((BLOCK, len(axles)))
        self._vbuf = np.zeros(BLOCK)
        self._k = 0

    def observe(self, n: int, t: float, signals: np.ndarray) -> None:
        # [cheaper observer] only copies per step; the extremes, the distance run and the
        # blocks for the assessors are reduced per block (_flush), in the same order as step by step.
        if not len(self._h):
            return
        k = self._k
        self._vbuf[k] = signals[self._v_index] if self._v_index is not None else self._v0
        if self.fine:
            np.take(signals, self._ext, out=self._ebuf[k])
            np.take(signals, self._lp, out=self._buf[k])
            self._nbuf[k] = n != 0
        else:
            np.take(signals, self._h, out=self._buf[k])
        self._k = k + 1
        if self._k == BLOCK:
            self._flush()

    takes_blocks = True

    def observe_block(self, n_first: int, times: np.ndarray, rows: np.ndarray) -> None:
        """What :meth:`observe` copies, for a block of steps at once (reduced at the same rows)."""
        if not len(self._h):
            return
        done = 0
        while done < len(rows):
            k = min(len(rows) - done, BLOCK - self._k)
            part, at = rows[done:done + k], slice(self._k, self._k + k)
            self._vbuf[at] = part[:, self._v_index] if self._v_index is not None else self._v0
            if self.fine:
                self._ebuf[at] = part[:, self._ext]
                self._buf[at] = part[:, self._lp]
                self._nbuf[at] = np.arange(n_first + done, n_first + done + k) != 0
            else:
                self._buf[at] = part[:, self._h]
            self._k += k
            done += k
            if self._k == BLOCK:
                self._flush()

    def _flush(self) -> None:
        k = self._k
        if self.fine and k:
            # (axles, 4, rows), rows last and contiguous: numpy reduces a short inner axis (4 extremes,
            # 2 axles) slowly, and max is exact in any order, so the maxima are those of any layout
            e = np.ascontiguousarray(np.abs(self._ebuf[:k]).transpose(1, 2, 0))  # H_max, H_min, H_2m_max, H_2m_min
            h_abs = np.maximum(e[:, 0], e[:, 1])  # (axles, rows)
            m2 = np.maximum(e[:, 2], e[:, 3])
            np.maximum(self._abs_max, h_abs.max(axis=1), out=self._abs_max)
            # the distance run after each row, added row after row as before (0 at n = 0)
            ds = np.where(self._nbuf[:k], self._vbuf[:k] * self.dt, 0.0)
            run = np.add.accumulate(np.concatenate(([self._run], ds)))[1:]
            self._run = run[-1]
            full = run >= WINDOW_M * (1.0 - 1e-12)
            if full.any():
                np.maximum(self._2m_full, _masked_max(m2, full), out=self._2m_full)
            if not full.all():
                np.maximum(self._2m_partial, _masked_max(m2, ~full), out=self._2m_partial)
            # a step belongs to the assessed section when it ends beyond assess_from (its extremes are the step's)
            assessed = run > self.assess_from
            if assessed.any():
                np.maximum(self._abs_assessed, _masked_max(h_abs, assessed), out=self._abs_assessed)
                both = assessed & full
                if both.any():
                    np.maximum(self._2m_assessed, _masked_max(m2, both), out=self._2m_assessed)
        if self._indicator is not None and k:
            self._indicator.push(self._buf[:k], self._vbuf[:k] * self.dt)
        for j, a in enumerate(self._assessors):
            a.push(self._buf[:k, j], self._vbuf[:k])
        self._k = 0

    def finish(self, ok: bool, end=None) -> None:
        self._flush()

    def summary(self) -> dict[str, Any]:
        """The summary.json entries of the assessment (kN)."""
        if not self.axles:
            return {}  # no wheelset: no track shift force to assess
        res = [a.result() for a in self._assessors]
        if self.fine:
            sliding = self._2m_full if self._run >= WINDOW_M * (1.0 - 1e-12) else self._2m_partial
            rms = self._indicator.result() if self._indicator is not None else [None] * len(self.axles)
            res = [AxleAssessment(float(a), float(s), r) for a, s, r in zip(self._abs_max, sliding, rms)]
        limit = prudhomme_limit(self.P_0)
        out: dict[str, Any] = {
            "track_shift_force_2m_max_kN": [r.sliding_2m_max / 1e3 for r in res],
            "prudhomme_limit_kN": limit / 1e3,
            "axle_load_kN": self.P_0 / 1e3,
        }
        if self.fine:
            out.update(self._assessed_section(limit))
        if self.f0 is not None:
            out["instability_rms_max_kN"] = [r.instability_rms_max / 1e3 for r in res]
            out["instability_band_hz"] = list(band(self.f0))
            out["instability_limit_kN"] = 0.5 * limit / 1e3
        return out

    def _assessed_section(self, limit: float) -> dict[str, Any]:
        """The summary entries of the assessed section (kN; None where the run does not reach past it)."""
        reached = self._run > self.assess_from
        full = self._run >= self.assess_from + WINDOW_M * (1.0 - 1e-12)
        return {
            "assessed_section_m": [self.assess_from, self._run],
            "max_abs_track_shift_force_assessed_kN": (self._abs_assessed / 1e3).tolist() if reached else None,
            "track_shift_force_2m_max_assessed_kN": (self._2m_assessed / 1e3).tolist() if full else None,
            "prudhomme_ratio_assessed": (self._2m_assessed / limit).tolist() if full else None,
        }


def start_transient_notes(summary: dict[str, Any]) -> list[str]:
    """A note per quantity (max |H|, the 2 m mean) whose maximum over the run lies in the start transient
    (the first ``assessed_section_m[0]`` m), above its maximum over the assessed section, naming the axles."""
    section = summary.get("assessed_section_m")
    if not section or not section[0] > 0 or not summary.get("axles"):
        return []
    if summary.get("max_abs_track_shift_force_assessed_kN") is None:
        return [f"the whole run ({section[1]:.4g} m) lies in the start transient (the first {section[0]:g} m: "
                f"initial state, track entry): nothing is assessed; run longer or lower track.assess_from_m"]
    notes = []
    for key, assessed_key, what in (
            ("max_abs_track_shift_force_kN", "max_abs_track_shift_force_assessed_kN", "max |H|"),
            ("track_shift_force_2m_max_kN", "track_shift_force_2m_max_assessed_kN", "the max of the 2 m mean of H")):
        pairs = zip(summary["axles"], summary.get(key, []), summary.get(assessed_key) or [])
        hits = [f"{axle} ({whole:.4g} kN; {part:.4g} kN over the assessed section)"
                for axle, whole, part in pairs if whole > part]
        if hits:
            notes.append(f"{what} over the run lies in the start transient (the first {section[0]:g} m: initial "
                         f"state, track entry; assessed section {section[0]:g}-{section[1]:.4g} m) for "
                         + ", ".join(hits))
    return notes
