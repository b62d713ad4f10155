"""examples/master_api.py runs as documented (docs/master.md) on the project's WheelRail FMU."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_the_master_api_example_runs(fmu_dir):
    out = subprocess.run([sys.executable, str(ROOT / "examples" / "master_api.py"), str(fmu_dir)],
                         capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("wheelset: 400 steps") and "max |y| = 1.000 mm" in lines[0]
    assert "first second equal to the file's run: True" in lines[1]
    settled = float(lines[1].split("from t = ")[1].split(" s")[0])
    assert 0 < settled < 1.0  # the released wheelset settles within the first second, before the speed step
