"""Everything a run writes stays under --out; names taken from input files never steer a path."""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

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


def test_a_sweep_refused_at_its_backend_leaves_nothing_behind(tmp_path, fmu_dir, monkeypatch, capsys):
    """No dask, or a scheduler that cannot be reached: exit 2, one line, and no folder with a lock or manifest."""
    import bogie_cosim.sweep.engine as engine

    def no_backend(*args, **kwargs):
        raise OSError("--scheduler needs dask.distributed: pip install 'bogie-cosim[dask]'")

    monkeypatch.setattr(engine, "make_backend", no_backend)
    sweep = Path(__file__).resolve().parents[2] / "sweeps" / "fy_speed.toml"
    empty = tmp_path / "empty"
    empty.mkdir()
    for out in (tmp_path / "new", empty):
        code = main(["sweep", str(sweep), "--out", str(out), "--fmu-dir", str(fmu_dir), "--scheduler", "tcp://x:1",
                     "--quiet"])
        err = capsys.readouterr().err
        assert code == 2 and err.count("\n") == 1 and "dask" in err, err
    assert not (tmp_path / "new").exists()
    assert list(empty.iterdir()) == []
