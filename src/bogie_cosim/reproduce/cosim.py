"""Co-simulated stages: the time-domain studies of §1.3 and §3 (``bogie_cosim.studies``) and the
locomotive studies of §5 (``loco-*`` commands).

The study functions write ``<name>_claims.json``; these stages read them back and add the
sentence that explains each verdict (computed from the claim's numbers, so it follows the
result instead of presuming it).
"""

from __future__ import annotations

import functools
import itertools
import json
import math
from collections.abc import Callable
from dataclasses import replace
from typing import Any

from bogie_core.linear import OperatingPoint, critical_speed, operating_point
from bogie_core.parameters import BogieParams

from ..studies import STUDIES, StudyOptions, conicity, critical, fy_sweep
from ..studies import loco as loco_study
from ..studies.common import NO_DRIVE, RIGID, Claim, flexible
from ..studies.loco import CY_VALUES, LOCO_H_VALUES
from ..studies.loco_contact import Contact
from ..studies.loco_critical import linear_operating_point, optimal_rods
from ..studies.loco_critical import loco_critical as loco_critical_study
from ..studies.track_seeds import TrackSpec
from .drive import CUT_TOL, hunting_context, study_track, track_note
from .stage import Figure, StageContext, StageOutput, argbest, coupling, finite, fmt, read_csv, verdict

CAPTIONS = {
    "fig6": "Fig. 6: max track shift force, frame displacement and yaw against f_y (ξ_y = 0.3), FRA5 track, "
            "200 km/h",
    "fig7": "Fig. 7: max track shift force against f_y for several ξ_y",
    "fig9": "Fig. 9: rear/front ratio of the max track shift force and phase of frame yaw against lateral",
    "fig13-15": "Figs. 13–15: max track shift force against speed for 2/2, 3/3 and 2/3 Hz drives, λ_e = 0.1, "
                "0.15, 0.25",
    "critical-speed": "Nonlinear critical speed (ramp-down and bisection) beside the linear one, ideal track",
}


def study(name: str, ctx: StageContext) -> StageOutput:
    """Run ``STUDIES[name]`` and turn its claims into verdicts."""
    STUDIES[name](StudyOptions(ctx.out, ctx.scenarios, ctx.fmu_dir, ctx.quick, progress=False))
    stem = name.replace("-", "_")
    claims = json.loads((ctx.out / f"{stem}_claims.json").read_text())
    why = EXPLAIN.get(name, {})
    point = OPERATING.get(name)
    verdicts = [verdict(f"{name}.{k}", c["figure"], c["paper"], c["ours"], c["criterion"], c["holds"],
                        why.get(k, _generic)(c, ctx), c["numbers"], point(c, ctx) if point else "")
                for k, c in enumerate(claims, start=1)]
    data = [ctx.rel(p) for p in sorted(ctx.out.glob(f"{stem}*.csv"))]
    return StageOutput(figures=[Figure(ctx.rel(ctx.out / f"{stem}.png"), CAPTIONS.get(name, name))], data=data,
                       verdicts=verdicts,
                       notes=[("Quick settings of the study (one track seed, shorter runs, coarser grid)"
                               if ctx.quick else "Full settings of the study") + "; see docs/track.md §8. Every run "
                              f"is a row of {ctx.name}/sweeps/<study>/results.csv (its system file and changes)."])


def _generic(c: dict[str, Any], ctx: StageContext) -> str:
    return {None: "Reported for reference.", True: "Meets the criterion.", False: "Misses the criterion."}[c["holds"]]


def _fig6_min(c: dict[str, Any], ctx: StageContext) -> str:
    n = c["numbers"]
    f, fh = n["f_y_at_min_Hz"], n["hunting_Hz"]
    below = n["H_min_kN"] < n["H_none_kN"]
    return (f"The lowest force is at f_y = {f:g} Hz = {f / fh:.2f} × the {fh:.2f} Hz hunting frequency"
            + (", below the bogie without drive." if below else ", not below the bogie without drive."))


def _fig6_frame(c: dict[str, Any], ctx: StageContext) -> str:
    n = c["numbers"]
    return (f"Lowest at f_y = {n['f_y_at_min_Hz']:g} Hz. The absolute displacement is dominated by the frame "
            "following the long track waves against the fixed car body, hence also the measure relative to the "
            "track (next row).")


