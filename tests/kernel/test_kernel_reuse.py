"""A simulation run again (a sweep's reconfigured point) reuses its compiled loop while the loop's
signature is unchanged, and makes a new one where it changed (another step size: other
interpolation weights on the same signal layout); either way the results are those of a fresh
simulation, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import orchestrator.kernel as kernel
from bogie_cosim.scenario import load_scenario
from orchestrator.execution import Simulation
from orchestrator.kernel.binding import KernelLoop
from orchestrator.observers import MemoryRecorder

F_Y = ("instances.drive_front.parameters.f_y", "instances.drive_rear.parameters.f_y")


@pytest.fixture
def loops(monkeypatch) -> list:
    """The compiled loop of each run, in order."""
    made = []
    make = kernel.compiled_loop

    def recording(*args, **kwargs):
        made.append(make(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(kernel, "compiled_loop", recording)
    return made


def _system(scenarios, native_dir, f_y: float, step: float = 0.005):
    # a decimation of 2 at every step: the layout is kept, only the Gauss–Seidel weights change with h
    changes = {"simulation.stop": 0.4, "simulation.step": step, "output.interval": 2 * step, F_Y[0]: f_y, F_Y[1]: f_y}
    return load_scenario(scenarios / "paper_bogie.toml", fmu_dir=native_dir, changes=changes).system


def _values(sim: Simulation) -> np.ndarray:
    rec = MemoryRecorder()
    sim.run([rec])
    return rec.values.view(np.int64)


def test_a_reused_simulation_keeps_its_loop_while_it_fits(lib, scenarios, native_dir, loops):
    systems = [_system(scenarios, native_dir, 2.0), _system(scenarios, native_dir, 6.0),
               _system(scenarios, native_dir, 6.0, step=0.0025), _system(scenarios, native_dir, 3.0, step=0.0025)]
    reused = []
    with Simulation(systems[0]) as sim:
        for k, system in enumerate(systems):
            if k:
                sim.reconfigure(system)
            reused.append(_values(sim))
    assert all(isinstance(loop, KernelLoop) for loop in loops)
    assert loops[1] is loops[0]  # other parameters: the same loop
    assert loops[2] is not loops[1]  # another step: other Gauss–Seidel weights, a new loop
    assert loops[3] is loops[2]
    for system, values in zip(systems, reused):
        with Simulation(system) as fresh:
            want = _values(fresh)
        assert values.shape == want.shape and np.array_equal(values, want)
    assert not np.array_equal(reused[1], reused[3])  # the points differ
