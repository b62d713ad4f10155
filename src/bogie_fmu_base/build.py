"""Build the bogie FMUs with pythonfmu.

Every FMU of a process shares one Python module cache, so the physics core and
this base package are bundled into each FMU under content-hashed names
(``_bogiecore_<hash>``, ``_bogiefmubase_<hash>``) and the slave script gets a
hashed module name too. FMUs built from the same sources share their modules
harmlessly; FMUs from different versions, or a host that has its own
``bogie_core`` imported, never pick up the wrong copy.

On Linux the FMU's binary is the status shim (:mod:`bogie_fmu_base.status_shim`)
in front of pythonfmu's library: refused calls return fmi2Error, not fmi2Fatal,
and the FMU runs in any host with any CPython >= 3.10 that has a shared
libpython and the FMU's ``resources/requirements.txt`` (the shim's loader picks
the interpreter at instantiation). Building needs a C compiler, no Python
headers. The FMUs carry no path of the building machine.
"""

from __future__ import annotations

import hashlib
import importlib.util
import re
import shutil
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from .archives import install, replacing
from .status_shim import SOURCES, add_status_shim

#: FMU model identifier -> (source package, slave script)
FMUS: dict[str, tuple[str, str]] = {
    "DriveUnit": ("driveunit_fmu", "driveunit.py"),
    "WheelRail": ("wheelrail_fmu", "wheelrail.py"),
    "BogieFrame": ("bogieframe_fmu", "bogieframe.py"),
    "CarBody": ("carbody_fmu", "carbody.py"),
}

_VENDORED = ("bogie_core", "bogie_fmu_base")

#: Build-time files of bogie_fmu_base that do not go into the FMUs.
_NOT_VENDORED = ("__pycache__", "build.py", "portdoc.py", "status_shim.*", "python_loader.*", "probe.py",
                 "check.py", "model_structure.py")

#: Capabilities declared in the CoSimulation element.
OPTIONS = {
    "needsExecutionTool": False,
    "canHandleVariableCommunicationStepSize": True,
    "canBeInstantiatedOnlyOncePerProcess": False,
    "canGetAndSetFMUstate": True,
    "canSerializeFMUstate": True,
    # input derivatives through fmi2SetRealInputDerivatives (the der(...) ports; maxOutputDerivativeOrder
    # is the slave's, UnitSlave.to_xml); fmus/README.md, "Input and output derivatives"
    "canInterpolateInputs": True,
}


#: The FMU's slave script. pythonfmu 0.7 (findClass) executes it again at every fmi2Instantiate with
#: the module's globals, keeps every class it defines alive (a leaked MRO list) and then releases a
#: reference to the globals that it never took (docs/reliability.md). So the class lives in the vendored
#: package and is only imported here, and each execution takes back the reference findClass drops.
SLAVE_SCRIPT = """\
import sys

from {package}.{module} import {cls}  # noqa: F401 - the slave class

sys.modules[__name__].__dict__.setdefault("_findclass_refs", []).append(globals())
"""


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


#: Build-time packages whose code decides what the FMUs declare (the structure, bogie_native.structure).
_DECLARING = ("bogie_native",)


def source_hash(model: str) -> str:
    """Hash (10 hex digits) of everything that goes into the FMU ``model``."""
    pkg, _ = FMUS[model]
    digest = hashlib.sha256()
    for path in [*(p for v in (pkg, *_VENDORED, *_DECLARING) for p in _sources(package_dir(v))), *SOURCES]:
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:10]


def _rewrite_imports(text: str, names: dict[str, str]) -> str:
    for old, new in names.items():
        text = re.sub(rf"\b{old}\b", new, text)
    return text


