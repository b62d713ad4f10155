"""Studies on the sweep engine: a study's points and its reducer run as one sweep.

A study point is a base scenario plus typed changes
(:class:`~bogie_cosim.scenario.changes.ScenarioChanges`); the study's reducer
(:class:`~bogie_cosim.sweep.worker.PointReducer`) adds its observers to each run
and turns it into the study's row on the worker. :func:`run_study` runs the points
on the sweep engine (:class:`~bogie_cosim.sweep.engine.SweepRunner`: worker
processes, resume, failed points kept with their error) into
``<out>/sweeps/<name>/`` (``results.csv``: one row per point with its changes,
the study row as JSON in the ``study_row`` column; ``sweep.json``) and returns
the rows in point order. Every point can be rerun by hand: ``bogie-cosim run
SCENARIO --set PATH=VALUE ...`` with the point's columns of results.csv.
"""

from __future__ import annotations

import contextlib
import os
import re
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Future
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from threadpoolctl import threadpool_limits

from ..scenario.changes import ChangesLike, ScenarioChanges
from ..sweep.backends import LocalProcesses
from ..sweep.definition import Point, digest
from ..sweep.engine import SweepRunner
from ..sweep.results import ERROR, POINT_ID, STATUS, read_results
from ..sweep.worker import STUDY_ROW, PointReducer, PointTask, run_point, unpack_row

#: Files of an earlier run of the same study that a new run (not resuming) replaces.
ENGINE_FILES = ("results.csv", "sweep.json")


@dataclass(frozen=True)
class StudyPoint:
    """One run of a study: the base ``scenario`` and the ``changes`` made to it."""

    scenario: Path
    changes: ScenarioChanges

    @classmethod
    def of(cls, scenario: str | Path, changes: ChangesLike = None) -> StudyPoint:
        return cls(Path(scenario).resolve(), ScenarioChanges.of(changes))


@dataclass
class StudySweep:
    """A study's points as a sweep definition for the engine (built in code, not from a sweep file)."""

    name: str
    study_points: list[StudyPoint]
    fixed: dict[str, Any] = field(default_factory=dict)
    reducer_name: str = ""
    metrics: list[str] = field(default_factory=lambda: [STUDY_ROW])
    plot: list[str] = field(default_factory=list)
    v_max_kmh: float = 600.0
    path: Path | None = None
    description: str = ""
    axes: list = field(default_factory=list)  # no axes: the points are listed (checked by the study)

    @property
    def scenario(self) -> Path:
        return self.study_points[0].scenario

    @property
    def parameter_columns(self) -> list[str]:
        """Every changed path of any point, in first-seen order."""
        return list(dict.fromkeys(k for p in self.study_points for k in p.changes.paths()))

    @property
    def size(self) -> int:
        return len(self.study_points)

    def points(self) -> list[Point]:
        out = []
        for index, p in enumerate(self.study_points):
            values = p.changes.as_dict()
            out.append(Point(index, values, digest({"scenario": str(p.scenario), "set": values}),
                             str(p.scenario)))
        ids = [p.id for p in out]
        if len(set(ids)) != len(ids):
            raise ValueError(f"study {self.name}: two points have the same scenario and changes")
        return out

    def base_digest(self) -> str:
        return digest({"set": self.fixed, "reducer": self.reducer_name})

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "description": self.description, "study": True,
                "scenarios": sorted({str(p.scenario) for p in self.study_points}), "set": self.fixed,
                "reducer": self.reducer_name, "metrics": self.metrics, "points": self.size}


def reducer_name(reducer: PointReducer) -> str:
    """The reducer's repr without memory addresses (``<function _row at 0x7f...>`` -> ``<function _row>``):
    the same in every process, so ``--resume`` of a study, which compares it, works after a restart."""
    return re.sub(r" at 0x[0-9a-fA-F]+", "", repr(reducer))


#: [(process id, backend)] of :func:`shared_workers` or :func:`points_here` while its block runs in that process
_SHARED: list[tuple[int, LocalProcesses | InThisProcess]] = []


