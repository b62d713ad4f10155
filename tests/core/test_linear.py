"""Linear stability against independent references: Klingel's formulas, a hand-built
2-DOF wheelset, symmetry and passivity, and the paper's limits of the f_y sweep."""

import math

import numpy as np
import pytest

from bogie_core.bogie import CONFIGURATIONS, bogie_model
from bogie_core.linear import (
    critical_speed,
    eigenvalues,
    klingel_frequency,
    least_damped_oscillatory,
    modes,
)
from bogie_core.parameters import BogieParams, ModalDrive

P = BogieParams()


def test_free_wheelset_tends_to_klingel():
    """A wheelset with negligible inertia and no suspension hunts at v / λ_w (docs/model.md §7)."""
    p = P.with_(m_w=1e-4, I_w=1e-4, k_py=1e-9, k_px=1e-9, k_gy=0.0, k_gpsi=0.0)
    model = bogie_model(p, "single")
    v = 50.0
    m = least_damped_oscillatory(model, v)
    assert m.frequency_hz == pytest.approx(klingel_frequency(p, v), rel=1e-4)
    assert abs(m.eigenvalue.real) < 1e-6 * abs(m.eigenvalue.imag)  # undamped kinematic oscillation


def test_rigid_bogie_tends_to_klingel():
    """Two massless wheelsets held rigidly in a massless frame hunt at v / λ_b.

    Klingel's rigid-bogie formula assumes equal lateral and longitudinal creep
    coefficients (otherwise λ_b² ∝ 1 + (f_η/f_ξ) b²/l_0²), so f_η = f_ξ here.
    """
    p = P.with_(m_w=1e-3, I_w=1e-3, m_f=1e-3, I_f=1e-3, k_py=1e11, k_px=1e11, k_gy=0.0, k_gpsi=0.0,
                k_sx=0.0, k_sy=0.0, c_sx=0.0, c_sy=0.0, f_eta=P.f_xi)
    model = bogie_model(p, "none")
    v = 40.0
    freqs = [m.frequency_hz for m in modes(model, v) if 0 < m.frequency_hz < 10]
    f_b = klingel_frequency(p, v, bogie=True)
    assert min(abs(f - f_b) for f in freqs) / f_b < 1e-3


def test_single_wheelset_eigenvalues_match_hand_built_quartic():
    """det(M λ² + C λ + K) = 0 with eqs. (2)-(3) written out by hand."""
    v = 60.0
    m, I, fe, fx = P.m_w, P.I_w, P.f_eta, P.f_xi
    a, b = 2 * fe / v, 2 * fx * P.l_0**2 / v
    k11, k12 = P.k_py + P.k_gy, -2 * fe
    k21, k22 = 2 * P.lambda_e * P.l_0 * fx / P.r_0, P.l_1**2 * P.k_px + P.k_gpsi
    # (m λ² + a λ + k11)(I λ² + b λ + k22) - k12 k21 = 0
    quartic = np.polymul([m, a, k11], [I, b, k22])
    quartic[-1] -= k12 * k21
    expected = np.sort_complex(np.roots(quartic))
    got = np.sort_complex(eigenvalues(bogie_model(P, "single"), v))
    np.testing.assert_allclose(got, expected, rtol=1e-9)


