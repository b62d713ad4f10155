"""Plots of a run's results.csv: lateral displacements and track shift forces."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from ..output.files import savefig


def read_run_csv(path: str | Path, numeric_only: bool = False) -> tuple[list[str], np.ndarray]:
    """(column names, data) of a results CSV written by the recorder; with ``numeric_only``, the
    String columns a general system may have are left out (of both)."""
    with open(path, newline="") as fh:
        reader = csv.reader(fh)
        names = next(reader)
        first = next(reader, None)
    cols = list(range(len(names)))
    if numeric_only and first is not None:
        cols = [k for k, cell in enumerate(first) if _is_number(cell)]
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, usecols=cols, quotechar='"')
    return [names[k] for k in cols], data


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def plot_run(results_csv: str | Path, out: str | Path, title: str = "") -> list[Path]:
    """lateral.png (mm) and track_shift_force.png (kN) next to the results."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names, data = read_run_csv(results_csv, numeric_only=True)
    t = data[:, 0]
    lateral = [(k, inst, 1e3, "-") for k, (inst, var) in enumerate(n.partition(".")[::2] for n in names)
               if var == "y" and not inst.startswith("drive")]
    lateral += [(k, f"{inst} (relative to frame)", 1e3, "--")
                for k, (inst, var) in enumerate(n.partition(".")[::2] for n in names) if var == "y_rel"]
    forces = [(k, inst, 1e-3, "-") for k, (inst, var) in enumerate(n.partition(".")[::2] for n in names)
              if var == "H"]
    out = Path(out)
    written = []
    for curves, ylabel, default, file in ((lateral, "lateral displacement, mm", "Lateral displacements",
                                           "lateral.png"),
                                          (forces, "track shift force H, kN", "Track shift forces",
                                           "track_shift_force.png")):
        if not curves:
            continue  # a system without wheelsets (or frames) has nothing to draw here
        fig, ax = plt.subplots(figsize=(9, 4.5))
        for k, label, scale, style in curves:
            ax.plot(t, data[:, k] * scale, label=label, lw=1, ls=style)
        ax.set_xlabel("time, s")
        ax.set_ylabel(ylabel)
        ax.set_title(title or default)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        written.append(savefig(fig, out / file))
    return written
