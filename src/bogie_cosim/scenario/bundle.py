"""A scenario as a hand-off bundle for users of other FMI/SSP tools (``bogie-cosim bundle``).

The bundle folder holds

* ``fmus/pythonfmu/<Model>.fmu`` and ``fmus/native/<Model>.fmu``: the FMUs of both kinds that the
  scenario uses, built from the installed sources for the requested platforms (linux64, win64);
  on request (``fmi3``) also ``fmus/native3/<Model>.fmu``, the native units as FMI 3.0 co-simulation and
  Model Exchange FMUs;
* ``<scenario>.ssp`` (native FMUs) and ``<scenario>_pythonfmu.ssp``: the scenario as SSP 1.0 archives,
  written by :func:`orchestrator.ssp.export_ssp` with the bundled FMUs inside; the files the units name
  (track, profiles, contact table) are carried inside the bundled FMUs and bound as resource references
  (:mod:`bogie_cosim.scenario.carried`);
* ``parameters.csv`` and ``parameters.md``: every instance's parameters (the values the master sets,
  else the FMU's default) and the start values of unconnected inputs, with unit and description;
* ``ports.md``: the port tables of every bundled FMU (:mod:`bogie_fmu_base.portdoc`);
* ``README.txt``: what each file is and how to load it in fmpy, OMSimulator and libcosim.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from bogie_fmu_base.build import FMUS, build_fmu
from bogie_fmu_base.portdoc import markdown_section
from orchestrator.slave import FmuDescription
from orchestrator.ssp import export_ssp
from orchestrator.wiring import expand_connections, start_values

from ..output.files import atomic_write_text
from .carried import carry_files, check_carried
from .load import Scenario, load_scenario
from .record import descriptions, parameter_record

#: Platforms a bundle can carry, and the compiler each needs for the native FMUs.
PLATFORMS = ("linux64", "win64")
KINDS = ("native", "pythonfmu")
#: Columns of parameters.csv.
SHEET_COLUMNS = ("instance", "causality", "name", "type", "value", "unit", "source", "description")


class BundleError(ValueError):
    """A bundle that cannot be made as asked (exit status 2, one line)."""


def parse_platforms(text: str) -> tuple[str, ...]:
    """``--platforms linux64,win64`` as a tuple; linux64 is required (the FMUs are built on Linux)."""
    names = tuple(dict.fromkeys(p.strip() for p in text.split(",") if p.strip()))
    bad = [p for p in names if p not in PLATFORMS]
    if bad or "linux64" not in names:
        raise BundleError(f"--platforms {text}: expected linux64 or linux64,win64 (known: {', '.join(PLATFORMS)})")
    return names


def check_platforms(platforms: tuple[str, ...]) -> None:
    """Refuse, in one line naming the compiler, platforms whose native binaries cannot be built here."""
    from bogie_native.pack import MINGW, have_mingw

    if "win64" in platforms and not have_mingw():
        raise BundleError(f"--platforms {','.join(platforms)}: the win64 binaries need the cross compiler "
                          f"{MINGW}, which is not installed (apt-get install mingw-w64); "
                          f"or give --platforms linux64")


def scenario_models(path: Path, overrides: list[str]) -> list[str]:
    """The bogie FMU models (pythonfmu/native pairs) the scenario's instances use, in instance order."""
    placeholder = Path("fmus")  # model names resolve to placeholder/<Model>.fmu; nothing is read there
    scenario = load_scenario(path, overrides, fmu_dir=placeholder)
    check_carried(scenario.data)
    models: list[str] = []
    for name, inst in scenario.system.instances.items():
        model = Path(inst.fmu).stem
        if Path(inst.fmu).parent != placeholder or model not in FMUS:
            raise BundleError(f"instances.{name}.fmu: {inst.fmu} is not one of the bogie FMUs "
                              f"({', '.join(FMUS)}); only those can be built for a bundle")
        if model not in models:
            models.append(model)
    return models


