"""Untrusted archives: zip slip, absolute paths, symlinks, size limits and XML entity bombs are refused.

The archives are crafted here; the checks must refuse them before anything is
written outside the extraction directory or any XML reaches lxml (fmpy).
"""

from __future__ import annotations

import os
import stat
import tempfile
import zipfile
from pathlib import Path

import pytest

from orchestrator import safezip
from orchestrator.errors import FmuLoadError
from orchestrator.slave import FmuModel


def make_zip(path, entries):
    """Write ``entries`` [(name or ZipInfo, bytes)] to the zip ``path``."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in entries:
            zf.writestr(name, data)
    return path


@pytest.mark.parametrize("name", ["../evil.txt", "a/../../evil.txt", "/tmp/evil_abs_i7.txt", "C:/evil.txt",
                                  "a\\..\\..\\evil.txt", "./../evil.txt"])
def test_path_traversal_and_absolute_paths_are_refused(tmp_path, name):
    archive = make_zip(tmp_path / "slip.zip", [("modelDescription.xml", b"<a/>"), (name, b"owned")])
    dest = tmp_path / "x" / "dest"
    dest.mkdir(parents=True)
    with pytest.raises(FmuLoadError, match=r"escapes|absolute"):
        safezip.extract_fmu(archive, dest)
    written = {p.name for p in tmp_path.rglob("*")} | set(os.listdir("/tmp"))
    assert "evil.txt" not in written and "evil_abs_i7.txt" not in written
    assert not any(dest.iterdir())  # refused before extracting anything


def test_symlink_entry_is_refused(tmp_path):
    link = zipfile.ZipInfo("resources/passwd")
    link.external_attr = (stat.S_IFLNK | 0o777) << 16
    archive = make_zip(tmp_path / "link.zip", [(link, b"/etc/passwd")])
    with pytest.raises(FmuLoadError, match="symbolic link"):
        safezip.extract_fmu(archive, tmp_path / "dest")


def test_entry_count_and_total_size_limits(tmp_path, monkeypatch):
    archive = make_zip(tmp_path / "many.zip", [(f"f{k}", b"0123456789") for k in range(5)])
    monkeypatch.setattr(safezip, "MAX_ENTRIES", 4)
    with pytest.raises(FmuLoadError, match="entries exceed the limit"):
        safezip.extract_fmu(archive, tmp_path / "d1")
    monkeypatch.setattr(safezip, "MAX_ENTRIES", 10)
    monkeypatch.setattr(safezip, "MAX_TOTAL_BYTES", 40)
    with pytest.raises(FmuLoadError, match="bytes uncompressed exceed the limit"):
        safezip.extract_fmu(archive, tmp_path / "d2")


def test_zip_bomb_compression_ratio_is_refused(tmp_path):
    archive = make_zip(tmp_path / "bomb.zip", [("resources/zeros.bin", bytes(8 << 20))])  # ~1000:1
    with pytest.raises(FmuLoadError, match="suspicious compression ratio"):
        safezip.extract_fmu(archive, tmp_path / "dest")


def md(doctype: str, name: str) -> bytes:
    return (f'<?xml version="1.0"?>\n{doctype}\n<fmiModelDescription fmiVersion="2.0" modelName="{name}" '
            'guid="{0}"><CoSimulation modelIdentifier="M"/><ModelVariables/><ModelStructure/>'
            "</fmiModelDescription>\n").encode()


BILLION_LAUGHS = "<!DOCTYPE lolz [<!ENTITY lol0 \"lol\">" + "".join(
    f'<!ENTITY lol{i} "{f"&lol{i - 1};" * 10}">' for i in range(1, 10)) + "]>"
XXE = '<!DOCTYPE m [<!ENTITY x SYSTEM "file:///etc/passwd">]>'


@pytest.mark.parametrize("doctype, name", [(BILLION_LAUGHS, "&lol9;"), (XXE, "&x;"),
                                           ('<!DOCTYPE m [<!ENTITY e "small">]>', "&e;")],
                         ids=["billion laughs", "external entity", "any internal entity"])
def test_xml_with_entities_is_refused_before_lxml(tmp_path, doctype, name, monkeypatch):
    fmu = make_zip(tmp_path / "bomb.fmu", [("modelDescription.xml", md(doctype, name))])
    scratch = tmp_path / "tmp"  # a temp folder of this test's own: other processes cannot disturb it
    scratch.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    with pytest.raises(FmuLoadError, match="refused, declares a DTD or entities"):
        FmuModel(fmu)
    assert os.listdir(scratch) == []  # nothing extracted


def test_xml_size_limit_and_malformed_xml(tmp_path, monkeypatch):
    fmu = make_zip(tmp_path / "big.fmu", [("modelDescription.xml", md("", "x" * 1000))])
    monkeypatch.setattr(safezip, "MAX_XML_BYTES", 500)
    with pytest.raises(FmuLoadError, match="larger than 500 bytes"):
        safezip.check_model_description(fmu)
    monkeypatch.undo()
    broken = make_zip(tmp_path / "broken.fmu", [("modelDescription.xml", b"<fmiModelDescription>")])
    with pytest.raises(FmuLoadError, match="not well-formed XML"):
        safezip.check_model_description(broken)
    with pytest.raises(FmuLoadError, match=r"no modelDescription\.xml"):
        safezip.check_model_description(make_zip(tmp_path / "empty.fmu", [("a.txt", b"")]))


def test_real_fmu_with_a_traversal_entry_is_refused(tmp_path, fmu_dir):
    evil = tmp_path / "WheelRail.fmu"
    with zipfile.ZipFile(fmu_dir / "WheelRail.fmu") as zf, zipfile.ZipFile(evil, "w") as out:
        for info in zf.infolist():
            out.writestr(info, zf.read(info))
        out.writestr("../../evil.py", b"import os")
    with pytest.raises(FmuLoadError, match="escapes the extraction directory"):
        FmuModel(evil)


def test_our_fmus_pass_the_checks(fmu_dir):
    for name in ("WheelRail", "BogieFrame", "DriveUnit"):
        safezip.check_model_description(fmu_dir / f"{name}.fmu")


def test_cli_refuses_an_xml_bomb_fmu_in_one_line(tmp_path, fmu_dir, scenarios, capsys):
    import shutil

    from bogie_cosim.cli import main

    fmus = tmp_path / "fmus"
    shutil.copytree(fmu_dir, fmus)
    make_zip(fmus / "BogieFrame.fmu", [("modelDescription.xml", md(BILLION_LAUGHS, "&lol9;"))])
    code = main(["run", str(scenarios / "paper_bogie.toml"), "--out", str(tmp_path / "out"),
                 "--fmu-dir", str(fmus), "--quiet", "--no-plots"])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert err.startswith("bogie-cosim: error: instances.frame.fmu: ") and "declares a DTD" in err


def test_skipped_folders_are_checked_but_not_written(tmp_path):
    archive = make_zip(tmp_path / "fmu.zip", [("modelDescription.xml", b"<a/>"), ("binaries/linux64/m.so", b"elf"),
                                              ("resources/table.csv", b"1,2"), ("sources/m.c", b"int x;"),
                                              ("documentation/index.html", b"<p/>")])
    dest = tmp_path / "dest"
    dest.mkdir()
    safezip.extract_fmu(archive, dest, skip=safezip.NOT_RUN)
    written = sorted(str(p.relative_to(dest)) for p in dest.rglob("*") if p.is_file())
    assert written == ["binaries/linux64/m.so", "modelDescription.xml", "resources/table.csv"]
    evil = make_zip(tmp_path / "evil.zip", [("modelDescription.xml", b"<a/>"), ("sources/../../evil.c", b"x")])
    with pytest.raises(FmuLoadError, match="escapes"):  # a skipped entry is still checked
        safezip.extract_fmu(evil, tmp_path / "d2", skip=safezip.NOT_RUN)


def test_a_loaded_fmu_leaves_its_documentation_and_sources_zipped(native_dir):
    path = native_dir / "CarBody.fmu"
    with zipfile.ZipFile(path) as zf:
        names = zf.namelist()
    assert any(n.startswith("sources/") for n in names) and any(n.startswith("documentation/") for n in names)
    model = FmuModel(path)
    try:
        on_disk = {str(p.relative_to(model.directory)) for p in Path(model.directory).rglob("*") if p.is_file()}
        assert on_disk == {n for n in names if not n.endswith("/") and not n.startswith(safezip.NOT_RUN)}
    finally:
        model.close()
