"""The FMUs on a recipient's machine: none of the building machine's Pythons or paths.

In a private mount namespace (``unshare -m``, as root) empty folders are
bind-mounted over the building interpreter's prefix (sys.base_prefix), the
project's venv (sys.prefix) and the whole checkout (its src/, fmus/, build/:
the recipient's venvs, cached there, are bind-mounted elsewhere first), and
/dev/null over every libpython3.11 file. Then, with copies of the four FMUs of
both kinds and under another CPython minor (a venv with only fmpy, numpy,
scipy; tests/fmu/hosts.py):

* (a) fmpy replays each FMU's cross-check files (its documentation/<FMU>_in.csv)
  within the RelTol of its _ref.opt against its _ref.csv;
* (b) the plain C host, with an environment of only PATH and BOGIE_FMU_PYTHON
  (the recipient's venv), gives fmpy's outputs within 1e-12 of each signal's range;
* (c) the native FMUs under fmpy equal the pythonfmu ones within 1e-9 of range, and in
  the C host with an empty environment equal fmpy within 1e-12 of range;
* the refusal cases give one logged line, no crash, fmi2Instantiate NULL (exit
  4): no Python found, numpy missing (a venv without it), Python < 3.10 (3.7), in
  the C host and in a Python host (ctypes), scipy missing in fmpy, and (C host) a
  BOGIE_FMU_PYTHON whose shared libpython is gone.

Skipped, with the reason, without root, unshare or a second CPython.
"""

from __future__ import annotations

import glob
import json
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

from bogie_cosim.analysis.crosscheck import CASES, read_opt
from bogie_fmu_base.build import FMUS, package_dir

from . import hosts

STEP, STEPS = 0.005, 300
LIBPYTHON_DIRS = ("/usr/lib/x86_64-linux-gnu", "/usr/lib", "/usr/local/lib", "/lib/x86_64-linux-gnu", "/lib64")


def _libpython311_files() -> list[str]:
    files = set()
    roots = [*LIBPYTHON_DIRS, os.path.join(sys.base_prefix, "lib")]
    for d in roots:
        for f in glob.glob(os.path.join(d, "**", "libpython3.11*"), recursive=d != "/usr/lib"):
            real = os.path.realpath(f)
            if os.path.isfile(real) and not real.startswith((sys.base_prefix, sys.prefix)):
                files.add(real)
    return sorted(files)


def _unavailable() -> str | None:
    if os.geteuid() != 0:
        return "the recipient test needs root (unshare -m and bind mounts)"
    if shutil.which("unshare") is None:
        return "no unshare"
    probe = subprocess.run(["unshare", "-m", "true"], capture_output=True, text=True)
    if probe.returncode:
        return f"unshare -m fails here: {probe.stderr.strip()}"
    return None


#: the recipient's CPython minor: the default run takes the first other minor installed (hosts.py);
#: the other minors (a venv each, from PyPI, cached under build/) run with -m slow
MINORS = [pytest.param(hosts.RECIPIENT_MINORS, id="other-minor"),
          *(pytest.param((m,), id=m, marks=pytest.mark.slow) for m in ("3.13", "3.10"))]


