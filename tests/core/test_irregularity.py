"""Track irregularity samples against their target spectra (docs/model.md §9), and the track evaluation.

The variance target is an independent numerical integral (scipy.integrate.quad) of the
PSD over the band; the spectral check uses scipy's Welch estimate directly.
"""

import itertools
import math

import numpy as np
import pytest
from scipy import integrate, signal
from scipy.interpolate import CubicSpline

from bogie_core import irregularity as irr
from bogie_core.track import SampledTrack, read_track_csv, track_csv_text

BAND = (1.0, 80.0)


def band_power_quad(spec, wl_min, wl_max):
    lo, hi = 2 * math.pi / wl_max, 2 * math.pi / wl_min
    # split at decades: the PSD spans many orders of magnitude over the band
    edges = np.geomspace(lo, hi, 8)
    return sum(integrate.quad(lambda w: float(spec.psd(w)), a, b, epsabs=0, epsrel=1e-10)[0]
               for a, b in itertools.pairwise(edges))


def test_fra_table_matches_model_md_for_classes_4_to_6():
    # docs/model.md §9 states these three; classes 1-3 come from the cited table (docs/track.md)
    assert irr.FRA_ALIGNMENT_A[4] == 0.3027
    assert irr.FRA_ALIGNMENT_A[5] == 0.0762
    assert irr.FRA_ALIGNMENT_A[6] == 0.0339
    # roughness decreases with the class number (class 6 is the best track)
    values = [irr.FRA_ALIGNMENT_A[c] for c in range(1, 7)]
    assert values == sorted(values, reverse=True)


@pytest.mark.parametrize("name", list(irr.SPECTRA))
def test_psd_formula_and_analytic_band_power(name):
    spec = irr.SPECTRA[name]
    w = np.array([0.05, 0.5, 2.0])
    if name.startswith("FRA"):
        A = irr.FRA_ALIGNMENT_A[int(name[3])] * 1e-4
        expected = 0.25 * A * 0.8245**2 / (w**2 * (w**2 + 0.8245**2))
    else:
        A = {"DB-low": 2.119e-7, "DB-high": 6.125e-7}[name]
        expected = A * 0.8246**2 / ((w**2 + 0.0206**2) * (w**2 + 0.8246**2))
    assert spec.psd(w) == pytest.approx(expected, rel=1e-12)
    assert spec.rms(*BAND) ** 2 == pytest.approx(band_power_quad(spec, *BAND), rel=1e-8)


@pytest.mark.parametrize("name", list(irr.SPECTRA))
@pytest.mark.parametrize("seed", [1, 7])
def test_sample_rms_and_welch_psd_match_target(name, seed):
    spec = irr.SPECTRA[name]
    s, y = irr.sample(spec, 10_000.0, seed, *BAND)
    target_rms = math.sqrt(band_power_quad(spec, *BAND))
    # acceptance: rms within 5 % of sqrt(∫S dΩ over the band)
    assert np.std(y) == pytest.approx(target_rms, rel=0.05)
    ds = s[1] - s[0]
    f, G = signal.welch(y[:-1], fs=1 / ds, window="hann", nperseg=4096, detrend="constant")
    omega, S = 2 * np.pi * f, G / (2 * np.pi)
    lo, hi = 2 * np.pi / BAND[1], 2 * np.pi / BAND[0]
    inside = (omega > 1.2 * lo) & (omega < hi / 1.2)  # away from the band edges (window leakage)
    ratio = S[inside] / spec.psd(omega[inside])
    # acceptance: Welch PSD within 20 % of the target, median over the band
    assert np.median(ratio) == pytest.approx(1.0, abs=0.2)
    # and no part of the band is missing: the median per decade is within 30 %
    for a, b in ((lo * 1.2, 10 * lo), (10 * lo, hi / 1.2)):
        sel = (omega[inside] >= a) & (omega[inside] < b)
        assert np.median(ratio[sel]) == pytest.approx(1.0, abs=0.3)
    # nothing outside the band
    outside = (omega > 1.5 * hi)
    assert S[outside].max() < 1e-6 * spec.psd(hi)


