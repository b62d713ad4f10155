"""Monolithic time-domain reference of an assembled model (the co-simulation's yardstick).

The whole nonlinear model (flange contact, track alignment at every axle) is
integrated in one piece with scipy's ``solve_ivp``; for ideal track and no
flange contact, :func:`simulate_linear` gives the exact solution by matrix
exponential.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from .multibody import Model
from .parameters import check_speed
from .track import Track


@dataclass
class TimeResponse:
    """Sampled response: t (s), q and qd of the integrated coordinates, and per
    contact the track shift force H (N), flange force (N) and track alignment (m)."""

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    dof_names: list[str]
    H: np.ndarray
    F_flange: np.ndarray
    y_track: np.ndarray
    contacts: list[str]
    nfev: int = 0

    def coordinate(self, name: str) -> np.ndarray:
        """Time history of the coordinate ``<body>.y`` or ``<body>.psi``."""
        return self.q[:, self.dof_names.index(name)]

    def state(self) -> np.ndarray:
        """States [q, q̇] per sample, shape (N, 2n)."""
        return np.hstack([self.q, self.qd])


def _initial_state(model: Model, q0: dict[str, float] | np.ndarray | None,
                   qd0: dict[str, float] | np.ndarray | None) -> np.ndarray:
    z = np.zeros(2 * model.n)
    for part, init in ((0, q0), (1, qd0)):
        if init is None:
            continue
        if isinstance(init, dict):
            for name, value in init.items():
                z[part * model.n + model.dof_names.index(name)] = value
        else:
            z[part * model.n:(part + 1) * model.n] = np.asarray(init, dtype=float)
    return z


class _RailKinematics:
    """Prescribed rail coordinates and rates at time t for constant speed v."""

    def __init__(self, model: Model, track: Track, v: float) -> None:
        self.v = v
        self.track = track
        self.rails = [(model.dof(b.name, "y") - model.n, b.x) for b in model.prescribed
                      if b.name.startswith("rail")]
        self.n_e = model.n_prescribed

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        u = np.zeros(self.n_e)
        ud = np.zeros(self.n_e)
        for i, x in self.rails:
            y, dy, _ = self.track.derivatives(self.v * t + x)
            u[i], ud[i] = y, self.v * dy
        return u, ud


def _outputs(model: Model, v: float, q: np.ndarray, qd: np.ndarray, u: np.ndarray,
             ud: np.ndarray) -> tuple[list[float], list[float], list[float]]:
    H, Ffl, yt = [], [], []
    for c in model.contacts:
        iy, ip = model.dof(c.body, "y"), model.dof(c.body, "psi")
        ir = model.dof(c.rail, "y") - model.n
        y_r, yd_r = q[iy] - u[ir], qd[iy] - ud[ir]
        H.append(c.law.track_shift_force(y_r, yd_r, q[ip], qd[ip], v))
        Ffl.append(c.law.flange(y_r, yd_r))
        yt.append(u[ir])
    return H, Ffl, yt


def simulate(model: Model, v: float, t_end: float, dt_out: float,
             q0: dict[str, float] | np.ndarray | None = None,
             qd0: dict[str, float] | np.ndarray | None = None,
             track: Track | None = None, method: str = "DOP853",
             rtol: float = 1e-9, atol: float = 1e-12, max_step: float = np.inf) -> TimeResponse:
    """Integrate the nonlinear model at constant speed v (m/s) up to t_end (s).

    Output every ``dt_out`` s. Flange contact and the track alignment are
    included; the step size control of ``method`` resolves the contact kinks.
    """
    v = check_speed(v)
    track = track or Track()
    n = model.n
    rails = _RailKinematics(model, track, v)
    minv = 1.0 / np.diag(model.M)
    K, C, K_in, C_in = model.K, model.C(v), model.K_in, model.C_in(v)
    n_e = model.n_prescribed

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        q, qd = z[:n], z[n:]
        u, ud = rails(t)
        f = -(K @ q + C @ qd + K_in @ u + C_in @ ud)
        q_all = np.concatenate([q, u])
        qd_all = np.concatenate([qd, ud])
        f += model.flange_forces(q_all, qd_all)
        return np.concatenate([qd, minv * f])

    steps = round(t_end / dt_out)
    t_eval = np.arange(steps + 1) * dt_out
    z0 = _initial_state(model, q0, qd0)
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), z0, method=method, t_eval=t_eval,
                    rtol=rtol, atol=atol, max_step=max_step)
    if not sol.success:
        raise RuntimeError(f"monolithic integration failed: {sol.message}")
    q, qd = sol.y[:n].T, sol.y[n:].T
    H, Ffl, yt = [], [], []
    for k, t in enumerate(sol.t):
        u, ud = rails(t) if n_e else (np.zeros(0), np.zeros(0))
        h, f, y = _outputs(model, v, q[k], qd[k], u, ud)
        H.append(h)
        Ffl.append(f)
        yt.append(y)
    return TimeResponse(sol.t, q, qd, model.dof_names, np.array(H), np.array(Ffl), np.array(yt),
                        [c.body for c in model.contacts], sol.nfev)


def simulate_linear(model: Model, v: float, t_end: float, dt_out: float,
                    q0: dict[str, float] | np.ndarray | None = None,
                    qd0: dict[str, float] | np.ndarray | None = None) -> TimeResponse:
    """Exact response of the linear model (ideal track, no flange) by matrix exponential."""
    v = check_speed(v)
    A = model.state_matrix(v)
    Phi = expm(A * dt_out)
    steps = round(t_end / dt_out)
    Z = np.empty((steps + 1, 2 * model.n))
    Z[0] = _initial_state(model, q0, qd0)
    for k in range(steps):
        Z[k + 1] = Phi @ Z[k]
    n = model.n
    zeros = np.zeros(model.n_prescribed)
    H, Ffl, yt = zip(*(_outputs(model, v, z[:n], z[n:], zeros, zeros) for z in Z))
    return TimeResponse(np.arange(steps + 1) * dt_out, Z[:, :n], Z[:, n:], model.dof_names,
                        np.array(H), np.array(Ffl), np.array(yt), [c.body for c in model.contacts])
