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
fast path. The same matrix gives the relative wheel–rail motion (y_r, ẏ_r, ÿ_r)
at the start, middle and end of the step; a region change at the middle or the
end, or a cubic Hermite bound through those values that reaches the clearance
(a graze between the samples), sends the step down the slow path, which
samples the exact solution adaptively, locates the first event by a
safeguarded Newton iteration on the switching function (bracketed by the
region test, so it never fails) and restarts from it.

While the speed changes from step to step (a ramp), the step matrices are
interpolated linearly in 1/v between cached nodes ``SPEED_GRID`` apart
(relative error of the matrices ≈ 1e-7); at constant speed they are exact.
The caches are bounded (least recently used entries go first).

Layouts, with n own coordinates, n_e prescribed coordinates, n_F force inputs:

* inputs  x_in = [u0, u1, u2, u3 (n_e each), F0, F1 (n_F each), 1]
* basis   b    = [q, q̇, q̈ (n each), u, u̇, ü (n_e each), F, Ḟ (n_F each), 1]
"""

from __future__ import annotations

import itertools
import math
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from operator import add, mul, sub, truediv

import numpy as np

from .contact import ContactLaw
from .discrete import N_POLY, augmented_matrix, step_maps
from .multibody import Model
from .numeric import PLAIN, Numbers

#: Most contact events handled inside one step before the step is refused.
MAX_EVENTS_PER_STEP = 50
#: Step matrices kept per stepper (least recently used dropped first).
CACHE_SIZE = 64
#: Relative spacing of the speeds between which step matrices are interpolated while v changes.
SPEED_GRID = 1e-3


def grid_speed(v: float, spacing: float = SPEED_GRID) -> float:
    """The node nearest to v (m/s) of the speed grid with nodes ``spacing`` (relative) apart in log v."""
    g = math.log1p(spacing)
    return math.exp(round(math.log(v) / g) * g)
#: Depth (m) by which a suspected graze must pass the flange clearance to be resolved; shallower
#: excursions between two samples of the exact solution (flange force < k_r · 1e-7 m) are ignored.
GRAZE_MARGIN = 1e-7
#: Most halvings of an interval that is suspected of hiding a graze.
MAX_REFINE = 10
#: Event location tolerance relative to the step.
EVENT_RTOL = 1e-11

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
    """One cached step: ``res = T @ vec`` gives [z(h), outputs, switch values at 0, h/2, h,
    tracked values and rates at 0, tracked values and rates at h].

    ``res`` is a preallocated result buffer with the views ``z1``, ``out``, ``chk`` and ``trk``.
    """

    T: np.ndarray
    n_z: int
    n_out: int
    n_trk: int = 0

    def __post_init__(self) -> None:
        self.res = np.empty(self.T.shape[0])
        self.z1 = self.res[:self.n_z]
        self.out = self.res[self.n_z:self.n_z + self.n_out]
        end = self.T.shape[0] - 4 * self.n_trk
        self.chk = self.res[self.n_z + self.n_out:end]
        self.trk = self.res[end:]


def shift_inputs(x_in: np.ndarray, tau: float, lay: Layout) -> np.ndarray:
    """Re-expand the input polynomials about τ (s)."""
    x = x_in.copy()
    u = [x_in[lay.u(k)] for k in range(N_POLY)]
    x[lay.u(0)] = u[0] + tau * (u[1] + tau * (u[2] / 2 + tau * u[3] / 6))
    x[lay.u(1)] = u[1] + tau * (u[2] + tau * u[3] / 2)
    x[lay.u(2)] = u[2] + tau * u[3]
    x[lay.f(0)] = x_in[lay.f(0)] + tau * x_in[lay.f(1)]
    return x


def _shift_generator(lay: Layout, numbers: Numbers = PLAIN) -> np.ndarray:
    """D with shift_inputs(x, τ) = exp(τ D) x (D is nilpotent: D⁴ = 0)."""
    D = numbers.zeros((lay.n_in, lay.n_in))
    for k in range(N_POLY - 1):
        D[lay.u(k), lay.u(k + 1)] = np.eye(lay.n_e)
    D[lay.f(0), lay.f(1)] = np.eye(lay.n_F)
    return D


def hermite_max(p0: float, m0: float, p1: float, m1: float, tau: float) -> float:
    """Maximum over [0, τ] of the cubic with values p0, p1 and slopes m0, m1 at the ends."""
    a0, a1, d = tau * m0, tau * m1, p0 - p1
    qa, qb, qc = 6.0 * d + 3.0 * (a0 + a1), -6.0 * d - 4.0 * a0 - 2.0 * a1, a0
    best = p0 if p0 > p1 else p1
    if abs(qa) < 1e-300:
        roots = (-qc / qb,) if qb != 0.0 else ()
    else:
        disc = qb * qb - 4.0 * qa * qc
        if disc < 0.0:
            return best
        r = math.sqrt(disc)
        roots = ((-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa))
    for u in roots:
        if 0.0 < u < 1.0:
            u2, u3 = u * u, u * u * u
            p = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * a0 + (3 * u2 - 2 * u3) * p1 + (u3 - u2) * a1
            if p > best:
                best = p
    return best


def hermite_extrema(p0: float, m0: float, p1: float, m1: float, tau: float) -> tuple[float, float]:
    """(min, max) over [0, τ] of the cubic with values p0, p1 and slopes m0, m1 at the ends.

    The ends and the roots in (0, 1) of the derivative (a quadratic in u = t/τ), found once for both.
    """
    lo, hi = (p0, p1) if p0 < p1 else (p1, p0)
    a0, a1, d = tau * m0, tau * m1, p0 - p1
    qa, qb = 6.0 * d + 3.0 * (a0 + a1), -6.0 * d - 4.0 * a0 - 2.0 * a1
    if abs(qa) < 1e-300:
        if qb == 0.0:
            return lo, hi
        roots = (-a0 / qb,)
    else:
        disc = qb * qb - 4.0 * qa * a0
        if disc < 0.0:
            return lo, hi
        r = math.sqrt(disc)
        roots = ((-qb - r) / (2.0 * qa), (-qb + r) / (2.0 * qa))
    for u in roots:
        if 0.0 < u < 1.0:
            u2 = u * u
            u3 = u2 * u
            p = (2 * u3 - 3 * u2 + 1) * p0 + (u3 - 2 * u2 + u) * a0 + (3 * u2 - 2 * u3) * p1 + (u3 - u2) * a1
            if p < lo:
                lo = p
            elif p > hi:
                hi = p
    return lo, hi


@dataclass(frozen=True)
class ContactSite:
    """One wheel–rail contact of a block: the own lateral coordinate ``iy`` (index into q), the rail's
    lateral coordinate ``ir`` (index into the prescribed coordinates u) and its law (k_r, c_r, δ)."""

    iy: int
    ir: int
    law: ContactLaw


@dataclass(frozen=True, eq=False)
class BlockTables:
    """The region- and speed-independent tables of a block (see the module docstring for the layouts).

    ``P`` (n_in × n_ext): x_in = P ext; ``D`` (n_in × n_in): the shift generator of the input
    polynomials, shift_inputs(x, τ) = exp(τ D) x; ``REL`` (2 nc × (2n + n_ext)): (y_r, ẏ_r) of every
    contact from vec = [z, ext]; ``regions``: every contact region, in the order -1, 0, +1 per contact.
    """

    layout: Layout
    P: np.ndarray
    D: np.ndarray
    REL: np.ndarray
    contacts: tuple[ContactSite, ...]
    regions: tuple[Region, ...]

    @property
    def n_ext(self) -> int:
        """Length of the unit's input vector ext."""
        return self.P.shape[1]


