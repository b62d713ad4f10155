"""Run a sweep: probe the first point, stream one row per point to results.csv, resume, plot.

The first point is loaded and run for one macro step (the *probe*): a wrong path,
instance or parameter name stops the sweep with one precise message before any row
is written, and the probe's summary tells which metrics are per axle (one column per
axle). In a new sweep the probe runs in the first point's task, just before the point
itself on the same loaded FMUs, and every worker starts on points at once; while the
workers load their FMUs and compute, this process checks the scenario of every axis
value and gathers sweep.json's provenance, refilling the window in between. The rows
of the points finished before the probe's answer are written once the file is open.
On ``--resume`` (the rows to keep are known only once the file is open) the probe
runs alone first, on every worker. Points are submitted in a window of twice the
backend's worker slots (:mod:`.dispatch`) and written as they finish, in completion
order. Points lost with a worker process that died run again, one at a time.
"""

from __future__ import annotations

import contextlib
import datetime as dt
import io
import json
import platform
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from difflib import get_close_matches
from pathlib import Path
from typing import Any

from orchestrator.errors import ConfigError
from orchestrator.slave import FmuDescription

from ..output.files import write_json
from ..output.fmu_builds import build_record
from ..output.progress import ProgressBar
from ..output.provenance import inputs_provenance, versions
from ..scenario.load import Scenario, check_values, checked_alone, is_real, load_scenario, read_with_includes
from ..scenario.record import scenario_record
from .backends import Backend, WorkerLost, make_backend
from .definition import LINEAR_METRICS, Point, Sweep
from .dispatch import Dispatch, Finished
from .lock import FolderLock
from .plot import plot_sweep
from .results import (
    ERROR,
    LEADING,
    OK,
    POINT_ID,
    STATUS,
    STATUS_COLUMNS,
    TRAILING,
    WORKER,
    ResultsFile,
    encode,
)
from .worker import PointReducer, PointTask

PROBE_TRIES = 3


@dataclass
class Column:
    """A metric column: ``metric`` from the point's record, element ``index`` of a per-axle list."""

    name: str
    metric: str
    index: int | None = None


@dataclass
class SweepOutcome:
    """What a sweep run did (this invocation; ``skipped`` were done before)."""

    total: int
    computed: int = 0
    skipped: int = 0
    ok: int = 0
    failed: int = 0
    elapsed_s: float = 0.0
    backend: str = ""
    files: list[Path] = field(default_factory=list)
    stats: dict[str, Any] = field(default_factory=dict)


def metric_columns(metrics: list[str], probe: dict[str, Any] | None) -> list[Column]:
    """One column per scalar metric; ``name[axle]`` columns for a per-axle list in the probe's summary."""
    cols = []
    for m in metrics:
        value = (probe or {}).get("metrics", {}).get(m)
        if isinstance(value, list):
            axles = probe.get("axles", [])
            names = axles if len(axles) == len(value) else [str(i) for i in range(len(value))]
            cols += [Column(f"{m}[{n}]", m, i) for i, n in enumerate(names)]
        else:
            cols.append(Column(m, m))
    return cols


def header_of(sweep: Sweep, columns: list[Column]) -> list[str]:
    """results.csv columns: id, index, swept paths, status, error, metrics, timing, worker."""
    return [*LEADING, *sweep.parameter_columns, *STATUS_COLUMNS, *(c.name for c in columns), *TRAILING]


def row_of(point: Point, record: dict[str, Any], columns: list[Column]) -> dict[str, Any]:
    """The results.csv row of a finished point."""
    row: dict[str, Any] = {POINT_ID: point.id, "index": point.index, **point.values,
                           STATUS: record["status"], ERROR: record.get("error", ""),
                           "point_time_s": record.get("point_time_s"), "setup_s": record.get("setup_s"),
                           WORKER: record.get("worker", "")}
    metrics = record.get("metrics", {})
    for c in columns:
        value = metrics.get(c.metric)
        if c.index is not None:
            value = value[c.index] if isinstance(value, list) and c.index < len(value) else None
        row[c.name] = value
    return row


