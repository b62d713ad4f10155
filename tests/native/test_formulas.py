"""The few formulas that live in the C runtime, against the core on random values to 1e-12.

The runtime holds no equation of the bogie (those are generated from the
core, test_one_source.py), but it does hold numerical pieces of
bogie_core.partition, bogie_core.track, bogie_core.units and bogie_core.assessment:
the flange law's contact regions, the cubic Hermite bound of the graze test and
the Hermite extrema of the in-step assessment, the matrix exponential, the
not-a-knot spline of a track file, its shortest wavelength and the cubic rail
input over a (sub-)step, the WheelRail's sub-step count, the exact map of the
20 Hz low-pass over a piece (its matrix is the core's, exported) and the 2 m
distance-window mean. Each is compiled from the FMU's sources and called
through ctypes.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess

import numpy as np
import pytest
from scipy.linalg import expm

from bogie_core.assessment import DistanceWindowMean, ExactLowPass
from bogie_core.contact import ContactLaw
from bogie_core.parameters import BogieParams
from bogie_core.partition import hermite_extrema, hermite_max
from bogie_core.track import RUN_IN, SampledTrack, read_track_csv, track_csv_text
from bogie_core.track import Track as IdealTrack
from bogie_core.units import WheelsetUnit
from bogie_native.pack import C_DIR, CFLAGS

D = ctypes.c_double


class Track(ctypes.Structure):
    _fields_ = [("n", ctypes.c_long), ("x", ctypes.POINTER(D)), ("c", ctypes.POINTER(D)), ("lo", D), ("hi", D),
                ("inv_ds", D), ("ds_max", D), ("lambda_min", D), ("y_lo", D), ("y_hi", D), ("run_in", D)]


def compiled(tmp_path_factory, sources: tuple[str, ...]) -> ctypes.CDLL:
    """The runtime's C files ``sources`` as one shared library (the test skips without a C compiler)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    out = tmp_path_factory.mktemp("formulas") / "libformulas.so"
    subprocess.run([cc, *CFLAGS, "-fPIC", "-shared", f"-I{C_DIR}", *(str(C_DIR / f) for f in sources),
                    "-o", str(out), "-lm"], check=True)
    return ctypes.CDLL(str(out))


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    so = compiled(tmp_path_factory, ("stepper.c", "track.c", "assess.c"))
    so.bn_hermite_max.restype = D
    so.bn_hermite_max.argtypes = [D] * 5
    so.bn_classify.restype = ctypes.c_int
    so.bn_classify.argtypes = [D] * 5
    so.bn_expm.argtypes = [ctypes.c_int, ctypes.POINTER(D), ctypes.POINTER(D)]
    so.bn_track_load.argtypes = [ctypes.POINTER(Track), ctypes.c_char_p, D, D, ctypes.c_char_p, ctypes.c_size_t]
    so.bn_track_derivatives.argtypes = [ctypes.POINTER(Track), D, ctypes.POINTER(D)]
    so.bn_track_hermite.argtypes = [ctypes.POINTER(D), ctypes.POINTER(D), D, D, ctypes.POINTER(D)]
    so.bn_track_shortest_wavelength.restype = D
    so.bn_track_shortest_wavelength.argtypes = [ctypes.POINTER(Track)]
    so.bn_hermite_extrema.argtypes = [D] * 5 + [ctypes.POINTER(D)] * 2
    so.bn_substeps.restype = ctypes.c_int
    so.bn_substeps.argtypes = [D] * 5
    so.bn_lowpass_advance.restype = ctypes.c_int
    so.bn_lowpass_advance.argtypes = [ctypes.c_void_p, ctypes.POINTER(D), ctypes.POINTER(D)] + [D] * 5
    so.bn_window_push.restype = ctypes.c_int
    so.bn_window_push.argtypes = [ctypes.c_void_p, D, D, D]
    so.bn_window_mean.restype = D
    so.bn_window_mean.argtypes = [ctypes.c_void_p, D, D]
    so.bn_window_full.restype = ctypes.c_int
    so.bn_window_full.argtypes = [ctypes.c_void_p, D]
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
    assert lib.bn_track_load(ctypes.byref(t), str(path).encode(), 1e-9, RUN_IN, msg, 512) == 0, msg.value
    assert (t.inv_ds != 0) == uniform
    out = (D * 3)()
    # inside, on the run-in and run-out (RUN_IN m beyond each end) and past them
    for x in np.concatenate([rng.uniform(s[0] - 1.5 * RUN_IN, s[-1] + 1.5 * RUN_IN, size=3000), s]):
        lib.bn_track_derivatives(ctypes.byref(t), x, out)
        want = core.derivatives(float(x))
        np.testing.assert_allclose(list(out), want, rtol=1e-12, atol=1e-15, err_msg=f"s = {x!r}")
    assert lib.bn_track_shortest_wavelength(ctypes.byref(t)) == pytest.approx(core.shortest_wavelength, rel=1e-12)
    # the cubic rail input of the last sub-step of a step (WheelsetUnit.step) from the track at both ends
    unit = WheelsetUnit(BogieParams(), 1.25, core)
    for _ in range(50):
        v, h = rng.uniform(5.0, 90.0), rng.choice([0.001, 0.005, 0.01])
        unit.s = s_last = rng.uniform(s[0], s[-1] - 2)
        unit._track_now = core.derivatives(unit.s)
        m = unit.substeps(v, h)
        hs = h / m
        for _ in range(m - 1):
            s_last += v * hs
        now = (D * 3)(*core.derivatives(s_last))
        nxt = (D * 3)(*core.derivatives(s_last + v * hs))
        unit.step([v] + [0.0] * (len(unit.INPUTS) - 1), h)
        coef = (D * 4)()
        lib.bn_track_hermite(now, nxt, v, hs, coef)
        want = unit.stepper.ext[unit._track_at:unit._track_at + 4]
        np.testing.assert_allclose(list(coef), want, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("head, want", [
    ("# wavelength_min_m = 0.5\n", 0.5), ("#wavelength_min_m=1.25 \n", 1.25), ("# a comment, with a comma\n", None),
    ("# wavelength_min_m_x = 3\n", None), ("# wavelength_min_m = 0.5\n# wavelength_min_m = 2.0\n", 2.0)])
def test_track_file_wavelength_line(lib, tmp_path, head, want):
    """A track file's '# wavelength_min_m' line sets its shortest wavelength in C as in read_track_csv;
    without one it is twice the largest spacing (measured files: unchanged)."""
    s = np.arange(0.0, 50.0, 0.1)
    path = tmp_path / "track.csv"
    path.write_text(head + track_csv_text(s, 1e-3 * np.sin(s / 3.0)))
    t = Track()
    msg = ctypes.create_string_buffer(512)
    assert lib.bn_track_load(ctypes.byref(t), str(path).encode(), 1e-9, RUN_IN, msg, 512) == 0, msg.value
    core = read_track_csv(str(path))
    assert core.shortest_wavelength == (want if want is not None else 2.0 * float(np.diff(s).max()))
    assert lib.bn_track_shortest_wavelength(ctypes.byref(t)) == core.shortest_wavelength
    lib.bn_track_free(ctypes.byref(t))


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "x", "", "0.5 m", "0.5, 1"])
def test_track_file_bad_wavelength_line_is_refused(lib, tmp_path, value):
    s = np.arange(0.0, 50.0, 0.1)
    path = tmp_path / "track.csv"
    path.write_text(f"# wavelength_min_m = {value}\n" + track_csv_text(s, 1e-3 * np.sin(s / 3.0)))
    with pytest.raises(ValueError, match="line 1: wavelength_min_m"):
        read_track_csv(str(path))
    t = Track()
    msg = ctypes.create_string_buffer(512)
    assert lib.bn_track_load(ctypes.byref(t), str(path).encode(), 1e-9, RUN_IN, msg, 512) == -1
    assert b"line 1: wavelength_min_m" in msg.value


