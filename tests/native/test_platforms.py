"""The native FMUs as files: fmpy-valid, the pythonfmu interface, buildable sources, and both platforms.

* ``fmpy validate`` is clean and every variable of the pythonfmu FMU (name,
  value reference, type, causality, variability, unit, start) is in the
  native FMU unchanged, so a host swaps one for the other without touching
  its connections;
* the binaries need only libc and libm (linux64) or KERNEL32 and msvcrt (win64);
* fmpy's own ``build_platform_binary`` (cmake) rebuilds binaries/linux64 from
  sources/ and the rebuilt FMU gives the same numbers;
* the plain C host of tests/fmu/c_host runs each native FMU in an empty
  environment and matches fmpy; a win64 build of the same host (mingw-w64,
  tests/native/win_compat maps dlopen to LoadLibrary) runs the win64 DLLs
  under wine, equal to the Linux results within 1e-12 of each signal's range.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from bogie_native.pack import MINGW
from bogie_native.specs import SPECS
from tests.fmu.hosts import HostUnavailable, build_c_host

HERE = Path(__file__).parent
HOST = HERE.parent / "fmu" / "c_host" / "host.c"
HEADERS = Path(fmpy.__file__).parent / "c-code"
STEP, STEPS = 0.005, 200
CASES = {
    "WheelRail": {"y0": 1e-3, "psi0": 2e-4, "v": 50.0},
    "BogieFrame": {"y0": 1e-3, "vpsi0": 1e-3},
    "DriveUnit": {"y0": 1e-3, "f_y": 2.5},
    "CarBody": {"y0": 1e-3, "vpsi0": 1e-4},
}
CLEAN_ENV = {"PATH": "/usr/bin:/bin"}
WINE = shutil.which("wine64") or shutil.which("wine")


@pytest.mark.parametrize("model", list(SPECS))
def test_fmpy_validate_is_clean(native_dir, model):
    assert validate_fmu(str(native_dir / f"{model}.fmu")) == []


@pytest.mark.parametrize("model", list(SPECS))
def test_same_variables_as_the_pythonfmu_fmu(native_dir, fmu_dir, model):
    def table(path):
        md = read_model_description(str(path))
        return [(v.name, v.valueReference, v.type, v.causality, v.variability, v.unit, v.start, v.initial)
                for v in md.modelVariables]

    native, python = table(native_dir / f"{model}.fmu"), table(fmu_dir / f"{model}.fmu")
    assert native[:len(python)] == python
    # then only the Model Exchange states and their derivatives (bogie_native.me_description)
    assert native[len(python):] and {v[3] for v in native[len(python):]} == {"local"}
    md = read_model_description(str(native_dir / f"{model}.fmu"))
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate


@pytest.mark.parametrize("model", list(SPECS))
def test_binaries_need_only_the_c_runtime(native_dir, tmp_path, model):
    root = _extract(native_dir / f"{model}.fmu", tmp_path)
    needed = subprocess.run(["readelf", "-d", str(root / "binaries/linux64" / f"{model}.so")], capture_output=True,
                            text=True, check=True).stdout
    libs = {line.split("[")[1].split("]")[0] for line in needed.splitlines() if "(NEEDED)" in line}
    assert libs <= {"libc.so.6", "libm.so.6"}, libs
    dll = root / "binaries/win64" / f"{model}.dll"
    if not dll.exists():
        pytest.skip("mingw-w64 not installed: no win64 binary")
    dump = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], capture_output=True, text=True,
                          check=True).stdout
    dlls = {line.split(":")[1].strip() for line in dump.splitlines() if "DLL Name" in line}
    assert dlls <= {"KERNEL32.dll", "msvcrt.dll"}, dlls


@pytest.mark.parametrize("model", list(SPECS))
def test_native_fmu_holds_no_path_of_the_building_machine(native_dir, model):
    """No file of the native FMU (binaries of both platforms included) names the building machine's Python,
    venv, checkout, build folder or toolchain: the win64 DLL is stripped of the mingw CRT's debug paths."""
    import tempfile

    marks = {p.encode() for p in (sys.prefix, sys.base_prefix, str(HERE.parents[1]), sys.executable,
                                  tempfile.gettempdir() + os.sep + "tmp", "/usr/x86_64-w64-mingw32", "mingw-w64-crt")}
    with zipfile.ZipFile(native_dir / f"{model}.fmu") as zf:
        for name in zf.namelist():
            found = [m.decode() for m in marks if m in zf.read(name)]
            assert not found, f"{model}.fmu:{name} contains {found}"


