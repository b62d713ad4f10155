"""At the exit of a process that ran sweeps, every object is moved to the collector's permanent
generation once the other exit handlers have run, so that the interpreter's final collection skips
them; before, nothing is frozen (the process collects as usual)."""

from __future__ import annotations

import json
import subprocess
import sys

PROBE = """
import atexit, gc, json, sys
atexit.register(lambda: print(json.dumps({"at_exit": gc.get_freeze_count()})))  # runs after the sweep's
import bogie_cosim.sweep.backends
print(json.dumps({"running": gc.get_freeze_count(), "tracked": len(gc.get_objects())}))
"""


def test_the_objects_are_frozen_at_exit_only():
    done = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True, timeout=120)
    running, at_exit = (json.loads(line) for line in done.stdout.splitlines())
    assert running["running"] == 0
    assert at_exit["at_exit"] >= running["tracked"] // 2