@dataclass(frozen=True, eq=False)
class RegionMatrices:
    """The linear system of one contact region at one speed, over [z; x_in] (z = [q, q̇]).

    ``A`` (2n × 2n): ż = A z + [0; f(τ)]; ``L`` (N_POLY·n × n_in): the stacked forcing maps
    [L0; L1; L2; L3], f_k = L_k x_in the Taylor coefficients of the acceleration-level forcing;
    ``B`` (n_basis × (2n + n_in)): the output basis at τ = 0; ``SW`` (3 nc × (2n + n_in)):
    (y_r, ẏ_r, ÿ_r) of every contact, the switch rows times ``B``.
    """

    A: np.ndarray
    L: np.ndarray
    B: np.ndarray
    SW: np.ndarray


@dataclass
class _RegionData:
    """Per (region, speed): augmented matrix, forcing map, basis and switch rows."""

    aug: np.ndarray
    L: np.ndarray  # stacked forcing maps [L0; L1; L2; L3] (N_POLY·n × n_in)
    B: np.ndarray  # basis over [z; x_in]
    SW: np.ndarray  # (y_r, ẏ_r, ÿ_r) per contact over [z; x_in]
    TR: np.ndarray  # tracked outputs' values, then their rates, over [z; x_in]


@dataclass
class _Probe:
    """The exact solution of one region at τ: state, inputs, switch values, region."""

    tau: float
    z: np.ndarray
    x: np.ndarray
    sw: np.ndarray
    region: Region


