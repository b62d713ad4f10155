"""The linear results that docs/locomotive.md publishes, recomputed from the shipped scenario values
(scenarios/locomotive1.toml, locomotive2.toml): the critical speeds against the swing-rod length
and the hunting growth rates of its verification table (tolerance 1.5e-5 1/s, the printed digits).

References: for h > 0 the eigenvalues of the monolithic locomotive (bogie_core.locomotive); for
h = 0 the flexible locomotive with every drive body held rigidly to its frame by a constraint
(q_drive = T q_frame, reduced M, C, K = Tᵀ (·) T, a full mass matrix about the bogie centre),
which does not use the lumping of bogie.rigid_frame. Tolerance: 0.55 km/h, the rounding of the
tables to whole km/h plus the bisection's resolution.
"""

from __future__ import annotations

import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from bogie_core.linear import critical_speed, least_damped_oscillatory
from bogie_core.locomotive import CarBodyParams, Locomotive, locomotive_model
from bogie_core.parameters import BogieParams, PhysicalDrive
from bogie_cosim.scenario import read_with_includes

ROOT = Path(__file__).resolve().parents[2]
V_MAX = 600.0 / 3.6
TOL_KMH = 0.55
#: The tables of docs/locomotive.md: the line that introduces each, and the k_c (N/m) of its
#: "a / b" cells, in order.
TABLES = {
    "Linear critical speed (km/h) against the swing-rod length (k_c = 0.34 kN/mm / k_c = 0)": (0.34e6, 0.0),
    "**Linear critical speed** of the same parameters": (0.0, 0.34e6),
}


def documented_cells() -> list[tuple[int, float, float, float]]:
    """[(locomotive, h in m, k_c in N/m, critical speed in km/h)] of every cell of TABLES."""
    lines = (ROOT / "docs/locomotive.md").read_text().splitlines()
    cells = []
    for intro, k_cs in TABLES.items():
        start = next(i for i, line in enumerate(lines) if line.startswith(intro))
        table = []
        for line in lines[start + 1:]:
            if line.startswith("|"):
                table.append([c.strip() for c in line.strip("|").split("|")])
            elif table:
                break
        header, rows = table[0], table[2:]
        assert header[0] == "h, m", intro
        for row in rows:
            loco = int(re.match(r"locomotive (\d)", row[0]).group(1))
            for h, cell in zip(header[1:], row[1:]):
                for k_c, value in zip(k_cs, cell.split("/")):
                    cells.append((loco, float(h), k_c, float(value)))
    return cells


def scenario_locomotive(n: int, h: float, k_c: float) -> Locomotive:
    """Locomotive n of the shipped scenario with the swing-rod length h (m) and coupling k_c (N/m)."""
    data = read_with_includes(ROOT / f"scenarios/locomotive{n}.toml")
    shared, drive_1 = data["parameters"], data["instances"]["drive_1"]["parameters"]
    bogie = BogieParams(**{k: float(v) for k, v in shared.items() if k in BogieParams.__dataclass_fields__})
    fields = PhysicalDrive.__dataclass_fields__
    drive = PhysicalDrive(**{k: float(v) for k, v in {**shared, **drive_1}.items() if k in fields and k != "sigma"},
                          sigma=int(shared["sigma"]))
    carbody = CarBodyParams(**{k: float(v) for k, v in data["instances"]["carbody"]["parameters"].items()})
    x_axles = (shared["x_axle1"], shared["x_axle2"], shared["x_axle3"])
    return Locomotive.with_drive(bogie, x_axles, carbody, replace(drive, h=h, k_c=k_c))


