"""Stages on the drive unit: the absorber (Fig. 11), the suspension frequency of drives A and B
(Figs. 18/19, eq. 12) and the §4 swing-rod studies on the Table 1 bogie (``drive-study``).

The §4 time-domain sweeps run the physical-drive scenarios (2 ms) at 200 km/h on one
DB-high sample from ``bogie-cosim track``; they are a bogie with the Table 2 drives, not the
paper's locomotives (those are the ``loco-*`` stages), see docs/drive.md §6.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import replace
from typing import Any

import numpy as np

from bogie_core.bogie import bogie_model
from bogie_core.linear import OperatingPoint, critical_speed, operating_point
from bogie_core.parameters import DRIVE_PRESETS, BogieParams

from ..analysis.absorber import write_absorber
from ..analysis.drive_frequency import write_sweep
from ..studies.common import Claim
from ..studies.drive import DriveStudy, run_drive_study
from ..studies.drive_common import scenario_for
from ..studies.track_seeds import TrackSpec
from .stage import Figure, StageContext, StageOutput, argbest, coupling, finite, fmt, read_csv, verdict

#: The paper's cut of the max track shift force, flexible against h = 0 (§5), percent.
PAPER_CUT = {"A": 45.0, "B": 34.0}
#: Tolerance of a percentage claim, percentage points.
CUT_TOL = 10.0
#: Target hunting frequency of §4, Hz, and the tolerance on "h = 0.1 m", m.
F_HUNT, H_TOL = 2.0, 0.025
SPEED_KMH = 200.0
K_C = DRIVE_PRESETS["A"].k_c  # Table 2, both drives


def _couplings(ctx: StageContext) -> str:
    """The physical-drive scenarios' default couplings, for the stage notes."""
    return ", ".join(f"drive {d}: {coupling(scenario_for(d, ctx.scenarios), ctx.fmu_dir)}" for d in ("A", "B"))


# -- Fig. 11 ------------------------------------------------------------------------------
def fig11(ctx: StageContext) -> StageOutput:
    """|y_f / y_w| against f_y / f_hunting (eqs. 7–10), for three readings of the equivalent parameters."""
    out = ctx.out
    write_absorber(out)
    write_absorber(out / "table2_mass", m_de=4000.0, definition="natural", kces=(K_C,))
    panels = (json.loads((out / "absorber_summary.json").read_text())["panels"]
              + json.loads((out / "table2_mass" / "absorber_summary.json").read_text())["panels"])
    names = ["docs/model.md equivalent parameters (m_de = 1765 kg, k_ce = 0.34 MN/m)",
             "k_ce = 0 (the classic absorber, m_de = 1765 kg)",
             "Table 2 drive mass m_de = 4000 kg, k_ce = 0.34 MN/m, f_y the drive's own frequency (§4)"]
    verdicts = [_fig11_verdict(k, name, panel) for k, (name, panel) in enumerate(zip(names, panels), start=1)]
    return StageOutput(
        figures=[Figure(ctx.rel(out / "absorber.png"), "Fig. 11: frame/wheelset amplitude ratio against f_y / "
                                                        "f_hunting (eq. 7 with damping), k_ce = 0.34 MN/m and 0"),
                 Figure(ctx.rel(out / "table2_mass" / "absorber.png"),
                        "Fig. 11 with the Table 2 drive mass (4000 kg) and f_y measured as the drive's own "
                        "frequency, (2π f_y)² m_de = k_y + k_ce")],
        data=[ctx.rel(out / "absorber.csv"), ctx.rel(out / "absorber_summary.json"),
              ctx.rel(out / "table2_mass" / "absorber.csv")], verdicts=verdicts,
        notes=["Hunting frequency 2 Hz (the paper's value at 200 km/h); ξ_y = 0, 0.05, 0.1, 0.2, 0.3; "
               "'slightly below 1' read as 0.85 ≤ f_y/f_h < 1."])


