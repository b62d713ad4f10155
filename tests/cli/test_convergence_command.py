"""`convergence` with a step too large for the coupling: that step is a row marked failed, not the end of the command.

With its defaults (steps up to 20 ms) the Jacobi run at 180 km/h goes unstable at 20 ms; the command
stopped there with exit 1 and wrote nothing.
"""

from __future__ import annotations

import csv

from bogie_cosim.cli import main


def test_an_unstable_step_is_a_failed_row(tmp_path, scenarios, fmu_dir, capsys):
    out = tmp_path / "conv"
    code = main(["convergence", str(scenarios / "paper_bogie.toml"), "--speeds-kmh", "180", "--steps", "0.005", "0.02",
                 "--fmu-dir", str(fmu_dir), "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    rows = list(csv.DictReader((out / "convergence.csv").read_text().splitlines()))
    assert len(rows) == 4  # 2 algorithms x 2 steps
    ok = [r for r in rows if r["status"] == "ok"]
    failed = [r for r in rows if r["status"] != "ok"]
    assert {r["step_s"] for r in ok} >= {"0.005"} and failed, rows
    assert all(r["status"].startswith("failed: ") and r["decay_rate_error_1_per_s"] == "" for r in failed)
    assert all(abs(float(r["decay_rate_error_1_per_s"])) < 0.05 for r in ok if r["step_s"] == "0.005")
    assert (out / "convergence.png").is_file()
