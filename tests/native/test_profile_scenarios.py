"""A scenario on the profile contact model run with native FMUs: the application gives each WheelRail
the law's table (bogie_cosim.scenario.native_contact), so the native run steps the law the pythonfmu
WheelRail builds from the profiles."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from bogie_cosim.cli import main
from bogie_cosim.scenario.native_contact import cached_law_table

PROFILE = ["--set", "parameters.contact_model=profile", "--set", "simulation.stop=1.0", "--quiet", "--no-plots"]


def _table(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], np.array(rows[1:], dtype=float)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("BOGIE_TRACK_CACHE", str(folder))
    return folder


def test_native_profile_run_equals_the_pythonfmu_one(scenarios, fmu_dir, native_dir, cache, tmp_path):
    """Configuration 3 at 200 km/h from y0 = 1 mm on S1002/60E1 1:40, Polach: every output of the native run
    within 1e-9 of its largest magnitude in the pythonfmu run (the profiles' own l_0 and r_0 on the table)."""
    scenario = str(scenarios / "config3_single_wheelset.toml")
    for name, folder in (("native", native_dir), ("pythonfmu", fmu_dir)):
        assert main(["run", scenario, "--fmu-dir", str(folder), "--out", str(tmp_path / name), *PROFILE]) == 0
    head, native = _table(tmp_path / "native" / "results.csv")
    head_p, python = _table(tmp_path / "pythonfmu" / "results.csv")
    assert head == head_p
    scale = np.maximum(np.abs(python).max(axis=0), 1e-12)
    worst = np.abs(native - python).max(axis=0) / scale
    assert worst.max() < 1e-9, dict(zip(head, worst))
    assert np.abs(python[:, head.index("wheelset_front.H")]).max() > 1e3  # the contact did work
    given = json.loads((tmp_path / "native" / "summary.json").read_text())
    tables = [p.name for p in cache.iterdir()]
    assert len(tables) == 1 and tables[0].startswith("law_"), tables
    assert str(cache / tables[0]) in json.dumps(given)


def test_a_law_table_is_written_once_and_a_damaged_one_again(cache):
    text = "y_m,delta_r_m\n-0.001,0.0\n0.001,0.0\n"
    path = cached_law_table(text)
    stamp = path.stat().st_mtime_ns
    assert cached_law_table(text) == path and path.stat().st_mtime_ns == stamp
    path.write_text(text.replace("0.001", "0.002"))
    assert cached_law_table(text) == path and path.read_text() == text


def test_a_bad_profile_on_native_fmus_is_one_line(scenarios, native_dir, cache, tmp_path, capsys):
    scenario = str(scenarios / "config3_single_wheelset.toml")
    args = ["run", scenario, "--fmu-dir", str(native_dir), "--out", str(tmp_path / "out"), *PROFILE,
            "--set", "instances.wheelset_front.parameters.wheel_profile=nowhere.prw"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "instances.wheelset_front.parameters.wheel_profile" in err and "nowhere" in err, err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
