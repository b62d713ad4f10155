"""Plots of a run's results.csv: lateral displacements and track shift forces."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .io import savefig


def read_results(path: str | Path) -> tuple[list[str], np.ndarray]:
    """(column names, data) of a results CSV written by the recorder."""
    with open(path, newline="") as fh:
        names = next(csv.reader(fh))
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return names, data


def plot_run(results_csv: str | Path, out: str | Path, title: str = "") -> list[Path]:
    """lateral.png (mm) and track_shift_force.png (kN) next to the results."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names, data = read_results(results_csv)
    t = data[:, 0]
    out = Path(out)
    written = []
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k, name in enumerate(names):
        inst, _, var = name.partition(".")
        if var == "y" and not inst.startswith("drive"):
            ax.plot(t, data[:, k] * 1e3, label=inst, lw=1)
        elif var == "y_rel":
            ax.plot(t, data[:, k] * 1e3, label=f"{inst} (relative to frame)", lw=1, ls="--")
    ax.set_xlabel("time, s")
    ax.set_ylabel("lateral displacement, mm")
    ax.set_title(title or "Lateral displacements")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    written.append(savefig(fig, out / "lateral.png"))
    fig, ax = plt.subplots(figsize=(9, 4.5))
    for k, name in enumerate(names):
        inst, _, var = name.partition(".")
        if var == "H":
            ax.plot(t, data[:, k] / 1e3, label=inst, lw=1)
    ax.set_xlabel("time, s")
    ax.set_ylabel("track shift force H, kN")
    ax.set_title(title or "Track shift forces")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    written.append(savefig(fig, out / "track_shift_force.png"))
    return written
