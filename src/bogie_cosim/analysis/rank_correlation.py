"""Spearman's rank correlation in numpy: the statistic of scipy.stats.spearmanr, float for float.

The claims that a quantity follows another rank the two with average ranks for ties and take the
Pearson correlation of the ranks (``np.corrcoef``, as scipy does); importing scipy.stats costs a
process about a second.
"""

from __future__ import annotations

import numpy as np


def average_ranks(x: np.ndarray) -> np.ndarray:
    """Ranks 1..n of ``x``, ties sharing their mean rank (scipy.stats.rankdata's "average")."""
    x = np.asarray(x, dtype=float)
    order = np.argsort(x, kind="mergesort")
    sorted_x = x[order]
    first = np.concatenate([[True], sorted_x[1:] != sorted_x[:-1]])  # the start of each run of equal values
    starts = np.flatnonzero(first)
    ends = np.append(starts[1:], len(x))
    ranks = np.empty(len(x))
    ranks[order] = np.repeat((starts + ends + 1) / 2, ends - starts)  # mean of the ranks starts+1 .. ends
    return ranks


def spearman(x: np.ndarray, y: np.ndarray) -> float:
    """Spearman's rank correlation of ``x`` and ``y`` (-1 to 1); NaN if either holds a NaN or is
    constant, or for fewer than two pairs."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"x and y: expected two 1-D arrays of one length, got shapes {x.shape} and {y.shape}")
    if len(x) < 2 or np.isnan(x).any() or np.isnan(y).any() or (x == x[0]).all() or (y == y[0]).all():
        return float("nan")
    ranked = np.column_stack([average_ranks(x), average_ranks(y)])
    return float(np.corrcoef(ranked, rowvar=False)[1, 0])
