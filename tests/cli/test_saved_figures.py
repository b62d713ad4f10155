"""A PNG saved through output.files.savefig is the one matplotlib's ``bbox_inches="tight"`` gives, byte for
byte, although its tight box is computed without matplotlib's extra layout pass and its plain texts'
extents are laid out once per process and font settings."""

from __future__ import annotations

import numpy as np
import pytest

from bogie_cosim.output import text_extents
from bogie_cosim.output.figures import PNG_DPI, plot_setup, tight_bbox
from bogie_cosim.output.files import savefig


def _legend_outside(plt, layout=None):
    """Stacked panels with legends right of the axes (beyond the figure's edge) and a suptitle."""
    fig, axes = plt.subplots(2, 1, figsize=(10, 6.4), sharex=True, layout=layout)
    t = np.linspace(0.0, 3.0, 3001)
    for j, ax in enumerate(axes):
        ax.plot(t, np.sin(7 * t + j) * 1e-3, lw=1, label=f"wheelset_{j + 1}")
        ax.plot(t, np.cos(3 * t) * 2e-3, ls="--", label="frame (rel. to it)")
        ax.set_ylabel("lateral y, mm")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    axes[-1].set_xlabel("time t, s")
    fig.suptitle("Lateral displacements — paper_bogie: 200 km/h, λe = 0.2", fontsize=10)
    return fig


def _text_left_of_the_figure(plt, layout=None):
    """A table-like axes whose texts start left of the figure (the crop grows beyond it)."""
    fig, ax = plt.subplots(figsize=(8, 3.6), layout=layout)
    ax.axis("off")
    for k in range(5):
        ax.text(-0.3, 1 - 0.2 * k, f"configuration {k}: v_crit = {180 + 7.3 * k:.1f} km/h", fontsize=9)
    return fig


def _log_axes_with_mathtext(plt, layout=None):
    """Three panels, one logarithmic, markers, mathtext labels."""
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), layout=layout)
    f = np.geomspace(0.5, 20.0, 40)
    for k, ax in enumerate(axes):
        ax.plot(f, 1.0 / (1.0 + (f / (2.0 + k)) ** 2), "o-", ms=3, label=rf"$\xi_y = {0.1 * (k + 1):.1f}$")
        ax.set_xscale("log" if k == 1 else "linear")
        ax.set_xlabel(r"$f_y$, Hz")
        ax.set_ylabel(r"$|H| / H_{\max}$")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    return fig


BUILDERS = [_legend_outside, _text_left_of_the_figure, _log_axes_with_mathtext]


@pytest.mark.parametrize("build", BUILDERS, ids=lambda b: b.__name__.strip("_"))
def test_saved_png_equals_matplotlibs_tight_png(tmp_path, build):
    plt = plot_setup()
    reference = build(plt)
    reference.savefig(tmp_path / "reference.png", dpi=PNG_DPI, bbox_inches="tight")
    plt.close(reference)
    fig = build(plt)
    assert tight_bbox(fig) is not None  # the faster path is the one under test
    savefig(fig, tmp_path / "saved.png")
    assert (tmp_path / "saved.png").read_bytes() == (tmp_path / "reference.png").read_bytes()


def test_the_tight_box_leaves_the_figure_as_it_was():
    plt = plot_setup()
    fig = _legend_outside(plt)
    dpi, size = fig.dpi, tuple(fig.get_size_inches())
    box = tight_bbox(fig)
    assert (fig.dpi, tuple(fig.get_size_inches())) == (dpi, size)
    assert box.x1 > size[0]  # the legends beyond the figure's right edge are inside the box
    plt.close(fig)


def test_a_figure_with_a_layout_engine_is_saved_as_matplotlib_saves_it(tmp_path):
    plt = plot_setup()
    reference = _log_axes_with_mathtext(plt, layout="constrained")
    reference.savefig(tmp_path / "reference.png", dpi=PNG_DPI, bbox_inches="tight")
    plt.close(reference)
    fig = _log_axes_with_mathtext(plt, layout="constrained")
    assert tight_bbox(fig) is None  # its layout runs at the draw: matplotlib's own "tight" pass
    savefig(fig, tmp_path / "saved.png")
    assert (tmp_path / "saved.png").read_bytes() == (tmp_path / "reference.png").read_bytes()


def test_a_figure_without_a_renderer_of_its_own_is_saved_as_matplotlib_saves_it(tmp_path):
    from matplotlib.figure import Figure

    def build():
        fig = Figure(figsize=(6, 4))  # not made by pyplot: a base canvas, no renderer
        ax = fig.add_subplot()
        ax.plot([0.0, 1.0, 2.0], [1.0, -1.0, 0.5], label="a line")
        ax.legend()
        return fig

    build().savefig(tmp_path / "reference.png", dpi=PNG_DPI, bbox_inches="tight")
    fig = build()
    assert tight_bbox(fig) is None
    savefig(fig, tmp_path / "saved.png")
    assert (tmp_path / "saved.png").read_bytes() == (tmp_path / "reference.png").read_bytes()


def _freetype_extents(monkeypatch) -> list[str]:
    """The plain texts whose extents matplotlib's Agg renderer lays out with FreeType from now on."""
    from matplotlib.backends.backend_agg import RendererAgg

    measured = []
    real = RendererAgg.get_text_width_height_descent

    def measure(self, s, prop, ismath):
        if not ismath:
            measured.append(s)
        return real(self, s, prop, ismath)

    monkeypatch.setattr(RendererAgg, "get_text_width_height_descent", measure)
    return measured


def test_a_text_is_laid_out_once_for_the_tight_box_the_draw_and_the_next_figure(tmp_path, monkeypatch):
    plt = plot_setup()
    reference = _legend_outside(plt)
    reference.savefig(tmp_path / "reference.png", dpi=PNG_DPI, bbox_inches="tight")
    plt.close(reference)
    text_extents.shared_extents().clear()  # as a process starts
    measured = _freetype_extents(monkeypatch)
    savefig(_legend_outside(plt), tmp_path / "first.png")
    assert measured and len(measured) == len(set(measured))  # each text once, for the box and the draw
    measured.clear()
    savefig(_legend_outside(plt), tmp_path / "second.png")  # the same texts: all measured already
    assert measured == []
    for name in ("first.png", "second.png"):
        assert (tmp_path / name).read_bytes() == (tmp_path / "reference.png").read_bytes(), name


def test_text_extents_measured_with_other_font_settings_are_not_reused(tmp_path):
    import matplotlib

    plt = plot_setup()
    savefig(_legend_outside(plt), tmp_path / "default.png")  # the texts measured with the defaults
    with matplotlib.rc_context({"font.sans-serif": ["DejaVu Serif"]}):  # the same font properties, another font
        reference = _legend_outside(plt)
        reference.savefig(tmp_path / "reference.png", dpi=PNG_DPI, bbox_inches="tight")
        plt.close(reference)
        savefig(_legend_outside(plt), tmp_path / "saved.png")
    assert (tmp_path / "saved.png").read_bytes() == (tmp_path / "reference.png").read_bytes()
    assert (tmp_path / "saved.png").read_bytes() != (tmp_path / "default.png").read_bytes()
