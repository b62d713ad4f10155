"""Sweep definitions: expansion of grid, list and zipped axes, stable point ids, precise errors."""

import sys
from pathlib import Path

import numpy as np
import pytest

from bogie_cosim.scenario import load_scenario
from bogie_cosim.sweep.definition import DEFAULT_METRICS, digest, load_sweep, parse_sweep
from orchestrator.errors import ConfigError

FRONT, REAR = "instances.drive_front.parameters.f_y", "instances.drive_rear.parameters.f_y"


def sweep(scenarios, **data):
    return parse_sweep({"scenario": str(scenarios / "paper_bogie.toml"), **data}, scenarios)


def test_grid_list_and_zipped_axes_expand_to_the_product(scenarios):
    s = sweep(scenarios, axes=[
        {"path": [FRONT, REAR], "grid": {"start": 1.0, "stop": 8.0, "num": 4, "scale": "log"}},
        {"path": "speed.kmh", "values": [150, 200.0]},
        {"path": ["instances.drive_front.parameters.xi_y", "instances.drive_rear.parameters.xi_y"],
         "values": [[0.1, 0.2], 0.3]}])
    points = s.points()
    assert s.size == len(points) == 4 * 2 * 2
    assert s.parameter_columns == [FRONT, REAR, "speed.kmh", "instances.drive_front.parameters.xi_y",
                                   "instances.drive_rear.parameters.xi_y"]
    fys = sorted({p.values[FRONT] for p in points})
    assert np.allclose(fys, [1.0, 2.0, 4.0, 8.0], rtol=1e-12)  # geometric: ratio 2
    assert all(p.values[FRONT] == p.values[REAR] for p in points)  # zipped: the same value
    assert {(p.values["instances.drive_front.parameters.xi_y"], p.values["instances.drive_rear.parameters.xi_y"])
            for p in points} == {(0.1, 0.2), (0.3, 0.3)}
    assert [p.index for p in points] == list(range(16))
    assert points[0].values["speed.kmh"] == 150 and points[1].values["speed.kmh"] == 150  # last axis fastest
    assert len({p.id for p in points}) == 16
    assert s.metrics == list(DEFAULT_METRICS) and "wall_time_s" not in s.plot


def test_step_grid_includes_the_stop_value_and_is_rounded(scenarios):
    s = sweep(scenarios, axes=[{"path": "speed.kmh", "grid": {"start": 0.1, "stop": 0.7, "step": 0.2}}])
    assert [p.values["speed.kmh"] for p in s.points()] == [0.1, 0.3, 0.5, 0.7]


def test_point_ids_are_stable_and_ignore_int_versus_float(scenarios):
    a = sweep(scenarios, axes=[{"path": "speed.kmh", "values": [200, 250]}]).points()
    b = sweep(scenarios, axes=[{"path": "speed.kmh", "values": [200.0, 250.0]}], set=["simulation.stop=1"]).points()
    assert [p.id for p in a] == [p.id for p in b]
    assert a[0].id == digest({"speed.kmh": 200.0})
    assert digest({"x": 1.0, "y": 2.0}) == digest({"y": 2, "x": 1})


def test_base_digest_follows_the_fixed_changes(scenarios):
    axes = [{"path": "speed.kmh", "values": [200]}]
    plain = sweep(scenarios, axes=axes).base_digest()
    assert plain != sweep(scenarios, axes=axes, set=["simulation.stop=1"]).base_digest()
    assert plain == sweep(scenarios, axes=axes).base_digest()


