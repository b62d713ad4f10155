"""Where sweep points run: local worker processes (the default) or a dask.distributed cluster.

Both backends offer the same small interface (``submit``, ``wait_any``,
``result``, ``close``) over futures, so the runner has one code path.

* :class:`LocalProcesses`: a ``concurrent.futures.ProcessPoolExecutor`` with
  forked processes (spawned where fork is not available). No scheduler, no ports,
  no dashboard: nothing to collide with on a shared machine, and the workers start
  with the runner's modules already imported.
* :class:`DaskCluster`: an existing scheduler (``tcp://host:8786``) or a
  ``LocalCluster`` (``local``, one thread per worker process); dask itself
  reschedules the tasks of a worker that died. The points run
  :func:`bogie_cosim.sweep.worker.run_point`, so workers need this package
  installed and the FMU and scenario paths (absolute) readable.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import gc
import logging
import multiprocessing
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, CancelledError, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from .worker import PointTask, preload, run_point

#: seconds to wait for the first dask worker
DASK_WORKER_TIMEOUT_S = 60.0
#: one BLAS thread per worker process: a point's matrices are small and the parallelism is across
#: points (two processes with a thread pool each oversubscribe the cores; dask's nanny sets the same)
#: How worker processes start: forked where the platform can (they inherit the runner's imported
#: modules, so numpy/scipy/fmpy are not imported again: about 1.3 s less start-up per sweep, see
#: docs/sweeps.md), else spawned.
START_METHOD = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
SINGLE_THREADED_BLAS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _frozen_at_exit() -> None:
    """At this process's exit (after the other exit handlers), move every object to the collector's
    permanent generation: the interpreter's final collection then skips the 40 000 or so objects of
    numpy, fmpy and this package, which made a sweep's exit after its last row 60-120 ms longer. The
    objects are freed as the modules are torn down, as before."""
    gc.freeze()


atexit.register(_frozen_at_exit)  # registered first, so it runs after the handlers registered later


class WorkerLost(RuntimeError):
    """The process running a point died (the point may be retried)."""


def run_chunk(fn: Callable[[PointTask], dict[str, Any]], tasks: list[PointTask]) -> list[dict[str, Any]]:
    """``fn`` of each task in turn, as one task of a backend (a chunk of short points: one round trip)."""
    return [fn(task) for task in tasks]


class LocalProcesses:
    """``workers`` local processes (:data:`START_METHOD`; each runs BLAS on one thread).

    ``fn`` is the task function (default :func:`run_point`; tests substitute one).
    """

    kind = "processes"

    def __init__(self, workers: int, fn: Callable[[PointTask], dict[str, Any]] = run_point) -> None:
        if workers < 1:
            raise ValueError(f"--workers = {workers}: expected at least 1")
        self.slots = workers
        self.description = f"{workers} local worker process{'es' if workers > 1 else ''}"
        self._fn = fn
        self._generation = 0
        self._pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        for key, value in SINGLE_THREADED_BLAS.items():  # inherited by the spawned workers (unless set)
            os.environ.setdefault(key, value)
        if START_METHOD == "fork":
            preload()
        return ProcessPoolExecutor(self.slots, mp_context=multiprocessing.get_context(START_METHOD),
                                   initializer=_init_worker, initargs=(os.getpid(),))

    def submit(self, task: PointTask) -> Any:
        with stop_signals_blocked():  # a submission may fork the workers
            future = self._pool.submit(self._fn, task)
        future.generation = self._generation
        return future

    def submit_chunk(self, tasks: list[PointTask]) -> Any:
        """One future for ``tasks`` run in turn by one worker; its result is their records' list."""
        with stop_signals_blocked():
            future = self._pool.submit(run_chunk, self._fn, tasks)
        future.generation = self._generation
        return future

    def wait_any(self, futures: list[Any]) -> set[Any]:
        return wait_futures(futures, return_when=FIRST_COMPLETED).done

    def result(self, future: Any) -> dict[str, Any]:
        """The point's record; :class:`WorkerLost` if its process died (the pool is then replaced once)."""
        try:
            return future.result()
        except (BrokenProcessPool, CancelledError) as e:
            if future.generation == self._generation:  # the first casualty of this pool replaces it
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = self._new_pool()
                self._generation += 1
            raise WorkerLost(f"a worker process died ({e or type(e).__name__})") from None

    def close(self, abort: bool = False) -> None:
        """Stop the workers; ``abort`` (Ctrl-C) terminates running points instead of waiting for them."""
        if abort:
            processes = getattr(self._pool, "_processes", None) or {}  # no public API before Python 3.14
            for proc in list(processes.values()):
                proc.terminate()
        self._pool.shutdown(wait=not abort, cancel_futures=True)
        manager = getattr(self._pool, "_executor_manager_thread", None) if abort else None
        if manager is not None:
            # the pool's manager thread closes its wake-up pipe when it ends; at the interpreter's exit,
            # concurrent.futures writes to the pipes of the threads still listed, and one closing just
            # then gave "Exception ignored ... Bad file descriptor" after the one-line error
            manager.join(timeout=5.0)


