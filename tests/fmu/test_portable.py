"""What makes an FMU portable, checked on the built files (the recipient test runs them).

* no file of any FMU holds a path of the building machine (its Python's prefix,
  the venv, the checkout) and the binary records no libpython;
* the FMUs claim only the platform whose binary carries our loader (linux64);
* ``resources/requirements.txt`` lists the packages with lower bounds, the same
  as pyproject.toml, and the FMU's runtime imports nothing else from site-packages;
* ``bogie-cosim fmu-check`` answers exit 0, or exit 2 with one line per problem
  and the pip line.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest
from fmpy import supported_platforms

from bogie_fmu_base.build import FMUS
from bogie_fmu_base.status_shim import REQUIREMENTS

from . import hosts

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("model", list(FMUS))
def test_fmu_holds_no_path_of_the_building_machine(fmu_dir, model):
    marks = {p.encode() for p in (sys.prefix, sys.base_prefix, str(ROOT), sys.executable)}
    with zipfile.ZipFile(fmu_dir / f"{model}.fmu") as zf:
        for name in zf.namelist():
            data = zf.read(name)
            found = [m.decode() for m in marks if m in data]
            assert not found, f"{model}.fmu:{name} contains {found}"
        binary = zf.read(f"binaries/linux64/{model}.so")
    assert b"libpython3." not in binary  # no DT_NEEDED, RUNPATH or name of a particular libpython


@pytest.mark.parametrize("model", list(FMUS))
def test_fmu_claims_linux64_only(fmu_dir, model):
    assert supported_platforms(str(fmu_dir / f"{model}.fmu")) == ["linux64"]


def test_requirements_have_lower_bounds_as_in_pyproject(fmu_dir):
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    for model in FMUS:
        with zipfile.ZipFile(fmu_dir / f"{model}.fmu") as zf:
            lines = zf.read("resources/requirements.txt").decode().split()
        assert lines == list(REQUIREMENTS)
    for line in REQUIREMENTS:
        assert ">=" in line and line in deps, line


_IMPORTS = """
import json, sys, sysconfig
sys.path.insert(0, sys.argv[1])
before = set(sys.modules)
__import__(open(sys.argv[1] + "/slavemodule.txt").read().strip())
site = sysconfig.get_paths()["purelib"] + "/"
files = [getattr(sys.modules[m], "__file__", None) or "" for m in set(sys.modules) - before]
print(json.dumps(sorted({f[len(site):].split("/")[0] for f in files if f.startswith(site)})))
"""


@pytest.mark.parametrize("model", list(FMUS))
def test_fmu_runtime_imports_only_its_requirements(fmu_dir, tmp_path, model):
    root = hosts.extract(fmu_dir / f"{model}.fmu", tmp_path / model)
    done = subprocess.run([sys.executable, "-c", _IMPORTS, str(root / "resources")], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert set(json.loads(done.stdout)) <= {r.split(">=")[0] for r in REQUIREMENTS}


def _fmu_check(fmu: Path, python: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bogie_cosim.cli", "fmu-check", str(fmu), "--python", python],
                          capture_output=True, text=True, timeout=300)


def test_fmu_check_accepts_this_python(fmu_dir):
    proc = _fmu_check(fmu_dir / "DriveUnit.fmu", sys.executable)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip() == f"DriveUnit.fmu: {sys.executable} (Python {sys.version.split()[0]}) can run it"


def test_fmu_check_names_each_problem_and_the_pip_line(fmu_dir):
    try:
        bare = hosts.bare_venv("3.12" if sys.version_info[:2] != (3, 12) else "3.13")
    except hosts.HostUnavailable as e:
        pytest.skip(str(e))
    proc = _fmu_check(fmu_dir / "DriveUnit.fmu", str(bare))
    assert proc.returncode == 2
    assert proc.stdout.splitlines() == [
        *(f"DriveUnit.fmu: {bare} (Python {proc.stdout.split('(Python ')[1].split(')')[0]}) lacks {r} (not installed)"
          for r in REQUIREMENTS),
        f"fix: {bare} -m pip install " + " ".join(f'"{r}"' for r in REQUIREMENTS)]


def test_fmu_check_refuses_an_old_python(fmu_dir):
    old = hosts.pyenv_python("3.7")
    if old is None:
        pytest.skip("no CPython 3.7")
    proc = _fmu_check(fmu_dir / "DriveUnit.fmu", str(old))
    assert proc.returncode == 2
    assert proc.stdout.splitlines() == [f"DriveUnit.fmu: {old} is Python 3.7.16; the FMU needs CPython >= 3.10"] \
        or ("is Python 3.7." in proc.stdout and len(proc.stdout.splitlines()) == 1)
