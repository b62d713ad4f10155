"""Each FMU driven through fmpy reproduces direct calls of the core unit it wraps (same
integrator: rtol 1e-10), restores its FMU state exactly, and runs as several instances."""

import numpy as np
import pytest

from bogie_core.parameters import BogieParams, ModalDrive, PhysicalDrive
from bogie_core.units import CarBodyUnit, DriveUnitModel, FrameUnit, WheelsetUnit

from .fmpy_host import Host, hosted

RTOL = 1e-10
H = 0.005
N = 120


def _inputs(names: list[str], n: int, seed: int, scale: dict[str, float]) -> np.ndarray:
    """Smooth pseudo-random input histories (n, len(names)), consistent within each Taylor triple."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * H
    out = np.zeros((n, len(names)))
    for j, name in enumerate(names):
        base = name[4:-1].split(",")[0] if name.startswith("der(") else name
        amp = scale.get(base, 0.0)
        if amp == 0.0:
            continue
        w, ph = 2 * np.pi * rng.uniform(1, 6), rng.uniform(0, 2 * np.pi)
        order = 0 if not name.startswith("der(") else (2 if name.endswith(",2)") else 1)
        out[:, j] = amp * w**order * np.cos(w * t + ph + order * np.pi / 2)
    return out


def _compare(fmu_path, unit, params, names_in, scale, constant=None):
    series = _inputs(names_in, N, 7, scale)
    if constant:
        for k, v in constant.items():
            series[:, names_in.index(k)] = v
    with hosted(fmu_path, params) as h:
        fmu_out = [h.get(unit.OUTPUTS)]
        for k in range(N):
            h.fmu.setReal(h.vr(names_in), series[k].tolist())
            h.fmu.doStep(k * H, H)
            fmu_out.append(h.get(unit.OUTPUTS))
    core_out = [unit.start(series[0]).copy()]
    for k in range(N):
        core_out.append(unit.step(series[k].tolist(), H).copy())
    fmu_out, core_out = np.array(fmu_out), np.array(core_out)
    np.testing.assert_allclose(fmu_out[1:], core_out[1:], rtol=RTOL, atol=1e-12 * np.abs(core_out).max())


def test_wheelrail_matches_core(fmu_dir):
    p = BogieParams(lambda_e=0.2)
    unit = WheelsetUnit(p, 1.25)
    unit.initial_state(y=2e-3, psi=1e-4)
    _compare(fmu_dir / "WheelRail.fmu", unit, {"x": 1.25, "lambda_e": 0.2, "y0": 2e-3, "psi0": 1e-4},
             WheelsetUnit.INPUTS, {"frame.y": 1e-3, "frame.psi": 2e-4, "F_drive": 500.0}, {"v": 50.0})


def test_bogieframe_matches_core(fmu_dir):
    p = BogieParams(m_f=8000.0)
    unit = FrameUnit(p, (1.25, -1.25))
    scale = {f"wheelset{k}.{c}": a for k in (1, 2) for c, a in (("y", 1e-3), ("psi", 1e-4))}
    scale |= {"drive1.F": 800.0, "drive2.M": 300.0}
    _compare(fmu_dir / "BogieFrame.fmu", unit, {"m_f": 8000.0}, FrameUnit.INPUTS, scale)


def test_carbody_matches_core(fmu_dir):
    unit = CarBodyUnit(5e4, 2e6, (6.0, -5.5))
    unit.initial_state(y=1e-3, psi=-2e-4, vy=1e-3)
    params = {"m_c": 5e4, "I_c": 2e6, "x_pivot1": 6.0, "x_pivot2": -5.5, "y0": 1e-3, "psi0": -2e-4, "vy0": 1e-3}
    _compare(fmu_dir / "CarBody.fmu", unit, params, CarBodyUnit.INPUTS,
             {"bogie1.F": 2e3, "bogie1.M": 5e3, "bogie2.F": 1.5e3, "bogie2.M": 4e3})


@pytest.mark.parametrize("drive,params", [
    (ModalDrive(2.0, 0.2), {"f_y": 2.0, "xi_y": 0.2}),
    (PhysicalDrive(h=0.2, k_j=1e7), {"parameterization": "physical", "h": 0.2, "k_j": 1e7, "m_d": 4000.0,
                                     "I_d": 1070.0}),
])
def test_driveunit_matches_core(fmu_dir, drive, params):
    unit = DriveUnitModel(drive, 1.25)
    _compare(fmu_dir / "DriveUnit.fmu", unit, {"x": 1.25, **params}, DriveUnitModel.INPUTS,
             {"frame.y": 1e-3, "frame.psi": 1e-4, "wheelset.y": 2e-3})


def test_driveunit_starts_on_its_initial_rates(fmu_dir):
    """vy0 and vpsi0 (m/s, rad/s) start the drive's body moving, as the core's initial_state does."""
    unit = DriveUnitModel(ModalDrive(2.0, 0.2), 1.25)
    unit.initial_state(1e-3, -2e-4, 4e-2, 3e-3)
    params = {"x": 1.25, "f_y": 2.0, "xi_y": 0.2, "y0": 1e-3, "psi0": -2e-4, "vy0": 4e-2, "vpsi0": 3e-3}
    with hosted(fmu_dir / "DriveUnit.fmu", params) as h:
        assert h.get(["der(y)", "der(psi)"]) == [4e-2, 3e-3]
    _compare(fmu_dir / "DriveUnit.fmu", unit, params, DriveUnitModel.INPUTS, {"frame.y": 1e-3, "wheelset.y": 2e-3})


@pytest.mark.parametrize("model,params,inputs", [
    ("WheelRail", {"y0": 3e-3}, {"v": 60.0}),
    ("BogieFrame", {"y0": 1e-3, "vpsi0": 1e-3}, {}),
    ("DriveUnit", {"y0": 1e-3}, {"frame.y": 1e-4}),
    ("CarBody", {"vy0": 1e-3, "vpsi0": 1e-4}, {"bogie1.F": 500.0, "der(bogie2.M)": 100.0}),
])
def test_restored_state_reproduces_the_continuation(fmu_dir, model, params, inputs):
    with hosted(fmu_dir / f"{model}.fmu", params) as h:
        h.set(inputs)
        outs = [v.name for v in h.md.modelVariables if v.causality == "output"]
        for k in range(20):
            h.fmu.doStep(k * H, H)
        state = h.fmu.getFMUstate()
        serial = h.fmu.serializeFMUstate(state)
        first = []
        for k in range(20, 60):
            h.fmu.doStep(k * H, H)
            first.append(h.get(outs))
        h.fmu.setFMUstate(state)
        again = []
        for k in range(20, 60):
            h.fmu.doStep(k * H, H)
            again.append(h.get(outs))
        assert again == first  # bit for bit
        h.fmu.setFMUstate(h.fmu.deSerializeFMUstate(serial))
        h.fmu.doStep(20 * H, H)
        assert h.get(outs) == first[0]
        h.fmu.freeFMUstate(state)


def test_two_instances_in_one_process_are_independent(fmu_dir):
    a, b = Host(fmu_dir / "WheelRail.fmu", "a"), Host(fmu_dir / "WheelRail.fmu", "b")
    try:
        a.init({"y0": 1e-3, "lambda_e": 0.1})
        b.init({"y0": -2e-3, "lambda_e": 0.3})
        for h in (a, b):
            h.set({"v": 40.0})
        for k in range(100):
            a.fmu.doStep(k * H, H)
            b.fmu.doStep(k * H, H)
        ya, yb = a.get(["y"])[0], b.get(["y"])[0]
    finally:
        a.close()
        b.close()
    for y0, lam, got in ((1e-3, 0.1, ya), (-2e-3, 0.3, yb)):
        unit = WheelsetUnit(BogieParams(lambda_e=lam), 1.25)
        unit.initial_state(y=y0)
        ports = [40.0] + [0.0] * 8
        unit.start(ports)
        for _ in range(100):
            out = unit.step(ports, H)
        assert got == pytest.approx(out[0], rel=RTOL)
