"""Co-simulated bogie with physical drives (FMUs + master) against the exact monolithic response.

Small disturbance on ideal track at 160 km/h (linear regime, no flange contact), 3 s; errors are
max |cosim - exact| / max |exact| over the run. The monolithic model's frame body sits at its
centre of mass, so its lateral displacement is moved to the bogie centre for the comparison.
"""

from dataclasses import replace

import numpy as np
import pytest

from bogie_core.bogie import bogie_model
from bogie_core.monolithic import simulate_linear
from bogie_core.parameters import DRIVE_PRESETS, BogieParams
from bogie_cosim.studies.drive_common import run_case

V_KMH, T = 160.0, 3.0


def cosim_vs_exact(scenarios, fmu_dir, name, step, tol, **drive):
    d = replace(DRIVE_PRESETS[name], **drive)
    changes = {"simulation.step": step, "simulation.stop": T, "speed.kmh": V_KMH}
    for inst in ("drive_front", "drive_rear"):
        changes.update({f"drives.{inst}.{k}": v for k, v in drive.items()})
    summary, mem = run_case(scenarios / f"physical_drive_{name}.toml", changes, fmu_dir, memory=True)
    assert summary["status"] == "ok"
    model = bogie_model(BogieParams(), "flexible", d, d)
    ref = simulate_linear(model, V_KMH / 3.6, T, 0.01, q0={"wheelset_front.y": 1e-3})
    x_cm = model.body("frame").x
    exact = {
        "frame.y": ref.coordinate("frame.y") - x_cm * ref.coordinate("frame.psi"),
        "frame.psi": ref.coordinate("frame.psi"),
        "wheelset_front.H": ref.H[:, 0], "wheelset_rear.H": ref.H[:, 1],
        "wheelset_rear.y": ref.coordinate("wheelset_rear.y"),
    }
    assert np.abs(mem["wheelset_front.F_flange"]).max() == 0.0
    errors = {k: float(np.abs(mem[k] - r).max() / np.abs(r).max()) for k, r in exact.items()}
    assert max(errors.values()) < tol, errors
    return mem, model, errors


@pytest.mark.parametrize("name", sorted(DRIVE_PRESETS))
def test_h0_cosim_equals_the_lumped_monolithic_bogie(scenarios, fmu_dir, name):
    """h = 0: the scenario lumps the drive into the frame; only the coupling remains. No stiff
    joint is left, so the 5 ms step of the modal scenarios is fine (measured 1.2e-3)."""
    cosim_vs_exact(scenarios, fmu_dir, name, 0.005, 3e-3, h=0.0)


@pytest.mark.parametrize("name", sorted(DRIVE_PRESETS))
@pytest.mark.parametrize("k_c", [0.0, 0.34e6])
def test_physical_cosim_equals_monolithic_at_the_scenario_step(scenarios, fmu_dir, name, k_c):
    """Table 2 drives at the physical scenarios' 2 ms step, drives first (measured ≤ 1.6e-3)."""
    mem, _, _ = cosim_vs_exact(scenarios, fmu_dir, name, 0.002, 5e-3, k_c=k_c)
    # the hollow-shaft reaction is what the wheelset receives: F = -k_c (y_w - y_drive at the axle)
    d = replace(DRIVE_PRESETS[name], k_c=k_c)
    for axle in ("front", "rear"):
        drive, ws = f"drive_{axle}", f"wheelset_{axle}"
        y_axle = mem[f"{drive}.y"] - d.offset(d.l_2) * mem[f"{drive}.psi"]
        expected = -k_c * (mem[f"{ws}.y"] - y_axle)
        got = mem[f"{drive}.F_wheelset"]
        assert np.abs(got - expected).max() <= 1e-9 * max(np.abs(expected).max(), 1.0)
        assert (np.abs(got).max() > 1.0) == (k_c > 0)


def test_the_coupling_matters(scenarios, fmu_dir):
    """Negative control: the k_c = 0.34 MN/m run is far from the k_c = 0 monolithic response."""
    mem, _, _ = cosim_vs_exact(scenarios, fmu_dir, "B", 0.002, 5e-3)
    d0 = replace(DRIVE_PRESETS["B"], k_c=0.0)
    ref0 = simulate_linear(bogie_model(BogieParams(), "flexible", d0, d0), V_KMH / 3.6, T, 0.01,
                           q0={"wheelset_front.y": 1e-3})
    r = ref0.H[:, 0]
    assert np.abs(mem["wheelset_front.H"] - r).max() / np.abs(r).max() > 0.05
