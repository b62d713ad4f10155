"""The compiled loop against the Python loop with each kind of FMU: native C, pythonfmu and a
third-party C FMU (FMI 2.0), Jacobi and Gauss–Seidel. Every output at every step (min, max and
final of the range observer, which sees each step) and every recorded row is the same bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import orchestrator.kernel as kernel
from bogie_cosim.scenario import load_scenario
from orchestrator.execution import Simulation
from orchestrator.kernel.binding import KernelLoop
from orchestrator.kernel.build import KernelUnavailable, built_kernel
from orchestrator.observers import MemoryRecorder, RangeObserver
from orchestrator.system import Connection, Instance, System
from tests.generic_master import fmu_builder
from tests.generic_master.test_third_party import BOTH, real

from .both_loops import results_csv_both


@pytest.fixture(scope="module", autouse=True)
def compiled():
    try:
        built_kernel()
    except KernelUnavailable as e:
        pytest.skip(str(e))


def _both(system: System, calls: list | None = None) -> tuple[tuple, tuple, int]:
    """(records of the compiled loop, of the Python loop, macro steps the compiled loop did); each
    call of the compiled loop is appended to ``calls``."""
    out = []
    done = 0
    run = KernelLoop.run

    def counting(self, *args, **kw):
        nonlocal done
        k = run(self, *args, **kw)
        done += k
        if calls is not None:
            calls.append(k)
        return k

    for enabled in (True, False):
        kernel.ENABLED = enabled
        rec, rng = MemoryRecorder(), RangeObserver()
        try:
            KernelLoop.run = counting
            with Simulation(system) as sim:
                sim.run([rec, rng])
        finally:
            KernelLoop.run = run
            kernel.ENABLED = True
        out.append((rec.time, rec.values, rng.min, rng.max, rng.final))
    return out[0], out[1], done


def _assert_same(fast: tuple, slow: tuple) -> None:
    for a, b in zip(fast[:2], slow[:2]):
        assert a.shape == b.shape and a.view(np.int64).tolist() == b.view(np.int64).tolist()
    for a, b in zip(fast[2:], slow[2:]):
        assert a.keys() == b.keys()
        assert all(np.float64(a[k]).view(np.int64) == np.float64(b[k]).view(np.int64) for k in a
                   if isinstance(a[k], float)), [k for k in a if a[k] != b[k]]


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
@pytest.mark.parametrize("kind", ["native", "pythonfmu"])
def test_the_paper_bogie_runs_bit_identically(request, scenarios, kind, algorithm):
    fmus = request.getfixturevalue("native_dir" if kind == "native" else "fmu_dir")
    stop = 1.0 if kind == "native" else 0.25
    sc = load_scenario(scenarios / "paper_bogie.toml", [f"simulation.stop={stop}",
                                                         f"simulation.algorithm=\"{algorithm}\""], fmu_dir=fmus)
    fast, slow, done = _both(sc.system)
    assert done == sc.system.steps  # the compiled loop did every macro step
    _assert_same(fast, slow)
    assert fast[3]["wheelset_front.y"] > 0  # the bogie moved


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_a_speed_ramp_runs_bit_identically_in_blocks(scenarios, native_dir, algorithm):
    """The speed ramps from 200 to 150 km/h over 0.6 s of a 1 s run: the compiled loop writes the
    ramp's values before each step itself, in blocks, and the records equal the Python loop's, whose
    manipulator writes them before each step."""
    sc = load_scenario(scenarios / "paper_bogie.toml", ["simulation.stop=1.0", f"simulation.algorithm=\"{algorithm}\"",
                                                         "speed = {from_kmh = 200.0, to_kmh = 150.0, start_s = 0.2, "
                                                         "duration_s = 0.6}"], fmu_dir=native_dir)
    calls: list[int] = []
    fast, slow, done = _both(sc.system, calls)
    assert done == sc.system.steps and len(calls) < sc.system.steps // 20  # blocks, not a call per ramp tick
    _assert_same(fast, slow)
    steady = load_scenario(scenarios / "paper_bogie.toml", ["simulation.stop=1.0", "speed.kmh = 200.0",
                                                            f"simulation.algorithm=\"{algorithm}\""],
                           fmu_dir=native_dir)
    kernel.ENABLED = True
    rec = MemoryRecorder()
    with Simulation(steady.system) as sim:
        sim.run([rec])
    assert rec.values.shape == fast[1].shape and not np.array_equal(rec.values, fast[1])  # the ramp acted


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_a_third_party_fmu_runs_bit_identically(tmp_path, algorithm):
    if fmu_builder.compiler() is None:
        pytest.skip("no C compiler")
    d = tmp_path
    src = fmu_builder.ports2(d, "Source", [real("y", 1, "output"), real("der(y)", 2, "output"), real("u", 3, "input")],
                             [(1, 3, 0.5), (2, 3, 0.25)], BOTH)
    sink = fmu_builder.ports2(d, "Sink", [real("u", 1, "input"), real("der(u)", 2, "input"), real("z", 3, "output")],
                              [(3, 1, 0.0)], BOTH)
    system = System({"a": Instance("a", src), "b": Instance("b", sink)},
                    [Connection(("a", "y"), ("b", "u")), Connection(("b", "z"), ("a", "u"))], step=0.01, stop=3.0,
                    algorithm=algorithm, order=["a", "b"])
    fast, slow, done = _both(system)
    assert done == 300
    _assert_same(fast, slow)
    assert fast[3]["b.z"] != 0.0


def test_a_run_writes_the_same_results_csv_and_summary(scenarios, native_dir, tmp_path):
    """``bogie-cosim run``'s observers (peaks, track-shift assessment, ranges, CSV) on the compiled
    loop's blocks: results.csv byte for byte, and every number of summary.json but the timings."""
    sc = load_scenario(scenarios / "paper_bogie.toml", ["simulation.stop=2.0"], fmu_dir=native_dir)
    fast, slow, summary, python = results_csv_both(sc, tmp_path)
    assert fast == slow and fast.count(b"\n") == 202
    assert summary == python
    assert max(summary["max_abs_track_shift_force_kN"]) > 0.1  # the observers saw the run
    assert summary["instability_rms_max_kN"]
