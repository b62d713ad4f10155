"""The scenarios and sweeps ship with the package: a user without the repository reaches them by path or name."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bogie_cosim.cli import main
from bogie_cosim.cli.shipped import DATA, scenario_path, sweep_path

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("folder", ["scenarios", "sweeps"])
def test_the_shipped_data_is_the_repository_folder(folder):
    repo = sorted(p.relative_to(ROOT / folder) for p in (ROOT / folder).rglob("*.toml"))
    shipped = sorted(p.relative_to(DATA / folder) for p in (DATA / folder).rglob("*.toml"))
    assert repo and shipped == repo
    assert all((DATA / folder / p).read_bytes() == (ROOT / folder / p).read_bytes() for p in repo)


def test_paths_and_names_resolve_from_an_empty_folder(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    paper = (ROOT / "scenarios" / "paper_bogie.toml").read_bytes()
    for given in ("scenarios/paper_bogie.toml", "paper_bogie", "paper_bogie.toml"):
        assert scenario_path(given).read_bytes() == paper, given
    assert (scenario_path("scenarios") / "systems" / "bogie.toml").is_file()
    assert sweep_path("fy_speed").read_bytes() == (ROOT / "sweeps" / "fy_speed.toml").read_bytes()
    assert "using the one shipped with bogie-cosim" in capsys.readouterr().err
    assert scenario_path("no_such_scenario") == tmp_path.joinpath("no_such_scenario").relative_to(tmp_path)
    own = tmp_path / "scenarios"  # a file of the current folder wins
    own.mkdir()
    (own / "paper_bogie.toml").write_text("mine")
    assert scenario_path("scenarios/paper_bogie.toml").read_text() == "mine"


def test_run_and_sweep_by_name_from_an_empty_folder(tmp_path, monkeypatch, fmu_dir, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["sweep", "fy_speed", "--dry-run"]) == 0
    assert "18 points" in capsys.readouterr().out
    code = main(["run", "paper_bogie", "--out", "a", "--fmu-dir", str(fmu_dir), "--stop", "0.02", "--no-plots",
                 "--quiet"])
    assert code == 0, capsys.readouterr().err
    summary = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert summary["scenario"] == "paper_bogie"
