"""Build the third-party test FMUs from C sources with the system compiler (no binaries committed).

``c_fmus/typed2.c`` (FMI 2.0) and ``c_fmus/typed3.c`` (FMI 3.0) are compiled
against the FMI headers that fmpy ships (``fmpy/c-code``). fmpy binds every FMI
function of its slave class when it loads an FMU, so each function the sources
do not define is compiled as a stub that returns the error status.
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

SOURCES = Path(__file__).with_name("c_fmus")
HEADERS = Path(fmpy.__file__).with_name("c-code")
#: FMI 3.0 scalar types of Typed3 in the order of its C source (input vr 2j+1, output vr 2j+2).
FMI3_TYPES = ("Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64",
              "Boolean", "String", "Enumeration")


def compiler() -> str | None:
    """The C compiler, or None."""
    return shutil.which("cc") or shutil.which("gcc")


def _defined(obj: Path) -> set[str]:
    """Global function symbols an object file defines."""
    out = subprocess.run(["nm", "-g", "--defined-only", str(obj)], check=True, capture_output=True, text=True)
    return {line.split()[-1] for line in out.stdout.splitlines() if line.strip()}


def _stubs(defined: set[str], functions: list[str]) -> str:
    return "".join(f"int {f}(void) {{ return 3; }}\n" for f in functions if f not in defined)


def build(identifier: str, source: Path, model_description: str, out: Path, version: str) -> Path:
    """Compile ``source`` into ``<out>/<identifier>.fmu`` with ``model_description``."""
    cc = compiler()
    if cc is None:
        raise RuntimeError("no C compiler")
    work = out / f"{identifier}_build"
    work.mkdir(parents=True, exist_ok=True)
    functions = sorted(n for n in dir(FMU2Slave if version == "2" else FMU3Slave) if n.startswith(f"fmi{version}"))
    obj = work / f"{identifier}.o"
    subprocess.run([cc, "-c", "-fPIC", "-O2", f"-I{HEADERS}", str(source), "-o", str(obj)],
                   check=True, capture_output=True, text=True)
    stubs = work / "stubs.c"
    stubs.write_text(_stubs(_defined(obj), functions))
    lib = work / f"{identifier}.so"
    subprocess.run([cc, "-shared", "-fPIC", str(obj), str(stubs), "-o", str(lib)],
                   check=True, capture_output=True, text=True)
    platform = "linux64" if version == "2" else "x86_64-linux"
    fmu = out / f"{identifier}.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.writestr("modelDescription.xml", model_description)
        z.write(lib, f"binaries/{platform}/{identifier}.so")
    return fmu


def typed2(out: Path) -> Path:
    """The FMI 2.0 FMU Typed2 (Real, Integer, Boolean, String and Enumeration ports)."""
    return build("Typed2", SOURCES / "typed2.c", (SOURCES / "typed2.xml").read_text(), out, "2")


def _fmi3_variable(var_type: str, name: str, vr: int, causality: str, start: str | None) -> str:
    variability = ' variability="discrete"' if var_type not in ("Float64", "Float32") else ""
    declared = ' declaredType="Mode"' if var_type == "Enumeration" else ""
    if var_type == "String":
        inner = f'<Start value="{start}"/>' if start is not None else ""
        return (f'<String name="{name}" valueReference="{vr}" causality="{causality}"{variability}>'
                f'{inner}</String>')
    start_attr = f' start="{start}"' if start is not None else ""
    return (f'<{var_type} name="{name}" valueReference="{vr}" causality="{causality}"{variability}'
            f'{declared}{start_attr}/>')


def typed3_description(extra: str = "", extra_outputs: tuple[int, ...] = ()) -> str:
    """Typed3's modelDescription.xml; ``extra`` variables (with output vrs ``extra_outputs``) are appended."""
    starts = {"Boolean": "false", "String": "", "Enumeration": "1"}
    variables = ['<Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>',
                 '<Float64 name="k" valueReference="100" causality="parameter" variability="fixed" start="1"/>',
                 '<String name="label" valueReference="101" causality="parameter" variability="fixed">'
                 '<Start value="A"/></String>',
                 '<Int32 name="terminate_at" valueReference="102" causality="parameter" variability="fixed" '
                 'start="0"/>']
    outputs = []
    for j, t in enumerate(FMI3_TYPES):
        variables.append(_fmi3_variable(t, f"u_{t}", 2 * j + 1, "input", starts.get(t, "0")))
        variables.append(_fmi3_variable(t, f"y_{t}", 2 * j + 2, "output", None))
        outputs.append(2 * j + 2)
    outputs += extra_outputs
    structure = "".join(f'<Output valueReference="{vr}"/>' for vr in outputs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Typed3" instantiationToken="{{typed3-0001}}"
                     generationTool="bogie-cosim tests" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="Typed3" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true"/>
  <TypeDefinitions>
    <EnumerationType name="Mode"><Item name="low" value="1"/><Item name="mid" value="2"/><Item name="high" value="3"/>
    </EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.125"/>
  <ModelVariables>
    {chr(10).join(variables)}
    {extra}
  </ModelVariables>
  <ModelStructure>{structure}</ModelStructure>
</fmiModelDescription>
"""


def typed3(out: Path, extra: str = "", extra_outputs: tuple[int, ...] = (), identifier: str = "Typed3") -> Path:
    """The FMI 3.0 FMU Typed3 (an input and an output of every scalar type but Binary and Clock)."""
    fmu = build("Typed3", SOURCES / "typed3.c", typed3_description(extra, extra_outputs), out / identifier, "3")
    return fmu
