"""Where the time goes per macro step: set inputs, doStep, get outputs and recording,
per instance, for the real FMUs and for the no-op floor (paper bogie, default step, 10 s).

Each FMI call of the slave adapter and each observer call is timed with
perf_counter; medians per call are printed, with the whole step for reference.
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import SCENARIO, load, real_and_noop_fmus

import orchestrator.slave as slave_module
from bogie_cosim.scenario import load_scenario
from orchestrator.execution import Simulation
from orchestrator.observers import CsvRecorder

CALLS = ("set_inputs", "do_step", "get_outputs")


def instrument(samples: dict) -> None:
    for name in CALLS:
        original = getattr(slave_module.SlaveAdapter, name)

        def timed(self, *args, _original=original, _name=name):
            t0 = time.perf_counter()
            result = _original(self, *args)
            samples.setdefault((self.name, _name), []).append(time.perf_counter() - t0)
            return result

        setattr(slave_module.SlaveAdapter, name, timed)


class TimedRecorder(CsvRecorder):
    def __init__(self, path: Path, samples: dict) -> None:
        super().__init__(path)
        self.samples = samples

    def observe(self, n, t, signals):
        t0 = time.perf_counter()
        super().observe(n, t, signals)
        self.samples.setdefault(("recorder", "observe"), []).append(time.perf_counter() - t0)


def profile(fmu_dir: Path, noop: bool, out: Path) -> tuple[dict, float]:
    samples: dict = {}
    instrument(samples)
    sc = load_scenario(SCENARIO, [], fmu_dir=fmu_dir)
    if noop:
        for inst in sc.system.instances.values():
            inst.fmu = inst.fmu.with_name("Noop" + inst.fmu.name)
    with Simulation(sc.system) as sim:
        result = sim.run([TimedRecorder(out / "results.csv", samples)])
    return samples, result.wall_time_s / result.steps


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp_dir = real_and_noop_fmus(Path(tmp))
        print(f"Per-call profile, paper bogie, 10 s at 5 ms; {load()}")
        for noop in (False, True):
            samples, per_step = profile(tmp_dir, noop, tmp_dir)
            print(f"  {'no-op floor' if noop else 'real FMUs'}: {per_step * 1e6:.1f} us per macro step (timed run)")
            instances = sorted({k[0] for k in samples if k[0] != "recorder"})
            print(f"    {'instance':16s}" + "".join(f"{c:>14s}" for c in CALLS))
            totals = dict.fromkeys(CALLS, 0.0)
            for inst in instances:
                row = [statistics.median(samples[(inst, c)]) * 1e6 for c in CALLS]
                for c, v in zip(CALLS, row):
                    totals[c] += v
                print(f"    {inst:16s}" + "".join(f"{v:14.1f}" for v in row))
            print(f"    {'sum (us)':16s}" + "".join(f"{totals[c]:14.1f}" for c in CALLS))
            rec = samples[("recorder", "observe")]
            print(f"    recording: {statistics.mean(rec) * 1e6:.1f} us per step (mean, every 2nd step writes a row)")
    print(f"  {load()}")


if __name__ == "__main__":
    main()
