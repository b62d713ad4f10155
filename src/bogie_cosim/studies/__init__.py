"""The paper's studies as small library functions over scenarios (co-simulated, run serially).

Each study takes :class:`~bogie_cosim.studies.common.StudyOptions`, writes
``<name>.csv`` (and ``<name>_runs.csv`` with every run), ``<name>.png`` and
``<name>_claims.json`` (the paper's claim, our number, the criterion and whether
it holds) into the output directory, and returns its claims.
"""

from __future__ import annotations

from collections.abc import Callable

from . import conicity, critical, fy_sweep
from .common import Claim, StudyOptions, claims_table

#: Study name -> function.
STUDIES: dict[str, Callable[[StudyOptions], list[Claim]]] = {
    "fig6": fy_sweep.fig6,
    "fig7": fy_sweep.fig7,
    "fig9": fy_sweep.fig9,
    "fig13-15": conicity.run,
    "critical-speed": critical.run,
}

__all__ = ["STUDIES", "Claim", "StudyOptions", "claims_table"]
