"""Old → new of the locomotive study files after a change of the locomotives' default step or scheme.

``OLD`` and ``NEW`` are folders laid out as docs/results/ (``locomotive1/``, ``locomotive2/``, each with
``loco_h.csv``, ``loco_cy.csv``, ``reduction.json`` and ``loco_critical.csv``; a missing file is
skipped). Prints markdown: per file the largest change of each seed-mean quantity docs/locomotive.md
quotes (where, old → new); the reductions (best h, cut); the nonlinear critical speeds; then
docs/locomotive.md's tables from the new files. Used for docs/results/defaults_rerun_stiff.md:
``python bench/loco_rerun_tables.py docs/results-old docs/results``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

LOCOS = ("locomotive1", "locomotive2")
#: (column, label) of the quantities docs/locomotive.md quotes
QUANTITIES = (("max_H_kN", "max |H|, kN"), ("max_H2m_kN", "2 m mean, kN"),
              ("max_frame_y_rel_mm", "frame − track, mm"), ("max_drive_rel_mm", "drive − frame, mm"))


def _number(text: str | None) -> float:
    try:
        return float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return math.nan


def rows(path: Path, keys: tuple[str, ...]) -> dict[tuple, dict[str, float]]:
    """Seed-mean rows keyed by ``keys`` (floats; empty or text cells NaN)."""
    with open(path, newline="") as fh:
        return {tuple(float(r[k]) for k in keys): {k: _number(v) for k, v in r.items()} for r in csv.DictReader(fh)}


def change(old: float, new: float) -> float:
    """Relative change, % (0 for a zero old value)."""
    return 100 * (new / old - 1) if old else 0.0


def largest_changes(name: str, old: dict, new: dict) -> list[str]:
    """One line per quantity: the largest relative change over the points both files have."""
    out = [f"**{name}** ({len(set(old) & set(new))} points in both; largest change of the seed-mean):", ""]
    for col, label in QUANTITIES:
        cells = [(change(old[k][col], new[k][col]), k, old[k][col], new[k][col]) for k in sorted(set(old) & set(new))
                 if not (math.isnan(old[k][col]) or math.isnan(new[k][col])) and old[k][col]]
        if not cells:
            continue
        lo, hi = min(cells), max(cells)
        out.append(f"- {label}: {lo[0]:+.2f} % at {lo[1]} ({lo[2]:.2f} → {lo[3]:.2f}) to {hi[0]:+.2f} % at {hi[1]} "
                   f"({hi[2]:.2f} → {hi[3]:.2f})")
    return [*out, ""]


def _pm(r: dict, col: str) -> str:
    return "failed" if math.isnan(r[col]) else f"{r[col]:.1f} ± {r[col + '_sd']:.1f}"


def h_table(new: dict) -> list[str]:
    """docs/locomotive.md's loco-h table (k_c = 0 and 0.34 MN/m side by side)."""
    out = ["| h, m | k_c = 0: max \\|H\\| kN | 2 m mean kN | frame − track mm | k_c = 0.34: max \\|H\\| kN "
           "| 2 m mean kN | frame − track mm | drive − frame mm |", "|---|---|---|---|---|---|---|---|"]
    for h in sorted({k[1] for k in new}):
        a, b = new[(0.0, h)], new[(340000.0, h)]
        cells = [_pm(a, "max_H_kN"), _pm(a, "max_H2m_kN"), _pm(a, "max_frame_y_rel_mm"), _pm(b, "max_H_kN"),
                 _pm(b, "max_H2m_kN"), _pm(b, "max_frame_y_rel_mm"), _pm(b, "max_drive_rel_mm")]
        out.append(f"| {h:g} | " + " | ".join(cells) + " |")
    return [*out, ""]


