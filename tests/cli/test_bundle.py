"""``bogie-cosim bundle``: the hand-off folder is complete and consistent, and its SSP runs elsewhere.

The bundle of the paper bogie is made once (module fixture, with both platforms when mingw-w64 is
installed). Checked against independent sources, not against the bundle's own code:

* the FMUs inside each SSP are the bundled files, byte for byte (SHA-256);
* the parameter sheet equals the parameter bindings of the SSD (read here with ElementTree) and,
  for values the scenario does not set, the start values of the FMUs' model descriptions (fmpy);
  and it equals the ``parameters`` that a run of the bundled SSP records in its summary.json;
* the native SSP run by our master gives the results.csv of the TOML scenario with the same FMUs
  byte for byte, and run by OSP libcosim (fixed step, Jacobi) agrees with our master set to Jacobi
  within 1e-9 of each signal's largest magnitude (tests/interop/test_libcosim.py: 1.2e-14 measured).
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from bogie_cosim.cli import main
from tests.generic_master.ssp_archive import resolved_ssd

NAME = "paper_bogie"
MODELS = ("WheelRail", "BogieFrame", "DriveUnit")
SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
SSD = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
RUNNER = Path(__file__).resolve().parents[1] / "interop" / "libcosim_runner.py"


def _platforms() -> list[str]:
    from bogie_native.pack import have_mingw

    return ["linux64", "win64"] if have_mingw() else ["linux64"]


@pytest.fixture(scope="module")
def bundle(scenarios, tmp_path_factory) -> Path:
    """The bundle of the paper bogie, made from an empty working folder that it must leave empty."""
    work = tmp_path_factory.mktemp("bundle")
    out = work / "out"
    here = os.getcwd()
    os.chdir(work)
    try:
        assert main(["bundle", str(scenarios / f"{NAME}.toml"), "--out", "out",
                     "--platforms", ",".join(_platforms())]) == 0
    finally:
        os.chdir(here)
    assert [p.name for p in work.iterdir()] == ["out"]  # nothing written outside --out
    return out


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _sheet(bundle: Path) -> list[dict[str, str]]:
    with open(bundle / "parameters.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def _bindings(ssp: Path) -> dict[tuple[str, str], str]:
    """(instance, variable) -> the value text of its SSD parameter binding."""
    root = ET.fromstring(resolved_ssd(ssp))  # the values of the parameter set files, where they are bound
    out = {}
    for comp in root.iter(f"{SSD}Component"):
        for p in comp.iter(f"{SSV}Parameter"):
            out[(comp.get("name"), p.get("name"))] = p[0].get("value")
    return out


def _typed(row: dict[str, str]) -> object:
    """A sheet value as the FMI type of its row."""
    text = row["value"]
    return {"Real": float, "Integer": int, "Boolean": lambda t: t == "True"}.get(row["type"], str)(text)


def test_bundle_has_every_file_and_the_ssps_carry_the_bundled_fmus(bundle):
    for kind in ("native", "pythonfmu"):
        assert sorted(p.name for p in (bundle / "fmus" / kind).iterdir()) == sorted(f"{m}.fmu" for m in MODELS)
    for name in ("README.txt", "parameters.csv", "parameters.md", "ports.md", f"{NAME}.ssp", f"{NAME}_pythonfmu.ssp"):
        assert (bundle / name).is_file(), name
    for ssp, kind in ((f"{NAME}.ssp", "native"), (f"{NAME}_pythonfmu.ssp", "pythonfmu")):
        with zipfile.ZipFile(bundle / ssp) as zf:
            inside = {Path(n).name: _sha(zf.read(n)) for n in zf.namelist()
                      if n.startswith("resources/") and n.endswith(".fmu")}
        bundled = {p.name: _sha(p.read_bytes()) for p in (bundle / "fmus" / kind).iterdir()}
        assert inside == bundled, ssp
    native = {md.generationTool.split()[0] for md in
              (read_model_description(str(p)) for p in (bundle / "fmus/native").iterdir())}
    assert native == {"bogie_native"}


def test_native_fmus_carry_the_requested_platforms(bundle):
    for model in MODELS:
        with zipfile.ZipFile(bundle / "fmus/native" / f"{model}.fmu") as zf:
            names = [n for n in zf.namelist() if n.startswith("binaries/") and n.count("/") == 2]
        platforms = sorted({n.split("/")[1] for n in names})
        assert platforms == _platforms(), model
    readme = (bundle / "README.txt").read_text()
    assert f"fmus/native/WheelRail.fmu: native, binaries for {', '.join(_platforms())}" in readme
    assert "fmus/pythonfmu/WheelRail.fmu: pythonfmu, binaries for linux64" in readme
    for host in ("fmpy", "OMSimulator", "libcosim"):
        assert host in readme


def test_parameter_sheet_equals_the_ssp_bindings_and_the_fmu_defaults(bundle):
    rows = _sheet(bundle)
    for ssp in (f"{NAME}.ssp", f"{NAME}_pythonfmu.ssp"):
        bindings = _bindings(bundle / ssp)
        given = {(r["instance"], r["name"]): r["value"] for r in rows if r["source"] == "scenario"}
        assert given == bindings, ssp
    starts = {}
    for model in MODELS:
        md = read_model_description(str(bundle / "fmus/native" / f"{model}.fmu"))
        starts[model] = {v.name: (v.type, v.start, v.unit or (v.declaredType.unit if v.declaredType else None) or "")
                         for v in md.modelVariables}
    instance_model = {"wheelset_front": "WheelRail", "wheelset_rear": "WheelRail", "frame": "BogieFrame",
                      "drive_front": "DriveUnit", "drive_rear": "DriveUnit"}
    assert {r["instance"] for r in rows} == set(instance_model)
    for r in rows:
        kind, start, unit = starts[instance_model[r["instance"]]][r["name"]]
        assert (r["type"], r["unit"]) == (kind, unit), r
        if r["source"] == "FMU default":
            assert _typed(r) == ({"Real": float, "Integer": int}.get(kind, str))(start or ""), r
    # the scenario's own values are in the sheet (scenarios/paper_bogie.toml)
    value = {(r["instance"], r["name"]): _typed(r) for r in rows}
    assert value[("wheelset_front", "y0")] == 0.001 and value[("drive_rear", "xi_y")] == 0.3
    assert value[("wheelset_rear", "v")] == pytest.approx(200 / 3.6, rel=1e-15)
    markdown = (bundle / "parameters.md").read_text()
    assert all(f"`{r['name']}`" in markdown for r in rows)


def test_ports_md_documents_every_port_of_every_bundled_fmu(bundle):
    text = (bundle / "ports.md").read_text()
    for kind in ("native", "pythonfmu"):
        for model in MODELS:
            section = text.split(f"## fmus/{kind}/{model}.fmu", 1)[1].split("\n## ", 1)[0]
            md = read_model_description(str(bundle / "fmus" / kind / f"{model}.fmu"))
            ports = [v.name for v in md.modelVariables if v.causality in ("input", "output", "parameter")]
            assert ports and all(f"`{p}`" in section for p in ports), (kind, model)


def test_bundled_ssp_runs_in_our_master_as_the_scenario(bundle, scenarios, tmp_path):
    short = ["--stop", "0.1", "--quiet", "--no-plots"]
    assert main(["run", str(bundle / f"{NAME}.ssp"), "--out", str(tmp_path / "ssp"), *short]) == 0
    assert main(["run", str(scenarios / f"{NAME}.toml"), "--fmu-dir", str(bundle / "fmus/native"),
                 "--out", str(tmp_path / "toml"), *short]) == 0
    assert (tmp_path / "ssp/results.csv").read_bytes() == (tmp_path / "toml/results.csv").read_bytes()
    recorded = json.loads((tmp_path / "ssp/summary.json").read_text())["parameters"]
    sheet = {}
    for r in _sheet(bundle):
        if r["causality"] == "parameter":
            sheet.setdefault(r["instance"], {})[r["name"]] = _typed(r)
    assert recorded == sheet


def test_bundled_ssp_runs_in_libcosim_as_in_our_jacobi(bundle, tmp_path):
    pytest.importorskip("libcosimpy")
    from bogie_cosim.scenario.ssp import load_ssp_scenario
    from orchestrator.execution import Simulation
    from orchestrator.observers import MemoryRecorder

    steps, step = 40, 0.005
    out = tmp_path / "libcosim.csv"
    proc = subprocess.run([sys.executable, str(RUNNER), str(bundle / f"{NAME}.ssp"), str(steps), str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    with open(out, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        theirs = np.array([[float(x) for x in row] for row in reader])
    scenario = load_ssp_scenario(bundle / f"{NAME}.ssp", tmp_path / "j",
                                 ['simulation.algorithm="jacobi"', f"output.interval={step}",
                                  f"simulation.stop={steps * step}"])
    mem = MemoryRecorder()
    with Simulation(scenario.system) as sim:
        sim.run([mem])
    ours = np.column_stack([mem.time, mem.values])[1:]
    ours = ours[:, [0, *(1 + mem.names.index(n) for n in header[1:])]]
    assert theirs.shape == ours.shape == (steps, len(header))
    scale = np.abs(ours).max(axis=0)
    assert scale[1 + header[1:].index("wheelset_front.y")] > 1e-4  # the run moves (1 mm initial displacement)
    assert np.all(np.abs(theirs - ours).max(axis=0) <= 1e-9 * np.where(scale > 0, scale, 1.0))


@pytest.mark.slow  # a second bundle, built from scratch
def test_overrides_and_linux64_only(scenarios, tmp_path):
    out = tmp_path / "b"
    assert main(["bundle", str(scenarios / f"{NAME}.toml"), "--out", str(out), "--platforms", "linux64",
                 "--set", "instances.frame.parameters.m_f=7500"]) == 0
    with zipfile.ZipFile(out / "fmus/native/BogieFrame.fmu") as zf:
        assert {n.split("/")[1] for n in zf.namelist() if n.startswith("binaries/")} == {"linux64"}
    row = next(r for r in _sheet(out) if (r["instance"], r["name"]) == ("frame", "m_f"))
    assert (row["value"], row["source"]) == ("7500.0", "scenario")
    for ssp in (f"{NAME}.ssp", f"{NAME}_pythonfmu.ssp"):
        assert _bindings(out / ssp)[("frame", "m_f")] == "7500.0"


def test_missing_cross_compiler_is_a_one_line_error_and_writes_nothing(scenarios, tmp_path, capsys, monkeypatch):
    import bogie_native.pack

    monkeypatch.setattr(bogie_native.pack, "have_mingw", lambda: False)
    out = tmp_path / "b"
    assert main(["bundle", str(scenarios / f"{NAME}.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "x86_64-w64-mingw32-gcc" in err and "--platforms linux64" in err
    assert not out.exists()


@pytest.mark.parametrize("args,key", [
    (["--platforms", "win64"], "--platforms"),
    (["--platforms", "linux64,mac"], "--platforms"),
    (["--set", "instances.wheelset_front.parameters.wheel_profile=\"/dev/zero\""],
     "instances.wheelset_front.parameters.wheel_profile: /dev/zero is not a regular file"),  # before any build
])
def test_bad_bundles_are_one_line_errors(scenarios, tmp_path, capsys, args, key):
    out = tmp_path / "b"
    assert main(["bundle", str(scenarios / f"{NAME}.toml"), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and key in err and "Traceback" not in err
    assert not out.exists()


@pytest.mark.slow  # a second bundle, built from scratch
def test_fmi3_adds_the_native_fmi3_fmus(scenarios, tmp_path):
    out = tmp_path / "b3"
    assert main(["bundle", str(scenarios / f"{NAME}.toml"), "--out", str(out), "--platforms", "linux64",
                 "--fmi3"]) == 0
    for model in MODELS:
        fmu = out / "fmus/native3" / f"{model}.fmu"
        md = read_model_description(str(fmu))
        fmi2 = read_model_description(str(out / "fmus/native" / f"{model}.fmu"))
        assert (md.fmiVersion, md.guid) == ("3.0", fmi2.guid)
        with zipfile.ZipFile(fmu) as zf:
            assert {n.split("/")[1] for n in zf.namelist() if n.startswith("binaries/")} == {"x86_64-linux"}
    readme = (out / "README.txt").read_text()
    assert ("fmus/native3/WheelRail.fmu: native, FMI 3.0 co-simulation and Model Exchange, binaries for "
            "x86_64-linux") in readme
    assert "## fmus/native3/WheelRail.fmu" in (out / "ports.md").read_text()


def test_without_fmi3_there_are_no_fmi3_fmus(bundle):
    assert not (bundle / "fmus/native3").exists()
    assert "native3" not in (bundle / "README.txt").read_text()
