"""The assembled linear bogie (bogie_core.bogie / multibody) against the matrices written out entry
by entry from docs/model.md §3–§6 (eqs. 2–4 of the paper), for configurations 1, 2 and flexible
drives with different front and rear suspensions and non-zero primary damping (which Table 1
leaves at 0, so that its entries are checked too). Tolerance 1e-12 relative to the largest entry;
eigenvalues of the same matrices 1e-9 relative."""

from __future__ import annotations

import numpy as np
import pytest

from bogie_core.bogie import bogie_model
from bogie_core.linear import eigenvalues
from bogie_core.parameters import BogieParams, ModalDrive

P = BogieParams(c_py=3e4, c_px=2e4)
V = 47.0  # m/s
FRONT, REAR = ModalDrive(2.0, 0.3), ModalDrive(3.5, 0.7, m_d=1500.0, I_d=900.0)


def hand_matrices(p: BogieParams, case: str, drives=(None, None), v: float = V):
    """M, C(v), K of docs/model.md written out; DOF order wf.y, wf.ψ, wr.y, wr.ψ, f.y, f.ψ[, df.y, df.ψ, dr.y, dr.ψ]."""
    n = 10 if case == "flexible" else 6
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    m_f, I_f = p.m_f, p.I_f
    if case == "rigid":  # docs/model.md §6, configuration 2
        m_f, I_f = p.m_f + 2 * FRONT.m_d, p.I_f + 2 * (FRONT.I_d + FRONT.m_d * p.b**2)
    kyaw, cyaw = p.k_px * p.l_1**2, p.c_px * p.l_1**2
    for i, x in enumerate((p.b, -p.b)):
        y, s = 2 * i, 2 * i + 1
        M[y, y], M[s, s] = p.m_w, p.I_w
        # eq. (2)-(3): creep, gravity and primary suspension on the wheelset
        K[y, y], K[y, s], K[y, 4], K[y, 5] = p.k_py + p.k_gy, -2 * p.f_eta, -p.k_py, -p.k_py * x
        K[s, y], K[s, s], K[s, 5] = 2 * p.f_xi * p.l_0 * p.lambda_e / p.r_0, kyaw + p.k_gpsi, -kyaw
        C[y, y], C[y, 4], C[y, 5] = 2 * p.f_eta / v + p.c_py, -p.c_py, -p.c_py * x
        C[s, s], C[s, 5] = 2 * p.f_xi * p.l_0**2 / v + cyaw, -cyaw
        # reactions on the frame (§4)
        K[4, y], K[5, y], K[5, s] = -p.k_py, -p.k_py * x, -kyaw
        C[4, y], C[5, y], C[5, s] = -p.c_py, -p.c_py * x, -cyaw
    M[4, 4], M[5, 5] = m_f, I_f
    K[4, 4] = 2 * p.k_py + p.k_sy
    K[5, 5] = 2 * p.k_py * p.b**2 + 2 * kyaw + p.k_sx * p.l_2**2
    C[4, 4] = 2 * p.c_py + p.c_sy
    C[5, 5] = 2 * p.c_py * p.b**2 + 2 * cyaw + p.c_sx * p.l_2**2
    if case == "flexible":  # §5a: drives at the axles, connected to the frame only
        for i, (x, d) in enumerate(zip((p.b, -p.b), drives)):
            w = 2 * np.pi * d.f_y
            k_y, c_y, k_psi, c_psi = w**2 * d.m_d, 2 * d.xi_y * d.m_d * w, w**2 * d.I_d, 2 * d.xi_y * d.I_d * w
            y, s = 6 + 2 * i, 7 + 2 * i
            M[y, y], M[s, s] = d.m_d, d.I_d
            for X, k, kp in ((K, k_y, k_psi), (C, c_y, c_psi)):
                X[y, y], X[y, 4], X[y, 5] = k, -k, -k * x
                X[s, s], X[s, 5] = kp, -kp
                X[4, y], X[5, y], X[5, s] = -k, -k * x, -kp
                X[4, 4] += k
                X[4, 5] += k * x
                X[5, 4] += k * x
                X[5, 5] += k * x**2 + kp
    return M, C, K


@pytest.mark.parametrize("case,drives", [("none", (None, None)), ("rigid", (FRONT, FRONT)),
                                         ("flexible", (FRONT, REAR)), ("flexible", (REAR, FRONT))])
def test_assembly_is_docs_model_written_out(case, drives):
    model = bogie_model(P, case, *drives) if case != "rigid" else bogie_model(P, case, FRONT, FRONT)
    M, C, K = hand_matrices(P, case, drives)
    for name, got, expected in (("M", model.M, M), ("C", model.C(V), C), ("K", model.K, K)):
        np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * np.abs(expected).max(), err_msg=name)
    n = len(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    expected = np.sort_complex(np.linalg.eigvals(A))
    got = np.sort_complex(eigenvalues(model, V))
    np.testing.assert_allclose(got, expected, rtol=0, atol=1e-9 * np.abs(expected).max())
