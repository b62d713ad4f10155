"""Old → new, cell by cell, of the drive-study seed-mean files after a change of the scenarios' default step.

``OLD`` and ``NEW`` are folders laid out as docs/results/ (``drive_200kmh/``, ``drive_160kmh/``, each with
``drive_h_<A|B>.csv``, ``drive_c_y_<A|B>.csv`` and ``drive_h_<A|B>_reduction.json``). Prints markdown:
per file and point the quantities docs/drive.md §6 quotes, as ``old → new (change %)``; the largest
change per quantity; the cuts against h = 0 (best h, %); and docs/drive.md's tables from the new files.
Used for docs/results/defaults_rerun_stiff.md:
``python bench/stiff_rerun_tables.py docs/results-old docs/results``.
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

SPEEDS = ("drive_200kmh", "drive_160kmh")
#: (column, label, decimals) of the quantities docs/drive.md quotes
QUANTITIES = (("H_front_kN", "max H front, kN", 2), ("H_rear_kN", "max H rear, kN", 2),
              ("H2m_max_kN", "2 m mean, kN", 2), ("H_rms_front_kN", "rms H front, kN", 3),
              ("H_rms_rear_kN", "rms H rear, kN", 3), ("frame_rel_track_mm", "frame − track, mm", 2),
              ("drive_rel_mm", "drive − frame, mm", 2))


def rows(path: Path) -> dict[tuple, dict[str, float]]:
    """Seed-mean rows keyed by (k_c, value)."""
    with open(path, newline="") as fh:
        return {(float(r["k_c_N_per_m"]), float(r["value"])): {k: float(v) if v not in ("", None) else float("nan")
                                                               for k, v in r.items() if k != "drive"
                                                               and k != "parameter"}
                for r in csv.DictReader(fh)}


def change(old: float, new: float) -> float:
    """Relative change, %."""
    return 100 * (new / old - 1) if old else 0.0


def cell_table(name: str, old: dict, new: dict, extremes: dict) -> list[str]:
    out = [f"#### {name}", "", "| k_c, point | " + " | ".join(q[1] for q in QUANTITIES) + " |",
           "|---|" + "---|" * len(QUANTITIES)]
    for key in sorted(old):
        o, n = old[key], new.get(key)
        cells = []
        for col, _, dec in QUANTITIES:
            if n is None:
                cells.append("missing")
                continue
            c = change(o[col], n[col])
            lo, hi = extremes.setdefault(col, [0.0, 0.0])
            extremes[col] = [min(lo, c), max(hi, c)]
            cells.append(f"{o[col]:.{dec}f} → {n[col]:.{dec}f} ({c:+.2f} %)")
        out.append(f"| {key[0] / 1e6:g}, {key[1]:g} | " + " | ".join(cells) + " |")
    return [*out, ""]


def reductions(path: Path) -> dict[tuple, tuple[float, float]]:
    data = json.loads(path.read_text())
    return {(r["k_c"], r["metric"]): (r["best_h"], r["reduction_percent"]) for r in data["reductions"]}


def docs_tables(new: Path) -> list[str]:
    """docs/drive.md's h tables (200 km/h with the sd over the seeds of max |H| over both axles, 160 km/h
    without) and the c_y rows, from ``new``."""
    out = []
    for speed in SPEEDS:
        cols = [(d, kc) for d in "AB" for kc in (0.0, 340000.0)]
        data = {d: rows(new / speed / f"drive_h_{d}.csv") for d in "AB"}
        hs = sorted({h for d in data.values() for _, h in d})
        out += [f"h table, {speed}:", "", "| h, m | A, k_c = 0 | A, k_c = 0.34 | B, k_c = 0 | B, k_c = 0.34 |",
                "|---|---|---|---|---|"]
        for h in hs:
            cells = []
            for d, kc in cols:
                r = data[d].get((kc, h))
                if r is None:
                    cells.append("–")
                    continue
                spread = f" ({r['H_max_kN_sd']:.1f})" if speed == "drive_200kmh" else ""
                cells.append(f"{r['H_front_kN']:.1f} / {r['H_rear_kN']:.1f}{spread}, {r['frame_rel_track_mm']:.1f}")
            out.append(f"| {h:g} | " + " | ".join(cells) + " |")
        out.append("")
    out += ["c_y rows (max H front / rear; rms H front / rear; frame − track, drive − frame):", ""]
    for speed in SPEEDS:
        for d in "AB":
            r = rows(new / speed / f"drive_c_y_{d}.csv")
            cells = [f"{x['H_front_kN']:.1f} / {x['H_rear_kN']:.1f}; {x['H_rms_front_kN']:.2f} / "
                     f"{x['H_rms_rear_kN']:.2f}; {x['frame_rel_track_mm']:.1f}, {x['drive_rel_mm']:.1f}"
                     for _, x in sorted(r.items(), key=lambda kv: kv[0][1])]
            out.append(f"| {d}, {speed[6:9]} km/h | " + " | ".join(cells) + " |")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    args = ap.parse_args()
    extremes: dict[str, list[float]] = {}
    lines: list[str] = []
    for speed in SPEEDS:
        for study in ("h", "c_y"):
            for d in "AB":
                name = f"{speed}/drive_{study}_{d}.csv"
                if (args.old / name).is_file() and (args.new / name).is_file():
                    lines += cell_table(name, rows(args.old / name), rows(args.new / name), extremes)
    print("Largest change per quantity (%, over every point of every file):\n")
    print("| quantity | min | max |\n|---|---|---|")
    for col, label, _ in QUANTITIES:
        if col in extremes:
            print(f"| {label} | {extremes[col][0]:+.2f} | {extremes[col][1]:+.2f} |")
    print("\nCuts against h = 0 (best h, m: cut %), old → new:\n")
    print("| file | k_c | metric | old | new |\n|---|---|---|---|---|")
    for speed in SPEEDS:
        for d in "AB":
            name = f"{speed}/drive_h_{d}_reduction.json"
            if (args.old / name).is_file() and (args.new / name).is_file():
                o, n = reductions(args.old / name), reductions(args.new / name)
                for key in (k for k in o if k in n):
                    print(f"| {name} | {key[0] / 1e6:g} | {key[1]} | {o[key][0]:g}: {o[key][1]:.1f} % | "
                          f"{n[key][0]:g}: {n[key][1]:.1f} % |")
    print()
    print("\n".join(lines))
    print("\n".join(docs_tables(args.new)))


if __name__ == "__main__":
    main()