def test_ideal_track_has_no_shortest_wavelength(lib):
    assert lib.bn_track_shortest_wavelength(ctypes.byref(Track())) == IdealTrack().shortest_wavelength


def test_hermite_extrema(lib):
    """(min, max) of the cubic Hermite of a piece (partition.hermite_extrema), also with flat or linear cubics."""
    rng = np.random.default_rng(5)
    lo, hi = D(), D()
    for k in range(4000):
        args = list(rng.normal(size=4) * 10.0 ** rng.uniform(-6, 3, size=4))
        tau = 10.0 ** rng.uniform(-5, -1)
        if k % 4 == 1:  # qa = 0: the derivative is linear
            args[3] = -args[1] - 2.0 * (args[0] - args[2]) / tau
        elif k % 4 == 2:
            args[1] = args[3] = 0.0
            args[2] = args[0]
        lib.bn_hermite_extrema(*args, tau, ctypes.byref(lo), ctypes.byref(hi))
        want = hermite_extrema(*args, tau)
        scale = max(abs(args[0]), abs(args[2]), tau * abs(args[1]), tau * abs(args[3]), 1e-300)
        assert abs(lo.value - want[0]) <= 1e-12 * scale and abs(hi.value - want[1]) <= 1e-12 * scale, (args, tau)


