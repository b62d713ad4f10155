"""One sweep point on a worker process, with the loaded FMUs reused between points.

Every worker process (a local process-pool worker or a dask worker) keeps one
:class:`~orchestrator.execution.Simulation` in a module global, keyed by the
system's structure (instance names, FMU files as the system names them, with
their inode, size and mtime). A point
of the same structure reconfigures it (fmi2Reset, rewiring, parameters set
again by ``initialize``), which repeats a fresh simulation bit for bit. A point
of a new structure frees the old instances and makes fresh ones from the FMUs
already extracted (:data:`_MODELS`, kept while the FMU file's inode, size and
mtime stay); only a point that failed extracts the FMUs again. A lock makes the
cache safe when a dask worker runs several task threads (they then take turns:
start dask workers with ``--nthreads 1``).

:func:`run_point` never raises for a bad point: it returns a record with
``status`` "failed" and a one-line ``error``.
"""

from __future__ import annotations

import contextlib
import os
import socket
import sys
import threading
import time
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

from orchestrator.execution import RunResult, Simulation, SimulationFailed
from orchestrator.observers import MemoryRecorder, Observer
from orchestrator.system import System

from ..run.runner import RECORD_KEYS, run_scenario
from ..scenario.load import Scenario, load_scenario
from .definition import LINEAR_METRICS

_LOCK = threading.Lock()
_CACHE: dict[str, Any] = {"key": None, "sim": None}
#: FMU file (as the system names it) -> ((inode, size, mtime ns), its extracted FmuModel), kept across structures
_MODELS: dict[str, tuple[tuple, Any]] = {}
MODELS_MAX = 16
#: per process: FMU loads (new Simulation) and reuses (reconfigure) since the process started
STATS = {"loads": 0, "reuses": 0}


@dataclass(frozen=True)
class PointTask:
    """What a worker needs for one point; paths are absolute so they resolve on any worker."""

    point_id: str
    scenario: str
    fmu_dir: str | None
    changes: dict[str, Any] = field(default_factory=dict)
    metrics: tuple[str, ...] = ()
    v_max_kmh: float = 600.0
    probe: bool = False  # one macro step only, no linear metrics: to learn the summary's shape
    reducer: Any = None  # a study's PointReducer (its observers and its row), see below
    with_probe: bool = False  # the probe first, then the point: its record holds the probe's as "probe"


#: modules a point imports on its first run (the native law tables, the compiled loop, the FMUs'
#: model descriptions, the BLAS limit, the build check): :func:`preload` imports them before workers fork
#: (not the profile contact law, ``bogie_core.wheelrail.settings``: only a point on the profile model
#: imports it, about 20 ms)
POINT_MODULES = ("bogie_cosim.scenario.native_contact", "bogie_core.irregularity",
                 "orchestrator.kernel.blocks", "bogie_native.provenance", "fmpy.validation", "lxml.etree",
                 "defusedxml.ElementTree", "numpy.random", "threadpoolctl")


def preload() -> None:
    """Import :data:`POINT_MODULES` here, so that forked workers inherit them instead of each importing
    them for its first point (about 50 ms per process); a module that is not installed is skipped."""
    import importlib

    for name in POINT_MODULES:
        with contextlib.suppress(ImportError):
            importlib.import_module(name)


def structure_key(system: System) -> tuple:
    """What must be equal for loaded instances to be reused: names and FMU files (path, inode, size, mtime)."""
    key = []
    for name, inst in system.instances.items():
        path = os.path.abspath(inst.fmu)  # not resolved: another spelling of a file is a new structure
        try:
            st = os.stat(path)
            key.append((name, path, st.st_ino, st.st_size, st.st_mtime_ns))
        except OSError:
            key.append((name, path, None, None, None))  # Simulation() reports the missing file
    return tuple(key)


def cached_simulation(system: System) -> tuple[Simulation, bool]:
    """(simulation ready for ``system``, reused?); a new structure instantiates its FMUs afresh, from
    the binaries already extracted where the files are unchanged."""
    key = structure_key(system)
    sim = _CACHE["sim"]
    if sim is not None and _CACHE["key"] == key:
        try:
            sim.reconfigure(system)
        except BaseException:
            drop_cached(models=True)
            raise
        STATS["reuses"] += 1
        return sim, True
    drop_cached()  # instance names are unique per process: free the old instances first
    models = extracted_models(system)
    try:
        sim = Simulation(system, models)
    except BaseException:
        drop_cached(models=True, extra=models)
        raise
    for file, model in models.items():
        if file not in _MODELS:
            _MODELS[file] = (_file_key(file), model)
    _dedupe_sys_path()
    _CACHE.update(key=key, sim=sim)
    STATS["loads"] += 1
    return sim, False


def _file_key(file: str) -> tuple | None:
    try:
        st = os.stat(file)
    except OSError:
        return None
    return st.st_ino, st.st_size, st.st_mtime_ns


