"""Locomotive commands (paper §5): verification against the monolithic model and the Figs. 21–27 studies.

* ``loco-verify SCENARIO``: co-simulated hunting growth rate against the monolithic eigenvalue;
* ``loco-h SCENARIO --out DIR``: max track shift force and frame displacement against h, per k_c;
* ``loco-cy SCENARIO --out DIR``: the same against the drive's lateral damper c_y;
* ``loco-critical SCENARIO --out DIR``: nonlinear (and linear) critical speed against h (ideal track);
* ``loco-reduction --out DIR``: the cut of max track shift force at the best h against h = 0.

loco-h, loco-cy, loco-critical and loco-reduction run the scenario's conicity model, or with ``--contact profile``
every WheelRail unit on real profiles (``--wheel-profile``, default the worn JM3 stand-in; pythonfmu FMUs).
loco-h, loco-cy and loco-reduction run on DB-high track over seeds 1–5 by default
(:mod:`~bogie_cosim.studies.track_seeds`) and write every run (``*_runs.csv``) and
the mean and spread over the seeds (``*.csv``).
"""

from __future__ import annotations

import argparse
import json

from bogie_core.linear import critical_speed

from ..analysis.locomotive import decay_rate
from ..output.progress import ProgressBar
from ..scenario.changes import ScenarioChanges
from ..scenario.core_model import locomotive_of_scenario
from ..scenario.load import load_scenario
from ..studies import loco as loco_study
from ..studies import loco_critical
from ..studies.loco import CY_VALUES, LOCO_H_VALUES
from ..studies.loco_contact import CONICITY, CONTACT_MODELS, WORN_WHEEL, Contact
from ..studies.reduction import describe
from ._track import add_track_arguments, track_spec
from .commands import add_command
from .options import add_fmu_dir, add_out, add_quiet, add_study_engine, add_workers, json_results
from .shipped import scenario_path

DEFAULT_SCENARIOS = list(loco_study.DEFAULT_SCENARIOS)


def _common(p: argparse.ArgumentParser, scenario: bool = True) -> None:
    if scenario:
        p.add_argument("scenario", type=scenario_path,
                       help="locomotive scenario (TOML), or a shipped one by name: locomotive1, locomotive2")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario value by its dotted path (repeatable)")
    p.add_argument("--stop", type=float, default=None, help="stop time of every run, s")
    add_fmu_dir(p)


def _contact(p: argparse.ArgumentParser) -> None:
    p.add_argument("--contact", choices=CONTACT_MODELS, default=CONICITY,
                   help="wheel-rail contact model of every WheelRail unit (default: the scenario's conicity model; "
                        "profile: real profiles; with native FMUs each WheelRail gets the law's table)")
    p.add_argument("--wheel-profile", default="", metavar="NAME",
                   help=f"wheel profile of --contact profile: a built-in name or a .csv/.prw file (default "
                        f"{WORN_WHEEL}, the worn profile)")


def _study(p: argparse.ArgumentParser) -> None:
    _contact(p)
    add_track_arguments(p)
    add_out(p, "CSV and PNG")
    add_study_engine(p)


def register(sub: argparse._SubParsersAction) -> None:
    v = add_command(sub, "loco-verify")
    _common(v)
    add_quiet(v)
    v.set_defaults(func=run_verify, native_json=True)
    h = add_command(sub, "loco-h")
    _common(h)
    _study(h)
    h.add_argument("--h", dest="hs", type=float, nargs="+", default=list(LOCO_H_VALUES), help="swing-rod lengths, m")
    h.add_argument("--kc", dest="kcs", type=float, nargs="+", default=[0.0, 0.34e6],
                   help="hollow-shaft coupling stiffnesses, N/m (default 0 and 0.34e6)")
    json_results(h, "loco_h.csv")
    h.set_defaults(func=run_h)
    c = add_command(sub, "loco-cy")
    _common(c)
    _study(c)
    c.add_argument("--cy", dest="cys", type=float, nargs="+", default=list(CY_VALUES),
                   help="lateral damper values, N s/m")
    json_results(c, "loco_cy.csv")
    c.set_defaults(func=run_cy)
    k = add_command(sub, "loco-critical")
    _common(k)
    _contact(k)
    add_out(k, "CSV and PNG")
    add_workers(k, "study's runs")
    k.add_argument("--h", dest="hs", type=float, nargs="+", default=list(LOCO_H_VALUES), help="swing-rod lengths, m")
    k.add_argument("--vmin-kmh", type=float, default=100.0, help="lowest speed of the bisection, km/h (default 100)")
    k.add_argument("--vmax-kmh", type=float, default=400.0, help="highest speed of the bisection, km/h (default 400)")
    k.add_argument("--tol-kmh", type=float, default=5.0, help="bisection tolerance, km/h (default 5)")
    k.add_argument("--y0", type=float, default=5e-3, help="initial lateral displacement of wheelset 1, m")
    json_results(k, "loco_critical.csv")
    k.set_defaults(func=run_critical)
    r = add_command(sub, "loco-reduction")
    _common(r, scenario=False)
    _study(r)
    r.add_argument("--scenario-files", dest="scenarios", type=scenario_path, nargs="+",
                   default=None, metavar="TOML",
                   help="locomotive scenario files (default: locomotive1 and locomotive2)")
    r.add_argument("--h", dest="hs", type=float, nargs="+", default=list(LOCO_H_VALUES), help="swing-rod lengths, m")
    json_results(r, "reduction.json")
    r.set_defaults(func=run_reduction)