def _fig6_rel(c: dict[str, Any], ctx: StageContext) -> str:
    return f"Relative to the track the frame moves least at f_y = {c['numbers']['f_y_at_min_Hz']:g} Hz."


def _fig6_cut(c: dict[str, Any], ctx: StageContext) -> str:
    r = c["numbers"]["reduction_percent"]
    return f"The best flexible drive is {r:.0f} % below the rigid connection." if r > 0 else \
        "No f_y beats the rigid connection."


def _fig7_at(c: dict[str, Any], ctx: StageContext) -> str:
    n = c["numbers"]
    h = {float(k): v for k, v in n["H_by_xi_kN"].items()}
    lo, hi, best = min(h), max(h), min(h, key=h.get)
    return (f"At f_y = {n['f_y_Hz']:g} Hz: {h[lo]:.1f} kN at ξ_y = {lo:g} against {h[hi]:.1f} kN at ξ_y = {hi:g}; "
            f"the lowest is at ξ_y = {best:g}" + (", the smallest damping." if best == lo else
                                                  ", so the order in ξ_y is not monotonic."))


def _fig7_tuned(c: dict[str, Any], ctx: StageContext) -> str:
    h = {float(k): v for k, v in c["numbers"]["H_min_by_xi_kN"].items()}
    best = min(h, key=h.get)
    return (f"Tuned per ξ_y the lowest force is at ξ_y = {best:g}; the smallest ξ_y ({min(h):g}) is "
            f"{100 * (h[min(h)] / h[best] - 1):.1f} % above it and the largest ({max(h):g}) "
            f"{100 * (h[max(h)] / h[best] - 1):.1f} %.")


def _fig9_rear(c: dict[str, Any], ctx: StageContext) -> str:
    s = c["numbers"]["share_rear_bigger"]
    return (f"The rear axle carries the larger force in {100 * s:.0f} % of the runs." if s > 0.5 else
            f"In our model the front axle carries the larger force in {100 * (1 - s):.0f} % of the runs.")


def _fig9_balance(c: dict[str, Any], ctx: StageContext) -> str:
    rho = c["numbers"]["spearman_fy_vs_imbalance"]
    return (f"The front/rear imbalance {'grows' if rho > 0 else 'does not grow'} with f_y (rank correlation "
            f"{rho:.2f}" + (": weak, the verdict rests on a noisy trend)." if abs(rho) < 0.5 else ")."))


def _fig9_phase(c: dict[str, Any], ctx: StageContext) -> str:
    rho = c["numbers"]["spearman_phase_vs_imbalance"]
    return (f"Rank correlation {rho:.2f}: the yaw–lateral phase "
            + ("orders the imbalance as the vector picture of Fig. 8 says." if rho > 0 else
               "does not order the imbalance."))


def _linear_kmh(cfg, lam: float) -> float | None:
    return critical_speed(cfg.model(BogieParams(lambda_e=lam)), 600 / 3.6).speed_kmh


def _fig13_speed(c: dict[str, Any], ctx: StageContext) -> str:
    per = c["numbers"]
    lo = sum(1 for v in per.values() if v["low_speed_2Hz_better"])
    hi = sum(1 for v in per.values() if v["high_speed_3Hz_better"])
    v22 = {lam: _linear_kmh(conicity.CONFIGS["2/2 Hz"], lam) for lam in conicity.CONICITIES}
    v33 = {lam: _linear_kmh(conicity.CONFIGS["3/3 Hz"], lam) for lam in conicity.CONICITIES}
    return (f"2/2 Hz is better at the lowest speed at {lo} of {len(per)} conicities, 3/3 Hz at the highest at "
            f"{hi} of {len(per)}. Linear critical speeds 3/3 Hz vs 2/2 Hz: " + ", ".join(
                f"λ_e {lam:g}: {fmt(v33[lam], 'km/h')} vs {fmt(v22[lam], 'km/h')}" for lam in conicity.CONICITIES)
            + ".")


def _fig13_wide(c: dict[str, Any], ctx: StageContext) -> str:
    below = c["numbers"]["speeds_below_no_drive"]
    worse = [(lam, n) for lam, counts in below.items() for n in ("2/2 Hz", "3/3 Hz")
             if counts["2/3 Hz"] < counts[n]]
    return ("At every conicity the mixed 2/3 Hz bogie is below no drive at as many speeds as either common tuning."
            if not worse else "The mixed bogie is below no drive at fewer speeds than " + ", ".join(
                f"{n} at λ_e {lam}" for lam, n in worse) + ".")