@pytest.fixture(scope="module", params=MINORS)
def recipient(request, tmp_path_factory, fmu_dir, native_dir, c_host):
    """Run tests/fmu/recipient_run.py in the namespace; its output folder (with result.json)."""
    reason = _unavailable()
    if reason:
        pytest.skip(reason)
    try:
        recipient_python = hosts.recipient_python(request.param)
        bare = hosts.bare_venv(recipient_python.parent.parent.name.removeprefix("recipient-py"))
    except hosts.HostUnavailable as e:
        pytest.skip(str(e))
    old = hosts.pyenv_python("3.7")
    if old is None:
        pytest.skip("no CPython 3.7 for the Python < 3.10 refusal")
    base = tmp_path_factory.mktemp("recipient")
    fmus, out, empty, no_python = base / "fmus", base / "out", base / "empty", base / "no-python"
    for d in (fmus, out, empty, no_python):
        d.mkdir()
    native = base / "native"
    native.mkdir()
    for model in FMUS:
        shutil.copy2(fmu_dir / f"{model}.fmu", fmus)
        if (native_dir / f"{model}.fmu").is_file():
            shutil.copy2(native_dir / f"{model}.fmu", native)
    # the recipient's venvs are bind-mounted here, so that the whole checkout (which caches them) is hidden
    venvs = {"recipient": Path(recipient_python).parent.parent, "bare": Path(bare).parent.parent}
    moved = {k: base / "venvs" / k for k in venvs}
    for d in moved.values():
        d.mkdir(parents=True)
    python, bare = moved["recipient"] / "bin" / "python", moved["bare"] / "bin" / "python"
    taken = {f"{sys.version_info.major}.{sys.version_info.minor}", venvs["recipient"].name.removeprefix("recipient-py")}
    no_libpython = next((p for m in ("3.13", "3.10") if m not in taken and (p := hosts.pyenv_python(m))), None)
    tools = base / "tools"
    tools.mkdir()
    host = Path(shutil.copy2(c_host, tools / "host"))
    script = Path(shutil.copy2(Path(__file__).with_name("recipient_run.py"), tools))
    ctypes_host = Path(shutil.copy2(hosts.HOST_DIR / "ctypes_host.py", tools))
    hidden_dirs = sorted(d for d in {sys.base_prefix, sys.prefix, str(hosts.ROOT)}
                         if not d.startswith(str(hosts.ROOT) + os.sep))  # the checkout's .venv goes with it
    hidden_files = _libpython311_files()
    refusals = {}
    if no_libpython is not None:  # a Python whose shared libpython is gone: its probe cannot even start
        lib = sorted(no_libpython.parent.parent.glob("lib/libpython3.*.so.1.0"))
        if lib:
            hidden_files.append(str(lib[0].resolve()))
            refusals["c host, libpython missing"] = {"host": "c", "env": {"PATH": "/usr/bin:/bin",
                                                                          "BOGIE_FMU_PYTHON": str(no_libpython)}}
    path = "/usr/bin:/bin"
    spec = {
        "fmus": str(fmus), "native": str(native), "out": str(out), "host": str(host), "ctypes_host": str(ctypes_host),
        "path": path,
        "models": list(FMUS), "start_values": hosts.START_VALUES, "step": STEP, "steps": STEPS,
        "hidden": hidden_dirs + hidden_files, "refusal_fmu": "WheelRail",
        "refusals": {
            "c host, no Python found": {"host": "c", "env": {"PATH": str(no_python)}},
            "c host, numpy missing": {"host": "c", "env": {"PATH": path, "BOGIE_FMU_PYTHON": str(bare)}},
            "c host, Python 3.7": {"host": "c", "env": {"PATH": path, "BOGIE_FMU_PYTHON": str(old)}},
            "python host, numpy missing": {"host": "ctypes", "python": str(bare), "env": {"PATH": path}},
            "python host, Python 3.7": {"host": "ctypes", "python": str(old), "env": {"PATH": path}},
            **refusals,
        },
    }
    (base / "spec.json").write_text(json.dumps(spec))
    scipy = moved["recipient"] / next(venvs["recipient"].glob("lib/python3.*/site-packages/scipy")).relative_to(
        venvs["recipient"])
    mounts = [f"mount --bind {shlex.quote(str(venvs[k]))} {shlex.quote(str(moved[k]))}" for k in venvs]
    mounts += [f"mount --bind {shlex.quote(str(empty))} {shlex.quote(d)}" for d in hidden_dirs]
    mounts += [f"mount --bind /dev/null {shlex.quote(f)}" for f in hidden_files]
    py = shlex.quote(str(python))
    shell = " && ".join([
        *mounts, f"{py} {shlex.quote(str(script))} {shlex.quote(str(base / 'spec.json'))}",
        f"mount --bind {shlex.quote(str(empty))} {shlex.quote(str(scipy))}",
        f"({py} {shlex.quote(str(script))} --fmpy-refusal {shlex.quote(str(fmus / 'WheelRail.fmu'))}"
        f" > {shlex.quote(str(out / 'fmpy_refusal.txt'))} 2>&1; echo $? > {shlex.quote(str(out / 'fmpy_rc.txt'))})",
    ])
    proc = subprocess.run(["unshare", "-m", "sh", "-c", shell], capture_output=True, text=True, timeout=900,
                          env={"PATH": path}, cwd=base)
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads((out / "result.json").read_text())
    result["fmpy_refusal"] = {"returncode": int((out / "fmpy_rc.txt").read_text()),
                              "stdout": (out / "fmpy_refusal.txt").read_text()}
    return out, result


