"""Physical bounds of the model's validity: beyond them a state is a divergence, not a result.

The model is linear in small angles and has no bump stops besides the flange,
so a state far outside these bounds means the run has diverged (or derailed)
and its numbers must not be reported as a result. The FMUs refuse such a step
with fmi2Discard (docs/reliability.md):

* a wheelset whose displacement relative to the rail exceeds the flange
  clearance plus the flange height has climbed the rail (derailed);
* any body whose lateral displacement exceeds :data:`Y_MAX` or whose yaw
  exceeds :data:`PSI_MAX` is beyond any travel the suspension allows on
  straight track, and beyond the small-angle assumption of MODEL.md §1.
"""

from __future__ import annotations

from typing import Any

#: Flange height of a standard wheel profile (S1002: 28 mm), rounded up, m.
FLANGE_HEIGHT = 0.03
#: Largest lateral displacement of any body accepted as physical, m.
Y_MAX = 0.1
#: Largest yaw angle of any body accepted as physical (small-angle model), rad.
PSI_MAX = 0.1


def state_violation(unit: Any) -> str | None:
    """Why the unit's current state is outside the physical bounds, or None.

    ``unit`` is a :mod:`bogie_core.units` unit: ``unit.model.bodies`` are its
    bodies, ``unit.z`` = [y_0, ψ_0, y_1, ψ_1, ..., velocities]. A wheelset unit
    (it has ``law`` and the track alignment at its axle) is also checked
    against derailment.
    """
    n = unit.model.n
    q = unit.z[:n].tolist()
    for k, body in enumerate(unit.model.bodies):
        y, psi = q[2 * k], q[2 * k + 1]
        if not -Y_MAX <= y <= Y_MAX:  # also catches NaN
            return f"{body.name}: |y| = {abs(y):.4g} m exceeds the bound {Y_MAX:g} m"
        if not -PSI_MAX <= psi <= PSI_MAX:
            return f"{body.name}: |psi| = {abs(psi):.4g} rad exceeds the bound {PSI_MAX:g} rad"
    law = getattr(unit, "law", None)
    if law is not None and n:
        y_r = q[0] - unit._track_now[0]
        limit = law.delta + FLANGE_HEIGHT
        if not -limit <= y_r <= limit:
            return (f"wheelset derailed: |y - y_track| = {abs(y_r) * 1e3:.4g} mm exceeds flange clearance "
                    f"+ flange height = {limit * 1e3:.4g} mm")
    return None
