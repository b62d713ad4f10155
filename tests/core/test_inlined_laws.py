"""The fast paths that inline the wheel–rail contact law agree with the law itself (contact.py).

The block stepper (partition.py) writes the flange spring of a contact region into the linear
system and classifies the regions with the flange's activity condition; the wheelset unit
(units.py) writes the creep, gravity and flange forces as output rows. Each is checked here
against :class:`bogie_core.contact.ContactLaw` on states in and out of flange contact, with
and without flange damping c_r.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from bogie_core.contact import ContactLaw
from bogie_core.parameters import BogieParams
from bogie_core.units import WheelsetUnit

V = 50.0  # m/s
Y_R = (-0.012, -0.0085, -0.004, 0.0, 0.004, 0.0081, 0.0095, 0.012)  # m; delta = 8 mm
YD_R = (-0.4, -0.01, 0.0, 0.01, 0.4)  # m/s
C_R = (0.0, 2e5, 5e6)  # N s/m: none, some, enough to make a closing contact pull (the law then gives 0)


def _unit(c_r: float) -> WheelsetUnit:
    p = BogieParams(c_r=c_r)
    return WheelsetUnit(p, p.b)


@pytest.mark.parametrize("c_r", C_R)
def test_region_classification_is_where_the_flange_law_acts(c_r):
    unit = _unit(c_r)
    law = unit.law
    for y_r, yd_r in itertools.product(Y_R, YD_R):
        force = law.flange(y_r, yd_r)
        expected = 0 if force == 0.0 else (1 if force < 0.0 else -1)  # the flange pushes back
        assert unit.stepper._classify([y_r, yd_r]) == (expected,), (y_r, yd_r, force)


@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize("c_r", C_R)
def test_region_system_adds_the_flange_law_of_the_region(c_r, side):
    """The region's K, C, K_in, C_in, b differ from the free region by the affine flange force
    F(y_r, ẏ_r) = -k_r (y_r - side δ) - c_r ẏ_r on the wheelset (y_r = y - y_rail)."""
    unit = _unit(c_r)
    law: ContactLaw = unit.law
    st = unit.stepper
    (iy, ir, _), = st._contacts
    free = st._region_system((0,), V)
    contact = st._region_system((side,), V)
    dK, dC, dK_in, dC_in, db = (c - f for c, f in zip(contact, free))
    # the law's affine coefficients, from the law (deep in contact, where it is affine)
    y0, yd0, e = side * (law.delta + 0.003), 0.0, 1e-5
    dF_dy = (law.flange(y0 + e, yd0) - law.flange(y0 - e, yd0)) / (2 * e)
    dF_dyd = (law.flange(y0, yd0 + e) - law.flange(y0, yd0 - e)) / (2 * e)
    F_at_zero = law.flange(y0, yd0) - dF_dy * y0  # the affine force extrapolated to y_r = ẏ_r = 0
    assert law.flange(y0, yd0) != 0.0
    # force on the wheelset: -(dK q + dK_in x + dC q' + dC_in x') + db, with y_r = q[iy] - x[ir]
    assert dK[iy, iy] == pytest.approx(-dF_dy, rel=1e-9)
    assert dK_in[iy, ir] == pytest.approx(dF_dy, rel=1e-9)
    assert dC[iy, iy] == pytest.approx(-dF_dyd, rel=1e-9, abs=1e-6)
    assert dC_in[iy, ir] == pytest.approx(dF_dyd, rel=1e-9, abs=1e-6)
    assert db[iy] == pytest.approx(F_at_zero, rel=1e-9)
    for d, (i, j) in ((dK, (iy, iy)), (dC, (iy, iy)), (dK_in, (iy, ir)), (dC_in, (iy, ir))):
        rest = d.copy()
        rest[i, j] = 0.0
        assert not rest.any()  # nothing else changes with the region
    assert np.count_nonzero(db) == 1


@pytest.mark.parametrize("c_r", C_R)
def test_wheelset_force_outputs_are_the_contact_law(c_r):
    """F_flange, F_creep, M_creep, F_gravity, M_gravity and H of the WheelRail unit at the state it starts from."""
    for (y, yd), (psi, psid) in itertools.product(itertools.product(Y_R, YD_R), [(0.0, 0.0), (2e-3, -0.05)]):
        unit = _unit(c_r)
        law = unit.law
        unit.initial_state(y, psi, yd, psid)
        out = dict(zip(unit.OUTPUTS, unit.start([V] + [0.0] * 8)))  # ideal track, frame at rest: y_r = y
        F_c, M_c = law.creep(y, yd, psi, psid, V)
        F_g, M_g = law.gravity(y, psi)
        expected = {"F_flange": law.flange(y, yd), "F_creep": F_c, "M_creep": M_c, "F_gravity": F_g,
                    "M_gravity": M_g, "H": law.track_shift_force(y, yd, psi, psid, V)}
        for name, value in expected.items():
            assert out[name] == pytest.approx(value, rel=1e-9, abs=1e-6), (name, y, yd, psi, psid)