def test_building_machine_is_hidden(recipient):
    _, result = recipient
    assert result["hidden"] and all(result["hidden"].values()), result["hidden"]
    assert not result["libpython311_loadable"]
    assert not result["python"].startswith("3.11.")


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.fmu)
def test_recipient_fmpy_replays_the_cross_check_files(recipient, case):
    out, _ = recipient
    doc = package_dir(case.package) / "doc"
    opt = read_opt(doc / f"{case.fmu}_ref.opt")
    ref = read_csv(doc / f"{case.fmu}_ref.csv")
    res = read_csv(out / f"{case.fmu}_crosscheck.csv")
    np.testing.assert_allclose(res["time"], ref["time"], rtol=0, atol=1e-12)
    for name in ref.dtype.names[1:]:
        scale = np.abs(ref[name]).max()
        assert scale > 0, name
        err = np.abs(res[name] - ref[name]).max() / scale
        assert err <= opt["RelTol"], f"{case.fmu}.{name}: {err:.3g} > {opt['RelTol']}"


@pytest.mark.parametrize("model", list(FMUS))
def test_recipient_c_host_matches_fmpy(recipient, model):
    out, result = recipient
    run = result["hosts"][model]
    assert run["returncode"] == 0, run["stderr"]
    ref = np.load(out / f"{model}_fmpy.npy", allow_pickle=False)
    hosts.assert_host_matches((out / f"{model}_host.csv").read_text(), ref, run["outputs"], STEPS)


@pytest.mark.parametrize("model", list(FMUS))
def test_recipient_native_fmus_match_pythonfmu(recipient, model):
    out, result = recipient
    run = result["native"].get(model)
    if run is None:
        pytest.skip(f"no native {model}.fmu")
    assert run["returncode"] == 0, run["stderr"]
    ref = np.load(out / f"{model}_fmpy.npy", allow_pickle=False)
    native = np.load(out / f"{model}_native_fmpy.npy", allow_pickle=False)
    for name in run["outputs"]:
        scale = np.abs(ref[name]).max()
        np.testing.assert_allclose(native[name], ref[name], rtol=0, atol=1e-9 * scale, err_msg=name)
    hosts.assert_host_matches((out / f"{model}_native_host.csv").read_text(), native, run["outputs"], STEPS)


#: refusal case -> what its one line must say
REFUSALS = {
    "c host, no Python found": ["no Python runs in the host process", "BOGIE_FMU_PYTHON is not set",
                                "no python3 on PATH", "Fix: set BOGIE_FMU_PYTHON", 'pip install "numpy>=1.26"'],
    "c host, numpy missing": ["lacks numpy>=1.26 (not installed)", 'pip install "numpy>=1.26" "scipy>=1.11"'],
    "c host, Python 3.7": ["is Python 3.7.", "older than 3.10", "Fix: set BOGIE_FMU_PYTHON"],
    "python host, numpy missing": ["the host process's Python", "lacks numpy>=1.26 (not installed)",
                                   'pip install "numpy>=1.26" "scipy>=1.11"'],
    "python host, Python 3.7": ["the host process runs Python 3.7.", "older than 3.10",
                                "run the host with a CPython >= 3.10"],
    "c host, libpython missing": ["the probe failed (exit 127", "error while loading shared libraries",
                                  "Fix: set BOGIE_FMU_PYTHON to a CPython >= 3.10 with a shared libpython"],
}


@pytest.mark.parametrize("case", list(REFUSALS))
def test_refusal_is_one_line_and_no_crash(recipient, case):
    _, result = recipient
    if case not in result["refusals"]:
        pytest.skip(f"{case}: no such Python here")
    run = result["refusals"][case]
    assert run["returncode"] == 4, run  # fmi2Instantiate returned NULL; a crash would be negative
    lines = [line for line in run["stderr"].splitlines() if line.startswith("[host]")]
    assert len(lines) == 1, run["stderr"]
    assert "no Python can run this FMU" in lines[0]
    for text in REFUSALS[case]:
        assert text in lines[0], lines[0]


def test_fmpy_refuses_without_scipy_in_one_line(recipient):
    _, result = recipient
    run = result["fmpy_refusal"]
    assert run["returncode"] == 4, run["stdout"]
    lines = [line for line in run["stdout"].splitlines() if "no Python can run this FMU" in line]
    assert len(lines) == 1, run["stdout"]
    assert "lacks scipy>=1.11 (not installed)" in lines[0] and 'pip install "scipy>=1.11"' in lines[0]
    assert "EXCEPTION" in run["stdout"] and "Traceback" not in run["stdout"]
