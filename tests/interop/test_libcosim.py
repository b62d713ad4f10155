"""OSP libcosim runs our exported SSP with its fixed-step (Jacobi) algorithm, and agrees with our master.

libcosim initialises by N = (number of simulators) Jacobi passes of set-inputs /
get-outputs in initialisation mode, then steps every simulator from the values
at t_n (in worker threads) and transfers the outputs. Our master iterates its
initialisation to a fixed point and, set to Jacobi, steps the same way. The
bogie's initial outputs depend on the inputs through at most three hops
(wheelset y -> frame acceleration -> drive force rate), so both reach the same
fixed point and the recorded outputs agree to rounding: the test asks for 1e-9
of each signal's largest magnitude. Our Gauss–Seidel result is farther away
than that (the coupling error), which shows that the comparison discriminates.

libcosim runs in a subprocess (tests/interop/libcosim_runner.py) so that a crash
in native code fails this test only.
"""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bogie_core.units import DriveUnitModel, FrameUnit, WheelsetUnit
from bogie_cosim.scenario import load_scenario
from bogie_cosim.scenario.ssp import load_ssp_scenario
from orchestrator.execution import Simulation
from orchestrator.observers import MemoryRecorder
from orchestrator.ssp import export_ssp

pytest.importorskip("libcosimpy")

RUNNER = Path(__file__).with_name("libcosim_runner.py")
STEPS, STEP = 400, 0.005
REL = 1e-9


def _ours(ssp: Path, workdir: Path, algorithm: str) -> tuple[list[str], np.ndarray]:
    scenario = load_ssp_scenario(ssp, workdir, [f'simulation.algorithm="{algorithm}"', f"output.interval={STEP}"])
    mem = MemoryRecorder()
    with Simulation(scenario.system) as sim:
        sim.run([mem])
    return mem.names, np.column_stack([mem.time, mem.values])[1:]  # libcosim records after each step


@pytest.fixture(scope="module")
def runs(fmu_dir, scenarios, tmp_path_factory):
    tmp = tmp_path_factory.mktemp("libcosim")
    scenario = load_scenario(scenarios / "paper_bogie.toml", [f"simulation.stop={STEPS * STEP}"], fmu_dir=fmu_dir)
    ssp = export_ssp(scenario.system, tmp / "bogie.ssp")
    out = tmp / "libcosim.csv"
    proc = subprocess.run([sys.executable, str(RUNNER), str(ssp), str(STEPS), str(out)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    with open(out, newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        libcosim = np.array([[float(x) for x in row] for row in reader])
    names, jacobi = _ours(ssp, tmp / "j", "jacobi")
    _, gauss_seidel = _ours(ssp, tmp / "g", "gauss-seidel")
    order = [0, *(1 + names.index(n) for n in header[1:])]
    return header, libcosim, jacobi[:, order], gauss_seidel[:, order]


def _relative(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """max |a - b| per column over max |b| (0 where b is identically 0 and a equals it)."""
    scale = np.abs(b).max(axis=0)
    diff = np.abs(a - b).max(axis=0)
    return np.where(scale > 0, diff / np.where(scale > 0, scale, 1.0), diff)


def test_libcosim_records_every_output_of_every_instance(runs):
    header, libcosim, jacobi, _ = runs
    n_out = 2 * len(WheelsetUnit.OUTPUTS) + len(FrameUnit.OUTPUTS) + 2 * len(DriveUnitModel.OUTPUTS)
    assert libcosim.shape == jacobi.shape == (STEPS, 1 + n_out)
    assert {n.split(".", 1)[0] for n in header[1:]} == {"wheelset_front", "wheelset_rear", "frame",
                                                        "drive_front", "drive_rear"}
    np.testing.assert_allclose(libcosim[:, 0], STEP * np.arange(1, STEPS + 1), rtol=0, atol=1e-12)


def test_libcosim_fixed_step_agrees_with_our_jacobi(runs):
    header, libcosim, jacobi, _ = runs
    rel = _relative(libcosim[:, 1:], jacobi[:, 1:])
    worst = int(np.argmax(rel))
    assert rel.max() <= REL, f"{header[1 + worst]}: {rel[worst]:.3g}"
    # the run did something: the bound initial displacement (1 mm) went round the bogie
    y = header.index("wheelset_rear.y")
    assert np.abs(jacobi[:, y]).max() > 1e-5


def test_the_comparison_discriminates_between_algorithms(runs):
    _, libcosim, _, gauss_seidel = runs
    rel = _relative(libcosim[:, 1:], gauss_seidel[:, 1:])
    assert rel.max() > 100 * REL
