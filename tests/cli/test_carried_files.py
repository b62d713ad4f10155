"""Files named by parameters (track, profiles, contact table) travel inside the FMUs of ``export-ssp``.

The exported SSP is moved to another folder and the files are deleted: run there by our master it
gives the results.csv of the scenario before the export, byte for byte, and the FMU taken out of it
and run alone by fmpy's ``simulate_fmu`` with the SSP's values gives the outputs of the original FMU
with the original file, bit for bit. Each file is stored once, under ``resources/files/``; hostile
files and references that leave the resources folder are refused in one line naming the key and
the value.
"""

from __future__ import annotations

import csv
import io
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu

from bogie_core.irregularity import generated_track
from bogie_core.track import track_csv_text
from bogie_core.wheelrail.profiles import rail_60e1, s1002
from bogie_cosim.cli import main

SSV = "{http://ssp-standard.org/SSP1/SystemStructureParameterValues}"
SHORT = ["--quiet", "--no-plots"]
LIBCOSIM_RUNNER = Path(__file__).resolve().parents[1] / "interop" / "libcosim_runner.py"
STOP = 0.3


def _profile_csv(profile) -> str:
    return "s_mm,z_mm\n" + "".join(f"{float(s) * 1e3!r},{float(z) * 1e3!r}\n" for s, z in zip(profile.s, profile.z))