def _extract(fmu: Path, dest: Path) -> Path:
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(dest)
    return dest


def _outputs(md):
    return [v.name for v in md.modelVariables if v.causality == "output"]


@pytest.mark.parametrize("model", list(SPECS))
def test_fmpy_builds_the_sources_to_the_same_numbers(native_dir, tmp_path, monkeypatch, model):
    venv_bin = Path(sys.executable).parent
    if shutil.which("cmake") is None and (venv_bin / "cmake").exists():
        monkeypatch.setenv("PATH", f"{venv_bin}:{os.environ.get('PATH', '')}")  # cmake from the [test] extra
    if shutil.which("cmake") is None:
        pytest.skip("no cmake")
    from fmpy.build import build_platform_binary

    fmu = native_dir / f"{model}.fmu"
    root = _extract(fmu, tmp_path / "unzipped")
    shutil.rmtree(root / "binaries")
    (tmp_path / "build").mkdir()
    build_platform_binary(root, tmp_path / "build")
    assert (root / "binaries/linux64" / f"{model}.so").is_file()
    md = read_model_description(str(fmu))
    ref = simulate_fmu(str(fmu), start_values=CASES[model], stop_time=1.0, output_interval=STEP, output=_outputs(md))
    res = simulate_fmu(str(root), start_values=CASES[model], stop_time=1.0, output_interval=STEP, output=_outputs(md))
    for name in _outputs(md):
        np.testing.assert_allclose(res[name], ref[name], rtol=0, atol=1e-12 * (np.ptp(ref[name]) or 1.0), err_msg=name)


def test_the_build_instructions_of_docs_native_md_hold(native_dir, tmp_path):
    """docs/native.md names as many C files as sources/ has, and its build_platform_binary line, run as
    written from the folder holding the unzipped FMU (a relative folder name), rebuilds the binary."""
    import re

    if shutil.which("cmake") is None and not (Path(sys.executable).parent / "cmake").exists():
        pytest.skip("no cmake")
    text = (HERE.parents[1] / "docs" / "native.md").read_text()
    words = {"four": 4, "five": 5, "six": 6, "seven": 7, "eight": 8, "nine": 9}
    (count,) = re.findall(r"compile the (\w+) C files of `sources/`", text)
    root = _extract(native_dir / "CarBody.fmu", tmp_path / "unzipped_fmu_dir")
    assert words[count] == len(list((root / "sources").glob("*.c")))
    (line,) = re.findall(r'`python -c "([^"]*build_platform_binary[^"]*)"`', text)
    shutil.rmtree(root / "binaries")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ.get('PATH', '')}"}
    proc = subprocess.run([sys.executable, "-c", line], cwd=tmp_path, capture_output=True, text=True, env=env,
                          timeout=600)
    assert proc.returncode == 0, proc.stdout[-1500:] + proc.stderr[-1500:]
    assert (root / "binaries/linux64/CarBody.so").is_file()


# -- the plain C host, Linux and win64 ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def linux_host(tmp_path_factory) -> Path:
    try:
        return build_c_host(tmp_path_factory.mktemp("host"))
    except HostUnavailable as e:
        pytest.skip(str(e))


