"""The compiled stepping loop against the Python loop, libcosim and the monolithic reference.

All with the native FMUs (``fmus/native``, ``bogie-cosim build --kind native``), side by side in one
run, medians of interleaved repeats, in CPU seconds of the process that steps (the machine is
shared: the wall clock counts the other processes too), with the load average before and after:

1. **Master**: the same loaded simulation stepped by the compiled loop and by the Python loop
   (``orchestrator.kernel.ENABLED``), per simulated second of stepping (initialisation apart, after
   an untimed run of each case, which builds and checks the compiled loop that the later runs reuse): the
   native paper bogie (Gauss–Seidel 5 ms; also with a speed ramp from 250 to 150 km/h over 9 s, whose
   values the compiled loop writes before each step) and locomotive 1 (Gauss–Seidel 2 ms; the
   implicit-hermite coupling at 5 ms, its implicit_block), bare and with the observers of ``bogie-cosim run`` (peaks,
   track-shift assessment, ranges) plus a CSV of every 10 ms. Targets: ≥ 5× and ≥ 8× (bare, Gauss–Seidel).
2. **libcosim** (if libcosimpy is installed): the paper bogie's SSP with native FMUs, both masters
   recording every output at every step (libcosim's file observer, our CSV), 10 s. Target ≥ 3×.
3. **Monolithic**: the native co-simulation at 5 ms against ``solve_ivp`` at the tolerance that
   matches its decay-rate error (bench_monolithic.py's measure). Stepping only: the co-simulation
   from its first point after initialisation (loading, instantiation and initialisation are
   start-up, printed apart), the reference's ``simulate`` call (without the decay-rate measure).
   Target ≥ 10×.

``--fmu-dir DIR`` (repeatable) takes the native FMUs from DIR instead of fmus/native; with several
folders every section measures each of them, interleaved in the same repeats (e.g. FMUs built from
an earlier checkout beside today's). ``--cases WORD ...`` measures only the master cases whose name
contains a word.

    .venv/bin/python bench/bench_kernel.py [--quick] [--only master|libcosim|monolithic] [--cases NAME...]
        [--fmu-dir DIR ...]
"""

from __future__ import annotations

import argparse
import contextlib
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import FMU_DIR, ROOT, SCENARIO, SteppingClock, libcosim_script, load, median, run_script

import orchestrator.kernel as kernel
from bogie_cosim.run.observers import TrackShiftObserver
from bogie_cosim.run.runner import peak_names
from bogie_cosim.scenario import load_scenario
from bogie_cosim.scenario.vehicle import Vehicle
from orchestrator.execution import Simulation
from orchestrator.kernel.binding import KernelLoop
from orchestrator.kernel.implicit_loop import ImplicitLoop
from orchestrator.observers import CsvRecorder, PeakObserver, RangeObserver

NATIVE = FMU_DIR / "native"
CASES = {"paper bogie, GS 5 ms": (SCENARIO, 10.0, ["simulation.step=0.005"], 5.0),
         "locomotive 1, GS 2 ms": (ROOT / "scenarios" / "locomotive1.toml", 4.0,
                                   ['simulation.algorithm="gauss-seidel"', "simulation.step=0.002"], 8.0),
         "locomotive 1, hermite 5 ms": (ROOT / "scenarios" / "locomotive1.toml", 4.0,
                                        ['simulation.algorithm="implicit-hermite"', "simulation.step=0.005"], None),
         "paper bogie, ramp, GS 5 ms": (SCENARIO, 10.0, ["simulation.step=0.005", "speed = {from_kmh = 250.0, "
                                                          "to_kmh = 150.0, start_s = 0.5, duration_s = 9.0}"], None)}


def _observers(sim: Simulation, vehicle: Vehicle, speed: float | None, csv: Path) -> list:
    return [PeakObserver(peak_names(vehicle)), TrackShiftObserver(sim, vehicle, speed), RangeObserver(),
            CsvRecorder(csv)]


#: [CPU s, macro steps] inside the compiled loop's calls (KernelLoop.run), for the per-step figure
IN_C = [0.0, 0]


def _count_in_c() -> None:
    for loop in (KernelLoop, ImplicitLoop):
        def timed(self, *args, run=loop.run, **kw):
            t0 = time.process_time()
            k = run(self, *args, **kw)
            IN_C[0] += time.process_time() - t0
            IN_C[1] += k
            return k

        loop.run = timed


def _cpu_per_simulated_s(sim: Simulation, observers: list, compiled: bool) -> float:
    """CPU s of stepping per simulated s (initialisation, the same for both loops, not counted)."""
    kernel.ENABLED = compiled
    clock = SteppingClock()
    try:
        sim.reset()
        result = sim.run([clock, *observers])
        return clock.cpu / result.simulated_time_s
    finally:
        kernel.ENABLED = True


def _label(fmu_dir: Path, dirs: list[Path]) -> str:
    """How a line names its FMU folder: nothing with one folder."""
    return f"[{fmu_dir}] " if len(dirs) > 1 else ""


