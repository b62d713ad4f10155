"""Put the FMI status shim (``status_shim.c``) in front of pythonfmu's binary in a built FMU.

pythonfmu 0.7 reports every Python exception as fmi2Fatal and may crash on the
next call into that instance (see docs/reliability.md). The bogie slaves instead
log the reason with status fmi2Error/fmi2Discard and return normally; the shim,
compiled here with the system C compiler against fmpy's FMI 2.0 headers, becomes
``binaries/linux64/<model>.so``, loads the original pythonfmu library renamed to
``libpythonfmu-export.so`` next to it, and returns the logged status. The
resource file ``status_shim.txt`` tells the slave on which platforms the shim
is present (elsewhere it keeps pythonfmu's behaviour: exceptions raise).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from pathlib import Path

SOURCE = Path(__file__).with_name("status_shim.c")
#: Name of the original pythonfmu library inside binaries/linux64/.
INNER_LIBRARY = "libpythonfmu-export.so"
#: Resource file listing the platforms whose binary is the shim.
MARKER = "status_shim.txt"
PLATFORM = "linux64"


class ShimError(RuntimeError):
    """The shim could not be compiled or added."""


def compiler() -> str | None:
    """The C compiler to use ($CC, else cc or gcc on PATH)."""
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


def fmi_headers() -> Path:
    """Directory with fmi2Functions.h (shipped with fmpy)."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def python_flags() -> list[str]:
    """Compiler flags that let the shim load libpython and start this interpreter in a C host."""
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        raise ShimError("this Python has no shared libpython, which FMUs for hosts without Python need; "
                        "use a Python built with --enable-shared")
    libdir = sysconfig.get_config_var("LIBDIR")
    return [f"-I{sysconfig.get_paths()['include']}", f'-DBOGIE_PYTHON_EXECUTABLE="{sys.executable}"',
            f'-DBOGIE_LIBPYTHON="{sysconfig.get_config_var("INSTSONAME")}"', f"-L{libdir}",
            f"-Wl,--no-as-needed,-lpython{sysconfig.get_config_var('LDVERSION')}",
            f"-Wl,--enable-new-dtags,-rpath,{libdir}"]


def compile_shim(out: Path) -> Path:
    """Compile ``status_shim.c`` to the shared library ``out``."""
    cc = compiler()
    if cc is None:
        raise ShimError("building the FMUs needs a C compiler for the status shim (set CC)")
    cmd = [*cc.split(), "-std=gnu11", "-O2", "-fPIC", "-shared", "-Wall", f"-I{fmi_headers()}",
           "-o", str(out), str(SOURCE), *python_flags(), "-ldl", "-pthread"]
    try:
        done = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        raise ShimError(f"cannot run the C compiler {cc!r} for the status shim ({e.strerror}); set CC") from None
    if done.returncode != 0:
        raise ShimError(f"compiling the status shim failed: {done.stderr.strip() or done.stdout.strip()}")
    return out


def add_status_shim(fmu: Path, shim: Path | None = None) -> Path:
    """Rewrite ``fmu`` in place with the shim as its linux64 binary; returns ``fmu``."""
    fmu = Path(fmu)
    with tempfile.TemporaryDirectory(prefix="bogie_shim_") as tmp:
        tmp_dir = Path(tmp)
        shim = shim or compile_shim(tmp_dir / "shim.so")
        with zipfile.ZipFile(fmu) as zf:
            infos = zf.infolist()
            names = [i.filename for i in infos]
            binary = [n for n in names if n.startswith(f"binaries/{PLATFORM}/") and n.endswith(".so")]
            if len(binary) != 1:
                raise ShimError(f"{fmu}: expected one binaries/{PLATFORM}/*.so, found {binary}")
            new = fmu.with_name(f".{fmu.name}.shim")
            with zipfile.ZipFile(new, "w", zipfile.ZIP_DEFLATED) as out:
                for info in infos:
                    data = zf.read(info)
                    if info.filename == binary[0]:
                        out.writestr(f"binaries/{PLATFORM}/{INNER_LIBRARY}", data)
                        out.write(shim, info.filename)
                    else:
                        out.writestr(info, data)
                out.writestr(f"resources/{MARKER}", f"{PLATFORM}\n")
        try:
            os.replace(new, fmu)
        finally:
            new.unlink(missing_ok=True)
    return fmu


def has_status_shim(fmu: Path) -> bool:
    """True if ``fmu`` carries the shim marker."""
    try:
        with zipfile.ZipFile(fmu) as zf:
            return f"resources/{MARKER}" in zf.namelist()
    except (OSError, zipfile.BadZipFile):
        return False
