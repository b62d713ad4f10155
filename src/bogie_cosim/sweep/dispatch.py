"""Sweep points in flight on a backend: a window of submissions, the finished points as they come,
and the points lost with a worker process run again one at a time.

A point whose worker process died is a *suspect*: it runs again alone (nothing else in flight), so
a point that kills its worker is identified and only it fails; the others lost with it run again
and give their rows.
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


class Dispatch:
    """Keeps up to ``window`` points of ``todo`` submitted to ``backend`` (``task_of`` makes a point's
    task) and hands back each point's record once, in completion order."""

    def __init__(self, backend: Backend, task_of: Callable[[Point], PointTask], todo: deque[Point],
                 window: int) -> None:
        self.backend, self.task_of, self.todo, self.window = backend, task_of, todo, window
        self.pending: dict[Any, Point] = {}
        self.suspects: deque[Point] = deque()
        self.alone: set[str] = set()  # ids of suspects that ran (or run) alone

    @property
    def busy(self) -> bool:
        """Points remain to be computed or collected."""
        return bool(self.todo or self.pending or self.suspects)

    def running(self, point: Point) -> bool:
        """``point`` is submitted and not yet collected."""
        return any(p.id == point.id for p in self.pending.values())

    def submit(self, point: Point, task: PointTask | None = None) -> None:
        """Submit ``point`` now (``task``: another task than ``task_of`` makes, e.g. with the probe)."""
        self.pending[self.backend.submit(task or self.task_of(point))] = point

    def fill(self) -> None:
        """Submit up to the window; while there are suspects, one at a time with nothing else in flight."""
        if self.suspects:
            if not self.pending:
                point = self.suspects.popleft()
                self.alone.add(point.id)
                self.submit(point)
            return
        while self.todo and len(self.pending) < self.window:
            self.submit(self.todo.popleft())

    def finished(self, wait: bool = True) -> list[Finished]:
        """(point, record) of the points finished since the last call, the window refilled; ``wait``:
        until one finishes (if any is in flight), else only those finished already."""
        self.fill()
        if not self.pending:
            return []
        done = (self.backend.wait_any(list(self.pending)) if wait
                else [f for f in self.pending if f.done()])
        out: list[Finished] = []
        for future in done:
            point = self.pending.pop(future)
            try:
                record = self.backend.result(future)
            except WorkerLost as e:
                if point.id not in self.alone:
                    self.suspects.append(point)
                    continue
                record = {"point_id": point.id, "status": FAILED,
                          "error": f"the worker process died running this point alone: {e}"}
            out.append((point, record))
        self.fill()
        return out
