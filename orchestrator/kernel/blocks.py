"""The fixed-step run in blocks of macro steps done by the compiled loop.

Between blocks, the same things happen as between macro steps of the Python loop: manipulators
write their inputs, observers see the signals after each step, progress is reported, a latched
interrupt ends the run. A block ends where a manipulator may write new values (its
``quiet_until``; before every step for one without it) unless it gives the values of the block's
ticks (``block_values``, as a ramp does: the compiled loop writes them before each step), at each
progress report, and after :data:`BLOCK_STEPS` steps, so an interrupt waits at most one block.
The implicit loop also stops before a step that needs new Jacobians or that a retry must take: the
Python step takes that one (with its observers, as in the Python loop) and the blocks go on after it.

Observers that take blocks (``takes_blocks``) get each block at once (``observe_block``); if any
does not, every observer sees every step in turn, in the Python loop's order.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from ..termination import end_time
from .binding import DO_STEP, DONE, GET, NONFINITE, KernelLoop, is_termination, outcome_error, record_termination
from .implicit_loop import REBUILD, REQUESTED, RETRY, ImplicitLoop

#: macro steps per call of the compiled loop at most
BLOCK_STEPS = 256


def _block_end(manipulators: Sequence, n: int, t_of: Callable[[int], float], skip: Sequence[bool] = ()) -> int | None:
    """The first tick after n at which a manipulator may write new values (None: none will); those
    marked in ``skip`` are left out."""
    ends = []
    for k, m in enumerate(manipulators):
        if k < len(skip) and skip[k]:
            continue
        quiet = getattr(m, "quiet_until", None)
        end = n + 1 if quiet is None else quiet(n, t_of)
        if end is not None:
            ends.append(end)
    return min(ends) if ends else None


def _tabled(manipulators: Sequence, indices: Sequence[Sequence[int]], n: int, end: int,
            t_of: Callable[[int], float]) -> tuple[list[bool], tuple[np.ndarray, np.ndarray] | None]:
    """Which manipulators give the values they write at ticks n .. end - 1 (``block_values``) and,
    for those, the loop's writes: (signal indices, values), in the manipulators' order. A manipulator
    that does not is left to end the block (:func:`_block_end`); none is tabled if one of them writes
    a signal that another, untabled one writes too (their order at each tick would be lost)."""
    tables = [getattr(m, "block_values", None) for m in manipulators]
    values = [None if f is None or not len(ix) else f(n, end, t_of) for f, ix in zip(tables, indices, strict=True)]
    tabled = [v is not None for v in values]
    if not any(tabled):
        return tabled, None
    mine = {i for ix, t in zip(indices, tabled, strict=True) if t for i in ix}
    if any(not t and mine.intersection(ix) for ix, t in zip(indices, tabled, strict=True)):
        return [False] * len(tabled), None
    at = np.array([i for ix, t in zip(indices, tabled, strict=True) if t for i in ix], dtype=np.int64)
    return tabled, (at, np.ascontiguousarray(np.hstack([v for v in values if v is not None])))


def observe(observers: Sequence, n_first: int, times: np.ndarray, rows: np.ndarray, live: np.ndarray | None) -> None:
    """Let ``observers`` see the signals ``rows`` after steps n_first.. (at ``times``, s); ``live``
    (the signal vector, equal to the last row) stands for the last row when given, as in the Python loop."""
    if all(getattr(o, "takes_blocks", False) for o in observers):
        for obs in observers:
            obs.observe_block(n_first, times, rows)
        return
    last = len(rows) - 1
    for j in range(len(rows)):
        row = live if live is not None and j == last else rows[j]
        t = float(times[j])
        for obs in observers:
            obs.observe(n_first + j, t, row)


def run_blocks(sim, loop: KernelLoop | ImplicitLoop, observers: Sequence, progress: Callable[[int, int], None] | None,
               every: int, latch) -> None:
    """Run ``sim`` (a :class:`~orchestrator.execution.Simulation` after initialisation and the
    observers' first point) from its tick ``sim._done`` to the stop time with ``loop``; ``sim._done``
    is the last tick observed. Raises what the Python loop raises (the master's error for a failed
    step, a LatchedInterrupt, what an observer raises)."""
    sys_ = sim.system
    t0, h, steps = sys_.start, sys_.step, sys_.steps
    signals = sim.signals
    rows = np.empty((min(BLOCK_STEPS, max(steps, 1)), signals.size))

    def t_of(m: int) -> float:
        return t0 + m * h

    n = sim._done
    kernel = isinstance(loop, KernelLoop)  # the implicit loop takes no writes: a tick per block while they change
    while n < steps:
        for m in sim.manipulators:
            m.before_step(n, t_of(n), signals)
        end = min(steps, n + len(rows))
        if progress is not None:
            end = min(end, (n // every + 1) * every)
        tabled, writes = _tabled(sim.manipulators, sim.layout.manipulated, n, end, t_of) if kernel else ([], None)
        quiet = _block_end(sim.manipulators, n, t_of, tabled)
        if quiet is not None and quiet < end:
            end = quiet
            if writes is not None:  # the tabled values of the shorter block
                writes = writes[0], np.ascontiguousarray(writes[1][:end - n])
        k = loop.run(t0, h, n, end - n, rows, **({} if writes is None else {"writes": writes}))
        outcome = loop.outcome
        _sync_times(loop, n, k, outcome, t_of)
        implicit = isinstance(loop, ImplicitLoop)
        if implicit and outcome.what == REQUESTED:  # the step that asked is done: it ends the run
            sim._terminations.extend(loop.requests())
            k -= 1
        if k:
            times = t0 + np.arange(n + 1, n + k + 1) * h
            observe(observers, n + 1, times, rows[:k], signals if outcome.what == DONE else None)
            sim._done = n = n + k
        if implicit and outcome.what == REQUESTED:
            observe(observers, n + 1, np.array([end_time(sim._terminations, t_of(n + 1))]), rows[k:k + 1],
                    sim.signals)
            sim._done = n + 1
            return
        if implicit and outcome.what in (REBUILD, RETRY):  # the Python step rebuilds the system or retries
            if _python_step(sim, loop, observers, rows, n, t_of):
                return
            n = sim._done
            if progress is not None and n % every == 0:
                progress(n, steps)
            latch.check()
            continue
        if not implicit and outcome.what != DONE and is_termination(loop.slaves[outcome.slave], outcome, t_of(n)):
            _finish_terminated_step(sim, loop, observers, rows, n, t_of)
            return
        if outcome.what != DONE:
            t = t_of(n)
            error = outcome_error(loop.slaves[outcome.slave], outcome, t, h)
            raise sim._non_finite(t) if error is None else error
        if progress is not None and n % every == 0:
            progress(n, steps)
        latch.check()


def _python_step(sim, loop: ImplicitLoop, observers: Sequence, rows: np.ndarray, n: int,
                 t_of: Callable[[int], float]) -> bool:
    """Step n by the implicit coupling's Python step (which rebuilds its system, or retries a
    discarded step in half steps), then as in the Python loop: the outputs finite, the step
    observed, ``sim._done`` n + 1. True if an instance asked to end the run (it ends here)."""
    t = t_of(n)
    loop.python_step(t, sim.system.step)
    if not np.isfinite(sim.signals[:loop.n_outputs]).all():
        raise sim._non_finite(t)
    t_next = end_time(sim._terminations, t_of(n + 1)) if sim._terminations else t_of(n + 1)
    rows[0] = sim.signals
    observe(observers, n + 1, np.array([t_next]), rows[:1], sim.signals)
    sim._done = n + 1
    return bool(sim._terminations)


def _finish_terminated_step(sim, loop: KernelLoop, observers: Sequence, rows: np.ndarray, n: int,
                            t_of: Callable[[int], float]) -> None:
    """Step n, in which a slave asked to terminate the simulation, taken to its end by the other
    slaves (as in the Python loop: every instance completes the step that asked), then observed at
    the end time of the requests; ``sim._done`` is n + 1 after it. Raises the error of a failure in
    the rest of the step, or of an FMI 3.0 early return."""
    t, h = t_of(n), sim.system.step
    outcome = loop.outcome
    while True:
        slave = loop.slaves[outcome.slave]
        early = record_termination(slave, outcome, t, h)
        if early is not None:
            raise early
        k = loop.run(t_of(0), h, n, 1, rows, resume=outcome.slave)
        outcome = loop.outcome
        if k or outcome.what == DONE or not is_termination(loop.slaves[outcome.slave], outcome, t):
            break
    _sync_times(loop, n, k, outcome, t_of)
    if outcome.what != DONE:
        error = outcome_error(loop.slaves[outcome.slave], outcome, t, h)
        raise sim._non_finite(t) if error is None else error
    t_end = end_time(sim._terminations, t_of(n + 1))
    observe(observers, n + 1, np.array([t_end]), rows[:1], sim.signals)
    sim._done = n + 1


def _sync_times(loop: KernelLoop | ImplicitLoop, n: int, k: int, outcome, t_of: Callable[[int], float]) -> None:
    """Each slave's ``time`` as its do_step leaves it in the Python loop: the start of the last
    step it took (in a failed step, the slaves before the failing one took it, and all of them if
    a Jacobi get or the finiteness check failed; in the implicit step, those whose doStep it called)."""
    if outcome.what == DONE or (isinstance(loop, ImplicitLoop) and outcome.what in (REBUILD, REQUESTED, RETRY)):
        if k:
            for s in loop.slaves:
                s.time = t_of(n + k - 1)
        return
    failed = n + k
    if isinstance(loop, ImplicitLoop):  # the instances whose doStep the failed step called
        for i, s in enumerate(loop.slaves):
            if outcome.what == NONFINITE or loop.stepped(i):
                s.time = t_of(failed)
            elif failed > 0:
                s.time = t_of(failed - 1)
        return
    all_stepped = outcome.what == NONFINITE or (not loop.gauss_seidel and outcome.function == GET)
    for i, s in enumerate(loop.slaves):
        if all_stepped or i < outcome.slave or (i == outcome.slave and outcome.function in (DO_STEP, GET)):
            s.time = t_of(failed)
        elif failed > 0:
            s.time = t_of(failed - 1)
