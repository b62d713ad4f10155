"""A scenario with a generated irregularity runs on native FMUs through its track file.

The native WheelRail refuses ``irregularity``; loading a scenario for native
FMUs writes the same generated track to a file once (bogie_cosim.scenario.native_tracks)
and passes it as ``track_file``. The run equals the pythonfmu run, whose
WheelRail generates the track itself: max |H| per axle within 1e-9 relative.
"""

from __future__ import annotations

import numpy as np

from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario
from bogie_cosim.scenario.native_tracks import is_native

OVERRIDES = ['track.irregularity="DB-high"', "track.seed=2", "simulation.stop=1.0", "parameters.delta=0.003"]


def test_generated_irregularity_on_native_fmus_equals_pythonfmu(scenarios, fmu_dir, native_dir, tmp_path,
                                                                monkeypatch):
    monkeypatch.setenv("BOGIE_TRACK_CACHE", str(tmp_path / "cache"))
    assert is_native(native_dir) and not is_native(fmu_dir)
    nat = load_scenario(scenarios / "paper_bogie.toml", OVERRIDES, fmu_dir=native_dir)
    py = load_scenario(scenarios / "paper_bogie.toml", OVERRIDES, fmu_dir=fmu_dir)
    assert nat.track["irregularity"] == "" and nat.track["track_file"].startswith(str(tmp_path / "cache"))
    assert py.track["irregularity"] == "DB-high" and py.track["track_file"] == ""
    h = {}
    for kind, scen in (("native", nat), ("pythonfmu", py)):
        _, summary, _ = run_scenario(scen, tmp_path / kind, progress=False)
        h[kind] = np.array(summary["max_abs_track_shift_force_kN"])
    assert np.all(h["native"] > 0)
    np.testing.assert_allclose(h["native"], h["pythonfmu"], rtol=1e-9, atol=0)
