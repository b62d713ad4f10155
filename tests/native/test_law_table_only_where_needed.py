"""The profile contact law is given as a table (and its modules imported) only where a WheelRail of a
native scenario runs the profile model; on the default model nothing is added."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from bogie_core.wheelrail.settings import CONTACT_MODEL, parameter_defaults
from bogie_cosim.scenario.load import load_scenario
from bogie_cosim.scenario.native_contact import PROFILE

WHEELSETS = ("wheelset_front", "wheelset_rear")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("BOGIE_TRACK_CACHE", str(folder))
    return folder


def test_the_units_default_is_not_the_profile_model():
    assert parameter_defaults()[CONTACT_MODEL] != PROFILE  # what lets a load skip the law


@pytest.mark.parametrize(("where", "tabled"), [("parameters", WHEELSETS),
                                               ("instances.wheelset_rear.parameters", ("wheelset_rear",)),
                                               (None, ())])
def test_a_law_table_for_each_wheelset_on_the_profile_model(scenarios, native_dir, cache, where, tabled):
    changes = {"simulation.stop": 0.2, **({f"{where}.contact_model": PROFILE} if where else {})}
    scenario = load_scenario(scenarios / "paper_bogie.toml", fmu_dir=native_dir, changes=changes)
    params = {name: scenario.system.instances[name].parameters for name in WHEELSETS}
    assert [n for n in WHEELSETS if params[n].get("contact_table")] == list(tabled)
    assert all(params[n]["contact_table"].startswith(str(cache)) for n in tabled)


def test_a_default_model_load_does_not_import_the_profile_law(scenarios, native_dir, cache):
    code = ("import sys, json; from bogie_cosim.scenario.load import load_scenario; "
            f"load_scenario({str(scenarios / 'paper_bogie.toml')!r}, fmu_dir={str(native_dir)!r}); "
            "print(json.dumps(sorted(m for m in sys.modules if m.startswith('bogie_core.wheelrail'))))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert "bogie_core.wheelrail.settings" not in json.loads(done.stdout)
