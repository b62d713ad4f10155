"""The locomotive assembly (bogie_core.locomotive) and its car body unit against independent
references: the single bogie with the car body held fixed, analytic secondary-suspension
stiffness, rigid translation, Klingel's limit for a three-axle bogie, mass conservation of the
h = 0 lumping, the port conventions of the frame and car-body units against the monolithic
accelerations, and the documented derivation of every assumed scenario value."""

import math
from dataclasses import fields, replace

import numpy as np
import pytest

from bogie_core.bogie import bogie_model
from bogie_core.linear import eigenvalues, modes
from bogie_core.locomotive import (
    CarBodyParams,
    Locomotive,
    conicity_for_frequency,
    gravitational_stiffnesses,
    locomotive_model,
    lumped_frame,
    rigid_bogie_wavelength,
)
from bogie_core.multibody import block
from bogie_core.parameters import DRIVE_PRESETS, BogieParams, ModalDrive, PhysicalDrive
from bogie_core.units import CarBodyUnit, FrameUnit, kin
from bogie_cosim.scenario import read_with_includes

P = BogieParams()
THREE = (2.0, 0.0, -2.0)
CB = CarBodyParams()


def _loco(p=P, x_axles=THREE, carbody=CB, drive=None):
    return Locomotive.with_drive(p, x_axles, carbody, drive)


def test_body_count_and_names():
    m = locomotive_model(_loco(drive=DRIVE_PRESETS["A"]))
    assert m.n == 2 * 15  # 1 car body, 2 frames, 6 wheelsets, 6 drives
    names = [b.name for b in m.bodies]
    assert names[:6] == [f"wheelset_{k}" for k in range(1, 7)]
    assert {"frame_1", "frame_2", "carbody", *(f"drive_{k}" for k in range(1, 7))} <= set(names)
    assert [b.x for b in m.prescribed] == pytest.approx([8.525, 6.525, 4.525, -4.525, -6.525, -8.525])


@pytest.mark.parametrize("drive", [None, ModalDrive(3.0, 0.3), DRIVE_PRESETS["A"]])
def test_fixed_car_body_gives_two_copies_of_the_bogie(drive):
    """With a car body of (nearly) infinite inertia the bogies decouple: each is bogie_model."""
    heavy = CarBodyParams(m_c=1e18, I_c=1e22)
    loco = _loco(x_axles=(P.b, -P.b), carbody=heavy, drive=drive)
    v = 55.0
    got = list(eigenvalues(locomotive_model(loco), v))
    single = eigenvalues(bogie_model(P, "flexible" if drive else "none", drive, drive), v)
    expected = np.concatenate([single, single, [0, 0, 0, 0]])
    assert len(got) == len(expected)
    scale = np.abs(expected).max()
    for lam in expected:  # match every expected eigenvalue with its nearest, without replacement
        k = int(np.argmin(np.abs(np.array(got) - lam)))
        assert abs(got.pop(k) - lam) < 1e-6 * scale


def test_car_body_block_has_the_analytic_secondary_stiffness():
    """Frames prescribed: K = [[2 k_sy, 0], [0, 2 k_sy a² + 2 k_sx l_2²]], C likewise (docs/model.md §4)."""
    p = P.with_(k_sy=0.43e6, k_sx=0.5e6, c_sy=50e3, c_sx=0.9e6)
    model = block(locomotive_model(_loco(p)), ["carbody"])
    a = CB.x_pivot1
    np.testing.assert_allclose(model.K, [[2 * p.k_sy, 0], [0, 2 * p.k_sy * a**2 + 2 * p.k_sx * p.l_2**2]])
    np.testing.assert_allclose(model.C(50.0), [[2 * p.c_sy, 0], [0, 2 * p.c_sy * a**2 + 2 * p.c_sx * p.l_2**2]])


def test_rigid_translation_is_force_free():
    """All elements act on relative motion: a lateral shift of every body and rail costs nothing."""
    model = locomotive_model(_loco(drive=DRIVE_PRESETS["B"]))
    n_all = model.n + model.n_prescribed
    shift = np.zeros(n_all)
    shift[0::2] = 1.0
    K_all = np.hstack([model.K, model.K_in])
    np.testing.assert_allclose(K_all @ shift, 0.0, atol=1e-6 * np.abs(K_all).max())