def extracted_models(system: System) -> dict[str, Any]:
    """The kept extracted FMUs of ``system``'s files that are unchanged (a changed or missing file's
    model is closed), as the ``models`` of a :class:`Simulation` (which adds the FMUs it extracts)."""
    wanted = {str(inst.fmu) for inst in system.instances.values()}
    for file, (stat_key, model) in list(_MODELS.items()):
        if file in wanted and (stat_key is None or _file_key(file) != stat_key):
            del _MODELS[file]
            with contextlib.suppress(Exception):
                model.close()
    while len(_MODELS) > MODELS_MAX:
        _, (_, model) = _MODELS.pop(next(iter(_MODELS)))
        with contextlib.suppress(Exception):
            model.close()
    return {file: model for file, (_, model) in _MODELS.items() if file in wanted}


def _dedupe_sys_path() -> None:
    """A pythonfmu FMU prepends its resources folder to ``sys.path`` at every instantiation: keep each
    entry once (the first), as reused models instantiate again and again."""
    sys.path[:] = list(dict.fromkeys(sys.path))


def drop_cached(models: bool = False, extra: dict[str, Any] | None = None) -> None:
    """Free the cached simulation; with ``models`` (after a failure, or at exit) also close the kept
    extracted FMUs (and those of ``extra``)."""
    sim, _CACHE["sim"], _CACHE["key"] = _CACHE["sim"], None, None
    if sim is not None:
        with contextlib.suppress(Exception):  # best effort: an instance may be in an error state
            sim.close()
    if models:
        kept = {id(m): m for _, m in _MODELS.values()} | {id(m): m for m in (extra or {}).values()}
        _MODELS.clear()
        for model in kept.values():
            with contextlib.suppress(Exception):
                model.close()


def forget_inherited() -> None:
    """In a forked worker: the cached simulation, the kept extracted FMUs and the folders of
    :data:`~orchestrator.slave.EXTRACTED` that the parent process had are the parent's; the worker
    neither reuses nor frees nor removes them (its exit removed the parent's folders before, and the
    parent could then no longer instantiate the FMUs it had extracted). Its copies of the parent's
    instances are left untouched, and its :data:`STATS` count from 0."""
    from orchestrator.slave import EXTRACTED

    _CACHE.update(key=None, sim=None)
    _MODELS.clear()
    EXTRACTED.clear()
    STATS.update(loads=0, reuses=0)


def register_cleanup() -> None:
    """Free the cached simulation and remove every extracted FMU when this process exits. Called at
    import (atexit: dask workers, the runner) and again in each process-pool worker: a forked worker
    exits through ``os._exit`` and starts with multiprocessing's finalizer registry cleared, so only a
    finalizer registered in the worker itself runs (without it a 2-worker sweep left 6 extracted FMU
    folders in the temporary directory)."""
    import atexit
    from multiprocessing import util

    from orchestrator.slave import remove_extracted

    atexit.register(drop_cached, models=True)
    util.Finalize(None, drop_cached, kwargs={"models": True}, exitpriority=10)
    util.Finalize(None, remove_extracted, exitpriority=9)  # also what a failed close left behind


register_cleanup()


def linear_metrics(scenario: Scenario, v_max_kmh: float) -> dict[str, float | None]:
    """Linear critical speed (km/h, None: stable up to v_max) and the unstable mode's frequency (Hz)
    of the bogie's core model with the parameters the master sets (:func:`bogie_of_scenario`: the
    scenario's vehicle, no FMU read). A vehicle that is not one two-axle bogie raises ValueError.
    (The core model is imported here: a sweep without linear metrics never needs it.)"""
    from bogie_core.linear import critical_speed

    from ..scenario.core_model import bogie_of_scenario

    model = bogie_of_scenario(scenario)
    cs = critical_speed(model, v_max_kmh / 3.6)
    return {"linear_critical_speed_kmh": cs.speed_kmh,
            "linear_hunting_frequency_hz": cs.mode.frequency_hz if cs.mode else None}


def one_line(text: str) -> str:
    """``text`` with line breaks folded (a CSV row must stay one line)."""
    return " | ".join(part.strip() for part in str(text).splitlines() if part.strip())


