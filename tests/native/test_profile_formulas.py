"""The profile contact law's C twins (profile.c) against the core, called through ctypes.

The native profile WheelRail reads its law table (ProfileContactLaw.to_csv) and evaluates the law in C:
the table's rows (bogie_core.wheelrail.wheelset.ProfileContactLaw.from_csv), the interpolation between
them (``row``, uniform and non-uniform tables: the same arithmetic, so the same bits), Polach's creep forces
(bogie_core.wheelrail.polach.translational_forces, to 1e-13 relative on a grid over seven decades of
creepage), the forces and moments on the wheelset (``components``, linear and Polach creep) and the law's
Jacobian at the centre (``centred``, the linear part of the exponential integrator, bit for bit).
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from bogie_core.wheelrail.geometry import Track
from bogie_core.wheelrail.polach import translational_forces
from bogie_core.wheelrail.profiles import conical_wheel, knife_edge_rail
from bogie_core.wheelrail.wheelset import ProfileContactLaw
from tests.native.test_formulas import compiled

D = ctypes.c_double
P0, F_XI, F_ETA, L0, R0 = 206.0e3, 8.624e6, 8.144e6, 0.75, 0.46
#: Polach's forces in C against the core, relative to the force's magnitude
POLACH_RTOL = 1e-13


class Centred(ctypes.Structure):
    _fields_ = [("f_xi", D), ("f_eta", D), ("lambda_e", D), ("k_gy", D), ("k_gpsi", D)]


class Law(ctypes.Structure):
    _fields_ = [("n", ctypes.c_long), ("y", ctypes.POINTER(D)), ("c", ctypes.POINTER(D)), ("uniform", ctypes.c_int),
                ("axle_load", D), ("l_0", D), ("r_0", D), ("mu", D), ("polach", ctypes.c_int)]


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    so = compiled(tmp_path_factory, ("profile.c", "stepper.c", "track.c", "assess.c"))
    so.bn_law_load.argtypes = [ctypes.POINTER(Law), ctypes.c_char_p, ctypes.c_char_p, D, D, D, ctypes.c_char_p,
                               ctypes.c_size_t]
    so.bn_law_row.argtypes = [ctypes.POINTER(Law), D, ctypes.POINTER(D)]
    so.bn_polach.argtypes = [D, D, D, D, D, ctypes.POINTER(D), ctypes.POINTER(D)]
    so.bn_law_components.argtypes = [ctypes.POINTER(Law), D, D, D, D, D, ctypes.POINTER(D)]
    so.bn_law_free.argtypes = [ctypes.POINTER(Law)]
    so.bn_law_centred.argtypes = [ctypes.POINTER(Law), D, ctypes.POINTER(Centred)]
    return so


def _cone_law(creep: str = "linear", y=None) -> ProfileContactLaw:
    """A coned wheel on knife-edge rails: a table of a few hundred rows with creep coefficients from Hertz."""
    track = Track(conical_wheel(0.15), knife_edge_rail(), 1.435, 1.360, 0.0, R0)
    law = ProfileContactLaw.from_track(track, P0, y_max=10e-3, y_step=0.1e-3, creep=creep, mu=0.3,
                                       coefficients=(F_XI, F_ETA))
    if y is None:
        return law
    cols = np.array([np.interp(y, law.y, c) for c in law.columns])
    cols[3:7] *= 1.0 + 0.1 * np.sin(np.arange(y.size))[None, :]  # per-row coefficients, not constants
    return ProfileContactLaw(y, cols, P0, L0, R0, creep, 0.3)


def _load(lib, law: ProfileContactLaw, path) -> Law:
    law.to_csv(path)
    c = Law()
    msg = ctypes.create_string_buffer(512)
    assert lib.bn_law_load(ctypes.byref(c), str(path).encode(), b"contact_table", P0, F_XI, F_ETA, msg, 512) == 0, \
        msg.value
    c.axle_load, c.l_0, c.r_0, c.mu, c.polach = law.axle_load, law.l_0, law.r_0, law.mu, law.creep == "polach"
    return c


def _nonuniform() -> np.ndarray:
    u = np.linspace(-1.0, 1.0, 161)
    return 10e-3 * np.sign(u) * np.abs(u) ** 1.5 + 1e-6 * u  # strictly increasing, denser at the centre


@pytest.mark.parametrize("y", [None, _nonuniform()], ids=["uniform", "non-uniform"])
def test_the_table_read_in_c_interpolates_as_the_core_bit_for_bit(lib, tmp_path, y):
    law = _cone_law(y=y)
    c = _load(lib, law, tmp_path / "law.csv")
    try:
        assert c.n == law.y.size and bool(c.uniform) == (y is None)
        rng = np.random.default_rng(3)
        ys = np.concatenate([rng.uniform(law.y[0], law.y[-1], 300), law.y[:5], law.y[-5:], [0.0]])
        row = (D * 9)()
        for yy in ys:
            assert lib.bn_law_row(ctypes.byref(c), yy, row) == 0
            assert np.array_equal(np.array(row[:]), law.row(yy)), yy
        for outside in (law.y[0] - 1e-9, law.y[-1] + 1e-9, float("nan")):
            assert lib.bn_law_row(ctypes.byref(c), outside, row) == -1
    finally:
        lib.bn_law_free(ctypes.byref(c))


def test_polach_in_c_equals_the_core(lib):
    fx, fy = D(), D()
    creepages = np.concatenate([-np.logspace(-7, 0, 15), [0.0], np.logspace(-7, 0, 15)])
    for f_xi, f_eta in ((F_XI, F_ETA), (3.1e6, 9.7e6)):
        for mu_n in (1.0e3, 4.1e4):
            for nu_x in creepages:
                for nu_y in creepages:
                    want = translational_forces(f_xi, f_eta, mu_n, nu_x, nu_y)
                    lib.bn_polach(f_xi, f_eta, mu_n, nu_x, nu_y, ctypes.byref(fx), ctypes.byref(fy))
                    size = max(abs(want[0]), abs(want[1]))
                    err = max(abs(fx.value - want[0]), abs(fy.value - want[1]))
                    assert err <= POLACH_RTOL * size, (f_xi, f_eta, mu_n, nu_x, nu_y, want, (fx.value, fy.value))
    # the grid reaches both the linear range and saturation
    small = translational_forces(F_XI, F_ETA, 4.1e4, 1e-7, 0.0)[0]
    assert small == pytest.approx(-F_XI * 1e-7, rel=1e-6)  # linear at small creepage: the grid's lower end
    assert abs(translational_forces(F_XI, F_ETA, 4.1e4, 1.0, 0.0)[0]) == pytest.approx(4.1e4, rel=1e-4)


@pytest.mark.parametrize("creep", ["linear", "polach"])
def test_forces_and_moments_in_c_equal_the_core(lib, tmp_path, creep):
    law = _cone_law(creep, y=_nonuniform())
    c = _load(lib, law, tmp_path / "law.csv")
    out = (D * 4)()
    rng = np.random.default_rng(5)
    try:
        for _ in range(200):
            state = (rng.uniform(-9e-3, 9e-3), rng.uniform(-0.1, 0.1), rng.uniform(-5e-3, 5e-3),
                     rng.uniform(-0.1, 0.1), rng.uniform(5.0, 80.0))
            assert lib.bn_law_components(ctypes.byref(c), *state, out) == 0
            want = np.array(law.components(*state))
            scale = np.abs(want).max()
            np.testing.assert_allclose(np.array(out[:]), want, rtol=0, atol=POLACH_RTOL * scale, err_msg=str(state))
    finally:
        lib.bn_law_free(ctypes.byref(c))


@pytest.mark.parametrize("y", [None, _nonuniform()], ids=["uniform", "non-uniform"])
def test_the_centred_law_in_c_is_the_core_one_bit_for_bit(lib, tmp_path, y):
    from bogie_core.wheelrail.wheelset import CENTRED_DY

    law = _cone_law("polach", y=y)
    c = _load(lib, law, tmp_path / "law.csv")
    got = Centred()
    try:
        assert lib.bn_law_centred(ctypes.byref(c), CENTRED_DY, ctypes.byref(got)) == 0
    finally:
        lib.bn_law_free(ctypes.byref(c))
    want = law.centred()
    for name in ("f_xi", "f_eta", "lambda_e", "k_gy", "k_gpsi"):
        assert getattr(got, name) == getattr(want, name), name
    assert want.lambda_e > 0.1 and want.k_gy != 0.0 and want.k_gpsi != 0.0  # not trivially zero