def constrained_critical_speed(loco: Locomotive) -> float:
    """Critical speed (m/s) of ``loco`` with its drives fixed to the frames by a kinematic constraint.

    The drive's J, S and D elements join points that move together and drop out of Tᵀ K T; the
    hollow-shaft coupling remains between frame and wheelset.
    """
    flexible = replace(loco, drives=tuple(replace(d, h=0.3) for d in loco.drives))
    model = locomotive_model(flexible)
    names = [b.name for b in model.bodies]
    keep = [i for i, name in enumerate(names) if not name.startswith("drive_")]
    T = np.zeros((model.n, 2 * len(keep)))
    column = {names[i]: j for j, i in enumerate(keep)}
    for j, i in enumerate(keep):
        T[2 * i, 2 * j] = T[2 * i + 1, 2 * j + 1] = 1.0
    n_axles = loco.n_axles
    for i, name in enumerate(names):
        if name.startswith("drive_"):
            k = int(name.split("_")[1])
            frame = f"frame_{(k - 1) // n_axles + 1}"
            f = column[frame]
            T[2 * i, 2 * f] = 1.0
            T[2 * i, 2 * f + 1] = model.bodies[i].x - model.body(frame).x
            T[2 * i + 1, 2 * f + 1] = 1.0
    M, K, C0, C1 = (T.T @ X @ T for X in (model.M, model.K, model.C0, model.C1))
    n = M.shape[0]

    def growth(v: float) -> float:
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C0 + C1 / v)]])
        return float(np.linalg.eigvals(A).real.max())

    grid = np.linspace(1.0, V_MAX, 120)
    g = [growth(v) for v in grid]
    for (v0, g0), (v1, g1) in zip(zip(grid, g), zip(grid[1:], g[1:])):
        if g0 <= 0 < g1:
            return brentq(growth, v0, v1, xtol=1e-6)
    return math.inf


CELLS = documented_cells()


def test_the_tables_are_found():
    assert len(CELLS) >= 2 * 2 * (6 + 7)  # two tables, two locomotives, two k_c, their h columns
    assert {h for _, h, _, _ in CELLS} >= {0.0, 0.1, 0.5}


@pytest.mark.parametrize("loco,h,k_c", sorted({(n, h, k_c) for n, h, k_c, _ in CELLS}))
def test_documented_linear_critical_speed(loco, h, k_c):
    vehicle = scenario_locomotive(loco, h, k_c)
    if h == 0.0:
        v_kmh = constrained_critical_speed(vehicle) * 3.6
        assert critical_speed(locomotive_model(vehicle), V_MAX).speed_kmh == pytest.approx(v_kmh, abs=0.01)
    else:
        v_kmh = critical_speed(locomotive_model(vehicle), V_MAX).speed_kmh
    documented = [value for n, hh, kk, value in CELLS if (n, hh, kk) == (loco, h, k_c)]
    assert all(abs(value - v_kmh) <= TOL_KMH for value in documented), (documented, round(v_kmh, 2))


def documented_growth_rates() -> list[tuple[int, float, float, float, float]]:
    """[(locomotive, h in m, co-simulation, Re λ, difference in 1/s)] of the verification table."""
    lines = (ROOT / "docs/locomotive.md").read_text().splitlines()
    start = lines.index("| scenario | co-simulation | Re λ | difference |")
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        name, *values = (c.strip() for c in line.strip("|").split("|"))
        loco = int(re.match(r"locomotive (\d)", name).group(1))
        h = float(re.search(r"h = ([\d.]+)", name).group(1))
        rows.append((loco, h, *(float(v.split()[0].replace("−", "-")) for v in values)))
    return rows


def test_documented_hunting_growth_rates():
    """Re λ of the hunting mode (least-damped oscillatory below 5 Hz) at 200 km/h, Table 2 k_c, to the
    printed 1e-5 1/s (the h = 0 model is checked against the constrained reference above). The
    difference column is co-simulation − Re λ."""
    rows = documented_growth_rates()
    assert {(n, h == 0.0) for n, h, *_ in rows} == {(1, False), (1, True), (2, False), (2, True)}
    for loco, h, cosim, re_lambda, difference in rows:
        vehicle = scenario_locomotive(loco, h, 0.34e6)
        model = locomotive_model(vehicle)
        rate = least_damped_oscillatory(model, 200 / 3.6, 5.0).eigenvalue.real
        assert abs(rate - re_lambda) <= 1.5e-5, (loco, h, re_lambda, rate)
        assert abs(cosim - re_lambda - difference) <= 2e-5 + 0.06 * abs(difference), (loco, h)
