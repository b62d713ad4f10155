"""sweep.png: the plotted metrics of a 1-D or 2-D sweep against its axes.

1-D: one panel per metric, a line per column (per-axle metrics: one per axle).
2-D: one panel per metric column, the longer axis along x and a line for each
value of the other axis. Failed points and empty cells are gaps.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import numpy as np

from ..output.figures import axis_text, key_label
from ..output.files import savefig
from .definition import Axis, Sweep
from .results import OK, STATUS, read_results

MAX_TICKS = 12  # up to this many axis values get a tick each


def _positions(axis: Axis) -> tuple[np.ndarray, list[str] | None]:
    """x values of an axis (its first path) or, for non-numeric values, positions and tick labels."""
    first = [row[0] for row in axis.values]
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in first):
        return np.array(first, dtype=float), None
    return np.arange(len(first), dtype=float), [str(v) for v in first]


def _grid(sweep: Sweep, rows_by_id: dict, column: str) -> np.ndarray:
    """Values of ``column`` on the axes' grid (NaN where missing or failed)."""
    shape = tuple(len(a) for a in sweep.axes)
    grid = np.full(shape, np.nan)
    indices = itertools.product(*(range(n) for n in shape))
    for point, idx in zip(sweep.points(), indices):
        row = rows_by_id.get(point.id)
        value = None if row is None or row[STATUS] != OK else row.get(column)
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            grid[idx] = float(value)
    return grid


def _value_label(axis_name: str, value) -> str:
    """'speed = 160 km/h' for a line of a 2-D sweep."""
    name, unit = key_label(axis_name)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{name} = {value:g}" + (f" {unit}" if unit else "")
    return f"{name} = {value}"


def plot_sweep(sweep: Sweep, results_csv: str | Path, out: str | Path) -> Path | None:
    """Write ``out`` (PNG) for a sweep of one or two axes; None for more axes or without a finished point."""
    if len(sweep.axes) > 2 or not sweep.plot:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    header, rows = read_results(results_csv)
    rows_by_id = {r["point_id"]: r for r in rows if r[STATUS] == OK}
    if not rows_by_id:
        return None
    groups = {m: [c for c in header if c == m or c.startswith(f"{m}[")] for m in sweep.plot}
    groups = {m: cols for m, cols in groups.items() if cols}
    if not groups:
        return None
    xi = 0 if len(sweep.axes) == 1 or len(sweep.axes[0]) >= len(sweep.axes[1]) else 1
    x_axis = sweep.axes[xi]
    x, ticks = _positions(x_axis)
    if len(sweep.axes) == 1:
        panels = [(m, [(c, c[len(m) + 1:-1] if c != m else m) for c in cols]) for m, cols in groups.items()]
    else:
        panels = [(c, [(c, None)]) for cols in groups.values() for c in cols]
    ncols = min(2, len(panels))
    nrows = math.ceil(len(panels) / ncols)
    fig, axs = plt.subplots(nrows, ncols, figsize=(6.5 * ncols, 3.8 * nrows), squeeze=False)
    for ax, (title, lines) in zip(axs.flat, panels):
        for column, label in lines:
            grid = _grid(sweep, rows_by_id, column)
            if len(sweep.axes) == 1:
                ax.plot(x, grid, "o-", ms=4, label=label)
            else:
                other = sweep.axes[1 - xi]
                series = grid if xi == 0 else grid.T  # (x, family)
                for j, row in enumerate(other.values):
                    ax.plot(x, series[:, j], "o-", ms=4, label=_value_label(other.name, row[0]))
        metric, _, index = title.partition("[")  # a per-axle column: max_abs_..._kN[0]
        ax.set_title(key_label(metric)[0] + (f" [{index}" if index else ""), fontsize=10)
        ax.set_ylabel(axis_text(metric))
        ax.set_xlabel(axis_text(x_axis.name))
        if x_axis.log:
            ax.set_xscale("log")
            ax.xaxis.set_minor_formatter(NullFormatter())
        if ticks is not None:
            ax.set_xticks(x, ticks)
        elif len(x) <= MAX_TICKS:
            ax.set_xticks(x, [f"{v:.4g}" for v in x])
        ax.grid(alpha=0.3, which="both")
        if len(lines) > 1 or len(sweep.axes) == 2:
            ax.legend(fontsize=7)
    for ax in list(axs.flat)[len(panels):]:
        ax.set_visible(False)
    fig.suptitle(sweep.description or sweep.name, fontsize=11)
    fig.tight_layout()
    return savefig(fig, out)