def cy_table(new: dict) -> list[str]:
    """docs/locomotive.md's loco-cy table."""
    out = ["| c_y, kN s/m | max \\|H\\| kN | 2 m mean kN | frame − track mm | drive − frame mm |",
           "|---|---|---|---|---|"]
    for (cy,), r in sorted(new.items()):
        out.append(f"| {cy / 1000:g} | " + " | ".join(_pm(r, c) for c, _ in QUANTITIES) + " |")
    return [*out, ""]


def reductions(path: Path) -> dict[tuple, dict]:
    """reduction.json's entries keyed by (k_c, metric)."""
    return {(r["k_c"], r["metric"]): r for r in json.loads(path.read_text())["reductions"]}


def reduction_lines(old: dict | None, new: dict) -> list[str]:
    """The cuts, old → new, and docs/locomotive.md's reduction lines from the new file."""
    out = []
    for key, r in new.items():
        o = (old or {}).get(key)
        was = f"best h {o['best_h']:g} m, cut {o['reduction_percent']:.1f} % → " if o else ""
        out.append(f"- k_c {key[0] / 1e6:g} kN/mm, {key[1]}: {was}best h {r['best_h']:g} m, {r['h0_value']:.1f} → "
                   f"{r['best_value']:.1f} kN, cut {r['reduction_percent']:.1f} % (per seed "
                   f"{r['seed_reduction_percent_min']:.0f}–{r['seed_reduction_percent_max']:.0f} %, sd "
                   f"{r['seed_reduction_percent_sd']:.0f})")
    return [*out, ""]


def run_lines(path: Path) -> list[str]:
    """From ``*_runs.csv``: the share of bogie-runs whose rear axle's max |H| beats the front's, failed runs
    and the summed wall time of the runs."""
    with open(path, newline="") as fh:
        runs = list(csv.DictReader(fh))
    ok = [r for r in runs if r["status"] == "ok"]
    pairs = [float(r[f"bogie{b}_rear_H_kN"]) > float(r[f"bogie{b}_front_H_kN"]) for r in ok for b in (1, 2)]
    wall = sum(float(r["wall_time_s"]) for r in ok)
    return [f"- rear > front in {100 * sum(pairs) / max(1, len(pairs)):.0f} % of {len(pairs)} bogie-runs; failed runs: "
            f"{len(runs) - len(ok)}; run wall time summed over the {len(ok)} ok runs: {wall:.0f} s", ""]


def critical(old: Path, new: Path) -> list[str]:
    """The nonlinear critical speeds, old → new, km/h."""
    o, n = rows(old, ("h",)) if old.is_file() else {}, rows(new, ("h",))
    cells = [f"{k[0]:g} m: {o[k]['nonlinear_critical_speed_kmh']:.0f} → " if k in o else f"{k[0]:g} m: "
             for k in sorted(n)]
    return ["critical speed, km/h: " + ", ".join(c + f"{n[k]['nonlinear_critical_speed_kmh']:.0f}"
                                                  for c, k in zip(cells, sorted(n))), ""]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    args = ap.parse_args()
    for loco in LOCOS:
        o, n = args.old / loco, args.new / loco
        print(f"## {loco}\n")
        for stem, keys, table in (("loco_h", ("k_c", "h"), h_table), ("loco_cy", ("c_y",), cy_table)):
            if not (n / f"{stem}.csv").is_file():
                continue
            new = rows(n / f"{stem}.csv", keys)
            if (o / f"{stem}.csv").is_file():
                print("\n".join(largest_changes(f"{loco} {stem}", rows(o / f"{stem}.csv", keys), new)))
            print("\n".join(table(new)))
            if (n / f"{stem}_runs.csv").is_file():
                print("\n".join(run_lines(n / f"{stem}_runs.csv")))
        if (n / "reduction.json").is_file():
            old = reductions(o / "reduction.json") if (o / "reduction.json").is_file() else None
            print("\n".join(reduction_lines(old, reductions(n / "reduction.json"))))
        if (n / "loco_critical.csv").is_file():
            print("\n".join(critical(o / "loco_critical.csv", n / "loco_critical.csv")))


if __name__ == "__main__":
    main()