def _falls(seq: list[float]) -> bool:
    return all(x >= y for x, y in itertools.pairwise(seq)) and seq[0] > seq[-1]


def _fig13_conicity(c: dict[str, Any], ctx: StageContext) -> str:
    best = c["numbers"]["best_speed_kmh"]
    rising = [name for name, b in best.items() if not _falls(list(b.values()))]
    lams = "/".join(str(k) for k in next(iter(best.values())))
    return ((f"For every configuration the speed of the largest gain falls with λ_e ({lams})." if not rising else
             f"The speed of the largest gain does not fall steadily with λ_e ({lams}) for {', '.join(rising)}.")
            + " The speed grid is coarse, so one grid step decides.")


def _critical(c: dict[str, Any], ctx: StageContext) -> str:
    label = c["paper"].split(":")[0]
    cfg = critical.configs(ctx.quick).get(label)
    lin = _linear_kmh(cfg, 0.15) if cfg else None
    n = c["numbers"]
    b = n.get("bisection", {}).get("v_crit_kmh")
    r = n.get("ramp-down", {}).get("v_crit_kmh")
    parts = []
    if finite(b) and finite(lin):
        parts.append(f"bisection {100 * (b / lin - 1):+.1f} % from the linear critical speed")
    if finite(r) and finite(lin):
        parts.append(f"ramp-down {100 * (r / lin - 1):+.1f} % (the amplitude criterion lags the ramp)")
    text = "; ".join(parts) or "no estimate"
    return (text[0].upper() + text[1:] + ". With linear creep the flange is the only nonlinearity, so both "
            "methods should meet the linear critical speed.")


@functools.cache
def _op(cfg, lam: float, speed_kmh: float) -> OperatingPoint:
    return operating_point(cfg.model(BogieParams(lambda_e=lam)), speed_kmh / 3.6)


def _fy_operating(c: dict[str, Any], ctx: StageContext) -> str:
    """The f_y studies (200 km/h, λ_e 0.15): no drive, rigid and the claim's flexible drive against v_crit."""
    n = c["numbers"]
    f = n.get("f_y_at_min_Hz", n.get("f_y_Hz"))
    cfgs = [("no drive", NO_DRIVE), ("rigid", RIGID)] + ([(f"f_y = {f:g} Hz", flexible(f, 0.3))] if finite(f) else [])
    return "; ".join(_op(cfg, 0.15, fy_sweep.SPEED_KMH).describe(label) for label, cfg in cfgs) + \
        f"; only {fy_sweep.SPEED_KMH:g} km/h run (robustness to the speed not checked)"


def _conicity_operating(c: dict[str, Any], ctx: StageContext) -> str:
    """Figs. 13–15 sweep the speed: each configuration's linear critical speed per λ_e."""
    return "speed swept (the claim is about the speed); linear critical speeds " + "; ".join(
        f"λ_e {lam:g}: " + ", ".join(f"{name} {fmt(_op(cfg, lam, 200.0).critical_speed_kmh, 'km/h')}"
                                     for name, cfg in conicity.CONFIGS.items()) for lam in conicity.CONICITIES)


OPERATING: dict[str, Callable[[dict[str, Any], StageContext], str]] = {
    "fig6": _fy_operating, "fig7": _fy_operating, "fig9": _fy_operating, "fig13-15": _conicity_operating}


EXPLAIN: dict[str, dict[int, Callable[[dict[str, Any], StageContext], str]]] = {
    "fig6": {1: _fig6_min, 2: _fig6_frame, 3: _fig6_rel, 4: _fig6_cut},
    "fig7": {1: _fig7_at, 2: _fig7_tuned},
    "fig9": {1: _fig9_rear, 2: _fig9_balance, 3: _fig9_phase},
    "fig13-15": {1: _fig13_speed, 2: _fig13_wide, 3: _fig13_conicity},
    "critical-speed": {k: _critical for k in range(1, 9)},
}


