"""Eq. (12) against independent evaluations: the 1-DOF eq. (11) written out by hand, and the
eigenvalues of the drive-only model (the FMU's elements, frame and wheelset fixed) as k_j → ∞."""

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from bogie_core.bogie import drive_elements
from bogie_core.drive_frequency import (
    drive_natural_frequencies,
    suspension_damping_ratio,
    suspension_frequency,
    suspension_frequency_approx,
)
from bogie_core.multibody import Body, Model
from bogie_core.parameters import DRIVE_PRESETS, G

HEIGHTS = (0.05, 0.1, 0.2, 0.3, 0.47)


def _drive_model(d):
    bodies, elements = drive_elements(d, "unit", 0.0)
    return Model(bodies, elements, prescribed=[Body("frame", 0.0, 1, 1), Body("wheelset_unit", 0.0, 1, 1)])


@pytest.mark.parametrize("name", sorted(DRIVE_PRESETS))
@pytest.mark.parametrize("h", HEIGHTS)
@pytest.mark.parametrize("k_c", [0.0, 0.34e6])
def test_eq12_is_the_pivoted_drive_eigenfrequency(name, h, k_c):
    """With a near-rigid joint the drive-only model's swing mode is eq. (12) to 1e-6."""
    d = replace(DRIVE_PRESETS[name], h=h, k_c=k_c, k_j=1e13)
    f_low = drive_natural_frequencies(d)[0]
    assert f_low == pytest.approx(suspension_frequency(d), rel=1e-6)


@pytest.mark.parametrize("name", sorted(DRIVE_PRESETS))
def test_eq12_matches_eq11_written_out(name):
    """Eq. (11) coefficients typed from the paper, i_k = l_k / l."""
    d = replace(DRIVE_PRESETS[name], h=0.1)
    i2, i3 = d.l_2 / d.l, d.l_3 / d.l
    k = d.m_d * 9.81 * i2 * d.h + d.k_c * i3**2 * d.h**2
    m = d.m_d * i2**2 * d.h**2 + d.I_d * d.h**2 / d.l**2
    assert suspension_frequency(d) == pytest.approx(math.sqrt(k / m) / (2 * math.pi), rel=1e-12)
    assert G == 9.81


@pytest.mark.parametrize("name", sorted(DRIVE_PRESETS))
def test_finite_joint_lowers_the_frequency_and_converges(name):
    """Rayleigh: a softer joint can only lower the swing frequency; k_j → ∞ recovers eq. (12)."""
    d = DRIVE_PRESETS[name]
    f = [drive_natural_frequencies(replace(d, k_j=k))[0] for k in (1e6, 1e7, 1e8, 1e10)]
    f12 = suspension_frequency(d)
    assert f[0] < f[1] < f[2] < f[3] < f12 * (1 + 1e-9)
    assert abs(f[3] - f12) / f12 < 1e-5
    assert abs(f[2] - f12) / f12 < 2e-3  # the default k_j = 1e8 N/m is "effectively a pivot"


def test_approximation_drops_the_yaw_inertia():
    for d in DRIVE_PRESETS.values():
        assert suspension_frequency_approx(d) > suspension_frequency(d)
        tiny = replace(d, I_d=1e-9)
        assert suspension_frequency_approx(tiny) == pytest.approx(suspension_frequency(tiny), rel=1e-9)


def test_rigid_connection_has_no_swing_mode():
    d = replace(DRIVE_PRESETS["A"], h=0.0)
    assert math.isinf(suspension_frequency(d)) and math.isinf(suspension_frequency_approx(d))
    assert drive_natural_frequencies(d) == ()


def test_paper_trends_of_eq12():
    """f_y falls with h and rises with k_c (paper §4)."""
    for d in DRIVE_PRESETS.values():
        f = [suspension_frequency(replace(d, h=h)) for h in HEIGHTS]
        assert all(a > b for a, b in itertools.pairwise(f))
        assert suspension_frequency(replace(d, k_c=0.0)) < suspension_frequency(d)


@pytest.mark.parametrize("name", sorted(DRIVE_PRESETS))
def test_damping_ratio_matches_the_damped_eigenvalue(name):
    """ζ of eq. (11) equals -Re λ / |λ| of the drive-only model's swing mode (stiff joint)."""
    d = replace(DRIVE_PRESETS[name], h=0.1, k_j=1e12, c_y=10e3)
    model = _drive_model(d)
    lam = np.linalg.eigvals(model.state_matrix(1.0))
    swing = lam[np.argmin(np.abs(lam))]
    assert -swing.real / abs(swing) == pytest.approx(suspension_damping_ratio(d), rel=1e-5)
