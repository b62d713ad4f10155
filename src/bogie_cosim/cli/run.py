"""``bogie-cosim run``: co-simulate a scenario (TOML) or an SSP archive with the fmpy master."""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from orchestrator.system import ALGORITHMS

from ..run.plots import plot_run
from ..run.runner import run_scenario
from ..scenario.load import load_scenario
from ..scenario.ssp import load_ssp_scenario
from .commands import add_command


def register(sub: argparse._SubParsersAction) -> None:
    p = add_command(sub, "run")
    p.add_argument("scenario", type=Path, help="scenario file (TOML) or SSP archive (.ssp)")
    p.add_argument("--out", type=Path, required=True, help="output directory")
    p.add_argument("--algorithm", choices=list(ALGORITHMS), default=None)
    p.add_argument("--step", type=float, default=None, help="macro step, s")
    p.add_argument("--stop", type=float, default=None, help="stop time, s")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by its dotted path (repeatable)")
    p.add_argument("--fmu-dir", type=Path, default=Path("fmus"), help="directory of the FMUs (default fmus/)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    overrides = list(args.overrides)
    for key, value in (("simulation.algorithm", args.algorithm and f'"{args.algorithm}"'),
                       ("simulation.step", args.step), ("simulation.stop", args.stop)):
        if value is not None:
            overrides.append(f"{key}={value}")
    with tempfile.TemporaryDirectory(prefix="bogie_ssp_") as workdir:  # an SSP's FMUs live here for the run
        if args.scenario.suffix in (".ssp", ".ssd"):
            scenario = load_ssp_scenario(args.scenario, workdir, overrides)
        else:
            scenario = load_scenario(args.scenario, overrides, fmu_dir=args.fmu_dir)
        args.out.mkdir(parents=True, exist_ok=True)
        result, summary, _ = run_scenario(scenario, args.out, progress=not args.quiet)
    if not args.no_plots:
        plot_run(args.out / "results.csv", args.out, scenario.system.description or scenario.system.name)
    metrics = ""
    if "max_abs_track_shift_force_kN" in summary:  # bogie metrics only for systems with wheelsets
        forces = ", ".join(f"{f:.2f}" for f in summary["max_abs_track_shift_force_kN"])
        metrics += f"; max |H| per axle = [{forces}] kN"
    if "max_abs_frame_lateral_mm" in summary:
        metrics += f"; max |y_frame| = {summary['max_abs_frame_lateral_mm']:.3f} mm"
    print(f"{scenario.system.name}: {result.steps_done} steps of {result.step:g} s in {result.wall_time_s:.2f} s "
          f"(real-time factor {summary['real_time_factor']:.1f}){metrics}")
    print(f"wrote {args.out / 'results.csv'}, {args.out / 'summary.json'}")
    return 0
