"""`loco-verify` (a 15-instance co-simulation of 10-30 s) shows it is alive off a terminal; --quiet silences it."""

from __future__ import annotations

import time
from types import SimpleNamespace

import pytest

from bogie_cosim.cli import main


@pytest.mark.parametrize("quiet", [False, True])
def test_loco_verify_heartbeat(quiet, scenarios, fmu_dir, monkeypatch, capsys):
    monkeypatch.setenv("BOGIE_COSIM_HEARTBEAT_S", "0.05")
    mode = SimpleNamespace(eigenvalue=complex(-0.5, 11.0), frequency_hz=1.8, label="bogie hunting")

    def slow_decay_rate(scenario):  # the co-simulation, without its cost
        time.sleep(0.4)
        return -0.5, mode

    monkeypatch.setattr("bogie_cosim.cli.loco.decay_rate", slow_decay_rate)
    monkeypatch.setattr("bogie_cosim.cli.loco.locomotive_of_scenario", lambda scenario: None)
    monkeypatch.setattr("bogie_cosim.cli.loco.critical_speed", lambda model, v_max: SimpleNamespace(speed_kmh=None))
    code = main(["loco-verify", str(scenarios / "locomotive2.toml"), "--fmu-dir", str(fmu_dir),
                 *(["--quiet"] if quiet else [])])
    err = capsys.readouterr().err
    assert code == 0, err
    assert ("loco-verify: 0/1 runs" in err) != quiet, err