def win_exe(source: Path, headers: Path, exe: Path) -> Path:
    """The C host ``source`` built for win64 (mingw-w64; win_compat maps dlopen to LoadLibrary), or skip the test
    without mingw-w64 or wine."""
    if shutil.which(MINGW) is None or WINE is None:
        pytest.skip("mingw-w64 or wine not installed (.ci/run installs them)")
    subprocess.run([MINGW, "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", f"-I{HERE / 'win_compat'}",
                    f"-I{headers}", f"-I{HOST.parent}", str(source), "-o", str(exe)], check=True)
    return exe


def wait_for_wine() -> None:
    """Wait for the wine server the tests started."""
    wineserver = shutil.which("wineserver") or "/usr/lib/wine/wineserver"
    if Path(wineserver).exists():
        subprocess.run([wineserver, "-w"], timeout=60)


@pytest.fixture(scope="module")
def win_host(tmp_path_factory) -> Path:
    yield win_exe(HOST, HEADERS, tmp_path_factory.mktemp("winhost") / "host.exe")
    wait_for_wine()


def _args(md, values, binary, outputs):
    by_name = {v.name: v for v in md.modelVariables}
    args = [binary, "resources", md.guid, repr(STEP), str(STEPS)]
    for name, value in values.items():
        args += ["-i" if by_name[name].type == "Integer" else "-r", f"{by_name[name].valueReference}={value!r}"]
    for name in outputs:
        args += ["-o", str(by_name[name].valueReference)]
    return args


def _rows(proc):
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = np.array([[float(x) for x in line.split(",")] for line in proc.stdout.splitlines()[1:]])
    assert rows.shape[0] == STEPS + 1
    return rows


def _linux_rows(linux_host, native_dir, tmp_path, model):
    fmu = native_dir / f"{model}.fmu"
    md = read_model_description(str(fmu))
    root = _extract(fmu, tmp_path / model)
    (root / "resources").mkdir(exist_ok=True)
    proc = subprocess.run([str(linux_host), *_args(md, CASES[model], f"binaries/linux64/{model}.so", _outputs(md))],
                          capture_output=True, text=True, env=CLEAN_ENV, cwd=root, timeout=120)
    return _rows(proc), md, root


@pytest.mark.parametrize("model", list(SPECS))
def test_c_host_runs_native_fmu_in_empty_environment(linux_host, native_dir, tmp_path, model):
    rows, md, _ = _linux_rows(linux_host, native_dir, tmp_path, model)
    outputs = _outputs(md)
    ref = simulate_fmu(str(native_dir / f"{model}.fmu"), start_values=CASES[model], stop_time=STEPS * STEP,
                       output_interval=STEP, output=outputs)
    moved = 0
    for k, name in enumerate(outputs, start=1):
        scale = np.abs(ref[name]).max()
        np.testing.assert_allclose(rows[:, k], ref[name], rtol=0, atol=1e-12 * scale, err_msg=name)
        moved += scale > 0
    assert moved >= 4


@pytest.mark.parametrize("model", list(SPECS))
def test_win64_dll_under_wine_equals_linux(linux_host, win_host, native_dir, tmp_path, model):
    linux, md, root = _linux_rows(linux_host, native_dir, tmp_path, model)
    assert (root / "binaries/win64" / f"{model}.dll").is_file()
    proc = subprocess.run([WINE, str(win_host), *_args(md, CASES[model], f"binaries/win64/{model}.dll", _outputs(md))],
                          capture_output=True, text=True, cwd=root, timeout=300,
                          env={**CLEAN_ENV, "WINEDEBUG": "-all", "HOME": str(Path.home())})
    win = _rows(proc)
    np.testing.assert_allclose(win[:, 0], linux[:, 0], rtol=0, atol=1e-12)
    for k in range(1, linux.shape[1]):
        span = np.ptp(linux[:, k])
        np.testing.assert_allclose(win[:, k], linux[:, k], rtol=0, atol=1e-12 * span + 1e-300,
                                   err_msg=_outputs(md)[k - 1])
