"""Time stepping of one row block of a model: the bodies that one FMU integrates.

The block's equations are exactly the monolithic equations' rows for its own
coordinates q; the coordinates of its neighbours (and the rails) enter as
prescribed inputs u, given at the step start as Taylor coefficients
(u, u̇, ü, u⃛), and external forces as (F, Ḟ). Inside a step the inputs follow
that polynomial, the linear dynamics are integrated exactly
(:mod:`bogie_core.discrete`), and the piecewise-linear flange contact is
handled by locating each contact event and restarting from it, so energy is
neither gained nor lost at contact onset.

Everything a unit reports at the end of a step (its motion, accelerations,
forces on its neighbours) is linear in the state and inputs within one contact
region, so one cached matrix per (region, speed, step) does a whole step: the
fast path. Steps with a contact event take the slow path.

Layouts, with n own coordinates, n_e prescribed coordinates, n_F force inputs:

* inputs  x_in = [u0, u1, u2, u3 (n_e each), F0, F1 (n_F each), 1]
* basis   b    = [q, q̇, q̈ (n each), u, u̇, ü (n_e each), F, Ḟ (n_F each), 1]
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .discrete import N_POLY, polynomial_step_maps
from .multibody import Model

#: Most contact events handled inside one step before the step is refused.
MAX_EVENTS_PER_STEP = 50

Region = tuple[int, ...]
OutputMatrix = Callable[[Region, float], np.ndarray]


class StepError(RuntimeError):
    """A step cannot be taken (too many contact events, or a non-finite result)."""


@dataclass(frozen=True)
class Layout:
    """Index slices of the input vector and the output basis of a block."""

    n: int
    n_e: int
    n_F: int

    @property
    def n_in(self) -> int:
        """Length of the input vector."""
        return N_POLY * self.n_e + 2 * self.n_F + 1

    @property
    def n_basis(self) -> int:
        """Length of the output basis."""
        return 3 * self.n + 3 * self.n_e + 2 * self.n_F + 1

    def u(self, k: int) -> slice:
        """Input slice of the k-th Taylor coefficient of the prescribed coordinates."""
        return slice(k * self.n_e, (k + 1) * self.n_e)

    def f(self, k: int) -> slice:
        """Input slice of the force inputs (k = 0) or their rates (k = 1)."""
        start = N_POLY * self.n_e + k * self.n_F
        return slice(start, start + self.n_F)

    def b(self, part: str) -> slice:
        """Basis slice of 'q', 'qd', 'qdd', 'u', 'ud', 'udd', 'F', 'Fd' or 'one'."""
        sizes = [("q", self.n), ("qd", self.n), ("qdd", self.n), ("u", self.n_e), ("ud", self.n_e),
                 ("udd", self.n_e), ("F", self.n_F), ("Fd", self.n_F), ("one", 1)]
        start = 0
        for name, size in sizes:
            if name == part:
                return slice(start, start + size)
            start += size
        raise KeyError(part)


@dataclass
class StepMatrix:
    """One cached step: ``res = T @ [z; ext]`` gives [z(h), outputs, contact checks].

    ``res`` is a preallocated result buffer with views ``z1``, ``out`` and ``chk``.
    """

    T: np.ndarray
    n_z: int
    n_out: int

    def __post_init__(self) -> None:
        self.res = np.empty(self.T.shape[0])
        self.z1 = self.res[:self.n_z]
        self.out = self.res[self.n_z:self.n_z + self.n_out]
        self.chk = self.res[self.n_z + self.n_out:]


def shift_inputs(x_in: np.ndarray, tau: float, lay: Layout) -> np.ndarray:
    """Re-expand the input polynomials about τ (s)."""
    x = x_in.copy()
    u = [x_in[lay.u(k)] for k in range(N_POLY)]
    x[lay.u(0)] = u[0] + tau * (u[1] + tau * (u[2] / 2 + tau * u[3] / 6))
    x[lay.u(1)] = u[1] + tau * (u[2] + tau * u[3] / 2)
    x[lay.u(2)] = u[2] + tau * u[3]
    x[lay.f(0)] = x_in[lay.f(0)] + tau * x_in[lay.f(1)]
    return x


class BlockStepper:
    """Exact stepper of ``model``'s integrated coordinates with prescribed inputs.

    ``outputs(region, v)`` returns the unit's output matrix over the basis (see
    the module docstring); the stepper returns those outputs at the step end.
    ``input_map`` (n_in × n_ext) maps the unit's own input vector ``ext`` (its
    ports in FMU order, then any internal inputs, then 1) to x_in; it is folded
    into the cached step matrices so that a step is one matrix product on the
    persistent vector ``vec = [z, ext]``.
    """

    def __init__(self, model: Model, outputs: OutputMatrix, input_map: np.ndarray | None = None) -> None:
        self.model = model
        self.lay = Layout(model.n, model.n_prescribed, 2 * len(model.forces))
        self.n = model.n
        self._outputs = outputs
        self.P = np.eye(self.lay.n_in) if input_map is None else np.asarray(input_map, dtype=float)
        if self.P.shape[0] != self.lay.n_in:
            raise ValueError(f"input map has {self.P.shape[0]} rows, expected {self.lay.n_in}")
        self.vec = np.zeros(2 * self.n + self.P.shape[1])
        self.vec[-1] = 1.0
        self.z = self.vec[:2 * self.n]
        self.ext = self.vec[2 * self.n:]
        self.region: Region = ()
        self._minv = 1.0 / np.diag(model.M) if model.n else np.zeros(0)
        self._contacts = [
            (model.dof(c.body, "y"), model.dof(c.rail, "y") - model.n, c.law) for c in model.contacts
        ]
        self._cache: dict[tuple, StepMatrix] = {}
        self._last: tuple = ((), None, None, None)  # (region, v, h, StepMatrix) of the previous step
        self._rel = self._relative_rows() @ self._ext_map()
        self._delta = self._contacts[0][2].delta if len(self._contacts) == 1 else None
        self.region = self.region_now()

    def _ext_map(self) -> np.ndarray:
        """Matrix from vec = [z, ext] to [z, x_in]."""
        n2 = 2 * self.n
        E = np.zeros((n2 + self.lay.n_in, n2 + self.P.shape[1]))
        E[:n2, :n2] = np.eye(n2)
        E[n2:, n2:] = self.P
        return E

    def x_in(self) -> np.ndarray:
        """The input vector x_in of the current ``ext``."""
        return self.P @ self.ext

    # -- region-dependent linear system ------------------------------------------
    def _region_system(self, region: Region, v: float):
        m = self.model
        K, C = m.K.copy(), m.C(v)
        K_in, C_in = m.K_in.copy(), m.C_in(v)
        b = np.zeros(self.n)
        for side, (iy, ir, law) in zip(region, self._contacts):
            if side:
                K[iy, iy] += law.k_r
                K_in[iy, ir] -= law.k_r
                C[iy, iy] += law.c_r
                C_in[iy, ir] -= law.c_r
                b[iy] += side * law.k_r * law.delta
        return K, C, K_in, C_in, b

    def _forcing(self, region: Region, v: float) -> list[np.ndarray]:
        """L_k with f_k = L_k · x_in: the Taylor coefficients of the acceleration-level forcing."""
        _, _, K_in, C_in, b = self._region_system(region, v)
        lay, mi = self.lay, self._minv[:, None]
        L = [np.zeros((self.n, lay.n_in)) for _ in range(N_POLY)]
        for k in range(N_POLY):
            L[k][:, lay.u(k)] = -mi * K_in
            if k + 1 < N_POLY:
                L[k][:, lay.u(k + 1)] = -mi * C_in
        L[0][:, lay.f(0)] = mi * self.model.B_force
        L[1][:, lay.f(1)] = mi * self.model.B_force
        L[0][:, -1] = self._minv * b
        return L

    def _state_matrix(self, region: Region, v: float) -> np.ndarray:
        K, C, *_ = self._region_system(region, v)
        n = self.n
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -self._minv[:, None] * K
        A[n:, n:] = -self._minv[:, None] * C
        return A

    def _transition(self, region: Region, v: float, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(Φ, G): z(h) = Φ z0 + G x_in."""
        n = self.n
        if n == 0:
            return np.zeros((0, 0)), np.zeros((0, self.lay.n_in))
        A = self._state_matrix(region, v)
        E = np.zeros((2 * n, n))
        E[n:, :] = np.eye(n)
        Phi, Gam = polynomial_step_maps(A, E, h)
        L = self._forcing(region, v)
        return Phi, sum(g @ l for g, l in zip(Gam, L))

    def basis_matrix(self, region: Region, v: float) -> np.ndarray:
        """B with b = B @ [z; x_in]: the output basis at τ = 0 of the inputs."""
        lay, n = self.lay, self.n
        B = np.zeros((lay.n_basis, 2 * n + lay.n_in))
        eye = np.eye
        B[lay.b("q"), :n] = eye(n)
        B[lay.b("qd"), n:2 * n] = eye(n)
        A = self._state_matrix(region, v)
        B[lay.b("qdd"), :2 * n] = A[n:, :]
        B[lay.b("qdd"), 2 * n:] = self._forcing(region, v)[0]
        off = 2 * n
        for part, k in (("u", 0), ("ud", 1), ("udd", 2)):
            s = lay.u(k)
            B[lay.b(part), off + s.start:off + s.stop] = eye(lay.n_e)
        for part, k in (("F", 0), ("Fd", 1)):
            s = lay.f(k)
            B[lay.b(part), off + s.start:off + s.stop] = eye(lay.n_F)
        B[lay.b("one"), -1] = 1.0
        return B

    def _shift_matrix(self, tau: float) -> np.ndarray:
        """S with shift_inputs(x, τ) = S @ x."""
        lay = self.lay
        S = np.zeros((lay.n_in, lay.n_in))
        for j in range(lay.n_in):
            e = np.zeros(lay.n_in)
            e[j] = 1.0
            S[:, j] = shift_inputs(e, tau, lay)
        return S

    def step_matrix(self, region: Region, v: float, h: float) -> StepMatrix:
        """Cached matrix of a whole step in one contact region (the fast path), on vec = [z, ext]."""
        key = (region, v, h)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        n, lay = self.n, self.lay
        Phi, G = self._transition(region, v, h)
        O = self._outputs(region, v)
        # outputs at the end: basis at τ = 0 of (z(h), inputs shifted by h)
        to_end = np.zeros((2 * n + lay.n_in, 2 * n + lay.n_in))
        to_end[:2 * n, :2 * n] = Phi
        to_end[:2 * n, 2 * n:] = G
        to_end[2 * n:, 2 * n:] = self._shift_matrix(h)
        rows = [np.hstack([Phi, G]), O @ self.basis_matrix(region, v) @ to_end]
        if self._contacts:
            Phi_m, G_m = self._transition(region, v, 0.5 * h)
            mid = np.zeros((2 * n + lay.n_in, 2 * n + lay.n_in))
            mid[:2 * n, :2 * n] = Phi_m
            mid[:2 * n, 2 * n:] = G_m
            mid[2 * n:, 2 * n:] = self._shift_matrix(0.5 * h)
            rows.append(self._relative_rows() @ to_end)
            rows.append(self._relative_rows() @ mid)
        T = np.vstack(rows) @ self._ext_map()
        sm = StepMatrix(T, 2 * n, O.shape[0])
        if len(self._cache) > 256:
            self._cache.clear()
        self._cache[key] = sm
        return sm

    def _relative_rows(self) -> np.ndarray:
        """Rows giving (y_r, ẏ_r) of every contact from [z; x_in] at τ = 0."""
        n, lay = self.n, self.lay
        R = np.zeros((2 * len(self._contacts), 2 * n + lay.n_in))
        for k, (iy, ir, _) in enumerate(self._contacts):
            R[2 * k, iy] = 1.0
            R[2 * k, 2 * n + lay.u(0).start + ir] = -1.0
            R[2 * k + 1, n + iy] = 1.0
            R[2 * k + 1, 2 * n + lay.u(1).start + ir] = -1.0
        return R

    # -- contact regions -------------------------------------------------------------
    def _classify(self, rel: np.ndarray) -> Region:
        """Region from (y_r, ẏ_r) per contact: -1 left flange, 0 free, +1 right flange."""
        out = []
        for k, (_, _, law) in enumerate(self._contacts):
            y_r, yd_r = rel[2 * k], rel[2 * k + 1]
            if y_r > law.delta and law.k_r * (y_r - law.delta) + law.c_r * yd_r > 0:
                out.append(1)
            elif y_r < -law.delta and law.k_r * (y_r + law.delta) + law.c_r * yd_r < 0:
                out.append(-1)
            else:
                out.append(0)
        return tuple(out)

    def region_of(self, z: np.ndarray, x_in: np.ndarray) -> Region:
        """Contact region of state z with the inputs x_in at τ = 0."""
        if not self._contacts:
            return ()
        return self._classify(self._relative_rows() @ np.concatenate([z, x_in]))

    def region_now(self) -> Region:
        """Contact region of the current vec (call after changing z or ext directly)."""
        return self._classify(self._rel @ self.vec) if self._contacts else ()

    def outputs_now(self, v: float) -> np.ndarray:
        """The unit's outputs for the current state and inputs, at τ = 0."""
        self.region = self.region_now()
        x = np.concatenate([self.z, self.x_in()])
        return self._outputs(self.region, v) @ self.basis_matrix(self.region, v) @ x

    # -- stepping ----------------------------------------------------------------
    def step(self, v: float, h: float) -> tuple[np.ndarray, int]:
        """Advance the state by h (s) at speed v (m/s) with the current inputs ``ext``.

        Returns (outputs at the step end, number of contact events located); the
        state ``z`` and ``region`` are updated in place. The outputs are a view of
        a buffer reused by the next step. Raises :class:`StepError` on a
        non-finite result.
        """
        region, last_v, last_h, sm = self._last
        if region != self.region or v != last_v or h != last_h:
            sm = self.step_matrix(self.region, v, h)
            self._last = (self.region, v, h, sm)
        res = sm.res
        np.dot(sm.T, self.vec, out=res)
        r0 = res[0] if sm.n_z else res.sum()
        if r0 - r0 != 0.0:  # NaN or inf anywhere in [z, ext] reaches every row of the product
            raise StepError("non-finite state or input")
        if self._contacts:
            chk = sm.chk
            delta = self._delta
            free_stays_free = (delta is not None and not self.region
                               and -delta <= chk[0] <= delta and -delta <= chk[2] <= delta)
            if not free_stays_free:
                nc = 2 * len(self._contacts)
                if self._classify(chk[:nc]) != self.region or self._classify(chk[nc:]) != self.region:
                    z1, out, events, self.region = self._step_with_events(
                        self.z.copy(), self.x_in(), self.region, v, h)
                    self.z[:] = z1
                    return out, events
        np.copyto(self.z, sm.z1)
        return sm.out, 0

    def _advance(self, z: np.ndarray, x_in: np.ndarray, region: Region, v: float, tau: float) -> np.ndarray:
        if tau <= 0.0:
            return z
        Phi, G = self._transition(region, v, tau)
        return Phi @ z + G @ x_in

    def _region_at(self, z: np.ndarray, x_in: np.ndarray, region: Region, v: float, tau: float) -> Region:
        return self.region_of(self._advance(z, x_in, region, v, tau), shift_inputs(x_in, tau, self.lay))

    def _step_with_events(self, z, x_in, region, v, h):
        t_done, events = 0.0, 0
        while True:
            rest = h - t_done
            z1 = self._advance(z, x_in, region, v, rest)
            x_end = shift_inputs(x_in, rest, self.lay)
            half = self._region_at(z, x_in, region, v, 0.5 * rest)
            if self.region_of(z1, x_end) == region and half == region:
                out = self._outputs(region, v) @ self.basis_matrix(region, v) @ np.concatenate([z1, x_end])
                return z1, out, events, region
            events += 1
            if events > MAX_EVENTS_PER_STEP:
                raise StepError(f"more than {MAX_EVENTS_PER_STEP} contact events in one step of {h} s")
            hi = 0.5 * rest if half != region else rest
            lo = 0.0
            tol = max(1e-13, 1e-11 * rest)
            while hi - lo > tol:  # bisection for the first region change
                mid = 0.5 * (lo + hi)
                if self._region_at(z, x_in, region, v, mid) == region:
                    lo = mid
                else:
                    hi = mid
            z = self._advance(z, x_in, region, v, hi)
            x_in = shift_inputs(x_in, hi, self.lay)
            t_done += hi
            region = self.region_of(z, x_in)


def energy(model: Model, z: np.ndarray) -> float:
    """Kinetic plus linear elastic energy (J) of state z = [q, q̇] (no contact, no creep)."""
    n = model.n
    q, qd = z[:n], z[n:]
    return 0.5 * float(qd @ model.M @ qd + q @ model.K @ q)