def build_fmus(models: list[str], out: Path, platforms: tuple[str, ...],
               fmi3: bool = False) -> dict[str, dict[str, Path]]:
    """Build ``models`` of both kinds into ``out/fmus/{native,pythonfmu}`` (and the native FMI 3.0 FMUs into
    ``out/fmus/native3`` if ``fmi3``): kind -> model -> path."""
    from bogie_native.pack import build_native_fmu, refusal

    for model in models:
        reason = refusal(model)
        if reason is not None:
            raise BundleError(f"native {model}: {reason}")
    built: dict[str, dict[str, Path]] = {"native": {}, "pythonfmu": {}, **({"native3": {}} if fmi3 else {})}
    for model in models:
        built["native"][model] = build_native_fmu(model, out / "fmus" / "native", win64="win64" in platforms)
        built["pythonfmu"][model] = build_fmu(model, out / "fmus" / "pythonfmu")
        if fmi3:
            built["native3"][model] = build_native_fmu(model, out / "fmus" / "native3", win64="win64" in platforms,
                                                       fmi=3)
    return built


def fmu_platforms(fmu: Path) -> list[str]:
    """The platforms ``fmu`` carries a binary for (its binaries/ folders, FMI 2 names)."""
    import zipfile

    with zipfile.ZipFile(fmu) as zf:
        found = {n.split("/")[1] for n in zf.namelist() if n.startswith("binaries/") and n.count("/") >= 2
                 and not n.endswith("/")}
    return sorted(found)


@dataclass(frozen=True)
class SheetRow:
    """One value of the parameter sheet (``value`` as the master sets it)."""

    instance: str
    causality: str
    name: str
    type: str
    value: Any
    unit: str
    source: str
    description: str


def parameter_sheet(scenario: Scenario) -> list[SheetRow]:
    """Every instance's parameters (:func:`~bogie_cosim.scenario.record.parameter_record`: the scenario's
    value, else the default) and the start values of its unconnected inputs that the scenario sets, with
    unit and description from the FMU."""
    system = scenario.system
    models = descriptions(system)
    connected = {link.dst for link in expand_connections(system, models)}
    given = start_values(system, models, connected)
    resolved = parameter_record(system, scenario.vehicle, models)
    rows = []
    for name, model in models.items():
        for pname, value in resolved[name].items():
            rows.append(_row(name, model, "parameter", pname, value, pname in given[name]))
        for iname, value in given[name].items():
            if model.variables[iname].causality == "input":
                rows.append(_row(name, model, "input", iname, value, True))
    return rows


def _row(instance: str, model: FmuDescription, causality: str, name: str, value: Any, given: bool) -> SheetRow:
    var = model.variables[name]
    return SheetRow(instance, causality, name, var.type, value, var.unit or "",
                    "scenario" if given else "FMU default", var.description or "")


def _text(row: SheetRow) -> str:
    """The value of ``row`` as text: a Real with ``repr`` of its double (as the SSP writes it)."""
    return repr(float(row.value)) if row.type in ("Real", "Float64", "Float32") else str(row.value)


def sheet_csv(rows: list[SheetRow]) -> str:
    """parameters.csv: one row per value (Reals written with ``repr``, so they read back bit for bit)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(SHEET_COLUMNS)
    for r in rows:
        writer.writerow([r.instance, r.causality, r.name, r.type, _text(r), r.unit, r.source,
                         r.description])
    return buf.getvalue()


def sheet_markdown(rows: list[SheetRow], title: str) -> str:
    """parameters.md: one Markdown table per instance."""
    lines = [f"# Parameters of {title}", "",
             "Values as the master sets them: `scenario` where the scenario (or its overrides) gives one, "
             "else the FMU's default. Inputs: start values of unconnected inputs.", ""]
    for instance in dict.fromkeys(r.instance for r in rows):
        lines += [f"## {instance}", "", "| causality | name | type | value | unit | source | description |",
                  "|---|---|---|---|---|---|---|"]
        for r in rows:
            if r.instance == instance:
                cells = [r.causality, f"`{r.name}`", r.type, _text(r), r.unit, r.source, r.description]
                lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
        lines.append("")
    return "\n".join(lines)


def ports_markdown(built: dict[str, dict[str, Path]], out: Path) -> str:
    """ports.md: the port tables of every bundled FMU."""
    parts = ["# Ports of the bundled FMUs", ""]
    for kind in built:
        for fmu in built[kind].values():
            parts += [f"## {fmu.relative_to(out).as_posix()}", "", markdown_section(fmu)]
    return "\n".join(parts)


def readme_text(name: str, built: dict[str, dict[str, Path]], out: Path, platforms: tuple[str, ...]) -> str:
    """README.txt of the bundle: what each file is and how to load it in other tools."""
    fmus = "\n".join(f"    {fmu.relative_to(out).as_posix()}: {LABELS[kind]}, binaries for "
                     f"{', '.join(fmu_platforms(fmu))}" for kind in built for fmu in built[kind].values())
    example = next(iter(built["native"].values())).relative_to(out).as_posix()
    return README.format(name=name, fmus=fmus, platforms=", ".join(platforms), example=example)


#: how README.txt names each kind of FMU
LABELS = {"native": "native", "pythonfmu": "pythonfmu", "native3": "native, FMI 3.0 co-simulation and Model Exchange"}

README = """\
Hand-off bundle of the scenario {name} (bogie-cosim); native FMUs for {platforms}

