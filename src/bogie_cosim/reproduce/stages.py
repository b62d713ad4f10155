"""The stages of ``bogie-cosim reproduce``, in the paper's order, with their rough costs.

Costs are wall seconds of one stage on this 2-core machine (quick / full), measured
with the machine quiet, and scaled by the stage's measured ratio when the default coupling
steps changed (bench/bench_reproduce_schemes.py, docs/coupling.md "Speed"); the runner starts
the dearest first so that two workers finish together. The stages on the worn profile (pythonfmu
kind only) were timed at load 2.5–7 (docs/locomotive.md, "The locomotives on the worn profile").
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .stage import StageContext, StageOutput

#: The modules of this package that hold the stage functions (imported where a stage runs).
STAGE_MODULES = ("linear", "drive", "cosim")


@dataclass(frozen=True)
class StageFn:
    """A stage function named by its module of this package and its name, with leading arguments.

    The table of stages is all that the command line needs to list and check stage names: the stage
    modules (numpy, scipy, the studies behind them) are imported only where a stage runs.
    ``worn`` passes the worn-profile contact
    (:data:`~bogie_cosim.studies.loco_contact.WORN`) as ``contact``.
    """

    module: str
    name: str
    args: tuple[Any, ...] = ()
    worn: bool = False

    def __call__(self, ctx: StageContext) -> StageOutput:
        fn = getattr(importlib.import_module(f"{__package__}.{self.module}"), self.name)
        if not self.worn:
            return fn(*self.args, ctx)
        from ..studies.loco_contact import WORN

        return fn(*self.args, ctx, contact=WORN)


def _fn(module: str, name: str, *args: Any, worn: bool = False) -> StageFn:
    return StageFn(module, name, args, worn)


@dataclass(frozen=True)
class Stage:
    """A stage: its name (the directory), title, function and rough cost (s on this machine)."""

    name: str
    title: str
    fn: Callable[[StageContext], StageOutput]
    cost_quick: float
    cost_full: float
    full_only: bool = False


_ALL = [
    Stage("fig2", "Figs. 2 and 4: linear critical speed of the six configurations and against f_y",
          _fn("linear", "fig2"), 4, 8),
    Stage("fig3-5", "Figs. 3 and 5: root loci", _fn("linear", "fig3_5"), 3, 3),
    Stage("fig6", "Fig. 6: track shift force and frame displacement against f_y", _fn("cosim", "study", "fig6"),
          10, 95),
    Stage("fig7", "Fig. 7: the damping ratio ξ_y", _fn("cosim", "study", "fig7"), 11, 85),
    Stage("fig9", "Fig. 9: front/rear balance and the frame's yaw–lateral phase", _fn("cosim", "study", "fig9"),
          12, 27),
    Stage("fig11", "Fig. 11: the drive as a dynamic vibration absorber", _fn("drive", "fig11"), 2, 2),
    Stage("fig12", "Fig. 12: hunting frequency against speed and conicity", _fn("linear", "fig12"), 1, 1),
    Stage("fig13-15", "Figs. 13–15: different f_y at the front and rear drive", _fn("cosim", "study", "fig13-15"),
          26, 200),
    Stage("critical-speed", "Nonlinear critical speed (docs/model.md §10)", _fn("cosim", "study", "critical-speed"),
          20, 140),
    Stage("fig18-19", "Figs. 18 and 19: suspension frequency of drives A and B (eq. 12)",
          _fn("drive", "fig18_19"), 2, 2),
    Stage("s4-vcrit", "§4: linear critical speed with drives A and B against h and c_y",
          _fn("drive", "s4_vcrit"), 4, 4),
    Stage("s4-h", "§4: co-simulated track shift force against the swing-rod length h", _fn("drive", "s4_h"), 27, 75),
    Stage("s4-cy", "§4: co-simulated track shift force and drive displacement against c_y",
          _fn("drive", "s4_cy"), 13, 34),
    Stage("loco1-h", "§5, Figs. 21 and 22: locomotive 1 against h", _fn("cosim", "loco_h", "locomotive1"),
          16, 170, full_only=True),
    Stage("loco1-h-worn", "§5, Figs. 21 and 22: locomotive 1 against h on the worn profile",
          _fn("cosim", "loco_h", "locomotive1", worn=True), 120, 120, full_only=True),
    Stage("loco2-h", "§5, Figs. 24 and 25: locomotive 2 against h", _fn("cosim", "loco_h", "locomotive2"),
          19, 170, full_only=True),
    Stage("loco2-h-worn", "§5, Figs. 24 and 25: locomotive 2 against h on the worn profile",
          _fn("cosim", "loco_h", "locomotive2", worn=True), 125, 125, full_only=True),
    Stage("loco-cy", "§5, Figs. 23 and 26: both locomotives against c_y", _fn("cosim", "loco_cy"),
          21, 65, full_only=True),
    Stage("loco-critical", "§5, Fig. 27: nonlinear critical speed of both locomotives against h",
          _fn("cosim", "loco_critical"), 62, 120, full_only=True),
    Stage("loco-critical-worn", "§5, Fig. 27: nonlinear critical speed of both locomotives against h on the worn "
                                "profile", _fn("cosim", "loco_critical", worn=True), 135, 135, full_only=True),
]

#: name -> stage, in the paper's order.
STAGES: dict[str, Stage] = {s.name: s for s in _ALL}


def select(names: list[str] | None, quick: bool) -> list[str]:
    """The stages to run: ``names`` (validated; 'all' and 'loco' expand), or the default of the mode
    (every stage; the quick run leaves out the locomotive stages)."""
    if not names:
        return [n for n, s in STAGES.items() if not (quick and s.full_only)]
    out: list[str] = []
    for name in names:
        group = {"all": list(STAGES), "loco": [n for n, s in STAGES.items() if s.full_only]}.get(name, [name])
        for n in group:
            if n not in STAGES:
                raise ValueError(f"--stages {name}: unknown stage; expected one of {', '.join(STAGES)}, "
                                 "'loco' or 'all'")
            if n not in out:
                out.append(n)
    return [n for n in STAGES if n in out]


def preload(names: list[str]) -> None:
    """Import the modules of these stages' functions: a process that forks the stage workers imports them
    once for all of its workers."""
    modules = [s.fn.module for s in (STAGES[n] for n in names) if isinstance(s.fn, StageFn)]
    for module in dict.fromkeys(modules):
        importlib.import_module(f"{__package__}.{module}")
