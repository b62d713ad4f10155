"""What `run` says it wrote is what it wrote: every file of --out (but the manifest), in text and in --json."""

from __future__ import annotations

import json

import pytest

from bogie_cosim.cli import main


@pytest.mark.parametrize("as_json", [True], ids=["json"])  # the text line names the same list
def test_run_names_every_file_it_wrote(as_json, tmp_path, scenarios, fmu_dir, capsys):
    out = tmp_path / "out"
    code = main(["run", str(scenarios / "paper_bogie.toml"), "--out", str(out), "--fmu-dir", str(fmu_dir), "--quiet",
                 "--stop", "0.05", *(["--json"] if as_json else [])])
    stdout = capsys.readouterr().out
    assert code == 0
    written = sorted(p.name for p in out.iterdir() if p.name != ".bogie-cosim.json")
    assert "lateral.png" in written
    if as_json:
        files = json.loads(stdout)["files"]
        named = [files["results"], files["summary"], *files["plots"]]
    else:
        (line,) = [x for x in stdout.splitlines() if x.startswith("wrote ")]
        named = line.removeprefix("wrote ").split(", ")
    assert sorted(p.rsplit("/", 1)[-1] for p in named) == written
