"""Monolithic time-domain reference of an assembled model (the co-simulation's yardstick).

The whole nonlinear model (flange contact, track alignment at every axle) is
integrated in one piece with scipy's ``solve_ivp``; for ideal track and no
flange contact, :func:`simulate_linear` gives the exact solution by matrix
exponential. ``simulate(..., profile=...)`` replaces the conicity contact law of
the wheelsets by the profile contact law (docs/contact.md §8), and
:func:`profile_linearised` is that model linearised at the equivalent conicity of
a stated amplitude.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Union

import numpy as np

from .multibody import Contact, Model
from .parameters import check_speed
from .saturation import CreepSaturation
from .track import Track

if TYPE_CHECKING:  # the profile law's module (Hertz, Kalker: scipy) loads only when it is used
    from .wheelrail.wheelset import ProfileContactLaw

#: The profile contact law of every wheelset, or one per wheelset body name.
Profiles = Union["ProfileContactLaw", Mapping[str, "ProfileContactLaw"]]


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
    #: max |H| (N) per contact over the whole run, from the located extrema of H (``simulate(extrema=True)``)
    H_peak: np.ndarray | None = None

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


def _profile_laws(model: Model, profile: Profiles | None) -> dict[str, ProfileContactLaw]:
    """The profile contact law per wheelset body ({} for the conicity model)."""
    if profile is None:
        return {}
    from .wheelrail.wheelset import ProfileContactLaw

    bodies = [c.body for c in model.contacts]
    if isinstance(profile, ProfileContactLaw):
        return dict.fromkeys(bodies, profile)
    unknown = sorted(set(profile) - set(bodies))
    if unknown:
        raise ValueError(f"profile laws for {', '.join(unknown)}: the model's wheelsets are {', '.join(bodies)}")
    return dict(profile)


def _without_contacts(model: Model, bodies: set[str]) -> Model:
    """The model without the contact elements of the wheelsets ``bodies`` (their forces come from
    the profile law)."""
    kept = [e for e in model.elements if not (isinstance(e, Contact) and e.body in bodies)]
    return Model(model.bodies, kept, model.prescribed, model.forces, model.numbers)


def _outputs(model: Model, v: float, q: np.ndarray, qd: np.ndarray, u: np.ndarray, ud: np.ndarray,
             saturation: CreepSaturation | None = None,
             profile: Mapping[str, ProfileContactLaw] | None = None) -> tuple[list[float], list[float], list[float]]:
    H, Ffl, yt = [], [], []
    corrections = _creep_corrections(model, saturation, q, qd, u, ud, v)
    for k, c in enumerate(model.contacts):
        iy, ip = model.dof(c.body, "y"), model.dof(c.body, "psi")
        ir = model.dof(c.rail, "y") - model.n
        y_r, yd_r = q[iy] - u[ir], qd[iy] - ud[ir]
        if profile and c.body in profile:  # no separate flange force: it is in the normal forces
            H.append(profile[c.body].track_shift_force(y_r, yd_r, q[ip], qd[ip], v))
            Ffl.append(0.0)
            yt.append(u[ir])
            continue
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
             speed: Callable[[float], float] | None = None, speed_hold: float | None = None,
             extrema: bool = False, profile: Profiles | None = None) -> TimeResponse:
    """Integrate the nonlinear model up to t_end (s) at constant speed v (m/s), or at ``speed(t)``.

    Output every ``dt_out`` s. Flange contact and the track alignment are
    included (axle i at s_i = x_i + ∫v dt); the step size control of ``method``
    resolves the contact kinks. ``saturation`` adds the optional creep
    saturation (:mod:`bogie_core.saturation`); ``speed`` (m/s as a function of
    t in s) makes the speed vary (then ``v`` is only checked). With
    ``speed_hold`` (s, a multiple of ``dt_out``) the speed is sampled every
    ``speed_hold`` and held, as a co-simulation master holds an input over a
    macro step, and the integration restarts at every sample.

    ``extrema=True`` also gives ``H_peak``, the maximum of |H| per contact over the run
    (not over the samples): solve_ivp locates every zero of dH/dt on its dense output
    (:func:`_shift_force_rates`), and |H| is taken at those instants and at the samples.
    Steps are then limited to :data:`EXTREMA_MAX_STEP` so no pair of extrema hides in one step.

    ``profile``: the profile contact law (docs/contact.md §8) of every wheelset, or a mapping of
    wheelset body names to laws (the others keep the conicity law); its contacts have no flange
    spring and ``F_flange`` 0 (the flange forces are in its normal forces). Not with ``saturation``.
    """
    v = check_speed(v)
    track = track or Track()
    n = model.n
    rails = _RailKinematics(model, track)
    laws = _profile_laws(model, profile)
    if laws and saturation is not None:
        raise ValueError("saturation: the profile contact law has its own creep law (creep='polach')")
    base = _without_contacts(model, set(laws)) if laws else model
    minv = 1.0 / np.diag(model.M)
    K, K_in = base.K, base.K_in
    speed_of = speed or (lambda t: v)
    held: list[float | None] = [None]  # the held speed of the current segment (speed_hold)

    flanges = [(model.dof(c.body, "y"), model.dof(c.rail, "y") - n, c.law) for c in model.contacts
               if c.body not in laws]
    profiles = [(model.dof(c.body, "y"), model.dof(c.body, "psi"), model.dof(c.rail, "y") - n, laws[c.body])
                for c in model.contacts if c.body in laws]
    damping = {}

    def matrices(vt: float) -> tuple[np.ndarray, np.ndarray]:
        if vt not in damping:
            if len(damping) > 64:
                damping.clear()
            damping[vt] = (base.C(vt), base.C_in(vt))
        return damping[vt]

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        q, qd = z[:n], z[n:2 * n]
        vt = speed_of(t) if held[0] is None else held[0]
        u, ud = rails(z[2 * n], vt)
        C, C_in = matrices(vt)
        f = -(K @ q + C @ qd + K_in @ u + C_in @ ud)
        for iy, ir, law in flanges:  # the same law as Model.flange_forces
            f[iy] += law.flange(q[iy] - u[ir], qd[iy] - ud[ir])
        for iy, ip, dF, dM in _creep_corrections(model, saturation, q, qd, u, ud, vt):
            f[iy] += dF
            f[ip] += dM
        for iy, ip, ir, law in profiles:
            F, M = law.forces(q[iy] - u[ir], qd[iy] - ud[ir], q[ip], qd[ip], vt)
            f[iy] += F
            f[ip] += M
        return np.concatenate([qd, minv * f, [vt]])

    from scipy.integrate import solve_ivp  # here: scipy.integrate (with scipy.optimize) costs half a second

    steps = round(t_end / dt_out)
    t_eval = np.arange(steps + 1) * dt_out
    z0 = np.append(_initial_state(model, q0, qd0), 0.0)
    events = None
    if extrema:
        if speed_hold is not None:
            raise ValueError("extrema=True needs a continuous speed (no speed_hold)")
        events = _shift_force_rates(model, rails, rhs, speed_of, saturation, laws)
        max_step = min(max_step, EXTREMA_MAX_STEP)
    if speed_hold is None:
        sol = solve_ivp(rhs, (0.0, t_eval[-1]), z0, method=method, t_eval=t_eval,
                        rtol=rtol, atol=atol, max_step=max_step, events=events)
        if not sol.success:
            raise RuntimeError(f"monolithic integration failed: {sol.message}")
        ts, ys, nfev = sol.t, sol.y, sol.nfev
        v_out = [speed_of(t) for t in ts]
    else:
        every = round(speed_hold / dt_out)
        if every < 1 or abs(every * dt_out - speed_hold) > 1e-9 * speed_hold:
            raise ValueError(f"speed_hold = {speed_hold!r}: expected a multiple of dt_out = {dt_out!r}")
        parts, nfev, z, v_out = [z0[:, None]], 0, z0, [speed_of(0.0)]
        for k in range(0, steps, every):
            k1 = min(k + every, steps)
            held[0] = speed_of(t_eval[k])
            sol = solve_ivp(rhs, (t_eval[k], t_eval[k1]), z, method=method, t_eval=t_eval[k + 1:k1 + 1],
                            rtol=rtol, atol=atol, max_step=max_step)
            if not sol.success:
                raise RuntimeError(f"monolithic integration failed: {sol.message}")
            parts.append(sol.y)
            v_out += [held[0]] * (k1 - k)  # outputs at the segment's samples use its speed
            nfev += sol.nfev
            z = sol.y[:, -1]
        ts, ys = t_eval, np.hstack(parts)
    q, qd = ys[:n].T, ys[n:2 * n].T
    H, Ffl, yt = [], [], []
    for k, vt in enumerate(v_out):
        u, ud = rails(ys[2 * n, k], vt)
        h, f, y = _outputs(model, vt, q[k], qd[k], u, ud, saturation, laws)
        H.append(h)
        Ffl.append(f)
        yt.append(y)
    peak = None
    if extrema:
        peak = np.abs(np.array(H)).max(axis=0)
        for te, ze in zip(sol.t_events, sol.y_events):
            for t, z in zip(te, ze):
                u, ud = rails(z[2 * n], speed_of(t))
                h, _, _ = _outputs(model, speed_of(t), z[:n], z[n:2 * n], u, ud, saturation, laws)
                peak = np.maximum(peak, np.abs(h))
    return TimeResponse(ts, q, qd, model.dof_names, np.array(H), np.array(Ffl), np.array(yt),
                        [c.body for c in model.contacts], nfev, peak)


#: Longest integrator step (s) with ``extrema=True``: well below half the period of the fastest
#: content of H (track wavelengths down to 1 m at up to 100 m/s, drive joint modes near 70 Hz).
EXTREMA_MAX_STEP = 1e-3
#: Time (s) of the directional difference that gives dH/dt (exact on each linear piece of the law).
_RATE_DT = 1e-6


def _shift_force_rates(model: Model, rails: _RailKinematics, rhs: Callable, speed_of: Callable[[float], float],
                       saturation: CreepSaturation | None,
                       laws: Mapping[str, ProfileContactLaw]) -> list[Callable[[float, np.ndarray], float]]:
    """One solve_ivp event function per contact: dH/dt (N/s), zero at each extremum of H.

    The rate is the directional difference of :func:`_outputs` (the same contact law as the
    integrated forces) along the state's own derivative over :data:`_RATE_DT`; the track's
    rates come from its slope and curvature at each axle.
    """
    n = model.n
    cache: dict[str, object] = {"key": None, "rates": None}

    def rates(t: float, z: np.ndarray) -> np.ndarray:
        key = (t, z.tobytes())
        if cache["key"] != key:
            vt = speed_of(t)
            dz = rhs(t, z)
            q, qd = z[:n], z[n:2 * n]
            u, ud = rails(z[2 * n], vt)
            u1, ud1 = rails(z[2 * n] + _RATE_DT * vt, vt)
            h0, _, _ = _outputs(model, vt, q, qd, u, ud, saturation, laws)
            h1, _, _ = _outputs(model, vt, q + _RATE_DT * dz[:n], qd + _RATE_DT * dz[n:2 * n], u1, ud1, saturation,
                                laws)
            cache["key"], cache["rates"] = key, (np.array(h1) - np.array(h0)) / _RATE_DT
        return cache["rates"]

    return [lambda t, z, k=k: float(rates(t, z)[k]) for k in range(len(model.contacts))]


def simulate_linear(model: Model, v: float, t_end: float, dt_out: float,
                    q0: dict[str, float] | np.ndarray | None = None,
                    qd0: dict[str, float] | np.ndarray | None = None) -> TimeResponse:
    """Exact response of the linear model (ideal track, no flange) by matrix exponential."""
    from scipy.linalg import expm  # here: importing scipy.linalg costs a fifth of a second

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


def profile_linearised(model: Model, profile: Profiles, amplitude: float) -> Model:
    """``model`` with the contact law of each wheelset that has a profile law replaced by that law
    linearised about the centred position at the equivalent conicity of ``amplitude`` (m, EN 15302;
    docs/contact.md §8). The λ_e used is each contact's ``law.lambda_e``; the linear analysis
    (:mod:`bogie_core.linear`) applies to the result as to any model."""
    laws = _profile_laws(model, profile)
    linear = {id(law): law.linearised(amplitude) for law in laws.values()}
    elements = [replace(e, law=linear[id(laws[e.body])]) if isinstance(e, Contact) and e.body in laws else e
                for e in model.elements]
    return Model(model.bodies, elements, model.prescribed, model.forces, model.numbers)
