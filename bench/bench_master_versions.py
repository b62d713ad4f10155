"""The master against another checkout's master, side by side: paper bogie, real and no-op FMUs.

    .venv/bin/python bench/bench_master_versions.py /work/main [stop]

Each measurement runs in a fresh process of the checkout's own venv
(``<checkout>/.venv/bin/python``), on the same FMU files (this checkout's
fmus/ and their no-op variants), alternating between the checkouts (and which goes first) so
they share the machine's noise. Reported: the median stepping time per macro step
(wall and CPU time of the run / steps, start-up excluded) of each, their ratio, and each
checkout's floor ratio real / no-op (bench_fmi_floor.py's figure). On a loaded
machine the timings scatter by ±10 %, so it also counts, with cProfile, the
Python function calls per macro step of each master (the difference between a
400- and a 200-step run after a warm-up run, so set-up is excluded): a deterministic figure.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import SCENARIO, load, median, real_and_noop_fmus

_MEASURE = """
import json, sys, time
from pathlib import Path
from bogie_cosim.scenario import load_scenario
from orchestrator.execution import Simulation
fmu_dir, noop, stop = Path(sys.argv[1]), sys.argv[2] == "noop", sys.argv[3]
sc = load_scenario(sys.argv[4], [f"simulation.stop={stop}"], fmu_dir=fmu_dir)
if noop:
    for inst in sc.system.instances.values():
        inst.fmu = inst.fmu.with_name("Noop" + inst.fmu.name)
with Simulation(sc.system) as sim:
    cpu0 = time.process_time()
    result = sim.run()
    cpu = time.process_time() - cpu0
print(json.dumps([result.wall_time_s / result.steps, cpu / result.steps]))
"""
_CALLS = """
import cProfile, json, pstats, sys
from pathlib import Path
from bogie_cosim.scenario import load_scenario
from orchestrator.execution import Simulation
counts = []
for stop in (0.1, 1.0, 2.0):  # the first run warms up (imports, caches) and is not counted
    sc = load_scenario(sys.argv[2], [f"simulation.stop={stop}"], fmu_dir=Path(sys.argv[1]))
    with Simulation(sc.system) as sim:
        profile = cProfile.Profile()
        profile.enable()
        result = sim.run()
        profile.disable()
    counts.append((result.steps, sum(nc for (_, nc, _, _, _) in pstats.Stats(profile).stats.values())))
(n1, c1), (n2, c2) = counts[1:]
print(json.dumps((c2 - c1) / (n2 - n1)))
"""


REPEATS = 8


def stepping_time(checkout: Path, fmu_dir: Path, noop: bool, stop: float) -> list[float]:
    """[wall, CPU] time per macro step (s) of one run in a fresh process of ``checkout``'s venv."""
    python = checkout / ".venv" / "bin" / "python"
    out = subprocess.run([str(python), "-c", _MEASURE, str(fmu_dir), "noop" if noop else "real", str(stop),
                          str(SCENARIO)], cwd=checkout, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def calls_per_step(checkout: Path, fmu_dir: Path) -> float:
    """Python function calls per macro step of ``checkout``'s master (paper bogie, real FMUs)."""
    python = checkout / ".venv" / "bin" / "python"
    out = subprocess.run([str(python), "-c", _CALLS, str(fmu_dir), str(SCENARIO)], cwd=checkout, check=True,
                         capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    other = Path(sys.argv[1]).resolve()
    stop = float(sys.argv[2]) if len(sys.argv) > 2 else 10.0
    here = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        fmu_dir = real_and_noop_fmus(Path(tmp))
        print(f"master versions: {here} against {other}; paper bogie {stop:g} s; {load()}")
        calls = {label: calls_per_step(c, fmu_dir) for label, c in (("this", here), ("other", other))}
        print(f"  Python calls per macro step: this {calls['this']:.1f}, other {calls['other']:.1f}")
        values: dict[tuple[str, str], list[float]] = {}
        for r in range(REPEATS):
            pair = (("this", here), ("other", other))
            for kind in ("real", "noop"):
                for label, checkout in pair[::-1] if r % 2 else pair:  # who goes first alternates
                    values.setdefault((label, kind), []).append(stepping_time(checkout, fmu_dir, kind == "noop",
                                                                              stop))
    for j, clock in enumerate(("wall", "CPU")):
        m = {k: median([x[j] for x in v]) for k, v in values.items()}
        for kind in ("real", "noop"):
            print(f"  {clock:4s} {kind:4s}: this {m['this', kind] * 1e6:.1f} us, other {m['other', kind] * 1e6:.1f} us "
                  f"per macro step; this/other = {m['this', kind] / m['other', kind]:.3f}")
        for label in ("this", "other"):
            print(f"  {clock:4s} floor ratio real/no-op of {label}: {m[label, 'real'] / m[label, 'noop']:.2f}")
    print(f"  {load()}")


if __name__ == "__main__":
    main()
