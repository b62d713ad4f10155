"""Linear studies of the paper's §1.2 and §3 on the core model (no co-simulation needed).

* :func:`fy_sweep`: linear critical speed against the drive suspension frequency
  f_y for several damping ratios ξ_y (paper Fig. 2 style), with the no-drive
  and rigid limits, and the drive's and frame's lateral amplitudes in the mode
  that goes unstable (paper Fig. 4 style);
* :func:`hunting_frequency_map`: the hunting frequency against speed for several
  conicities (paper Fig. 12), from the eigenvalues of the bogie without drive
  and from Klingel's kinematic formula.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from bogie_core.bogie import CONFIGURATIONS, bogie_model
from bogie_core.linear import Mode, critical_speed, klingel_frequency, least_damped_oscillatory
from bogie_core.multibody import Model
from bogie_core.parameters import BogieParams, Drive, ModalDrive


def mode_amplitudes(mode: Mode) -> dict[str, float]:
    """Lateral amplitudes of the front drive, the frame and drive − frame in ``mode``, per unit
    lateral amplitude of the front wheelset (the excitation of the absorber picture)."""
    q = dict(zip(mode.dof_names, mode.shape))
    w = abs(q["wheelset_front.y"])
    return {"drive_lateral_ratio": abs(q["drive_front.y"]) / w, "frame_lateral_ratio": abs(q["frame.y"]) / w,
            "drive_frame_relative_ratio": abs(q["drive_front.y"] - q["frame.y"]) / w}


def swept_drive(base: Drive, f_y: float, xi_y: float) -> ModalDrive:
    """The modal drive of suspension frequency ``f_y`` (Hz) and damping ratio ``xi_y`` with the mass
    (kg) and yaw inertia (kg m²) of ``base``."""
    return ModalDrive(f_y, xi_y, base.m_d, base.I_d)


def fy_sweep(p: BogieParams, xis: Sequence[float], fys: Sequence[float], v_max: float = 200.0,
             progress: Callable[[int, int], None] | None = None,
             drives: tuple[Drive, Drive] = (ModalDrive(), ModalDrive()),
             linearise: Callable[[Model], Model] | None = None) -> list[dict]:
    """Rows {xi_y, f_y_hz, critical_speed_kmh, hunting_frequency_hz, unstable_mode, drive_lateral_ratio,
    frame_lateral_ratio, drive_frame_relative_ratio} (None: stable up to v_max, m/s) of the bogie ``p``
    with both drives at each (f_y, ξ_y) (:func:`swept_drive` of ``drives``, front and rear); the ratios
    are :func:`mode_amplitudes` of the mode that goes unstable, at the critical speed. ``linearise``
    maps each model to the one analysed (a profile contact linearised; None: the conicity model)."""
    contact = linearise or _same
    rows = []
    total, done = len(xis) * len(fys), 0
    none = dict.fromkeys(("drive_lateral_ratio", "frame_lateral_ratio", "drive_frame_relative_ratio"))
    for xi in xis:
        for fy in fys:
            front, rear = (swept_drive(d, fy, xi) for d in drives)
            cs = critical_speed(contact(bogie_model(p, "flexible", front, rear)), v_max)
            rows.append({"xi_y": xi, "f_y_hz": fy, "critical_speed_kmh": cs.speed_kmh,
                         "hunting_frequency_hz": cs.mode.frequency_hz if cs.mode else None,
                         "unstable_mode": cs.mode.label if cs.mode else None,
                         **(mode_amplitudes(cs.mode) if cs.mode else none)})
            done += 1
            if progress:
                progress(done, total)
    return rows


def limits(p: BogieParams, v_max: float = 200.0, drives: tuple[Drive, Drive] = (ModalDrive(), ModalDrive()),
           linearise: Callable[[Model], Model] | None = None) -> dict[str, float | None]:
    """Critical speeds (km/h) of the bogie ``p`` without drives and with ``drives`` fixed to the frame
    (``linearise``: as for :func:`fy_sweep`)."""
    contact = linearise or _same
    return {case: critical_speed(contact(bogie_model(p, case, *drives)), v_max).speed_kmh
            for case in ("none", "rigid")}


def _same(model: Model) -> Model:
    return model


def hunting_frequency_map(p: BogieParams, speeds_kmh: Sequence[float], conicities: Sequence[float]) -> list[dict]:
    """Rows {lambda_e, speed_kmh, hunting_hz (eigenvalue, no-drive bogie), klingel_wheelset_hz, klingel_bogie_hz}.

    The eigenvalue column is the least-damped oscillatory mode below 5 Hz.
    """
    rows = []
    for lam in conicities:
        q = p.with_(lambda_e=lam)
        model = bogie_model(q, "none")
        for v_kmh in speeds_kmh:
            v = v_kmh / 3.6
            mode = least_damped_oscillatory(model, v, f_max_hz=5.0)
            rows.append({"lambda_e": lam, "speed_kmh": v_kmh, "hunting_hz": mode.frequency_hz,
                         "klingel_wheelset_hz": klingel_frequency(q, v),
                         "klingel_bogie_hz": klingel_frequency(q, v, bogie=True)})
    return rows


def default_fy_grid() -> np.ndarray:
    """f_y from 0.5 to 15 Hz, dense around the hunting frequency, Hz."""
    return np.unique(np.concatenate([np.arange(0.5, 5.0, 0.25), np.arange(5.0, 15.01, 1.0)]))


#: Default upper end of the critical-speed search of ``bogie-cosim stability``, km/h.
STABILITY_VMAX_KMH = 600.0
#: Default speed range of ``bogie-cosim rootlocus``, km/h.
ROOTLOCUS_VMIN_KMH, ROOTLOCUS_VMAX_KMH = 20.0, 500.0


def configuration_models(p: BogieParams, front: ModalDrive, rear: ModalDrive) -> list[tuple[str, str, Model]]:
    """[(case, label, model)] of the six configurations of docs/model.md §6 (their own drives where they fix one)."""
    return [(c.case, f"{n}: {c.label}", bogie_model(p, c.case, c.front or front, c.rear or rear))
            for n, c in CONFIGURATIONS.items()]


def stability_record(case: str, label: str, model: Model, v_max: float) -> dict:
    """The JSON record of one model: critical speed (search up to v_max, m/s) and the mode that goes unstable."""
    cs = critical_speed(model, v_max)
    mode = cs.mode
    return {
        "case": case,
        "label": label,
        "critical_speed_kmh": cs.speed_kmh,
        "critical_speed_ms": cs.speed,
        "hunting_frequency_hz": mode.frequency_hz if mode else None,
        "unstable_mode": mode.label if mode else None,
        "dominant_body": mode.dominant_body if mode else None,
        "body_shares": {k: round(v, 4) for k, v in mode.shares.items()} if mode else None,
        "vmax_kmh": v_max * 3.6,
    }
