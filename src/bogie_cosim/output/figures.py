"""Figures: matplotlib on the Agg backend, and the axis finish shared by the study and analysis plots."""

from __future__ import annotations


def plot_setup():
    """matplotlib.pyplot with the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def label_axes(ax, xlabel: str, ylabel: str, title: str | None = None, legend: bool = True,
               grid: str = "major") -> None:
    """Axis labels, title, grid (``grid``: "major" or "both" for log axes) and legend of a study plot."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3, which=grid)
    if legend:
        ax.legend(fontsize=8)