class BlockStepper:
    """Exact stepper of ``model``'s integrated coordinates with prescribed inputs.

    ``outputs(region, v)`` returns the unit's output matrix over the basis (see
    the module docstring); the stepper returns those outputs at the step end.
    ``input_map`` (n_in × n_ext) maps the unit's own input vector ``ext`` (its
    ports in FMU order, then any internal inputs, then 1) to x_in; it is folded
    into the cached step matrices so that a step is one matrix product on the
    persistent vector ``vec = [z, ext]``.
    """

    def __init__(self, model: Model, outputs: OutputMatrix, input_map: np.ndarray | None = None,
                 tracked: tuple[int, ...] = ()) -> None:
        self.model = model
        #: indices of the outputs whose extrema over each step are found (see :meth:`step`)
        self.tracked = tuple(tracked)
        n_t = len(self.tracked)
        #: extrema of the tracked outputs over the last step (min, max), and the pieces of one
        #: contact region it consisted of: (length τ, values and rates at the start, at the end)
        self.trk_min = np.zeros(n_t)
        self.trk_max = np.zeros(n_t)
        self.pieces: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.lay = Layout(model.n, model.n_prescribed, 2 * len(model.forces))
        self.n = model.n
        self._outputs = outputs
        nb = self._numbers = model.numbers
        self.P = np.eye(self.lay.n_in) if input_map is None else np.asarray(input_map, dtype=float)
        if self.P.shape[0] != self.lay.n_in:
            raise ValueError(f"input map has {self.P.shape[0]} rows, expected {self.lay.n_in}")
        self.vec = nb.zeros(2 * self.n + self.P.shape[1])
        self.vec[-1] = 1.0
        self.z = self.vec[:2 * self.n]
        self.ext = self.vec[2 * self.n:]
        self.region: Region = ()
        #: speed of the previous step (m/s); a different speed interpolates the step matrices
        self.v_last: float | None = None
        self._minv = 1.0 / np.diag(model.M) if model.n else nb.zeros(0)
        #: the block's wheel–rail contacts
        self.contacts = tuple(ContactSite(model.dof(c.body, "y"), model.dof(c.rail, "y") - model.n, c.law)
                              for c in model.contacts)
        self._contacts = [(c.iy, c.ir, c.law) for c in self.contacts]
        self._D = _shift_generator(self.lay, nb)
        self._E = self._ext_map()
        self._cache: OrderedDict[tuple, StepMatrix] = OrderedDict()
        self._last: tuple = (None, None, None, None)  # (region, v, h, StepMatrix) of the last exact step
        self._single = len(self._contacts) == 1
        self._delta = self._contacts[0][2].delta if self._single else 0.0
        self._regions: OrderedDict[tuple, _RegionData] = OrderedDict()
        self._exp_cache: OrderedDict[tuple, ExponentialMaps] = OrderedDict()
        self._exp_last: tuple = (None, None)  # (key, maps) of the last exponential_maps call
        self._out_rows: OrderedDict[tuple, np.ndarray] = OrderedDict()
        self._rel = self._relative_rows() @ self._E
        #: the region- and speed-independent tables (what a stepper outside Python needs besides the
        #: region matrices, :meth:`region_matrices`)
        self.tables = BlockTables(self.lay, self.P, self._D, self._rel, self.contacts,
                                  tuple(itertools.product((-1, 0, 1), repeat=len(self.contacts))))
        self.region = self.region_now()

    def _ext_map(self) -> np.ndarray:
        """Matrix from vec = [z, ext] to [z, x_in]."""
        n2 = 2 * self.n
        E = self._numbers.zeros((n2 + self.lay.n_in, n2 + self.P.shape[1]))
        E[:n2, :n2] = np.eye(n2)
        E[n2:, n2:] = self.P
        return E

    @property
    def inverse_masses(self) -> np.ndarray:
        """1 / diag(M) of the block's coordinates (1/kg, 1/(kg m²)), as its steps divide by them."""
        return self._minv

    def x_in(self) -> np.ndarray:
        """The input vector x_in of the current ``ext``."""
        return self.P @ self.ext

    # -- region-dependent linear system ------------------------------------------
    def _region_system(self, region: Region, v: float):
        m = self.model
        K, C = m.K.copy(), m.C(v)
        K_in, C_in = m.K_in.copy(), m.C_in(v)
        b = self._numbers.zeros(self.n)
        # inlines ContactLaw.flange (contact.py) in contact: F = -k_r (y_r - side δ) - c_r ẏ_r, written into
        # K, C, K_in, C_in and b (tests/core/test_inlined_laws.py checks it against the law)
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
        L = [self._numbers.zeros((self.n, lay.n_in)) for _ in range(N_POLY)]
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
        A = self._numbers.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -self._minv[:, None] * K
        A[n:, n:] = -self._minv[:, None] * C
        return A

    def region_matrices(self, region: Region, v: float) -> RegionMatrices:
        """The linear system of ``region`` at speed v (m/s): what every step in it is computed from."""
        L = np.vstack(self._forcing(region, v))
        B = self.basis_matrix(region, v)
        return RegionMatrices(self._state_matrix(region, v), L, B, self._switch_rows() @ B)

    def _region_data(self, region: Region, v: float) -> _RegionData:
        key = (region, v)
        rd = self._regions.get(key)
        if rd is not None:
            self._regions.move_to_end(key)
            return rd
        n = self.n
        E = np.zeros((2 * n, n))
        E[n:, :] = np.eye(n)
        m = self.region_matrices(region, v)
        B = m.B
        R = self._outputs(region, v)[list(self.tracked)] @ B if self.tracked else np.zeros((0, B.shape[1]))
        rd = _RegionData(augmented_matrix(m.A, E), m.L, B, m.SW,
                         np.vstack([R, R @ self.generator(region, v, m.A, m.L[:n])]))
        self._regions[key] = rd
        if len(self._regions) > CACHE_SIZE:
            self._regions.popitem(last=False)
        return rd

    def _transition(self, region: Region, v: float, h: float) -> tuple[np.ndarray, np.ndarray]:
        """(Φ, G): z(h) = Φ z0 + G x_in."""
        n = self.n
        if n == 0:
            return np.zeros((0, 0)), np.zeros((0, self.lay.n_in))
        rd = self._region_data(region, v)
        Phi, Gam = step_maps(rd.aug, 2 * n, h)
        return Phi, Gam @ rd.L

    def generator(self, region: Region, v: float, A: np.ndarray | None = None,
                  L0: np.ndarray | None = None) -> np.ndarray:
        """G with d/dτ [z; x_in] = G [z; x_in] inside one region: [[A, E L0], [0, D]].

        The rate of any output r·[z; x_in] is (r G)·[z; x_in].
        """
        n2, n_in = 2 * self.n, self.lay.n_in
        A = self._state_matrix(region, v) if A is None else A
        L0 = self._forcing(region, v)[0] if L0 is None else L0
        G = self._numbers.zeros((n2 + n_in, n2 + n_in))
        G[:n2, :n2] = A
        G[self.n:n2, n2:] = L0
        G[n2:, n2:] = self._D
        return G

    def basis_matrix(self, region: Region, v: float) -> np.ndarray:
        """B with b = B @ [z; x_in]: the output basis at τ = 0 of the inputs."""
        lay, n = self.lay, self.n
        B = self._numbers.zeros((lay.n_basis, 2 * n + lay.n_in))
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
        D = self._D
        D2 = D @ D
        return np.eye(self.lay.n_in) + tau * D + (tau**2 / 2) * D2 + (tau**3 / 6) * (D2 @ D)

    def _flow_matrix(self, region: Region, v: float, tau: float) -> np.ndarray:
        """[z; x_in] at τ from [z; x_in] at 0 (within one region)."""
        n2, n_in = 2 * self.n, self.lay.n_in
        Phi, G = self._transition(region, v, tau)
        F = np.zeros((n2 + n_in, n2 + n_in))
        F[:n2, :n2] = Phi
        F[:n2, n2:] = G
        F[n2:, n2:] = self._shift_matrix(tau)
        return F

    def step_matrix(self, region: Region, v: float, h: float) -> StepMatrix:
        """Cached exact matrix of a whole step in one contact region (the fast path), on vec = [z, ext]."""
        key = (region, v, h)
        hit = self._cache.get(key)
        if hit is not None:
            self._cache.move_to_end(key)
            return hit
        n = self.n
        to_end = self._flow_matrix(region, v, h)
        O = self._outputs(region, v)
        B = self.basis_matrix(region, v)
        rows = [to_end[:2 * n], O @ B @ to_end]
        rd = self._region_data(region, v)
        if self._contacts:
            rows += [rd.SW, rd.SW @ self._flow_matrix(region, v, 0.5 * h), rd.SW @ to_end]
        rows += [rd.TR, rd.TR @ to_end]
        sm = StepMatrix(np.vstack(rows) @ self._E, 2 * n, O.shape[0], len(self.tracked))
        self._cache[key] = sm
        if len(self._cache) > CACHE_SIZE:
            self._cache.popitem(last=False)
        return sm

    def _relative_rows(self) -> np.ndarray:
        """Rows giving (y_r, ẏ_r) of every contact from [z; x_in] at τ = 0."""
        n, lay = self.n, self.lay
        R = self._numbers.zeros((2 * len(self._contacts), 2 * n + lay.n_in))
        for k, (iy, ir, _) in enumerate(self._contacts):
            R[2 * k, iy] = 1.0
            R[2 * k, 2 * n + lay.u(0).start + ir] = -1.0
            R[2 * k + 1, n + iy] = 1.0
            R[2 * k + 1, 2 * n + lay.u(1).start + ir] = -1.0
        return R

    def _switch_rows(self) -> np.ndarray:
        """Rows giving (y_r, ẏ_r, ÿ_r) of every contact from the basis."""
        lay = self.lay
        S = self._numbers.zeros((3 * len(self._contacts), lay.n_basis))
        for k, (iy, ir, _) in enumerate(self._contacts):
            for d, (own, rail) in enumerate((("q", "u"), ("qd", "ud"), ("qdd", "udd"))):
                S[3 * k + d, lay.b(own).start + iy] = 1.0
                S[3 * k + d, lay.b(rail).start + ir] = -1.0
        return S

    # -- contact regions -------------------------------------------------------------
    def _classify(self, rel, stride: int = 2) -> Region:
        """Region from (y_r, ẏ_r, ...) per contact: -1 flange at y_r < -δ, 0 free, +1 flange at y_r > δ."""
        out = []
        # inlines the activity condition of ContactLaw.flange (contact.py; tests/core/test_inlined_laws.py)
        for k, (_, _, law) in enumerate(self._contacts):
            y_r, yd_r = rel[stride * k], rel[stride * k + 1]
            if y_r > law.delta and law.k_r * (y_r - law.delta) + law.c_r * yd_r > 0:
                out.append(1)
            elif y_r < -law.delta and law.k_r * (y_r + law.delta) + law.c_r * yd_r < 0:
                out.append(-1)
            else:
                out.append(0)
        return tuple(out)

    def _suspect(self, region: Region, a, b, tau: float) -> bool:
        """True if the cubic Hermite of the switching functions between samples a and b (τ apart)
        may change the contact region in between although the ends agree."""
        for k, (_, _, law) in enumerate(self._contacts):
            y0, v0, c0 = a[3 * k], a[3 * k + 1], a[3 * k + 2]
            y1, v1, c1 = b[3 * k], b[3 * k + 1], b[3 * k + 2]
            side = region[k]
            if side == 0:
                reach = max(abs(y0), abs(y1)) + (4.0 / 27.0) * tau * (abs(v0) + abs(v1))
                if reach <= law.delta + GRAZE_MARGIN:
                    continue
                for s in (1.0, -1.0):
                    if hermite_max(s * y0, s * v0, s * y1, s * v1, tau) > law.delta + GRAZE_MARGIN and (
                            law.c_r == 0.0 or hermite_max(
                                law.k_r * (s * y0 - law.delta) + law.c_r * s * v0, s * (law.k_r * v0 + law.c_r * c0),
                                law.k_r * (s * y1 - law.delta) + law.c_r * s * v1, s * (law.k_r * v1 + law.c_r * c1),
                                tau) > law.k_r * GRAZE_MARGIN):
                        return True
            else:
                s = float(side)
                f0 = law.k_r * (s * y0 - law.delta) + law.c_r * s * v0
                f1 = law.k_r * (s * y1 - law.delta) + law.c_r * s * v1
                d0, d1 = s * (law.k_r * v0 + law.c_r * c0), s * (law.k_r * v1 + law.c_r * c1)
                if min(f0, f1) - (4.0 / 27.0) * tau * (abs(d0) + abs(d1)) >= -law.k_r * GRAZE_MARGIN:
                    continue
                if -hermite_max(-f0, -d0, -f1, -d1, tau) < -law.k_r * GRAZE_MARGIN:
                    return True
        return False

    def region_of(self, z: np.ndarray, x_in: np.ndarray) -> Region:
        """Contact region of state z with the inputs x_in at τ = 0."""
        if not self._contacts:
            return ()
        return self._classify(self._relative_rows() @ np.concatenate([z, x_in]))

    def region_now(self) -> Region:
        """Contact region of the current vec (call after changing z or ext directly)."""
        if not self._contacts:
            return ()
        with self._numbers.state_branches():
            return self._classify(self._rel @ self.vec)

    def outputs_now(self, v: float) -> np.ndarray:
        """The unit's outputs for the current state and inputs, at τ = 0."""
        self.region = self.region_now()
        x = np.concatenate([self.z, self.x_in()])
        return self._outputs(self.region, v) @ self.basis_matrix(self.region, v) @ x

    # -- stepping ----------------------------------------------------------------
    def _fast(self, v: float, h: float) -> tuple[np.ndarray, StepMatrix]:
        """T @ vec of the current region: exact at a constant speed, interpolated in 1/v while v changes.

        At a constant speed and step the previous step's matrix and result buffer are
        reused without a cache lookup or an allocation.
        """
        region = self.region
        last = self._last
        if last[0] == region and last[1] == v and last[2] == h:
            sm = last[3]
            np.dot(sm.T, self.vec, out=sm.res)
            return sm.res, sm
        sm = self._cache.get((region, v, h))
        if sm is not None:
            self._last = (region, v, h, sm)
            return sm.T @ self.vec, sm
        if self.v_last is None or v == self.v_last:
            sm = self.step_matrix(region, v, h)
            return sm.T @ self.vec, sm
        g = math.log1p(SPEED_GRID)
        j = math.floor(math.log(v) / g)
        va, vb = math.exp(j * g), math.exp((j + 1) * g)
        sa, sb = self.step_matrix(region, va, h), self.step_matrix(region, vb, h)
        w = (1.0 / v - 1.0 / va) / (1.0 / vb - 1.0 / va)
        ra = sa.T @ self.vec
        return ra + w * (sb.T @ self.vec - ra), sa

    def _clear(self, region: Region, chk: list[float], half: float) -> bool:
        """Quick sufficient test that a step stays in ``region``: switch values at 0, h/2, h in ``chk``.

        Bounds the cubic Hermite through the three samples (|p| ≤ max|p_i| + 4/27·τ·(|m_a| + |m_b|)
        per half); if it cannot decide, the caller runs the full region and graze tests.
        """
        nc3 = 3 * len(self._contacts)
        for k, (_, _, law) in enumerate(self._contacts):
            i = 3 * k
            y0, v0, a0 = chk[i], chk[i + 1], chk[i + 2]
            ym, vm, am = chk[nc3 + i], chk[nc3 + i + 1], chk[nc3 + i + 2]
            y1, v1, a1 = chk[2 * nc3 + i], chk[2 * nc3 + i + 1], chk[2 * nc3 + i + 2]
            side = region[k]
            c = (4.0 / 27.0) * half
            if side == 0:
                if max(abs(y0), abs(ym), abs(y1)) + c * (abs(v0) + 2.0 * abs(vm) + abs(v1)) > law.delta:
                    return False
            else:
                kr, cr, d = law.k_r, law.c_r, law.delta
                f0, fm, f1 = (kr * (side * y - d) + cr * side * yd for y, yd in ((y0, v0), (ym, vm), (y1, v1)))
                slope = abs(kr * v0 + cr * a0) + 2.0 * abs(kr * vm + cr * am) + abs(kr * v1 + cr * a1)
                if min(f0, fm, f1) - c * slope < 0.0 or side * ym <= d or side * y1 <= d:
                    return False
        return True

    def step(self, v: float, h: float) -> tuple[np.ndarray, int]:
        """Advance the state by h (s) at speed v (m/s) with the current inputs ``ext``.

        Returns (outputs at the step end, number of contact events located); the
        state ``z`` and ``region`` are updated in place. Raises :class:`StepError`
        on a non-finite result.
        """
        res, sm = self._fast(v, h)
        self.v_last = v
        r0 = res[0] if sm.n_z else res.sum()
        if r0 - r0 != 0.0:  # a NaN or inf anywhere in vec reaches every row of the product
            raise StepError("non-finite state or output")
        n_z, n_out = sm.n_z, sm.n_out
        if self._contacts:
            region = self.region
            if not self.stays(region, res[n_z + n_out:len(res) - 4 * sm.n_trk].tolist(), h):
                z1, out, events, self.region = self._step_with_events(self.z.copy(), self.x_in(), region, v, h)
                self.z[:] = z1
                self._extrema()
                return out, events
        if self.tracked:
            k2 = 2 * len(self.tracked)
            trk = res[len(res) - 2 * k2:]
            self.pieces = [(h, trk[:k2].copy(), trk[k2:].copy())]
            self._extrema()
        if res is sm.res:
            np.copyto(self.z, sm.z1)
            return sm.out, 0
        self.z[:] = res[:n_z]
        return res[n_z:n_z + n_out], 0

    def stays(self, region: Region, chk: list[float], h: float) -> bool:
        """True if a step of h (s) with the switch values ``chk`` at 0, h/2, h (StepMatrix.chk) stays in
        ``region`` (the fast path's result holds); False if the slow path must locate an event."""
        if self._free_clear(chk, h) if self._single and not region[0] else self._clear(region, chk, 0.5 * h):
            return True
        k3 = 3 * len(self._contacts)
        c0, cm, c1 = chk[:k3], chk[k3:2 * k3], chk[2 * k3:]
        return not (self._classify(c1, 3) != region or self._classify(cm, 3) != region
                    or self._suspect(region, c0, cm, 0.5 * h) or self._suspect(region, cm, c1, 0.5 * h))

    def _extrema(self) -> None:
        """trk_min, trk_max of the tracked outputs from the cubic Hermite of each piece of the last step."""
        k = len(self.tracked)
        lo, hi = self.trk_min, self.trk_max
        for j in range(k):
            best_lo, best_hi = math.inf, -math.inf
            for tau, a, b in self.pieces:
                p_lo, p_hi = hermite_extrema(a[j], a[k + j], b[j], b[k + j], tau)
                best_lo, best_hi = min(best_lo, p_lo), max(best_hi, p_hi)
            lo[j], hi[j] = best_lo, best_hi

    def tracked_now(self, v: float) -> np.ndarray:
        """Values, then rates, of the tracked outputs for the current state and inputs, at τ = 0."""
        self.region = self.region_now()
        return self._region_data(self.region, v).TR @ np.concatenate([self.z, self.x_in()])

    def _free_clear(self, chk: list[float], h: float) -> bool:
        """:meth:`_clear` for one contact in the free region (the common case), inlined."""
        y0, v0, _, ym, vm, _, y1, v1, _ = chk
        return (max(abs(y0), abs(ym), abs(y1)) + (2.0 / 27.0) * h * (abs(v0) + 2.0 * abs(vm) + abs(v1))
                <= self._delta)

    def _advance(self, z: np.ndarray, x_in: np.ndarray, region: Region, v: float, tau: float) -> np.ndarray:
        if tau <= 0.0:
            return z
        Phi, G = self._transition(region, v, tau)
        return Phi @ z + G @ x_in

    # -- slow path: events inside a step ---------------------------------------------
    def _prober(self, z0: np.ndarray, x0: np.ndarray, region: Region, v: float) -> Callable[[float], _Probe]:
        """probe(τ): the exact solution of ``region`` from (z0, x0) at τ."""
        rd = self._region_data(region, v)
        n2 = 2 * self.n
        d1 = self._D @ x0
        d2 = self._D @ d1
        d3 = self._D @ d2
        lx = rd.L @ x0

        def probe(tau: float) -> _Probe:
            if tau == 0.0:
                z, x = z0, x0
            else:
                Phi, Gam = step_maps(rd.aug, n2, tau)
                z = Phi @ z0 + Gam @ lx
                x = x0 + tau * (d1 + tau * (0.5 * d2 + (tau / 6.0) * d3))
            sw = rd.SW @ np.concatenate([z, x])
            return _Probe(tau, z, x, sw, self._classify(sw, 3))

        return probe

    def _switch(self, region: Region, lo: _Probe, hi: _Probe) -> Callable[[_Probe], tuple[float, float]]:
        """Smooth switching function g (< 0 in ``region``) and its τ-derivative for the change lo → hi."""
        k = next(i for i, (a, b) in enumerate(zip(region, hi.region)) if a != b)
        law = self._contacts[k][2]
        kr, cr, delta = law.k_r, law.c_r, law.delta
        i = 3 * k
        if region[k] == 0:
            s = float(hi.region[k])
            if s * lo.sw[i] - delta <= 0.0:
                return lambda p: (s * p.sw[i] - delta, s * p.sw[i + 1])
            return lambda p: (kr * (s * p.sw[i] - delta) + cr * s * p.sw[i + 1],
                              s * (kr * p.sw[i + 1] + cr * p.sw[i + 2]))
        s = float(region[k])
        return lambda p: (-(kr * (s * p.sw[i] - delta) + cr * s * p.sw[i + 1]),
                          -s * (kr * p.sw[i + 1] + cr * p.sw[i + 2]))

    def _locate(self, probe: Callable[[float], _Probe], region: Region, lo: _Probe, hi: _Probe,
                tol: float) -> _Probe:
        """First point after the region change in (lo, hi], within ``tol``: safeguarded Newton."""
        g = self._switch(region, lo, hi)
        g_lo, _ = g(lo)
        g_hi, _ = g(hi)
        # regula falsi start, else the midpoint
        tau = lo.tau + (hi.tau - lo.tau) * (-g_lo) / (g_hi - g_lo) if g_hi > g_lo else 0.5 * (lo.tau + hi.tau)
        width_prev, stall = hi.tau - lo.tau, 0
        for _ in range(200):
            tau = min(max(tau, lo.tau + 0.25 * tol), hi.tau - 0.25 * tol)
            p = probe(tau)
            if p.region == region:
                lo = p
            else:
                hi = p
            width = hi.tau - lo.tau
            if width <= tol:
                break
            stall = stall + 1 if width > 0.5 * width_prev else 0
            width_prev = width
            gv, gd = g(p)
            newton = tau - gv / gd if gd != 0.0 else math.nan
            if stall < 3 and lo.tau < newton < hi.tau:
                # land just beyond the predicted root, so that the next probe closes the bracket
                tau = newton + (0.5 * tol if newton > tau else -0.5 * tol)
            else:
                tau, stall = 0.5 * (lo.tau + hi.tau), 0
        return hi

    def _first_event(self, probe: Callable[[float], _Probe], region: Region, start: _Probe, end: _Probe,
                     tol: float) -> tuple[_Probe | None, _Probe]:
        """(the first event point, or None; the end sample) of the exact solution of ``region``."""

        def examine(a: _Probe, b: _Probe, depth: int) -> _Probe | None:
            if b.region != region:
                return self._locate(probe, region, a, b, tol)
            if depth >= MAX_REFINE or not self._suspect(region, a.sw, b.sw, b.tau - a.tau):
                return None
            m = probe(0.5 * (a.tau + b.tau))
            return examine(a, m, depth + 1) or examine(m, b, depth + 1)

        mid = probe(0.5 * end.tau)
        return examine(start, mid, 0) or examine(mid, end, 0), end

    def _step_with_events(self, z, x_in, region, v, h):
        t_done, events = 0.0, 0
        tol = EVENT_RTOL * h
        self.pieces = []
        while True:
            rest = h - t_done
            probe = self._prober(z, x_in, region, v)
            start = probe(0.0)
            event, end = self._first_event(probe, region, start, probe(rest), tol)
            rd = self._region_data(region, v)
            if self.tracked:  # one-sided values and rates of this piece, in its own region
                stop = end if event is None else event
                self.pieces.append((stop.tau, rd.TR @ np.concatenate([z, x_in]),
                                    rd.TR @ np.concatenate([stop.z, stop.x])))
            if event is None:
                out = self._outputs(region, v) @ rd.B @ np.concatenate([end.z, end.x])
                return end.z, out, events, region
            events += 1
            if events > MAX_EVENTS_PER_STEP:
                raise StepError(f"more than {MAX_EVENTS_PER_STEP} contact events in one step of {h} s")
            z, x_in, region = event.z, event.x, event.region
            t_done += event.tau

    # -- nonlinear stepping (optional force laws) ------------------------------------------
    def step_nonlinear(self, v: float, h: float, extra: Callable[[np.ndarray, np.ndarray], np.ndarray],
                       substeps: int) -> tuple[np.ndarray, np.ndarray]:
        """Advance by h (s) with classical Runge–Kutta substeps of the full equations.

        The flange contact and the extra generalised force ``extra(z, x_in)`` (n,)
        are evaluated at every stage; the inputs follow their Taylor polynomials.
        Returns (the linear part of the outputs at the end, the inputs x_in at the end);
        ``z`` and ``region`` are updated. For laws that are not piecewise linear
        (creep saturation); the default path is :meth:`step`.
        """
        m, lay, n = self.model, self.lay, self.n
        K, C, K_in, C_in, B = m.K, m.C(v), m.K_in, m.C_in(v), m.B_force
        x0 = self.x_in()
        d1 = self._D @ x0
        d2 = self._D @ d1
        d3 = self._D @ d2
        su, sud, sf = lay.u(0), lay.u(1), lay.f(0)
        minv = self._minv

        def inputs(tau: float) -> np.ndarray:
            return x0 + tau * (d1 + tau * (0.5 * d2 + (tau / 6.0) * d3))

        def rhs(tau: float, z: np.ndarray) -> np.ndarray:
            x = inputs(tau)
            q, qd, u, ud = z[:n], z[n:], x[su], x[sud]
            f = -(K @ q + C @ qd + K_in @ u + C_in @ ud) + B @ x[sf] + extra(z, x)
            for iy, ir, law in self._contacts:
                f[iy] += law.flange(q[iy] - u[ir], qd[iy] - ud[ir])
            return np.concatenate([qd, minv * f])

        z = self.z.copy()
        dt = h / substeps
        for k in range(substeps):
            t = k * dt
            k1 = rhs(t, z)
            k2 = rhs(t + 0.5 * dt, z + 0.5 * dt * k1)
            k3 = rhs(t + 0.5 * dt, z + 0.5 * dt * k2)
            k4 = rhs(t + dt, z + dt * k3)
            z = z + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if not np.all(np.isfinite(z)):
            raise StepError("non-finite state")
        x_end = inputs(h)
        self.z[:] = z
        self.region = self.region_of(z, x_end)
        self.v_last = v
        out = self._outputs(self.region, v) @ self.basis_matrix(self.region, v) @ np.concatenate([z, x_end])
        return out, x_end

    # -- exponential stepping (a nonlinear residual on an exact linear part) ----------------------------
    def exponential_maps(self, region: Region, v: float, h: float) -> ExponentialMaps:
        """The cached :class:`ExponentialMaps` of a step of h (s) in ``region`` at speed v (m/s)."""
        key = (region, v, h)
        last = self._exp_last
        if last[0] == key:
            return last[1]
        hit = self._exp_cache.get(key)
        if hit is not None:
            self._exp_cache.move_to_end(key)
            self._exp_last = (key, hit)
            return hit
        n = self.n
        rd = self._region_data(region, v)
        Phi, Gam = step_maps(rd.aug, 2 * n, h)
        minv = self._minv
        maps = ExponentialMaps(Phi, Gam @ rd.L, Gam[:, :n] * minv, Gam[:, n:2 * n] * (minv / h),
                               self._shift_matrix(h))
        self._exp_cache[key] = maps
        self._exp_last = (key, maps)
        if len(self._exp_cache) > CACHE_SIZE:
            self._exp_cache.popitem(last=False)
        return maps

    def step_exponential(self, v: float, h: float, residual: Callable[[list[float], list[float]], Sequence[float]],
                         tol: Sequence[float], max_halvings: int) -> tuple[np.ndarray, np.ndarray, int]:
        """Advance by h (s) with the exponential Runge–Kutta method ETD2RK (Cox & Matthews 2002).

        The block's linear equations (region and speed as :meth:`step`, the inputs on their Taylor
        polynomials) are stepped exactly with cached matrix exponentials (:meth:`exponential_maps`); the
        generalised force ``residual(z, x_in)`` (n values; z and x_in as lists of floats) beyond them is
        taken linear in time between its values at the start and at an Euler predictor of the end, each
        integrated exactly:

            r0 = r(z0, x0),  z_E = Φ z0 + GL x0 + G0 r0,  r1 = r(z_E, S x0),  z(h) = z_E + G1 (r1 - r0)

        (two evaluations of r). The correction δ = G1 (r1 - r0) is the embedded estimate of the local
        error of the first-order z_E; a step whose max |δ_i| / tol_i exceeds 1 is done as two halves
        instead, each tested the same way, at most ``max_halvings`` times deep (then accepted as it is).
        The block's region must not change inside the step (no piecewise-linear contact: k_r = 0).
        Returns (the linear part of the outputs at the end, the inputs x_in at the end, the number of
        halvings done); ``z`` and ``region`` are updated.
        """
        n2 = 2 * self.n
        end, halvings = self.exponential_advance(self.z.tolist() + self.x_in().tolist(), v, h,
                                                 lambda w: residual(w[:n2], w[n2:]), tol, max_halvings)
        if not all(map(math.isfinite, end[:n2])):
            raise StepError("non-finite state")
        w = np.array(end)
        x_end = w[n2:]
        self.z[:] = w[:n2]
        self.v_last = v
        out = self._output_rows(self.region, v) @ w
        return out, x_end, halvings

    def exponential_advance(self, w: list[float], v: float, h: float,
                            residual: Callable[[list[float]], Sequence[float]],
                            tol: Sequence[float], max_halvings: int) -> tuple[list[float], int]:
        """The arithmetic of :meth:`step_exponential` on Python floats: ([z; x_in] at h, halvings done)
        from w = [z; x_in] at the step start, in the current region, with ``residual`` a function of
        [z; x_in]; nothing of the stepper is changed (the caller checks the end for finiteness). The
        first half of a halved step reuses the whole step's r0 (the same value: the residual is a
        function of its arguments)."""
        region = self.region
        n2 = 2 * self.n
        halvings = 0
        maps_of = self.exponential_maps
        pair = self.n == 2  # G1 (r1 - r0) written out: the sum() of the products in the same order

        def advance(w: list[float], tau: float, depth: int, r0: Sequence[float] | None = None) -> list[float]:
            """[z; x_in] at τ from w = [z; x_in] at 0 (the products on Python floats where they are small)."""
            nonlocal halvings
            maps = maps_of(region, v, tau)
            if r0 is None:
                r0 = residual(w)
            lin = (maps.flow @ np.array([*w, *r0])).tolist()  # [Φ z0 + GL x0 + G0 r0; S x0]
            if pair:
                a, b = residual(lin)
                d0, d1 = a - r0[0], b - r0[1]
                delta = [0.0 + g0 * d0 + g1 * d1 for g0, g1 in maps.g1]
            else:
                dr = list(map(sub, residual(lin), r0))
                delta = [sum(map(mul, row, dr)) for row in maps.g1]
            if depth < max_halvings and exponential_error(delta, tol) > 1.0:
                halvings += 1
                return advance(advance(w, 0.5 * tau, depth + 1, r0), 0.5 * tau, depth + 1)
            lin[:n2] = map(add, lin, delta)
            return lin

        return advance(w, h, 0), halvings

    def _output_rows(self, region: Region, v: float) -> np.ndarray:
        """The unit's outputs over [z; x_in] at τ = 0 in ``region`` (cached with the region data)."""
        key = (region, v)
        hit = self._out_rows.get(key)
        if hit is None:
            hit = self._out_rows[key] = self._outputs(region, v) @ self.basis_matrix(region, v)
            if len(self._out_rows) > CACHE_SIZE:
                self._out_rows.popitem(last=False)
        return hit


