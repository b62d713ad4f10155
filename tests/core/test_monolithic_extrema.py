"""max |H| of the monolithic reference is the signal's maximum: located extrema (simulate(extrema=True)).

Against a 0.1 ms sampling of the same solution: H_peak is never below the densely sampled maximum
and within 2e-4 of it
(the sampling's own miss at 55 Hz, (ωΔt)²/8, is about 1.5e-4), while the 10 ms samples miss the peaks.
"""

import numpy as np

from bogie_core.bogie import bogie_model
from bogie_core.irregularity import generated_track
from bogie_core.monolithic import simulate
from bogie_core.parameters import BogieParams, PhysicalDrive


def test_located_extrema_give_the_true_maximum_of_H():
    d = PhysicalDrive(h=0.1)
    model = bogie_model(BogieParams(), "flexible", d, d)
    track = generated_track("DB-high", 1, 60.0)
    v = 200 / 3.6
    coarse = simulate(model, v, 0.6, 0.01, track=track, rtol=1e-9, atol=1e-12, extrema=True)
    dense = simulate(model, v, 0.6, 1e-4, track=track, rtol=1e-9, atol=1e-12)
    sampled = np.abs(dense.H).max(axis=0)
    assert np.all(coarse.H_peak >= sampled * (1 - 1e-9))
    assert np.allclose(coarse.H_peak, sampled, rtol=2e-4)
    assert np.all(np.abs(coarse.H).max(axis=0) < coarse.H_peak * (1 - 1e-5))  # the 10 ms samples miss the peaks
