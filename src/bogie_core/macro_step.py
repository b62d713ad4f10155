"""One macro step of the wheelset unit's sub-step loop as one cached matrix (the composed path).

:meth:`bogie_core.units.WheelsetUnit.step` does a communication step h as m equal sub-steps
h/m; in each, the ports are re-expanded about the sub-step start, the rail input is the cubic
Hermite through the track's values and slopes at the sub-step ends, the block is advanced by the
stepper's cached exact step matrix T (:class:`bogie_core.partition.StepMatrix`), and the EN 14363
low-pass of H (:class:`bogie_core.assessment.ExactLowPass`) is advanced over the sub-step.
Within one contact region at a constant speed all of that is linear in

    X = [vec (the stepper's z, ports, rail coefficients, 1), the track's y_t at the m + 1
         sub-step ends, its slopes dy_t/ds there (irregular tracks only), the low-pass state]

so :class:`MacroStep` multiplies the same maps (T, the port shift, the Hermite coefficients of the
rail, the low-pass's Φ and Γ) together once per (region, speed, h, m): one product per macro step
then gives every sub-step's switch values (for the stepper's region test), tracked values and
rates (for the extrema), and low-pass state (for H_lp and the 2 m mean), and the end state and
outputs. The equations stay where they are: this module only composes the maps the sub-step
loop applies one after the other (tests/fmu/test_wheelrail_fast_path.py compares the two,
and :func:`substep_extrema` with :func:`bogie_core.partition.hermite_extrema`).
"""

from __future__ import annotations

import numpy as np

from .partition import StepMatrix, hermite_extrema

#: Composed macro-step maps kept per unit (least recently used dropped first).
CACHE_SIZE = 16


