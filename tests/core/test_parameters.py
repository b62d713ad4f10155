"""Parameter objects: Table 1 defaults and validation that names the bad field."""

import math

import pytest

from bogie_core.errors import ParameterError, SpeedError
from bogie_core.parameters import BogieParams, ModalDrive, PhysicalDrive, check_speed


def test_defaults_are_table_1_in_si_with_half_distances():
    p = BogieParams()
    assert (p.m_w, p.I_w, p.m_f, p.I_f) == (3085.0, 2024.0, 7186.0, 9751.0)
    assert (p.k_px, p.k_py, p.k_sx, p.k_sy) == (40e6, 6e6, 0.8e6, 0.8e6)
    assert (p.c_sx, p.c_sy) == (1.0e6, 60e3)
    assert 2 * p.b == 2.5 and 2 * p.l_0 == pytest.approx(1.493) and 2 * p.l_1 == 2 * p.l_2 == 2.2
    assert (p.r_0, p.lambda_e, p.f_xi, p.f_eta) == (0.625, 0.15, 8.624e6, 8.144e6)
    assert (p.k_gy, p.k_gpsi, p.k_r, p.delta) == (41.4e3, -23e3, 50e6, 0.008)
    # docs/model.md §2: P_0 consistent with k_gy = P_0 λ_e / l_0 to within the rounding of Table 1
    assert p.P_0 * p.lambda_e / p.l_0 == pytest.approx(p.k_gy, rel=0.01)


@pytest.mark.parametrize("field,value,fragment", [
    ("m_w", 0.0, "> 0"), ("I_f", -1.0, "> 0"), ("k_py", -5.0, "> 0"), ("c_sy", -1.0, ">= 0"),
    ("m_f", math.nan, "finite"), ("k_px", math.inf, "finite"), ("lambda_e", "0.15", "number"),
])
def test_bad_bogie_field_is_named(field, value, fragment):
    with pytest.raises(ParameterError) as err:
        BogieParams(**{field: value})
    assert err.value.field == field
    assert fragment in str(err.value) and field in str(err.value)


def test_negative_gravitational_angular_stiffness_is_allowed():
    assert BogieParams(k_gpsi=-1e5).k_gpsi == -1e5


@pytest.mark.parametrize("cls,field,value", [
    (ModalDrive, "f_y", 0.0), (ModalDrive, "m_d", -1.0), (ModalDrive, "xi_y", -0.1),
    (PhysicalDrive, "h", -0.1), (PhysicalDrive, "k_j", 0.0), (PhysicalDrive, "sigma", 2),
])
def test_bad_drive_field_is_named(cls, field, value):
    with pytest.raises(ParameterError) as err:
        cls(**{field: value})
    assert err.value.field == field


def test_modal_drive_follows_eq_4():
    d = ModalDrive(f_y=3.0, xi_y=0.3, m_d=1765.0, I_d=1019.0)
    w = 2 * math.pi * 3.0
    assert d.k_y == pytest.approx(w**2 * 1765.0, rel=1e-14)
    assert d.c_y == pytest.approx(2 * 0.3 * 1765.0 * w, rel=1e-14)
    assert d.k_psi == pytest.approx(w**2 * 1019.0, rel=1e-14)
    assert d.c_psi == pytest.approx(2 * 0.3 * 1019.0 * w, rel=1e-14)


@pytest.mark.parametrize("v", [0.5, 0.0, -3.0, math.nan])
def test_speed_below_minimum_is_refused(v):
    with pytest.raises(SpeedError) as err:
        check_speed(v)
    assert err.value.field == "v"
    assert isinstance(err.value, ValueError)
