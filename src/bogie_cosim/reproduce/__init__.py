"""``bogie-cosim reproduce``: the paper's analysis regenerated in our model, as one report.

Each stage (:mod:`.stages`) calls the existing commands and study functions, writes its
PNG and CSV files into ``<DIR>/<stage>/`` and tests the paper's claims against the
numbers (:class:`~.stage.Verdict`); :func:`~.runner.reproduce` runs the stages on local
worker processes and writes ``report.html``, ``claims.json`` and ``reproduce.json``.
"""

from .runner import reproduce
from .stage import StageContext, StageOutput, Verdict
from .stages import STAGES, select

__all__ = ["STAGES", "StageContext", "StageOutput", "Verdict", "reproduce", "select"]
