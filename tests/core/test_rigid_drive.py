"""The non-elastic connection h = 0: the drive lumped into the frame is the limit h → 0 of the
flexibly suspended drive (configuration 2 style, docs/model.md §5b/§6)."""

from dataclasses import replace

import numpy as np
import pytest

from bogie_core.bogie import CONFIGURATIONS, bogie_model, rigid_frame
from bogie_core.linear import critical_speed, eigenvalues
from bogie_core.parameters import DRIVE_PRESETS, BogieParams, ModalDrive

P = BogieParams()


def _low_eigenvalues(model, v, f_max_hz=15.0):
    lam = eigenvalues(model, v)
    lam = lam[(np.abs(lam.imag) < 2 * np.pi * f_max_hz) & (lam.imag >= 0)]
    return np.sort_complex(lam)


@pytest.mark.parametrize("name", sorted(DRIVE_PRESETS))
def test_h0_is_the_limit_of_short_swing_rods(name):
    """A drive on 10 µm swing rods with a stiff joint moves with the frame: same critical speed
    and the same low eigenvalues as the lumped h = 0 model (whose centre of mass moves)."""
    rigid = replace(DRIVE_PRESETS[name], h=0.0)
    short = replace(DRIVE_PRESETS[name], h=1e-5, k_j=1e10)
    m0, m1 = bogie_model(P, "flexible", rigid, rigid), bogie_model(P, "flexible", short, short)
    assert m0.n == 6 and m1.n == 10
    assert m0.body("frame").x != 0.0  # σ = +1 on both axles: the drives' centres are not symmetric
    v0, v1 = critical_speed(m0, 150.0).speed, critical_speed(m1, 150.0).speed
    assert v0 == pytest.approx(v1, rel=1e-3)
    np.testing.assert_allclose(_low_eigenvalues(m0, 40.0), _low_eigenvalues(m1, 40.0), rtol=1e-3)


def test_rigid_frame_of_symmetric_modal_drives_is_configuration_2():
    d = ModalDrive()
    r = rigid_frame(P.m_f, P.I_f, [(d, P.b), (d, -P.b)])
    assert r.x_cm == 0.0
    assert r.mass == P.m_f + 2 * d.m_d
    assert r.inertia == pytest.approx(P.I_f + 2 * (d.I_d + d.m_d * P.b**2))
    c = CONFIGURATIONS[2]
    frame = bogie_model(P, c.case).body("frame")
    assert (frame.x, frame.mass, frame.inertia) == (0.0, r.mass, pytest.approx(r.inertia))


def test_rigid_case_with_physical_drives_keeps_the_coupling():
    """case 'rigid' fixes any drive to the frame; a physical drive's hollow shaft then joins frame and wheelset."""
    a = DRIVE_PRESETS["A"]
    m_rigid = bogie_model(P, "rigid", a, a)
    m_h0 = bogie_model(P, "flexible", replace(a, h=0.0), replace(a, h=0.0))
    np.testing.assert_allclose(m_rigid.K, m_h0.K)
    np.testing.assert_allclose(m_rigid.M, m_h0.M)
    no_kc = bogie_model(P, "rigid", replace(a, k_c=0.0), replace(a, k_c=0.0))
    assert not np.allclose(no_kc.K, m_rigid.K)


#: Every assembled matrix of a Model (mass, stiffness, damping, their input parts, force inputs).
MATRICES = ("M", "K", "K_in", "C0", "C0_in", "C1", "C1_in", "B_force")


@pytest.mark.parametrize("drive", [DRIVE_PRESETS["A"], replace(DRIVE_PRESETS["A"], h=0.0), DRIVE_PRESETS["B"]],
                         ids=["A", "A-h0", "B"])
def test_no_drive_case_ignores_physical_drives(drive):
    """Case 'none' (no drive units, docs/model.md §6 configuration 1) is the same model whatever drives are passed."""
    with_drives, without = bogie_model(P, "none", drive, drive), bogie_model(P, "none")
    assert (with_drives.bodies, with_drives.elements, with_drives.prescribed, with_drives.forces) == (
        without.bodies, without.elements, without.prescribed, without.forces)
    for name in MATRICES:
        np.testing.assert_array_equal(getattr(with_drives, name), getattr(without, name), err_msg=name)
