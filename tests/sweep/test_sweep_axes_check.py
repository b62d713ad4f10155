"""The axes' check before any row: one full scenario load for the first values, the other values of a
drive-unit parameter checked by the load's rules for them alone, with the load's own one-line error."""

from __future__ import annotations

import math

import pytest

from bogie_cosim.scenario import load
from bogie_cosim.sweep import engine
from bogie_cosim.sweep.definition import load_sweep
from bogie_cosim.sweep.engine import SweepRunner
from orchestrator.errors import ConfigError

from .conftest import FRONT, REAR


@pytest.fixture
def loads(monkeypatch):
    """The full scenario loads the axes' check makes (their changes)."""
    made: list[dict] = []
    full = load.load_scenario

    def counted(path, *args, changes=None, **kwargs):
        made.append(dict(changes or {}))
        return full(path, *args, changes=changes, **kwargs)

    monkeypatch.setattr(engine, "load_scenario", counted)
    return made


def runner(path, fmu_dir, tmp_path) -> SweepRunner:
    return SweepRunner(load_sweep(path), tmp_path / "out", fmu_dir, workers=1, progress=False)


def load_error(sweep, changes: dict, fmu_dir) -> str:
    """The one line a full load of the sweep's scenario with ``changes`` refuses them with."""
    with pytest.raises(ValueError) as e:
        load.load_scenario(sweep.scenario, fmu_dir=fmu_dir, changes={**sweep.fixed, **changes})
    return str(e.value)


@pytest.mark.parametrize("bad", [3e13, -2e12])
def test_a_bad_drive_value_gives_the_full_loads_error_after_one_load(write_sweep, fmu_dir, tmp_path, loads, bad):
    sweep_file = write_sweep([{"path": [FRONT, REAR], "values": [[2.0, 2.0], [2.5, 2.5], [bad, 2.0]]}])
    r = runner(sweep_file, fmu_dir, tmp_path)
    row = r.sweep.axes[0].values[2]
    with pytest.raises(ConfigError) as e:
        r.validate()
    expected = load_error(r.sweep, dict(zip(r.sweep.axes[0].paths, row)), fmu_dir)
    label = ", ".join(f"{p}={v}" for p, v in zip(r.sweep.axes[0].paths, row))
    assert str(e.value) == str(ConfigError(f"sweep axis {r.sweep.axes[0].name!r} ({label})", expected))
    assert len(loads) == 1  # the first values only: the others by their rules


def test_a_drive_value_its_parameterisation_ignores_is_refused_by_the_first_load(write_sweep, fmu_dir, tmp_path,
                                                                                  loads):
    sweep_file = write_sweep([{"path": "instances.drive_front.parameters.c_y", "values": [2000.0, 3000.0]}])
    with pytest.raises(ConfigError, match=r"\(instances\.drive_front\.parameters\.c_y=2000\.0\): .*not used by"):
        runner(sweep_file, fmu_dir, tmp_path).validate()
    assert len(loads) == 1


def test_good_drive_values_pass_with_one_load_and_the_others_are_loaded_per_value(write_sweep, fmu_dir, tmp_path,
                                                                                loads):
    sweep_file = write_sweep([{"path": [FRONT, REAR], "grid": {"start": 1.0, "stop": 8.0, "num": 12}},
                              {"path": "speed.kmh", "values": [100.0, 150.0, 200.0]}])
    runner(sweep_file, fmu_dir, tmp_path).validate()
    # the first combination, then each speed but the first (a speed is not a drive unit's parameter)
    assert [c.get("speed.kmh") for c in loads] == [100.0, 150.0, 200.0]


def test_a_bad_value_of_another_path_is_still_found_by_a_full_load(write_sweep, fmu_dir, tmp_path, loads):
    sweep_file = write_sweep([{"path": "speed.kmh", "values": [150.0, 4000.0]}])
    r = runner(sweep_file, fmu_dir, tmp_path)
    with pytest.raises(ConfigError, match=r"^sweep axis .*\(speed\.kmh=4000\.0\): speed\.kmh: 4000 km/h is above"):
        r.validate()
    assert len(loads) == 2


@pytest.mark.parametrize("value", [0.5, 2.0, 1e9, 1.1e12, -1e12, -3e12, 0, 7, math.inf, math.nan,
                                   pytest.param(10**400, id="int-beyond-a-float")])
def test_check_values_refuses_what_the_load_refuses(scenarios, fmu_dir, value):
    path = scenarios / "paper_bogie.toml"
    changes = {"simulation.stop": 0.2, FRONT: value}
    base = load.load_scenario(path, fmu_dir=fmu_dir, changes={**changes, FRONT: 2.0})
    assert load.checked_alone(base, [FRONT, REAR]) and not load.checked_alone(base, ["speed.kmh"])
    try:
        load.load_scenario(path, fmu_dir=fmu_dir, changes=changes)
        refused = None
    except ValueError as e:
        refused = str(e)
    try:
        load.check_values(path, changes, load.read_with_includes(path))
        checked = None
    except ValueError as e:
        checked = str(e)
    assert checked == refused
