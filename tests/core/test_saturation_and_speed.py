"""Optional creep saturation and a changing speed in the wheelset unit, against the monolithic model.

The reference is the monolithic single wheelset (frame fixed, docs/model.md §6 case 3)
integrated by DOP853 with the same options (saturation, speed profile, track).
"""

import math

import numpy as np
import pytest

from bogie_core import partition
from bogie_core.bogie import bogie_model
from bogie_core.irregularity import generated_track
from bogie_core.monolithic import simulate
from bogie_core.parameters import BogieParams
from bogie_core.saturation import CreepSaturation, creep_law
from bogie_core.units import WheelsetUnit

H = 0.005
P = BogieParams()


def test_she_factor():
    sat = CreepSaturation(0.3, 100e3)
    assert sat.factor(0.0, 0.0, 0.75) == 1.0
    assert sat.factor(1.0, 0.0, 0.75) == pytest.approx(1.0, abs=1e-5)
    for F in np.linspace(1e3, 3e5, 40):
        k = sat.factor(F, 0.3 * F, 0.75)
        resultant = math.hypot(F / 2, 0.3 * F / 2 / 0.75)
        assert 0 < k <= 1
        assert k * resultant <= sat.mu * sat.wheel_load * (1 + 1e-12)
    beta3 = 3 * sat.mu * sat.wheel_load * 2  # lateral-only force with beta = 3
    assert sat.factor(beta3 * (1 - 1e-9), 0, 1) == pytest.approx(sat.factor(beta3 * (1 + 1e-9), 0, 1), rel=1e-6)
    assert creep_law("linear") is None
    with pytest.raises(ValueError, match="creep_model"):
        creep_law("polach")


def unit_run(track, speed, t_end, saturation=None, y0=2e-3):
    unit = WheelsetUnit(P, P.b, track, saturation)
    unit.initial_state(y0)
    unit.start([speed(0.0)] + [0.0] * 8)
    y, Hs = [unit.out[0]], [unit.out[6]]
    for n in range(round(t_end / H)):
        unit.step([speed(n * H)] + [0.0] * 8, H)
        y.append(unit.out[0])
        Hs.append(unit.out[6])
    return unit, np.array(y), np.array(Hs)


def mono_run(track, speed, t_end, saturation=None, zoh=False, y0=2e-3):
    model = bogie_model(P, "single")
    r = simulate(model, speed(0.0), t_end, H, q0={"wheelset_front.y": y0}, track=track, saturation=saturation,
                 speed=speed, speed_hold=H if zoh else None, rtol=1e-8, atol=1e-11)
    return r.coordinate("wheelset_front.y"), r.H[:, 0]


def test_saturated_creep_matches_monolithic_with_the_same_option():
    track = generated_track("FRA5", 3, 200.0)
    sat = CreepSaturation(0.1, 0.5 * P.P_0)
    const = lambda t: 40.0  # noqa: E731
    _, y, Hs = unit_run(track, const, 2.0, sat)
    y_ref, H_ref = mono_run(track, const, 2.0, sat)
    _, _, H_lin = unit_run(track, const, 2.0, None)
    scale = np.abs(H_ref).max()
    err = np.abs(Hs - H_ref).max() / scale
    effect = np.abs(H_lin - H_ref).max() / scale
    assert err < 2e-3, err
    assert effect > 10 * err  # the saturation matters in this case
    assert np.abs(y - y_ref).max() < 2e-3 * np.abs(y_ref).max()


def test_speed_ramp_matches_monolithic():
    track = generated_track("DB-high", 2, 300.0)
    ramp = lambda t: 35.0 + 10.0 * min(t / 1.5, 1.0)  # noqa: E731
    unit, y, Hs = unit_run(track, ramp, 2.0)
    y_ref, H_ref = mono_run(track, ramp, 2.0, zoh=True)
    err = np.abs(Hs - H_ref).max() / np.abs(H_ref).max()
    assert err < 2e-3, err
    assert np.abs(y - y_ref).max() < 2e-3 * np.abs(y_ref).max()
    # distance run: s = x + ∫v dt with the speed held over each step
    expected = P.b + sum(ramp(n * H) * H for n in range(round(2.0 / H)))
    assert unit.s == pytest.approx(expected, rel=1e-12)
    assert len(unit.stepper._cache) <= partition.CACHE_SIZE


def test_interpolated_step_matrix_is_close_to_the_exact_one():
    unit = WheelsetUnit(P, P.b)
    unit.initial_state(1e-3, 1e-4, 0.01, 0.0)
    st = unit.stepper
    ports = [50.0] + [0.0] * 8
    unit.start(ports)
    st.v_last = 50.0
    for v in (50.013, 61.77, 20.5):
        st.v_last = v * 1.01  # the speed changed since the previous step: interpolate
        assert (st.region, v, H) not in st._cache  # else _fast returns the cached exact matrix
        interp, _ = st._fast(v, H)
        exact = st.step_matrix(st.region, v, H).T @ st.vec  # computed after: caching it cannot help _fast
        assert not np.array_equal(interp, exact)  # the interpolation branch ran
        assert np.abs(interp - exact).max() <= 1e-6 * np.abs(exact).max()


def test_unit_state_round_trip_keeps_the_speed_history():
    unit = WheelsetUnit(P, P.b, generated_track("DB-low", 1, 100.0))
    unit.start([40.0] + [0.0] * 8)
    for n in range(20):
        unit.step([40.0 + 0.1 * n] + [0.0] * 8, H)
    state = unit.state_dict()
    a = [unit.step([42.0 + 0.1 * n] + [0.0] * 8, H).copy() for n in range(10)]
    unit.load_state(state)
    b = [unit.step([42.0 + 0.1 * n] + [0.0] * 8, H).copy() for n in range(10)]
    assert np.array_equal(np.array(a), np.array(b))
