"""The assessment's Butterworth designs are kept in the user's cache, so a run imports scipy.signal
only for a design it has not stored yet; the stored designs and the compiled sections give scipy's
floats bit for bit."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import signal

from bogie_core import assessment as A
from bogie_cosim.run.filters import StoredSections, scipy_version

ROOT = Path(__file__).resolve().parents[2]
#: what differs between two runs of the same scenario
TIMING = {"wall_time_s", "setup_time_s", "real_time_factor", "provenance", "results_csv"}


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.fixture
def scipy_design_refused(monkeypatch):
    """scipy's design is not reachable: a design must come from the folder."""
    def refuse(*_args):
        raise AssertionError("designed again instead of read")

    monkeypatch.setattr(A, "_butter_sos", refuse)
    monkeypatch.setattr(A, "_steady_state", refuse)


def test_a_stored_design_is_read_back_as_scipy_made_it(tmp_path, monkeypatch):
    folder = tmp_path / "filters"
    first = StoredSections(folder)
    cases = [(20.0, "low", 200.0), ((1.7, 5.7), "band", 500.0), (20.0, "low", 1.0 / 0.002)]
    made = [first.design(*c) for c in cases]
    assert len(list(folder.glob("butter-*.json"))) == 3
    monkeypatch.setattr(A, "_butter_sos", lambda *_: pytest.fail("designed again instead of read"))
    monkeypatch.setattr(A, "_steady_state", lambda *_: pytest.fail("designed again instead of read"))
    again = StoredSections(folder)
    for (cutoff, btype, fs), sos in zip(cases, made, strict=True):
        want = signal.butter(4, list(cutoff) if isinstance(cutoff, tuple) else cutoff, btype, fs=fs, output="sos")
        got = again.design(cutoff, btype, fs)
        assert _same(got, want) and _same(sos, want)
        assert _same(again.steady_state(got), signal.sosfilt_zi(want))


def test_the_assessor_with_stored_sections_equals_scipys(tmp_path):
    rng = np.random.default_rng(7)
    H = 3e3 * np.sin(np.linspace(0.0, 300.0, 5000)) + 500.0 * rng.standard_normal(5000) + 800.0
    want = A.TrackShiftAssessor(0.002, 3.1)
    got = A.TrackShiftAssessor(0.002, 3.1, sections=StoredSections(tmp_path / "f"))
    for a in (want, got):
        for block in np.array_split(H, 7):
            a.push(block, 55.0)
    assert got.result() == want.result()


@pytest.mark.parametrize("damage", ["another design's file", "not json", "short", "nan"])
def test_a_damaged_file_is_not_used(tmp_path, damage):
    folder = tmp_path / "filters"
    sections = StoredSections(folder)
    sections.design(20.0, "low", 200.0)
    (path,) = folder.glob("butter-*.json")
    data = json.loads(path.read_text())
    if damage == "another design's file":
        sections.design(20.0, "low", 400.0)
        (other,) = set(folder.glob("butter-*.json")) - {path}
        data = json.loads(other.read_text())
    elif damage == "short":
        data["sos"] = data["sos"][:-1]
    elif damage == "nan":
        data["sos"][0] = float("nan").hex()
    path.write_text("{" if damage == "not json" else json.dumps(data))
    got = StoredSections(folder).design(20.0, "low", 200.0)
    assert _same(got, signal.butter(4, 20.0, "low", fs=200.0, output="sos"))


@pytest.mark.skipif(os.name == "nt", reason="POSIX modes")
def test_a_folder_others_can_write_is_not_read(tmp_path, monkeypatch):
    folder = tmp_path / "filters"
    StoredSections(folder).design(20.0, "low", 200.0)
    (path,) = folder.glob("butter-*.json")
    data = json.loads(path.read_text())
    data["sos"][0] = (2.0).hex()  # planted by someone else
    path.write_text(json.dumps(data))
    folder.chmod(0o777)
    got = StoredSections(folder).design(20.0, "low", 200.0)
    assert _same(got, signal.butter(4, 20.0, "low", fs=200.0, output="sos"))


def _run(out: Path, cache: Path, native_dir: Path) -> str:
    """``bogie-cosim run`` of the paper bogie with the import log; the modules' names it imported."""
    env = {**os.environ, "XDG_CACHE_HOME": str(cache)}
    done = subprocess.run([sys.executable, "-X", "importtime", "-m", "bogie_cosim.cli", "run", "paper_bogie",
                           "--fmu-dir", str(native_dir), "--stop", "0.2", "--no-plots", "--out", str(out)],
                          capture_output=True, text=True, env=env, cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stderr


def test_a_second_run_imports_no_scipy_signal_and_assesses_the_same(tmp_path, native_dir):
    cache = tmp_path / "cache"
    first = _run(tmp_path / "a", cache, native_dir)
    second = _run(tmp_path / "b", cache, native_dir)
    assert "scipy.signal" in first  # the designs were made once, by scipy.signal
    assert "scipy.signal" not in second and "matplotlib" not in second
    a, b = ({k: v for k, v in json.loads((tmp_path / d / "summary.json").read_text()).items() if k not in TIMING}
            for d in "ab")
    assert a["track_shift_force_2m_max_kN"] and a["instability_rms_max_kN"]  # both filters ran
    assert a == b
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()


def test_the_key_names_the_installed_scipy_version():
    """The version read from scipy's version.py (no scipy import) is the installed distribution's."""
    from importlib import metadata

    import scipy

    assert StoredSections(Path("unused")).key(20.0, "low", 200.0).count(
        f"scipy {metadata.version('scipy')} numpy {np.__version__}") == 1
    assert scipy_version() == metadata.version("scipy") == scipy.__version__


def test_without_a_version_file_the_metadata_names_scipy(tmp_path, monkeypatch):
    """A scipy whose version.py holds no literal (or none at all) is named by its metadata."""
    from importlib import metadata, util

    fake = tmp_path / "scipy"
    fake.mkdir()
    (fake / "__init__.py").write_text("")
    (fake / "version.py").write_text("from ._build import version\n")
    real = util.find_spec

    def find_spec(name, *args):
        return util.spec_from_file_location("scipy", fake / "__init__.py") if name == "scipy" else real(name, *args)

    monkeypatch.setattr(util, "find_spec", find_spec)
    assert scipy_version() == metadata.version("scipy")
    (fake / "version.py").write_text('"""doc"""\nversion = "9.8.7rc1"\nfull_version = version\n')
    assert scipy_version() == "9.8.7rc1"
