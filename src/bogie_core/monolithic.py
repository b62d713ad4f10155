"""Monolithic time-domain reference of an assembled model (the co-simulation's yardstick).

The whole nonlinear model (flange contact, track alignment at every axle) is
integrated in one piece with scipy's ``solve_ivp``; for ideal track and no
flange contact, :func:`simulate_linear` gives the exact solution by matrix
exponential.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from .multibody import Model
from .parameters import check_speed
from .saturation import CreepSaturation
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
    """Prescribed rail coordinates and rates for the distance run S (m) and speed v (m/s):
    axle i at s_i = x_i + S sees y_t(s_i) and ẏ_t = v y_t'(s_i)."""

    def __init__(self, model: Model, track: Track) -> None:
        self.track = track
        self.rails = [(model.dof(b.name, "y") - model.n, b.x) for b in model.prescribed
                      if b.name.startswith("rail")]
        self.n_e = model.n_prescribed

    def __call__(self, S: float, v: float) -> tuple[np.ndarray, np.ndarray]:
        u = np.zeros(self.n_e)
        ud = np.zeros(self.n_e)
        for i, x in self.rails:
            y, dy, _ = self.track.derivatives(S + x)
            u[i], ud[i] = y, v * dy
        return u, ud


def _creep_corrections(model: Model, saturation: CreepSaturation | None, q: np.ndarray, qd: np.ndarray,
                       u: np.ndarray, ud: np.ndarray, v: float) -> list[tuple[int, int, float, float]]:
    """[(iy, iψ, ΔF, ΔM)] of the creep saturation per contact (empty for linear creep)."""
    if saturation is None:
        return []
    out = []
    for c in model.contacts:
        iy, ip = model.dof(c.body, "y"), model.dof(c.body, "psi")
        ir = model.dof(c.rail, "y") - model.n
        F, M = c.law.creep(q[iy] - u[ir], qd[iy] - ud[ir], q[ip], qd[ip], v)
        out.append((iy, ip, *saturation.correction(F, M, c.law.l_0)))
    return out


def _outputs(model: Model, v: float, q: np.ndarray, qd: np.ndarray, u: np.ndarray, ud: np.ndarray,
             saturation: CreepSaturation | None = None) -> tuple[list[float], list[float], list[float]]:
    H, Ffl, yt = [], [], []
    corrections = _creep_corrections(model, saturation, q, qd, u, ud, v)
    for k, c in enumerate(model.contacts):
        iy, ip = model.dof(c.body, "y"), model.dof(c.body, "psi")
        ir = model.dof(c.rail, "y") - model.n
        y_r, yd_r = q[iy] - u[ir], qd[iy] - ud[ir]
        h = c.law.track_shift_force(y_r, yd_r, q[ip], qd[ip], v)
        H.append(h - corrections[k][2] if corrections else h)
        Ffl.append(c.law.flange(y_r, yd_r))
        yt.append(u[ir])
    return H, Ffl, yt


def simulate(model: Model, v: float, t_end: float, dt_out: float,
             q0: dict[str, float] | np.ndarray | None = None,
             qd0: dict[str, float] | np.ndarray | None = None,
             track: Track | None = None, method: str = "DOP853",
             rtol: float = 1e-9, atol: float = 1e-12, max_step: float = np.inf,
             saturation: CreepSaturation | None = None,
             speed: Callable[[float], float] | None = None) -> TimeResponse:
    """Integrate the nonlinear model up to t_end (s) at constant speed v (m/s), or at ``speed(t)``.

    Output every ``dt_out`` s. Flange contact and the track alignment are
    included (axle i at s_i = x_i + ∫v dt); the step size control of ``method``
    resolves the contact kinks. ``saturation`` adds the optional creep
    saturation (:mod:`bogie_core.saturation`); ``speed`` (m/s as a function of
    t in s) makes the speed vary (then ``v`` is only checked).
    """
    v = check_speed(v)
    track = track or Track()
    n = model.n
    rails = _RailKinematics(model, track)
    minv = 1.0 / np.diag(model.M)
    K, K_in = model.K, model.K_in
    speed_of = speed or (lambda t: v)

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        q, qd = z[:n], z[n:2 * n]
        vt = speed_of(t)
        u, ud = rails(z[2 * n], vt)
        f = -(K @ q + model.C(vt) @ qd + K_in @ u + model.C_in(vt) @ ud)
        f += model.flange_forces(np.concatenate([q, u]), np.concatenate([qd, ud]))
        for iy, ip, dF, dM in _creep_corrections(model, saturation, q, qd, u, ud, vt):
            f[iy] += dF
            f[ip] += dM
        return np.concatenate([qd, minv * f, [vt]])

    steps = round(t_end / dt_out)
    t_eval = np.arange(steps + 1) * dt_out
    z0 = np.append(_initial_state(model, q0, qd0), 0.0)
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), z0, method=method, t_eval=t_eval,
                    rtol=rtol, atol=atol, max_step=max_step)
    if not sol.success:
        raise RuntimeError(f"monolithic integration failed: {sol.message}")
    q, qd = sol.y[:n].T, sol.y[n:2 * n].T
    H, Ffl, yt = [], [], []
    for k, t in enumerate(sol.t):
        vt = speed_of(t)
        u, ud = rails(sol.y[2 * n, k], vt)
        h, f, y = _outputs(model, vt, q[k], qd[k], u, ud, saturation)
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
