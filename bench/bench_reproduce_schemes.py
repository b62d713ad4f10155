"""``bogie-cosim reproduce`` with the coupling defaults of an older commit against this checkout's,
the same FMUs for both, stage by stage, alternating which goes first (docs/coupling.md, "Use").

The old scheme stays selectable: the scenario files of ``--old-rev`` (default: the last commit
before the implicit-coupling defaults, Gauss–Seidel at 2 ms for the stiff scenarios and 5 ms for
the modal ones) are exported with ``git archive`` and passed as ``reproduce --scenarios``.
Prints each stage's wall time for both, the ratio, the total (target: new ≤ 0.3× old) and how
the claims' numbers and verdicts differ. Needs a git checkout and ``make fmus``.
"""

from __future__ import annotations

import argparse
import subprocess
import tempfile
import time
from pathlib import Path

from _common import FMU_DIR, ROOT, load
from _reproduce import Variant, compare_claims, print_ratio_table, reproduce_alternating

from bogie_cosim.reproduce.stages import select

#: The last commit whose scenario files carry the old defaults.
OLD_REV = "be92af7"


def export_scenarios(rev: str, into: Path) -> Path:
    """The ``scenarios/`` folder of commit ``rev`` under ``into``."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, "scenarios"], check=True,
                             capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return into / "scenarios"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--old-rev", default=OLD_REV, help=f"commit of the old scenario files (default {OLD_REV})")
    ap.add_argument("--fmu-dir", type=Path, default=FMU_DIR / "native", help="FMUs for both (default fmus/native)")
    ap.add_argument("--quick", action="store_true", help="reproduce --quick stages")
    ap.add_argument("--stages", nargs="+", help="stages to time (default: every stage of the mode)")
    ap.add_argument("--workers", type=int, default=2, help="reproduce --workers for each stage (default 2)")
    ap.add_argument("--nice", type=int, default=0)
    ap.add_argument("--keep", type=Path, help="write both reports into this folder")
    args = ap.parse_args()
    stages = select(args.stages, args.quick)
    print(f"reproduce {'--quick' if args.quick else '(full)'} --workers {args.workers}, scenarios of "
          f"{args.old_rev} (old) and of this checkout (new), FMUs {args.fmu_dir}; {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        out = args.keep or Path(tmp)
        out.mkdir(parents=True, exist_ok=True)
        variants = {"old": Variant(args.fmu_dir.resolve(), export_scenarios(args.old_rev, Path(tmp))),
                    "new": Variant(args.fmu_dir.resolve())}
        t0 = time.perf_counter()
        rec = reproduce_alternating(out, variants, stages, args.quick, args.workers, args.nice)
        print(f"  (sums of the stages' own wall times; {time.perf_counter() - t0:.0f} s in all)")
        ratio = print_ratio_table(rec, "old", "new")
        print(f"  target new <= 0.3 x old: {'met' if ratio <= 0.3 else 'NOT met'}")
        loads = [s["load"] for k in variants for s in rec[k]["stages"]]
        print(f"  load average (1 min) at the stage starts: {min(loads):.2f}-{max(loads):.2f}")
        print(f"  claims: {compare_claims(out / 'old' / 'claims.json', out / 'new' / 'claims.json')}")
        print(f"  {load()}")


if __name__ == "__main__":
    main()