def _changes(args: argparse.Namespace) -> ScenarioChanges:
    """The contact model's changes (--contact, --wheel-profile), then the user's --set changes (typed here,
    once) and --stop."""
    contact = Contact(getattr(args, "contact", CONICITY), getattr(args, "wheel_profile", ""))
    changes = ScenarioChanges.of(contact.changes()) | ScenarioChanges.parse(args.overrides)
    if args.stop is not None:
        if not args.stop > 0:
            raise ValueError(f"--stop = {args.stop:g}: expected a time > 0 s")
        changes |= {"simulation.stop": args.stop}
    return changes


def run_verify(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario, fmu_dir=args.fmu_dir, changes=_changes(args))
    bar = ProgressBar(1, "loco-verify", enabled=not args.quiet, unit="run")  # the co-simulation: 10-30 s
    try:
        rate, mode = decay_rate(scenario)
    finally:
        bar.close()
    cs = critical_speed(locomotive_of_scenario(scenario), 600 / 3.6)
    record = {"scenario": scenario.system.name, "speed_kmh": scenario.speed_ms * 3.6,
              "instances": len(scenario.system.instances), "step_s": scenario.system.step,
              "cosim_decay_rate_1_per_s": rate, "eigenvalue_real_1_per_s": mode.eigenvalue.real,
              "difference_1_per_s": rate - mode.eigenvalue.real, "hunting_frequency_hz": mode.frequency_hz,
              "mode": mode.label, "linear_critical_speed_kmh": cs.speed_kmh}
    if args.json:
        print(json.dumps(record, indent=2))
    else:
        print(f"{record['scenario']} at {record['speed_kmh']:g} km/h ({record['instances']} instances, "
              f"step {record['step_s']:g} s): co-simulated growth rate {rate:+.5f} 1/s, "
              f"Re λ {mode.eigenvalue.real:+.5f} 1/s (difference {rate - mode.eigenvalue.real:+.1e}), "
              f"{mode.label} at {mode.frequency_hz:.3f} Hz; linear critical speed "
              f"{'stable to 600' if cs.speed_kmh is None else f'{cs.speed_kmh:.1f}'} km/h")
    return 0


def run_h(args: argparse.Namespace) -> int:
    loco_study.loco_h(args.scenario, args.out, args.hs, args.kcs, track_spec(args), _changes(args), args.fmu_dir,
                         args.workers, args.resume)
    print(args.out / "loco_h.csv")
    return 0


def run_cy(args: argparse.Namespace) -> int:
    loco_study.loco_cy(args.scenario, args.out, args.cys, track_spec(args), _changes(args), args.fmu_dir,
                         args.workers, args.resume)
    print(args.out / "loco_cy.csv")
    return 0


def run_critical(args: argparse.Namespace) -> int:
    loco_critical.loco_critical(args.scenario, args.out, args.hs, args.vmin_kmh, args.vmax_kmh, args.tol_kmh, args.y0,
                               args.stop, _changes(args), args.fmu_dir, args.workers)
    print(args.out / "loco_critical.csv")
    return 0


def run_reduction(args: argparse.Namespace) -> int:
    scenarios = args.scenarios or [scenario_path(str(p)) for p in DEFAULT_SCENARIOS]
    table = loco_study.loco_reduction(args.out, scenarios, args.hs, track_spec(args), _changes(args),
                                        args.fmu_dir, args.workers, args.resume)
    for t in table:
        paper = t["paper_percent"]
        print(f"{t['scenario']} (paper {'?' if paper is None else f'{paper:g}'} %): {describe(t)}")
    print(args.out / "reduction.json")
    return 0
