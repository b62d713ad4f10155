"""``[track] fade_in_m`` and the warning on a track file that starts off zero (docs/track.md §3)."""

from __future__ import annotations

import numpy as np
import pytest

from bogie_core.track import track_csv_text
from bogie_cosim.scenario import load_scenario
from orchestrator.errors import ConfigError


def scenario(tmp_path, scenarios, track: str) -> str:
    s = np.arange(0.0, 100.01, 0.1)
    (tmp_path / "t.csv").write_text(track_csv_text(s, 1e-3 + 1e-3 * np.sin(2 * np.pi * s / 15.0)))
    path = tmp_path / "s.toml"
    path.write_text(f'include = "{(scenarios / "paper_bogie.toml").as_posix()}"\n[track]\nfile = "t.csv"\n{track}\n')
    return path


def test_offset_file_is_warned_and_not_faded_by_default(tmp_path, scenarios, fmu_dir, capsys):
    sc = load_scenario(scenario(tmp_path, scenarios, ""), fmu_dir=fmu_dir)
    assert sc.system.shared_parameters["track_fade_in_m"] == 0.0
    assert any("starts at +1 mm" in n and "fade_in_m" in n for n in sc.notes)
    assert "warning: track.file t.csv" in capsys.readouterr().err


def test_fade_in_is_passed_on_and_silences_the_warning(tmp_path, scenarios, fmu_dir, capsys):
    sc = load_scenario(scenario(tmp_path, scenarios, "fade_in_m = 10.0"), fmu_dir=fmu_dir)
    assert sc.system.shared_parameters["track_fade_in_m"] == 10.0
    assert not sc.notes and not capsys.readouterr().err


def test_a_fade_in_longer_than_half_the_file_is_refused(tmp_path, scenarios, fmu_dir):
    with pytest.raises(ConfigError, match=r"track\.fade_in_m"):
        load_scenario(scenario(tmp_path, scenarios, "fade_in_m = 60.0"), fmu_dir=fmu_dir)
