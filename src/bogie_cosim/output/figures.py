"""Figures: matplotlib on the Agg backend, the area a PNG keeps, and the axis finish shared by the study
and analysis plots."""

from __future__ import annotations

from typing import Any

#: Resolution of every PNG written, dots per inch.
PNG_DPI = 120


def plot_setup():
    """matplotlib.pyplot with the Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def tight_bbox(fig: Any, dpi: float = PNG_DPI) -> Any:
    """The area, in inches, that ``fig.savefig(dpi=dpi, bbox_inches="tight")`` keeps: the figure's
    tight bounding box at ``dpi``, padded by ``savefig.pad_inches``. Saving with this box gives the same
    PNG, byte for byte, without the full layout pass matplotlib draws first for "tight". None where
    that pass is needed: a figure with a layout engine, whose layout runs at the draw, or a canvas
    without a renderer of its own."""
    import matplotlib

    if fig.get_layout_engine() is not None or not hasattr(fig.canvas, "get_renderer"):
        return None
    kept = fig.dpi
    fig.dpi = dpi  # the text extents at the saved resolution
    try:
        box = fig.get_tightbbox(fig.canvas.get_renderer())
    finally:
        fig.dpi = kept
    return box.padded(matplotlib.rcParams["savefig.pad_inches"])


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


#: Unit suffixes of summary.json keys and sweep paths -> the unit as written on an axis.
UNIT_SUFFIXES = (("_kmh", "km/h"), ("_kN", "kN"), ("_mm", "mm"), ("_mrad", "mrad"), ("_hz", "Hz"), ("_Hz", "Hz"),
                 ("_ms", "m/s"), ("_s", "s"), ("_m", "m"), ("_pct", "%"))
#: Known dotted keys (their last part) without a unit suffix.
KNOWN_UNITS = {"kmh": ("speed", "km/h"), "ms": ("speed", "m/s"), "f_y": ("f_y", "Hz"), "xi_y": ("ξ_y", ""),
               "lambda_e": ("λ_e", ""), "h": ("swing-rod length h", "m"), "c_y": ("c_y", "N·s/m"),
               "k_c": ("k_c", "N/m"), "stop": ("stop time", "s"), "step": ("macro step", "s")}


def key_label(key: str) -> tuple[str, str]:
    """(readable name, unit) of a summary key or a dotted sweep path: 'max_abs_track_shift_force_kN'
    -> ('max |track shift force|', 'kN'); 'speed.kmh' -> ('speed', 'km/h'); unknown: (key, '')."""
    if "," in key:  # already "name, unit"
        name, _, unit = key.partition(",")
        return name.strip(), unit.strip()
    last = key.rsplit(".", 1)[-1]
    if last in KNOWN_UNITS:
        return KNOWN_UNITS[last]
    name, unit = last, ""
    for suffix, u in UNIT_SUFFIXES:
        if name.endswith(suffix) and len(name) > len(suffix):
            name, unit = name[:-len(suffix)], u
            break
    if name.startswith("max_abs_"):
        name = f"max |{name[len('max_abs_'):].replace('_', ' ')}|"
    else:
        name = name.replace("_", " ")
    return name, unit


def axis_text(key: str) -> str:
    """'name, unit' (or the name alone) for an axis label."""
    name, unit = key_label(key)
    return f"{name}, {unit}" if unit else name
