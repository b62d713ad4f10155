"""A speed ramp through the master (manipulator on every WheelRail input v) against the
monolithic model with the speed held over each macro step, as the master holds it.

The time history of H per axle agrees within 0.5 % of its maximum (measured 0.15 %) on
DB-high track, so the wheel-rail units follow a changing v (step matrices interpolated
in 1/v, s = x + Σ v_n h) and the manipulated input starts at the scenario's speed."""

import numpy as np

from bogie_core.bogie import bogie_model
from bogie_core.irregularity import generated_track
from bogie_core.monolithic import simulate
from bogie_core.parameters import BogieParams, ModalDrive
from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario


def test_ramp_matches_monolithic(tmp_path, scenarios, fmu_dir):
    path = tmp_path / "ramp.toml"
    path.write_text(f'include = "{scenarios / "paper_bogie.toml"}"\n[simulation]\nstop = 2.0\n'
                    "[speed]\nfrom_kmh = 200.0\nto_kmh = 150.0\nstart_s = 0.2\nduration_s = 1.5\n"
                    '[track]\nirregularity = "DB-high"\nseed = 3\n')
    scen = load_scenario(path, fmu_dir=fmu_dir)
    _, summary, mem = run_scenario(scen, None, progress=False, memory=True)
    track = generated_track("DB-high", 3, scen.system.shared_parameters["track_length_m"])
    model = bogie_model(BogieParams(), "flexible", ModalDrive(3.0, 0.3))

    def v(t):
        a = min(max((t - 0.2) / 1.5, 0.0), 1.0)
        return (200.0 + (150.0 - 200.0) * a) / 3.6

    ref = simulate(model, v(0), 2.0, 0.005, q0={"wheelset_front.y": 1e-3}, track=track, speed=v,
                   speed_hold=0.005, rtol=1e-8, atol=1e-11)
    t = mem.time
    for k, ws in enumerate(("wheelset_front", "wheelset_rear")):
        H_ref = np.interp(t, ref.t, ref.H[:, k])
        err = np.abs(mem[f"{ws}.H"] - H_ref).max() / np.abs(H_ref).max()
        assert err < 0.005, (ws, err)  # measured 0.15 %
    assert summary["status"] == "ok"