#: prctl option: the signal the kernel sends a process when its parent dies (Linux)
PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int) -> bool:
    """Ask the kernel for SIGTERM when the parent (the runner) dies, however it dies; True if it could.
    Called in the worker; if the runner died already, the worker exits at once."""
    armed = False
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) == 0
    if os.getppid() != parent_pid:  # the runner died before the request took effect
        _exit_now(signal.SIGTERM, None)
    # and a watchdog: a Python signal handler waits for the main thread's next bytecode, which a long
    # call can delay; this thread notices the runner's death on its own and exits the same way
    threading.Thread(target=_watch_parent, args=(parent_pid,), name="die-with-runner", daemon=True).start()
    return armed


def _watch_parent(parent_pid: int, period_s: float = 0.25) -> None:
    """Poll the parent every ``period_s`` s; once it is gone, exit as on SIGTERM (:func:`_exit_now`)."""
    while os.getppid() == parent_pid:
        time.sleep(period_s)
    _exit_now(signal.SIGTERM, None)


#: the signals that stop a worker: blocked while the pool forks, unblocked once the worker handles them
STOP_SIGNALS = {signal.SIGINT, signal.SIGTERM}


@contextlib.contextmanager
def stop_signals_blocked():
    """:data:`STOP_SIGNALS` held back in this thread meanwhile (delivered after): a worker forked then
    starts with them blocked, so one that arrives before the worker has set its own handlers
    (:func:`_init_worker`) waits for them instead of running the runner's (whose KeyboardInterrupt
    the worker printed as "Exception ignored ..." when the sweep stopped while it was starting)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    before = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, before)


def _exit_now(signum: int, frame: Any) -> None:
    """SIGTERM in a worker (its runner died, or stops it): remove the FMUs this process extracted and
    exit at once, without running more Python (the signal may arrive inside an FMU's step), so a worker
    never writes anything after its runner is gone."""
    from orchestrator.slave import remove_extracted

    remove_extracted()
    os._exit(128 + signum)


def _init_worker(parent_pid: int | None = None) -> None:
    """Workers leave Ctrl-C to the runner, which stops them (no traceback from every process), die
    with the runner (:func:`die_with_parent`), leave the FMUs a forked worker inherited to the runner
    (:func:`~bogie_cosim.sweep.worker.forget_inherited`), and run BLAS on one thread whatever the
    runner's BLAS was started with."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _exit_now)
    if hasattr(signal, "pthread_sigmask"):  # forked with them blocked (stop_signals_blocked)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)
    if parent_pid is not None:
        die_with_parent(parent_pid)
    from orchestrator import single_threaded_blas

    from .worker import forget_inherited, register_cleanup

    forget_inherited()
    register_cleanup()
    single_threaded_blas()


class DaskCluster:
    """A dask.distributed client: ``address`` of a running scheduler, or ``local`` for a LocalCluster."""

    kind = "dask"

    def __init__(self, address: str, workers: int) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:  # dask is the optional extra bogie-cosim[dask]
            raise OSError("--scheduler needs dask.distributed: pip install 'bogie-cosim[dask]'") from None

        logging.getLogger("distributed").setLevel(logging.ERROR)
        self.cluster = None
        if address == "local":
            if workers < 1:
                raise ValueError(f"--workers = {workers}: expected at least 1")
            # the scheduler's HTTP server takes a free port (":0"): 8787 may belong to another cluster
            self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                        dashboard_address=":0", silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
        else:
            self.client = Client(address, timeout="20s")
        try:
            self.client.wait_for_workers(1, timeout=DASK_WORKER_TIMEOUT_S)
        except TimeoutError:
            self.close()
            raise OSError(f"no dask worker joined {address} within {DASK_WORKER_TIMEOUT_S:g} s") from None
        self.slots = max(1, sum(self.client.nthreads().values()))
        self.address = self.client.scheduler.address
        where = "a local dask cluster" if self.cluster else f"dask scheduler {self.address}"
        self.description = f"{where} ({_count(len(self.client.nthreads()), 'worker')}, {_count(self.slots, 'thread')})"

    def submit(self, task: PointTask) -> Any:
        return self.client.submit(run_point, task, pure=False)

    def submit_chunk(self, tasks: list[PointTask]) -> Any:
        """One future for ``tasks`` run in turn by one worker; its result is their records' list."""
        return self.client.submit(run_chunk, run_point, tasks, pure=False)

    def wait_any(self, futures: list[Any]) -> set[Any]:
        from distributed import wait

        return wait(futures, return_when="FIRST_COMPLETED").done

    def result(self, future: Any) -> dict[str, Any]:
        try:
            return future.result()
        except Exception as e:  # KilledWorker, CancelledError, lost connection: the point is lost
            raise WorkerLost(f"{type(e).__name__}: {e}") from None

    def close(self, abort: bool = False) -> None:
        """Disconnect (the tasks of this client are released); stop the LocalCluster if we started it."""
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'s' if n != 1 else ''}"


Backend = LocalProcesses | DaskCluster


def make_backend(scheduler: str | None, workers: int) -> Backend:
    """Local processes without ``scheduler``; otherwise dask (``local`` or an address)."""
    if scheduler is None:
        return LocalProcesses(workers)
    return DaskCluster(scheduler, workers)
