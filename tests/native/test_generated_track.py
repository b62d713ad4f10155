"""A scenario with a generated irregularity runs on native FMUs through its track file.

The native WheelRail refuses ``irregularity``; loading a scenario for native
FMUs writes the same generated track to a file once (bogie_cosim.scenario.native_tracks)
and passes it as ``track_file``. Both kinds then see the same samples:

* on that file, native and pythonfmu FMUs give the same max |H| per axle within 1e-9 relative;
* the file carries the generator's shortest wavelength (``# wavelength_min_m``), so the
  WheelRail takes the same sub-steps on it as on the generated track (fmus/README.md,
  "Sub-steps"): native on the file equals the pythonfmu WheelRail generating the track
  itself within 1e-9 relative too. (Before, the file's shortest wavelength was twice its
  spacing, wavelength_min/5, and max |H| differed by up to 3.7e-4 relative.)
"""

from __future__ import annotations

import numpy as np

from bogie_core.track import read_track_csv
from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario
from bogie_cosim.scenario.native_tracks import is_native

OVERRIDES = ['track.irregularity="DB-high"', "track.seed=2", "simulation.stop=1.0", "parameters.delta=0.003"]
#: native or pythonfmu on the cache file against pythonfmu generating the track: the same samples and sub-steps
RTOL = 1e-9


def test_generated_irregularity_on_native_fmus_runs_on_its_track_file(scenarios, fmu_dir, native_dir, tmp_path,
                                                                      monkeypatch):
    monkeypatch.setenv("BOGIE_TRACK_CACHE", str(tmp_path / "cache"))
    assert is_native(native_dir) and not is_native(fmu_dir)
    nat = load_scenario(scenarios / "paper_bogie.toml", OVERRIDES, fmu_dir=native_dir)
    py = load_scenario(scenarios / "paper_bogie.toml", OVERRIDES, fmu_dir=fmu_dir)
    cache = nat.track["track_file"]
    assert nat.track["irregularity"] == "" and cache.startswith(str(tmp_path / "cache"))
    assert read_track_csv(cache).shortest_wavelength == py.track["wavelength_min_m"]
    assert py.track["irregularity"] == "DB-high" and py.track["track_file"] == ""
    on_file = load_scenario(scenarios / "paper_bogie.toml", [*OVERRIDES[2:], f'track.file="{cache}"'],
                            fmu_dir=fmu_dir)
    h = {}
    for kind, scen in (("native", nat), ("pythonfmu", py), ("pythonfmu-file", on_file)):
        _, summary, _ = run_scenario(scen, tmp_path / kind, progress=False)
        h[kind] = np.array(summary["max_abs_track_shift_force_kN"])
    assert np.all(h["native"] > 0)
    np.testing.assert_allclose(h["native"], h["pythonfmu-file"], rtol=RTOL, atol=0)
    np.testing.assert_allclose(h["native"], h["pythonfmu"], rtol=RTOL, atol=0)