@pytest.mark.parametrize("x_axles", [THREE, (2.075, -0.075, -2.075), (P.b, -P.b)])
def test_rigid_three_axle_bogie_tends_to_klingel(x_axles):
    """Massless wheelsets held rigidly in massless frames hunt at v / λ of rigid_bogie_wavelength."""
    p = P.with_(m_w=1e-3, I_w=1e-3, m_f=1e-3, I_f=1e-3, k_py=1e11, k_px=1e11, k_gy=0.0, k_gpsi=0.0,
                k_sx=0.0, k_sy=0.0, c_sx=0.0, c_sy=0.0)
    model = locomotive_model(_loco(p, x_axles))
    v = 40.0
    freqs = [m.frequency_hz for m in modes(model, v) if 0 < m.frequency_hz < 10]
    f_b = v / rigid_bogie_wavelength(p, x_axles)
    assert min(abs(f - f_b) for f in freqs) / f_b < 1e-3


def test_wavelength_reduces_to_klingel_for_two_axles_and_equal_creep():
    from bogie_core.linear import klingel_wavelength

    p = P.with_(f_eta=P.f_xi)
    assert rigid_bogie_wavelength(p, (p.b, -p.b)) == pytest.approx(klingel_wavelength(p, bogie=True), rel=1e-12)
    v = 200 / 3.6
    lam = conicity_for_frequency(P, THREE, v, 2.0)
    assert v / rigid_bogie_wavelength(P.with_(lambda_e=lam), THREE) == pytest.approx(2.0, rel=1e-12)


def test_rigid_drives_lumped_conserve_mass_and_inertia():
    """h = 0: the drive bodies disappear into the frames; total mass and frame inertia add up."""
    flexible = _loco(drive=DRIVE_PRESETS["A"])
    rigid = _loco(drive=replace(DRIVE_PRESETS["A"], h=0.0))
    m_flex, m_rigid = locomotive_model(flexible), locomotive_model(rigid)
    assert m_rigid.n == m_flex.n - 12
    assert np.trace(m_rigid.M[0::2, 0::2]) == pytest.approx(np.trace(m_flex.M[0::2, 0::2]), rel=1e-12)
    d = DRIVE_PRESETS["A"]
    x_g = [x + d.offset(d.l_2) for x in THREE]  # drive centres of mass ahead of the frame centre
    rf = lumped_frame(P, THREE, rigid.bogie_drives(1))
    assert rf.mass == pytest.approx(P.m_f + 3 * d.m_d)
    x_cm = 3 * d.m_d * np.mean(x_g) / rf.mass  # the frame sits at the bogie centre
    assert rf.x_cm == pytest.approx(x_cm)
    # inertia about the assembly's centre of mass (parallel axis theorem)
    assert rf.inertia == pytest.approx(P.I_f + P.m_f * x_cm**2 + 3 * d.I_d
                                       + d.m_d * sum((x - x_cm) ** 2 for x in x_g))
    frame = m_rigid.body("frame_1")
    assert (frame.mass, frame.inertia) == pytest.approx((rf.mass, rf.inertia))
    assert frame.x == pytest.approx(rigid.carbody.x_pivot1 + rf.x_cm)
    assert locomotive_model(rigid, lump=False).body("frame_1").mass == P.m_f


