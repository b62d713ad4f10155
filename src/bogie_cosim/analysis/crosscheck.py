"""Cross-check reference files of the FMUs, in the style of the FMI cross-check rules.

For each FMU ``<FMU>`` the folder ``src/<pkg>/doc/`` (bundled into the FMU's
``documentation/``) holds

* ``<FMU>_in.csv``: the inputs over time (``time`` then one column per input);
* ``<FMU>_ref.csv``: reference outputs;
* ``<FMU>_ref.opt``: ``StartTime``, ``StopTime``, ``StepSize`` (the
  communication step) and ``RelTol``, the tolerance the replay is checked to:
  max |FMU - ref| <= RelTol * max |ref| per signal.

The FMU runs alone with its default parameters. Inputs are ramps with their
exact rates: a force ``F`` with ``der(F)``, a kinematic input ``x`` with
``der(x)`` (its ``der(x,2)`` is zero, the start value, and is left out because
cross-check CSV readers split header names at commas). Such inputs are
piecewise linear with kinks on the step grid, so the FMU's input polynomial
over each step is exact and the only difference to the reference is the
integration. The reference does not use the FMU's stepper: it integrates the
unit's equations of motion, M q'' + C(v) q' + K q = -(K_in u + C_in(v) u') + B f,
with scipy's DOP853 (rtol 1e-11) between the kinks, and evaluates the outputs
from the states with the core's contact law and element reactions.
"""

from __future__ import annotations

import csv
import io
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from bogie_core.locomotive import CarBodyParams
from bogie_core.multibody import Model
from bogie_core.parameters import BogieParams, ModalDrive
from bogie_core.units import CarBodyUnit, DriveUnitModel, FrameUnit, WheelsetUnit

#: Communication step, stop time (s) and ramp duration (s) of every case.
STEP, STOP, RAMP = 0.005, 2.0, 0.5
#: Replay tolerance, relative to each signal's largest magnitude.
REL_TOL = 1e-6


@dataclass(frozen=True)
class Ramp:
    """``value`` reached linearly from 0 over [0, duration] (s), then held."""

    value: float
    duration: float = RAMP

    def __call__(self, t: float, left: bool = False) -> tuple[float, float]:
        """(x, dx/dt) at t; the rate is right-continuous (0 from the kink on) unless ``left``."""
        if t < self.duration or (left and t <= self.duration):
            return self.value * t / self.duration, self.value / self.duration
        return self.value, 0.0


@dataclass
class Case:
    """One FMU's cross-check: its unit, the excited ports and the outputs to reference."""

    fmu: str
    package: str
    unit: Callable[[], object]
    v: float
    prescribed: dict[str, Ramp] = field(default_factory=dict)  # "<body>.y"/".psi" -> motion
    forces: dict[str, Ramp] = field(default_factory=dict)  # "<force input>.F"/".M" -> force
    ports: dict[str, str] = field(default_factory=dict)  # excited FMU input -> key in prescribed/forces
    constant_inputs: dict[str, float] = field(default_factory=dict)


CASES = [
    Case("WheelRail", "wheelrail_fmu", lambda: WheelsetUnit(BogieParams(), 1.25), 55.0,
         forces={"drive.F": Ramp(10e3)}, ports={"F_drive": "drive.F"}, constant_inputs={"v": 55.0}),
    Case("BogieFrame", "bogieframe_fmu", lambda: FrameUnit(BogieParams(), (1.25, -1.25)), 1.0,
         forces={"drive1.F": Ramp(10e3), "drive2.F": Ramp(4e3)},
         ports={"drive1.F": "drive1.F", "drive2.F": "drive2.F"}),
    Case("DriveUnit", "driveunit_fmu", lambda: DriveUnitModel(ModalDrive(), 1.25), 1.0,
         prescribed={"frame.y": Ramp(2e-3), "frame.psi": Ramp(1e-3, RAMP / 2)},
         ports={"frame.y": "frame.y", "frame.psi": "frame.psi"}),
    Case("CarBody", "carbody_fmu", lambda: CarBodyUnit(CarBodyParams().m_c, CarBodyParams().I_c,
                                                       CarBodyParams().pivots), 1.0,
         forces={"bogie1.F": Ramp(1e3), "bogie2.M": Ramp(4e3)},
         ports={"bogie1.F": "bogie1.F", "bogie2.M": "bogie2.M"}),
]


