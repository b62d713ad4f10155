"""Before the workers fork, the runner moves the objects of its imported modules out of the garbage
collector's generations (gc.freeze): the workers inherit them frozen, and neither their collections
nor the runner's final one at exit traverse them."""

from __future__ import annotations

import gc

import pytest

from bogie_cosim.sweep.backends import START_METHOD, LocalProcesses

pytestmark = pytest.mark.skipif(START_METHOD != "fork", reason="only forked workers inherit the frozen objects")


def frozen_here(_task) -> dict:
    """In the worker: how many objects it inherited frozen, and how many a full collection traverses."""
    return {"frozen": gc.get_freeze_count(), "tracked": len(gc.get_objects())}


def test_the_modules_objects_are_frozen_in_the_runner_and_its_workers():
    gc.unfreeze()
    tracked = len(gc.get_objects())
    backend = LocalProcesses(1, fn=frozen_here)
    try:
        assert gc.get_freeze_count() >= tracked // 2  # at least half of what was tracked before
        seen = backend.result(backend.submit(None))
    finally:
        backend.close()
        gc.unfreeze()  # this test process collects as before
    assert seen["frozen"] >= tracked // 2
    assert seen["tracked"] < tracked // 2  # what the worker's collections still traverse
