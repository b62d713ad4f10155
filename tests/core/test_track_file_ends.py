"""Track files that start off zero: the warning and the optional fade-in (track.fade_in_m; docs/track.md)."""

from __future__ import annotations

import numpy as np
import pytest

from bogie_core.irregularity import end_offset_warning, faded, track_from_parameters
from bogie_core.parameters import BogieParams
from bogie_core.track import track_csv_text
from bogie_core.units import WheelsetUnit

P = BogieParams()


@pytest.fixture
def offset_file(tmp_path):
    """A 200 m alignment of 2 mm amplitude, 20 m wavelength, starting at +2 mm (a step at s = 0)."""
    s = np.arange(0.0, 200.01, 0.1)
    path = tmp_path / "offset.csv"
    path.write_text(track_csv_text(s, 2e-3 * np.cos(2 * np.pi * s / 20.0)))
    return str(path)


def test_offset_is_warned_and_kept_by_default(offset_file):
    track = track_from_parameters(file=offset_file)
    assert track.y[0] == pytest.approx(2e-3)  # the default reads the file as it is
    warning = end_offset_warning(track)
    assert warning and "starts at +2 mm" in warning and "ends at +2 mm" in warning and "fade_in_m" in warning
    assert end_offset_warning(track, fade_in=10.0) is None


def test_fade_in_is_a_raised_cosine_at_both_ends(offset_file):
    track = track_from_parameters(file=offset_file, fade_in=10.0)
    assert track.y[0] == 0.0 and track.y[-1] == pytest.approx(0.0, abs=1e-18)
    s5 = round(5.0 / 0.1)
    assert track.y[s5] == pytest.approx(0.5 * 2e-3 * np.cos(2 * np.pi * 5.0 / 20.0), rel=1e-12)
    assert np.array_equal(track.y[100:-100], track_from_parameters(file=offset_file).y[100:-100])
    with pytest.raises(ValueError, match="track_fade_in_m"):
        faded(track, 150.0)


def test_the_step_at_the_start_is_an_impulse_that_the_fade_in_removes(offset_file):
    peaks = {}
    for fade in (0.0, 10.0):
        unit = WheelsetUnit(P, 0.0, track_from_parameters(file=offset_file, fade_in=fade))
        ports = [55.6] + [0.0] * 8
        unit.start(ports)
        at = unit.OUTPUTS.index
        peaks[fade] = max(max(abs(o[at("H_max")]), abs(o[at("H_min")]))
                          for o in (unit.step(ports, 5e-3) for _ in range(20)))  # 0.1 s, 5.6 m
    assert peaks[0.0] > 4e3  # kN-sized impulse on running onto the step
    assert peaks[10.0] < 0.5 * peaks[0.0]