def _inputs(model: Model, case: Case, t: float, left: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Prescribed coordinates u, their rates u' and the force vector f at t (``left``: limits from below)."""
    n = model.n
    u, ud = np.zeros(model.n_prescribed), np.zeros(model.n_prescribed)
    for key, ramp in case.prescribed.items():
        body, coord = key.rsplit(".", 1)
        i = model.dof(body, coord) - n
        u[i], ud[i] = ramp(t, left)
    f = np.zeros(2 * len(model.forces))
    names = [g.name for g in model.forces]
    for key, ramp in case.forces.items():
        name, comp = key.rsplit(".", 1)
        f[2 * names.index(name) + (0 if comp == "F" else 1)] = ramp(t, left)[0]
    return u, ud, f


def reference(case: Case) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Times (s) and reference outputs of ``case`` on the step grid."""
    unit = case.unit()
    model: Model = unit.model
    n, v = model.n, case.v
    M_inv = 1.0 / np.diag(model.M)
    K, C, K_in, C_in, B = model.K, model.C(v), model.K_in, model.C_in(v), model.B_force

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        u, ud, f = _inputs(model, case, t)
        q, qd = z[:n], z[n:]
        force = -(K @ q + C @ qd + K_in @ u + C_in @ ud) + B @ f
        force += model.flange_forces(np.concatenate([q, u]), np.concatenate([qd, ud]))
        return np.concatenate([qd, M_inv * force])

    steps = round(STOP / STEP)
    t = np.arange(steps + 1) * STEP
    kinks = sorted({r.duration for r in (*case.prescribed.values(), *case.forces.values())} | {0.0, STOP})
    z = np.zeros((steps + 1, 2 * n))
    z0 = np.zeros(2 * n)
    for a, b in itertools.pairwise(kinks):
        sel = (t >= a - 1e-12) & (t <= b + 1e-12)
        sol = solve_ivp(rhs, (a, b), z0, method="DOP853", t_eval=t[sel], rtol=1e-11, atol=1e-15,
                        first_step=STEP / 10)
        if not sol.success:
            raise RuntimeError(f"{case.fmu}: reference integration failed: {sol.message}")
        z[sel] = sol.y.T
        z0 = sol.y[:, -1]
    return t, _outputs(case, unit, model, t, z)


def _outputs(case: Case, unit, model: Model, t: np.ndarray, z: np.ndarray) -> dict[str, np.ndarray]:
    n, v = model.n, case.v
    out: dict[str, list[float]] = {}

    def put(name: str, value: float) -> None:
        out.setdefault(name, []).append(float(value) + 0.0)  # no -0.0

    for k, tk in enumerate(t):
        q, qd = z[k, :n], z[k, n:]
        u, ud, _ = _inputs(model, case, tk, left=k > 0)  # an output at t_k ends the step before it
        q_all, qd_all = np.concatenate([q, u]), np.concatenate([qd, ud])
        put("y", q[0])
        put("der(y)", qd[0])
        put("psi", q[1])
        put("der(psi)", qd[1])
        if case.fmu == "WheelRail":
            c = model.contacts[0]
            ir = model.dof(c.rail, "y")
            put("H", c.law.track_shift_force(q[0] - q_all[ir], qd[0] - qd_all[ir], q[1], qd[1], v))
            F, M = model.reaction("frame", q_all, qd_all, v)
            put("F_primary", F)
            put("M_primary", M)
        elif case.fmu == "BogieFrame":
            F, M = model.reaction("carbody", q_all, qd_all, v)
            put("carbody.F", F)
            put("carbody.M", M)
        elif case.fmu == "CarBody":
            for k, x in enumerate(unit.x_pivots, start=1):
                put(f"pivot{k}.y", q[0] + x * q[1])
        else:
            F, M = model.reaction("frame", q_all, qd_all, v)
            put("F_frame", F)
            put("M_frame", M)
            i = model.dof("frame", "y")
            put("y_rel", q[0] - (q_all[i] + (unit.x_g - unit.x) * q_all[i + 1]))
    return {k: np.array(vals) for k, vals in out.items()}


def input_table(case: Case) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Times and input columns of ``<FMU>_in.csv``: constants, then each port with its rate."""
    steps = round(STOP / STEP)
    t = np.arange(steps + 1) * STEP
    cols: dict[str, np.ndarray] = {name: np.full_like(t, value) for name, value in case.constant_inputs.items()}
    for port, key in case.ports.items():
        ramp = case.prescribed.get(key) or case.forces[key]
        values = np.array([ramp(tk) for tk in t])
        cols[port] = values[:, 0]
        cols[f"der({port})"] = values[:, 1]
    return t, cols


def csv_text(t: np.ndarray, cols: dict[str, np.ndarray]) -> str:
    """CSV in the cross-check form: header ``time`` and quoted names, values with 17 digits."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    buf.write(",".join(["time", *(f'"{name}"' for name in cols)]) + "\n")
    for k, tk in enumerate(t):
        writer.writerow([repr(float(tk)), *(repr(float(c[k])) for c in cols.values())])
    return buf.getvalue()


def opt_text() -> str:
    """The ``_ref.opt`` content."""
    return f"StartTime, 0.0\nStopTime, {STOP!r}\nStepSize, {STEP!r}\nRelTol, {REL_TOL!r}\n"


def files(case: Case) -> dict[str, str]:
    """File name -> content of the three cross-check files of ``case``."""
    t, cols = input_table(case)
    t_ref, ref = reference(case)
    return {f"{case.fmu}_in.csv": csv_text(t, cols), f"{case.fmu}_ref.csv": csv_text(t_ref, ref),
            f"{case.fmu}_ref.opt": opt_text()}


def read_opt(path: str | Path) -> dict[str, float]:
    """The options of a ``_ref.opt`` file."""
    out = {}
    for line in Path(path).read_text().splitlines():
        if line.strip():
            key, _, value = line.partition(",")
            out[key.strip()] = float(value)
    return out