def master(quick: bool, dirs: list[Path], only: list[str] | None = None) -> None:
    """Part 1 over :data:`CASES` (``only``: the cases whose name contains one of these words)."""
    print(f"1. Compiled loop vs Python loop, native FMUs, CPU s per simulated s; {load()}")
    _count_in_c()
    for name, (scenario, stop, extra, target) in CASES.items():
        if only and not any(word in name for word in only):
            continue
        stop = stop / 4 if quick else stop
        with contextlib.ExitStack() as stack:
            runs = {}
            for d in dirs:
                sc = load_scenario(scenario, [f"simulation.stop={stop}", "output.interval=0.01", *extra], fmu_dir=d)
                sim = stack.enter_context(Simulation(sc.system))
                csv = Path(stack.enter_context(tempfile.TemporaryDirectory())) / "results.csv"
                runs[d] = (sc, {"bare": lambda: [],
                                "observed": lambda sim=sim, sc=sc, csv=csv: _observers(sim, sc.vehicle, sc.speed_ms,
                                                                                       csv)}, sim)
            times: dict[tuple[Path, str, bool], list[float]] = {}
            in_c = {d: [0.0, 0] for d in dirs}
            for _, cases, sim in runs.values():  # untimed: the compiled loop's first build and its checks
                for observers in cases.values():
                    for compiled in (True, False):
                        _cpu_per_simulated_s(sim, observers(), compiled)
            IN_C[:] = [0.0, 0]
            for _ in range(2 if quick else 5):
                for d, (_, cases, sim) in runs.items():
                    for what, observers in cases.items():
                        for compiled in (True, False):
                            IN_C[:] = in_c[d]
                            times.setdefault((d, what, compiled), []).append(
                                _cpu_per_simulated_s(sim, observers(), compiled))
                            in_c[d] = IN_C[:]
            for d, (sc, cases, _) in runs.items():
                for what in cases:
                    fast, slow = median(times[(d, what, True)]), median(times[(d, what, False)])
                    verdict = f" (target ≥ {target:g}×: {'met' if slow / fast >= target else 'NOT met'})" \
                        if what == "bare" and target else ""
                    print(f"  {_label(d, dirs)}{name:24s} {what:9s} compiled {fast * 1e3:7.1f} ms   "
                          f"Python {slow * 1e3:7.1f} ms   ratio {slow / fast:5.2f}{verdict}")
                h, python = sc.system.step, median(times[(d, "bare", False)])
                print(f"  {_label(d, dirs)}{name:24s} per macro step: {in_c[d][0] / in_c[d][1] * 1e6:.2f} µs inside "
                      f"the compiled loop's calls, Python loop bare {python * h * 1e6:.1f} µs")
    print(f"  {load()}")


OURS = """
import sys, time, tempfile
from pathlib import Path
from bogie_cosim.scenario.ssp import load_ssp_scenario
from orchestrator.execution import Simulation
from orchestrator.kernel.binding import KernelLoop
from orchestrator.kernel.implicit_loop import ImplicitLoop
from orchestrator.observers import CsvRecorder
sc = load_ssp_scenario(sys.argv[1], tempfile.mkdtemp(), [f"simulation.stop={sys.argv[2]}"])
out = Path(tempfile.mkdtemp()) / "results.csv"
with Simulation(sc.system) as sim:
    t0 = time.process_time()
    sim.run([CsvRecorder(out)])
    print(time.process_time() - t0)
"""

LIBCOSIM = libcosim_script("create_to_dir(tempfile.mkdtemp())", "process_time")


def _in_process(code: str, *args) -> float:
    value, error = run_script(code, *args)
    if value is None:
        raise RuntimeError(error)
    return value


