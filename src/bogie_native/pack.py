"""Pack native FMUs: generated unit C + the runtime in sources/, binaries for linux64 and win64.

``build_native_fmus(out)`` writes ``out/<Name>.fmu`` for the four units. Each FMU has

* ``modelDescription.xml``: the pythonfmu slave's own (same variables, units,
  starts, ModelStructure), with this FMU's GUID and ``SourceFiles``;
* ``sources/``: the runtime (runtime.c, stepper.c, track.c and headers), the
  FMI 2.0 headers, the generated ``<Name>_model.c`` and ``buildDescription.xml``;
  an FMI 3.0 FMU (``fmi=3``) adds fmi3.c and fmi3_me.c (the FMI 3.0 calls over runtime.c's and me.c's) and
  the FMI 3.0 headers, and its model description is the FMI 2.0 one translated
  (:mod:`bogie_native.fmi3_description`);
* ``binaries/linux64/<Name>.so`` (system C compiler) and, if mingw-w64 is
  installed, ``binaries/win64/<Name>.dll``. Only libc and libm are used;
* ``resources/built_from.txt``: the hash of the sources it was built from
  (:func:`bogie_native.provenance.native_source_hash`);
* ``documentation/``: the unit's cross-check files (``src/<pkg>/doc/``, the pythonfmu FMU's own)
  and ``index.html`` with the port tables of this FMU's model description.
"""

from __future__ import annotations

import functools
import shutil
import subprocess
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from bogie_fmu_base.archives import replacing
from bogie_fmu_base.build import BUILT_FROM, FMUS, OPTIONS, BuildError, package_dir
from bogie_fmu_base.model_structure import declare_unit, model_description_bytes
from bogie_fmu_base.portdoc import index_html

from .export import export, guid_in, slave_instance
from .fmi3_description import fmi3_root, time_value_reference
from .me_description import declare_model_exchange
from .provenance import native_source_hash
from .specs import SPECS
from .trace import TraceLost