@dataclass(frozen=True, eq=False)
class ExponentialMaps:
    """The cached maps of one exponential step of h (s) in one region at one speed (z = [q, q̇]):

    ``Phi`` (2n × 2n) = e^{Ah}, ``GL`` (2n × n_in): the exact response to the inputs' Taylor
    polynomials, z_lin(h) = Φ z0 + GL x_in; ``G0``, ``G1`` (2n × n): the response to a generalised
    force r(τ) = r0 + τ/h (r1 - r0) on the own coordinates, z(h) = z_lin(h) + G0 r0 + G1 (r1 - r0)
    (G0 = Γ0 M⁻¹, G1 = Γ1 M⁻¹ / h, Γk of :mod:`bogie_core.discrete`); ``S`` (n_in × n_in): the
    inputs' shift to τ = h, x_in(h) = S x_in. ``flow`` = [[Φ, GL, G0], [0, S, 0]] does all three on
    [z; x_in; r0] in one product; ``g1`` is G1 as nested lists (rows), for its product on Python floats.
    """

    Phi: np.ndarray
    GL: np.ndarray
    G0: np.ndarray
    G1: np.ndarray
    S: np.ndarray

    def __post_init__(self) -> None:
        n2, n_in = self.Phi.shape[0], self.S.shape[0]
        flow = np.zeros((n2 + n_in, n2 + n_in + self.G0.shape[1]))
        flow[:n2, :n2], flow[:n2, n2:n2 + n_in], flow[:n2, n2 + n_in:] = self.Phi, self.GL, self.G0
        flow[n2:, n2:n2 + n_in] = self.S
        object.__setattr__(self, "flow", flow)
        object.__setattr__(self, "g1", self.G1.tolist())


def exponential_error(delta: Sequence[float], tol: Sequence[float]) -> float:
    """The error measure of an exponential step: max |δ_i| / tol_i of its embedded estimate δ."""
    return max(map(truediv, map(abs, delta), tol))


def energy(model: Model, z: np.ndarray) -> float:
    """Kinetic plus linear elastic energy (J) of state z = [q, q̇] (no contact, no creep)."""
    n = model.n
    q, qd = z[:n], z[n:]
    return 0.5 * float(qd @ model.M @ qd + q @ model.K @ q)