def _write_files(folder: Path) -> dict[str, bytes]:
    """wheel.csv, rail.csv (S1002, 60E1 as profile files) and track.csv (DB-high, seed 1) in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    track = generated_track("DB-high", 1, 200.0, 1.0, 80.0, 10.0)
    texts = {"wheel.csv": _profile_csv(s1002()), "rail.csv": _profile_csv(rail_60e1()),
             "track.csv": track_csv_text(track.s, track.y, track.wavelength_min)}
    for name, text in texts.items():
        (folder / name).write_text(text)
    return {name: text.encode() for name, text in texts.items()}


#: the profile contact model on the profile files, or on a contact table
PROFILES = {"contact_model": "profile", "wheel_profile": "wheel.csv", "rail_profile": "rail.csv"}
TABLE = {"contact_model": "profile", "contact_table": "contact_geometry.csv"}


def _scenario(folder: Path, scenarios: Path, wheelset: dict[str, str] | None = None) -> Path:
    """One wheelset (configuration 3) on track.csv (relative to the current folder, as --set gives it), with
    the ``wheelset`` parameters (file names relative as well)."""
    text = f'include = "{scenarios / "config3_single_wheelset.toml"}"\n[simulation]\nstop = {STOP}\n'
    text += '[parameters]\ntrack_file = "track.csv"\n[instances.wheelset_front.parameters]\n'
    text += "".join(f'{k} = "{v}"\n' for k, v in (wheelset or {}).items())
    path = folder / "scenario.toml"
    path.write_text(text)
    return path


def _nested(ssp: Path, fmu: str = "resources/WheelRail.fmu") -> zipfile.ZipFile:
    with zipfile.ZipFile(ssp) as zf:
        return zipfile.ZipFile(io.BytesIO(zf.read(fmu)))


def _ssv_values(ssp: Path, component: str) -> dict[str, object]:
    with zipfile.ZipFile(ssp) as zf:
        root = ET.fromstring(zf.read(f"resources/parameters/{component}.ssv"))
    values: dict[str, object] = {}
    for p in root.iter(f"{SSV}Parameter"):
        typed = p[0]
        kind, text = typed.tag.rpartition("}")[2], typed.get("value")
        values[p.get("name")] = {"Real": float, "Integer": int, "Boolean": lambda t: t == "true"}.get(kind, str)(text)
    return values


def _export(scenario: Path, fmus: Path, out: Path, *extra: str) -> int:
    return main(["export-ssp", str(scenario), "-o", str(out), "--fmu-dir", str(fmus), *extra])


@pytest.mark.parametrize("kind,wheelset", [("pythonfmu", PROFILES), ("pythonfmu", TABLE), ("native", {})],
                         ids=["pythonfmu-profiles", "pythonfmu-table", "native"])
def test_the_exported_ssp_runs_elsewhere_without_the_files(kind, wheelset, fmu_dir, native_dir, scenarios, tmp_path,
                                                           monkeypatch):
    """pythonfmu: profile files or a contact table, and a track file; native (no profile model): the track file."""
    fmus = fmu_dir if kind == "pythonfmu" else native_dir
    work = tmp_path / "work"
    originals = _write_files(work)
    scenario = _scenario(work, scenarios, wheelset)
    monkeypatch.chdir(work)
    if "contact_table" in wheelset:
        assert main(["contact", "--out", str(tmp_path / "contact"), "--no-plots"]) == 0
        shutil.copy(tmp_path / "contact" / "contact_geometry.csv", work)
        originals["contact_geometry.csv"] = (work / "contact_geometry.csv").read_bytes()
    assert main(["run", str(scenario), "--fmu-dir", str(fmus), "--out", str(tmp_path / "before"), *SHORT]) == 0
    assert _export(scenario, fmus, work / "ssp") == 0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    ssp = Path(shutil.move(work / "ssp" / "scenario.ssp", elsewhere / "scenario.ssp"))
    monkeypatch.chdir(elsewhere)
    shutil.rmtree(work)

    carried = {"track.csv", *(v for k, v in wheelset.items() if k != "contact_model")}
    with _nested(ssp) as fmu:
        inside = {n.removeprefix("resources/files/"): fmu.read(n) for n in fmu.namelist()
                  if n.startswith("resources/files/")}
    assert inside == {name: originals[name] for name in carried}
    values = _ssv_values(ssp, "wheelset_front")
    assert {values[p] for p in ("track_file", "wheel_profile", "rail_profile", "contact_table") if p in values} \
        >= {f"files/{name}" for name in carried}

    assert main(["run", str(ssp), "--out", str(elsewhere / "after"), *SHORT]) == 0
    before = (tmp_path / "before" / "results.csv").read_bytes()
    assert (elsewhere / "after" / "results.csv").read_bytes() == before
    rows = list(csv.reader(io.StringIO(before.decode())))
    column = rows[0].index("wheelset_front.y_track")
    assert max(abs(float(r[column])) for r in rows[1:]) > 1e-4  # the track was used


@pytest.mark.parametrize("kind", ["pythonfmu", "native"])
def test_fmpy_runs_the_carried_fmu_alone_as_the_original(kind, fmu_dir, native_dir, scenarios, tmp_path,
                                                         monkeypatch):
    fmus = fmu_dir if kind == "pythonfmu" else native_dir
    work = tmp_path / "work"
    _write_files(work)
    monkeypatch.chdir(work)
    assert _export(_scenario(work, scenarios), fmus, tmp_path / "ssp") == 0
    ssp = tmp_path / "ssp" / "scenario.ssp"
    values = _ssv_values(ssp, "wheelset_front")
    assert values["track_file"] == "files/track.csv"
    run = {"stop_time": STOP, "output_interval": 0.01, "output": ["y", "y_track", "H"]}
    original = simulate_fmu(str(fmus / "WheelRail.fmu"), start_values={**values, "track_file": str(work / "track.csv")},
                            **run)
    with zipfile.ZipFile(ssp) as zf:
        (tmp_path / "WheelRail.fmu").write_bytes(zf.read("resources/WheelRail.fmu"))
    monkeypatch.chdir(tmp_path)
    shutil.rmtree(work)
    carried = simulate_fmu(str(tmp_path / "WheelRail.fmu"), start_values=values, **run)
    assert np.abs(original["y_track"]).max() > 1e-4
    for name in run["output"]:
        assert np.array_equal(carried[name], original[name]), name


def test_a_file_named_twice_is_stored_once_and_equal_names_stay_apart(fmu_dir, scenarios, tmp_path):
    """The paper bogie: both wheelsets on one rail file (a shared parameter) and on one track file; the front
    wheel profile is an identical copy of the rear one under another path; the rear one's other file of the
    same name gets ``wheel_2.csv``."""
    originals = _write_files(tmp_path / "a")
    (tmp_path / "b").mkdir()
    shutil.copy(tmp_path / "a" / "wheel.csv", tmp_path / "b" / "copy.csv")
    (tmp_path / "c").mkdir()
    other = originals["wheel.csv"].replace(b"s_mm,z_mm\n", b"s_mm,z_mm\n# worn\n")
    (tmp_path / "c" / "wheel.csv").write_bytes(other)
    sets = [f"parameters.rail_profile={tmp_path / 'a' / 'rail.csv'}", f"track.file={tmp_path / 'a' / 'track.csv'}",
            f"instances.wheelset_front.parameters.wheel_profile={tmp_path / 'a' / 'wheel.csv'}",
            f"instances.wheelset_rear.parameters.wheel_profile={tmp_path / 'b' / 'copy.csv'}",
            f"instances.wheelset_rear.parameters.contact_table={tmp_path / 'c' / 'wheel.csv'}"]
    args = [a for s in sets for a in ("--set", s)]
    assert _export(scenarios / "paper_bogie.toml", fmu_dir, tmp_path / "ssp", *args) == 0
    ssp = tmp_path / "ssp" / "paper_bogie.ssp"
    with _nested(ssp) as fmu:
        inside = {n: fmu.read(n) for n in fmu.namelist() if n.startswith("resources/files/")}
    assert inside == {"resources/files/rail.csv": originals["rail.csv"],
                      "resources/files/track.csv": originals["track.csv"],
                      "resources/files/wheel.csv": originals["wheel.csv"], "resources/files/wheel_2.csv": other}
    front, rear = _ssv_values(ssp, "wheelset_front"), _ssv_values(ssp, "wheelset_rear")
    assert front["wheel_profile"] == rear["wheel_profile"] == "files/wheel.csv"
    assert rear["contact_table"] == "files/wheel_2.csv"
    assert front["rail_profile"] == rear["rail_profile"] == "files/rail.csv"
    assert front["track_file"] == rear["track_file"] == "files/track.csv"
    with zipfile.ZipFile(ssp) as zf:
        assert sorted(n for n in zf.namelist() if n.endswith(".fmu")) == [
            "resources/BogieFrame.fmu", "resources/DriveUnit.fmu", "resources/WheelRail.fmu"]


@pytest.mark.parametrize("hostile", ["symlink", "fifo", "/dev/zero", "directory"])
def test_a_hostile_file_is_refused_in_one_line_naming_key_and_value(hostile, fmu_dir, scenarios, tmp_path, capsys):
    files = _write_files(tmp_path / "files") and tmp_path / "files"
    path = {"symlink": tmp_path / "link.csv", "fifo": tmp_path / "fifo.csv", "/dev/zero": Path("/dev/zero"),
            "directory": files}[hostile]
    if hostile == "symlink":
        path.symlink_to(files / "wheel.csv")
    elif hostile == "fifo":
        os.mkfifo(path)
    key = "instances.wheelset_front.parameters.wheel_profile"
    assert _export(scenarios / "paper_bogie.toml", fmu_dir, tmp_path / "ssp", "--set", f"{key}={path}") == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and key in err and str(path) in err and "Traceback" not in err, err
    assert ("is a symbolic link" if hostile == "symlink" else "is not a regular file") in err, err
    assert not (tmp_path / "ssp").exists() or os.listdir(tmp_path / "ssp") == []  # no FMU copies are left


def _with_value(ssp: Path, component: str, name: str, value: str) -> None:
    """Rewrite ``name`` in the parameter set of ``component`` inside the archive ``ssp`` to ``value``."""
    member = f"resources/parameters/{component}.ssv"
    with zipfile.ZipFile(ssp) as zf:
        entries = {n: zf.read(n) for n in zf.namelist()}
    root = ET.fromstring(entries[member])
    for p in root.iter(f"{SSV}Parameter"):
        if p.get("name") == name:
            p[0].set("value", value)
    entries[member] = ET.tostring(root)
    with zipfile.ZipFile(ssp, "w") as zf:
        for n, data in entries.items():
            zf.writestr(n, data)


@pytest.mark.parametrize("kind,parameter", [("pythonfmu", "wheel_profile"), ("pythonfmu", "track_file"),
                                            ("native", "track_file")])
def test_a_reference_leaving_the_resources_is_refused_naming_it(kind, parameter, fmu_dir, native_dir, scenarios,
                                                                tmp_path, monkeypatch, capsys):
    fmus = fmu_dir if kind == "pythonfmu" else native_dir
    work = tmp_path / "work"
    _write_files(work)
    monkeypatch.chdir(work)
    assert _export(_scenario(work, scenarios, PROFILES if kind == "pythonfmu" else {}), fmus, tmp_path / "ssp") == 0
    ssp = tmp_path / "ssp" / "scenario.ssp"
    reference = "files/../../../work/track.csv"
    _with_value(ssp, "wheelset_front", parameter, reference)
    capsys.readouterr()
    assert main(["run", str(ssp), "--out", str(tmp_path / "run"), *SHORT]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and parameter in err and reference in err and "'..'" in err, err


def test_a_bundle_carries_the_track_in_both_kinds_of_fmu(scenarios, tmp_path, monkeypatch):
    """One wheelset on a track file, bundled for linux64: both bundled WheelRail FMUs carry the track, the sheet
    gives the reference, and the native SSP runs without the file as the scenario did with it."""
    work = tmp_path / "work"
    originals = _write_files(work)
    scenario = _scenario(work, scenarios)
    monkeypatch.chdir(work)
    assert main(["bundle", str(scenario), "--out", str(tmp_path / "bundle"), "--platforms", "linux64"]) == 0
    bundle = tmp_path / "bundle"
    assert main(["run", str(scenario), "--fmu-dir", str(bundle / "fmus" / "native"), "--out", str(tmp_path / "toml"),
                 *SHORT]) == 0
    monkeypatch.chdir(tmp_path)
    shutil.rmtree(work)
    for kind in ("native", "pythonfmu"):
        with zipfile.ZipFile(bundle / "fmus" / kind / "WheelRail.fmu") as fmu:
            assert fmu.read("resources/files/track.csv") == originals["track.csv"], kind
    with open(bundle / "parameters.csv", newline="") as fh:
        sheet = {(r["instance"], r["name"]): r for r in csv.DictReader(fh)}
    assert sheet[("wheelset_front", "track_file")]["value"] == "files/track.csv"
    assert sheet[("wheelset_front", "track_file")]["source"] == "scenario"
    assert main(["run", str(bundle / "scenario.ssp"), "--out", str(tmp_path / "ssp"), *SHORT]) == 0
    assert (tmp_path / "ssp" / "results.csv").read_bytes() == (tmp_path / "toml" / "results.csv").read_bytes()


def test_libcosim_runs_the_carried_track_elsewhere_as_our_master(native_dir, scenarios, tmp_path, monkeypatch):
    """OSP libcosim (its own FMI library and resource location) on the moved SSP: the outputs of our master's
    run before the export, within 1e-9 of each signal's largest magnitude, on the carried track."""
    pytest.importorskip("libcosimpy")
    work = tmp_path / "work"
    _write_files(work)
    scenario = _scenario(work, scenarios)
    monkeypatch.chdir(work)
    assert main(["run", str(scenario), "--fmu-dir", str(native_dir), "--out", str(tmp_path / "before"), *SHORT]) == 0
    assert _export(scenario, native_dir, work / "ssp") == 0
    ssp = Path(shutil.move(work / "ssp" / "scenario.ssp", tmp_path / "scenario.ssp"))
    monkeypatch.chdir(tmp_path)
    shutil.rmtree(work)
    out = tmp_path / "libcosim.csv"
    done = subprocess.run([sys.executable, str(LIBCOSIM_RUNNER), str(ssp), str(round(STOP / 0.01)), str(out)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    with open(out, newline="") as fh:
        libcosim = list(csv.DictReader(fh))
    with open(tmp_path / "before" / "results.csv", newline="") as fh:
        ours = {round(float(r["time"]), 9): r for r in csv.DictReader(fh)}
    assert len(libcosim) == round(STOP / 0.01)
    for name in ("wheelset_front.y", "wheelset_front.y_track", "wheelset_front.H"):
        a = np.array([float(r[name]) for r in libcosim])
        b = np.array([float(ours[round(float(r["time"]), 9)][name]) for r in libcosim])
        assert np.abs(b).max() > 0 and np.abs(a - b).max() <= 1e-9 * np.abs(b).max(), name
    assert max(abs(float(r["wheelset_front.y_track"])) for r in libcosim) > 1e-4  # on the carried track
