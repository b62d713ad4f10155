"""The critical-speed search's grid rates, computed in stacked chunks up to the first crossing, give the
bits of the plain search: every grid rate by :func:`max_real_part`, then Brent's method in the first
interval where the rate turns positive."""

import math

import numpy as np
from scipy.optimize import brentq

from bogie_core.bogie import bogie_model
from bogie_core.linear import GRID_CHUNK, CriticalSpeed, critical_speed, growth_rates, max_real_part, modes
from bogie_core.parameters import V_MIN, BogieParams, ModalDrive


def _plain_search(model, v_max: float, v_min: float = V_MIN, n_grid: int = 60) -> CriticalSpeed:
    """The reference: every grid speed's rate one matrix at a time, then the first upward crossing."""
    grid = np.linspace(v_min, v_max, n_grid)
    growth = [max_real_part(model, v) for v in grid]
    if growth[0] > 0:
        return CriticalSpeed(v_min, v_max, modes(model, v_min)[0])
    for i in range(1, n_grid):
        if growth[i - 1] <= 0 < growth[i]:
            vc = brentq(lambda v: max_real_part(model, v), grid[i - 1], grid[i], xtol=1e-6)
            return CriticalSpeed(vc, v_max, modes(model, vc)[0])
    return CriticalSpeed(None, v_max, None)


def _models():
    p = BogieParams()
    yield bogie_model(p, "none")
    yield bogie_model(p, "rigid")
    yield bogie_model(p, "flexible")
    for fy, xi in ((2.0, 0.05), (6.0, 0.2), (12.0, 0.5)):
        drive = ModalDrive(f_y=fy, xi_y=xi)
        yield bogie_model(p, "flexible", drive, drive)
    for lam in (0.05, 0.2, 0.4):
        yield bogie_model(p.with_(lambda_e=lam), "none")


def test_stacked_rates_have_the_bits_of_one_matrix_at_a_time():
    """growth_rates on a stack equals max_real_part speed by speed, bit for bit (one LAPACK call per matrix)."""
    speeds = np.linspace(V_MIN, 400 / 3.6, 37)
    for model in _models():
        stacked = growth_rates(model, speeds)
        single = np.array([max_real_part(model, v) for v in speeds])
        assert stacked.tobytes() == single.tobytes()


def test_chunked_search_gives_the_plain_search_bits():
    """Crossings in the first chunk, in later chunks, and none: the same speed and mode."""
    found, stable = 0, 0
    for v_max_kmh in (100.0, 200.0, 600.0):
        for model in _models():
            got, ref = critical_speed(model, v_max_kmh / 3.6), _plain_search(model, v_max_kmh / 3.6)
            assert got.speed == ref.speed  # exact: the same bracket and the same Brent iterations
            assert (got.mode is None) == (ref.mode is None)
            if ref.mode is None:
                stable += 1
            else:
                assert got.mode.eigenvalue == ref.mode.eigenvalue
                found += 1
    assert found > 0 and stable > 0


def test_crossing_on_every_position_of_a_chunk():
    """A grid that puts the crossing at each index across two chunks finds the plain search's bracket."""
    model = bogie_model(BogieParams(), "none")
    vc = critical_speed(model, 600 / 3.6).speed
    for k in range(1, 2 * GRID_CHUNK + 2):
        # grid from V_MIN with the crossing between points k-1 and k (n_grid = 3 k + 1)
        n_grid = 3 * k + 1
        step = (vc - V_MIN) / (k - 0.5)
        v_max = V_MIN + step * (n_grid - 1)
        got, ref = critical_speed(model, v_max, n_grid=n_grid), _plain_search(model, v_max, n_grid=n_grid)
        assert got.speed == ref.speed
        assert math.isclose(got.speed, vc, rel_tol=0, abs_tol=1e-5)


def test_unstable_at_the_lowest_speed():
    """A model unstable at v_min reports v_min, as the plain search does."""
    model = bogie_model(BogieParams(lambda_e=0.4), "none")
    vc = critical_speed(model, 600 / 3.6).speed
    got = critical_speed(model, 600 / 3.6, v_min=vc + 1.0)
    assert got.speed == vc + 1.0 == _plain_search(model, 600 / 3.6, v_min=vc + 1.0).speed