def libcosim(quick: bool, dirs: list[Path]) -> None:
    try:
        import libcosimpy  # noqa: F401
    except ImportError:
        print("2. libcosim: libcosimpy is not installed (pip install libcosimpy): skipped")
        return
    stop, h = (2.5 if quick else 10.0), 0.005
    print(f"2. Compiled loop vs libcosim, paper bogie SSP, native FMUs, {stop:g} s at 5 ms, every output "
          f"recorded at every step, CPU s; {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        ssps = {}
        for k, d in enumerate(dirs):
            out = Path(tmp) / str(k)
            ssps[d] = out / f"{SCENARIO.stem}.ssp"  # export-ssp --out DIR writes DIR/<scenario>.ssp
            subprocess.run([sys.executable, "-m", "bogie_cosim.cli", "export-ssp", str(SCENARIO), "-o", str(out),
                            "--fmu-dir", str(d), "--set", "output.interval=0.005"], check=True,
                           capture_output=True, cwd=ROOT)
        times: dict[tuple[Path, str], list[float]] = {}
        for _ in range(2 if quick else 3):
            for d, ssp in ssps.items():
                times.setdefault((d, "ours"), []).append(_in_process(OURS, ssp, stop))
                times.setdefault((d, "libcosim"), []).append(_in_process(LIBCOSIM, ssp, round(stop / h)))
    for d in dirs:
        ours, theirs = median(times[(d, "ours")]), median(times[(d, "libcosim")])
        print(f"  {_label(d, dirs)}our master (compiled loop, CSV)  {ours:6.3f} s")
        print(f"  {_label(d, dirs)}libcosim (file observer)         {theirs:6.3f} s   ratio {theirs / ours:5.2f} "
              f"(target ≥ 3×: {'met' if theirs / ours >= 3 else 'NOT met'})")
    print(f"  {load()}")


#: CPU seconds of each Simulation.run of this process (the monolithic comparison's stepping time)
RUN_CPU: list[float] = []
INIT_CPU: list[float] = []


def _cpu_of_runs() -> None:
    """Make every Simulation.run record its stepping CPU (after initialisation, as SteppingClock
    measures it) in RUN_CPU, and its initialisation CPU in INIT_CPU."""
    run = Simulation.run

    def timed(self, observers=(), *args, **kwargs):
        clock = SteppingClock()
        t0 = time.process_time()
        try:
            return run(self, [clock, *observers], *args, **kwargs)
        finally:
            RUN_CPU.append(clock.cpu)
            INIT_CPU.append(clock.t0 - t0)

    Simulation.run = timed


def monolithic_reference(quick: bool, dirs: list[Path]) -> None:
    from bench_monolithic import SPEED_KMH, STOP, cosim_run, monolithic

    from bogie_core.monolithic import simulate

    def reference(model, rtol: float, method: str, stop: float = STOP) -> float:
        """CPU s of the reference's integration alone (not of its decay-rate measure)."""
        return _cpu(lambda: simulate(model, SPEED_KMH / 3.6, stop, 0.01, q0={"wheelset_front.y": 1e-3},
                                     method=method, rtol=rtol, atol=rtol * 1e-3))

    print(f"3. Compiled loop vs monolithic solve_ivp at matched decay-rate accuracy, {SPEED_KMH:g} km/h, "
          f"{STOP:g} s, native FMUs, CPU s of stepping; {load()}")
    _cpu_of_runs()
    first, target = cosim_run(fmu_dir=dirs[0])
    print(f"  co-simulation (5 ms, Gauss-Seidel, compiled loop): decay-rate error {target:.2e} 1/s; "
          f"start-up not counted: load and instantiate {first.setup_time_s:.3f} s wall, "
          f"initialisation {INIT_CPU[-1] * 1e3:.1f} ms CPU")
    cases = {}
    for method in ("RK45", "DOP853", "LSODA"):
        for rtol in (1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 3e-6, 1e-6):
            _, err = monolithic(first.model, rtol, method)
            if err <= target:
                print(f"  {method}: rtol = {rtol:g} gives decay-rate error {err:.2e} 1/s")
                cases[f"{method} rtol={rtol:g}"] = lambda m=method, r=rtol: reference(first.model, r, m)
                break
    for d in dirs:
        cases[d] = lambda d=d: (cosim_run(fmu_dir=d), RUN_CPU[-1])[1]
    values: dict = {k: [] for k in cases}
    for _ in range(2 if quick else 3):
        for name, fn in cases.items():
            values[name].append(fn())
    ours = {d: median(values.pop(d)) for d in dirs}
    for d in dirs:
        print(f"  {_label(d, dirs)}co-simulation (compiled loop, stepping)  {ours[d]:6.4f} s")
    for name, v in values.items():
        print(f"  {name:28s} {median(v):6.3f} s   ratio {median(v) / ours[dirs[0]]:6.2f}")
    if values:
        name, best = min(((k, median(v)) for k, v in values.items()), key=lambda kv: kv[1])
        method, rtol = name.split(" rtol=")
        setup = median([reference(first.model, float(rtol), method, stop=0.01) for _ in range(5)])
        for d in dirs:
            print(f"  {_label(d, dirs)}fastest matched reference / co-simulation: {best / ours[d]:.2f} "
                  f"(target ≥ 10×: {'met' if best / ours[d] >= 10 else 'NOT met'}); without the reference's own "
                  f"set-up ({setup * 1e3:.1f} ms, a 0.01 s run): {(best - setup) / ours[d]:.2f}")
    print(f"  {load()}")


def _cpu(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs, fewer repeats")
    parser.add_argument("--only", choices=("master", "libcosim", "monolithic"))
    parser.add_argument("--cases", nargs="*", default=None, metavar="WORD",
                        help="master: only the cases whose name contains a word, e.g. hermite")
    parser.add_argument("--fmu-dir", type=Path, action="append", metavar="DIR",
                        help=f"native FMUs to measure (default {NATIVE}); repeat to measure several side by side")
    args = parser.parse_args()
    dirs = [d.resolve() for d in args.fmu_dir or [NATIVE]]
    for d in dirs:
        if not (d / "WheelRail.fmu").is_file():
            raise SystemExit(f"no native FMUs in {d}: run 'bogie-cosim build --kind native' first")
    if kernel.library() is None:
        raise SystemExit("the compiled loop is not available here (no C compiler?)")
    if args.only in (None, "master"):
        master(args.quick, dirs, args.cases)
    for part, fn in (("libcosim", libcosim), ("monolithic", monolithic_reference)):
        if args.only in (None, part):
            fn(args.quick, dirs)


if __name__ == "__main__":
    main()
