"""Studies of one command written into one --out (as docs/drive.md and docs/track.md show) keep each other's files.

A folder's manifest lists each command's files so that a rerun replaces its own earlier outputs; the
studies of `drive-study` and `study` are separate entries, so `drive-study step` does not delete what
`drive-study vcrit` wrote, while a rerun of the same study still leaves no stale file.
"""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import pytest

from bogie_cosim.cli import main


@pytest.mark.parametrize("command, module, study_cls, runner, studies", [
    ("drive-study", "bogie_cosim.cli.drive_study", "DriveStudy", "run_drive_study", ("vcrit", "step")),
])
def test_studies_into_one_out_keep_each_others_files(tmp_path, monkeypatch, capsys, command, module, study_cls,
                                                     runner, studies):
    runs = itertools.count()

    def fake_run(study):
        name, out = study[0], study[1]
        path = out / f"{name}_{next(runs)}.csv"  # a new name per run: an earlier one of the same study is stale
        out.mkdir(parents=True, exist_ok=True)
        path.write_text("x\n")
        return [path]

    monkeypatch.setattr(f"{module}.{study_cls}", lambda *a: a)
    monkeypatch.setattr(f"{module}.{runner}", fake_run)
    out = tmp_path / "out"
    first, second = studies
    for name in (first, second, first):
        assert main([command, name, "--out", str(out)]) == 0, capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == sorted([f"{first}_2.csv",
                                                                                          f"{second}_1.csv"])


def test_paper_studies_into_one_out_keep_each_others_files(tmp_path, monkeypatch, capsys):
    runs = itertools.count()

    def fake_study(opts):
        (opts.out / f"{next(runs)}.csv").write_text("x\n")
        return []

    monkeypatch.setattr("bogie_cosim.cli.study.STUDIES", {"fig6": fake_study, "fig7": fake_study})
    out = tmp_path / "out"
    for name in ("fig6", "fig7", "fig6"):
        assert main(["study", name, "--out", str(out), "--quick"]) == 0, capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir() if p.suffix == ".csv") == ["1.csv", "2.csv"]
    capsys.readouterr()
    assert main(["study", "fig7", "--out", str(out), "--quick", "--json"]) == 0
    printed = capsys.readouterr().out
    files = json.loads(printed)["files"]  # --json names the files of this study's run
    assert sorted(Path(f).name for f in files) == ["3.csv", "claims_fig7.md"]
