"""Sweep points in flight on a backend: a window of submissions, the finished points as they come,
and the points lost with a worker process run again one at a time.

Short points go several to a task (a *chunk*, about :data:`CHUNK_S` of CPU on a worker), so a point
costs one round trip between the processes per chunk instead of one per point. A point whose worker
process died is a *suspect*: it runs again alone (nothing else in flight), so a point that kills
its worker is identified and only it fails; the others lost with it run again and give their rows.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from typing import Any

from .backends import Backend, WorkerLost
from .definition import Point
from .results import FAILED
from .worker import PointTask

Finished = tuple[Point, dict[str, Any]]
#: a task of several short points takes about this much CPU on a worker (s)
CHUNK_S = 0.05
#: at most this many points to a task
MAX_CHUNK = 16


class Dispatch:
    """Keeps up to ``window`` tasks of the points of ``todo`` submitted to ``backend`` (``task_of``
    makes a point's task) and hands back each point's record once, in completion order."""

    def __init__(self, backend: Backend, task_of: Callable[[Point], PointTask], todo: deque[Point],
                 window: int) -> None:
        self.backend, self.task_of, self.todo, self.window = backend, task_of, todo, window
        self.pending: dict[Any, list[Point]] = {}  # future -> its points (its result: their records)
        self.suspects: deque[Point] = deque()
        self.alone: set[str] = set()  # ids of suspects that ran (or run) alone
        self._steady: list[float] = []  # point_cpu_s of the points finished on reused FMUs
        self.tasks = 0  # tasks submitted (a chunk of points is one)

    @property
    def busy(self) -> bool:
        """Points remain to be computed or collected."""
        return bool(self.todo or self.pending or self.suspects)

    def running(self, point: Point) -> bool:
        """``point`` is submitted and not yet collected."""
        return any(p.id == point.id for points in self.pending.values() for p in points)

    def submit(self, point: Point, task: PointTask | None = None) -> None:
        """Submit ``point`` alone now (``task``: another task than ``task_of`` makes, e.g. with the probe)."""
        self._submit([point], [task or self.task_of(point)])

    def _submit(self, points: list[Point], tasks: list[PointTask]) -> None:
        self.pending[self.backend.submit_chunk(tasks)] = points
        self.tasks += 1

    def chunk(self) -> int:
        """Points to a task: as many as take about :data:`CHUNK_S` of CPU (the median of the points
        finished on reused FMUs, so that a loaded machine does not change it; 1 before any), at most
        :data:`MAX_CHUNK`, and few enough that the points left still fill the window (the workers
        end together)."""
        if not self._steady:
            return 1
        median = sorted(self._steady)[len(self._steady) // 2]
        by_cpu = int(CHUNK_S / median) if median > 0 else MAX_CHUNK
        return max(1, min(by_cpu, MAX_CHUNK, len(self.todo) // self.window))

    def fill(self) -> None:
        """Submit up to the window; while there are suspects, one at a time with nothing else in flight."""
        if self.suspects:
            if not self.pending:
                point = self.suspects.popleft()
                self.alone.add(point.id)
                self.submit(point)
            return
        while self.todo and len(self.pending) < self.window:
            points = [self.todo.popleft() for _ in range(min(self.chunk(), len(self.todo)))]
            self._submit(points, [self.task_of(p) for p in points])

    def finished(self, wait: bool = True) -> list[Finished]:
        """(point, record) of the points finished since the last call, the window refilled; ``wait``:
        until a task finishes (if any is in flight), else only those finished already."""
        self.fill()
        if not self.pending:
            return []
        done = (self.backend.wait_any(list(self.pending)) if wait
                else [f for f in self.pending if f.done()])
        out: list[Finished] = []
        for future in done:
            points = self.pending.pop(future)
            try:
                records = self.backend.result(future)
            except WorkerLost as e:
                for point in points:
                    if point.id not in self.alone:
                        self.suspects.append(point)
                    else:
                        out.append((point, {"point_id": point.id, "status": FAILED,
                                            "error": f"the worker process died running this point alone: {e}"}))
                continue
            for point, record in zip(points, records):
                if record.get("reused") and record.get("point_cpu_s") is not None:
                    self._steady.append(record["point_cpu_s"])
                out.append((point, record))
        self.fill()
        return out
