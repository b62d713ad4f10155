"""The native WheelRail's profile contact model against its conicity model, per doStep, side by side.

One native WheelRail instance (``fmus/native/WheelRail.fmu``, ``make fmus``) per model driven through fmpy
on DB-high (seed 1, written as a track file: the native unit reads no generated track) at 200 km/h, with
``contact_model = "conicity"`` and ``"profile"`` (the law table of S1002 on 60E1 1:40 with Polach creep,
``ProfileContactLaw.to_csv``, as the pythonfmu unit builds it by default), macro steps of 2, 5 and 10 ms,
the frame input ±1 mm at 3 Hz (no flange contact); the time of set inputs + doStep + get outputs,
medians of interleaved repeats (bench_wheelrail_step.Instance), and the fastest repeats (the less
disturbed by a loaded machine). Target: the profile model at most 3×
the conicity model.

    .venv/bin/python bench/bench_native_profile.py [--repeats 5] [--fmu fmus/native/WheelRail.fmu]
"""

from __future__ import annotations

import argparse
import functools
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import FMU_DIR, interleaved, load, median
from bench_wheelrail_step import STEPS, Instance

from bogie_core import irregularity, parameters
from bogie_core.track import track_csv_text
from bogie_core.wheelrail import settings

TARGET = 3.0


def write_inputs(folder: Path) -> tuple[Path, Path]:
    """(the DB-high track file, the default profile law's table) in ``folder``."""
    track = irregularity.generated_track("DB-high", 1, 1000.0)
    track_file = folder / "track.csv"
    track_file.write_text(track_csv_text(track.s, track.y, track.wavelength_min))
    p = parameters.BogieParams()
    table = folder / "law.csv"
    settings.profile_law(settings.ProfileSettings(), p.P_0, p.r_0, p.l_0, p.f_xi, p.f_eta).to_csv(table)
    return track_file, table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--fmu", type=Path, default=FMU_DIR / "native" / "WheelRail.fmu", help="the native WheelRail")
    args = ap.parse_args()
    fmu = args.fmu
    print(f"per doStep of one native WheelRail (set + doStep + get), DB-high, 200 km/h, µs; {load()}")
    with tempfile.TemporaryDirectory() as tmp:
        track_file, table = write_inputs(Path(tmp))
        common = {"irregularity": "", "track_file": str(track_file)}
        inst = {model: Instance(fmu, Path(tmp), model, {**common, "contact_model": model,
                                                         **({"contact_table": str(table)} if model == "profile"
                                                            else {})})
                for model in ("conicity", "profile")}
        worst = 0.0
        for h in STEPS:
            for i in inst.values():  # warm the caches (step matrices)
                i.per_step(h, 0.0, 1e-3, 0.2)
            vals = interleaved({k: functools.partial(i.per_step, h, 0.0, 1e-3) for k, i in inst.items()}, args.repeats)
            c, p = median(vals["conicity"]), median(vals["profile"])
            c_min, p_min = min(vals["conicity"]), min(vals["profile"])
            worst = max(worst, p / c)
            print(f"  {h * 1e3:4g} ms: conicity {c:8.1f}  profile {p:8.1f}  profile/conicity {p / c:6.2f}  "
                  f"(fastest repeats: {c_min:.1f}, {p_min:.1f}, {p_min / c_min:.2f})", flush=True)
    print(f"  worst ratio {worst:.2f} (target ≤ {TARGET:g}: {'met' if worst <= TARGET else 'NOT met'}); {load()}")


if __name__ == "__main__":
    main()
