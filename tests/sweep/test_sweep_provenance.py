"""sweep.json records where its numbers come from: the sweep and scenario files, the FMUs with GUID
and content hash, the package versions and the git commit."""

from __future__ import annotations

import hashlib
import json
import zipfile

from bogie_cosim.cli import main


def test_sweep_json_provenance(write_sweep, fmu_dir, tmp_path, capsys):
    sweep = write_sweep([{"path": "speed.kmh", "values": [200.0]}], stop=0.05)
    out = tmp_path / "out"
    assert main(["sweep", str(sweep), "--out", str(out), "--workers", "1", "--fmu-dir", str(fmu_dir), "--quiet",
                 "--no-plots"]) == 0
    prov = json.loads((out / "sweep.json").read_text())["provenance"]
    assert prov["sweep_file"]["sha256"] == hashlib.sha256(sweep.read_bytes()).hexdigest()
    assert prov["scenario_file"]["file"].endswith("paper_bogie.toml") and prov["scenario_file"]["sha256"]
    assert {"WheelRail", "BogieFrame", "DriveUnit"} <= set(prov["fmus"])
    for fmu in prov["fmus"].values():
        with open(fmu["file"], "rb") as fh:
            assert fmu["sha256"] == hashlib.sha256(fh.read()).hexdigest()
        with zipfile.ZipFile(fmu["file"]) as zf:
            assert f'guid="{fmu["guid"]}"' in zf.read("modelDescription.xml").decode()
    assert {"numpy", "fmpy", "git_commit"} <= set(prov["versions"])
