"""Run an SSP archive in OSP libcosim (libcosimpy) and write every Real output after every step as CSV.

Usage: python libcosim_runner.py SYSTEM.ssp STEPS OUT.csv

A separate process: libcosim loads our pythonfmu FMUs with its own FMI
library; keeping it out of the pytest process means a crash in native code
fails one test instead of the session. Columns: ``time`` and ``<instance>.<output>``,
one row per macro step after the step (libcosim initialises inside the first ``step``).
"""

from __future__ import annotations

import csv
import sys

from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimObserver import CosimObserver


def main(ssp: str, steps: int, out: str) -> int:
    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(ssp_path=ssp)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    columns: list[tuple[int, list[int], list[str]]] = []
    for info in sorted(execution.slave_infos(), key=lambda s: s.name):
        outputs = [v for v in execution.slave_variables(info.index)
                   if v.causality == CosimVariableCausality.OUTPUT.value and v.type == CosimVariableType.REAL.value]
        outputs.sort(key=lambda v: v.reference)
        columns.append((info.index, [v.reference for v in outputs],
                        [f"{info.name.decode()}.{v.name.decode()}" for v in outputs]))
    with open(out, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(["time", *[n for _, _, names in columns for n in names]])
        for n in range(steps):
            if not execution.step():
                print(f"libcosim: step {n + 1} failed", file=sys.stderr)
                return 1
            row = [execution.status().current_time * 1e-9]
            for index, refs, _ in columns:
                row += observer.last_real_values(index, refs)
            writer.writerow([repr(x) for x in row])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], int(sys.argv[2]), sys.argv[3]))
