"""An Agg canvas whose renderers share the extents of plain text, for :func:`~.files.savefig`.

A figure saved with its tight box (:func:`~.figures.tight_bbox`) lays out every text twice: once
for the box, once for the draw, each time on a new renderer, and matplotlib keeps a text's extent
per renderer. The renderers of this canvas look it up in one table of the process instead, so the
draw, and every later figure with the same tick labels, does not lay the text out with FreeType
again. A plain text's extent depends only on the text, its font properties, the resolution and
the font and text settings (``font.*``, ``text.*`` of rcParams), which make the table's key, so
the PNG is the one matplotlib's own renderer gives, byte for byte. Mathtext and TeX keep
matplotlib's own caches.
"""

from __future__ import annotations

from typing import Any

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg, RendererAgg

#: Entries of the table before it is emptied (a figure has a few hundred texts).
MAX_EXTENTS = 20_000

#: The settings the table was filled with, and the table: (text, font properties, dpi) ->
#: (width, height, descent) in pixels.
_TABLE: dict[str, Any] = {"settings": None, "extents": {}}


def _settings() -> tuple:
    """The rcParams a text's extent depends on besides its font properties (font lookup, hinting)."""
    params = matplotlib.rcParams
    return tuple((k, params[k]) for k in sorted(params) if k.startswith(("font.", "text.")))


def shared_extents() -> dict[tuple, tuple[float, float, float]]:
    """The process's table of text extents for the current settings (emptied when they changed)."""
    settings = _settings()
    if _TABLE["settings"] != settings or len(_TABLE["extents"]) > MAX_EXTENTS:
        _TABLE.update(settings=settings, extents={})
    return _TABLE["extents"]


class SharedExtentsRenderer(RendererAgg):
    """:class:`RendererAgg` that takes a plain text's extent from ``extents`` when it was measured."""

    def __init__(self, width: float, height: float, dpi: float,
                 extents: dict[tuple, tuple[float, float, float]]) -> None:
        super().__init__(width, height, dpi)
        self.extents = extents

    def get_text_width_height_descent(self, s: str, prop: Any, ismath: Any) -> tuple[float, float, float]:
        if ismath:  # mathtext and TeX: matplotlib's caches, keyed on their own settings
            return super().get_text_width_height_descent(s, prop, ismath)
        key = (s, prop.copy(), self.dpi)  # a copy: font properties are mutable
        extent = self.extents.get(key)
        if extent is None:
            extent = self.extents[key] = super().get_text_width_height_descent(s, prop, ismath)
        return extent


class SharedExtentsCanvas(FigureCanvasAgg):
    """:class:`FigureCanvasAgg` (made for one save of a figure) whose renderers are
    :class:`SharedExtentsRenderer` on the table of :func:`shared_extents`."""

    def __init__(self, figure: Any) -> None:
        super().__init__(figure)
        self._extents = shared_extents()
        self._renderer_key: tuple | None = None

    def get_renderer(self) -> SharedExtentsRenderer:
        """The renderer for the figure's size and resolution (kept while they stay the same), as
        :meth:`FigureCanvasAgg.get_renderer`."""
        w, h = self.get_width_height(physical=True)
        key = (w, h, self.figure.dpi)
        if self._renderer_key != key:
            self.renderer = SharedExtentsRenderer(w, h, self.figure.dpi, self._extents)
            self._renderer_key = key
        return self.renderer
