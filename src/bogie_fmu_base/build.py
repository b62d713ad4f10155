"""Build the bogie FMUs with pythonfmu.

Every FMU of a process shares one Python module cache, so the physics core and
this base package are bundled into each FMU under content-hashed names
(``_bogiecore_<hash>``, ``_bogiefmubase_<hash>``) and the slave script gets a
hashed module name too. FMUs built from the same sources share their modules
harmlessly; FMUs from different versions, or a host that has its own
``bogie_core`` imported, never pick up the wrong copy.

On Linux the FMU's ``binaries/linux64/<model>.so`` is a small loader compiled
from ``loader.c`` (needs a C compiler and the Python headers) in front of
pythonfmu's binary, so that the FMU also runs in hosts without Python; see
``loader.c`` and fmus/README.md ("What a host needs").
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

#: FMU model identifier -> (source package, slave script)
FMUS: dict[str, tuple[str, str]] = {
    "DriveUnit": ("driveunit_fmu", "driveunit.py"),
    "WheelRail": ("wheelrail_fmu", "wheelrail.py"),
    "BogieFrame": ("bogieframe_fmu", "bogieframe.py"),
    "CarBody": ("carbody_fmu", "carbody.py"),
}

_VENDORED = ("bogie_core", "bogie_fmu_base")

#: Build-time files of bogie_fmu_base that do not go into the FMUs.
_NOT_VENDORED = ("build.py", "portdoc.py", "*.c")

#: C source of the Linux loader and the name pythonfmu's binary keeps next to it (its soname).
LOADER_SOURCE = Path(__file__).with_name("loader.c")
PYTHONFMU_LIBRARY = "libpythonfmu-export.so"

#: Capabilities declared in the CoSimulation element.
OPTIONS = {
    "needsExecutionTool": False,
    "canHandleVariableCommunicationStepSize": True,
    "canBeInstantiatedOnlyOncePerProcess": False,
    "canGetAndSetFMUstate": True,
    "canSerializeFMUstate": True,
}


@dataclass(frozen=True)
class BuildError(RuntimeError):
    """An FMU could not be built."""

    message: str

    def __str__(self) -> str:
        return self.message


def package_dir(name: str) -> Path:
    """Source directory of the importable package ``name``."""
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        raise BuildError(f"package {name!r} not found; install the project first")
    return Path(next(iter(spec.submodule_search_locations)))


def _sources(directory: Path) -> list[Path]:
    return sorted(p for p in directory.rglob("*.py") if "__pycache__" not in p.parts)


def source_hash(model: str) -> str:
    """Hash (10 hex digits) of everything that goes into the FMU ``model``."""
    pkg, script = FMUS[model]
    digest = hashlib.sha256()
    docs = package_dir(pkg) / "doc"
    for path in [package_dir(pkg) / script, LOADER_SOURCE,
                 *(p for v in _VENDORED for p in _sources(package_dir(v))),
                 *(sorted(p for p in docs.rglob("*") if p.is_file()) if docs.is_dir() else [])]:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:10]


def _rewrite_imports(text: str, names: dict[str, str]) -> str:
    for old, new in names.items():
        text = re.sub(rf"\b{old}\b", new, text)
    return text


def build_fmu(model: str, out_dir: Path, extra_source: str = "", name: str | None = None) -> Path:
    """Build ``<model>.fmu`` into ``out_dir``; returns its path.

    ``extra_source`` is appended to the slave script (e.g. a subclass for a
    benchmark variant); ``name`` is then the FMU file name (the subclass name).
    """
    from fmpy import read_model_description
    from pythonfmu.builder import FmuBuilder

    from .portdoc import index_html

    if model not in FMUS:
        raise BuildError(f"unknown FMU {model!r}; expected one of {', '.join(FMUS)}")
    pkg, script = FMUS[model]
    tag = source_hash(model)
    if extra_source:
        tag = hashlib.sha256((tag + extra_source).encode()).hexdigest()[:10]
    names = {v: f"_{v.replace('_', '')}_{tag}" for v in _VENDORED}
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bogie_fmu_") as tmp:
        tmp_dir = Path(tmp)
        vendored = []
        for original, hashed in names.items():
            dest = tmp_dir / "vendor" / hashed
            shutil.copytree(package_dir(original), dest,
                            ignore=shutil.ignore_patterns("__pycache__", *_NOT_VENDORED))
            for path in _sources(dest):
                path.write_text(_rewrite_imports(path.read_text(), names))
            vendored.append(dest)
        slave = tmp_dir / f"{Path(script).stem}_{tag}.py"
        slave.write_text(_rewrite_imports((package_dir(pkg) / script).read_text() + extra_source, names))
        docs = package_dir(pkg) / "doc"
        sys.path.insert(0, str(tmp_dir / "vendor"))
        try:
            path = FmuBuilder.build_FMU(slave, dest=out_dir / f"{name or model}.fmu", project_files=vendored,
                                        documentation_folder=docs if docs.is_dir() else None, **OPTIONS)
        except Exception as e:  # pythonfmu raises bare exceptions
            raise BuildError(f"building {model}: {e}") from e
        finally:
            sys.path.remove(str(tmp_dir / "vendor"))
            for mod in [m for m in sys.modules if m.startswith(tuple([*names.values(), slave.stem]))]:
                del sys.modules[mod]
    path = Path(path)
    entries = {"documentation/index.html": index_html(read_model_description(str(path))).encode()}
    if sys.platform.startswith("linux"):
        entries.update(linux_loader(path, name or model))
    update_archive(path, entries)
    return path


def _compiler() -> list[str]:
    return shlex.split(os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc")


def linux_loader(fmu: Path, model: str) -> dict[str, bytes]:
    """The loader (``loader.c``) to put in front of pythonfmu's Linux binary in ``fmu``.

    Returns the new archive entries: ``binaries/linux64/<model>.so`` is the
    loader, linked (RUNPATH ``$ORIGIN`` and the interpreter's LIBDIR) against
    pythonfmu's binary, now ``binaries/linux64/libpythonfmu-export.so``, and
    against the building interpreter's shared libpython, whose program name it records.
    """
    if not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        raise BuildError(f"building {model}: this Python has no shared libpython, which FMUs for hosts "
                         "without Python need; use a Python built with --enable-shared")
    libdir = sysconfig.get_config_var("LIBDIR")
    binary = f"binaries/linux64/{model}.so"
    with zipfile.ZipFile(fmu) as zf:
        try:
            original = zf.read(binary)
        except KeyError:
            raise BuildError(f"building {model}: the FMU has no {binary}") from None
    with tempfile.TemporaryDirectory(prefix="bogie_loader_") as tmp:
        lib = Path(tmp) / PYTHONFMU_LIBRARY
        lib.write_bytes(original)
        out = Path(tmp) / f"{model}.so"
        command = [*_compiler(), "-shared", "-fPIC", "-O2", "-Wall", f"-I{sysconfig.get_paths()['include']}",
                   f'-DBOGIE_PYTHON_EXECUTABLE="{sys.executable}"',
                   f'-DBOGIE_LIBPYTHON="{sysconfig.get_config_var("INSTSONAME")}"',
                   str(LOADER_SOURCE), "-o", str(out), "-Wl,--no-as-needed", str(lib), f"-L{libdir}",
                   f"-lpython{sysconfig.get_config_var('LDVERSION')}", "-ldl",
                   f"-Wl,--enable-new-dtags,-rpath,$ORIGIN:{libdir}"]
        try:
            subprocess.run(command, check=True, capture_output=True, text=True)
        except (OSError, subprocess.CalledProcessError) as e:
            detail = getattr(e, "stderr", "") or str(e)
            raise BuildError(f"building {model}: compiling the Linux loader failed (a C compiler and the "
                             f"Python headers are needed): {detail.strip()}") from e
        return {binary: out.read_bytes(), f"binaries/linux64/{PYTHONFMU_LIBRARY}": original}


def update_archive(fmu: Path, entries: dict[str, bytes]) -> None:
    """Replace or add ``entries`` (name -> content) in the zip archive ``fmu`` (atomically)."""
    tmp = fmu.with_name(f".{fmu.name}.tmp")
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            if info.filename not in entries:
                dst.writestr(info, src.read(info))
        for name, data in entries.items():
            info = zipfile.ZipInfo(name, src.infolist()[0].date_time)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
            dst.writestr(info, data)
    os.replace(tmp, fmu)


def build_all(out_dir: Path) -> list[Path]:
    """Build every FMU into ``out_dir``."""
    return [build_fmu(model, out_dir) for model in FMUS]


def built_hash(fmu: Path) -> str | None:
    """The source hash an FMU was built from (from its slave module name), or None."""
    import zipfile

    try:
        with zipfile.ZipFile(fmu) as zf:
            module = zf.read("resources/slavemodule.txt").decode().strip()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None
    return module.rsplit("_", 1)[-1]


def up_to_date(out_dir: Path) -> bool:
    """True if every FMU in ``out_dir`` was built from the current sources."""
    return all(built_hash(Path(out_dir) / f"{m}.fmu") == source_hash(m) for m in FMUS)
