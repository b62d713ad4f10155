"""Shared by the reproduce benchmarks: run ``bogie-cosim reproduce`` variants stage by stage,
alternating which variant goes first, and compare their claims files.

A variant is a label with its FMU folder and its scenario folder, so the same machinery
compares FMU kinds (bench_native.py) and coupling settings (bench_reproduce_schemes.py).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from _common import ROOT


@dataclass(frozen=True)
class Variant:
    """One side of a comparison: FMU folder and scenario folder."""

    fmu_dir: Path
    scenarios: Path = ROOT / "scenarios"


def claim_numbers(path: Path) -> dict[str, object]:
    """{claim id/number path: value} of a claims.json, and {claim id: verdict} under 'verdict:<id>'."""
    out: dict[str, object] = {}

    def walk(prefix: str, x: object) -> None:
        if isinstance(x, dict):
            for k, v in x.items():
                walk(f"{prefix}/{k}", v)
        elif isinstance(x, list):
            for k, v in enumerate(x):
                walk(f"{prefix}/{k}", v)
        else:
            out[prefix] = x

    for claim in json.loads(path.read_text())["claims"]:
        out[f"verdict:{claim['id']}"] = claim["verdict"]
        walk(claim["id"], claim.get("numbers", {}))
    return out


def compare_claims(a: Path, b: Path) -> str:
    """One line: how many claim numbers are equal bit for bit, the largest relative difference, verdicts."""
    x, y = claim_numbers(a), claim_numbers(b)
    keys = sorted(set(x) | set(y))
    verdicts = [k for k in keys if k.startswith("verdict:")]
    differ = [k for k in verdicts if x.get(k) != y.get(k)]
    nums = [k for k in keys if not k.startswith("verdict:")
            and isinstance(x.get(k), float) and isinstance(y.get(k), float)]
    same = sum(1 for k in nums if x[k] == y[k] or (math.isnan(x[k]) and math.isnan(y[k])))
    rel = max((abs(x[k] - y[k]) / max(abs(x[k]), abs(y[k])) for k in nums
               if x[k] != y[k] and math.isfinite(x[k]) and math.isfinite(y[k])), default=0.0)
    other = sum(1 for k in keys if not k.startswith("verdict:") and k not in nums and x.get(k) != y.get(k))
    return (f"{len(verdicts)} claims, {len(differ)} verdicts differ{(' ' + str(differ)) if differ else ''}; "
            f"{same}/{len(nums)} numbers equal bit for bit, largest relative difference {rel:.2e}"
            f"{f', {other} other values differ' if other else ''}")


def reproduce_alternating(out: Path, variants: dict[str, Variant], stages: list[str], quick: bool,
                          workers: int = 1, nice: int = 0) -> dict[str, dict]:
    """Every stage once per variant, one after the other (``reproduce --stages S``), the variant that
    goes first alternating from stage to stage, so both see about the same load;
    {label: {'stages': [{name, wall_s, load}], 'wall_s': sum, 'claims': [...]}}."""
    records: dict[str, dict] = {k: {"stages": [], "claims": []} for k in variants}
    order = list(variants)
    for i, stage in enumerate(stages):
        for label in (order if i % 2 == 0 else order[::-1]):
            v = variants[label]
            cmd = [sys.executable, "-m", "bogie_cosim.cli", "reproduce", *(["--quick"] if quick else []),
                   "--workers", str(workers), "--quiet", "--stages", stage, "--fmu-dir", str(v.fmu_dir),
                   "--scenarios", str(v.scenarios), "--out", str(out / label / stage)]
            load_1 = os.getloadavg()[0]
            with open(out / f"{label}.log", "a") as log:
                rc = subprocess.run(["nice", "-n", str(nice), *cmd] if nice else cmd, cwd=ROOT, stdout=log,
                                    stderr=subprocess.STDOUT).returncode
            if rc:
                raise SystemExit(f"reproduce --stages {stage} ({label}) failed ({rc}): see {out / label}.log")
            rec = json.loads((out / label / stage / "reproduce.json").read_text())
            records[label]["stages"] += [{**s, "load": load_1} for s in rec["stages"]]
            records[label]["claims"] += json.loads((out / label / stage / "claims.json").read_text())["claims"]
            print(f"  {stage:16s} {label:10s} {rec['stages'][0]['wall_s']:8.1f} s  (load {load_1:.1f})",
                  flush=True)
    for label, rec in records.items():
        rec["wall_s"] = sum(s["wall_s"] for s in rec["stages"])
        (out / label / "claims.json").write_text(json.dumps({"claims": rec["claims"]}))
    return records


def print_ratio_table(records: dict[str, dict], old: str, new: str) -> float:
    """Per stage: the two wall times and old/new; returns the total ratio new/old."""
    before = {s["name"]: s["wall_s"] for s in records[old]["stages"]}
    print(f"  {'stage':16s} {old + ' s':>11s} {new + ' s':>11s} {'speed-up':>8s}")
    for s in records[new]["stages"]:
        t_old = before[s["name"]]
        print(f"  {s['name']:16s} {t_old:11.1f} {s['wall_s']:11.1f} {t_old / s['wall_s']:7.2f}x")
    total_old, total_new = records[old]["wall_s"], records[new]["wall_s"]
    print(f"  {'total':16s} {total_old:11.1f} {total_new:11.1f} {total_old / total_new:7.2f}x  "
          f"(new / old = {total_new / total_old:.2f})")
    return total_new / total_old
