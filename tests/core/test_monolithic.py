"""The monolithic time response agrees with the eigenvalues: the hunting decay or growth
rate after a small disturbance matches Re λ within 1 % (scipy's solve_ivp, DOP853)."""

import numpy as np
import pytest

from bogie_core.bogie import bogie_model
from bogie_core.decay import envelope_decay_rate, modal_decay_rate
from bogie_core.linear import least_damped_oscillatory
from bogie_core.monolithic import simulate, simulate_linear
from bogie_core.parameters import BogieParams, ModalDrive

P = BogieParams()


@pytest.mark.parametrize("case,v", [("none", 60.0), ("none", 82.0), ("flexible", 50.0), ("flexible", 64.0)])
def test_decay_rate_matches_eigenvalue(case, v):
    model = bogie_model(P, case, ModalDrive(3.0, 0.3))
    mode = least_damped_oscillatory(model, v)
    # small disturbance (no flange contact): 1 mm on the front wheelset
    r = simulate(model, v, 8.0, 0.005, q0={"wheelset_front.y": 1e-3})
    assert np.abs(r.F_flange).max() == 0.0
    rate = modal_decay_rate(model, v, r.t, r.state(), t0=2.0, mode=mode)
    assert rate == pytest.approx(mode.eigenvalue.real, rel=0.01, abs=2e-4)


def test_envelope_estimate_is_model_free_and_agrees():
    model = bogie_model(P, "none")
    v = 70.0
    mode = least_damped_oscillatory(model, v)
    r = simulate_linear(model, v, 12.0, 0.002, q0={"wheelset_front.y": 1e-3})
    rate = envelope_decay_rate(r.t, r.coordinate("wheelset_front.y"), t0=3.0)
    assert rate == pytest.approx(mode.eigenvalue.real, rel=0.02)


def test_exact_and_integrated_linear_responses_agree():
    model = bogie_model(P, "flexible")
    a = simulate(model, 55.0, 3.0, 0.01, q0={"wheelset_front.y": 1e-3}, rtol=1e-11, atol=1e-14)
    b = simulate_linear(model, 55.0, 3.0, 0.01, q0={"wheelset_front.y": 1e-3})
    err = np.abs(a.q - b.q).max() / np.abs(b.q).max()
    assert err < 1e-7
