"""Optional creep saturation (docs/model.md §3, not default): Shen, Hedrick & Elkins (1983).

The linear Kalker creep forces of a wheel are scaled down when their resultant
approaches the friction limit μN: with β = |F_lin| / (μN),

    |F| = μN (β − β²/3 + β³/27)   for β ≤ 3,    |F| = μN   for β > 3,

so the scale factor is κ = 1 − β/3 + β²/27 (β ≤ 3) or 1/β. Each wheel of the
wheelset carries half of the lateral creep force F and a longitudinal force
±M/(2 l_0) (no spin, docs/model.md §3), so both wheels have the same resultant
and the same κ, which scales F and M alike. N is the static wheel load P_0/2
(no load transfer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ParameterError

#: Names of the creep laws: the linear default and the saturated one.
CREEP_MODELS = ("linear", "shen-hedrick-elkins")
#: Default friction coefficient (assumption: dry rail).
MU = 0.3


@dataclass(frozen=True)
class CreepSaturation:
    """Shen–Hedrick–Elkins saturation with friction coefficient ``mu`` and wheel load ``wheel_load`` (N)."""

    mu: float
    wheel_load: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.mu) and self.mu > 0):
            raise ParameterError("mu", self.mu, "a friction coefficient > 0")
        if not (math.isfinite(self.wheel_load) and self.wheel_load > 0):
            raise ParameterError("P_0", 2 * self.wheel_load, "an axle load > 0 N")

    def factor(self, F: float, M: float, l_0: float) -> float:
        """Scale factor κ ∈ (0, 1] of the linear creep force F (N) and moment M (N m) of a wheelset."""
        beta = math.hypot(0.5 * F, 0.5 * M / l_0) / (self.mu * self.wheel_load)
        return 1.0 - beta / 3.0 + beta * beta / 27.0 if beta <= 3.0 else 1.0 / beta

    def correction(self, F: float, M: float, l_0: float) -> tuple[float, float]:
        """(ΔF, ΔM) to add to the linear creep force and moment to saturate them."""
        k = self.factor(F, M, l_0) - 1.0
        return k * F, k * M


def creep_law(model: str, mu: float = MU, P_0: float = 206.0e3) -> CreepSaturation | None:
    """The saturation of creep model ``model`` ("linear": None), axle load P_0 (N)."""
    if model == "linear":
        return None
    if model == "shen-hedrick-elkins":
        return CreepSaturation(mu, 0.5 * P_0)
    raise ParameterError("creep_model", model, " or ".join(repr(m) for m in CREEP_MODELS))
