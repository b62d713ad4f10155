"""A native FMU's calls of its own FMI functions stay inside it. The FMI 3.0 FMU's calls run over its
FMI 2.0 functions, and Model Exchange's states read as variables call fmi2GetContinuousStates and
fmi2GetDerivatives. Another library can put functions of those names into the process's global
scope: a host that exports them, or another FMU loaded with RTLD_GLOBAL. The FMU's calls still run
its own code (linked -Bsymbolic): no relocation against its own FMI functions in the linux64
binaries, and the same outputs with a decoy library of those names loaded first."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from bogie_native.specs import SPECS
from tests.native.test_platforms import CASES

#: the FMI 2.0 functions a decoy defines (each fails with fmi2Fatal, so a call of it shows)
DECOYED = ("fmi2Instantiate", "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
           "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2DoStep", "fmi2GetReal", "fmi2SetReal",
           "fmi2GetInteger", "fmi2SetInteger", "fmi2GetString", "fmi2SetString", "fmi2GetRealStatus",
           "fmi2SetDebugLogging", "fmi2GetContinuousStates", "fmi2GetDerivatives", "fmi2GetEventIndicators",
           "fmi2SetContinuousStates", "fmi2SetTime", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate")

RUN = """
import ctypes, json, sys
if sys.argv[1] != "-":
    ctypes.CDLL(sys.argv[1], mode=ctypes.RTLD_GLOBAL)
from fmpy import read_model_description, simulate_fmu
fmu, kind, start = sys.argv[2], sys.argv[3], json.loads(sys.argv[4])
out = ["y", "psi", "H"]
if kind == "ModelExchange":  # and the states' derivatives read as variables (fmi2GetDerivatives inside)
    out += [d.variable.name for d in read_model_description(fmu).derivatives][:3]
r = simulate_fmu(fmu, fmi_type=kind, start_values=start, stop_time=0.05, step_size=0.005, output=out)
print(json.dumps({name: r[name].tolist() for name in out}))
"""


def _linux_binaries(folder: Path) -> list[tuple[str, bytes]]:
    found = []
    for model in SPECS:
        with zipfile.ZipFile(folder / f"{model}.fmu") as z:
            found += [(f"{model}: {n}", z.read(n)) for n in z.namelist()
                      if n.startswith("binaries/") and ("linux" in n) and n.endswith(".so")]
    return found


@pytest.mark.parametrize("fmi", [2, 3])
def test_no_binary_calls_its_own_fmi_functions_through_the_dynamic_linker(native_dir, native3_dir, tmp_path, fmi):
    objdump = shutil.which("objdump")
    if objdump is None:
        pytest.skip("objdump (binutils) is not installed")
    binaries = _linux_binaries(native_dir if fmi == 2 else native3_dir)
    assert len(binaries) >= 3
    for name, data in binaries:
        so = tmp_path / "unit.so"
        so.write_bytes(data)
        relocations = subprocess.run([objdump, "-R", str(so)], capture_output=True, text=True, check=True).stdout
        own = [line for line in relocations.splitlines() if " fmi2" in line or " fmi3" in line]
        assert own == [], f"{name}: {own}"


@pytest.fixture(scope="module")
def decoy(tmp_path_factory) -> Path:
    """A shared library defining :data:`DECOYED`, each returning fmi2Fatal (or no instance)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler")
    folder = tmp_path_factory.mktemp("decoy")
    source = folder / "decoy.c"
    source.write_text("".join(f"void *{n}(void) {{ return {'0' if n == 'fmi2Instantiate' else '(void *)4'}; }}\n"
                              for n in DECOYED))
    lib = folder / "libdecoy.so"
    subprocess.run([cc, "-shared", "-fPIC", "-O1", str(source), "-o", str(lib)], check=True)
    return lib


@pytest.mark.parametrize("fmi, kind", [(3, "CoSimulation"), (2, "ModelExchange"), (3, "ModelExchange")])
def test_a_decoy_in_the_global_scope_changes_nothing(native_dir, native3_dir, decoy, fmi, kind):
    fmu = (native_dir if fmi == 2 else native3_dir) / "WheelRail.fmu"
    runs = {}
    for lib in ("-", str(decoy)):
        done = subprocess.run([sys.executable, "-c", RUN, lib, str(fmu), kind, json.dumps(CASES["WheelRail"])],
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, f"with {lib}: {done.stderr[-1500:]}"
        runs[lib] = json.loads(done.stdout.strip().splitlines()[-1])
    alone, beside = runs.values()
    assert any(max(map(abs, v)) > 0 for v in alone.values())  # the unit moved
    assert beside == alone