class MacroStep:
    """The composed map of m sub-steps of length hs: ``res = M @ X`` (layout of X above).

    Per sub-step j, the rows ``j * per_sub`` on hold its switch values (n_chk), its tracked
    values and rates at its start and end (4 n_trk, :class:`StepMatrix` order) and the low-pass
    state at its end (5); then the end state z (n_z) and the linear outputs (n_out).
    """

    def __init__(self, sm: StepMatrix, n_ports: int, track_at: int, irregular: bool, v: float, hs: float,
                 m: int, phi: np.ndarray, gam: np.ndarray) -> None:
        n_z, n_out, n_trk = sm.n_z, sm.n_out, sm.n_trk
        n_vec = sm.T.shape[1]
        n_chk = sm.T.shape[0] - n_z - n_out - 4 * n_trk
        self.m, self.hs, self.n_z, self.n_out, self.n_trk, self.n_chk = m, hs, n_z, n_out, n_trk, n_chk
        n_nodes = m + 1 if irregular else 0
        self.nodes_at = n_vec
        self.lowpass_at = n_vec + 2 * n_nodes
        n_x = self.lowpass_at + 5
        self.n_x = n_x
        T = sm.T
        Tz, Tout = T[:n_z], T[n_z:n_z + n_out]
        Tchk = T[n_z + n_out:n_z + n_out + n_chk]
        Ttrk = T[n_z + n_out + n_chk:]
        # z_j and the low-pass state as rows over X
        Z = np.zeros((n_z, n_x))
        Z[:, :n_z] = np.eye(n_z)
        L = np.zeros((5, n_x))
        L[:, self.lowpass_at:] = np.eye(5)
        # Hermite coefficients of the input cubic through (x0, d0) and (x1, d1) over hs (ExactLowPass.advance)
        F = np.array([[1.0, 0.0, 0.0, 0.0],
                      [0.0, 1.0, 0.0, 0.0],
                      [-6.0 / hs**2, -4.0 / hs, 6.0 / hs**2, -2.0 / hs],
                      [12.0 / hs**3, 6.0 / hs**2, -12.0 / hs**3, 6.0 / hs**2]])
        gam_f = gam @ F
        k = n_trk
        self.per_sub = n_chk + 4 * n_trk + 5
        rows = []
        for j in range(m):
            V = np.zeros((n_vec, n_x))
            V[:n_z] = Z
            e0 = n_z  # ext starts here in vec
            tau = j * hs
            # ports re-expanded about tau (WheelsetUnit._shift_ports): v; frame.y, frame.psi triples; F_drive pair
            V[e0, e0] = 1.0
            for i in (1, 4):
                V[e0 + i, e0 + i:e0 + i + 3] = (1.0, tau, 0.5 * tau * tau)
                V[e0 + i + 1, e0 + i + 1:e0 + i + 3] = (1.0, tau)
                V[e0 + i + 2, e0 + i + 2] = 1.0
            V[e0 + 7, e0 + 7:e0 + 9] = (1.0, tau)
            V[e0 + 8, e0 + 8] = 1.0
            t0 = e0 + track_at
            if irregular:
                # rail coefficients (y0, ẏ0, ÿ0, y⃛0) of the cubic Hermite through (y_j, v d_j), (y_j+1, v d_j+1)
                y0, y1 = self.nodes_at + j, self.nodes_at + j + 1
                d0, d1 = y0 + n_nodes, y1 + n_nodes
                V[t0, y0] = 1.0
                V[t0 + 1, d0] = v
                V[t0 + 2, [y0, d0, y1, d1]] = (-6.0 / hs**2, -4.0 * v / hs, 6.0 / hs**2, -2.0 * v / hs)
                V[t0 + 3, [y0, d0, y1, d1]] = (12.0 / hs**3, 6.0 * v / hs**2, -12.0 / hs**3, 6.0 * v / hs**2)
            else:  # ideal track: the rail coefficients stay as they are
                V[t0:t0 + 4, t0:t0 + 4] = np.eye(4)
            rest = e0 + track_at + 4  # the constant 1 (and anything after the rail coefficients)
            V[rest:, rest:n_vec] = np.eye(n_vec - rest)
            trk = Ttrk @ V
            L = phi @ L + gam_f @ trk[[0, k, 2 * k, 3 * k]]
            rows += [Tchk @ V, trk, L]
            if j == m - 1:
                out = Tout @ V
            Z = Tz @ V
        rows += [Z, out]
        self.M = np.vstack(rows)
        self.res = np.empty(self.M.shape[0])
        self.X = np.zeros(n_x)


def substep_extrema(lo: list[float], hi: list[float], trk: list[float], tau: float) -> None:
    """Fold the extremes over a sub-step of τ (s) into the running ``lo``, ``hi`` (in place).

    ``trk`` holds the k tracked values, their rates, the values and the rates at the end
    (:class:`StepMatrix` order). Per output, exactly what :func:`hermite_extrema` of the cubic
    Hermite through (p0, m0), (p1, m1) gives, computed cheaply when the Bézier control points
    p0 + τm0/3, p1 − τm1/3 lie strictly between the end values (the cubic is then monotone and
    its extremes are the ends), with a margin far above the round-off of hermite_extrema's own
    candidates.
    """
    k = len(lo)
    for i in range(k):
        p0, m0, p1, m1 = trk[i], trk[k + i], trk[2 * k + i], trk[3 * k + i]
        a0, a1 = tau * m0, tau * m1
        if p0 < p1:
            e_lo, e_hi = p0, p1
        else:
            e_lo, e_hi = p1, p0
        margin = 1e-12 * (abs(p0) + abs(p1) + abs(a0) + abs(a1))
        q1, q2 = p0 + a0 / 3.0, p1 - a1 / 3.0
        b_lo, b_hi = e_lo + margin, e_hi - margin
        if not (b_lo < q1 < b_hi and b_lo < q2 < b_hi):
            e_lo, e_hi = hermite_extrema(p0, m0, p1, m1, tau)
        if e_lo < lo[i]:
            lo[i] = e_lo
        if e_hi > hi[i]:
            hi[i] = e_hi
