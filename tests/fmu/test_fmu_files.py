"""What the FMUs ship besides their code: a clean model description, generated docs, cross-check files.

* ``fmpy validate`` finds no problem in any FMU;
* the port tables of the committed fmus/README.md are what the generator makes
  from the freshly built FMUs, and each FMU's documentation/index.html is
  generated from its own model description;
* each FMU's cross-check files (``documentation/<FMU>_in.csv``, ``_ref.csv``,
  ``_ref.opt``, also in ``src/<pkg>/doc/``) replay with the ``fmpy simulate``
  command within the stated tolerance RelTol of ``_ref.opt``: max |FMU - ref|
  <= RelTol · max |ref| per signal. The reference was computed without the
  FMU's stepper (bogie_cosim.analysis.crosscheck: DOP853 on the unit's equations).
"""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.util import read_csv
from fmpy.validation import validate_fmu

from bogie_cosim.analysis.crosscheck import CASES, read_opt
from bogie_fmu_base.build import FMUS, package_dir
from bogie_fmu_base.portdoc import index_html, update_readme

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("model", list(FMUS))
def test_fmpy_validate_is_clean(fmu_dir, model):
    assert validate_fmu(str(fmu_dir / f"{model}.fmu")) == []


def test_readme_port_tables_match_the_model_descriptions(fmu_dir):
    text = (ROOT / "fmus" / "README.md").read_text()
    assert update_readme(text, {m: fmu_dir / f"{m}.fmu" for m in FMUS}) == text, \
        "fmus/README.md is stale: run bogie-cosim fmu-docs"
    assert "| `der(frame.y,2)` | m/s2 | 0 |" in text


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.fmu)
def test_fmu_ships_its_docs_and_cross_check_files(fmu_dir, case):
    with zipfile.ZipFile(fmu_dir / f"{case.fmu}.fmu") as zf:
        index = zf.read("documentation/index.html").decode()
        for suffix in ("_in.csv", "_ref.csv", "_ref.opt"):
            name = f"{case.fmu}{suffix}"
            assert zf.read(f"documentation/{name}") == (package_dir(case.package) / "doc" / name).read_bytes()
    assert index == index_html(read_model_description(str(fmu_dir / f"{case.fmu}.fmu")))


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.fmu)
def test_cross_check_files_replay_with_fmpy_simulate(fmu_dir, tmp_path, case):
    doc = package_dir(case.package) / "doc"
    opt = read_opt(doc / f"{case.fmu}_ref.opt")
    ref = read_csv(doc / f"{case.fmu}_ref.csv")
    names = list(ref.dtype.names[1:])
    out = tmp_path / "out.csv"
    proc = subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", str(fmu_dir / f"{case.fmu}.fmu"),
                           "--input-file", str(doc / f"{case.fmu}_in.csv"), "--start-time", str(opt["StartTime"]),
                           "--stop-time", str(opt["StopTime"]), "--output-interval", str(opt["StepSize"]),
                           "--output-file", str(out), "--output-variables", *names],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = read_csv(out)
    np.testing.assert_allclose(res["time"], ref["time"], rtol=0, atol=1e-12)
    for name in names:
        scale = np.abs(ref[name]).max()
        assert scale > 0, name
        err = np.abs(res[name] - ref[name]).max() / scale
        assert err <= opt["RelTol"], f"{case.fmu}.{name}: {err:.3g} > {opt['RelTol']}"