# -- §5: the locomotives ------------------------------------------------------------------
LOCOS = {"locomotive1": ("A", 45.0), "locomotive2": ("B", 34.0)}
K_C = 0.34e6
NEAR_H = 0.05
#: The conicity model of the shipped locomotive scenarios.
CONICITY_CONTACT = Contact()

# The profile WheelRail costs several times the conicity one per step (pythonfmu kind, docs/contact.md §8), so the
# stages on the worn profile run fewer points: the h values below, one track seed, shorter runs.
#: Swing-rod lengths of the stages on the worn profile, m (loco-h and loco-critical).
WORN_H_VALUES = (0.0, 0.1, 0.2, 0.5)
#: Simulated time per run on the worn profile, s (loco-h; a loco-critical trial's two 2 s windows after 2 s).
WORN_STOP_S = 6.0
#: The bisection of loco-critical on the worn profile: lowest and highest speed, tolerance, km/h.
WORN_BRACKET = (150.0, 400.0, 10.0)
#: The conicity model's loco-critical: h values (quick, full) and bisection (lowest, highest, tolerance), km/h.
CRITICAL_H = ((0.0, 0.1, 0.3), (0.0, 0.05, 0.1, 0.2, 0.3, 0.5))
CRITICAL_BRACKET = (100.0, 400.0, 5.0)


def loco_stop(quick: bool, contact: Contact = CONICITY_CONTACT) -> float:
    """Simulated time per locomotive run, s (200 km/h)."""
    if contact.model != CONICITY_CONTACT.model:
        return WORN_STOP_S
    return 6.0 if quick else 10.0


def _loco_changes(ctx: StageContext, contact: Contact = CONICITY_CONTACT) -> dict[str, Any]:
    return {"simulation.stop": loco_stop(ctx.quick, contact), **contact.changes()}


def _loco_track(ctx: StageContext, contact: Contact) -> TrackSpec:
    """The stage's track: the studies' (:func:`~.drive.study_track`); one seed on a profile contact."""
    return study_track(ctx) if contact == CONICITY_CONTACT else TrackSpec(seeds=(1,))


def _loco_track_note(ctx: StageContext, contact: Contact) -> str:
    return track_note(ctx) if contact == CONICITY_CONTACT else track_note(replace(ctx, quick=True))


