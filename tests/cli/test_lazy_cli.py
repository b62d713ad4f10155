"""``bogie-cosim --help`` imports no heavy module: each command's module loads only when it runs
(the start-up time itself is a benchmark: bench/bench_cli_start.py)."""

import json
import subprocess
import sys

HEAVY = ("numpy", "scipy", "fmpy", "matplotlib", "pythonfmu", "bogie_core", "orchestrator.execution",
         "bogie_cosim.cli.run", "bogie_cosim.reproduce")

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
