"""The co-simulation on irregular track against the monolithic reference (docs/model.md §3, §9).

Acceptance: with the same track file, the co-simulated max |H| per axle (of the signal:
the in-step extremes) matches the monolithic reference (DOP853, rtol 1e-8, sampled every
0.25 ms) within 2 % for a run at 200 km/h on DB-high,
for the no-drive, f_y = 2 Hz and f_y = 3 Hz configurations (ξ_y = 0.3). The slow test
runs the 10 s of the acceptance (docs/model.md parameters; flange contact on the front axle
after 7.4 s). The default suite runs 1.5 s with the flange clearance reduced to 3 mm, so
that the short run, too, goes through flange contacts in every configuration.
"""

import json

import numpy as np
import pytest

from bogie_core.bogie import bogie_model
from bogie_core.irregularity import generated_track
from bogie_core.monolithic import simulate
from bogie_core.parameters import BogieParams, ModalDrive
from bogie_core.track import read_track_csv, track_csv_text
from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario

V = 200 / 3.6
CONFIGS = {"no-drive": None, "f_y=2Hz": 2.0, "f_y=3Hz": 3.0}


def scenario_file(tmp_path, scenarios, f_y, stop, delta):
    system = "bogie_no_drive.toml" if f_y is None else "bogie.toml"
    lines = [f'include = "{scenarios / "systems" / system}"', 'name = "track_check"',
             "[simulation]", f"stop = {stop}", "[speed]", "kmh = 200.0",
             "[track]", 'file = "track.csv"', "[parameters]", f"delta = {delta}"]
    if f_y is not None:
        for d in ("drive_front", "drive_rear"):
            lines += [f"[instances.{d}.parameters]", f"f_y = {f_y}", "xi_y = 0.3"]
    path = tmp_path / "scenario.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def write_track(tmp_path):
    tr = generated_track("DB-high", 1, 620.0)
    (tmp_path / "track.csv").write_text(track_csv_text(tr.s, tr.y))
    return tmp_path / "track.csv"


DELTA = BogieParams().delta
#: Output interval of the monolithic reference, s.
REF_SAMPLE = 2.5e-4


def compare(tmp_path, scenarios, fmu_dir, f_y, stop, delta=DELTA):
    track = read_track_csv(str(write_track(tmp_path)))
    scen = load_scenario(scenario_file(tmp_path, scenarios, f_y, stop, delta), fmu_dir=fmu_dir)
    assert scen.track["track_file"] == str((tmp_path / "track.csv").resolve())
    _, summary, _ = run_scenario(scen, tmp_path / "out", progress=False)
    model = bogie_model(BogieParams(delta=delta), "none" if f_y is None else "flexible", ModalDrive(f_y or 3.0, 0.3))
    # the reference sampled at 0.25 ms: the peaks of H (about 10 ms wide), not its samples at the macro step
    ref = simulate(model, V, stop, REF_SAMPLE, track=track, rtol=1e-8, atol=1e-11)
    mono = np.abs(ref.H).max(axis=0) / 1e3
    cosim = np.array(summary["max_abs_track_shift_force_kN"])
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["status"] == "ok"
    return cosim, mono, ref


@pytest.mark.parametrize("config", list(CONFIGS))
def test_max_track_shift_force_matches_monolithic_short(tmp_path, scenarios, fmu_dir, config):
    cosim, mono, ref = compare(tmp_path, scenarios, fmu_dir, CONFIGS[config], 1.5, delta=0.003)
    assert np.abs(ref.F_flange).max() > 0  # the run includes flange contact
    assert cosim == pytest.approx(mono, rel=0.02)


@pytest.mark.slow
@pytest.mark.parametrize("config", list(CONFIGS))
def test_max_track_shift_force_matches_monolithic_10s(tmp_path, scenarios, fmu_dir, config):
    cosim, mono, _ = compare(tmp_path, scenarios, fmu_dir, CONFIGS[config], 10.0)
    print(f"{config}: co-simulation {cosim} kN, monolithic {mono} kN")
    assert cosim == pytest.approx(mono, rel=0.02)
