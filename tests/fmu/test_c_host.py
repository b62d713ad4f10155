"""Each FMU runs in a plain C FMI host (dlopen, no Python in the process) exactly as in fmpy.

tests/fmu/c_host/host.c is compiled with the system compiler against the FMI 2.0
headers that fmpy ships (fmpy/c-code). It runs in an empty environment (only
PATH=/usr/bin:/bin: no PYTHONHOME, PYTHONPATH or virtualenv), so the FMU's
loader has to start the interpreter of the build environment by itself. Its
outputs after instantiate -> setup -> init -> 300 doStep must equal fmpy's
simulate_fmu with the same start values. The same Python code computes both;
they differ only because fmpy's step sizes, (n+1)·h - n·h, vary in the last
bits (measured: up to 6e-11 N on forces of kN), so the test asks for 1e-12 of
each signal's range.
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

HOST = Path(__file__).with_name("c_host") / "host.c"
STEP, STEPS = 0.005, 300
#: start values per FMU: an initial displacement of the unit's body and, for the wheelset, the speed
CASES = {
    "WheelRail": {"y0": 1e-3, "psi0": 2e-4, "v": 50.0},
    "BogieFrame": {"y0": 1e-3, "vpsi0": 1e-3},
    "DriveUnit": {"y0": 1e-3, "f_y": 2.5},
}
CLEAN_ENV = {"PATH": "/usr/bin:/bin"}


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    exe = tmp_path_factory.mktemp("host") / "host"
    headers = Path(fmpy.__file__).parent / "c-code"
    subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", f"-I{headers}", str(HOST), "-o", str(exe),
                    "-ldl"], check=True, capture_output=True, text=True)
    return exe


def _extract(fmu: Path, dest: Path) -> Path:
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(dest)
    return dest


def _host_run(host: Path, root: Path, binary: str, md, values: dict, outputs: list[str]):
    by_name = {v.name: v for v in md.modelVariables}
    args = [str(host), str(root / "binaries/linux64" / binary), str(root / "resources"), md.guid, repr(STEP),
            str(STEPS)]
    for name, value in values.items():
        args += ["-i" if by_name[name].type == "Integer" else "-r", f"{by_name[name].valueReference}={value!r}"]
    for name in outputs:
        args += ["-o", str(by_name[name].valueReference)]
    return subprocess.run(args, capture_output=True, text=True, env=CLEAN_ENV, timeout=120)


@pytest.mark.parametrize("model", list(CASES))
def test_c_host_matches_fmpy(host, fmu_dir, tmp_path, model):
    fmu = fmu_dir / f"{model}.fmu"
    md = read_model_description(str(fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    root = _extract(fmu, tmp_path / model)
    proc = _host_run(host, root, f"{model}.so", md, CASES[model], outputs)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = np.array([[float(x) for x in line.split(",")] for line in proc.stdout.splitlines()[1:]])
    assert rows.shape == (STEPS + 1, 1 + len(outputs))

    ref = simulate_fmu(str(fmu), start_values=CASES[model], stop_time=STEPS * STEP, output_interval=STEP,
                       output=outputs)
    assert len(ref) == STEPS + 1
    np.testing.assert_allclose(rows[:, 0], ref["time"], rtol=0, atol=1e-12)
    moved = 0
    for k, name in enumerate(outputs, start=1):
        scale = np.abs(ref[name]).max()
        np.testing.assert_allclose(rows[:, k], ref[name], rtol=0, atol=1e-12 * scale, err_msg=name)
        moved += scale > 0
    assert moved >= 4  # the initial displacement excites the unit


def test_pythonfmu_binary_alone_does_not_load_without_python(host, fmu_dir, tmp_path):
    """Why the loader exists: pythonfmu's own binary has no dependency on libpython."""
    fmu = fmu_dir / "DriveUnit.fmu"
    md = read_model_description(str(fmu))
    root = _extract(fmu, tmp_path / "raw")
    proc = _host_run(host, root, "libpythonfmu-export.so", md, {}, ["y"])
    assert proc.returncode == 3
    assert "undefined symbol" in proc.stderr and "Py" in proc.stderr