C_DIR = Path(__file__).with_name("c")
RUNTIME_SOURCES = ("runtime.c", "stepper.c", "track.c", "resource.c", "assess.c", "profile.c", "me.c")
HEADERS = ("bogie_native.h", "stepper.h", "track.h", "resource.h", "assess.h", "profile.h", "me.h",
           "fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: what an FMI 3.0 FMU adds to the FMI 2.0 runtime
FMI3_SOURCES = ("fmi3.c", "fmi3_me.c")
FMI3_HEADERS = ("runtime.h", "fmi3_bridge.h", "fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
FMI_VERSIONS = (2, 3)
#: Warnings are errors: the runtime and the generated code stay -Wall -Wextra clean.
CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror")
MINGW = "x86_64-w64-mingw32-gcc"


class NativeBuildError(BuildError):
    """A native FMU could not be compiled (the compiler's message)."""


def sources_of(name: str, fmi: int = 2) -> list[str]:
    """The C files compiled into the FMI ``fmi`` FMU ``name``."""
    return [*RUNTIME_SOURCES, *(FMI3_SOURCES if fmi == 3 else ()), f"{name}_model.c"]


def model_description(name: str, guid: str, fmi: int = 2) -> bytes:
    """modelDescription.xml of the FMI ``fmi`` FMU (2: the pythonfmu slave's with the native GUID and source
    files, and Model Exchange; 3: that translated), both co-simulation and Model Exchange (me.c)."""
    root = model_description_root(name, guid)
    _, variants, _ = _export(name)
    declare_model_exchange(root, name, variants, SPECS[name].track, sources_of(name))
    if fmi == 3:
        root = fmi3_root(root, time_value_reference(C_DIR / "fmi3.c"))
    return model_description_bytes(root)


def model_description_root(name: str, guid: str) -> ET.Element:
    """The FMI 2.0 model description: the pythonfmu slave's, with the native GUID and source files."""
    slave = slave_instance(SPECS[name].slave)
    root = slave.to_xml({k: str(v).lower() for k, v in OPTIONS.items()})
    root.set("guid", guid)
    root.set("generationTool", "bogie_native (generated from bogie_core)")
    root.set("generationDateAndTime", datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"))
    cosim = root.find("CoSimulation")
    cosim.set("modelIdentifier", name)
    cosim.set("canNotUseMemoryManagementFunctions", "true")
    cosim.set("providesDirectionalDerivative", "true")  # runtime.c: fmi2GetDirectionalDerivative
    for child in list(cosim):
        cosim.remove(child)
    files = ET.SubElement(cosim, "SourceFiles")
    for f in sources_of(name):
        ET.SubElement(files, "File", name=f)
    declare_unit(root, name)
    return root


def build_description(name: str, fmi: int = 2) -> bytes:
    """sources/buildDescription.xml (FMI 3.0 style; fmpy reads it for FMI 2.0 FMUs too)."""
    root = ET.Element("fmiBuildDescription", fmiVersion="3.0")
    config = ET.SubElement(root, "BuildConfiguration", modelIdentifier=name,
                           description="C99, libc and libm only; link with -lm where libm is separate")
    files = ET.SubElement(config, "SourceFileSet", language="C99")
    for f in sources_of(name, fmi):
        ET.SubElement(files, "SourceFile", name=f)
    ET.SubElement(config, "Library", name="m", description="the C math library (POSIX)")
    ET.indent(root, "\t")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


def _export(name: str) -> tuple[str, Any, Any]:
    """The exporter's output for ``name``, or NativeBuildError when the native runtime cannot reproduce
    the pythonfmu unit's interface (e.g. outputs that are not rows of its output matrix)."""
    try:
        return export(SPECS[name])
    except (NotImplementedError, TraceLost) as e:
        raise NativeBuildError(f"no native {name}.fmu: {e} (docs/native.md, 'Status')") from None


@functools.cache
def refusal(name: str) -> str | None:
    """Why the native ``name`` cannot be built from this checkout's core, or None if it can."""
    try:
        _export(name)
    except NativeBuildError as e:
        return str(e)
    return None


def write_sources(name: str, dest: Path, fmi: int = 2) -> str:
    """Write the FMI ``fmi`` FMU's sources/ into ``dest``; returns the GUID."""
    c_text, _, _ = _export(name)
    guid = guid_in(c_text)
    dest.mkdir(parents=True, exist_ok=True)
    for f in (*RUNTIME_SOURCES, *HEADERS, *((*FMI3_SOURCES, *FMI3_HEADERS) if fmi == 3 else ())):
        shutil.copyfile(C_DIR / f, dest / f)
    (dest / f"{name}_model.c").write_text(c_text)
    (dest / "buildDescription.xml").write_bytes(build_description(name, fmi))
    return guid


def write_documentation(name: str, root: Path) -> None:
    """``root/documentation/``: the unit's cross-check files and index.html of ``root``'s model description."""
    from fmpy import read_model_description

    dest = root / "documentation"
    dest.mkdir(parents=True, exist_ok=True)
    doc = package_dir(FMUS[name][0]) / "doc"
    for path in sorted(doc.glob(f"{name}_*")):
        shutil.copyfile(path, dest / path.name)
    md = read_model_description(str(root / "modelDescription.xml"))
    (dest / "index.html").write_text(index_html(md))


def compile_binary(sources: Path, name: str, out: Path, compiler: str = "cc", windows: bool = False,
                   fmi: int = 2, defines: tuple[str, ...] = ()) -> None:
    """Compile ``sources/`` of the FMI ``fmi`` FMU into the shared library ``out`` with ``compiler``; ``defines``
    are preprocessor macros (``BN_REFERENCE_ARITHMETIC``: the plain loops whose bits the runtime's fast paths
    give, tests/native/test_arithmetic_paths.py)."""
    files = [str(sources / f) for f in sources_of(name, fmi)]
    flags = [*CFLAGS, *(f"-D{d}" for d in defines)]
    if windows:
        # -s: the static mingw CRT carries debug info naming the toolchain's folders; a DLL ships without it
        cmd = [compiler, *flags, "-shared", "-static-libgcc", "-s", f"-I{sources}", *files, "-o", str(out)]
    else:
        # -Bsymbolic: the FMU's own calls of its exported functions (the FMI 3.0 calls over the FMI 2.0
        # ones, Model Exchange's variables) bind to its own definitions, never to another FMU's or the
        # host's functions of the same name in the process's global scope
        cmd = [compiler, *flags, "-fPIC", "-shared", "-fvisibility=hidden", "-Wl,-Bsymbolic", f"-I{sources}", *files,
               "-o", str(out), "-lm"]
    out.parent.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0 or proc.stderr.strip():
        raise NativeBuildError(f"{compiler} failed for {name}:\n{proc.stderr[-4000:]}")


def have_mingw() -> bool:
    """True if the mingw-w64 cross compiler is installed."""
    return shutil.which(MINGW) is not None


def build_native_fmu(name: str, out_dir: Path, win64: bool | None = None, fmi: int = 2) -> Path:
    """Build the FMI ``fmi`` (2 or 3) ``out_dir/<name>.fmu``; win64 if mingw-w64 is found (``win64=True``
    insists on it)."""
    if name not in SPECS:
        raise NativeBuildError(f"no native FMU {name!r}: expected one of {', '.join(SPECS)}")
    if fmi not in FMI_VERSIONS:
        raise NativeBuildError(f"FMI version {fmi!r}: expected one of {', '.join(map(str, FMI_VERSIONS))}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise NativeBuildError("no C compiler (cc or gcc) found for binaries/linux64")
    if win64 and not have_mingw():
        raise NativeBuildError(f"{MINGW} not found: apt-get install mingw-w64")
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        guid = write_sources(name, root / "sources", fmi)
        (root / "modelDescription.xml").write_bytes(model_description(name, guid, fmi))
        write_documentation(name, root)
        (root / BUILT_FROM).parent.mkdir()
        (root / BUILT_FROM).write_text(native_source_hash(name) + "\n")
        platform = "x86_64-linux" if fmi == 3 else "linux64"
        compile_binary(root / "sources", name, root / "binaries" / platform / f"{name}.so", cc, fmi=fmi)
        if win64 or (win64 is None and have_mingw()):
            platform = "x86_64-windows" if fmi == 3 else "win64"
            compile_binary(root / "sources", name, root / "binaries" / platform / f"{name}.dll", MINGW, windows=True,
                           fmi=fmi)
        target = out_dir / f"{name}.fmu"
        with replacing(target) as out, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zf:
            for path in sorted(root.rglob("*")):
                if path.is_file():
                    zf.write(path, path.relative_to(root).as_posix())
    return target


def build_native_fmus(out_dir: Path, win64: bool | None = None, fmi: int = 2) -> tuple[list[Path], dict[str, str]]:
    """The native FMI ``fmi`` FMUs into ``out_dir``: (the files built, {unit: why it was not built})."""
    built, refused = [], {}
    for name in SPECS:
        reason = refusal(name)
        if reason is None:
            built.append(build_native_fmu(name, out_dir, win64, fmi))
        else:
            refused[name] = reason
    return built, refused
