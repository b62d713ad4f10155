"""Flange contact inside the wheelset unit (docs/model.md §3): exact integration through contact onset.

* Energy: an undamped wheelset without creep bouncing between the flanges conserves
  kinetic + spring + flange energy to 1e-9 (relative) over hundreds of contacts.
* No chattering: every contact is entered and left once (two events per contact).
* Accuracy: the event-restart solution matches the monolithic reference (DOP853,
  tight tolerances) to 1e-6 of the amplitude, including a graze that lies between the
  samples of the exact solution at the middle and the end of a step.
* With flange damping the energy never increases.
"""

import itertools
import math

import numpy as np
import pytest

from bogie_core.bogie import wheelset_elements
from bogie_core.monolithic import simulate
from bogie_core.multibody import Body, Model
from bogie_core.parameters import BogieParams
from bogie_core.units import WheelsetUnit

H = 0.005
NO_CREEP = {"f_xi": 0.0, "f_eta": 0.0, "k_gy": 0.0, "k_gpsi": 0.0}


def energy(p: BogieParams, z) -> float:
    y, psi, vy, vpsi = z
    pen = max(abs(y) - p.delta, 0.0)
    return (0.5 * p.m_w * vy**2 + 0.5 * p.I_w * vpsi**2 + 0.5 * p.k_py * y**2
            + 0.5 * p.k_px * p.l_1**2 * psi**2 + 0.5 * p.k_r * pen**2)


def run_unit(p, vy0, t_end, y0=0.0):
    unit = WheelsetUnit(p, 1.25)
    unit.initial_state(y0, 0.0, vy0, 0.0)
    ports = [55.0] + [0.0] * 8
    unit.start(ports)
    zs, regions = [unit.z.copy()], [unit.stepper.region]
    for _ in range(round(t_end / H)):
        unit.step(ports, H)
        zs.append(unit.z.copy())
        regions.append(unit.stepper.region)
    return unit, np.array(zs), regions


def reference(p, vy0, t_end, y0=0.0):
    """The same wheelset, frame = ground, integrated monolithically."""
    bodies, elements = wheelset_elements(p, "front", 1.25, None)
    model = Model(bodies, elements, prescribed=[Body("rail_front", 1.25, 1.0, 1.0)])
    return simulate(model, 55.0, t_end, H, q0=[y0, 0.0], qd0=[vy0, 0.0], rtol=1e-12, atol=1e-15, max_step=1e-3)


def test_undamped_bouncing_conserves_energy_and_does_not_chatter():
    p = BogieParams(**NO_CREEP)
    unit, zs, regions = run_unit(p, 0.5, 30.0)
    E = np.array([energy(p, z) for z in zs])
    drift = np.abs(E / E[0] - 1.0).max()
    assert drift < 1e-9, drift
    contacts = sum(1 for a, b in itertools.pairwise(regions) if a == (0,) and b != (0,))
    # both flanges are hit, every half period of the primary oscillation
    assert {r[0] for r in regions} == {-1, 0, 1}
    assert contacts > 400
    # every contact is one entry and one exit (contacts lasting < 1 step count within one step)
    assert unit.events == pytest.approx(2 * contacts, abs=2 * 0.02 * contacts)
    assert unit.events % 2 == 0 or unit.stepper.region != (0,)


def test_event_restart_matches_monolithic_reference():
    p = BogieParams(**NO_CREEP)
    _, zs, _ = run_unit(p, 0.5, 1.0)
    ref = reference(p, 0.5, 1.0)
    err = np.abs(zs[:, 0] - ref.q[:, 0]).max()
    assert err < 1e-6 * np.abs(ref.q[:, 0]).max(), err


def test_graze_between_samples_is_resolved():
    p = BogieParams(**NO_CREEP)
    omega = math.sqrt(p.k_py / p.m_w)
    amplitude = p.delta + 2e-6  # flange penetration of 2 µm for about 1 ms
    t_peak = math.pi / (2 * omega)
    phase = t_peak / (0.5 * H)
    assert 0.15 < phase - math.floor(phase) < 0.85  # the peak is not at a sample of the step
    unit, zs, _ = run_unit(p, amplitude * omega, 0.06)
    assert unit.events == 2
    ref = reference(p, amplitude * omega, 0.06)
    err = np.abs(zs[:, 2] - ref.qd[:, 0]).max() / (amplitude * omega)
    assert err < 1e-7, err
    # the flange impulse is visible: without it the velocity would be off by ~6e-5 of its amplitude
    free = amplitude * omega * np.cos(omega * np.arange(len(zs)) * H)
    assert np.abs(ref.qd[:, 0] - free).max() / (amplitude * omega) > 1e-5
    assert np.abs(zs[:, 2] - free).max() / (amplitude * omega) > 1e-5


def test_flange_damping_never_adds_energy():
    p = BogieParams(**NO_CREEP, c_r=2e5)
    _, zs, _ = run_unit(p, 0.5, 5.0)
    E = np.array([energy(p, z) for z in zs])
    assert np.all(np.diff(E) <= 1e-9 * E[0])
    assert E[-1] < 0.9 * E[0]
