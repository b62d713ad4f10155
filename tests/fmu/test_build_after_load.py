"""Building a pythonfmu FMU in a process that has a pythonfmu FMU loaded.

A pythonfmu FMU loaded in an interpreter leaves its modules in the interpreter's one module cache,
and, if pythonfmu was not imported yet, puts the FMU's bundled pythonfmu (without the builder's
binaries) first on sys.path. A build in that interpreter then runs in a fresh one.
"""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile

import pytest
from fmpy import simulate_fmu

SCRIPT = """
import json, sys
from pathlib import Path
fmu, out, how = sys.argv[1], Path(sys.argv[2]), sys.argv[3]
if how == "master":  # the master's adapter unloads the FMU's pythonfmu copy at close; its own modules stay
    from bogie_cosim.cli import main
    scenario = Path(sys.argv[4])
    assert main(["run", str(scenario), "--fmu-dir", str(Path(fmu).parent), "--out", str(out.parent / "run"),
                 "--quiet", "--no-plots", "--set", "simulation.stop=0.02"]) == 0
else:
    from fmpy import simulate_fmu
    simulate_fmu(fmu, stop_time=0.01, output_interval=0.005, fmi_type="CoSimulation")
from pythonfmu.builder import FmuBuilder
shadowed = not FmuBuilder.has_binary()
from bogie_fmu_base.build import build_fmu
print(json.dumps({"shadowed": shadowed, "built": str(build_fmu(Path(fmu).stem, out))}))
"""


@pytest.mark.parametrize(("model", "how"), [("DriveUnit", "fmpy"), ("WheelRail", "master")])
def test_a_build_after_loading_a_pythonfmu_fmu_runs_in_a_fresh_process(fmu_dir, scenarios, tmp_path, model, how):
    """fmpy: the FMU's pythonfmu still shadows the installed one. master: the master's adapter took the FMU's
    pythonfmu out again at close, but the FMU's own modules (the same sources, so the same vendored names)
    stay cached, with classes of that copy's Fmi2Slave: a build in-process found no slave class."""
    fmu = str(fmu_dir / f"{model}.fmu")
    done = subprocess.run([sys.executable, "-c", SCRIPT, fmu, str(tmp_path / "out"), how,
                           str(scenarios / "config3_single_wheelset.toml")],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    answer = json.loads(done.stdout.strip().splitlines()[-1])
    assert answer["shadowed"] == (how == "fmpy"), "the case is not the one named"
    with zipfile.ZipFile(answer["built"]) as built:
        names = built.namelist()
    assert any(n.startswith("binaries/linux64/") and n.endswith(".so") for n in names), names
    kwargs = {"stop_time": 0.01, "output_interval": 0.005, "fmi_type": "CoSimulation"}
    result = simulate_fmu(answer["built"], **kwargs)
    assert result.tobytes() == simulate_fmu(fmu, **kwargs).tobytes()
