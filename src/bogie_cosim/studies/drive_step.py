"""Step-size study of the physical drive's coupling (docs/drive.md, "Step size").

With the rubber joint J almost a pivot (k_j = 1e8 N/m) the drive rocks on the
joint at 55–70 Hz, and that mode spans the drive–frame interface: the force
the DriveUnit returns to the frame is k_j times a tiny relative displacement.
The co-simulation is stable only while the macro step resolves that mode.
This study co-simulates the bogie with two physical drives after a small
disturbance on ideal track (linear regime) and compares the frame's lateral
displacement and the front track shift force with the exact monolithic
response (matrix exponential), for each step, algorithm and stepping order.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from bogie_core.bogie import bogie_model
from bogie_core.drive_frequency import drive_natural_frequencies
from bogie_core.monolithic import simulate_linear
from bogie_core.parameters import DRIVE_PRESETS, BogieParams

from .drive_common import run_case

#: Stepping orders of the Gauss–Seidel master: the system default, and the drives before the frame.
ORDERS = {
    "default": ["wheelset_front", "wheelset_rear", "frame", "drive_front", "drive_rear"],
    "drives-first": ["wheelset_front", "wheelset_rear", "drive_front", "drive_rear", "frame"],
}
STEPS = (0.001, 0.002, 0.0025, 0.004, 0.005)
#: Relative error (max norm) below which a stable run counts as accurate.
ACCURATE = 1e-2


@dataclass(frozen=True)
class StepCase:
    """One study point and its result; errors are max |cosim - exact| / max |exact|."""

    drive: str
    k_j: float
    algorithm: str
    order: str
    step_s: float
    stable: bool
    err_frame_y: float | None
    err_H_front: float | None

    @property
    def accurate(self) -> bool:
        """Stable and both errors below :data:`ACCURATE`."""
        return self.stable and max(self.err_frame_y, self.err_H_front) < ACCURATE


def step_study(drive: str, scenario: str | Path, fmu_dir: str | Path, steps=STEPS,
               algorithms=("gauss-seidel", "jacobi"), orders=("default", "drives-first"),
               k_j: float | None = None, speed_kmh: float = 160.0, t_end: float = 4.0,
               y0: float = 1e-3) -> list[StepCase]:
    """Co-simulate drive ``drive`` (both axles) for every step/algorithm/order; compare with the exact response.

    ``scenario`` is a physical-drive scenario (e.g. scenarios/physical_drive_A.toml);
    ``k_j`` replaces the joint stiffness (default Table 2/MODEL.md 1e8 N/m).
    Speed and disturbance ``y0`` (m, front wheelset) keep the run linear.
    """
    d = DRIVE_PRESETS[drive] if k_j is None else replace(DRIVE_PRESETS[drive], k_j=k_j)
    model = bogie_model(BogieParams(), "flexible", d, d)
    out: list[StepCase] = []
    for step in steps:
        t_end = step * round(t_end / step)  # a whole number of steps
        ref = simulate_linear(model, speed_kmh / 3.6, t_end, step, q0={"wheelset_front.y": y0})
        y_ref, h_ref = ref.coordinate("frame.y"), ref.H[:, 0]
        for alg in algorithms:
            for order in orders if alg == "gauss-seidel" else ("default",):
                changes: dict[str, Any] = {
                    "simulation.step": step, "simulation.stop": t_end, "simulation.algorithm": alg,
                    "simulation.order": ORDERS[order], "output.interval": step, "speed.kmh": speed_kmh,
                    "instances.wheelset_front.parameters.y0": y0,
                    "drives.drive_front.preset": drive, "drives.drive_rear.preset": drive,
                }
                if k_j is not None:
                    changes["drives.drive_front.k_j"] = changes["drives.drive_rear.k_j"] = k_j
                summary, mem = run_case(scenario, changes, fmu_dir, memory=True)
                if summary["status"] != "ok":
                    out.append(StepCase(drive, d.k_j, alg, order, step, False, None, None))
                    continue
                n = min(len(y_ref), len(mem.time))
                e_y = float(np.abs(mem["frame.y"][:n] - y_ref[:n]).max() / np.abs(y_ref).max())
                e_h = float(np.abs(mem["wheelset_front.H"][:n] - h_ref[:n]).max() / np.abs(h_ref).max())
                stable = bool(np.isfinite(e_y) and e_y < 1.0)
                out.append(StepCase(drive, d.k_j, alg, order, step, stable, e_y, e_h))
    return out


def joint_frequency_hz(drive: str, k_j: float | None = None) -> float:
    """Frequency (Hz) of the drive rocking on its joint, frame and wheelset fixed (the upper drive mode)."""
    d = DRIVE_PRESETS[drive] if k_j is None else replace(DRIVE_PRESETS[drive], k_j=k_j)
    return drive_natural_frequencies(d)[-1]