def build_fmu(model: str, out_dir: Path, extra_source: str = "", name: str | None = None) -> Path:
    """Build ``<model>.fmu`` into ``out_dir``; returns its path.

    ``extra_source`` is appended to the slave script, which imports the class
    ``model`` (e.g. a subclass for a benchmark variant); ``name`` is then the
    variant's class, model identifier and file name.
    """
    if model not in FMUS:
        raise BuildError(f"unknown FMU {model!r}; expected one of {', '.join(FMUS)}")
    pkg, script = FMUS[model]
    docs = package_dir(pkg) / "doc"
    source = SLAVE_SCRIPT.format(package=pkg, module=Path(script).stem, cls=model) + extra_source
    tag = source_hash(model)
    if extra_source:
        tag = hashlib.sha256((tag + extra_source).encode()).hexdigest()[:10]
    return _build(name or model, source, Path(script).stem, tag, out_dir, docs if docs.is_dir() else None,
                  (pkg, *_VENDORED), structure_of=None if extra_source else model)


def build_slave_source(name: str, source: str, out_dir: Path) -> Path:
    """Build ``<name>.fmu`` from the text of a slave script that imports bogie_core/bogie_fmu_base.

    For FMUs outside the three of :data:`FMUS`, e.g. the fault-injection FMUs of the tests.
    """
    digest = hashlib.sha256(source.encode())
    for path in [*(p for v in _VENDORED for p in _sources(package_dir(v))), *SOURCES]:
        digest.update(path.read_bytes())
    return _build(name, source, name.lower(), digest.hexdigest()[:10], out_dir, None)


def _build(model: str, source: str, stem: str, tag: str, out_dir: Path, docs: Path | None,
           packages: tuple[str, ...] = _VENDORED, structure_of: str | None = None) -> Path:
    from pythonfmu.builder import FmuBuilder

    if not FmuBuilder.has_binary():
        # the pythonfmu of this process is an FMU's bundled copy (a pythonfmu FMU loaded in this process put
        # its resources first on sys.path): build with the installed one, in a fresh interpreter
        return _build_in_fresh_process(model, source, stem, tag, out_dir, docs, packages, structure_of)

    names = {v: f"_{v.replace('_', '')}_{tag}" for v in packages}
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="bogie_fmu_") as tmp:
        tmp_dir = Path(tmp)
        vendored = []
        for original, hashed in names.items():
            dest = tmp_dir / "vendor" / hashed
            shutil.copytree(package_dir(original), dest, ignore=shutil.ignore_patterns(*_NOT_VENDORED))
            for path in _sources(dest):
                path.write_text(_rewrite_imports(path.read_text(), names))
            vendored.append(dest)
        slave = tmp_dir / f"{stem}_{tag}.py"
        slave.write_text(_rewrite_imports(source, names))
        sys.path.insert(0, str(tmp_dir / "vendor"))
        try:
            built = tmp_dir / "out"  # built and finished here, then copied beside the target and renamed onto it
            built.mkdir()
            path = Path(FmuBuilder.build_FMU(slave, dest=built / f"{model}.fmu", project_files=vendored,
                                             documentation_folder=docs, **OPTIONS))
            if structure_of is not None:
                declare_structure(Path(path), structure_of)
            _add_documentation(path)
            if sys.platform.startswith("linux"):
                add_status_shim(path)
            path = install(path, out_dir / f"{model}.fmu")
        except BuildError:
            raise
        except Exception as e:  # pythonfmu raises bare exceptions
            raise BuildError(f"building {model}: {e}") from e
        finally:
            sys.path.remove(str(tmp_dir / "vendor"))
            for mod in [m for m in sys.modules if m.startswith(tuple([*names.values(), slave.stem]))]:
                del sys.modules[mod]
    return Path(path)


def _build_in_fresh_process(model: str, source: str, stem: str, tag: str, out_dir: Path, docs: Path | None,
                            packages: tuple[str, ...], structure_of: str | None) -> Path:
    """:func:`_build` in a fresh interpreter (same arguments, passed as JSON on stdin); its BuildError here."""
    import json
    import subprocess

    request = json.dumps({"model": model, "source": source, "stem": stem, "tag": tag, "out_dir": str(out_dir),
                          "docs": None if docs is None else str(docs), "packages": list(packages),
                          "structure_of": structure_of})
    done = subprocess.run([sys.executable, "-c", _FRESH_BUILD], input=request, capture_output=True, text=True)
    if done.returncode != 0:
        lines = done.stderr.strip().splitlines()
        raise BuildError(lines[-1] if lines else f"building {model}: the build process exited with "
                                                 f"{done.returncode}")
    return Path(done.stdout.strip().splitlines()[-1])