def test_sample_is_deterministic_and_seed_dependent():
    spec = irr.spectrum("DB-high")
    a = irr.sample(spec, 500.0, 3)[1]
    b = irr.sample(spec, 500.0, 3)[1]
    c = irr.sample(spec, 500.0, 4)[1]
    assert np.array_equal(a, b)
    assert np.abs(a - c).max() > 0.1 * np.std(a)


def test_band_limits_the_wavelengths():
    spec = irr.spectrum("FRA5")
    s, y = irr.sample(spec, 4000.0, 1, 10.0, 40.0)
    f, G = signal.welch(y[:-1], fs=1 / (s[1] - s[0]), nperseg=8192)
    peak = f[np.argmax(G)]
    assert 1 / 40.0 <= peak <= 1 / 10.0
    assert np.std(y) == pytest.approx(spec.rms(10.0, 40.0), rel=0.05)


def test_names_aliases_and_errors():
    assert irr.spectrum("aar5") is irr.SPECTRA["FRA5"]
    assert irr.spectrum("DB_HIGH") is irr.SPECTRA["DB-high"]
    with pytest.raises(ValueError, match="did you mean 'FRA6'"):
        irr.spectrum("FRA9")
    with pytest.raises(ValueError, match="wavelength_max_m"):
        irr.check_band(10.0, 5.0)
    with pytest.raises(ValueError, match="track_length_m"):
        irr.sample(irr.spectrum("FRA5"), -1.0, 1)


def test_generated_track_is_tapered_and_ideal_outside():
    tr = irr.generated_track("FRA5", 2, 300.0, taper_length=10.0)
    assert tr.derivatives(-1.0) == (0.0, 0.0, 0.0)
    assert tr.derivatives(tr.s[-1] + 0.5) == (0.0, 0.0, 0.0)
    assert abs(tr.derivatives(0.0)[0]) < 1e-12 and abs(tr.derivatives(tr.s[-1])[0]) < 1e-12
    raw_s, raw_y = irr.sample(irr.spectrum("FRA5"), 300.0, 2)
    mid = (raw_s > 10) & (raw_s < raw_s[-1] - 10)
    assert np.array_equal(tr.y[mid], raw_y[mid])
    assert irr.track_from_parameters().is_ideal


@pytest.mark.parametrize("uniform", [True, False])
def test_fast_evaluation_equals_the_cubic_spline(uniform):
    rng = np.random.default_rng(0)
    s = np.arange(0.0, 200.0, 0.1) if uniform else np.cumsum(rng.uniform(0.05, 0.3, 1500))
    y = np.cumsum(rng.normal(0, 1e-4, len(s)))
    tr = SampledTrack(s, y)
    ref = CubicSpline(s, y)
    pts = rng.uniform(s[0], s[-1], 500)
    pts = np.concatenate([pts, s[:5], s[-5:]])
    got = np.array([tr.derivatives(float(p)) for p in pts])
    for d in range(3):
        scale = np.abs(ref(s, d)).max()
        assert np.abs(got[:, d] - ref(pts, d)).max() <= 1e-10 * scale
    assert np.allclose(tr.alignment(pts), ref(pts), rtol=0, atol=1e-14)


def test_csv_round_trip(tmp_path):
    tr = irr.generated_track("DB-low", 5, 200.0)
    path = tmp_path / "t.csv"
    path.write_text(track_csv_text(tr.s, tr.y))
    back = read_track_csv(str(path))
    assert np.array_equal(back.s, tr.s) and np.array_equal(back.y, tr.y)
    assert back.derivatives(55.5) == tr.derivatives(55.5)


def test_welch_helper_units():
    spec = irr.spectrum("DB-high")
    s, y = irr.sample(spec, 8000.0, 1)
    omega, S = irr.welch_psd(s, y)
    sel = (omega > 0.2) & (omega < 5.0)
    assert np.median(S[sel] / spec.psd(omega[sel])) == pytest.approx(1.0, abs=0.2)
