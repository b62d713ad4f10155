"""Stages on the linear model (eigenvalues, no co-simulation): Figs. 2–5 and 12 of the paper.

Every number comes from the existing commands (``stability``, ``fy-sweep``, ``rootlocus``,
``hunting-frequency``) or their library functions; these stages only read the files
back, draw the figures the commands do not draw and test the paper's statements of
§1.2 and §3 against the numbers.
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np

from bogie_core.bogie import CONFIGURATIONS
from bogie_core.parameters import BogieParams, ModalDrive

from ..analysis.linear import (
    ROOTLOCUS_VMAX_KMH,
    ROOTLOCUS_VMIN_KMH,
    STABILITY_VMAX_KMH,
    configuration_models,
    stability_record,
)
from ..analysis.linear_figures import write_fy_sweep, write_hunting_frequency
from ..analysis.root_locus import write_root_locus
from ..output.figures import label_axes, plot_setup
from ..output.files import savefig
from ..studies.common import Claim, write_csv
from .stage import Figure, StageContext, StageOutput, argbest, finite, fmt, read_csv, verdict

XIS = {True: (0.1, 0.3, 1.0), False: (0.1, 0.2, 0.3, 0.6, 1.0)}
#: tolerance of "f_y close to the hunting frequency", Hz (as in the time-domain studies)
NEAR_HZ = 0.5


def fy_grid(quick: bool) -> list[float] | None:
    """f_y of the Fig. 2 sweep, Hz (None: the fy-sweep command's default, 0.25 Hz steps below 5 Hz)."""
    if quick:
        return None
    return [float(f) for f in np.round(np.concatenate([np.arange(0.5, 5.0, 0.1), np.arange(5.0, 15.01, 0.5)]), 3)]


def _inf(v: float | None) -> float:
    return math.inf if v is None else v


def _speed(v: float | None, v_max: float) -> str:
    return f"stable to {v_max:.0f} km/h" if v is None else f"{v:.0f} km/h"


# -- Figs. 2 and 4 ------------------------------------------------------------------------
def fig2(ctx: StageContext) -> StageOutput:
    """The six configurations of §1.2 and the critical speed against f_y, with Fig. 4 from the eigenvectors."""
    out = ctx.out
    v_max = STABILITY_VMAX_KMH
    conf: dict[int, dict[str, Any]] = {}
    for case, label, model in configuration_models(BogieParams(), ModalDrive(), ModalDrive()):
        rec = stability_record(case, label, model, v_max / 3.6)
        n = int(label.split(":")[0])
        drive = CONFIGURATIONS[n].front
        conf[n] = {"configuration": n, "label": label, "case": case, "f_y_hz": drive.f_y if drive else None,
                   **{k: rec[k] for k in ("critical_speed_kmh", "hunting_frequency_hz", "unstable_mode",
                                          "dominant_body")}}
    write_csv(out / "fig2_configurations.csv", list(conf.values()))
    _plot_configurations(conf, v_max, out / "fig2_configurations.png")
    xis = XIS[ctx.quick]
    grid = fy_grid(ctx.quick)
    write_fy_sweep(BogieParams(), out, xis, grid)
    rows = read_csv(out / "fy_sweep.csv")
    by_xi = {xi: sorted((r for r in rows if r["xi_y"] == xi), key=lambda r: r["f_y_hz"]) for xi in xis}
    _plot_fig4(by_xi, out / "fig4_drive_displacement.png")
    output = StageOutput(
        figures=[Figure(ctx.rel(out / "fig2_configurations.png"),
                        "Fig. 2 (left part): linear critical speed of the six configurations of §1.2"),
                 Figure(ctx.rel(out / "fy_sweep.png"),
                        "Fig. 2: linear critical speed against f_y for several ξ_y (flexible drives, both axles)"),
                 Figure(ctx.rel(out / "fig4_drive_displacement.png"),
                        "Fig. 4: the front drive's lateral amplitude (left) and drive − frame (right) in the mode "
                        "that goes unstable, at the critical speed, per unit front-wheelset amplitude; dotted: f_y of "
                        "the highest critical speed")],
        data=[ctx.rel(out / "fig2_configurations.csv"), ctx.rel(out / "fy_sweep.csv")],
        notes=[f"Linear critical speed: eigenvalues of docs/model.md §7, search up to {v_max:g} km/h (configurations) "
               "and 720 km/h (f_y sweep); ξ_y = " + ", ".join(f"{x:g}" for x in xis) + "; f_y grid "
               + ("0.5–5 Hz in 0.25 Hz steps, 5–15 Hz in 1 Hz steps" if grid is None else
                  "0.5–5 Hz in 0.1 Hz steps, 5–15 Hz in 0.5 Hz steps") + ".",
               "Fig. 4 normalises the mode shape by the front wheelset's lateral amplitude (the wheelset is the "
               "absorber's excitation in §2)."])
    output.verdicts = [*_fig2_verdicts(conf, by_xi, v_max), _fig4_verdict(by_xi)]
    return output


def _plot_configurations(conf: dict[int, dict[str, Any]], v_max: float, path) -> None:
    plt = plot_setup()
    fig, ax = plt.subplots(figsize=(8, 3.6))
    labels = [c["label"] for c in conf.values()]
    speeds = [_inf(c["critical_speed_kmh"]) for c in conf.values()]
    bars = ax.barh(labels, [min(v, v_max) for v in speeds], color=["tab:gray" if math.isinf(v) else "tab:blue"
                                                                    for v in speeds])
    for bar, c in zip(bars, conf.values()):
        text = _speed(c["critical_speed_kmh"], v_max)
        if c["unstable_mode"]:
            text += f", {c['hunting_frequency_hz']:.2f} Hz, {c['unstable_mode']}"
        ax.text(bar.get_width() * 0.02, bar.get_y() + bar.get_height() / 2, text, va="center", color="w", fontsize=8)
    ax.invert_yaxis()
    ax.set_xlabel("linear critical speed, km/h")
    ax.set_title("Fig. 2: the six configurations of §1.2 (λ_e = 0.15)")
    ax.grid(alpha=0.3, axis="x")
    savefig(fig, path)


def _plot_fig4(by_xi: dict[float, list[dict[str, Any]]], path) -> None:
    plt = plot_setup()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for (xi, rs), color in zip(by_xi.items(), plt.rcParams["axes.prop_cycle"].by_key()["color"]):
        f = [r["f_y_hz"] for r in rs]
        for ax, key in zip(axes, ("drive_lateral_ratio", "drive_frame_relative_ratio")):
            ax.plot(f, [r[key] if finite(r[key]) else np.nan for r in rs], "o-", ms=3, color=color,
                    label=f"ξ_y = {xi:g}")
        best = argbest(rs, "critical_speed_kmh", largest=True)
        if best:
            for ax in axes:
                ax.axvline(best["f_y_hz"], color=color, ls=":", lw=1)
    for ax, ylabel in zip(axes, ("|y_drive / y_wheelset|", "|y_drive − y_frame| / |y_wheelset|")):
        ax.set_xscale("log")
        label_axes(ax, "drive suspension frequency f_y, Hz", ylabel)
    fig.suptitle("Fig. 4: drive displacement in the unstable mode at the linear critical speed")
    savefig(fig, path)


def _fig2_verdicts(conf: dict[int, dict[str, Any]], by_xi: dict[float, list[dict[str, Any]]],
                   v_max: float) -> list[Claim]:
    v = {n: c["critical_speed_kmh"] for n, c in conf.items()}
    listing = "; ".join(f"{n}: {_speed(v[n], v_max)}" for n in conf)
    out = []
    # 1. the rigid drive is the worst
    lower = [n for n in conf if n != 2 and _inf(v[n]) < _inf(v[2])]
    out.append(verdict(
        "fig2.1", "2", "the bogie is least stable with the drive fixed non-flexibly to the frame (configuration 2)",
        listing, "v_crit(2) below every other configuration", not lower,
        "The lumped drives add mass and yaw inertia to the frame and lower its critical speed below every other "
        "configuration." if not lower else
        f"Configuration(s) {', '.join(map(str, lower))} lose stability below the rigid drive "
        f"({_speed(v[2], v_max)}): " + "; ".join(
            f"{n} at {_speed(v[n], v_max)}" + (f" with f_y = {conf[n]['f_y_hz']:g} Hz above the "
                                               f"{conf[n]['hunting_frequency_hz']:.2f} Hz of its unstable mode"
                                               if conf[n]["f_y_hz"] else "") for n in lower) + ".",
        {"critical_speed_kmh": {str(n): v[n] for n in conf}}))
    # 2. the single wheelset is the most stable
    higher = [n for n in conf if n != 3 and _inf(v[n]) >= _inf(v[3])]
    out.append(verdict(
        "fig2.2", "2", "the single wheelset with elastic positioning (no frame in the hunting) has the highest "
                       "critical speed", f"single wheelset: {_speed(v[3], v_max)}; highest other: "
                                         f"{_speed(max((v[n] for n in conf if n != 3), key=_inf), v_max)}",
        "v_crit(3) above every other configuration", not higher,
        "Without the frame's mass in the motion the wheelset on its primary suspension is "
        + (f"stable up to the search limit of {v_max:.0f} km/h." if v[3] is None else
           f"stable up to {v[3]:.0f} km/h.") if not higher else
        f"Configuration(s) {', '.join(map(str, higher))} reach(es) the single wheelset's critical speed.",
        {"single_kmh": v[3]}))
    # 3. f_y near the hunting frequency is much better than no drive
    f_h = conf[1]["hunting_frequency_hz"]
    peaks = {xi: argbest(rs, "critical_speed_kmh", largest=True) for xi, rs in by_xi.items()}
    best_xi = max(peaks, key=lambda xi: peaks[xi]["critical_speed_kmh"])
    best = peaks[best_xi]
    gain = best["critical_speed_kmh"] / v[1] - 1
    near = abs(best["f_y_hz"] - f_h) <= NEAR_HZ
    spread = [p["critical_speed_kmh"] for p in peaks.values()]
    out.append(verdict(
        "fig2.3", "2", "with f_y close to the hunting frequency the flexible bogie is significantly more stable "
                       "than the bogie without drive, and its critical speed depends on ξ_y",
        f"highest {best['critical_speed_kmh']:.0f} km/h at f_y = {best['f_y_hz']:g} Hz, ξ_y = {best_xi:g} "
        f"({100 * gain:+.0f} % against no drive, {v[1]:.0f} km/h); per ξ_y: "
        + ", ".join(f"ξ {xi:g}: {p['critical_speed_kmh']:.0f} km/h at {p['f_y_hz']:g} Hz" for xi, p in peaks.items())
        + f"; hunting frequency of the no-drive bogie at its critical speed {f_h:.2f} Hz",
        f"highest critical speed ≥ 1.1 × no drive and its f_y within {NEAR_HZ:g} Hz of the hunting frequency",
        gain >= 0.1 and near,
        _fig2_3_why(gain, best["f_y_hz"], f_h, spread),
        {"hunting_hz": f_h, "peak_by_xi": {xi: {"f_y_hz": p["f_y_hz"], "critical_speed_kmh": p["critical_speed_kmh"]}
                                           for xi, p in peaks.items()}, "gain": gain}))
    # 4. f_y -> 0 is the bogie without drive, f_y -> inf the rigid drive
    ends = {xi: (rs[0], rs[-1]) for xi, rs in by_xi.items()}
    dev = {xi: (_inf(lo["critical_speed_kmh"]) / v[1] - 1, _inf(hi["critical_speed_kmh"]) / v[2] - 1)
           for xi, (lo, hi) in ends.items()}
    ok = all(abs(a) <= 0.05 and abs(b) <= 0.05 for a, b in dev.values())
    lo_f, hi_f = next(iter(ends.values()))[0]["f_y_hz"], next(iter(ends.values()))[1]["f_y_hz"]
    out.append(verdict(
        "fig2.4", "2", "f_y → 0 is equivalent to the bogie without drive, a large f_y to the drive fixed to the frame",
        f"at f_y = {lo_f:g} Hz: " + ", ".join(f"ξ {xi:g} {100 * a:+.1f} %" for xi, (a, _) in dev.items())
        + f" against no drive; at f_y = {hi_f:g} Hz: " + ", ".join(f"ξ {xi:g} {100 * b:+.1f} %" for xi, (_, b)
                                                                  in dev.items()) + " against rigid",
        "within 5 % at both ends of the f_y grid, for every ξ_y", ok,
        "At the ends of the grid the flexible bogie's critical speed meets the two limits." if ok else
        "At least one end of the grid has not reached its limit within 5 % (the limits are approached slowly, "
        "or the grid ends too early).", {"relative_deviation": {xi: list(d) for xi, d in dev.items()}}))
    # 5. the first unstable mode: bogie hunting, except configuration 5 (frame lateral)
    labels = {n: conf[n]["unstable_mode"] for n in conf}
    others_hunt = all(labels[n] == "bogie hunting" for n in (1, 2, 4, 6))
    five_frame = bool(labels[5]) and labels[5].startswith("frame")
    non_hunting = [(xi, r["f_y_hz"], r["unstable_mode"]) for xi, rs in by_xi.items() for r in rs
                   if r["unstable_mode"] and not str(r["unstable_mode"]).endswith("hunting")]
    out.append(verdict(
        "fig2.5", "2, 3, 5", "the first unstable mode is bogie hunting for every configuration except 5 "
                            "(f_y = 3 Hz, ξ_y = 0.3), which loses stability in the frame's lateral mode",
        "; ".join(f"{n}: {labels[n] or 'stable'}" for n in conf),
        "configurations 1, 2, 4, 6 'bogie hunting' and 5 a frame mode", others_hunt and five_frame,
        ("As the paper says." if others_hunt and five_frame else
         ("Configuration 5 also goes unstable in " + str(labels[5]) + f" ({conf[5]['hunting_frequency_hz']:.2f} Hz)."
          if not five_frame else "Not every other configuration hunts first.")
         + (" In the f_y sweep a non-hunting mode goes unstable first only at "
            + ", ".join(f"ξ_y {xi:g}, f_y {f:g} Hz ({m})" for xi, f, m in non_hunting[:4])
            + (" …" if len(non_hunting) > 4 else "") + "." if non_hunting else
            " No point of the f_y sweep loses stability in a non-hunting mode.")),
        {"unstable_mode": {str(n): labels[n] for n in conf},
         "non_hunting_in_sweep": [{"xi_y": xi, "f_y_hz": f, "mode": m} for xi, f, m in non_hunting]}))
    return out


def _fig2_3_why(gain: float, f_peak: float, f_h: float, spread: list[float]) -> str:
    reasons = []
    if gain < 0.1:
        reasons.append(f"the best flexible bogie gains only {100 * gain:.0f} % over no drive")
    if abs(f_peak - f_h) > NEAR_HZ:
        reasons.append(f"the peak lies {abs(f_peak - f_h):.2f} Hz from the hunting frequency")
    if reasons:
        return "Not as the paper says: " + " and ".join(reasons) + "."
    return (f"The peak lies at f_y = {f_peak / f_h:.2f} × the hunting frequency and its height ranges "
            f"{min(spread):.0f}–{max(spread):.0f} km/h over ξ_y, as the absorber picture of §2 has it.")


def _fig4_verdict(by_xi: dict[float, list[dict[str, Any]]]) -> Claim:
    tol = 0.25
    per = {}
    for xi, rs in by_xi.items():
        peak = argbest(rs, "critical_speed_kmh", largest=True)
        low = argbest(rs, "drive_lateral_ratio")
        high = argbest(rs, "drive_lateral_ratio", largest=True)
        rel_low = argbest(rs, "drive_frame_relative_ratio")
        per[xi] = {"peak_f_y_hz": peak["f_y_hz"], "drive_at_peak": peak["drive_lateral_ratio"],
                   "drive_min_f_y_hz": low["f_y_hz"], "drive_min": low["drive_lateral_ratio"],
                   "drive_max_f_y_hz": high["f_y_hz"], "relative_min_f_y_hz": rel_low["f_y_hz"]}
    holds = all(abs(p["peak_f_y_hz"] - p["drive_min_f_y_hz"]) <= tol for p in per.values())
    return verdict(
        "fig4.1", "4", "the drive's lateral displacement is lowest where the critical speed is highest (not the "
                       "drive–frame relative displacement)",
        "; ".join(f"ξ {xi:g}: peak at {p['peak_f_y_hz']:g} Hz with |y_d/y_w| = {p['drive_at_peak']:.2f}, lowest "
                  f"{p['drive_min']:.2f} at {p['drive_min_f_y_hz']:g} Hz" for xi, p in per.items()),
        f"for every ξ_y the f_y of the lowest |y_drive/y_wheelset| within {tol:g} Hz of the f_y of the highest "
        "critical speed (mode shape at the critical speed)", holds,
        "As the paper says." if holds else
        "The drive's amplitude is lowest at the smallest f_y (" + ", ".join(
            f"{p['drive_min_f_y_hz']:g}" for p in per.values()) + " Hz: a soft drive stays behind) and largest at "
        + ", ".join(f"{p['drive_max_f_y_hz']:g}" for p in per.values())
        + " Hz, near the critical-speed peak: the drive moves most where it is tuned, as an absorber's mass does.",
        {"by_xi": per, "tolerance_hz": tol})


# -- Figs. 3 and 5 ------------------------------------------------------------------------
def fig3_5(ctx: StageContext) -> StageOutput:
    """Root loci of the six configurations; the frequency bands of §1.2."""
    from bogie_core.linear import critical_speed

    out = ctx.out
    vmin_kmh, vmax_kmh = ROOTLOCUS_VMIN_KMH, ROOTLOCUS_VMAX_KMH
    models = configuration_models(BogieParams(), ModalDrive(), ModalDrive())
    write_root_locus(models, out, vmin_kmh, vmax_kmh)
    rows = read_csv(out / "rootlocus.csv")
    vcrit = {}
    for _, label, model in models:
        cs = critical_speed(model, vmax_kmh / 3.6, v_min=vmin_kmh / 3.6)
        vcrit[label] = cs.speed_kmh
    framed = [label for label in vcrit if not label.startswith("3:")]
    hunting, frame = [], []
    for label in framed:
        top = vcrit[label] or vmax_kmh
        branch: dict[float, tuple[float, float]] = {}  # speed -> (real part, frequency) of the hunting branch
        for r in rows:
            if r["configuration"] != label or r["imag_rad_per_s"] <= 0:
                continue
            v = r["speed_kmh"]
            if (str(r["mode"]).endswith("hunting") and 100.0 <= v <= top
                    and (v not in branch or r["real_1_per_s"] > branch[v][0])):
                branch[v] = (r["real_1_per_s"], r["frequency_hz"])
            if r["mode"] == "frame lateral":
                frame.append(r["frequency_hz"])
        hunting += [f for _, f in branch.values()]
    h_lo, h_hi, f_lo, f_hi = min(hunting), max(hunting), min(frame), max(frame)
    holds = h_lo >= 1.0 and h_hi <= 4.0 and f_lo >= 5.0 and f_hi <= 10.0
    claim = verdict(
        "fig3-5.1", "3, 5", "in the bogie models the lower frequencies are the hunting (1–4 Hz), the higher the "
                            "frame's lateral vibration (5–10 Hz)",
        f"hunting branch {h_lo:.2f}–{h_hi:.2f} Hz (100 km/h to each critical speed), frame lateral "
        f"{f_lo:.2f}–{f_hi:.2f} Hz ({vmin_kmh:g}–{vmax_kmh:g} km/h), configurations 1, 2, 4–6",
        "hunting branch within 1–4 Hz and frame-lateral modes within 5–10 Hz", holds,
        "Both bands hold on the root loci." if holds else
        "At least one band is left: the hunting frequency grows with speed (Fig. 12) and the frame's lateral mode "
        "moves with the drive's stiffness.",
        {"hunting_hz": [h_lo, h_hi], "frame_lateral_hz": [f_lo, f_hi], "critical_speed_kmh": vcrit})
    return StageOutput(
        figures=[Figure(ctx.rel(out / "rootlocus.png"), "Figs. 3 and 5: root loci of the six configurations, "
                                                          f"{vmin_kmh:g}–{vmax_kmh:g} km/h")],
        data=[ctx.rel(out / "rootlocus.csv")], verdicts=[claim],
        notes=["The hunting branch is, at each speed, the hunting-labelled eigenvalue with the largest real part "
               "(mode labels of docs/model.md §7)."])


# -- Fig. 12 ------------------------------------------------------------------------------
def fig12(ctx: StageContext) -> StageOutput:
    """The hunting frequency against speed and conicity."""
    out = ctx.out
    write_hunting_frequency(BogieParams(), out)
    rows = read_csv(out / "hunting_frequency.csv")
    lams = sorted({r["lambda_e"] for r in rows})
    speeds = sorted({r["speed_kmh"] for r in rows})
    f = {(r["lambda_e"], r["speed_kmh"]): r["hunting_hz"] for r in rows}
    up_speed = all(f[(lam, a)] < f[(lam, b)] for lam in lams for a, b in itertools.pairwise(speeds))
    up_lam = all(f[(a, v)] < f[(b, v)] for v in speeds for a, b in itertools.pairwise(lams))
    f200 = f.get((0.15, 200.0))
    verdicts = [
        verdict("fig12.1", "12", "the hunting frequency rises with the running speed and with the conicity",
                f"{len(lams)} conicities {lams[0]:g}–{lams[-1]:g}, {speeds[0]:g}–{speeds[-1]:g} km/h: "
                f"{f[(lams[0], speeds[-1])]:.2f} Hz (λ_e {lams[0]:g}) to {f[(lams[-1], speeds[-1])]:.2f} Hz "
                f"(λ_e {lams[-1]:g}) at {speeds[-1]:g} km/h",
                "strictly increasing in speed at every conicity and in conicity at every speed (eigenvalues of the "
                "bogie without drive)", up_speed and up_lam,
                "Both monotonic, as Klingel's formula (f ∝ v √λ_e) says." if up_speed and up_lam else
                f"Not monotonic in {'speed' if not up_speed else 'conicity'} everywhere.",
                {"increasing_in_speed": up_speed, "increasing_in_conicity": up_lam}),
        verdict("fig12.2", "§5", "at 200 km/h the hunting frequency of the wheelset is 2 Hz",
                f"{fmt(f200, 'Hz', 2)} (λ_e = 0.15, bogie without drive)", "within 0.2 Hz of 2 Hz",
                finite(f200) and abs(f200 - 2.0) <= 0.2,
                "The Table 1 bogie hunts at the paper's frequency at 200 km/h, so the 2 Hz tuning of §2–§4 applies."
                if finite(f200) and abs(f200 - 2.0) <= 0.2 else "Our bogie hunts at another frequency at 200 km/h.",
                {"hunting_hz_200kmh": f200})]
    return StageOutput(
        figures=[Figure(ctx.rel(out / "hunting_frequency.png"),
                        "Fig. 12: hunting frequency against speed and conicity (solid: eigenvalue of the bogie "
                        "without drive, dotted: Klingel's rigid bogie)")],
        data=[ctx.rel(out / "hunting_frequency.csv")], verdicts=verdicts)