Files
{name}.ssp
    The system as SSP 1.0: SystemStructure.ssd and the native FMUs under resources/ (components,
    every connection, parameter bindings, start and stop time, the macro step as the OSP fixed-step
    annotation, our master's settings as the annotation org.bogie-cosim.master).
{name}_pythonfmu.ssp
    The same system with the pythonfmu FMUs (they need a CPython >= 3.10 with numpy and scipy on the
    machine that runs them; Linux x86-64 only).
parameters.csv
    Every instance's parameters and the start values of its unconnected inputs: instance, causality,
    name, type (FMI), value, unit, source, description. source "scenario": bound in the SSP;
    "FMU default": the FMU's own start value, not bound. A file parameter (track_file, wheel_profile,
    rail_profile, contact_table) holds "files/<name>": the file carried inside the FMU as
    resources/files/<name>, which the FMU finds in its own resources folder.
parameters.md
    The same as Markdown tables, one per instance.
ports.md
    Inputs, outputs and parameters of every FMU below, with units and descriptions.
fmus/
    The FMUs, FMI 2.0 co-simulation but where marked FMI 3.0 (each also carries documentation/index.html
    and cross-check files):
{fmus}

Coupling
    Connect as in the SSP: a kinematic connection carries x, der(x) and der(x,2), a force F and der(F).
    Every Real is SI (m, rad, N, N m, s). Macro step and algorithm: the SSP's DefaultExperiment.

fmpy (Python)
    from fmpy import dump, simulate_fmu
    dump("{example}")          # ports and default experiment
    simulate_fmu("{example}", stop_time=1.0, output_interval=0.005, start_values={{...}})
    fmpy's SSP reader (fmpy.ssp) does not apply parameter bindings: take the values from
    parameters.csv, or run the SSP with bogie-cosim.

OMSimulator (command line; the version tried and its settings: docs/interop.md of bogie-cosim)
    OMSimulator --stopTime=1.0 --resultFile={name}.csv {name}.ssp

libcosim (libcosimpy)
    from libcosimpy.CosimExecution import CosimExecution
    execution = CosimExecution.from_ssp_file(ssp_path="{name}.ssp")   # fixed step from the SSP
    execution.step()                     # one macro step

bogie-cosim
    bogie-cosim run {name}.ssp --out runs/{name}

Other tools (Simulink, SIMPACK, Dymola): import each FMU of fmus/native/ as an FMI 2.0 co-simulation
block, connect the ports as listed in the SSP's Connections (SystemStructure.ssd) and set the values
of parameters.csv; see docs/interop.md of bogie-cosim, "Hand-off bundle".
"""


def make_bundle(path: Path, out: Path, overrides: list[str], platforms: tuple[str, ...],
                fmi3: bool = False) -> list[Path]:
    """Write the bundle of the scenario ``path`` into ``out`` (with the native FMI 3.0 FMUs if ``fmi3``);
    returns the files written."""
    check_platforms(platforms)
    models = scenario_models(path, overrides)
    name = Path(path).stem
    built = build_fmus(models, out, platforms, fmi3)
    written = [p for kind in built for p in built[kind].values()]
    scenarios = {}
    for kind, ssp in (("native", out / f"{name}.ssp"), ("pythonfmu", out / f"{name}_pythonfmu.ssp")):
        scenario = load_scenario(path, overrides, fmu_dir=out / "fmus" / kind)
        scenarios[kind] = replace(scenario, system=carry_files(scenario.system, out / "fmus" / kind))
        written.append(export_ssp(scenarios[kind].system, ssp))
    rows = parameter_sheet(scenarios["native"])
    written.append(atomic_write_text(out / "parameters.csv", sheet_csv(rows)))
    written.append(atomic_write_text(out / "parameters.md", sheet_markdown(rows, name)))
    written.append(atomic_write_text(out / "ports.md", ports_markdown(built, out)))
    written.append(atomic_write_text(out / "README.txt", readme_text(name, built, out, platforms)))
    return written
