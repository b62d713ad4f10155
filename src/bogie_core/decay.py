"""Growth or decay rate of a mode from a time response (1/s; positive = growing).

Two estimators: the modal projection onto the left eigenvector of the mode
(isolates one mode exactly when the full state is known) and the envelope fit
(model-free: the log of successive peak amplitudes of one signal).
"""

from __future__ import annotations

import numpy as np

from .linear import Mode, least_damped_oscillatory
from .multibody import Model
from .parameters import check_speed


def modal_coordinate(model: Model, v: float, states: np.ndarray, mode: Mode | None = None) -> np.ndarray:
    """η(t) = w·x(t) for the left eigenvector w of ``mode`` (default: least-damped oscillatory)."""
    A = model.state_matrix(check_speed(v))
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)
    mode = mode or least_damped_oscillatory(model, v)
    k = int(np.argmin(np.abs(lam - mode.eigenvalue)))
    return states @ W[k]


def modal_decay_rate(model: Model, v: float, t: np.ndarray, states: np.ndarray, t0: float = 0.0,
                     mode: Mode | None = None) -> float:
    """Slope of ln|η(t)| for t ≥ t0 (least squares), 1/s; ``states`` rows are [q, q̇]."""
    eta = modal_coordinate(model, v, states, mode)
    sel = t >= t0
    return float(np.polyfit(t[sel], np.log(np.abs(eta[sel])), 1)[0])


def envelope_decay_rate(t: np.ndarray, y: np.ndarray, t0: float = 0.0) -> float:
    """Slope of ln(peak |y|) over successive half-periods after t0, 1/s (model-free)."""
    sel = t >= t0
    t, y = t[sel], y[sel]
    k = np.flatnonzero((np.abs(y[1:-1]) >= np.abs(y[:-2])) & (np.abs(y[1:-1]) > np.abs(y[2:]))) + 1
    if len(k) < 3:
        raise ValueError("fewer than 3 peaks: cannot fit an envelope")
    # refine each peak of |y| by a parabola through its neighbours
    a, b, c = np.abs(y[k - 1]), np.abs(y[k]), np.abs(y[k + 1])
    denom = a - 2 * b + c
    shift = np.where(denom != 0, 0.5 * (a - c) / np.where(denom != 0, denom, 1), 0.0)
    dt = t[1] - t[0]
    tp = t[k] + shift * dt
    yp = b - 0.25 * (a - c) * shift
    return float(np.polyfit(tp, np.log(yp), 1)[0])
