"""Old → new, cell by cell, of two study CSVs with the same rows (a docs table before and after a rerun).

    bench/rerun_diff.py OLD.csv NEW.csv --key case [--key ...] [--columns A B ...] [--digits 3]

Prints a Markdown table: one row per key, each value column as ``old → new (±x.xx %)``, and a last
line with the largest relative change per column. Rows present in only one file are listed as such.
(docs/results/defaults_rerun_modal.md.)
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path


def _rows(path: Path, keys: list[str]) -> dict[tuple, dict[str, str]]:
    with open(path, newline="") as f:
        return {tuple(r[k] for k in keys): r for r in csv.DictReader(f)}


def _num(text: str) -> float | None:
    try:
        x = float(text)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--key", action="append", required=True)
    ap.add_argument("--columns", nargs="+")
    ap.add_argument("--digits", type=int, default=3, help="significant digits printed")
    args = ap.parse_args()
    old, new = _rows(args.old, args.key), _rows(args.new, args.key)
    first = next(iter(old.values()))
    cols = args.columns or [c for c in first if c not in args.key and _num(first[c]) is not None]
    print("| " + " | ".join(args.key + cols) + " |")
    print("|" + "---|" * (len(args.key) + len(cols)))
    worst = {c: (0.0, "") for c in cols}
    for key in list(old) + [k for k in new if k not in old]:
        o, n = old.get(key), new.get(key)
        if o is None or n is None:
            print("| " + " | ".join(key) + " | " + ("only in the new file" if o is None else "only in the old file")
                  + " |" * len(cols))
            continue
        cells = []
        for c in cols:
            a, b = _num(o.get(c, "")), _num(n.get(c, ""))
            if a is None or b is None:
                cells.append(f"{o.get(c, '')} → {n.get(c, '')}")
                continue
            rel = (b / a - 1) * 100 if a else (0.0 if b == a else math.inf)
            if abs(rel) > abs(worst[c][0]):
                worst[c] = (rel, " ".join(key))
            cells.append(f"{a:.{args.digits}g} → {b:.{args.digits}g} ({rel:+.2f} %)")
        print("| " + " | ".join(key) + " | " + " | ".join(cells) + " |")
    print()
    print("Largest change per column: " + "; ".join(f"{c} {r:+.2f} % ({k})" for c, (r, k) in worst.items()) + ".")


if __name__ == "__main__":
    main()
