"""``bogie-cosim reproduce``: the paper's analysis regenerated in our model, as one report.

Each stage (:mod:`.stages`) calls the existing commands and study functions, writes its
PNG and CSV files into ``<DIR>/<stage>/`` and tests the paper's claims against the
numbers (:class:`~bogie_cosim.studies.common.Claim`); :func:`~.run_stages.reproduce` runs the stages on local
worker processes and writes ``report.html``, ``claims.json`` and ``reproduce.json``.

The names below are imported when first used: the table of stages (:mod:`.stages`) loads without
numpy, the studies or matplotlib, so that the command line lists and checks stage names at once.
"""

from __future__ import annotations

import importlib
from typing import Any

#: exported name -> the module of this package that defines it.
_EXPORTS = {"STAGES": "stages", "select": "stages", "reproduce": "run_stages", "StageContext": "stage",
            "StageOutput": "stage", "Claim": "stage"}

__all__ = ["STAGES", "Claim", "StageContext", "StageOutput", "reproduce", "select"]


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