def loco_h(loco: str, ctx: StageContext, contact: Contact = CONICITY_CONTACT) -> StageOutput:
    """Figs. 21/22 (locomotive 1) or 24/25 (locomotive 2): max |H| and frame against h for k_c = 0 and 0.34,
    on ``contact`` (the scenario's conicity model, or a profile with the fewer points of the worn stages)."""
    out = ctx.out
    worn = contact != CONICITY_CONTACT
    hs = WORN_H_VALUES if worn else (0.0, 0.1, 0.2, 0.3, 0.5) if ctx.quick else LOCO_H_VALUES
    loco_study.loco_h(ctx.scenarios / f"{loco}.toml", out, hs, track=_loco_track(ctx, contact),
                      changes=_loco_changes(ctx, contact), fmu_dir=ctx.fmu_dir, progress=False)
    rows = read_csv(out / "loco_h.csv")
    runs = [r for r in read_csv(out / "loco_h_runs.csv") if r["status"] == "ok"]
    cuts = json.loads((out / "reduction.json").read_text())["reductions"]
    reds = {r["k_c"]: r for r in cuts if r["metric"] == "max_H_kN"}  # the claim's force: max |H|
    drive, paper = LOCOS[loco]
    number = loco[-1]
    verdicts = []
    red = reds.get(K_C)
    cut = red["reduction_percent"] if red else math.nan
    path = ctx.scenarios / f"{loco}.toml"
    h_best = red["best_h"] if red else 0.1
    ops = [linear_operating_point(path, {"parameters.h": h, "parameters.k_c": K_C}, 200.0, contact.changes(),
                                  fmu_dir=ctx.fmu_dir) for h in (0.0, h_best)]
    label = contact.label()
    v0, vb = (op.critical_speed_kmh for op in ops)
    verdicts.append(verdict(
        f"{ctx.name}.1", "§5", f"locomotive {number} (drive {drive}): the flexible suspension cuts the track shift "
                               f"force by {paper:g} % against the non-elastic connection",
        "max |H|, " + "; ".join(f"k_c {kc / 1e6:g} kN/mm: {r['reduction_percent']:.0f} % ({r['h0_value']:.1f} → "
                                f"{r['best_value']:.1f} kN at h = {r['best_h']:g} m)" for kc, r in reds.items()),
        f"cut with the Table 2 k_c within ±{CUT_TOL:g} points of {paper:g} %",
        finite(cut) and abs(cut - paper) <= CUT_TOL,
        f"Linear critical speed {_vcrit(ops[0])} at h = 0 and {_vcrit(ops[1])} at the best h (Table 2 k_c): "
        + hunting_context(v0, vb, 200.0) + " Our locomotive is rebuilt from the paper's partial data "
        "(docs/locomotive.md).",
        {"reductions": cuts, "critical_speed_h0_kmh": v0, "critical_speed_best_kmh": vb,
         "speed_ratio_h0": ops[0].ratio, "speed_ratio_best": ops[1].ratio,
         "damping_ratio_h0": ops[0].damping_ratio, "damping_ratio_best": ops[1].damping_ratio},
        f"{ops[0].describe('h = 0')}; {ops[1].describe(f'h = {h_best:g} m')}; not checked at another speed",
        label))

    def curve(kc):
        return sorted((r for r in rows if r["k_c"] == kc and r["h"] > 0), key=lambda r: r["h"])

    best = {kc: argbest(curve(kc), "max_H_kN") for kc in (0.0, K_C)}
    if number == "1":
        ok = all(b and abs(b["h"] - 0.1) <= NEAR_H for b in best.values())
        claim, crit = "the track shift force is lowest at h = 0.1 m (k_c = 0 and 0.34)", \
            f"h of the lowest max|H| within {NEAR_H:g} m of 0.1 m, both k_c"
    else:
        c = curve(K_C)
        at = next((r["max_H_kN"] for r in c if r["h"] == 0.1), math.nan)
        ok = bool(best[0.0]) and abs(best[0.0]["h"] - 0.1) <= NEAR_H and c[-1]["max_H_kN"] <= 0.95 * at
        claim, crit = ("the track shift force is lowest at h = 0.1 m with k_c = 0; with k_c = 0.34 longer rods are "
                       "better"), (f"k_c = 0: lowest within {NEAR_H:g} m of 0.1 m; k_c = 0.34: max|H| at the "
                                   "longest rod ≤ 0.95 × at 0.1 m")
    verdicts.append(verdict(
        f"{ctx.name}.2", "§5", f"locomotive {number}: {claim}",
        "; ".join(f"k_c {kc / 1e6:g}: lowest {b['max_H_kN']:.1f} kN at h = {b['h']:g} m" for kc, b in best.items()
                  if b), crit, ok, "As the paper says." if ok else "The optimum lies elsewhere.",
        {str(kc): b for kc, b in best.items()}, contact=label))
    if number == "1":
        pairs = [(r["bogie1_rear_H_kN"] > r["bogie1_front_H_kN"]) for r in runs] + \
                [(r["bogie2_rear_H_kN"] > r["bogie2_front_H_kN"]) for r in runs]
        share = sum(pairs) / max(1, len(pairs))
        verdicts.append(verdict(
            f"{ctx.name}.3", "21, 22", "locomotive 1: the rear wheelset's track shift force is greater than the front "
                                       "one's in a bogie", f"rear > front in {100 * share:.0f} % of bogie-runs",
            "rear > front in more than half of the bogie-runs", share > 0.5,
            "As the paper says." if share > 0.5 else "In our locomotive the leading axle of each bogie carries "
                                                     "the larger force more often.", {"share_rear_bigger": share},
            contact=label))
    return StageOutput(
        figures=[Figure(ctx.rel(out / "loco_h.png"), f"Figs. {'21, 22' if number == '1' else '24, 25'}: "
                        f"locomotive {number} against the swing-rod length, k_c = 0 and 0.34 kN/mm, {label}")],
        data=[ctx.rel(out / "loco_h.csv"), ctx.rel(out / "loco_h_runs.csv"), ctx.rel(out / "reduction.json")],
        verdicts=verdicts, notes=[f"15 FMU instances, {coupling(path, ctx.fmu_dir)}, 200 km/h, "
                                  f"{loco_stop(ctx.quick, contact):g} s per run on {_loco_track_note(ctx, contact)}; "
                                  f"contact model {label}; assumptions in docs/locomotive.md."]
        + ([_worn_note("h = " + ", ".join(f"{h:g}" for h in hs) + " m")] if worn else []))


