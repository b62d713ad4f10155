"""Both kinds of FMU (pythonfmu and native) under a strict FMI 2.0 importer, in a process of its own.

tests/fmu/importer_run.py drives each FMU; a crash there is a failed test, not a dead pytest.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from bogie_fmu_base.build import FMUS

RUNNER = Path(__file__).with_name("importer_run.py")


@pytest.fixture(scope="module", params=[(kind, m) for kind in ("pythonfmu", "native") for m in FMUS],
                ids=lambda p: f"{p[0]}-{p[1]}")
def report(request, fmu_dir, native_dir, tmp_path_factory):
    kind, model = request.param
    fmu = (fmu_dir if kind == "pythonfmu" else native_dir) / f"{model}.fmu"
    if not fmu.is_file():
        pytest.skip(f"no {kind} {model}.fmu")
    work = tmp_path_factory.mktemp(f"importer-{kind}-{model}")
    return subprocess.run([sys.executable, str(RUNNER), str(fmu), str(work)], capture_output=True, text=True,
                          timeout=300)


def _checks(proc) -> dict:
    assert proc.returncode == 0, f"the importer died (exit {proc.returncode}): {proc.stderr[-2000:]}"
    return json.loads(proc.stdout.splitlines()[-1])


def test_any_folder_and_any_file_uri_spelling(report):
    """A folder with a space, a non-ASCII letter and '%' in its name, and each RFC 8089 spelling of the
    resource URI: instantiated, and the same outputs as from a plain folder (pythonfmu 0.7 only strips
    "file://" and decodes "%20"; before the fix this crashed the host). A folder named with a literal
    "%20" is refused cleanly by the pythonfmu FMUs."""
    runs = _checks(report)["locations"]
    ref = runs.pop("plain file:///")
    pct20 = runs.pop("a%20b file:///")
    assert ref is not None
    for name, values in runs.items():
        assert values == ref, name
    if pct20 is None:  # pythonfmu: a folder holding "%20" cannot be passed on; refused in one line
        assert 'holds "%20", which pythonfmu 0.7 reads as a space' in report.stdout, report.stdout[-2000:]
    else:
        assert pct20 == ref