def test_frame_and_car_body_units_reproduce_the_monolithic_accelerations():
    """Port conventions: the frame's carbody.F / carbody.M (force at the pivot, moment about it),
    fed to the car body unit, and the car body's pivot kinematics, fed to the frame, give the
    monolithic accelerations of frame and car body for a random state (no drives)."""
    p = P.with_(k_sy=0.43e6, k_sx=0.5e6, c_sy=50e3, c_sx=0.9e6, m_f=10779.0, I_f=37444.0)
    loco = _loco(p)
    model = locomotive_model(loco)
    rng = np.random.default_rng(3)
    q, qd = rng.normal(0, 1e-3, model.n), rng.normal(0, 1e-2, model.n)
    qdd = -(model.K @ q + model.C(50.0) @ qd) / np.diag(model.M)

    def get(vec, body, c):
        return vec[model.dof(body, c)]

    cb = CarBodyUnit(CB.m_c, CB.I_c, CB.pivots)
    cb.initial_state(get(q, "carbody", "y"), get(q, "carbody", "psi"), get(qd, "carbody", "y"),
                     get(qd, "carbody", "psi"))
    cb_out = dict(zip(CarBodyUnit.OUTPUTS, cb.start([0.0] * len(CarBodyUnit.INPUTS))))
    forces = {}
    for j in (1, 2):
        frame = FrameUnit(p, THREE)
        f = f"frame_{j}"
        frame.initial_state(get(q, f, "y"), get(q, f, "psi"), get(qd, f, "y"), get(qd, f, "psi"))
        ports = dict.fromkeys(FrameUnit.INPUTS, 0.0)
        for i in range(1, 4):
            w = f"wheelset_{3 * (j - 1) + i}"
            for c in ("y", "psi"):
                ports[f"wheelset{i}.{c}"], ports[f"der(wheelset{i}.{c})"] = get(q, w, c), get(qd, w, c)
        for name, src in zip(kin("carbody.y"), kin(f"pivot{j}.y")):
            ports[name] = cb_out[src]
        for name, src in zip(kin("carbody.psi"), kin("psi")):
            ports[name] = cb_out[src]
        out = dict(zip(FrameUnit.OUTPUTS, frame.start([ports[n] for n in FrameUnit.INPUTS])))
        assert out["der(y,2)"] == pytest.approx(get(qdd, f, "y"), rel=1e-9)
        assert out["der(psi,2)"] == pytest.approx(get(qdd, f, "psi"), rel=1e-9)
        forces |= {f"bogie{j}.F": out["carbody.F"], f"der(bogie{j}.F)": out["der(carbody.F)"],
                   f"bogie{j}.M": out["carbody.M"], f"der(bogie{j}.M)": out["der(carbody.M)"]}
    cb_out = dict(zip(CarBodyUnit.OUTPUTS, cb.start([forces[n] for n in CarBodyUnit.INPUTS])))
    assert cb_out["der(y,2)"] == pytest.approx(get(qdd, "carbody", "y"), rel=1e-9)
    assert cb_out["der(psi,2)"] == pytest.approx(get(qdd, "carbody", "psi"), rel=1e-9)
    a = CB.x_pivot1
    assert cb_out["pivot1.y"] == pytest.approx(get(q, "carbody", "y") + a * get(q, "carbody", "psi"), rel=1e-12)


def test_car_body_unit_integrates_a_force_ramp_exactly():
    """F(t) = F0 + Ḟ t at pivot 1: y = F0 t²/2m + Ḟ t³/6m, ψ = x_p (…)/I (exact, any step)."""
    m_c, I_c, xp = 6e4, 2.5e6, (6.5, -6.0)
    unit = CarBodyUnit(m_c, I_c, xp)
    F0, dF, M0 = 2e3, 5e2, 3e3
    ports = [F0, dF, M0, 0.0, 0.0, 0.0, 0.0, 0.0]
    unit.start(ports)
    t = 0.0
    for _ in range(7):
        ports = [F0 + dF * t, dF, M0, 0.0, 0.0, 0.0, 0.0, 0.0]
        out = unit.step(ports, 0.3)
        t += 0.3
    s = F0 * t**2 / 2 + dF * t**3 / 6
    assert out[0] == pytest.approx(s / m_c, rel=1e-12)
    assert out[3] == pytest.approx((xp[0] * s + M0 * t**2 / 2) / I_c, rel=1e-12)
    assert out[9] == pytest.approx(out[0] + xp[1] * out[3], rel=1e-12)


# -- the scenario values and their documented derivation (docs/locomotive.md) --------------------

TABLE3 = {  # paper Table 3: wheel bases (m), bogie base (m), k_px, k_py, k_sy (N/m), drive
    1: ((2.0, 2.0), 13.05, 28.67e6, 3.67e6, 0.428e6, "A"),
    2: ((2.15, 2.0), 11.76, 28.7e6, 3.74e6, 0.426e6, "B"),
}


def _start_values(fmu) -> dict[str, float]:
    """The start values of an FMU's parameters, from its model description."""
    from fmpy import read_model_description

    return {v.name: float(v.start) for v in read_model_description(str(fmu)).modelVariables
            if v.causality == "parameter" and v.start is not None and v.type in ("Real", "Integer")}