@pytest.mark.parametrize("data,fragment", [
    ({"axis": []}, "axis: unknown key; did you mean 'axes'?"),
    ({"axes": []}, "axes: expected at least one [[axes]] table"),
    ({"axes": [{"path": "speed.kmh", "valus": [1]}]}, "axes[0].valus: unknown key; did you mean 'values'?"),
    ({"axes": [{"path": "speed.kmh"}]}, "axes[0]: give exactly one of 'values'"),
    ({"axes": [{"path": "speed.kmh", "grid": {"start": 1, "stop": 2, "num": 2, "step": 1}}]}, "exactly one of 'num'"),
    ({"axes": [{"path": "speed.kmh", "grid": {"start": 0, "stop": 2, "num": 3, "scale": "log"}}]},
     "start and stop > 0"),
    ({"axes": [{"path": "speed.kmh", "values": [200, 200.0]}]}, "axes[0]: the value 200 appears twice"),
    ({"axes": [{"path": "speed..kmh", "values": [1]}]}, "is not a dotted path"),
    ({"axes": [{"path": [FRONT, REAR], "values": [[1.0, 2.0, 3.0]]}]}, "axes[0].values[0]: expected 2 values"),
    ({"axes": [{"path": "speed.kmh", "values": [[1.0]]}]}, "axes[0].values[0]: expected a value for speed.kmh"),
    ({"axes": [{"path": "speed.kmh", "values": [float("nan")]}]}, "axes[0].values[0]: expected a finite number"),
    ({"axes": [{"path": "speed.kmh", "values": [1]}, {"path": "speed.kmh", "values": [2]}]},
     "axes[1].path: speed.kmh is also set by axes[0]"),
    ({"axes": [{"path": "speed.kmh", "values": [1]}], "set": ["speed.kmh=3"]}, "also fixed by 'set'"),
    ({"axes": [{"path": "speed", "values": [1]}, {"path": "speed.kmh", "values": [2]}]}, "speed contains speed.kmh"),
    ({"axes": [{"path": "instances.drive_frnt.parameters.f_y", "values": [1]}]},
     "axes[0].path: instances.drive_frnt: unknown key; did you mean 'drive_front'?"),
    ({"axes": [{"path": "speed.kmh", "values": [1]}], "metrics": {"collect": ["a", "a"]}}, "distinct"),
    ({"axes": [{"path": "speed.kmh", "values": [1]}], "metrics": {"plot": ["linear_critical_speed"]}},
     "metrics.plot.linear_critical_speed: unknown key; did you mean 'linear_critical_speed_kmh'?"),
    ({"axes": [{"path": "speed.kmh", "values": [1]}], "metrics": {"collect": ["status"]}}, "reserved"),
])
def test_bad_definitions_name_the_key(scenarios, data, fragment):
    with pytest.raises(ConfigError) as e:
        sweep(scenarios, **data)
    assert fragment in str(e.value)


def test_missing_scenario_file_is_reported(tmp_path):
    with pytest.raises(ConfigError, match="cannot read the file"):
        parse_sweep({"scenario": "nope.toml", "axes": [{"path": "speed.kmh", "values": [1]}]}, tmp_path)


def test_cli_dry_run_lists_the_points(write_sweep, capsys):
    from bogie_cosim.cli import main

    path = write_sweep([{"path": [FRONT, REAR], "values": [2.0, 3.0]}, {"path": "speed.kmh", "values": [180, 220]}])
    assert main(["sweep", str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0] == f"sweep tiny: 4 points over {FRONT} = {REAR}, speed.kmh" and len(out) == 5
    assert f"{FRONT}=3.0, {REAR}=3.0, speed.kmh=220" in out[-1]


@pytest.mark.parametrize("argv,fragment", [
    (["--set", "simulation.stpo"], "simulation.stpo: expected dotted.key=VALUE"),
    (["--out", "x", "--retry-failed"], "--retry-failed needs --resume"),
    ([], "--out DIR is required"),
])
def test_cli_errors_are_one_line_with_exit_2(write_sweep, capsys, argv, fragment):
    from bogie_cosim.cli import main

    path = write_sweep([{"path": "speed.kmh", "values": [200]}])
    assert main(["sweep", str(path), *argv]) == 2
    err = capsys.readouterr().err
    assert fragment in err and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize("path", sorted((Path(__file__).resolve().parents[2] / "sweeps").glob("*.toml")),
                         ids=lambda p: p.stem)
def test_shipped_sweep_files_load_and_every_point_is_a_valid_scenario(path, fmu_dir):
    """Every definition in sweeps/ parses and each of its points loads as a scenario against the FMUs."""
    s = load_sweep(path)
    points = s.points()
    assert len(points) == s.size > 1
    for p in points:
        sc = load_scenario(s.scenario, fmu_dir=fmu_dir, changes={**s.fixed, **p.values})
        assert sc.system.instances


def test_scheduler_without_dask_is_one_line_exit_2(write_sweep, tmp_path, fmu_dir, capsys, monkeypatch):
    """dask is the optional extra bogie-cosim[dask]: without it --scheduler names the extra."""
    from bogie_cosim.cli import main

    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed -> ImportError
    sweep = write_sweep([{"path": FRONT, "values": [2.0]}])
    code = main(["sweep", str(sweep), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir),
                 "--scheduler", "local", "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "bogie-cosim[dask]" in err and "Traceback" not in err
