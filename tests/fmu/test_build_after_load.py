"""Building a pythonfmu FMU in a process that has a pythonfmu FMU loaded.

A pythonfmu FMU loaded in an interpreter that has not imported pythonfmu yet puts the FMU's bundled
pythonfmu (without the builder's binaries) first on sys.path. A build in that interpreter then runs
in a fresh one, with the installed pythonfmu.
"""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile

from fmpy import simulate_fmu

SCRIPT = """
import json, sys
from pathlib import Path
from fmpy import simulate_fmu
fmu, out = sys.argv[1], Path(sys.argv[2])
simulate_fmu(fmu, stop_time=0.01, output_interval=0.005, fmi_type="CoSimulation")
from pythonfmu.builder import FmuBuilder
shadowed = not FmuBuilder.has_binary()
from bogie_fmu_base.build import build_fmu
print(json.dumps({"shadowed": shadowed, "built": str(build_fmu("DriveUnit", out))}))
"""


def test_a_build_after_loading_a_pythonfmu_fmu_runs_in_a_fresh_process(fmu_dir, tmp_path):
    done = subprocess.run([sys.executable, "-c", SCRIPT, str(fmu_dir / "DriveUnit.fmu"), str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    answer = json.loads(done.stdout.strip().splitlines()[-1])
    assert answer["shadowed"], "the loaded FMU did not shadow pythonfmu: the case is not exercised"
    with zipfile.ZipFile(answer["built"]) as fmu:
        names = fmu.namelist()
    assert any(n.startswith("binaries/linux64/") and n.endswith(".so") for n in names), names
    kwargs = {"stop_time": 0.01, "output_interval": 0.005, "fmi_type": "CoSimulation"}
    result = simulate_fmu(answer["built"], **kwargs)
    assert result.tobytes() == simulate_fmu(str(fmu_dir / "DriveUnit.fmu"), **kwargs).tobytes()