def _fig11_verdict(k: int, name: str, panel: dict[str, Any]) -> Claim:
    small = [m for m in panel["minima"] if 0.0 < m["xi_y"] <= 0.1]
    ok = bool(small) and all(m["interior_minimum"] and 0.85 <= m["min_frequency_ratio"] < 1.0 for m in small)
    opt = panel["optimal_frequency_ratio"]
    ours = (f"undamped notch (eq. 9) at f_y/f_h = {opt:.3f}" if opt is not None else "no notch: eq. (9) gives k_y "
            f"= {panel['optimal_k_y_N_per_m'] / 1e3:.0f} kN/m < 0") + "; minimum " + ", ".join(
        f"ξ {m['xi_y']:g}: {m['min_amplitude_ratio']:.2f} at {m['min_frequency_ratio']:.3f}"
        + ("" if m["interior_minimum"] else " (edge)") for m in panel["minima"])
    if ok:
        why = "Damping moves the minimum slightly below the undamped tuning at f_y/f_h = 1."
    elif opt is None:
        why = ("The hollow shaft alone holds the drive above the hunting frequency (m_de ω0² < k_ce), so no k_y "
               "tunes the absorber and the ratio has no notch.")
    else:
        why = (f"The notch sits at f_y/f_h = {opt:.2f}, not near 1: with k_ce > 0 the modal f_y of eq. (4) "
               "leaves out the coupling stiffness." if abs(opt - 1.0) > 0.05 else
               "Damping moves the minimum outside 0.85–1 (or fills the notch).")
    return verdict(f"fig11.{k}", "11", f"with damping the amplitude ratio is lowest slightly below f_y/f_h = 1 "
                                       f"[{name}]", ours, "interior minimum at 0.85 ≤ f_y/f_h < 1 for ξ_y = 0.05 "
                                                          "and 0.1", ok, why, panel)


