"""The wheelset unit with the profile contact law (docs/contact.md §8) against the monolithic profile
model: a wheelset on the DB-high track at 200 km/h with the frame held."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from bogie_core.bogie import bogie_model
from bogie_core.irregularity import generated_track
from bogie_core.monolithic import simulate
from bogie_core.parameters import BogieParams
from bogie_core.saturation import creep_law
from bogie_core.units import WheelsetUnit
from bogie_core.wheelrail.geometry import Track, contact_geometry
from bogie_core.wheelrail.profiles import conical_wheel, knife_edge_rail, rail_60e1, s1002
from bogie_core.wheelrail.wheelset import ProfileContactLaw

P = BogieParams()
V = 200 / 3.6
TRACK = generated_track("DB-high", 1, 300.0)
T_END = 4.0


@pytest.fixture(scope="module")
def law() -> ProfileContactLaw:
    return ProfileContactLaw.from_track(Track(s1002(), rail_60e1(), 1.435, 1.360, 1.0 / 40.0, P.r_0), P.P_0,
                                        creep="polach")


@pytest.fixture(scope="module")
def reference(law):
    """The monolithic model of one wheelset, frame fixed, with the located extrema of H."""
    return simulate(bogie_model(P, "single"), V, T_END, 0.002, track=TRACK, profile=law, rtol=1e-8, atol=1e-11,
                    extrema=True)


@pytest.mark.parametrize("h", [0.002, 0.01])
def test_profile_unit_equals_the_monolithic_profile_model(law, reference, h):
    """max |H| (in-step extrema) within 1 % of the monolithic one (measured: 0.05 %), y within 1 µm
    (of 6 mm, flange contact included); H = -(F_creep + F_gravity), no separate flange force; the
    acceleration output includes the contact forces."""
    unit = WheelsetUnit(P, P.b, TRACK, profile=law)
    ports = [V] + [0.0] * 8
    rows = [unit.start(ports).copy()]
    for _ in range(round(T_END / h)):
        rows.append(unit.step(ports, h).copy())
    out = {name: np.array(rows)[:, k] for k, name in enumerate(unit.OUTPUTS)}
    peak = max(np.abs(out["H_max"]).max(), np.abs(out["H_min"]).max())
    assert peak == pytest.approx(reference.H_peak[0], rel=0.01)
    y_ref = reference.coordinate("wheelset_front.y")[::round(h / 0.002)]
    assert np.abs(out["y"] - y_ref).max() < 1e-6
    assert np.abs(y_ref).max() > 5e-3  # the run reaches the flange
    assert out["H"] == pytest.approx(-(out["F_creep"] + out["F_gravity"]), rel=1e-12, abs=1e-6)
    assert np.all(out["F_flange"] == 0.0)
    # the acceleration output carries the profile forces: m_w ÿ = -H - F_primary (reaction on the frame)
    assert out["der(y,2)"] == pytest.approx(-(out["H"] + out["F_primary"]) / P.m_w, rel=1e-9, abs=1e-9)


def test_profile_unit_has_no_creep_saturation(law):
    with pytest.raises(ValueError, match="the profile contact law has its own creep law"):
        WheelsetUnit(P, P.b, TRACK, creep_law("shen-hedrick-elkins", 0.3, P.P_0), profile=law)


def _lowered_cone(lam: float = 0.15) -> ProfileContactLaw:
    """Coned wheels lowered onto knife-edge rails: a linear profile law (docs/contact.md §8)."""
    track = Track(conical_wheel(lam), knife_edge_rail(), 1.435, 1.360, 0.0, P.r_0)
    geometry = contact_geometry(track, np.arange(-200, 201) * 0.05e-3, kinematics="lift")
    return ProfileContactLaw.from_geometry(geometry, P.P_0, coefficients=(P.f_xi, P.f_eta), l_0=P.l_0, r_0=P.r_0)


def _run(unit: WheelsetUnit, h: float, t_end: float) -> dict[str, np.ndarray]:
    ports = [V] + [0.0] * 8
    rows = [unit.start(ports).copy()]
    for _ in range(round(t_end / h)):
        rows.append(unit.step(ports, h).copy())
    return {name: np.array(rows)[:, k] for k, name in enumerate(unit.OUTPUTS)}


def test_a_linear_profile_law_is_stepped_exactly():
    """A lowered cone's law is its own Jacobian at the centre, so the exponential integrator has no
    residual and must equal the conicity unit of the same law (exact steps) to round-off, 2 s on DB-high
    (the outputs at the step ends: the nonlinear path's in-step extrema and low-pass take the secant
    between the sub-step ends, the conicity unit's the exact rates)."""
    lam = 0.15
    law = _lowered_cone(lam)
    p = replace(P, lambda_e=lam, k_gy=0.0, k_gpsi=-P.P_0 * lam * P.l_0, delta=1.0)
    for h in (0.002, 0.01):
        got, ref = _run(WheelsetUnit(P, P.b, TRACK, profile=law), h, 2.0), _run(WheelsetUnit(p, P.b, TRACK), h, 2.0)
        assert np.abs(ref["y"]).max() > 1e-3
        for name in ("y", "der(y)", "der(psi,2)", "y_r", "H", "F_creep", "M_gravity", "F_primary"):
            assert np.abs(got[name] - ref[name]).max() <= 1e-9 * np.abs(ref[name]).max(), name


def _cubic_spring_run(h: float, t_end: float, method: str, tol: float = math.inf) -> tuple[np.ndarray, int]:
    """The unit's block (the lowered cone's linear law) with a hardening lateral spring -k y_r³ as the
    residual, from y = 3 mm on straight track: (state at t_end, halvings)."""
    unit = WheelsetUnit(P, P.b, profile=_lowered_cone())
    st = unit.stepper
    st.ext[:] = 0.0
    st.ext[-1] = 1.0
    st.z[:] = (3e-3, 0.0, 0.0, 0.0)
    k3 = 4e11  # N/m³: 10.8 kN at 3 mm

    def residual(z: np.ndarray, x: np.ndarray) -> np.ndarray:
        return np.array([-k3 * z[0] ** 3, 0.0])

    halvings = 0
    for _ in range(round(t_end / h)):
        if method == "rk4":
            st.step_nonlinear(V, h, residual, 1)
        else:
            halvings += st.step_exponential(V, h, residual, np.full(4, tol), 8)[2]
    return st.z.copy(), halvings


def test_exponential_step_is_second_order_and_its_error_control_works():
    """ETD2RK on a smooth nonlinear residual against fine classical RK4 (0.05 ms): the error falls by
    about 4 per halved step (second order), and with a tolerance the error control halves sub-steps
    until the error is far below the uncontrolled one."""
    t_end = 0.2
    ref, _ = _cubic_spring_run(0.05e-3, t_end, "rk4")
    scale = np.abs(ref)
    err = {}
    for h in (4e-3, 2e-3, 1e-3):
        z, halvings = _cubic_spring_run(h, t_end, "exponential")
        assert halvings == 0
        err[h] = float(np.max(np.abs(z - ref) / scale))
    assert err[4e-3] / err[2e-3] > 3.0 and err[2e-3] / err[1e-3] > 3.0, err
    z, halvings = _cubic_spring_run(4e-3, t_end, "exponential", tol=1e-9)
    assert halvings > 0
    assert float(np.max(np.abs(z - ref) / scale)) < 0.1 * err[4e-3]


def test_profile_integrator_is_checked():
    with pytest.raises(ValueError, match="profile_integrator = 'euler': expected one of exponential, rk4"):
        WheelsetUnit(P, P.b, TRACK, profile=_lowered_cone(), profile_integrator="euler")


def test_a_speed_ramp_steps_the_linear_part_on_a_speed_grid(law, monkeypatch):
    """While the speed changes (20 km/h/s down from 200 km/h, 2 s on DB-high), the exponential
    integrator takes its linear part at the nearest 1 % node of a speed grid and the rest in the
    residual: the same response as the RK4 sub-steps (y within 1 µm, max |H| within 0.1 %), and matrix
    exponentials only per node (at most 8 sub-step lengths each), not per step."""
    import bogie_core.partition as partition

    calls = []
    step_maps = partition.step_maps
    monkeypatch.setattr(partition, "step_maps", lambda *a: calls.append(a[2]) or step_maps(*a))
    h, n, rate = 0.002, 1000, 20 / 3.6
    runs = {}
    for integrator in ("exponential", "rk4"):
        unit = WheelsetUnit(P, P.b, TRACK, profile=law, profile_integrator=integrator)
        ports = [V] + [0.0] * 8
        rows = [unit.start(ports).copy()]
        for k in range(n):
            ports[0] = V - rate * k * h
            rows.append(unit.step(ports, h).copy())
        runs[integrator] = {name: np.array(rows)[:, j] for j, name in enumerate(unit.OUTPUTS)}
        if integrator == "exponential":
            exponentials = len(calls)
    got, ref = runs["exponential"], runs["rk4"]
    assert np.abs(ref["y"]).max() > 3e-3
    assert np.abs(got["y"] - ref["y"]).max() < 1e-6
    peak = {k: max(np.abs(r["H_max"]).max(), np.abs(r["H_min"]).max()) for k, r in runs.items()}
    assert peak["exponential"] == pytest.approx(peak["rk4"], rel=1e-3)
    nodes = math.log(V / (V - rate * n * h)) / math.log1p(WheelsetUnit.EXPONENTIAL_SPEED_GRID)
    assert exponentials <= 8 * (math.ceil(nodes) + 2)


def _frame_ports(t: float, v: float, offset: float, amp: float) -> list[float]:
    """Ports of a frame swaying at 3 Hz about ``offset`` (m) by ``amp`` (m), a small yaw and drive force."""
    w = 2 * math.pi * 3.0
    s, c = math.sin(w * t), math.cos(w * t)
    return [v, offset + amp * s, amp * w * c, -amp * w * w * s, 1e-4 * c, -1e-4 * w * s, -1e-4 * w * w * c,
            50.0 * s, 50.0 * w * c]


@pytest.mark.parametrize("case", ["free", "flange", "ramp"])
def test_the_fast_sub_step_loop_equals_the_reference_loop_bit_for_bit(law, case):
    """``step`` of the profile law's exponential integrator (its sub-step loop on Python floats) against
    ``step_substeps`` (the sub-step loop of the general nonlinear path): every output of every step and
    the state left behind equal exactly, 1.5 s on DB-high at 2, 5 and 10 ms (1, 3 and 5 sub-steps): the
    frame swaying ±1 mm, or ±3 mm about 12 mm (flange contact), or a speed ramp from 200 km/h down at 40 km/h/s."""
    offset, amp = (12e-3, 3e-3) if case == "flange" else (0.0, 1e-3)
    for h in (0.002, 0.005, 0.01):
        fast, ref = WheelsetUnit(P, P.b, TRACK, profile=law), WheelsetUnit(P, P.b, TRACK, profile=law)
        ports = _frame_ports(0.0, V, offset, amp)
        assert np.array_equal(fast.start(ports), ref.start(ports))
        peak = 0.0
        for k in range(1, round(1.5 / h) + 1):
            t = k * h
            v = V - 40 / 3.6 * t if case == "ramp" else V
            ports = _frame_ports(t, v, offset, amp)
            got, want = fast.step(ports, h), ref.step_substeps(ports, h)
            assert np.array_equal(got, want), (h, k, np.flatnonzero(got != want))
            peak = max(peak, abs(got[fast.OUTPUTS.index("y_r")]))
        assert fast.halvings == ref.halvings > 0
        assert json.dumps(fast.state_dict()) == json.dumps(ref.state_dict())
        assert np.array_equal(fast.stepper.vec, ref.stepper.vec)
        assert peak > 1e-3
        if case == "flange":  # on the flange: contact angle above 45° (tan γ > 1)
            assert np.abs(law.row(peak)[1:3]).max() > 1.0, peak


def _same_steps(fast: WheelsetUnit, ref: WheelsetUnit, steps: list[tuple[float, list[float]]]) -> None:
    """``fast.step`` and ``ref.step_substeps`` over ``steps`` (h, ports): every output and the state equal."""
    ports = steps[0][1]
    assert np.array_equal(fast.start(ports), ref.start(ports))
    for k, (h, ports) in enumerate(steps):
        got, want = fast.step(ports, h), ref.step_substeps(ports, h)
        assert np.array_equal(got, want), (h, k, np.flatnonzero(got != want))
    assert fast.halvings == ref.halvings
    assert json.dumps(fast.state_dict()) == json.dumps(ref.state_dict())


def test_the_fast_loop_equals_the_reference_where_the_halvings_reach_their_depth_limit(law):
    """With tolerances 1000× tighter most sub-steps are halved several times and many reach the depth
    limit (then accepted as they are): the fast loop's stack of halves takes them in the order of the
    reference's recursion, bit for bit (0.3 s on DB-high at 5 ms, the frame swaying ±1 mm)."""
    fast, ref = WheelsetUnit(P, P.b, TRACK, profile=law), WheelsetUnit(P, P.b, TRACK, profile=law)
    tight = tuple(t * 1e-3 for t in WheelsetUnit.EXPONENTIAL_TOL)
    fast._exp_tol = ref._exp_tol = tight
    deepest = []
    advance = ref.stepper.exponential_advance

    def counting(w, v, h, residual, tol, max_halvings):
        """The reference's halvings recorded by depth (the steps of h / 2^depth it takes)."""
        maps_of = ref.stepper.exponential_maps
        taus = []
        ref.stepper.exponential_maps = lambda region, v, tau: taus.append(tau) or maps_of(region, v, tau)
        try:
            return advance(w, v, h, residual, tol, max_halvings)
        finally:
            del ref.stepper.exponential_maps
            deepest.append(round(math.log2(h / min(taus))))

    ref.stepper.exponential_advance = counting
    h = 0.005
    _same_steps(fast, ref, [(h, _frame_ports(k * h, V, 0.0, 1e-3)) for k in range(1, 61)])
    assert fast.halvings > 5 * 60 * 3  # more than 5 halvings per sub-step
    assert deepest.count(WheelsetUnit.EXPONENTIAL_HALVINGS) > 20


def test_the_fast_loop_keeps_its_constants_per_speed_and_step(law):
    """One unit stepped with step sizes that change from step to step at a held speed (2, 5, 10 ms: 1, 3
    and 5 sub-steps of 2, 1.67 and 2 ms), then with speeds that change every third step at a held step
    (200 and 180 km/h): the constants the fast loop keeps (per region, speed, linear speed and sub-step)
    follow, so it equals the reference bit for bit."""
    steps, t = [], 0.0
    for k in range(60):
        if k < 30:
            h, v = (0.002, 0.005, 0.01)[k % 3], (V, 0.9 * V)[k // 15]
        else:
            h, v = (0.002, 0.005, 0.01)[(k - 30) // 10], (V, 0.9 * V)[(k // 3) % 2]
        t += h
        steps.append((h, _frame_ports(t, v, 0.0, 1e-3)))
    _same_steps(WheelsetUnit(P, P.b, TRACK, profile=law), WheelsetUnit(P, P.b, TRACK, profile=law), steps)
