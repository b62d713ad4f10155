"""The few formulas that live in the C runtime, against the core on random values to 1e-12.

The runtime holds no equation of the bogie (those are generated from the
core, test_one_source.py), but it does hold numerical pieces of
bogie_core.partition and bogie_core.track: the flange law's contact regions,
the cubic Hermite bound of the graze test, the matrix exponential, the
not-a-knot spline of a track file and the cubic rail input over a step. Each
is compiled from the FMU's sources and called through ctypes.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess

import numpy as np
import pytest
from scipy.linalg import expm

from bogie_core.contact import ContactLaw
from bogie_core.parameters import BogieParams
from bogie_core.partition import hermite_max
from bogie_core.track import SampledTrack, track_csv_text
from bogie_core.units import WheelsetUnit
from bogie_native.pack import C_DIR, CFLAGS

D = ctypes.c_double


class Track(ctypes.Structure):
    _fields_ = [("n", ctypes.c_long), ("x", ctypes.POINTER(D)), ("c", ctypes.POINTER(D)), ("lo", D), ("hi", D),
                ("inv_ds", D)]


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    out = tmp_path_factory.mktemp("formulas") / "libformulas.so"
    subprocess.run([cc, *CFLAGS, "-fPIC", "-shared", f"-I{C_DIR}", str(C_DIR / "stepper.c"), str(C_DIR / "track.c"),
                    "-o", str(out), "-lm"], check=True)
    so = ctypes.CDLL(str(out))
    so.bn_hermite_max.restype = D
    so.bn_hermite_max.argtypes = [D] * 5
    so.bn_classify.restype = ctypes.c_int
    so.bn_classify.argtypes = [D] * 5
    so.bn_expm.argtypes = [ctypes.c_int, ctypes.POINTER(D), ctypes.POINTER(D)]
    so.bn_track_load.argtypes = [ctypes.POINTER(Track), ctypes.c_char_p, D, ctypes.c_char_p, ctypes.c_size_t]
    so.bn_track_derivatives.argtypes = [ctypes.POINTER(Track), D, ctypes.POINTER(D)]
    so.bn_track_hermite.argtypes = [ctypes.POINTER(D), ctypes.POINTER(D), D, D, ctypes.POINTER(D)]
    return so


def test_hermite_max(lib):
    rng = np.random.default_rng(1)
    for _ in range(2000):
        args = rng.normal(size=4) * 10.0 ** rng.uniform(-6, 0, size=4)
        tau = 10.0 ** rng.uniform(-5, -1)
        want = hermite_max(*args, tau)
        assert lib.bn_hermite_max(*args, tau) == pytest.approx(want, rel=1e-12, abs=1e-300)


def test_flange_regions(lib):
    """Region of the piecewise-linear flange law (BlockStepper._classify) at random states and laws."""
    rng = np.random.default_rng(2)
    for _ in range(4000):
        law = ContactLaw.from_params(BogieParams(delta=rng.uniform(0.0, 0.01), c_r=rng.choice([0.0, 1e5]),
                                                 k_r=rng.uniform(1e6, 1e8)))
        y_r, yd_r = rng.uniform(-0.012, 0.012), rng.normal() * 0.5
        f = law.flange(y_r, yd_r)
        side = lib.bn_classify(y_r, yd_r, law.k_r, law.c_r, law.delta)
        # region +1/-1 exactly where the core's flange force acts (pushes back)
        assert (side != 0) == (f != 0.0), (y_r, yd_r)
        if side:
            assert np.sign(f) == -side


def test_matrix_exponential(lib):
    rng = np.random.default_rng(3)
    for n in (1, 4, 12, 24):
        for scale in (1e-3, 1.0, 30.0, 100.0):
            A = rng.normal(size=(n, n)) * scale / np.sqrt(n)
            out = (D * (n * n))()
            assert lib.bn_expm(n, (D * (n * n))(*A.ravel()), out) == 0
            want = expm(A)
            np.testing.assert_allclose(np.array(out).reshape(n, n), want, rtol=0,
                                       atol=1e-12 * np.abs(want).max() * max(1.0, scale / 30.0))


@pytest.mark.parametrize("uniform", [True, False])
def test_track_spline_and_rail_input(lib, tmp_path, uniform):
    rng = np.random.default_rng(4)
    s = np.arange(0.0, 200.0, 0.25) if uniform else np.cumsum(rng.uniform(0.1, 0.5, size=600))
    y = 1e-3 * np.sin(s / 7.0) + 2e-4 * rng.normal(size=s.size)
    path = tmp_path / "track.csv"
    path.write_text(track_csv_text(s, y))
    core = SampledTrack(s, y)
    t = Track()
    msg = ctypes.create_string_buffer(512)
    assert lib.bn_track_load(ctypes.byref(t), str(path).encode(), 1e-9, msg, 512) == 0, msg.value
    assert (t.inv_ds != 0) == uniform
    out = (D * 3)()
    for x in np.concatenate([rng.uniform(s[0] - 5, s[-1] + 5, size=3000), s]):
        lib.bn_track_derivatives(ctypes.byref(t), x, out)
        want = core.derivatives(float(x))
        np.testing.assert_allclose(list(out), want, rtol=1e-12, atol=1e-15, err_msg=f"s = {x!r}")
    # the cubic rail input of one step (WheelsetUnit.step) from the track at both ends
    unit = WheelsetUnit(BogieParams(), 1.25, core)
    for _ in range(50):
        v, h = rng.uniform(5.0, 90.0), rng.choice([0.001, 0.005, 0.01])
        unit.s = rng.uniform(s[0], s[-1] - 2)
        unit._track_now = core.derivatives(unit.s)
        now = (D * 3)(*unit._track_now)
        nxt = (D * 3)(*core.derivatives(unit.s + v * h))
        unit.step([v] + [0.0] * (len(unit.INPUTS) - 1), h)
        coef = (D * 4)()
        lib.bn_track_hermite(now, nxt, v, h, coef)
        want = unit.stepper.ext[unit._track_at:unit._track_at + 4]
        np.testing.assert_allclose(list(coef), want, rtol=1e-12, atol=1e-15)