# -- Figs. 18/19 --------------------------------------------------------------------------
def _frequencies(path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(h, f_y with k_c = 0, f_y with the Table 2 k_c) over h > 0, m and Hz (eq. 12)."""
    rows = [r for r in read_csv(path) if r["h_m"] > 0]
    keys = list(rows[0])
    return (np.array([r["h_m"] for r in rows]), np.array([r[keys[1]] for r in rows]),
            np.array([r[keys[3]] for r in rows]))


def h_at(h: np.ndarray, f: np.ndarray, target: float) -> float | None:
    """The rod length (m) at which the falling f_y(h) equals ``target`` Hz (None outside the range)."""
    if not f.min() <= target <= f.max():
        return None
    return float(np.interp(target, f[::-1], h[::-1]))


def fig18_19(ctx: StageContext) -> StageOutput:
    """f_y against h for drives A and B, k_c = 0 and Table 2 (eq. 12)."""
    out = ctx.out
    data = {}
    for d in ("A", "B"):
        write_sweep(d, DRIVE_PRESETS[d], out)
        data[d] = _frequencies(out / f"drive_frequency_{d}.csv")
    return StageOutput(
        figures=[Figure(ctx.rel(out / f"drive_frequency_{d}.png"), f"Fig. {18 if d == 'A' else 19}: suspension "
                        f"frequency of drive {d} against the swing-rod length (eq. 12 and its approximation)")
                 for d in ("A", "B")],
        data=[ctx.rel(out / f"drive_frequency_{d}.csv") for d in ("A", "B")], verdicts=_fig18_verdicts(data),
        notes=["Eq. (12) exact (the approximation drops I_d and is 10–12 % high); frame and wheelset fixed."])


def _fig18_verdicts(data: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]) -> list[Claim]:
    out = []
    beyond = {(d, kc): float(f[h > 0.1].max()) for d, (h, f0, fk) in data.items() for kc, f in (("0", f0), ("kc", fk))}
    h3 = {(d, kc): h_at(h, f, 3.0) for d, (h, f0, fk) in data.items() for kc, f in (("0", f0), ("kc", fk))}
    ok = all(v < 3.0 for v in beyond.values())
    out.append(verdict(
        "fig18-19.1", "18, 19", "when h is greater than 100 mm, f_y is less than 3 Hz",
        "largest f_y for h > 0.1 m: " + ", ".join(f"{d} k_c {'0' if kc == '0' else '0.34'}: {v:.2f} Hz"
                                                 for (d, kc), v in beyond.items())
        + "; f_y = 3 Hz at h = " + ", ".join(f"{fmt(v, 'm', 3)} ({d}, k_c {'0' if kc == '0' else '0.34'})"
                                             for (d, kc), v in h3.items()),
        "f_y (eq. 12) < 3 Hz for every h > 0.1 m, both drives, both k_c", ok,
        "Every rod longer than 0.1 m puts both drives below 3 Hz (B with k_c comes closest)." if ok else
        "At least one drive stays at or above 3 Hz beyond h = 0.1 m.", {"max_f_y_beyond_0.1m_hz": beyond}))
    convex = {d: all(np.all(np.diff(f) < 0) and np.all(np.diff(f, 2) > 0) for f in (f0, fk))
              for d, (h, f0, fk) in data.items()}
    out.append(verdict(
        "fig18-19.2", "18, 19", "short swing rods have the greater impact on f_y; lengthening them further brings "
                                "little", "; ".join(f"{d}: f_y(k_c 0.34) {np.interp(0.05, h, fk):.2f} → "
                                                   f"{np.interp(0.1, h, fk):.2f} → {np.interp(0.5, h, fk):.2f} Hz at "
                                                   "h = 0.05 / 0.1 / 0.5 m" for d, (h, f0, fk) in data.items()),
        "f_y falls with h and the fall slows (convex) on the 5 mm grid, both drives, both k_c", all(convex.values()),
        "Eq. (12) goes like √(a/h + b): steep for short rods, flat for long ones." if all(convex.values()) else
        "Not convex everywhere.", {"convex": convex}))
    at = {}
    for d, (h, f0, fk) in data.items():
        hd = DRIVE_PRESETS[d].h
        at[d] = {"h_m": hd, "f_kc0_hz": float(np.interp(hd, h, f0)), "f_kc_hz": float(np.interp(hd, h, fk))}
        at[d]["rise"] = at[d]["f_kc_hz"] / at[d]["f_kc0_hz"] - 1
    band = (data["A"][0] >= 0.1) & (data["A"][0] <= 0.5)
    rise_a = data["A"][2][band] / data["A"][1][band] - 1
    rise_b = data["B"][2][band] / data["B"][1][band] - 1
    ok = bool(np.all(rise_b > rise_a) and np.all(data["B"][2][band] > data["A"][2][band]) and at["B"]["rise"] >= 0.25)
    out.append(verdict(
        "fig18-19.3", "18, 19", "on drive B (swing rods and hollow shaft on the same side) k_c has an obvious "
                                "effect on f_y, and f_y is larger",
        "; ".join(f"{d} at its Table 2 h = {a['h_m']:g} m: {a['f_kc0_hz']:.2f} → {a['f_kc_hz']:.2f} Hz with k_c "
                  f"({100 * a['rise']:+.0f} %)" for d, a in at.items()),
        "over h = 0.1–0.5 m B's relative rise from k_c exceeds A's and B's f_y exceeds A's; B's rise ≥ 25 % at "
        "its Table 2 h", ok,
        "The coupling stiffness acts at l_3 = 1.2 m on B against 0.61 m on A: its term (k_c/m_d)(l_3/l_2)² in "
        "eq. (12) is larger." if ok else "B's f_y does not react more to k_c than A's.", {"at_table2_h": at}))
    h2 = {(d, kc): h_at(h, f, F_HUNT) for d, (h, f0, fk) in data.items() for kc, f in (("0", f0), ("kc", fk))}

    def near(x):
        return x is not None and abs(x - 0.1) <= H_TOL

    fb = data["B"][2]
    cases = [("fig18-19.4", "drive A (Table 2 k_c): the optimal rod length is 0.1 m", h2[("A", "kc")],
              near(h2[("A", "kc")])),
             ("fig18-19.5", "drive B (Table 2 k_c): the longer the rod the better, within 0–0.5 m",
              h2[("B", "kc")], bool(np.all(fb > F_HUNT))),
             ("fig18-19.6", "drive B with k_c = 0: the optimal rod length is 0.1 m", h2[("B", "0")],
              near(h2[("B", "0")]))]
    for cid, claim, h_opt, ok in cases:
        long_b = cid.endswith(".5")
        out.append(verdict(
            cid, "18, 19", f"hunting at {F_HUNT:g} Hz, {claim}",
            (f"f_y of B with k_c stays above {F_HUNT:g} Hz up to 0.5 m (minimum {fb.min():.2f} Hz)" if long_b and ok
             else f"f_y = {F_HUNT:g} Hz at h = {fmt(h_opt, 'm', 3)}"),
            ("f_y > 2 Hz over the whole range (so f_y approaches 2 Hz as h grows)" if long_b else
             f"f_y = {F_HUNT:g} Hz within ±{H_TOL * 1e3:.0f} mm of h = 0.1 m (eq. 12)"), ok,
            ("f_y approaches 2 Hz from above as the rod grows, so the longest rod is the best tuned (eq. 12)."
             if long_b and ok else "Read by eq. (12): this rod tunes the drive to the hunting frequency." if ok else
             "By eq. (12) the rod that tunes the drive to 2 Hz is elsewhere."), {"h_at_2hz_m": h_opt}))
    return out


# -- §4 swing-rod studies: linear critical speed ------------------------------------------
def s4_vcrit(ctx: StageContext) -> StageOutput:
    """Linear critical speed of the Table 1 bogie with drives A/B against h (per k_c) and c_y."""
    out = ctx.out
    run_drive_study(DriveStudy("vcrit", out, say=print))
    run_drive_study(DriveStudy("vcrit", out, vs="c_y", say=print))
    rows = read_csv(out / "drive_vcrit_AB.csv")
    rows_cy = read_csv(out / "drive_vcrit_c_y_AB.csv")

    def sel(d, kc):
        return sorted((r for r in rows if r["drive"] == d and r["k_c_N_per_m"] == kc), key=lambda r: r["h_m"])

    def best_h(d, kc):
        return argbest([r for r in sel(d, kc) if r["h_m"] > 0], "critical_speed_kmh", largest=True)

    verdicts = []
    a = {kc: best_h("A", kc) for kc in (0.0, K_C)}
    ok = all(abs(b["h_m"] - 0.1) <= 0.05 for b in a.values())
    verdicts.append(verdict(
        "s4-vcrit.1", "§4 (critical speed)", "drive A: the optimal swing-rod length is about 0.1 m",
        "; ".join(f"k_c {kc / 1e6:g} kN/mm: highest {b['critical_speed_kmh']:.0f} km/h at h = {b['h_m']:g} m"
                  for kc, b in a.items()),
        "h of the highest linear critical speed within 0.05 m of 0.1 m, both k_c", ok,
        "The linear critical speed of the A bogie peaks near the rod that tunes f_y to the hunting frequency."
        if ok else "The peak of the critical speed lies elsewhere.",
        {str(kc): {"h_m": b["h_m"], "critical_speed_kmh": b["critical_speed_kmh"]} for kc, b in a.items()}))
    b_kc = [r for r in sel("B", K_C) if r["h_m"] >= 0.1]
    v = [r["critical_speed_kmh"] for r in b_kc]
    ok = all(finite(x) for x in v) and all(y >= x for x, y in itertools.pairwise(v)) and v[-1] > v[0]
    verdicts.append(verdict(
        "s4-vcrit.2", "§4 (critical speed)", "drive B with the Table 2 k_c: the longer the rod the better",
        f"critical speed {fmt(v[0], 'km/h')} at h = {b_kc[0]['h_m']:g} m → {fmt(v[-1], 'km/h')} at "
        f"{b_kc[-1]['h_m']:g} m", "non-decreasing in h from 0.1 m on and higher at the longest rod", ok,
        "Longer rods keep raising B's critical speed, a little." if ok else "Not monotonic.",
        {"critical_speed_kmh": dict(zip([r["h_m"] for r in b_kc], v))}))
    b0 = best_h("B", 0.0)
    ok = abs(b0["h_m"] - 0.1) <= 0.05
    v_none = critical_speed(bogie_model(BogieParams(), "none"), 600 / 3.6).speed_kmh
    below = finite(v_none) and b0["critical_speed_kmh"] < v_none
    verdicts.append(verdict(
        "s4-vcrit.3", "§4 (critical speed)", "drive B with k_c = 0: the optimal rod length is 0.1 m",
        f"highest {b0['critical_speed_kmh']:.0f} km/h at h = {b0['h_m']:g} m (bogie without drive "
        f"{fmt(v_none, 'km/h')})", "within 0.05 m of 0.1 m", ok,
        "As the paper says." if ok else
        f"The highest critical speed of B with k_c = 0 is at h = {b0['h_m']:g} m"
        + (", and with these masses on the Table 1 frame it stays below the bogie without drive." if below else "."),
        {"h_m": b0["h_m"], "critical_speed_kmh": b0["critical_speed_kmh"], "no_drive_kmh": v_none}))
    for d, (lo, hi), cid in (("A", (10e3, 20e3), "s4-vcrit.4"), ("B", (5e3, 10e3), "s4-vcrit.5")):
        b = argbest([r for r in rows_cy if r["drive"] == d], "critical_speed_kmh", largest=True)
        ok = lo <= b["c_y_N_s_per_m"] <= hi
        verdicts.append(verdict(
            cid, "23, 26 (critical speed)", f"drive {d}: the best lateral damper is c_y = {lo / 1e3:g}–{hi / 1e3:g} "
                                            "kN s/m", f"highest critical speed {b['critical_speed_kmh']:.0f} km/h "
                                                      f"at c_y = {b['c_y_N_s_per_m'] / 1e3:g} kN s/m",
            f"c_y of the highest linear critical speed in {lo / 1e3:g}–{hi / 1e3:g} kN s/m", ok,
            f"The critical speed peaks {'inside' if ok else 'outside'} the paper's range (which the paper reads from "
            "the track shift force, stage s4-cy).",
            {"c_y_N_s_per_m": b["c_y_N_s_per_m"], "critical_speed_kmh": b["critical_speed_kmh"]}))
    return StageOutput(
        figures=[Figure(ctx.rel(out / "drive_vcrit_AB.png"), "§4: linear critical speed of the Table 1 bogie with "
                                                              "two drives A or B against h (h = 0: lumped)"),
                 Figure(ctx.rel(out / "drive_vcrit_c_y_AB.png"), "§4: linear critical speed against c_y "
                                                                  "(Table 2 h and k_c)")],
        data=[ctx.rel(out / "drive_vcrit_AB.csv"), ctx.rel(out / "drive_vcrit_c_y_AB.csv")], verdicts=verdicts,
        notes=["The Table 1 bogie carrying two Table 2 drives (4000 / 4146 kg), not the paper's locomotives "
               "(docs/drive.md §6)."])


#: Fraction of the linear critical speed above which a stable vehicle counts as close to hunting.
NEAR_CRITICAL = 0.9
#: Second running speed at which a cut is checked for robustness, km/h.
CHECK_KMH = 160.0


def hunting_context(v_rigid: float | None, v_flex: float | None, speed_kmh: float) -> str:
    """A sentence on where the h = 0 and the flexible vehicle run against their linear critical speeds (km/h)."""
    hunts = [v is not None and v < speed_kmh for v in (v_rigid, v_flex)]
    near = [v is not None and not h and speed_kmh >= NEAR_CRITICAL * v for v, h in zip((v_rigid, v_flex), hunts)]
    if all(hunts):
        return (f"both are below the {speed_kmh:g} km/h of the runs, so the vehicle hunts into flange contact "
                "whatever h; the cut compares two limit cycles.")
    if hunts[0]:
        return (f"only the h = 0 vehicle hunts at {speed_kmh:g} km/h, which inflates the cut (its force is that of "
                "a flange limit cycle).")
    if hunts[1]:
        return f"the flexible vehicle hunts at {speed_kmh:g} km/h and the h = 0 one does not."
    if near[0] and not near[1]:
        return (f"both are stable at {speed_kmh:g} km/h, but the h = 0 vehicle runs at "
                f"{speed_kmh / v_rigid:.2f} of its critical speed (lightly damped), the flexible one well below "
                "its own: part of the cut is the distance from hunting, not the suspension's effect alone.")
    if any(near):
        return (f"both are stable at {speed_kmh:g} km/h, and both within {100 * (1 - NEAR_CRITICAL):.0f} % of their "
                "critical speeds.")
    return (f"both are stable at {speed_kmh:g} km/h and at most {NEAR_CRITICAL:g} of their critical speeds, so the "
            "cut is the suspension's own effect on the track response.")


def operating_points(drive: str, hs: list[float], speed_kmh: float, k_c: float = K_C,
                     parameter: str = "h") -> list[OperatingPoint]:
    """The Table 1 bogie with two drives ``drive`` at each value of ``parameter`` (h in m, or c_y):
    its operating point at ``speed_kmh``."""
    out = []
    for value in hs:
        d = replace(DRIVE_PRESETS[drive], **{parameter: float(value)}, k_c=float(k_c))
        out.append(operating_point(bogie_model(BogieParams(), "flexible", d, d), speed_kmh / 3.6))
    return out


def _speed_verdict(cut: float, cut_check: float) -> str:
    """'robust to the speed' if the cut (percent) at the check speed is within :data:`CUT_TOL` points."""
    return "robust to the speed" if abs(cut_check - cut) <= CUT_TOL else "not robust to the speed"


def robustness(cut: float, cut_check: float, speed_kmh: float = CHECK_KMH) -> str:
    """Whether a cut (percent) at the study speed holds at ``speed_kmh`` (within :data:`CUT_TOL` points)."""
    if not (finite(cut) and finite(cut_check)):
        return f"not checked at {speed_kmh:g} km/h"
    return f"cut {cut_check:.0f} % at {speed_kmh:g} km/h: " + _speed_verdict(cut, cut_check)


# -- §4 swing-rod studies: co-simulated -----------------------------------------------------
H_QUICK = (0.0, 0.05, 0.1, 0.2, 0.3, 0.5)
CY_QUICK = (0.0, 5e3, 10e3, 20e3, 40e3, 80e3)


def stop_s(quick: bool) -> float:
    """Simulated time per point of the §4 sweeps, s."""
    return 6.0 if quick else 10.0


def study_track(ctx: StageContext) -> TrackSpec:
    """Track of the time-domain stages: the studies' own policy (generated DB-high track,
    seeds 1–5, docs/track.md) in the full run, one sample (seed 1) in the quick run."""
    return TrackSpec(seeds=(1,)) if ctx.quick else TrackSpec()


def track_note(ctx: StageContext) -> str:
    """The track of the time-domain stages, for the notes."""
    return ("one DB-high sample (seed 1), so differences of a few percent are noise" if ctx.quick else
            "generated DB-high track, the mean over seeds 1–5 (the spread is in the CSVs and plots)")


def s4_h(ctx: StageContext) -> StageOutput:
    """Co-simulated max |H| and frame displacement against h, drives A and B, k_c = 0 and Table 2."""
    out, stop = ctx.out, stop_s(ctx.quick)
    run_drive_study(DriveStudy("h", out, ("A", "B"), speed_kmh=SPEED_KMH, stop=stop, track=study_track(ctx),
                               values=H_QUICK if ctx.quick else None, scenarios=ctx.scenarios, fmu_dir=ctx.fmu_dir,
                               quiet=True, say=print))
    rows = {d: read_csv(out / f"drive_h_{d}.csv") for d in ("A", "B")}
    verdicts = []

    def curve(d, kc):
        return sorted((r for r in rows[d] if r["k_c_N_per_m"] == kc), key=lambda r: r["h_m"])

    flat = {}
    for d, kc in (("A", 0.0), ("A", K_C), ("B", 0.0)):
        c = curve(d, kc)
        at = next(r["H_max_kN"] for r in c if r["h_m"] == 0.1)
        beyond = argbest([r for r in c if r["h_m"] > 0.1], "H_max_kN")
        flat[(d, kc)] = (at, beyond)
    ok = all(finite(a) and b and b["H_max_kN"] >= 0.95 * a for a, b in flat.values())
    verdicts.append(verdict(
        "s4-h.1", "§4/§5 (bogie)", "rods longer than 0.1 m bring no apparent further gain",
        "; ".join(f"{d} k_c {kc / 1e6:g}: max|H| {fmt(a, 'kN', 1)} at 0.1 m, lowest beyond "
                  f"{fmt(b['H_max_kN'], 'kN', 1)} at {b['h_m']:g} m" for (d, kc), (a, b) in flat.items()),
        "lowest max|H| over h > 0.1 m ≥ 0.95 × max|H| at 0.1 m (A both k_c, B k_c = 0)", ok,
        "Beyond 0.1 m the track shift force changes by less than 5 %." if ok else
        "A longer rod still lowers the force by more than 5 %: " + ", ".join(
            f"{d} k_c {kc / 1e6:g} by {100 * (1 - b['H_max_kN'] / a):.0f} % at {b['h_m']:g} m"
            for (d, kc), (a, b) in flat.items() if b["H_max_kN"] < 0.95 * a) + ".",
        {f"{d}_{kc:g}": {"H_at_0.1_kN": a, "H_min_beyond_kN": b["H_max_kN"], "h_min_beyond_m": b["h_m"]}
         for (d, kc), (a, b) in flat.items()}))
    c = curve("B", K_C)
    at, last = next(r["H_max_kN"] for r in c if r["h_m"] == 0.1), c[-1]["H_max_kN"]
    ok = finite(at) and finite(last) and last <= 0.95 * at
    verdicts.append(verdict(
        "s4-h.2", "§5 (bogie)", "drive B with the Table 2 k_c: increasing the rod length improves the dynamics",
        f"max|H| {fmt(at, 'kN', 1)} at 0.1 m, {fmt(last, 'kN', 1)} at {c[-1]['h_m']:g} m",
        "max|H| at the longest rod ≤ 0.95 × at 0.1 m", ok,
        "The longer rod lowers B's force." if ok else "The longest rod does not lower B's force by 5 %.",
        {"H_at_0.1_kN": at, "H_longest_kN": last}))
    for d, cid in (("A", "s4-h.3"), ("B", "s4-h.4")):
        c = curve(d, K_C)
        red = next(r for r in json.loads((out / f"drive_h_{d}_reduction.json").read_text())["reductions"]
                   if r["metric"] == "H_max_kN" and r["k_c"] == K_C)
        h0, best = red["h0_value"], {"h_m": red["best_h"], "H_max_kN": red["best_value"]}
        cut = red["reduction_percent"]
        ops = operating_points(d, [0.0, best["h_m"]], SPEED_KMH)
        ok = finite(cut) and abs(cut - PAPER_CUT[d]) <= CUT_TOL
        v0, vb = ops[0].critical_speed_kmh, ops[1].critical_speed_kmh
        check_dir = out / f"at_{CHECK_KMH:g}kmh"
        run_drive_study(DriveStudy("h", check_dir, (d,), speed_kmh=CHECK_KMH, stop=stop, track=study_track(ctx),
                                   values=(0.0, best["h_m"]), scenarios=ctx.scenarios, fmu_dir=ctx.fmu_dir,
                                   quiet=True, plot=False, say=print))
        red_check = next(r for r in json.loads((check_dir / f"drive_h_{d}_reduction.json").read_text())["reductions"]
                         if r["metric"] == "H_max_kN" and r["k_c"] == K_C)
        cut_check = red_check["reduction_percent"]
        best_label = f"h = {best['h_m']:g} m"
        point = f"{ops[0].describe('h = 0')}; {ops[1].describe(best_label)}; {robustness(cut, cut_check)}"
        verdicts.append(verdict(
            cid, "§5 (bogie)", f"the flexible suspension cuts the track shift force by {PAPER_CUT[d]:g} % against the "
                               f"non-elastic connection (drive {d}, locomotive {1 if d == 'A' else 2})",
            f"{fmt(cut, '%')} (max|H| {fmt(h0, 'kN', 1)} at h = 0 → {fmt(best['H_max_kN'], 'kN', 1)} at "
            f"{best['h_m']:g} m; Table 2 k_c, {SPEED_KMH:g} km/h)", f"within ±{CUT_TOL:g} points of "
                                                                   f"{PAPER_CUT[d]:g} %", ok,
            f"Linear critical speed {fmt(v0, 'km/h')} at h = 0 and {fmt(vb, 'km/h')} at the best h: "
            + hunting_context(v0, vb, SPEED_KMH) + f" At {CHECK_KMH:g} km/h the cut is {fmt(cut_check, '%')} ("
            + _speed_verdict(cut, cut_check)
            + "). This is a bogie with the Table 2 drives, not the paper's locomotive.",
            {"cut_percent": cut, "H_h0_kN": h0, "H_best_kN": best["H_max_kN"], "best_h_m": best["h_m"],
             "critical_speed_h0_kmh": v0, "critical_speed_best_kmh": vb, "speed_ratio_h0": ops[0].ratio,
             "speed_ratio_best": ops[1].ratio, "damping_ratio_h0": ops[0].damping_ratio,
             "damping_ratio_best": ops[1].damping_ratio, f"cut_at_{CHECK_KMH:g}kmh_percent": cut_check},
            point))
    return StageOutput(
        figures=[Figure(ctx.rel(out / f"drive_h_{d}.png"), f"§4: drive {d} on the Table 1 bogie against the "
                        f"swing-rod length, {SPEED_KMH:g} km/h, DB-high") for d in ("A", "B")],
        data=[ctx.rel(where / f"drive_h_{d}{suffix}") for where in (out, out / f"at_{CHECK_KMH:g}kmh")
              for d in ("A", "B") for suffix in (".csv", "_runs.csv", "_reduction.json")], verdicts=verdicts,
        notes=[f"Co-simulated ({_couplings(ctx)}), {SPEED_KMH:g} km/h, {stop:g} s per point on {track_note(ctx)}. "
               "max|H| is the larger of the two axles' in each run."])


def s4_cy(ctx: StageContext) -> StageOutput:
    """Co-simulated max |H|, frame and drive displacements against the lateral damper c_y."""
    out, stop = ctx.out, stop_s(ctx.quick)
    run_drive_study(DriveStudy("cy", out, ("A", "B"), speed_kmh=SPEED_KMH, stop=stop, track=study_track(ctx),
                               values=CY_QUICK if ctx.quick else None, scenarios=ctx.scenarios, fmu_dir=ctx.fmu_dir,
                               quiet=True, say=print))
    rows = {d: sorted(read_csv(out / f"drive_c_y_{d}.csv"), key=lambda r: r["value"]) for d in ("A", "B")}
    verdicts = []
    for d, (lo, hi), cid in (("A", (10e3, 20e3), "s4-cy.1"), ("B", (5e3, 10e3), "s4-cy.2")):
        b = argbest(rows[d], "H_max_kN")
        fr = argbest(rows[d], "frame_rel_track_mm")
        ok = lo <= b["value"] <= hi
        ends = (rows[d][0]["value"], b["value"], rows[d][-1]["value"])
        ops = operating_points(d, list(ends), SPEED_KMH, parameter="c_y")
        point = "; ".join(op.describe(f"c_y = {v / 1e3:g} kN s/m") for v, op in zip(ends, ops)) + \
            f"; only {SPEED_KMH:g} km/h run (robustness to the speed not checked)"
        verdicts.append(verdict(
            cid, "23, 26 (bogie)", f"drive {d} (locomotive {1 if d == 'A' else 2}): the track shift force and frame "
                                   f"displacement are lowest at c_y = {lo / 1e3:g}–{hi / 1e3:g} kN s/m",
            f"lowest max|H| {b['H_max_kN']:.1f} kN at c_y = {b['value'] / 1e3:g} kN s/m; lowest frame − track "
            f"{fr['frame_rel_track_mm']:.1f} mm at {fr['value'] / 1e3:g} kN s/m",
            f"c_y of the lowest max|H| in {lo / 1e3:g}–{hi / 1e3:g} kN s/m", ok,
            "In the paper's range." if ok else "Outside the paper's range (a bogie, not the locomotive).",
            {"best_c_y_H": b["value"], "best_c_y_frame": fr["value"],
             "H_by_c_y_kN": {r["value"]: r["H_max_kN"] for r in rows[d]},
             "speed_ratio_by_c_y": {v: op.ratio for v, op in zip(ends, ops)}}, point))
    mono = {}
    for d, rs in rows.items():
        rel = [r["drive_rel_mm"] for r in rs]
        mono[d] = all(finite(x) for x in rel) and all(y <= 1.02 * x for x, y in itertools.pairwise(rel))
    verdicts.append(verdict(
        "s4-cy.3", "23, 26 (bogie)", "a higher c_y reduces the drive's displacement relative to the frame",
        "; ".join(f"{d}: {rs[0]['drive_rel_mm']:.1f} → {rs[-1]['drive_rel_mm']:.1f} mm over c_y = "
                  f"{rs[0]['value'] / 1e3:g}–{rs[-1]['value'] / 1e3:g} kN s/m" for d, rs in rows.items()),
        "max |drive − frame| non-increasing in c_y (2 % tolerance), both drives", all(mono.values()),
        "The damper holds the drive to the frame." if all(mono.values()) else "Not monotonic for every drive.",
        {"monotonic": mono}))
    return StageOutput(
        figures=[Figure(ctx.rel(out / f"drive_c_y_{d}.png"), f"§4/Figs. 23, 26: drive {d} on the Table 1 bogie "
                        f"against c_y, {SPEED_KMH:g} km/h, DB-high") for d in ("A", "B")],
        data=[ctx.rel(out / f"drive_c_y_{d}.csv") for d in ("A", "B")], verdicts=verdicts,
        notes=[f"Co-simulated ({_couplings(ctx)}), {SPEED_KMH:g} km/h, {stop:g} s per point on {track_note(ctx)}; "
               "Table 2 h and k_c."])