def _vcrit(op: OperatingPoint) -> str:
    """The linear critical speed of ``op``, or "none up to V km/h"."""
    v = op.critical_speed_kmh
    return fmt(v, "km/h") if finite(v) else f"none up to {op.v_max_kmh:g} km/h"


def _worn_note(grid: str) -> str:
    return (f"On the worn profile (docs/contact.md §1.2, the JM3 stand-in) fewer points than on the conicity model: "
            f"{grid}, since the profile WheelRail unit costs several times the conicity one per step "
            "(docs/locomotive.md, \"The locomotives on the worn profile\").")


def loco_cy(ctx: StageContext) -> StageOutput:
    """Figs. 23/26: both locomotives against the lateral damper c_y."""
    cys = (0.0, 5e3, 10e3, 20e3, 40e3, 80e3) if ctx.quick else CY_VALUES
    verdicts, figures, data = [], [], []
    for k, (loco, band) in enumerate((("locomotive1", (10e3, 20e3)), ("locomotive2", (5e3, 10e3))), start=1):
        out = ctx.out / loco
        loco_study.loco_cy(ctx.scenarios / f"{loco}.toml", out, cys, track=study_track(ctx),
                             changes=_loco_changes(ctx), fmu_dir=ctx.fmu_dir, progress=False)
        rows = sorted(read_csv(out / "loco_cy.csv"), key=lambda r: r["c_y"])
        b = argbest(rows, "max_H_kN")
        f = argbest(rows, "max_frame_y_rel_mm")
        ok = band[0] <= b["c_y"] <= band[1]
        ends = (rows[0]["c_y"], b["c_y"], rows[-1]["c_y"])
        point = "; ".join(linear_operating_point(ctx.scenarios / f"{loco}.toml", {"parameters.c_y": cy}, 200.0,
                                                 fmu_dir=ctx.fmu_dir).describe(f"c_y = {cy / 1e3:g} kN s/m")
                          for cy in ends) + "; only 200 km/h run (robustness to the speed not checked)"
        verdicts.append(verdict(
            f"loco-cy.{k}", "23" if k == 1 else "26", f"locomotive {k}: track shift force and frame displacement are "
                                                      f"lowest at c_y = {band[0] / 1e3:g}–{band[1] / 1e3:g} kN s/m",
            f"lowest max|H| {b['max_H_kN']:.1f} kN at {b['c_y'] / 1e3:g} kN s/m; lowest frame − track "
            f"{f['max_frame_y_rel_mm']:.1f} mm at {f['c_y'] / 1e3:g} kN s/m",
            f"c_y of the lowest max|H| in {band[0] / 1e3:g}–{band[1] / 1e3:g} kN s/m", ok,
            "In the paper's range." if ok else "Outside the paper's range.",
            {"H_by_c_y_kN": {r["c_y"]: r["max_H_kN"] for r in rows}}, point))
        rel = [r["max_drive_rel_mm"] for r in rows]
        mono = all(y <= 1.02 * x for x, y in itertools.pairwise(rel))
        verdicts.append(verdict(
            f"loco-cy.{k + 2}", "23" if k == 1 else "26", f"locomotive {k}: a higher c_y reduces the drive's "
                                                          "displacement relative to the frame",
            f"{rel[0]:.1f} → {rel[-1]:.1f} mm over c_y = {rows[0]['c_y'] / 1e3:g}–{rows[-1]['c_y'] / 1e3:g} kN s/m",
            "non-increasing in c_y (2 % tolerance)", mono, "The damper holds the drive to the frame." if mono else
            "Not monotonic.", {"drive_rel_mm": rel}))
        figures.append(Figure(ctx.rel(out / "loco_cy.png"), f"Fig. {23 if k == 1 else 26}: locomotive {k} against "
                                                               "the drive's lateral damper c_y"))
        data.append(ctx.rel(out / "loco_cy.csv"))
    return StageOutput(figures=figures, data=data, verdicts=verdicts,
                       notes=[f"200 km/h, {loco_stop(ctx.quick):g} s per run on {track_note(ctx)}, "
                              "h = 0.47 / 0.485 m and k_c as Table 2."])