#: the script of :func:`_build_in_fresh_process`: one build, the FMU's path on stdout, a BuildError on stderr
_FRESH_BUILD = """
import json, sys
from pathlib import Path
from bogie_fmu_base.build import BuildError, _build
a = json.loads(sys.stdin.read())
try:
    path = _build(a["model"], a["source"], a["stem"], a["tag"], Path(a["out_dir"]),
                  None if a["docs"] is None else Path(a["docs"]), tuple(a["packages"]), a["structure_of"])
except BuildError as e:
    sys.exit(str(e))
print(path)
"""


def declare_structure(fmu: Path, model: str) -> None:
    """Declare the unit ``model``'s structure in ``fmu`` (pythonfmu writes no dependencies): ModelStructure and
    nominals in modelDescription.xml (:mod:`.model_structure`), and the table the slave recomputes its
    direct-feedthrough outputs from when an input is set (``resources/feedthrough.json``)."""
    import json
    import xml.etree.ElementTree as ET

    from bogie_native.structure import unit_structure

    from .model_structure import declare_unit, model_description_bytes
    from .unit_slave import FEEDTHROUGH

    with zipfile.ZipFile(fmu) as zf:
        root = ET.fromstring(zf.read("modelDescription.xml"))
    declare_unit(root, model)
    table = json.dumps(unit_structure(model).feedthrough(), indent=1).encode()
    update_archive(fmu, {"modelDescription.xml": model_description_bytes(root), f"resources/{FEEDTHROUGH}": table})


def _add_documentation(fmu: Path) -> None:
    """Put documentation/index.html (port tables from the model description) into ``fmu``."""
    from fmpy import read_model_description

    from .portdoc import index_html

    update_archive(fmu, {"documentation/index.html": index_html(read_model_description(str(fmu))).encode()})


def update_archive(fmu: Path, entries: dict[str, bytes]) -> None:
    """Replace or add ``entries`` (name -> content) in the zip archive ``fmu`` (atomically)."""
    with zipfile.ZipFile(fmu) as src, replacing(fmu) as out, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for info in src.infolist():
            if info.filename not in entries:
                dst.writestr(info, src.read(info))
        for name, data in entries.items():
            info = zipfile.ZipInfo(name, src.infolist()[0].date_time)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = (0o755 if name.startswith("binaries/") else 0o644) << 16
            dst.writestr(info, data)


def build_all(out_dir: Path) -> list[Path]:
    """Build every FMU into ``out_dir``."""
    return [build_fmu(model, out_dir) for model in FMUS]


#: In a native FMU: the hash of the sources it was generated from (bogie_native.provenance).
BUILT_FROM = "resources/built_from.txt"


def recorded_build(fmu: Path) -> tuple[str, str] | None:
    """(kind, source hash) an FMU of ours records: ("native", h) from :data:`BUILT_FROM`,
    ("pythonfmu", h) from its slave module name; None for an FMU that records neither."""
    import zipfile

    try:
        with zipfile.ZipFile(fmu) as zf:
            names = set(zf.namelist())
            if BUILT_FROM in names:
                return "native", zf.read(BUILT_FROM).decode().strip()
            module = zf.read("resources/slavemodule.txt").decode().strip()
    except (OSError, KeyError, zipfile.BadZipFile):
        return None
    return "pythonfmu", module.rsplit("_", 1)[-1]


def built_hash(fmu: Path) -> str | None:
    """The source hash a pythonfmu FMU was built from (from its slave module name), or None."""
    built = recorded_build(fmu)
    return built[1] if built and built[0] == "pythonfmu" else None


def up_to_date(out_dir: Path) -> bool:
    """True if every FMU in ``out_dir`` was built from the current sources."""
    return all(built_hash(Path(out_dir) / f"{m}.fmu") == source_hash(m) for m in FMUS)
