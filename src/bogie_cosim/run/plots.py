"""Plots of a run's results.csv: lateral displacements and track shift forces."""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

import numpy as np

from ..output.files import savefig
from ..scenario.vehicle import Vehicle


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


#: The Prud'homme limit is drawn as a line when the largest |H| reaches this fraction of it.
LIMIT_IN_VIEW = 0.25


#: A physical drive in a title: parameter, scale, unit.
PHYSICAL_TITLE = (("h", 1.0, "m"), ("k_c", 1e-6, "MN/m"), ("c_y", 1e-3, "kN·s/m"))


def profile_contact(summary: dict[str, Any], params: dict[str, Any] | None = None) -> str:
    """"S1002 on 60E1 1:40" when every axle of summary.json runs the profile contact model with the same
    profiles (a contact table: its file name), else "" (the conicity model); the axles' values from
    ``params`` (instance -> parameters), else from summary.json's parameter record."""
    record = summary.get("parameters", {}) if params is None else params
    axles = [record.get(n, {}) for n in summary.get("axles", [])]
    if not axles or any(p.get("contact_model") != "profile" for p in axles):
        return ""
    texts = set()
    for p in axles:
        if p.get("contact_table"):
            texts.add(f"contact table {Path(str(p['contact_table'])).name}")
        else:
            slope = float(p.get("rail_inclination", 0.0))
            incline = f" 1:{1.0 / slope:.4g}" if slope > 0.0 else ""
            texts.add(f"{Path(str(p.get('wheel_profile', ''))).name} on {Path(str(p.get('rail_profile', ''))).name}"
                      f"{incline}")
    return texts.pop() if len(texts) == 1 else "profile contact"


def run_title(summary: dict[str, Any], vehicle: Vehicle | None = None, contact: str = "") -> str:
    """A plot title from the values the run used: the scenario, the speed, the conicity (or the profiles of
    a profile contact model, :func:`profile_contact`; or ``contact``, the text of the contact the caller
    used, e.g. a linearisation's) and the drive suspension (f_y, xi_y; or h, k_c of a physical drive), each
    unit's from ``vehicle``'s values, else from summary.json's parameter record (which holds the vehicle's
    values)."""
    params = summary.get("parameters", {}) if vehicle is None else vehicle.values
    parts = []
    if summary.get("speed_kmh") is not None:
        parts.append(f"{summary['speed_kmh']:.4g} km/h")
    contact = contact or profile_contact(summary)
    cones = {p.get("lambda_e") for n, p in params.items() if n in summary.get("axles", [])}
    if contact:
        parts.append(contact)
    elif len(cones) == 1 and None not in cones:
        parts.append(f"λe = {cones.pop():.4g}")
    drives = [d for b in summary.get("bogies", {}).values() for d in b["drives"]]
    described = []
    for d in drives:
        p = params.get(d, {})
        if p.get("parameterization", "modal") == "modal" and "f_y" in p:
            text = f"f_y = {p['f_y']:.4g} Hz, ξ_y = {p['xi_y']:.4g}"
        else:
            text = ", ".join(f"{k} = {p[k] * scale:.4g} {unit}" for k, scale, unit in PHYSICAL_TITLE
                             if isinstance(p.get(k), (int, float)))
        described.append((d, text))
    texts = {t for _, t in described}
    if len(texts) == 1:
        parts.append(f"drives: {texts.pop()}")
    elif described:
        parts.append("; ".join(f"{d}: {t}" for d, t in described))
    name = summary.get("scenario", "")
    return f"{name}: {', '.join(parts)}" if parts else name


def vehicle_title(name: str, vehicle: Vehicle, contact: str = "") -> str:
    """:func:`run_title` of a vehicle at its values, without a run (no speed): the linear commands' label
    (``contact``: the text of the contact they analysed, in place of the conicity parameter)."""
    return run_title({"scenario": name, "axles": vehicle.wheelsets, "bogies": vehicle.summary()}, vehicle, contact)


def _panels(names: list[str], summary: dict[str, Any]) -> list[tuple[str, list[tuple[int, str, str]]]]:
    """(panel title, [(column, label, line style)]) of lateral.png: one panel per bogie (its wheelsets,
    frame and drives relative to the frame), and one for the other units with a lateral y."""
    index = {n: k for k, n in enumerate(names)}
    panels, used = [], set()
    for frame, units in summary.get("bogies", {}).items():
        curves = [(index[f"{w}.y"], w, "-") for w in units["wheelsets"] if f"{w}.y" in index]
        curves += [(index[f"{frame}.y"], frame, "-")] if f"{frame}.y" in index else []
        curves += [(index[f"{d}.y_rel"], f"{d} (rel. to frame)", "--") for d in units["drives"]
                   if f"{d}.y_rel" in index]
        used |= {frame, *units["wheelsets"], *units["drives"]}
        if curves:
            panels.append((frame, curves))
    rest = [(k, n.partition(".")[0], "-") for k, n in enumerate(names)
            if n.partition(".")[2] == "y" and n.partition(".")[0] not in used and not n.startswith("drive")]
    if rest:
        panels.append(("other units" if panels else "", rest))
    return panels


