"""The compiled loop against the Python loop on mock slaves whose hot path is C (``mock_fmu.c``):
the same recorded values bit for bit, and the same error, step count and end point when a call
fails, an output is not finite, a manipulator acts or an interrupt arrives."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import numpy as np
import pytest

import orchestrator.kernel as kernel
from orchestrator.execution import SimulationFailed, SimulationInterrupted
from orchestrator.kernel import blocks
from orchestrator.kernel.binding import KernelLoop
from orchestrator.system import Connection, Instance, ScheduledChangeSpec, System

from .both_loops import assert_same_runs, run_mocks
from .c_mock import DO_STEP, EARLY, GET, SET, TERMINATE, CMock3Slave, CMockSlave

H, STEPS = 0.01, 600  # three blocks of the compiled loop and a part


@pytest.fixture
def calls(monkeypatch):
    """The (first step, steps) of every call of the compiled loop."""
    seen: list[tuple[int, int]] = []
    run = KernelLoop.run

    def counting(self, t0, h, n_first, n_steps, rows, resume=-1, writes=None):
        seen.append((n_first, n_steps))
        return run(self, t0, h, n_first, n_steps, rows, resume, writes)

    monkeypatch.setattr(KernelLoop, "run", counting)
    return seen


def _system(algorithm: str, manipulators=()) -> System:
    names = ("a", "b", "c")
    return System({n: Instance(n, Path(f"{n}.fmu")) for n in names},
                  [Connection(("a", "x"), ("b", "u")), Connection(("b", "x"), ("c", "u")),
                   Connection(("c", "x"), ("a", "u"), chain=False)],
                  step=H, stop=STEPS * H, algorithm=algorithm, order=list(names), manipulators=list(manipulators))


def _run(lib, algorithm: str, compiled: bool, fail: dict | None = None, nan: dict | None = None,
         manipulators=(), progress=None, fmi3: bool = False):
    """(recorder, range observer, result or the exception, each instance's time, the slaves) of one run."""
    return run_mocks(CMock3Slave if fmi3 else CMockSlave, lib, _system(algorithm, manipulators), compiled, fail, nan,
                     progress)


def _same(lib, algorithm: str, **kw):
    """Run with the compiled and the Python loop; assert the same records and outcome; return both."""
    fast = _run(lib, algorithm, True, **kw)
    slow = _run(lib, algorithm, False, **kw)
    assert_same_runs(fast, slow)  # with each instance's time as its last doStep left it
    return fast, slow


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_a_full_run_equals_the_python_loop_bit_for_bit(mock_lib, calls, algorithm):
    fast, _ = _same(mock_lib, algorithm)
    assert calls and sum(k for _, k in calls) == STEPS  # the compiled loop did every step
    x = fast[0]["c.x"]
    assert x[-1] > STEPS * H  # x grows by at least h per step: it was stepped, not left at zero
    assert fast[2].steps_done == STEPS


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("where,function,status", [("a", SET, 3), ("b", DO_STEP, 3), ("c", GET, 4),
                                                   ("b", DO_STEP, 2), ("a", DO_STEP, 4)])
def test_a_failing_call_ends_both_loops_alike(mock_lib, calls, algorithm, where, function, status):
    fast, _ = _same(mock_lib, algorithm, fail={where: (300, function, status)})
    error = fast[2]
    assert isinstance(error, SimulationFailed) and calls
    assert error.result.steps_done == 300 and error.error.status == status
    assert error.error.function == ("fmi2SetReal", "fmi2DoStep", "fmi2GetReal")[function]
    assert error.error.instance == where and error.result.error["time_s"] == pytest.approx(300 * H)


def test_a_warning_status_does_not_stop_the_run(mock_lib, calls):
    fast, _ = _same(mock_lib, "gauss-seidel", fail={"b": (10, DO_STEP, 1)})
    assert fast[2].steps_done == STEPS and calls


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
def test_a_non_finite_output_ends_both_loops_alike(mock_lib, calls, algorithm):
    fast, _ = _same(mock_lib, algorithm, nan={"b": 411})
    error = fast[2]
    assert isinstance(error, SimulationFailed) and calls
    assert "b.x" not in str(error) and "output x = nan" in str(error) and error.result.steps_done == 411


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("kind,duration", [("step", 0.0), ("ramp", 0.5), ("ramp", 3.5)])
def test_a_manipulator_splits_the_block_where_it_acts(mock_lib, calls, algorithm, kind, duration):
    """A step or a ramp starts a block at its first tick; a ramp's values are then written by the
    compiled loop before each step (block_values), so it splits no block while it ramps: the records
    equal the Python loop's, which writes them before each step, bit for bit."""
    # a's input u is fed by c.x; the manipulated input is der(u) of a (its connection has no chain)
    change = ScheduledChangeSpec(kind, "a.der(u)", 2.0, duration, 0.0, 3.0)
    fast, _ = _same(mock_lib, algorithm, manipulators=[change])
    starts = [n for n, _ in calls]
    assert 200 in starts  # a block starts at the tick of t = 2.0 s
    assert len(calls) <= STEPS // blocks.BLOCK_STEPS + 3  # and only there
    assert fast[2].steps_done == STEPS
    x = fast[0]["c.x"]
    if kind == "ramp":  # the ramp moved the signals (not only the step's final value at its end)
        ramp_only = _run(mock_lib, algorithm, True, manipulators=[ScheduledChangeSpec("step", "a.der(u)", 2.0, 0.0,
                                                                                        0.0, 3.0)])[0]["c.x"]
        assert not np.array_equal(x, ramp_only)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("fail,nan", [({"b": (230, DO_STEP, 3)}, None), ({"a": (230, SET, 3)}, None),
                                      (None, {"b": 231})])
def test_a_failure_while_a_ramp_acts_ends_both_loops_alike(mock_lib, calls, algorithm, fail, nan):
    """A failing call or a non-finite output in the middle of a ramp's block: the same records, error
    and step count as the Python loop (whose manipulator wrote the same values before each step)."""
    change = ScheduledChangeSpec("ramp", "a.der(u)", 2.0, 1.0, 0.0, 3.0)
    fast, _ = _same(mock_lib, algorithm, fail=fail, nan=nan, manipulators=[change])
    assert isinstance(fast[2], SimulationFailed) and fast[2].result.steps_done in (230, 231)
    assert len(calls) <= 4  # the ramp ran in the block that failed


def test_a_ramp_and_a_step_on_the_same_input_keep_their_order(mock_lib, calls):
    """Two manipulators of one input, the second a step that ends within the ramp: the Python loop
    lets the later one win at each tick, and so does the compiled one (the ramp is not tabled then)."""
    ramp = ScheduledChangeSpec("ramp", "a.der(u)", 2.0, 2.0, 0.0, 3.0)
    step = ScheduledChangeSpec("step", "a.der(u)", 2.5, 0.0, 0.0, -1.0)
    fast, _ = _same(mock_lib, "gauss-seidel", manipulators=[ramp, step])
    assert fast[2].steps_done == STEPS


def test_an_interrupt_ends_both_loops_at_the_same_step(mock_lib, calls):
    def interrupt(done, total):
        if done >= 250:
            os.kill(os.getpid(), signal.SIGINT)

    fast, _ = _same(mock_lib, "gauss-seidel", progress=interrupt)
    assert isinstance(fast[2], SimulationInterrupted) and calls
    assert fast[2].result.steps_done == 252  # the first progress report at or after 250 steps of 600


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("what,function,status", [(None, 0, 0), ("b", DO_STEP, 3), ("c", TERMINATE, 0),
                                                  ("a", EARLY, 0), ("c", GET, 4)])
def test_fmi3_statuses_a_terminate_request_and_an_early_return_end_both_loops_alike(mock_lib, calls, algorithm,
                                                                                   what, function, status):
    fail = {what: (123, function, status)} if what else {}
    fast, _ = _same(mock_lib, algorithm, fail=fail, fmi3=True)
    assert calls
    if what is None:
        assert fast[2].steps_done == STEPS
        return
    if function == TERMINATE:  # the run ends normally after the step that asked
        assert fast[2].status == "ok" and fast[2].steps_done == 124
        assert any("c asked to terminate" in n for n in fast[2].master_notes)
        return
    error = fast[2]
    assert isinstance(error, SimulationFailed) and error.result.steps_done == 123
    assert error.error.function == ("fmi3SetFloat64", "fmi3DoStep", "fmi3GetFloat64", "fmi3DoStep",
                                    "fmi3DoStep")[function]
    assert ("returned early" in str(error)) == (function == EARLY)


@pytest.mark.parametrize("algorithm", ["jacobi", "gauss-seidel"])
@pytest.mark.parametrize("asking", [["b"], ["a", "c"]], ids=["one", "two"])
def test_an_fmi2_terminate_request_ends_both_loops_normally_after_the_step(mock_lib, calls, algorithm, asking):
    """fmi2Discard with fmi2Terminated true: every instance completes the step that asked (the
    compiled loop resumes it after the asking instance), its sample is kept, the run ends ok."""
    fast, _ = _same(mock_lib, algorithm, fail={n: (123, TERMINATE, 0) for n in asking})
    assert calls and fast[2].status == "ok" and fast[2].steps_done == 124
    assert len(fast[0].time) == 125 and fast[0].time[-1] == pytest.approx(124 * H)
    assert all(fast[0][f"{n}.steps"][-1] == 124 for n in ("a", "b", "c"))  # every instance took step 123
    assert sum("asked to terminate" in n for n in fast[2].master_notes) == len(asking)


def test_without_a_compiler_the_python_loop_runs_with_one_note(mock_lib, calls, monkeypatch):
    monkeypatch.setenv("CC", "no-such-compiler")
    monkeypatch.setattr(kernel, "_LIB", [])  # decided anew in this process
    slow = _run(mock_lib, "gauss-seidel", False)
    with pytest.warns(kernel.KernelFallback, match="CC=no-such-compiler is not a program on the PATH") as caught:
        fast = _run(mock_lib, "gauss-seidel", True)
        again = _run(mock_lib, "gauss-seidel", True)
    assert len([w for w in caught if issubclass(w.category, kernel.KernelFallback)]) == 1  # once per process
    assert not calls  # the Python loop stepped both runs
    assert fast[2].master_notes == [str(caught[0].message)] and again[2].master_notes == []
    assert fast[0].values.tolist() == slow[0].values.tolist() == again[0].values.tolist()
