"""Physical bounds of the model's validity: beyond them a state is a divergence, not a result.

The model is linear in small angles and has no bump stops besides the flange,
so a state far outside these bounds means the run has diverged (or derailed)
and its numbers must not be reported as a result. The FMUs refuse such a step
with fmi2Discard, and an initial state beyond them with fmi2Error
(docs/reliability.md):

* any body whose lateral displacement exceeds :data:`Y_MAX` or whose yaw
  exceeds :data:`PSI_MAX` is beyond any travel the suspension allows on
  straight track, and beyond the small-angle assumption of docs/model.md §1;
* a wheelset whose displacement relative to the rail exceeds the flange
  clearance plus the flange height has climbed the rail (derailed).
"""

from __future__ import annotations

#: Flange height of a standard wheel profile (S1002: 28 mm), rounded up, m.
FLANGE_HEIGHT = 0.03
#: Largest lateral displacement of any body accepted as physical, m.
Y_MAX = 0.1
#: Largest yaw angle of any body accepted as physical (small-angle model), rad.
PSI_MAX = 0.1


def body_violation(y: float, psi: float) -> str | None:
    """Why a body at lateral displacement y (m) and yaw psi (rad) is out of bounds, or None (NaN is)."""
    if not -Y_MAX <= y <= Y_MAX:
        return f"|y| = {abs(y):.4g} m exceeds the bound {Y_MAX:g} m"
    if not -PSI_MAX <= psi <= PSI_MAX:
        return f"|psi| = {abs(psi):.4g} rad exceeds the bound {PSI_MAX:g} rad"
    return None


def derailment(y_r: float, delta: float) -> str | None:
    """Why a wheelset at y_r = y - y_track (m) with flange clearance delta (m) has derailed, or None."""
    limit = delta + FLANGE_HEIGHT
    if not -limit <= y_r <= limit:
        return (f"wheelset derailed: |y - y_track| = {abs(y_r) * 1e3:.4g} mm exceeds flange clearance "
                f"+ flange height = {limit * 1e3:.4g} mm")
    return None