def _force_panels(names: list[str], summary: dict[str, Any]) -> list[tuple[str, list[tuple[int, str, str, int]]]]:
    """(panel title, [(column, label, style, colour)]) of track_shift_force.png: one panel per bogie (or
    one for all axles), per axle H (solid) and its 2 m sliding mean H_2m (dashed, same colour), each
    labelled with the maximum that summary.json reports (the in-step max |H|, the 2 m mean's max)."""
    index = {n: k for k, n in enumerate(names)}
    axles = summary.get("axles", [])
    in_step = dict(zip(axles, summary.get("max_abs_track_shift_force_kN", [])))
    sliding = dict(zip(axles, summary.get("track_shift_force_2m_max_kN", [])))

    def curves(wheelsets: list[str]) -> list[tuple[int, str, str, int]]:
        out = []
        for j, w in enumerate(wheelsets):
            if f"{w}.H" not in index:
                continue
            peak = in_step.get(w)
            out.append((index[f"{w}.H"], f"{w} H" + ("" if peak is None else f", max |H| {peak:.2f} kN (in-step)"),
                        "-", j))
            if f"{w}.H_2m" in index:
                mean = sliding.get(w)
                out.append((index[f"{w}.H_2m"], f"{w} H, 2 m mean" + ("" if mean is None else f", max {mean:.2f} kN"),
                            "--", j))
        return out

    panels = [(frame, curves(units["wheelsets"])) for frame, units in summary.get("bogies", {}).items()]
    panels = [p for p in panels if p[1]]
    if not panels:
        found = curves([n.partition(".")[0] for n in names if n.partition(".")[2] == "H"])
        panels = [("", found)] if found else []
    return panels


def _limit(ax, curves, data: np.ndarray, names: list[str], limit: float, summary: dict[str, Any]) -> None:
    """The Prud'homme limit against the quantity EN 14363 assesses, the 2 m sliding mean of H: drawn
    when its largest value (summary.json's, else the samples') reaches :data:`LIMIT_IN_VIEW` of the
    limit, else said in words."""
    assessed = [k for k, _, _, _ in curves if names[k].endswith(".H_2m")] or [k for k, _, _, _ in curves]
    reported = dict(zip(summary.get("axles", []), summary.get("track_shift_force_2m_max_kN", [])))
    peaks = [reported[axle] if names[k].endswith(".H_2m") and (axle := names[k].partition(".")[0]) in reported
             else float(np.nanmax(np.abs(data[:, k]))) * 1e-3 for k in assessed]
    peak = max(peaks, default=0.0)
    what = "2 m mean" if names[assessed[0]].endswith(".H_2m") else "|H|"
    if peak >= LIMIT_IN_VIEW * limit:
        for sign in (1, -1):
            ax.axhline(sign * limit, color="red", lw=1, ls=":",
                       label=f"Prud'homme limit ±{limit:.1f} kN (on the 2 m mean)" if sign > 0 else None)
    else:  # the limit far off the curves' scale: say so rather than flatten them
        ax.text(0.99, 0.04, f"Prud'homme limit ±{limit:.1f} kN (on the 2 m mean) off scale: max {what} "
                f"{peak:.2f} kN, {100 * peak / limit:.2g} % of it", transform=ax.transAxes, ha="right",
                va="bottom", fontsize=8, color="red")


def _small_multiples(t: np.ndarray, data: np.ndarray, panels, scale: float, ylabel: str, title: str,
                     annotate=None):
    """One axes per panel, stacked, shared time axis; legends right of the axes (never over the curves).
    A curve is (column, label, style[, colour slot]); ``annotate(ax, curves)`` adds to each panel."""
    from ..output.figures import plot_setup

    plt = plot_setup()
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 1.2 + 2.6 * len(panels)), sharex=True, squeeze=False)
    for ax, (name, curves) in zip(axes[:, 0], panels):
        colours = plt.get_cmap("tab10").colors
        for j, (k, label, style, *slot) in enumerate(curves):
            colour = colours[(slot[0] if slot else j) % len(colours)]
            ax.plot(t, data[:, k] * scale, label=label, lw=1, ls=style, color=colour)
        if annotate is not None:
            annotate(ax, curves)
        ax.set_ylabel(ylabel)
        if name and len(panels) > 1:
            ax.set_title(name, fontsize=9, loc="left")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    axes[-1, 0].set_xlabel("time t, s")
    fig.suptitle(title, fontsize=10)
    return fig


def plot_run(results_csv: str | Path, out: str | Path, summary: dict[str, Any] | None = None,
             vehicle: Vehicle | None = None) -> list[Path]:
    """lateral.png (mm) and track_shift_force.png (kN: H and its 2 m mean labelled with summary.json's
    maxima, the Prud'homme limit against the 2 m mean) next to the results: one panel per bogie,
    titled with the values the run used (:func:`run_title`: the vehicle's where given)."""
    summary = summary or {}
    names, data = read_run_csv(results_csv, numeric_only=True)
    t = data[:, 0]
    title = run_title(summary, vehicle)
    out = Path(out)
    written = []
    lateral = _panels(names, summary)
    if lateral:
        fig = _small_multiples(t, data, lateral, 1e3, "lateral y, mm", f"Lateral displacements — {title}")
        written.append(savefig(fig, out / "lateral.png"))
    forces = _force_panels(names, summary)
    if forces:  # a system without wheelsets has no track shift force
        limit = summary.get("prudhomme_limit_kN")
        annotate = None if limit is None else (lambda ax, curves: _limit(ax, curves, data, names, limit, summary))
        fig = _small_multiples(t, data, forces, 1e-3, "track shift force H, kN", f"Track shift forces — {title}",
                               annotate=annotate)
        written.append(savefig(fig, out / "track_shift_force.png"))
    return written