class SweepRunner:
    """Runs a :class:`Sweep` into ``out`` on a backend (local processes or dask)."""

    def __init__(self, sweep: Sweep, out: Path, fmu_dir: Path, workers: int = 2, scheduler: str | None = None,
                 progress: bool = True, reducer: PointReducer | None = None) -> None:
        self.sweep, self.out = sweep, Path(out)
        self.fmu_dir = Path(fmu_dir).resolve()
        self.workers, self.scheduler, self.progress = workers, scheduler, progress
        self.points = sweep.points()
        self.reducer = reducer  # a study's observers and row per point (worker.PointReducer)

    def task(self, point: Point, probe: bool = False) -> PointTask:
        # a point may name its own base scenario (a study over several systems)
        return PointTask(point.id, str(point.scenario or self.sweep.scenario), str(self.fmu_dir),
                         {**self.sweep.fixed, **point.values}, tuple(self.sweep.metrics),
                         self.sweep.v_max_kmh, probe, self.reducer)

    def expected_cells(self) -> dict[str, dict[str, str]]:
        """Per point id, the results.csv cells that identify its row (index and swept values)."""
        return {p.id: {"index": encode(p.index), **{c: encode(v) for c, v in p.values.items()}}
                for p in self.points}

    def base_scenarios(self) -> list[Scenario]:
        """The base scenarios the points start from (the sweep's, and any a point names), each with the
        sweep's fixed changes: sweep.json records their resolved parameters; a point adds its swept
        values (results.csv). Loaded once."""
        if getattr(self, "_bases", None) is None:
            files = (dict.fromkeys(str(p.scenario or self.sweep.scenario) for p in self.points)
                     or [str(self.sweep.scenario)])
            with contextlib.redirect_stderr(io.StringIO()):  # track warnings: the workers say them
                self._bases = [load_scenario(f, fmu_dir=self.fmu_dir, changes=self.sweep.fixed) for f in files]
        return self._bases

    def read_fmus(self) -> None:
        """Before the workers start: read the model descriptions of the base scenarios' FMUs and whether
        they were built from these sources (:func:`~bogie_cosim.output.fmu_builds.build_record`), which
        sweep.json records. Forked workers inherit both, instead of each reading them again for its
        first point (about 25 ms per worker). A scenario or FMU that cannot be read is left to the
        axes' check and to the points, which report it."""
        try:
            bases = self.base_scenarios()
        except Exception:  # reported by the axes' check, with the axis named
            return
        for scenario in bases:
            for inst in scenario.system.instances.values():
                with contextlib.suppress(Exception):
                    build_record(inst.fmu, FmuDescription(inst.fmu).identifier)

    def validate(self, between: Callable[[], None] = lambda: None) -> None:
        """Check the scenario of every value of every axis (the other axes at their first value) in this
        process, before any row is written: an unknown key or a bad value stops the sweep with one line.
        (Combinations of valid values that fail, e.g. a step that does not divide the stop time, fail
        as their points, in results.csv.) The first values are loaded in full; another value of an
        axis whose paths :func:`~bogie_cosim.scenario.load.checked_alone` admits (real numbers at
        drive-unit parameters) is checked by the load's rules for it alone
        (:func:`~bogie_cosim.scenario.load.check_values`), any other in a full load. ``between`` is
        called after each check (the workers' window is refilled meanwhile)."""
        first = {p: a.values[0][i] for a in self.sweep.axes for i, p in enumerate(a.paths)}
        seen: set[tuple] = set()
        base: Scenario | None = None
        merged = None
        alone: dict[tuple[str, ...], bool] = {}  # an axis's paths -> its values are checked alone
        for a in self.sweep.axes:
            for row in a.values:
                values = {**first, **dict(zip(a.paths, row))}
                key = tuple(sorted((k, repr(v)) for k, v in values.items()))
                if key in seen:
                    continue
                seen.add(key)
                label = ", ".join(f"{p}={v}" for p, v in zip(a.paths, row))
                changes = {**self.sweep.fixed, **values}
                try:
                    with contextlib.redirect_stderr(io.StringIO()):  # track warnings: the workers say them
                        if base is not None and a.paths not in alone:
                            alone[a.paths] = checked_alone(base, a.paths)
                        if base is not None and alone[a.paths] and all(map(is_real, row)):
                            merged = merged if merged is not None else read_with_includes(Path(self.sweep.scenario))
                            check_values(self.sweep.scenario, changes, merged)
                        else:
                            scenario = load_scenario(self.sweep.scenario, fmu_dir=self.fmu_dir, changes=changes)
                            base = scenario if base is None else base
                except ValueError as e:
                    raise ConfigError(f"sweep axis {a.name!r} ({label})", str(e)) from None
                between()

    # -- the probe ---------------------------------------------------------------------------
    def _start_probe(self, backend) -> list[Any]:
        """Submit the first point for one macro step on every worker slot at once, so all workers start
        and load their FMUs in parallel (while this process checks the axes)."""
        return [backend.submit(self.task(self.points[0], probe=True)) for _ in range(backend.slots)]

    def _probe(self, backend, started: list[Any], first_record: dict[str, Any] | None = None) -> dict[str, Any] | None:
        """The first good record of the probe (``started``: :meth:`_start_probe`; or ``first_record``, the
        first point's probe that ran with it) gives the columns. A definition error stops the sweep; a
        point that fails to run is not one: the next point is probed."""
        for k, point in enumerate(self.points[:PROBE_TRIES]):
            records = []
            if k == 0 and first_record is not None:
                records.append(first_record)
            else:
                futures = started if k == 0 else [backend.submit(self.task(point, probe=True))]
                for future in futures:
                    backend.wait_any([future])
                    with contextlib.suppress(WorkerLost):  # the point kills its worker: the sweep records that
                        records.append(backend.result(future))
            for record in records:
                if record["status"] == OK:
                    return record
            for record in records:
                if record["phase"] == "load":
                    raise ConfigError(f"sweep point {point.index} ({point.label()})", record["error"])
        return None

    def _warn_unknown_metrics(self, probe: dict[str, Any] | None, say) -> None:
        if probe is None:
            return
        known = [*probe["summary_keys"], *LINEAR_METRICS]
        for m in self.sweep.metrics:
            if m not in known:
                hint = get_close_matches(m, known, n=1)
                tip = f"; did you mean {hint[0]!r}?" if hint else ""
                say(f"warning: metric {m!r} is not in the first point's summary{tip} "
                    "(collected if points provide it)")

    # -- sweep.json --------------------------------------------------------------------------
    def _previous_runs(self, resume: bool) -> list[dict]:
        path = self.out / "sweep.json"
        if not (resume and path.is_file()):
            return []
        try:
            old = json.loads(path.read_text())
        except ValueError:
            return []
        if old.get("base_digest") not in (None, self.sweep.base_digest()):
            raise ConfigError(str(path), "the base scenario, its fixed changes or v_max_kmh changed since this "
                                         "sweep was started; use another --out")
        return list(old.get("runs", []))

    def _prepare_provenance(self, between: Callable[[], None] = lambda: None) -> None:
        """sweep.json's provenance (output.provenance): the input files, the FMUs, the versions and the
        base scenarios' resolved parameters; ``between`` is called after each part."""
        if hasattr(self, "_provenance"):
            return
        versions()
        between()
        provenance = inputs_provenance({"sweep_file": self.sweep.path, "scenario_file": self.sweep.scenario},
                                       self.fmu_dir)
        between()
        provenance["base_scenarios"] = []
        for scenario in self.base_scenarios():
            provenance["base_scenarios"].append(scenario_record(scenario))
            between()
        self._provenance = provenance

    def _write_json(self, status: str, runs: list[dict], header: list[str]) -> Path:
        self._prepare_provenance()
        return write_json(self.out / "sweep.json", {
            "status": status, "definition": self.sweep.as_dict(), "base_digest": self.sweep.base_digest(),
            "columns": header, "results_csv": "results.csv", "runs": runs, "provenance": self._provenance})

    # -- the run -----------------------------------------------------------------------------
    def run(self, resume: bool = False, retry_failed: bool = False, plot: bool = True,
            backend: Backend | None = None) -> SweepOutcome:
        """Compute every point without a row in results.csv, write sweep.json and (``plot``, 1-D and
        2-D sweeps) sweep.png; returns what this run did. Raises :class:`ConfigError` at the end if a
        metric was provided by no point.

        ``backend`` runs the points on workers started by the caller (e.g. several sweeps on one
        cluster; it is not closed); by default one is made from ``workers`` and ``scheduler``."""
        self.out.mkdir(parents=True, exist_ok=True)
        with FolderLock(self.out):
            return self._run_locked(resume, retry_failed, plot, backend)

    def _run_locked(self, resume: bool, retry_failed: bool, plot: bool, backend: Backend | None) -> SweepOutcome:
        if not resume:
            ResultsFile.refuse_overwrite(self.out / "results.csv")
        runs = self._previous_runs(resume)
        bar = ProgressBar(len(self.points), f"sweep {self.sweep.name}", enabled=self.progress, unit="point")
        warn = bar.write  # always (stderr)
        say = bar.write if self.progress else (lambda text: None)  # per-point messages
        started = dt.datetime.now(dt.UTC)
        t0 = time.perf_counter()
        outcome = SweepOutcome(len(self.points))
        own = backend is None
        if own:
            self.read_fmus()
        backend = make_backend(self.scheduler, self.workers) if own else backend
        outcome.backend = backend.description
        records: list[dict[str, Any]] = []
        try:
            if resume:  # the rows to keep are known once the file is open: the probe runs first, alone
                dispatch, early = None, []
                started_probe = self._start_probe(backend) if self.points else []
                self.validate()
                probe = self._probe(backend, started_probe)
            else:  # every point is to compute: the points start at once, the first one with the probe
                dispatch, early, probe = self._start_points(backend)
            self._warn_unknown_metrics(probe, warn)
            columns = metric_columns(self.sweep.metrics, probe)
            header = header_of(self.sweep, columns)
            with ResultsFile(self.out / "results.csv", header) as results:
                done = results.open(resume, retry_failed, self.expected_cells())
                if results.discarded:
                    shown = "; ".join(results.problems[:3]) + ("; ..." if len(results.problems) > 3 else "")
                    warn(f"results.csv: dropped {results.discarded} damaged or foreign line(s), their points "
                         f"run again ({shown})")
                if dispatch is None:
                    dispatch = Dispatch(backend, self.task, deque(p for p in self.points if p.id not in done),
                                        self.window(backend))
                outcome.skipped = sum(p.id in done for p in self.points)
                run = {"started": started.isoformat(timespec="seconds"), "backend": backend.description,
                       "backend_kind": backend.kind,
                       "host": platform.node(), "skipped": outcome.skipped}
                self._write_json("running", [*runs, run], header)
                try:
                    self._loop(dispatch, early, results, columns, outcome, records, bar, say)
                except KeyboardInterrupt:
                    run.update(computed=outcome.computed, ok=outcome.ok, failed=outcome.failed)
                    self._write_json("interrupted", [*runs, run], header)
                    raise
        except BaseException:
            bar.close()
            if own:
                backend.close(abort=True)
            raise
        bar.close()
        if own:
            backend.close()
        outcome.elapsed_s = time.perf_counter() - t0
        outcome.stats = {**self._stats(records, outcome, backend.slots), "tasks": dispatch.tasks}
        run.update(finished=dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
                   elapsed_s=outcome.elapsed_s, computed=outcome.computed, ok=outcome.ok, failed=outcome.failed,
                   **outcome.stats)
        outcome.files = [self.out / "results.csv", self._write_json("complete", [*runs, run], header)]
        if plot:
            png = plot_sweep(self.sweep, self.out / "results.csv", self.out / "sweep.png")
            outcome.files += [png] if png else []
        self._check_metrics(records, done)
        return outcome

    @staticmethod
    def window(backend: Backend) -> int:
        """Tasks in flight: twice the backend's worker slots (a worker never waits for its next task)."""
        return 2 * backend.slots

    def _start_points(self, backend: Backend) -> tuple[Dispatch, list[Finished], dict[str, Any] | None]:
        """Start every point of a new sweep at once, the first one with its probe
        (:attr:`PointTask.with_probe`), and do this process's own work while the workers load their
        FMUs and compute: the axes' check and sweep.json's provenance, the window refilled in between.
        Returns the dispatch, the points finished meanwhile and the probe's record (:meth:`_probe`)."""
        dispatch = Dispatch(backend, self.task, deque(self.points), self.window(backend))
        early: list[Finished] = []
        if not dispatch.todo:
            return dispatch, early, None
        first = dispatch.todo.popleft()
        dispatch.submit(first, replace(self.task(first), with_probe=True))
        dispatch.fill()

        def between() -> None:
            early.extend(dispatch.finished(wait=False))

        self.validate(between)
        self._prepare_provenance(between)
        while dispatch.running(first):
            early.extend(dispatch.finished())
        record = next((r for p, r in early if p.id == first.id), {})
        return dispatch, early, self._probe(backend, [], first_record=record.pop("probe", None))

    # -- the run -----------------------------------------------------------------------------
    def _loop(self, dispatch: Dispatch, early: list[Finished], results: ResultsFile, columns: list[Column],
              outcome: SweepOutcome, records: list, bar: ProgressBar, say) -> None:
        """Write the rows of the points finished before the file was open (``early``), then keep the
        window full and write rows as points finish (:class:`Dispatch`)."""

        def show() -> None:
            done = outcome.skipped + outcome.computed
            bar.update(done, outcome.total)
            bar.postfix(f"ok {outcome.ok}, failed {outcome.failed}, remaining {outcome.total - done}")

        show()
        finished = early
        while True:
            for point, record in finished:
                results.append(row_of(point, record, columns))
                records.append(record)
                outcome.computed += 1
                if record["status"] == OK:
                    outcome.ok += 1
                else:
                    outcome.failed += 1
                    say(f"point {point.index} ({point.label()}) failed: {record['error']}")
                show()
            if not dispatch.busy:
                return
            finished = dispatch.finished()

    @staticmethod
    def _stats(records: list[dict[str, Any]], outcome: SweepOutcome, slots: int) -> dict[str, Any]:
        """Timing per point: in the worker, of the time stepping, and the rest (overhead)."""
        ok = [r for r in records if r.get("status") == OK and r.get("run_wall_s") is not None]
        if not records:
            return {"slots": slots}
        mean = sum(r.get("point_time_s") or 0.0 for r in records) / len(records)
        stats: dict[str, Any] = {"slots": slots, "mean_point_time_s": mean,
                                 "throughput_points_per_s": len(records) / outcome.elapsed_s
                                 if outcome.elapsed_s else None,
                                 "dispatch_overhead_per_point_s": outcome.elapsed_s * slots / len(records) - mean}
        loads: dict[str, int] = {}
        for r in records:
            if "loads" in r:
                loads[r["worker"]] = max(loads.get(r["worker"], 0), r["loads"])
        stats["fmu_loads_by_worker"] = loads  # since the worker process started (the probe included)
        if ok:
            stats["mean_run_wall_s"] = sum(r["run_wall_s"] for r in ok) / len(ok)
            stats["worker_overhead_per_point_s"] = sum(r["point_time_s"] - r["run_wall_s"] for r in ok) / len(ok)
        return stats

    def _check_metrics(self, records: list[dict[str, Any]], done: dict[str, dict[str, str]]) -> None:
        """An unknown metric is an error only if no point (now or before a resume) provided it."""
        ok = [r for r in records if r["status"] == OK]
        if not ok and not any(row[STATUS] == OK for row in done.values()):
            return
        keys = {k for r in ok for k in r.get("summary_keys", [])} | set(LINEAR_METRICS)
        for m in self.sweep.metrics:
            if any(m in r.get("metrics", {}) for r in ok):
                continue
            if any(v for row in done.values() for k, v in row.items() if k == m or k.startswith(f"{m}[")):
                continue
            hint = get_close_matches(m, sorted(keys), n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise ConfigError("metrics.collect", f"no point's summary has {m!r}{tip} (results are written)")

