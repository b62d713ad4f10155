"""A worker forked while the pool starts has SIGINT and SIGTERM blocked until it has set its own
handlers, then unblocked: a stop that arrives while it starts waits for its handlers instead of
running the runner's (which printed "Exception ignored ... KeyboardInterrupt" from the worker)."""

from __future__ import annotations

import os
import signal

import pytest

from bogie_cosim.sweep.backends import START_METHOD, STOP_SIGNALS, LocalProcesses, stop_signals_blocked

pytestmark = pytest.mark.skipif(not hasattr(signal, "pthread_sigmask") or START_METHOD != "fork",
                                reason="POSIX signal masks, forked workers")


def blocked_now(_task) -> list[int]:
    """In the worker: the signals it blocks."""
    return sorted(int(s) for s in signal.pthread_sigmask(signal.SIG_BLOCK, []))


def test_a_process_forked_meanwhile_starts_with_them_blocked_and_this_one_is_restored():
    read, write = os.pipe()
    with stop_signals_blocked():
        pid = os.fork()
        if pid == 0:  # the child: report its mask and leave
            os.write(write, ",".join(str(int(s)) for s in signal.pthread_sigmask(signal.SIG_BLOCK, [])).encode())
            os._exit(0)
    os.close(write)
    os.waitpid(pid, 0)
    child = {int(s) for s in os.read(read, 1024).decode().split(",") if s}
    os.close(read)
    assert {int(s) for s in STOP_SIGNALS} <= child
    assert not STOP_SIGNALS & signal.pthread_sigmask(signal.SIG_BLOCK, [])


def test_a_worker_handles_them_once_started():
    backend = LocalProcesses(1, fn=blocked_now)
    try:
        blocked = backend.result(backend.submit(None))
    finally:
        backend.close()
    assert not {int(s) for s in STOP_SIGNALS} & set(blocked)
