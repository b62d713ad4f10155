"""Everything a run writes stays under --out; names taken from input files never steer a path."""

from __future__ import annotations

import shutil
import tempfile

from bogie_cosim.cli import main


def files(root):
    return {str(p.relative_to(root)): p.stat().st_mtime_ns for p in root.rglob("*") if p.is_file()}


def test_run_writes_only_under_out(tmp_path, scenarios, fmu_dir, monkeypatch, capsys):
    work = tmp_path / "work"
    shutil.copytree(scenarios, work / "scenarios")
    private_tmp = tmp_path / "tmp"
    private_tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(private_tmp))
    monkeypatch.chdir(work)
    before = files(tmp_path)
    out = work / "out"
    code = main(["run", "scenarios/paper_bogie.toml", "--out", str(out), "--fmu-dir", str(fmu_dir), "--quiet",
                 "--stop", "0.05", "--set", 'name="../../escaped"', "--set", 'description="../../escaped"'])
    assert code == 0, capsys.readouterr().err
    after = files(tmp_path)
    outside = {k: v for k, v in after.items() if not k.startswith("work/out/")}
    assert outside == before  # nothing outside --out was created or touched
    assert sorted(p.name for p in out.iterdir()) == [".bogie-cosim.json", "lateral.png", "results.csv", "summary.json",
                                                     "track_shift_force.png"]  # no temporary files left
    assert not any(private_tmp.iterdir())  # extracted FMUs removed


def test_out_that_is_a_file_is_one_line_error(tmp_path, scenarios, fmu_dir, capsys):
    out = tmp_path / "out"
    out.write_text("not a directory")
    code = main(["run", str(scenarios / "paper_bogie.toml"), "--out", str(out), "--fmu-dir", str(fmu_dir),
                 "--quiet", "--stop", "0.05"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err and str(out) in err
