"""The profile contact law (docs/contact.md §8) against the linear law of docs/model.md §3 in its
limits, closed-form cone kinematics, its own symmetry and Polach's saturation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_wheelrail_geometry import _cone_on_knife_edges

from bogie_core.contact import ContactLaw
from bogie_core.wheelrail.geometry import Track, contact_geometry
from bogie_core.wheelrail.profiles import conical_wheel, knife_edge_rail, rail_60e1, s1002
from bogie_core.wheelrail.wheelset import ContactTableError, ProfileContactLaw

P0 = 206.0e3          # axle load, N
F_XI, F_ETA = 8.624e6, 8.144e6
LAM = 0.15            # the conicity of the exact (lift) cone
#: the cone of the rigid-wheelset tests (the library's rigid cone kinematics is within 1e-13 rad of the
#: closed form at this conicity, 2e-7 rad at 0.15)
LAM_RIGID = 0.05
R0 = 0.46
GAUGE, FLANGE_BACK = 1.435, 1.360
Y = np.arange(-200, 201) * 0.05e-3
RNG = np.random.default_rng(7)
#: random states (y, ẏ, ψ, ψ̇, v) within ±6 mm, ±0.1 m/s, ±5 mrad, ±0.1 rad/s, 20..80 m/s
STATES = np.column_stack([RNG.uniform(-6e-3, 6e-3, 40), RNG.uniform(-0.1, 0.1, 40), RNG.uniform(-5e-3, 5e-3, 40),
                          RNG.uniform(-0.1, 0.1, 40), RNG.uniform(20, 80, 40)])


def _cone(kinematics: str, lam: float = LAM) -> ProfileContactLaw:
    track = Track(conical_wheel(lam), knife_edge_rail(), GAUGE, FLANGE_BACK, 0.0, R0)
    return ProfileContactLaw.from_geometry(contact_geometry(track, Y, kinematics=kinematics), P0,
                                           coefficients=(F_XI, F_ETA))


def _s1002(creep: str = "polach") -> ProfileContactLaw:
    track = Track(s1002(), rail_60e1(), GAUGE, FLANGE_BACK, 1.0 / 40.0, 0.625)
    return ProfileContactLaw.from_geometry(contact_geometry(track, np.arange(-200, 201) * 0.05e-3), P0, creep=creep)


def test_cone_on_knife_edges_is_the_linear_law_to_round_off():
    """Wheels lowered onto knife-edge rails (no roll in the contact angles): Δr = 2λy and tan γ = λ on
    both wheels, so the law is docs/model.md §3 with k_gy = 0 and k_gψ = -P_0 λ l_0, at any amplitude."""
    law = _cone("lift")
    ref = ContactLaw(F_XI, F_ETA, law.l_0, law.r_0, LAM, 0.0, -P0 * LAM * law.l_0, 0.0, math.inf, 0.0)
    for y, yd, psi, psid, v in STATES:
        F, M = law.forces(y, yd, psi, psid, v)
        Fc, Mc = ref.creep(y, yd, psi, psid, v)
        Fg, Mg = ref.gravity(y, psi)
        assert pytest.approx(Fc + Fg, rel=1e-12, abs=1e-7) == F
        assert pytest.approx(Mc + Mg, rel=1e-12, abs=1e-7) == M


def _cone_roll(y: float) -> float:
    """Roll of the rigid coned wheelset on knife-edge rails from the closed-form kinematics."""
    return _cone_on_knife_edges(LAM_RIGID, y)[1]


@pytest.mark.parametrize("y", [0.5e-3, 2e-3, 5e-3])
def test_gravitational_force_follows_from_the_rolled_contact_angles(y):
    """Rigid wheelset: the roll φ tilts both contact angles (atan λ ± φ); the normal forces' lateral
    component is Q (tan γ_r - tan γ_l), the gravitational stiffness without a parameter."""
    law = _cone("rigid", LAM_RIGID)
    phi = _cone_roll(y)
    a = math.atan(LAM_RIGID)
    expected = 0.5 * P0 * (math.tan(a - phi) - math.tan(a + phi))
    F, _ = law.forces(y, 0.0, 0.0, 0.0, 50.0)  # ν_y = 0: no lateral creep force
    assert pytest.approx(expected, rel=1e-9) == F


def _central_jacobian(law: ProfileContactLaw, v: float) -> np.ndarray:
    """d(F, M)/d(y, ẏ, ψ, ψ̇) of ``law`` at the centre and speed v by central differences."""
    h = np.array([1e-6, 1e-5, 1e-6, 1e-5])
    J = np.empty((2, 4))
    for j in range(4):
        d = np.zeros(4)
        d[j] = h[j]
        J[:, j] = (np.array(law.forces(*d, v)) - np.array(law.forces(*-d, v))) / (2 * h[j])
    return J


def _linear_jacobian(lin: ContactLaw, v: float) -> np.ndarray:
    """d(F, M)/d(y, ẏ, ψ, ψ̇) of the linear law ``lin`` (creep and gravity) at speed v."""
    K, C = lin.stiffness(), lin.damping_times_speed() / v
    return -np.array([[K[0, 0], C[0, 0], K[0, 1], C[0, 1]], [K[1, 0], C[1, 0], K[1, 1], C[1, 1]]])


def test_small_amplitude_linearisation_is_the_linear_law_at_the_equivalent_conicity():
    """The Jacobian of the law at the centred position equals the stiffness and damping of
    :meth:`linearised` at a small amplitude (rigid coned wheelset: smooth Δr, roll included)."""
    law = _cone("rigid", LAM_RIGID)
    lin = law.linearised(0.2e-3)
    v = 40.0
    assert pytest.approx(_linear_jacobian(lin, v), rel=2e-4, abs=1e-3) == _central_jacobian(law, v)
    # and the conicity is the rolled cone's: Δr = 2λ(y + r sin φ)/cos φ ≈ 2λy / (1 - λ r_0 / e)
    assert lin.lambda_e == pytest.approx(LAM_RIGID * (1 + R0 * _cone_roll(1e-4) / 1e-4), rel=2e-3)


def test_profile_forces_are_odd_in_the_state():
    """S1002 on 60E1 (symmetric wheelset and track): F and M are odd in (y, ẏ, ψ, ψ̇)."""
    law = _s1002()
    for y, yd, psi, psid, v in STATES:
        F, M = law.forces(y, yd, psi, psid, v)
        Fm, Mm = law.forces(-y, -yd, -psi, -psid, v)
        assert Fm == pytest.approx(-F, rel=1e-7, abs=1e-3)
        assert Mm == pytest.approx(-M, rel=1e-7, abs=1e-3)


def test_polach_saturates_at_mu_n_and_starts_on_the_linear_law():
    """At large lateral creepage each wheel's creep force is μN; at small creepage Polach equals the
    linear law on the same (Hertz) coefficients."""
    law, lin = _s1002("polach"), _s1002("linear")
    v = 50.0
    (_, fyl), (_, fyr), _ = law.wheel_forces(0.0, 0.5 * v, 0.0, 0.0, v)  # ν_y = 0.5
    n_l, n_r = law.normal_forces(0.0)
    assert -fyl == pytest.approx(law.mu * n_l, rel=5e-3)
    assert -fyr == pytest.approx(law.mu * n_r, rel=5e-3)
    for small in ((0.0, 1e-7 * v, 0.0, 0.0, v), (0.0, 0.0, 0.0, 1e-7 * v / law.l_0, v)):  # ν_y, ν_x = 1e-7
        (p_l, p_r), (q_l, q_r) = law.wheel_forces(*small)[:2], lin.wheel_forces(*small)[:2]
        assert p_l == pytest.approx(q_l, rel=1e-3, abs=1e-9)
        assert p_r == pytest.approx(q_r, rel=1e-3, abs=1e-9)


def test_a_contact_table_file_gives_the_same_forces(tmp_path):
    """contact_geometry.csv (9 digits) read back: the same forces with the same coefficients."""
    from bogie_cosim.cli.contact import geometry_csv_text

    track = Track(s1002(), rail_60e1(), GAUGE, FLANGE_BACK, 1.0 / 40.0, 0.625)
    geo = contact_geometry(track, np.arange(-200, 201) * 0.05e-3)
    path = tmp_path / "contact_geometry.csv"
    path.write_text(geometry_csv_text(geo))
    a = ProfileContactLaw.from_geometry(geo, P0, coefficients=(F_XI, F_ETA))
    b = ProfileContactLaw.from_csv(path, P0, (F_XI, F_ETA), a.l_0, a.r_0)
    for state in STATES:
        assert b.forces(*state) == pytest.approx(a.forces(*state), rel=1e-6, abs=1e-2)


def test_bad_tables_and_states_are_refused_in_one_line(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("y_m,delta_r_m,gamma_left_rad\n0,0,0\n")
    with pytest.raises(ContactTableError, match=r"bad\.csv: missing column\(s\) gamma_right_rad"):
        ProfileContactLaw.from_csv(path, P0, (F_XI, F_ETA), 0.75, 0.46)
    path.write_text("y_m,delta_r_m,gamma_left_rad,gamma_right_rad\n-1e-3,0,0,0\n0,x,0,0\n1e-3,0,0,0\n")
    with pytest.raises(ContactTableError, match=r"bad\.csv: line 3 "):
        ProfileContactLaw.from_csv(path, P0, (F_XI, F_ETA), 0.75, 0.46)
    law = _cone("lift")
    with pytest.raises(ContactTableError, match=r"y = 10\.5 mm is outside the contact table \(-10 \.\. 10 mm\)"):
        law.forces(10.5e-3, 0.0, 0.0, 0.0, 50.0)


@pytest.mark.parametrize("creep", ["linear", "polach"])
def test_a_law_table_written_by_to_csv_reads_back_bit_for_bit(tmp_path, creep):
    """to_csv then from_csv: the same y and columns (tan γ, Hertz coefficients and normal forces per row, not
    the given coefficients), so the same forces, whatever the coefficients passed to from_csv."""
    track = Track(s1002(), rail_60e1(), GAUGE, FLANGE_BACK, 1.0 / 40.0, 0.46)
    a = ProfileContactLaw.from_track(track, P0, y_max=10e-3, y_step=0.25e-3, creep=creep, mu=0.35)
    path = tmp_path / "law.csv"
    a.to_csv(path)
    b = ProfileContactLaw.from_csv(path, P0, (1.0, 2.0), a.l_0, a.r_0, creep, 0.35)
    assert np.array_equal(b.y, a.y) and np.array_equal(b.columns, a.columns)
    assert len(set(a.columns[3])) > 1  # Hertz coefficients vary per row: they come from the file
    for state in STATES:
        assert b.forces(*state) == a.forces(*state)


def test_a_contact_table_without_the_law_columns_takes_the_given_coefficients(tmp_path):
    """The contact_geometry.csv columns only: tan of the angle, the given f_ξ, f_η, Q / cos γ."""
    path = tmp_path / "geometry.csv"
    gamma = np.array([-0.02, 0.001, 0.03])
    rows = zip((-1e-3, 0.0, 1e-3), (-1e-4, 0.0, 1e-4), gamma)
    path.write_text("y_m,delta_r_m,gamma_left_rad,gamma_right_rad\n"
                    + "".join(f"{y!r},{d!r},{float(g)!r},{float(-g)!r}\n" for y, d, g in rows))
    law = ProfileContactLaw.from_csv(path, P0, (F_XI, F_ETA), 0.75, 0.46)
    np.testing.assert_array_equal(law.columns[1], np.tan(gamma))
    np.testing.assert_array_equal(law.columns[3:7], np.repeat([[F_XI], [F_XI], [F_ETA], [F_ETA]], 3, axis=1))
    np.testing.assert_array_equal(law.columns[8], 0.5 * P0 / np.cos(-gamma))


def test_a_law_table_keeps_tan_gamma_where_the_tan_of_its_angle_would_round(tmp_path):
    """tan(atan(t)) != t for about one in five numbers: the table stores tan γ beside the angle."""
    rng = np.random.default_rng(1)
    y = np.linspace(-5e-3, 5e-3, 101)
    columns = np.vstack([1e-3 * rng.normal(size=(1, y.size)), rng.uniform(-1.5, 1.5, (2, y.size)),
                         rng.uniform(1e6, 1e7, (4, y.size)), rng.uniform(1e5, 2e5, (2, y.size))])
    assert np.any(np.tan(np.arctan(columns[1])) != columns[1])
    path = tmp_path / "law.csv"
    ProfileContactLaw(y, columns, P0, 0.75, 0.46).to_csv(path)
    assert np.array_equal(ProfileContactLaw.from_csv(path, P0, (F_XI, F_ETA), 0.75, 0.46).columns, columns)


@pytest.mark.parametrize("creep", ["polach", "linear"])
def test_fast_components_equal_the_components(creep):
    """The fast path on Python floats (Polach's forces inlined) against :meth:`components` (numpy rows,
    polach.translational_forces) bit for bit on S1002/60E1 over ±10 mm (the flange rows beyond 6.3 mm
    included), at random creepages; on a uniform and a non-uniform table."""
    uniform = _s1002(creep)
    keep = np.sort(np.unique(np.r_[0, RNG.choice(uniform.y.size, 300, replace=False), uniform.y.size - 1]))
    irregular = ProfileContactLaw(uniform.y[keep], uniform.columns[:, keep], P0, uniform.l_0, uniform.r_0, creep)
    assert uniform._uniform and not irregular._uniform
    rng = np.random.default_rng(3)
    for law in (uniform, irregular):
        for y in np.r_[np.linspace(-10e-3, 10e-3, 801), law.y[[0, -1]]]:
            state = (y, rng.uniform(-0.1, 0.1), rng.uniform(-5e-3, 5e-3), rng.uniform(-0.1, 0.1), rng.uniform(20, 80))
            got, ref = law.fast_components(*state), law.components(*state)
            assert got == ref  # the same operations in the same order: bit for bit
    with pytest.raises(ContactTableError, match=r"y = 10\.5 mm is outside the contact table"):
        uniform.fast_components(10.5e-3, 0.0, 0.0, 0.0, 50.0)


def test_centred_law_of_the_lowered_cone_is_the_linear_law():
    """The lowered cone on knife edges is linear: its Jacobian at the centre is docs/model.md §3 with
    λ, k_gy = 0 and k_gψ = -P_0 λ l_0 (test_cone_on_knife_edges_is_the_linear_law_to_round_off)."""
    law = _cone("lift")
    c = law.centred()
    assert (c.f_xi, c.f_eta, c.l_0, c.r_0) == (F_XI, F_ETA, law.l_0, law.r_0)
    assert c.lambda_e == pytest.approx(LAM, rel=1e-9)
    assert c.k_gy == pytest.approx(0.0, abs=1e-6 * P0)
    assert c.k_gpsi == pytest.approx(-P0 * LAM * law.l_0, rel=1e-12)
    assert c.k_r == 0.0


def test_centred_law_is_the_jacobian_of_the_rolled_cone():
    """Rigid coned wheelset (roll included): the centred law's stiffness and damping are the law's
    Jacobian at the centre by central differences (the same as :meth:`linearised` at a small amplitude)."""
    law = _cone("rigid", LAM_RIGID)
    v = 40.0
    assert pytest.approx(_linear_jacobian(law.centred(), v), rel=1e-6, abs=1e-3) == _central_jacobian(law, v)