def _scenario(scenarios, n):
    data = read_with_includes(scenarios / f"locomotive{n}.toml")
    shared = data["parameters"]
    inst = {name: spec.get("parameters", {}) for name, spec in data["instances"].items()}
    return shared, inst


@pytest.mark.parametrize("n", [1, 2])
def test_scenario_values_follow_the_documented_assumptions(scenarios, fmu_dir, n):
    shared, inst = _scenario(scenarios, n)
    defaults = _start_values(fmu_dir / "DriveUnit.fmu")  # what a field the scenario leaves unset takes
    wheel_bases, bogie_base, k_px, k_py, k_sy, preset = TABLE3[n]
    drive = DRIVE_PRESETS[preset]
    x_axles = (shared["x_axle1"], shared["x_axle2"], shared["x_axle3"])
    cb = inst["carbody"]
    # Table 3 as given
    assert (x_axles[0] - x_axles[1], x_axles[1] - x_axles[2]) == pytest.approx(wheel_bases)
    assert x_axles[0] == pytest.approx(-x_axles[2])  # bogie centre midway between the outer axles
    assert cb["x_pivot1"] - cb["x_pivot2"] == pytest.approx(bogie_base)
    assert cb["x_pivot1"] == pytest.approx(-cb["x_pivot2"])  # car body centre midway between the pivots
    assert (shared["k_px"], shared["k_py"], shared["k_sy"], shared["k_sx"]) == (k_px, k_py, k_sy, k_sy)
    # Table 2 drive on every axle, sigma = +1
    for f in fields(PhysicalDrive):
        value = shared.get(f.name, inst["drive_1"].get(f.name, defaults[f.name]))
        assert value == pytest.approx(getattr(drive, f.name)), f.name
    assert shared["sigma"] == 1 and shared["parameterization"] == "physical"
    # axle positions = pivots + wheel base, for the track delay of every wheelset
    x_all = [xb + xi for xb in (cb["x_pivot1"], cb["x_pivot2"]) for xi in x_axles]
    for k, x in enumerate(x_all, start=1):
        assert inst[f"wheelset_{k}"]["x"] == pytest.approx(x, abs=1e-9)
        assert inst[f"drive_{k}"]["x"] == pytest.approx(x, abs=1e-9)
        for name in ("l_1", "l_2"):
            assert inst[f"drive_{k}"][name] == getattr(drive, name)
    # three-axle frame scaled from Table 1: mass x 3/2, inertia x 3/2 x (b_outer / b)^2
    assert shared["m_f"] == pytest.approx(1.5 * P.m_f)
    assert shared["I_f"] == pytest.approx(1.5 * P.I_f * (x_axles[0] / P.b) ** 2, rel=1e-6)
    # car body: 6 x 21 t less two bogies; uniform box of length bogie base + 2 x 4.5 m, width 3 m
    bogie_mass = shared["m_f"] + 3 * P.m_w + 3 * drive.m_d
    assert cb["m_c"] + 2 * bogie_mass == pytest.approx(6 * 21000.0)
    assert cb["I_c"] == pytest.approx(cb["m_c"] * ((bogie_base + 9.0) ** 2 + 3.0**2) / 12, rel=1e-6)
    # conicity: rigid-bogie kinematic hunting about 2 Hz at 200 km/h; k_gy, k_gpsi consistent with it
    p = P.with_(lambda_e=shared["lambda_e"])
    f_kin = (200 / 3.6) / rigid_bogie_wavelength(p, x_axles)
    assert f_kin == pytest.approx(2.0, rel=0.05)
    k_gy, k_gpsi = gravitational_stiffnesses(P, shared["lambda_e"])
    assert (shared["k_gy"], shared["k_gpsi"]) == pytest.approx((k_gy, k_gpsi), rel=1e-5)


def test_gravitational_stiffness_relations_reproduce_table_1():
    k_gy, k_gpsi = gravitational_stiffnesses(P, 0.15)
    assert k_gy == pytest.approx(P.k_gy, rel=0.003)
    assert k_gpsi == pytest.approx(P.k_gpsi, rel=0.003)
    assert math.isclose(P.P_0, 21e3 * 9.81)
