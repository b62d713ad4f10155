"""The paper's reduction figure: the cut of a track-shift-force metric at the best h against h = 0.

The paper (§5) reports that the flexible drive suspension cuts the max track
shift force by 45 % (locomotive 1) and 34 % (locomotive 2) against the
non-elastic connection h = 0, at 200 km/h on DB-high track. Here rows are study
runs, possibly over several track seeds (a ``seed`` key): the best h is the one
with the smallest seed-mean, the cut is that of the seed-means, and the cut per
seed at that h (same track sample with and without the flexible drive) gives
its spread. Choosing the best h among noisy means favours a large cut a little.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from .common import spread_of


def reductions(rows: Sequence[dict[str, Any]], metric: str = "max_H_kN", h_key: str = "h",
               kc_key: str = "k_c") -> list[dict[str, Any]]:
    """Per k_c (``kc_key``; rows without it form one group, k_c None): best h > 0 and its cut, percent.

    Each result: k_c, metric, h0_value and best_value (seed-means), best_h,
    reduction_percent (of the means), n_seeds and seed_reduction_percent_{mean,sd,min,max}
    (the cut per seed at best_h). Only rows with status "ok" count.
    """
    out = []
    for kc in sorted({r.get(kc_key) for r in rows}, key=lambda k: -1.0 if k is None else k):
        by_h: dict[float, dict[Any, float]] = {}
        for r in rows:
            if r.get(kc_key) == kc and r.get("status") == "ok":
                by_h.setdefault(float(r[h_key]), {})[r.get("seed")] = float(r[metric])
        means = {h: sum(v.values()) / len(v) for h, v in by_h.items()}
        flexible = [h for h in means if h > 0.0]
        if 0.0 not in means or not flexible:
            continue
        best = min(flexible, key=lambda h: means[h])
        ref = means[0.0]
        rigid, flex = by_h[0.0], by_h[best]
        per_seed = [100.0 * (1.0 - flex[s] / rigid[s]) for s in flex if s in rigid and rigid[s] > 0]
        stats = spread_of(per_seed)
        out.append({"k_c": kc, "metric": metric, "h0_value": ref, "best_h": best, "best_value": means[best],
                    "reduction_percent": 100.0 * (1.0 - means[best] / ref) if ref > 0 else math.nan,
                    "n_seeds": len(per_seed), **{f"seed_reduction_percent_{k}": v for k, v in stats.items()}})
    return out


def describe(r: dict[str, Any]) -> str:
    """One line for a :func:`reductions` result."""
    spread = (f" (per seed {r['seed_reduction_percent_min']:.0f} to {r['seed_reduction_percent_max']:.0f} %)"
              if r["n_seeds"] > 1 else "")
    kc = "" if r["k_c"] is None else f"k_c = {r['k_c'] / 1e6:g} kN/mm, "
    return (f"{kc}{r['metric']}: best h = {r['best_h']:g} m, {r['best_value']:.1f} kN against "
            f"{r['h0_value']:.1f} kN at h = 0: cut {r['reduction_percent']:.1f} %{spread}")
