"""The DriveUnit FMU in the physical parameterisation rings at its suspension frequency.

Free decay through fmpy's own co-simulation master (``fmpy.simulate_fmu``): the
inputs (frame and wheelset motion) stay at their start value 0, i.e. frame and
wheelset are held fixed; the damper is removed (c_y = 0) and the drive starts
swung about the joint J. The frequency is measured from the zero crossings of
the FMU's output ``y`` and compared with eq. (12) (k_j → ∞) and, for the
default joint, with the two-mass eigenvalue (finite k_j).
"""

from dataclasses import fields, replace

import numpy as np
import pytest
from fmpy import simulate_fmu

from bogie_core.bogie import drive_elements
from bogie_core.drive_frequency import drive_natural_frequencies, suspension_frequency
from bogie_core.multibody import Body, Model
from bogie_core.parameters import DRIVE_PRESETS, PhysicalDrive

STEP = 0.002
PSI0 = 1e-3  # rad, swing of the drive about its joint at t = 0


def swing_shape(d: PhysicalDrive) -> float:
    """y/ψ (m/rad) of the drive's lower mode with frame and wheelset fixed (σ l_2 for a pivot)."""
    bodies, elements = drive_elements(d, "unit", 0.0)
    model = Model(bodies, elements, prescribed=[Body("frame", 0.0, 1, 1), Body("wheelset_unit", 0.0, 1, 1)])
    lam, vec = np.linalg.eig(np.linalg.solve(model.M, model.K))
    v = vec[:, np.argmin(lam.real)].real
    return v[0] / v[1]


def ring(fmu_dir, d: PhysicalDrive, periods: float = 8.0) -> float:
    """Frequency (Hz) of the free swing of drive ``d`` in the FMU, frame and wheelset fixed."""
    stop = STEP * round(periods / suspension_frequency(d) / STEP)
    start = {f.name: getattr(d, f.name) for f in fields(PhysicalDrive)}
    # swung about the joint: y_J = y0 + (x_J - x_G) psi0 = y0 - sigma l_2 psi0 ≈ 0 (exactly the swing mode)
    start.update(parameterization="physical", x=0.0, psi0=PSI0, y0=swing_shape(d) * PSI0)
    res = simulate_fmu(str(fmu_dir / "DriveUnit.fmu"), stop_time=stop, step_size=STEP, output_interval=STEP,
                       start_values=start, output=["y", "psi", "F_frame"], validate=False)
    t, y = res["time"], res["y"]
    assert np.abs(y).max() == pytest.approx(abs(y[0]), rel=1e-4)  # undamped, one mode: no growth, no decay
    k = np.nonzero(np.sign(y[1:]) != np.sign(y[:-1]))[0]
    crossings = t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
    assert len(crossings) >= 2 * periods - 2
    return (len(crossings) - 1) / (2.0 * (crossings[-1] - crossings[0]))


@pytest.mark.parametrize("name", sorted(DRIVE_PRESETS))
@pytest.mark.parametrize("h", [0.05, 0.2, 0.47])
def test_fmu_rings_at_eq12(fmu_dir, name, h):
    d = replace(DRIVE_PRESETS[name], h=h, c_y=0.0, k_j=1e11)
    f = ring(fmu_dir, d)
    assert f == pytest.approx(suspension_frequency(d), rel=1e-2)
    assert f == pytest.approx(suspension_frequency(d), rel=1e-4)  # in fact much closer


@pytest.mark.parametrize("name", sorted(DRIVE_PRESETS))
def test_finite_joint_rings_slightly_below_eq12(fmu_dir, name):
    """With the default k_j = 1e8 N/m the FMU's swing mode is the two-mass eigenvalue,
    a little below eq. (12); a softer joint lowers it further."""
    d = replace(DRIVE_PRESETS[name], h=0.1, c_y=0.0)
    f_default = ring(fmu_dir, d)
    f_soft = ring(fmu_dir, replace(d, k_j=1e7))
    assert f_default == pytest.approx(drive_natural_frequencies(d)[0], rel=1e-4)
    assert f_soft < f_default < suspension_frequency(d)
    assert suspension_frequency(d) - f_default < 2e-3 * suspension_frequency(d)