def loco_critical(ctx: StageContext, contact: Contact = CONICITY_CONTACT) -> StageOutput:
    """Fig. 27: nonlinear critical speed against h for both locomotives (bisection, ideal track) on ``contact``.

    The paper's claim is judged on the worn profile; the conicity model's row is reported for comparison."""
    worn = contact != CONICITY_CONTACT
    hs = WORN_H_VALUES if worn else CRITICAL_H[0 if ctx.quick else 1]
    lo, hi, tol = WORN_BRACKET if worn else CRITICAL_BRACKET
    rows, figures, data = {}, [], []
    label = contact.label()
    for loco in LOCOS:
        out = ctx.out / loco
        loco_critical_study(ctx.scenarios / f"{loco}.toml", out, hs, lo, hi, tol,
                            stop=WORN_STOP_S if worn else None, changes=contact.changes(), fmu_dir=ctx.fmu_dir)
        rows[loco] = read_csv(out / "loco_critical.csv")
        figures.append(Figure(ctx.rel(out / "loco_critical.png"), f"Fig. 27: {loco}, critical speed against h, "
                                                                   f"{label}"))
        data.append(ctx.rel(out / "loco_critical.csv"))
    claim = fig27_claim(f"{ctx.name}.1", rows, hi, tol, label, judged=worn)
    note = (f"Bisection on constant-speed runs after a 5 mm disturbance, ideal track, {lo:g}–{hi:g} km/h to "
            f"{tol:g} km/h (docs/locomotive.md); contact model {label}; h = " + ", ".join(f"{h:g}" for h in hs) + " m.")
    return StageOutput(figures=figures, data=data, verdicts=[claim],
                       notes=[note] + ([_worn_note(f"{WORN_STOP_S:g} s trials, {tol:g} km/h")] if worn else []))


def fig27_claim(id: str, rows: dict[str, list[dict[str, Any]]], hi_kmh: float, tol_kmh: float, contact: str,
                judged: bool) -> Claim:
    """Fig. 27's claim (the locomotives' optimal rod lengths differ) from each locomotive's loco_critical rows:
    the h values of the highest *nonlinear* critical speed (:func:`~bogie_cosim.studies.loco_critical.optimal_rods`,
    ties within ``tol_kmh``) must not overlap. ``judged``: the verdict; else reported for comparison."""
    optima = {loco: optimal_rods(r, hi_kmh, tol_kmh) for loco, r in rows.items()}
    sets = [set(hs) for hs, _ in optima.values()]
    ok = all(sets) and not set.intersection(*sets)
    lin = {loco: {r["h"]: r["linear_critical_speed_kmh"] for r in r_} for loco, r_ in rows.items()}

    def ours(loco: str) -> str:
        hs, v = optima[loco]
        if not hs:
            return f"{loco}: no nonlinear critical speed in the search"
        at = f"≥ {v:g} km/h (stable up to the search's top)" if v >= hi_kmh else fmt(v, "km/h")
        return (f"{loco}: highest {at} at h = {', '.join(f'{h:g}' for h in hs)} m (linear "
                + ", ".join(fmt(lin[loco][h], "km/h") if finite(lin[loco][h]) else "stable" for h in hs) + ")")

    why = ("The two drive layouts favour different rods." if ok else
           "The optima overlap (or one is missing) within the bisection's resolution.")
    unresolved = [loco for loco, (hs, v) in optima.items() if len(hs) > 1 and v is not None and v >= hi_kmh]
    if unresolved:
        why += (f" {' and '.join(unresolved)} is still stable at {hi_kmh:g} km/h at several h, so its optimum is not "
                "resolved within the search.")
    if not judged:
        why = ("Reported for comparison: the claim is judged on the worn profile (loco-critical-worn). "
               "With the same criterion: " + why[0].lower() + why[1:])
    return verdict(id, "27", "the optimal swing-rod lengths of locomotives 1 and 2 are different",
                   "; ".join(ours(loco) for loco in rows),
                   f"the h values of the highest nonlinear critical speed (ties within {tol_kmh:g} km/h) do not "
                   "overlap",
                   ok if judged else None, why,
                   {loco: {"optimal_h": hs, "nonlinear_critical_speed_kmh": v, "rows": rows[loco]}
                    for loco, (hs, v) in optima.items()}, contact=contact)