def test_hermite_extrema_has_the_cores_bits(lib):
    """The C extrema are the core's to the bit (same arithmetic; a root is passed over without its division only
    where the division could not put it in (0, 1)): random cubics, and cubics whose derivative has a root at or
    within a few ulps of u = 0 and u = 1, from either side, or two roots that straddle the ends."""
    rng = np.random.default_rng(8)
    lo, hi = D(), D()
    ends = [0.0, 1.0]
    for k in range(20000):
        tau = 10.0 ** rng.uniform(-5, -1)
        if k % 2:
            args = list(rng.normal(size=4) * 10.0 ** rng.uniform(-6, 3, size=4))
        else:  # q(u) = c (u - u1)(u - u2) = qa u^2 + qb u + a0: solve the piece's ends for it
            u1, u2 = (e + int(rng.integers(-8, 9)) * 2.0 ** -52 * rng.choice([1.0, 1e6]) for e in rng.choice(ends, 2))
            if k % 4 == 2:
                u2 = rng.uniform(-0.5, 1.5)
            c = rng.normal() * 10.0 ** rng.uniform(-4, 2)
            qa, qb, a0 = c, -c * (u1 + u2), c * u1 * u2
            a1 = qa + qb + a0
            d = (qa - 3.0 * (a0 + a1)) / 6.0
            p0 = rng.normal()
            args = [p0, a0 / tau, p0 - d, a1 / tau]
        lib.bn_hermite_extrema(*args, tau, ctypes.byref(lo), ctypes.byref(hi))
        assert (lo.value, hi.value) == hermite_extrema(*args, tau), (args, tau)


def test_substep_count(lib):
    """m = max(1, ceil(h/D)), D = min(lambda_min/(N v), D_max) of WheelsetUnit.substeps, at random values."""
    rng = np.random.default_rng(6)
    for k in range(3000):
        n, dmax = int(rng.integers(1, 20)), 10.0 ** rng.uniform(-4, -1.5)
        unit = WheelsetUnit(BogieParams(), 1.25, samples_per_wavelength=n, sample_step_max=dmax)
        lam = np.inf if k % 5 == 0 else 10.0 ** rng.uniform(-1.5, 1.5)
        unit._lambda_min = lam
        v, h = rng.uniform(0.5, 100.0), 10.0 ** rng.uniform(-4, -1.3)
        if k % 7 == 0:  # h an exact multiple of the sub-step (the 1e-9 slack of the ceiling)
            h = int(rng.integers(1, 8)) * min(lam / (n * v), dmax)
        assert lib.bn_substeps(lam, n, dmax, v, h) == unit.substeps(v, h), (lam, n, dmax, v, h)


def test_lowpass_piece_map(lib):
    """ExactLowPass.advance over random pieces (each from the core's state), the filter's matrix exported
    from the core; each state component to 1e-12 of its size over the run."""
    rng = np.random.default_rng(7)
    core = ExactLowPass()
    aug = (D * 81)(*np.ravel(core._aug))
    maps = ctypes.create_string_buffer(4096)
    x = (D * 5)()
    core.reset(2e4)
    x[0] = 2e4
    taus = [2.5e-3, 1.25e-3, 1e-3]
    got, want = [], []
    for k in range(600):
        tau = taus[k % 3] if k % 4 else rng.uniform(1e-6, 2.5e-3)  # cached maps and fresh ones (events)
        x0, x1 = rng.normal(size=2) * 3e4
        d0, d1 = rng.normal(size=2) * 3e6
        x[:] = list(core.x)
        core.advance(tau, x0, d0, x1, d1)
        assert lib.bn_lowpass_advance(maps, aug, x, tau, x0, d0, x1, d1) == 0
        got.append(list(x))
        want.append(core.x)
    got, want = np.array(got), np.array(want)
    scale = np.abs(want).max(axis=0)
    assert np.all(np.abs(got - want) <= 1e-12 * scale), np.abs(got - want).max(axis=0) / scale


def test_distance_window_mean(lib):
    """DistanceWindowMean: pushes of random (d, J), the mean with its oldest-interval fraction, and 'full'."""
    rng = np.random.default_rng(8)
    for window in (2.0, 0.37):
        core, w = DistanceWindowMean(window), ctypes.create_string_buffer(200_000)
        for k in range(3000):
            d = 0.0 if k % 97 == 5 else 10.0 ** rng.uniform(-3.5, -0.5)
            J = d * rng.normal() * 1e4
            core.push(d, J)
            assert lib.bn_window_push(w, window, d, J) == 0
            fallback = float(rng.normal())
            want = core.mean(fallback)
            assert lib.bn_window_mean(w, window, fallback) == pytest.approx(want, rel=1e-12, abs=1e-12 * 1e4)
            assert bool(lib.bn_window_full(w, window)) == core.full
