"""Paper §3, Figs. 13–15: front/rear drives at 2 Hz and 3 Hz against a common f_y, over speed,
at conicities 0.1, 0.15 and 0.25 (FRA class 5 track, ξ_y = 0.3 for every drive)."""

from __future__ import annotations

import itertools
from typing import Any

from ..output.figures import label_axes, plot_setup
from ..output.files import savefig
from .common import (
    NO_DRIVE,
    TRACK,
    Claim,
    Run,
    StudyOptions,
    assessment_row,
    flexible,
    hunting_frequency,
    mean_over_seeds,
    run_all,
    write_claims,
    write_csv,
)

CONICITIES = (0.1, 0.15, 0.25)
CONFIGS = {"none": NO_DRIVE, "2/2 Hz": flexible(2.0), "3/3 Hz": flexible(3.0), "2/3 Hz": flexible(2.0, 0.3, 3.0)}
METRICS = ["H_front_kN", "H_rear_kN", "H_max_kN", "H2m_max_kN", "frame_y_mm"]


def speeds(quick: bool) -> list[float]:
    return [120.0, 160.0, 200.0, 240.0] if quick else [100.0, 125.0, 150.0, 175.0, 200.0, 225.0, 250.0]


def seeds(quick: bool) -> tuple[int, ...]:
    return (1,) if quick else (1, 2)


def duration(quick: bool) -> float:
    return 6.0 if quick else 10.0


def _reduce(r: Run, summary: dict[str, Any], _mem) -> dict[str, Any]:
    return {"config": r.tag, "lambda_e": r.lambda_e, "speed_kmh": r.speed_kmh, "seed": r.seed,
            **assessment_row(summary)}


def run(opts: StudyOptions) -> list[Claim]:
    runs = [Run(cfg, v, duration(opts.quick), lambda_e=lam, irregularity=TRACK, seed=s, tag=name)
            for lam in CONICITIES for v in speeds(opts.quick) for name, cfg in CONFIGS.items()
            for s in seeds(opts.quick)]

    rows = run_all(runs, opts, "fig13_15", _reduce)
    write_csv(opts.out / "fig13_15_runs.csv", rows)
    means = mean_over_seeds(rows, METRICS, ["config", "lambda_e", "speed_kmh"])
    table = {(m["config"], m["lambda_e"], m["speed_kmh"]): m for m in means}
    for m in means:
        base = table.get(("none", m["lambda_e"], m["speed_kmh"]))
        m["ratio_to_no_drive"] = m["H_max_kN"] / base["H_max_kN"] if base else float("nan")
        m["hunting_Hz"] = hunting_frequency(NO_DRIVE, m["speed_kmh"], m["lambda_e"])
    means.sort(key=lambda m: (m["lambda_e"], m["config"], m["speed_kmh"]))
    write_csv(opts.out / "fig13_15.csv", means)
    _plot(table, opts)
    return _claims(table, opts)


def _plot(table, opts: StudyOptions) -> None:
    plt = plot_setup()
    fig, axes = plt.subplots(1, len(CONICITIES), figsize=(15, 4.3), sharey=True)
    vs = speeds(opts.quick)
    for ax, lam, num in zip(axes, CONICITIES, (13, 14, 15)):
        for name in CONFIGS:
            ys = [table[(name, lam, v)]["H_max_kN"] if (name, lam, v) in table else float("nan") for v in vs]
            ax.plot(vs, ys, "o-" if name != "none" else "k--", label=name)
        label_axes(ax, "speed, km/h", "max |H| (max over axles), kN" if num == 13 else "",
                   f"Fig. {num}: lambda_e = {lam:g}", legend=num == 13)
    fig.suptitle("Front/rear drive suspension frequencies, FRA5 track, xi_y = 0.3")
    savefig(fig, opts.out / "fig13_15.png")


def _claims(table, opts: StudyOptions) -> list[Claim]:
    vs = speeds(opts.quick)

    def H(name, lam, v):
        return table[(name, lam, v)]["H_max_kN"]

    claims = []
    # (1) 2 Hz better at low speed, 3 Hz better at high speed
    per = {lam: (H("2/2 Hz", lam, vs[0]) < H("3/3 Hz", lam, vs[0]), H("3/3 Hz", lam, vs[-1]) < H("2/2 Hz", lam, vs[-1]))
           for lam in CONICITIES}
    claims.append(Claim(
        "13-15", "3/3 Hz reduces the track shift force at high speed, 2/2 Hz at lower speed",
        "; ".join(f"lambda {lam:g}: 2/2 {'<' if lo else '>='} 3/3 at {vs[0]:g} km/h, "
                  f"3/3 {'<' if hi else '>='} 2/2 at {vs[-1]:g} km/h" for lam, (lo, hi) in per.items()),
        "both inequalities at every conicity", all(lo and hi for lo, hi in per.values()),
        {str(lam): {"low_speed_2Hz_better": lo, "high_speed_3Hz_better": hi} for lam, (lo, hi) in per.items()}))
    # (2) 2/3 Hz helps over the widest speed range
    improved = {lam: {name: sum(1 for v in vs if H(name, lam, v) < H("none", lam, v))
                      for name in ("2/2 Hz", "3/3 Hz", "2/3 Hz")} for lam in CONICITIES}
    regret = {lam: {name: max(H(name, lam, v) / min(H(n, lam, v) for n in ("2/2 Hz", "3/3 Hz", "2/3 Hz"))
                              for v in vs) for name in ("2/2 Hz", "3/3 Hz", "2/3 Hz")} for lam in CONICITIES}
    wide = all(c["2/3 Hz"] >= max(c["2/2 Hz"], c["3/3 Hz"]) for c in improved.values())
    claims.append(Claim(
        "13-15", "front 2 Hz / rear 3 Hz improves the performance over a wider range of speed",
        "; ".join(f"lambda {lam:g}: speeds below no drive 2/2:{c['2/2 Hz']} 3/3:{c['3/3 Hz']} "
                  f"2/3:{c['2/3 Hz']} of {len(vs)}; worst ratio to the best 2/2 {regret[lam]['2/2 Hz']:.2f} "
                  f"3/3 {regret[lam]['3/3 Hz']:.2f} 2/3 {regret[lam]['2/3 Hz']:.2f}" for lam, c in improved.items()),
        "2/3 Hz is below no drive at at least as many speeds as either common f_y, at every conicity",
        wide, {"speeds_below_no_drive": improved, "worst_ratio_to_best_flexible": regret}))
    # (3) the appropriate speed falls as the conicity rises
    best = {name: {lam: min(vs, key=lambda v: table[(name, lam, v)]["ratio_to_no_drive"]) for lam in CONICITIES}
            for name in ("2/2 Hz", "3/3 Hz", "2/3 Hz")}

    def falls(b):
        seq = [b[lam] for lam in CONICITIES]
        return all(a >= c for a, c in itertools.pairwise(seq)) and seq[0] > seq[-1]

    claims.append(Claim(
        "13-15", "the appropriate running speed of the flexible suspension decreases as the conicity rises",
        "; ".join(f"{name}: best speed " + "/".join(f"{b[lam]:g}" for lam in CONICITIES) + " km/h"
                  for name, b in best.items()) + f" (lambda {'/'.join(f'{c:g}' for c in CONICITIES)})",
        "speed of the lowest H_flexible / H_no-drive does not rise and falls overall, for every configuration",
        all(falls(b) for b in best.values()), {"best_speed_kmh": best}))
    write_claims(opts.out / "fig13_15_claims.json", claims)
    return claims