class InThisProcess:
    """A sweep backend that runs the points in this process, one task after the other, in the order
    submitted, when the engine waits for one (as a single worker would). From the first point to
    :meth:`close` BLAS runs on one thread, as on a worker (the limit is set once: threadpoolctl reads
    the process's loaded libraries at each call, a few ms). The FMUs stay loaded
    (:func:`~bogie_cosim.sweep.worker.cached_simulation`) for the process's next sweeps and are freed
    at its exit."""

    kind = "this process"
    slots = 1
    description = "this process"

    def __init__(self) -> None:
        self._queue: deque[tuple[Future, list[PointTask], bool]] = deque()
        self._blas: threadpool_limits | None = None

    def submit(self, task: PointTask) -> Future:
        return self._enqueue([task], chunk=False)

    def submit_chunk(self, tasks: list[PointTask]) -> Future:
        return self._enqueue(list(tasks), chunk=True)

    def _enqueue(self, tasks: list[PointTask], chunk: bool) -> Future:
        future: Future = Future()
        self._queue.append((future, tasks, chunk))
        return future

    def wait_any(self, futures: list[Future]) -> set[Future]:
        """The finished ones of ``futures``; if none is, the queued tasks run until one of them is done."""
        done = {f for f in futures if f.done()}
        while not done and self._queue:
            future, tasks, chunk = self._queue.popleft()
            if self._blas is None:
                self._blas = threadpool_limits(limits=1)
            try:
                records = [run_point(task) for task in tasks]
            except Exception as e:  # pragma: no cover - run_point records a point's failure itself
                future.set_exception(e)
            else:
                future.set_result(records if chunk else records[0])
            if future in futures:
                done.add(future)
        return done

    def result(self, future: Future) -> Any:
        return future.result()

    def close(self, abort: bool = False) -> None:
        for future, _, _ in self._queue:
            future.cancel()
        self._queue.clear()
        if self._blas is not None:
            self._blas.restore_original_limits()
            self._blas = None


@contextlib.contextmanager
def shared_workers(workers: int = 1) -> Iterator[None]:
    """Run the sweeps of the studies inside the block on one set of ``workers`` local processes,
    started at the first point and stopped at the end, instead of starting processes and loading the
    FMUs again for every sweep (a worker reuses loaded FMUs for every point of the same structure, as
    within one sweep). A nested block uses the outer one's processes."""
    with _sharing(lambda: LocalProcesses(workers)):
        yield


@contextlib.contextmanager
def points_here() -> Iterator[None]:
    """Run the sweeps of the single-worker studies inside the block in this process
    (:class:`InThisProcess`): no worker process to start, no FMUs to load again for each block, the
    points' output in this process's ``sys.stdout`` and ``sys.stderr``. A point that kills its
    process kills this one. A nested block uses the outer one's backend."""
    with _sharing(InThisProcess):
        yield


@contextlib.contextmanager
def _sharing(make: Callable[[], LocalProcesses | InThisProcess]) -> Iterator[None]:
    if _SHARED and _SHARED[0][0] == os.getpid():
        yield
        return
    _SHARED.clear()  # a block of the process this one was forked from
    backend = make()
    _SHARED.append((os.getpid(), backend))
    try:
        yield
    except BaseException:
        _SHARED.clear()
        backend.close(abort=True)
        raise
    _SHARED.clear()
    backend.close()


def _shared_backend(workers: int) -> LocalProcesses | InThisProcess | None:
    """The backend of the block this process runs in, if it has ``workers`` worker slots."""
    if _SHARED and _SHARED[0][0] == os.getpid() and _SHARED[0][1].slots == workers:
        return _SHARED[0][1]
    return None


def run_study(name: str, points: Sequence[StudyPoint], reducer: PointReducer, out: str | Path,
              fmu_dir: str | Path, fixed: ChangesLike = None, workers: int = 1, resume: bool = False,
              progress: bool = True) -> list[dict[str, Any]]:
    """Run every point on the sweep engine in ``<out>/sweeps/<name>/``; the study rows in point order.

    ``fixed`` changes are made to every point before its own. A point whose run raised gets the
    reducer's failure row, or ``{"status": "failed", "error": ...}`` without one. ``resume``
    keeps the points already in results.csv; otherwise an earlier run of the study there is replaced.
    """
    where = Path(out) / "sweeps" / name
    if not resume:
        for file in ENGINE_FILES:
            (where / file).unlink(missing_ok=True)
    sweep = StudySweep(name, list(points), ScenarioChanges.of(fixed).as_dict(), reducer_name(reducer))
    runner = SweepRunner(sweep, where, Path(fmu_dir), workers=workers, progress=progress, reducer=reducer)
    runner.run(resume=resume, plot=False, backend=_shared_backend(workers))
    _, rows = read_results(where / "results.csv")
    by_id = {r[POINT_ID]: r for r in rows}
    out_rows = []
    for point in runner.points:
        row = by_id[point.id]
        study = unpack_row(row.get(STUDY_ROW))
        out_rows.append(study if study is not None else {"status": row[STATUS], "error": row[ERROR]})
    return out_rows
