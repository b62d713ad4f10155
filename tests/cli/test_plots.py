"""Plots that read at a glance: a panel per bogie, labelled axes with units, the Prud'homme limit,
root-locus labels clear of the critical-point star, readable sweep titles."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.text import Text

from bogie_cosim.output import files

LOCO = {"scenario": "locomotive1", "speed_kmh": 200.0, "axles": [f"wheelset_{k}" for k in range(1, 7)],
        "prudhomme_limit_kN": 78.7,
        "bogies": {"frame_1": {"wheelsets": ["wheelset_1", "wheelset_2", "wheelset_3"],
                               "drives": ["drive_1", "drive_2", "drive_3"]},
                   "frame_2": {"wheelsets": ["wheelset_4", "wheelset_5", "wheelset_6"],
                               "drives": ["drive_4", "drive_5", "drive_6"]}},
        "parameters": {f"drive_{k}": {"parameterization": "physical", "h": 0.47, "k_c": 0.34e6, "c_y": 40e3}
                       for k in range(1, 7)}}


@pytest.fixture
def figures(monkeypatch):
    """Every figure saved through output.files.savefig, drawn (for text extents) before it closes."""
    seen = []
    real = files.savefig

    def keep(fig, path):
        fig.canvas.draw()
        seen.append((path.name, fig, [(a, a.get_xlabel(), a.get_ylabel(), list(a.lines), list(a.texts))
                                      for a in fig.axes if a.get_visible()]))
        return real(fig, path)

    for module in ("bogie_cosim.run.plots", "bogie_cosim.sweep.plot", "bogie_cosim.analysis.root_locus"):
        monkeypatch.setattr(f"{module}.savefig", keep)
    return seen


def _loco_csv(path, force_kN):
    names = ["time"] + [f"wheelset_{k}.{v}" for k in range(1, 7) for v in ("y", "H")]
    names += [f"frame_{k}.y" for k in (1, 2)] + [f"drive_{k}.y_rel" for k in range(1, 7)] + ["carbody.y"]
    t = np.linspace(0, 1, 101)
    cols = [t] + [np.sin(2 * np.pi * t + j) * (force_kN * 1e3 if n.endswith(".H") else 1e-3)
                  for j, n in enumerate(names[1:])]
    with open(path, "w") as fh:
        fh.write(",".join(f'"{n}"' for n in names) + "\n")
        for row in np.column_stack(cols):
            fh.write(",".join(repr(float(v)) for v in row) + "\n")


def _limit_lines(lines, limit):
    return [ln for ln in lines if len(set(ln.get_ydata())) == 1 and abs(abs(ln.get_ydata()[0]) - limit) < 1e-9]


def test_locomotive_run_plots_one_panel_per_bogie_with_limit(tmp_path, figures):
    from bogie_cosim.run.plots import plot_run

    _loco_csv(tmp_path / "results.csv", force_kN=60.0)
    plot_run(tmp_path / "results.csv", tmp_path, LOCO)
    by_name = {name: axes for name, _, axes in figures}
    lateral, forces = by_name["lateral.png"], by_name["track_shift_force.png"]
    assert len(lateral) == 3 and len(forces) == 2  # frame_1, frame_2, the car body; a force panel per bogie
    for ax, _xlabel, ylabel, lines, _ in lateral + forces:
        assert ylabel.endswith((", mm", ", kN")), ylabel
        colours = [ln.get_color() for ln in lines if ln.get_label()[0] != "_"]
        assert len(colours) == len(set(colours)) <= 7  # no repeated colour in a panel
        legend = ax.get_legend()
        assert legend is not None and legend.get_bbox_to_anchor().x0 >= ax.get_window_extent().x1  # beside
    assert lateral[-1][1] == "time t, s" and forces[-1][1] == "time t, s"
    for _, _, _, lines, _ in forces:
        assert len(_limit_lines(lines, 78.7)) == 2  # ±(ΣY)_lim
    title = figures[0][1].texts[0].get_text() if figures[0][1].texts else figures[0][1]._suptitle.get_text()
    assert "200 km/h" in title and "h = 0.47" in title


def test_small_forces_name_the_limit_off_scale(tmp_path, figures):
    from bogie_cosim.run.plots import plot_run

    _loco_csv(tmp_path / "results.csv", force_kN=4.0)
    plot_run(tmp_path / "results.csv", tmp_path, LOCO)
    forces = dict((n, a) for n, _, a in figures)["track_shift_force.png"]
    for _, _, _, lines, texts in forces:
        assert not _limit_lines(lines, 78.7)
        assert any("Prud'homme limit ±78.7 kN" in t.get_text() for t in texts)


def test_root_locus_label_clear_of_the_star(tmp_path, figures):
    from bogie_core.bogie import bogie_model
    from bogie_cosim.analysis.root_locus import write_root_locus

    write_root_locus([("flexible", "configuration 5", bogie_model(None, "flexible"))], tmp_path, points=12)
    (_, fig, axes), = figures
    ax, xlabel, ylabel, lines, texts = axes[0]
    assert xlabel.endswith("1/s") and ylabel.endswith("Hz")
    fig.canvas.draw()  # again: savefig's tight bounding box moved the drawing
    star = next(ln for ln in lines if ln.get_marker() == "*")
    sx, sy = ax.transData.transform((star.get_xdata()[0], star.get_ydata()[0]))
    box = Text.get_window_extent(texts[0])  # the label itself, not its arrow
    margin = star.get_markersize() / 2 * fig.dpi / 72 + 2  # the star's radius (px) and 2 px
    assert not (box.x0 - margin <= sx <= box.x1 + margin and box.y0 - margin <= sy <= box.y1 + margin)


def test_sweep_plot_titles_and_axis_labels(figures):
    from bogie_cosim.output.figures import axis_text, key_label

    assert key_label("max_abs_track_shift_force_kN") == ("max |track shift force|", "kN")
    assert axis_text("speed.kmh") == "speed, km/h" and axis_text("f_y, Hz") == "f_y, Hz"
    assert axis_text("linear_critical_speed_kmh") == "linear critical speed, km/h"


PAPER = {"scenario": "paper_bogie", "speed_kmh": 200.0, "axles": ["wheelset_front", "wheelset_rear"],
         "prudhomme_limit_kN": 78.67, "max_abs_track_shift_force_kN": [3.82, 1.26],
         "track_shift_force_2m_max_kN": [3.17, 1.22],
         "bogies": {"frame": {"wheelsets": ["wheelset_front", "wheelset_rear"], "drives": []}}}


def _paper_csv(path, raw_kN, mean_kN):
    """H a 20 Hz sine of amplitude ``raw_kN``, H_2m a slow one of ``mean_kN`` (kN)."""
    names = ["time"] + [f"wheelset_{w}.{v}" for w in ("front", "rear") for v in ("y", "H", "H_2m")] + ["frame.y"]
    t = np.linspace(0, 1, 401)
    cols = [t]
    for n in names[1:]:
        cols.append(1e3 * raw_kN * np.sin(40 * np.pi * t) if n.endswith(".H") else
                    1e3 * mean_kN * np.sin(2 * np.pi * t) if n.endswith(".H_2m") else 1e-3 * np.sin(t))
    with open(path, "w") as fh:
        fh.write(",".join(f'"{n}"' for n in names) + "\n")
        for row in np.column_stack(cols):
            fh.write(",".join(repr(float(v)) for v in row) + "\n")


def test_the_force_plot_labels_the_reported_maxima(tmp_path, figures):
    from bogie_cosim.run.plots import plot_run

    _paper_csv(tmp_path / "results.csv", raw_kN=3.5, mean_kN=3.0)  # samples below the in-step maxima
    plot_run(tmp_path / "results.csv", tmp_path, PAPER)
    ((_, _, _, lines, texts),) = dict((n, a) for n, _, a in figures)["track_shift_force.png"]
    labels = [ln.get_label() for ln in lines]
    # one max |H| everywhere: summary.json's in-step value, not the samples' 3.50
    assert "wheelset_front H, max |H| 3.82 kN (in-step)" in labels, labels
    assert "wheelset_front H, 2 m mean, max 3.17 kN" in labels, labels
    front = [ln for ln in lines if ln.get_label().startswith("wheelset_front")]
    assert len({ln.get_color() for ln in front}) == 1 and {ln.get_linestyle() for ln in front} == {"-", "--"}
    (off,) = [t.get_text() for t in texts if "Prud'homme" in t.get_text()]
    assert "(on the 2 m mean) off scale: max 2 m mean 3.17 kN" in off, off  # the summary's, not the samples'



def test_the_limit_is_drawn_against_the_2m_mean(tmp_path, figures):
    from bogie_cosim.run.plots import plot_run

    # raw H reaches the limit, its 2 m mean (the quantity EN 14363 assesses) stays far below: no line
    _paper_csv(tmp_path / "results.csv", raw_kN=80.0, mean_kN=5.0)
    plot_run(tmp_path / "results.csv", tmp_path, PAPER)
    ((_, _, _, lines, texts),) = dict((n, a) for n, _, a in figures)["track_shift_force.png"]
    assert not _limit_lines(lines, 78.67) and any("off scale: max 2 m mean 3.17 kN" in t.get_text() for t in texts)
    figures.clear()
    _paper_csv(tmp_path / "results.csv", raw_kN=80.0, mean_kN=40.0)
    plot_run(tmp_path / "results.csv", tmp_path, {**PAPER, "track_shift_force_2m_max_kN": [40.5, 20.0]})
    ((_, _, _, lines, _),) = dict((n, a) for n, _, a in figures)["track_shift_force.png"]
    drawn = _limit_lines(lines, 78.67)
    assert len(drawn) == 2 and drawn[0].get_label() == "Prud'homme limit ±78.7 kN (on the 2 m mean)"


def test_fig6_legends_name_what_is_drawn_and_hide_no_curve(tmp_path, figures, monkeypatch):
    from bogie_cosim.run import plots
    from bogie_cosim.studies import fy_sweep

    monkeypatch.setattr(fy_sweep, "savefig", plots.savefig)  # the recording savefig of the fixture
    f = [1.0, 2.0, 3.0, 4.0]
    flex = [{"f_y_Hz": x, "H_front_kN": 10 + x, "H_rear_kN": 5 + x, "H_max_kN": 10 + x, "frame_y_mm": 2 + x,
             "frame_rel_track_mm": 3 + x, "frame_psi_mrad": 1 + x} for x in f]
    refs = {case: {"H_max_kN": v, "frame_y_mm": v, "frame_psi_mrad": v} for case, v in (("none", 20), ("rigid", 30))}
    fy_sweep._plot_fy(flex, refs, 2.5, tmp_path / "fig6.png", "Fig. 6")
    ((_, _, axes),) = figures
    for _, _, _, lines, _ in axes:
        labels = [ln.get_label() for ln in lines if not ln.get_label().startswith("_")]
        assert labels and not any(m in label for label in labels for m in ("_kN", "_mm", "_mrad", "(")), labels
        curves = [tuple(ln.get_ydata()) for ln in lines if ln.get_marker() == "o"]
        assert len(curves) == len(set(curves)), "a curve drawn over another"
    force_labels = [ln.get_label() for ln in axes[0][3]]
    assert force_labels[:4] == ["front axle", "rear axle", "no drive, larger axle", "rigid drive, larger axle"]


def test_critical_speed_legends_read_as_the_drive_settings():
    from bogie_cosim.studies import critical

    labels = list(critical.configs(quick=False))
    assert "f_y = 3 Hz, ξ_y = 0.3" in labels and "f_y = 2 Hz front, 3 Hz rear, ξ_y = 0.3" in labels
    assert not any(m in label for label in labels for m in ("xi", "/", ":")), labels  # ":" ends a claim's label


def _six_root_loci(tmp_path, scenarios, monkeypatch):
    """The root-locus figure of the paper's six configurations as laid out, before savefig's tight
    bounding box changes it."""
    from bogie_cosim.analysis import root_locus
    from bogie_cosim.cli import main

    kept = []
    monkeypatch.setattr(root_locus, "savefig", lambda fig, path: kept.append(fig) or path)
    six = ["config1_no_drive", "config2_rigid_drive", "config3_single_wheelset", "config4_flexible_fy3_xi1",
           "paper_bogie", "config6_flexible_fy4_xi03"]
    assert main(["rootlocus", *(str(scenarios / f"{n}.toml") for n in six), "--out", str(tmp_path),
                 "--points", "30"]) == 0
    (fig,) = kept
    return fig


def test_root_locus_labels_hide_no_branch(tmp_path, scenarios, monkeypatch):
    from bogie_cosim.analysis import root_locus

    fig = _six_root_loci(tmp_path, scenarios, monkeypatch)
    fig.canvas.draw()
    labelled = [(ax, ax.texts[0]) for ax in fig.axes if ax.texts]
    assert len(labelled) >= 5  # every configuration with a critical speed in the range
    for ax, note in labelled:
        points = np.asarray(ax.collections[0].get_offsets())  # every eigenvalue drawn
        assert root_locus.covered(ax, note, points) == 0, ax.get_title()  # the drive branches of panels 5-6 too


def test_root_locus_labels_are_placed_as_in_the_drawn_figure(tmp_path, scenarios, monkeypatch):
    """The labels are placed without drawing the figure first: each at the place that the figure, once
    drawn (its layout final, every label's offset anchored to its star), gives it."""
    from bogie_cosim.analysis import root_locus

    fig = _six_root_loci(tmp_path, scenarios, monkeypatch)
    labelled = [(ax, ax.texts[0]) for ax in fig.axes if ax.texts]
    placed = [(note.get_position(), note.get_ha(), note.get_va()) for _, note in labelled]
    assert len({p for p, _, _ in placed}) > 1  # the panels' labels are not all at the first place
    fig.canvas.draw()
    for ax, note in labelled:
        root_locus.place_clear(ax, note, np.asarray(ax.collections[0].get_offsets()))
    assert [(note.get_position(), note.get_ha(), note.get_va()) for _, note in labelled] == placed