@pytest.mark.parametrize("number", sorted(CONFIGURATIONS))
def test_matrices_are_symmetric_where_physics_says_so(number):
    c = CONFIGURATIONS[number]
    model = bogie_model(P, c.case, c.front, c.rear)
    M = model.M
    assert np.all(np.diag(M) > 0) and np.count_nonzero(M - np.diag(np.diag(M))) == 0
    # suspension damping is symmetric positive semi-definite; creep damping is diagonal positive
    assert np.allclose(model.C0, model.C0.T)
    assert np.all(np.linalg.eigvalsh(model.C0) > -1e-6)
    assert np.allclose(model.C1, np.diag(np.diag(model.C1))) and np.all(np.diag(model.C1) >= 0)
    lam = eigenvalues(model, 30.0)
    np.testing.assert_allclose(np.sort_complex(lam), np.sort_complex(lam.conj()), rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("number", sorted(CONFIGURATIONS))
def test_every_configuration_is_stable_at_low_speed(number):
    c = CONFIGURATIONS[number]
    model = bogie_model(P, c.case, c.front, c.rear)
    for v in (2.0, 10.0, 30.0):
        assert eigenvalues(model, v).real.max() < 0


def test_without_conicity_there_is_no_energy_input():
    """λ_e = 0 removes the creep coupling that feeds hunting: stable at any speed."""
    model = bogie_model(P.with_(lambda_e=0.0), "flexible")
    for v in (20.0, 100.0, 200.0):
        assert eigenvalues(model, v).real.max() < 1e-9


def _vcrit(fy: float, xi: float) -> float:
    return critical_speed(bogie_model(P, "flexible", ModalDrive(fy, xi)), 200.0).speed


def test_fy_limits_no_drive_and_rigid():
    """f_y → 0 tends to 'no drive', f_y → ∞ to 'rigid' (paper §1.2), within 1 %."""
    v_none = critical_speed(bogie_model(P, "none"), 200.0).speed
    v_rigid = critical_speed(bogie_model(P, "rigid"), 200.0).speed
    assert _vcrit(0.02, 0.3) == pytest.approx(v_none, rel=0.01)
    assert _vcrit(300.0, 0.3) == pytest.approx(v_rigid, rel=0.01)
    assert v_rigid < v_none  # the drive's mass on the frame is bad for stability


def test_critical_speed_peaks_near_the_hunting_frequency():
    """At ξ_y = 0.3 the critical speed has a maximum for f_y near the hunting frequency,
    clearly above 'no drive' (≥ 15 %), with the sweep 0.5–15 Hz."""
    none = critical_speed(bogie_model(P, "none"), 200.0)
    f_hunt = none.mode.frequency_hz
    fys = np.concatenate([np.arange(0.5, 4.0, 0.25), [5, 7, 10, 15]])
    v = np.array([_vcrit(f, 0.3) for f in fys])
    k = int(np.argmax(v))
    assert 0 < k < len(fys) - 1  # an interior maximum
    assert v[k] >= 1.15 * none.speed
    assert 0.5 * f_hunt <= fys[k] <= 1.5 * f_hunt


def test_critical_speed_reports_stable_range():
    cs = critical_speed(bogie_model(P, "single"), 100.0)
    assert cs.speed is None and cs.mode is None and cs.speed_kmh is None


def test_critical_speed_is_a_zero_crossing():
    model = bogie_model(P, "none")
    cs = critical_speed(model, 200.0)
    below, above = eigenvalues(model, cs.speed * 0.999), eigenvalues(model, cs.speed * 1.001)
    assert below.real.max() < 0 < above.real.max()
    assert cs.mode.label == "bogie hunting"


def test_frame_lateral_mode_is_told_apart_from_hunting():
    labels = {m.label for m in modes(bogie_model(P, "none"), 50.0) if m.frequency_hz > 0.5}
    assert "bogie hunting" in labels and "frame lateral" in labels


def test_hunting_frequency_rises_with_speed_and_conicity():
    """Paper Fig. 12: the hunting frequency increases with v and λ_e."""
    def f(v, lam):
        return least_damped_oscillatory(bogie_model(P.with_(lambda_e=lam), "none"), v).frequency_hz
    assert f(40, 0.15) < f(60, 0.15) < f(80, 0.15)
    assert f(50, 0.1) < f(50, 0.15) < f(50, 0.25)


def test_klingel_wavelength_formula():
    lam = 2 * math.pi * math.sqrt(P.r_0 * P.l_0 / P.lambda_e)
    assert klingel_frequency(P, 55.0) == pytest.approx(55.0 / lam)
