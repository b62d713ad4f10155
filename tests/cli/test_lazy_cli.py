"""``bogie-cosim --help`` imports no heavy module: each command's module loads only when it runs
(the start-up time itself is a benchmark: bench/bench_cli_start.py)."""

import json
import subprocess
import sys

HEAVY = ("numpy", "scipy", "fmpy", "matplotlib", "pythonfmu", "bogie_core", "orchestrator.execution",
         "bogie_cosim.cli.run", "bogie_cosim.reproduce", "importlib.metadata")

PROBE = """
import contextlib, io, json, sys
from bogie_cosim.cli import main
with contextlib.redirect_stdout(io.StringIO()) as out, contextlib.suppress(SystemExit):
    main(sys.argv[1:])
print(json.dumps({"help": out.getvalue(), "modules": sorted(sys.modules)}))
"""


def _probe(*argv: str) -> dict:
    proc = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True, check=True)
    return json.loads(proc.stdout)


def test_top_level_help_lists_every_command_without_importing_them():
    from bogie_cosim.cli.commands import COMMANDS

    seen = _probe("--help")
    assert all(name in seen["help"] for name in COMMANDS)
    loaded = [m for m in seen["modules"] if m.split(".")[0] in HEAVY or m in HEAVY]
    assert not loaded, f"--help imported {loaded}"


def test_a_command_imports_its_own_module_only():
    seen = _probe("build", "--help")
    assert "--out" in seen["help"]
    assert "bogie_cosim.cli.build" in seen["modules"]
    assert not {"bogie_cosim.cli.run", "bogie_cosim.cli.loco", "matplotlib"} & set(seen["modules"])


def test_reproduce_lists_its_stages_without_importing_them():
    """The parser of ``reproduce`` names every stage from the table alone: no stage module, no numpy."""
    from bogie_cosim.reproduce.stages import STAGES

    seen = _probe("reproduce", "--help")
    listed = "".join(seen["help"].split())  # the help wraps the list, also at hyphens
    assert all(f"{name}," in listed or f"{name};" in listed for name in STAGES)
    stage_modules = {f"bogie_cosim.reproduce.{m}" for m in ("cosim", "drive", "linear", "run_stages")}
    loaded = [m for m in seen["modules"] if m.split(".")[0] in {"numpy", "scipy", "matplotlib", "fmpy", "bogie_core"}
              or m in stage_modules]
    assert not loaded, f"reproduce --help imported {loaded}"


NO_SCIPY = """
import json, sys
import numpy as np
import bogie_cosim.reproduce.cosim, bogie_cosim.reproduce.drive, bogie_cosim.reproduce.linear
from bogie_core.assessment import cross_phase, sliding_amplitude
from bogie_core.bogie import bogie_model
from bogie_core.linear import critical_speed
from bogie_cosim.analysis.rank_correlation import spearman
t = np.arange(2000) * 0.01
cs = critical_speed(bogie_model(), 600 / 3.6)
f, phase = cross_phase(0.01, np.sin(6 * t), np.cos(6 * t), (0.5, 2.0))
sliding_amplitude(np.sin(6 * t), 50)
spearman([1.0, 2.0, 3.0], [3.0, 1.0, 2.0])
print(json.dumps({"v": cs.speed, "scipy": sorted(m for m in sys.modules if m.split(".")[0] == "scipy")}))
"""


def test_the_stage_modules_and_their_common_numerics_need_no_scipy():
    """A stage process imports the stage modules, and the linear critical speed, the cross phase, the
    oscillation amplitude and the rank correlation run, without scipy (each import costs it most of a
    second)."""
    proc = subprocess.run([sys.executable, "-c", NO_SCIPY], capture_output=True, text=True, check=True)
    seen = json.loads(proc.stdout)
    assert seen["v"] is not None and seen["v"] > 0
    assert seen["scipy"] == []


PRELOAD = """
import json, sys
from bogie_cosim.reproduce.stages import preload
preload(["fig2", "s4-h"])
print(json.dumps(sorted(m for m in sys.modules if m.startswith("bogie_cosim.reproduce."))))
"""


def test_preload_imports_the_modules_of_the_chosen_stages_only():
    """The process that forks the stage workers imports the modules of the stages it will run, once for
    both workers; fig2 and s4-h are in linear and drive, none in cosim."""
    proc = subprocess.run([sys.executable, "-c", PRELOAD], capture_output=True, text=True, check=True)
    loaded = set(json.loads(proc.stdout))
    assert {"bogie_cosim.reproduce.linear", "bogie_cosim.reproduce.drive"} <= loaded
    assert "bogie_cosim.reproduce.cosim" not in loaded