def worker_name() -> str:
    """host:pid of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


# -- a study's reducer (part of the public API) --------------------------------------------------
#: The metric a :class:`PointReducer` fills: its row as one results.csv cell ({"row": [[key, value], ...]}).
STUDY_ROW = "study_row"


class PointReducer(Protocol):
    """What a study adds to its sweep points; picklable, it travels to the workers with the task.

    ``observers`` are added to the run (not to the probe), ``reduce`` turns a finished run into the
    study's row (its ``summary`` without the records :data:`~bogie_cosim.run.runner.RECORD_KEYS`
    unless the sweep collects one), ``failed`` gives the row of a run that raised (None: no row).
    ``changes`` are the point's changes (dotted path -> value, the sweep's fixed ones first).
    """

    memory: bool  # keep a MemoryRecorder for reduce()

    def observers(self, scenario: Scenario) -> list[Observer]: ...

    def reduce(self, changes: dict[str, Any], scenario: Scenario, result: RunResult, summary: dict[str, Any],
               mem: MemoryRecorder | None, observers: list[Observer]) -> dict[str, Any]: ...

    def failed(self, changes: dict[str, Any], scenario: Scenario, error: Exception,
               observers: list[Observer]) -> dict[str, Any] | None: ...


def pack_row(row: dict[str, Any]) -> dict[str, Any]:
    """A study row as the :data:`STUDY_ROW` cell: key order kept, numpy scalars as Python numbers."""
    return {"row": [[k, v.item() if hasattr(v, "item") else v] for k, v in row.items()]}


def unpack_row(cell: Any) -> dict[str, Any] | None:
    """The inverse of :func:`pack_row` (None for an empty cell)."""
    return {k: v for k, v in cell["row"]} if isinstance(cell, dict) else None


def _reduced(task: PointTask, scenario: Scenario | None, record: dict[str, Any], run=None,
             error: Exception | None = None, observers: list[Observer] = ()) -> None:
    """Put the reducer's row of the point into the record (a finished ``run`` or an ``error``)."""
    record["summary_keys"] = [*record["summary_keys"], STUDY_ROW]
    if task.probe or scenario is None:
        return
    reducer = task.reducer
    row = (reducer.reduce(task.changes, scenario, *run) if error is None
           else reducer.failed(task.changes, scenario, error, list(observers)))
    if row is not None:
        record["metrics"][STUDY_ROW] = pack_row(row)


def run_point(task: PointTask) -> dict[str, Any]:
    """Simulate one point and collect its metrics; returns a plain record (never raises for the point).
    With ``task.with_probe`` the probe of the point runs first, on the same loaded FMUs, and the
    point's record holds the probe's record as ``probe`` (the sweep's first point: no separate task)."""
    if task.with_probe:
        probe = _run_point(replace(task, probe=True, with_probe=False))
        return {**_run_point(replace(task, with_probe=False)), "probe": probe}
    return _run_point(task)


def _run_point(task: PointTask) -> dict[str, Any]:
    with _LOCK:
        t0, cpu0 = time.perf_counter(), time.process_time()
        record: dict[str, Any] = {"point_id": task.point_id, "status": "failed", "error": "", "phase": "load",
                                  "metrics": {}, "axles": [], "summary_keys": [], "reused": False,
                                  "setup_s": None, "worker": worker_name()}
        scenario, extra = None, []
        try:
            scenario = load_scenario(task.scenario, fmu_dir=task.fmu_dir, changes=task.changes)
            if task.probe:
                scenario.system.stop = scenario.system.start + scenario.system.step
            sim, record["reused"] = cached_simulation(scenario.system)
            record["setup_s"] = time.perf_counter() - t0
            record["phase"] = "run"
            study = task.reducer is not None and not task.probe
            extra = task.reducer.observers(scenario) if study else []
            # the summary's records (provenance, parameters, columns) only where a metric collects one;
            # the probe names them among the summary's keys without making them
            records = any(m in RECORD_KEYS for m in task.metrics)
            result, summary, mem = run_scenario(scenario, None, progress=False, sim=sim, extra=extra,
                                                memory=study and task.reducer.memory, records=records)
            record["axles"] = list(summary.get("axles", []))
            record["summary_keys"] = list(dict.fromkeys([*summary, *RECORD_KEYS])) if task.probe else list(summary)
            record["run_wall_s"] = summary.get("wall_time_s")
            record["metrics"] = {m: summary[m] for m in task.metrics if m in summary}
            if task.reducer is not None:
                _reduced(task, scenario, record, (result, summary, mem, extra))
            if not task.probe and any(m in LINEAR_METRICS for m in task.metrics):
                record["phase"] = "linear metrics"
                linear = linear_metrics(scenario, task.v_max_kmh)
                record["metrics"].update({m: v for m, v in linear.items() if m in task.metrics})
            record["status"] = "ok"
        except SimulationFailed as e:
            record["error"] = one_line(f"simulation failed: {e}")
            drop_cached(models=True)
            if task.reducer is not None:
                _reduced(task, scenario, record, error=e, observers=extra)
        except Exception as e:  # a bad point must not stop the sweep
            message = str(e) or type(e).__name__
            if not isinstance(e, ValueError):
                message = f"{type(e).__name__}: {message}"
            record["error"] = one_line(message)
            drop_cached(models=True)
            if task.reducer is not None and record["phase"] == "run":
                _reduced(task, scenario, record, error=e, observers=extra)
        record["point_time_s"] = time.perf_counter() - t0
        record["point_cpu_s"] = time.process_time() - cpu0  # this process's CPU (s), whatever the load
        record["loads"], record["reuses"] = STATS["loads"], STATS["reuses"]
        return record
