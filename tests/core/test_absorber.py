"""The vibration-absorber model (docs/model.md §8): eqs. (7)–(10) against a direct complex solve of the
2-DOF equations of motion, and the shape of Fig. 11."""

import math

import numpy as np
import pytest

from bogie_core.absorber import (
    AbsorberParams,
    amplitude_ratio,
    antiresonance,
    drive_stiffness,
    g11_undamped,
    optimal_k_y,
    optimal_k_y_approx,
    optimal_ratio,
    transfer_g11,
)
from bogie_core.parameters import BogieParams

DEFAULT = AbsorberParams()
HEAVY = AbsorberParams(m_de=4000.0)  # Table 2 drive mass: eq. (9) is positive at 2 Hz
W0 = 2 * math.pi * 2.0


def direct_solve(a: AbsorberParams, omega: float, k_y: float, c_y: float) -> complex:
    """y_f / y_w from (K + iωC - ω²M) Y = F, assembled from the equations of motion."""
    M = np.diag([a.m_fe, a.m_de])
    K = np.array([[a.k_sye + a.k_py + k_y, -k_y], [-k_y, k_y + a.k_ce]])
    C = np.array([[c_y, -c_y], [-c_y, c_y]])
    F = np.array([a.k_py, a.k_ce], dtype=complex)
    return complex(np.linalg.solve(K + 1j * omega * C - omega**2 * M, F)[0])


@pytest.mark.parametrize("a", [DEFAULT, HEAVY, DEFAULT.with_(k_ce=0.0), AbsorberParams(k_sye=0.0)])
def test_transfer_function_equals_direct_solve(a):
    rng = np.random.default_rng(3)
    for _ in range(40):
        omega = rng.uniform(1.0, 60.0)
        k_y = rng.uniform(1e4, 2e6)
        c_y = rng.choice([0.0, rng.uniform(1e2, 1e5)])
        got = complex(transfer_g11(a, omega, k_y, c_y))
        assert got == pytest.approx(direct_solve(a, omega, k_y, c_y), rel=1e-10, abs=1e-12)
        if c_y == 0.0:
            assert float(g11_undamped(a, omega, k_y)) == pytest.approx(abs(got), rel=1e-12)


@pytest.mark.parametrize("a", [HEAVY, DEFAULT.with_(k_ce=0.0), HEAVY.with_(k_ce=5e5), AbsorberParams(m_de=3000)])
def test_eq9_puts_the_antiresonance_at_the_hunting_frequency(a):
    k_y = optimal_k_y(a, W0)
    assert k_y > 0
    assert abs(direct_solve(a, W0, k_y, 0.0)) < 1e-12
    assert antiresonance(a, k_y) == pytest.approx(W0, rel=1e-12)
    # away from ω0 the frame moves
    assert abs(direct_solve(a, 1.1 * W0, k_y, 0.0)) > 0.05


def test_eq10_is_the_small_coupling_limit_of_eq9():
    for k_ce in (1e3, 1e4, 1e5):
        a = HEAVY.with_(k_ce=k_ce)
        assert optimal_k_y_approx(a, W0) == pytest.approx(optimal_k_y(a, W0), rel=2 * k_ce / a.k_py)
    a = HEAVY.with_(k_ce=0.0)
    assert optimal_k_y(a, W0) == optimal_k_y_approx(a, W0) == pytest.approx(a.m_de * W0**2)


def test_default_equivalents_cannot_tune_to_2_hz():
    """With m_de = 1765 kg and k_ce = 0.34 MN/m the hollow shaft alone holds the drive above
    2.2 Hz: eq. (9) is negative and the amplitude ratio has no notch (docs/model.md §8 defaults)."""
    assert AbsorberParams.from_bogie(BogieParams()) == DEFAULT
    assert DEFAULT.m_de * W0**2 < DEFAULT.k_ce and optimal_k_y(DEFAULT, W0) < 0
    assert math.isnan(optimal_ratio(DEFAULT, 2.0))
    r = np.linspace(0.2, 2.0, 901)
    g = amplitude_ratio(DEFAULT, 2.0, r, 0.0)
    assert g.min() > 1.0


@pytest.mark.parametrize("a", [DEFAULT.with_(k_ce=0.0), HEAVY.with_(k_ce=0.0)])
def test_fig11_damping_moves_the_minimum_slightly_below_one(a):
    """Undamped the notch is at f_y/f_hunting = 1 (k_ce = 0); light damping keeps a minimum,
    shallower and slightly below 1 (paper §2)."""
    r = np.linspace(0.5, 1.5, 10001)
    assert r[np.argmin(amplitude_ratio(a, 2.0, r, 0.0))] == pytest.approx(1.0, abs=2e-4)
    previous = 1.0
    for xi in (0.02, 0.05, 0.1):
        g = amplitude_ratio(a, 2.0, r, xi)
        k = int(np.argmin(g))
        assert 0 < k < len(r) - 1
        assert 0.85 < r[k] < previous and g[k] < 1.0
        previous = r[k]


def test_natural_definition_includes_the_coupling():
    a = HEAVY
    omega_y = np.array([10.0, 20.0])
    np.testing.assert_allclose(drive_stiffness(a, omega_y, "natural"), a.m_de * omega_y**2 - a.k_ce)
    assert np.isnan(drive_stiffness(a, 1.0, "natural"))
    # the undamped optimum with f_y as the drive's own natural frequency is just below 1
    assert 0.95 < optimal_ratio(a, 2.0, "natural") < 1.0
    with pytest.raises(ValueError, match="definition"):
        drive_stiffness(a, 1.0, "other")
