"""The bifurcation diagram's continuation starts each speed on its neighbour's full end state.

On the paper bogie with the conicity model (native FMUs) the flange-limited limit cycle exists at 240 and
250 km/h. The run at 250 km/h starts from the large disturbance; the continued run at 240 km/h must start
on the state the 250 km/h run ended on: every body of the vehicle (wheelsets, frame, drives), its
displacement, yaw and their rates, read here from the outputs of both runs repeated by hand. The same on
the locomotive (its car body, two frames, six drives) at 300 and 250 km/h. Started on the neighbour's
cycle, the continued run is on its own cycle from the start, where a start from the neighbour's amplitude
alone (the leading wheelset displaced, every other body at rest) takes seconds.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json

import numpy as np
import pytest

from bogie_core.assessment import sliding_amplitude
from bogie_cosim.cli import main
from bogie_cosim.run.runner import run_scenario
from bogie_cosim.scenario import load_scenario
from bogie_cosim.sweep.worker import unpack_row

#: scenario -> (top speed, the next speed down, km/h; run, s): the top speed's run persists
CASES = {"paper_bogie": (250.0, 240.0, 6.0), "locomotive1": (300.0, 250.0, 3.0)}
TOP, NEXT, STOP = CASES["paper_bogie"]
#: the trailing window of the transient's amplitude, s
WINDOW_S = 0.5
#: the unit's initial-state parameters and the outputs they are the start values of (fmus/README.md)
STATE = {"y0": "y", "psi0": "psi", "vy0": "der(y)", "vpsi0": "der(psi)"}


def run_diagram(tmp_path_factory, scenarios, native_dir, name):
    """(out folder, the large branch's run at the top speed, the continued run at the next): their rows of
    the sweeps' results.csv, each with its study row parsed ("study"), and the scenario's name."""
    top_kmh, next_kmh, stop = CASES[name]
    out = tmp_path_factory.mktemp("bifurcation_state") / "out"
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["bifurcation", str(scenarios / f"{name}.toml"), "--speeds", f"{next_kmh:g},{top_kmh:g}",
                     "--stop", str(stop), "--ramp-rate", "50", "--fmu-dir", str(native_dir), "--out", str(out),
                     "--workers", "1", "--quiet", "--no-plots"])
    assert code == 0, err.getvalue()
    lead = load_scenario(scenarios / f"{name}.toml", []).vehicle.wheelsets[0]

    def points(name):
        rows = csv.DictReader((out / "sweeps" / name / "results.csv").read_text().splitlines())
        return [{**r, "study": unpack_row(json.loads(r["study_row"]))} for r in rows if r["speed.kmh"]]

    # round 0: the small disturbance at both speeds and the large one at the top; round 1: the continuation
    top = max((p for p in points("round_00") if float(p["speed.kmh"]) == top_kmh),
              key=lambda p: float(p[f"instances.{lead}.parameters.y0"]))
    (continued,) = points("round_01")
    assert float(continued["speed.kmh"]) == next_kmh
    return out, top, continued, name


@pytest.fixture(scope="module")
def diagram(tmp_path_factory, scenarios, native_dir):
    return run_diagram(tmp_path_factory, scenarios, native_dir, "paper_bogie")


@pytest.fixture(scope="module", params=list(CASES))
def each(request, tmp_path_factory, scenarios, native_dir):
    return run_diagram(tmp_path_factory, scenarios, native_dir, request.param)


def by_hand(scenarios, native_dir, row, stop=None, name="paper_bogie"):
    """The sweep point ``row`` of scenario ``name`` run again with its changes (``stop``: another duration),
    every body's state recorded at each step; (time, memory recorder)."""
    changes = {k: json.loads(v) for k, v in row.items() if "." in k and v != ""}  # the point's changed paths
    if stop is not None:
        changes["simulation.stop"] = stop
    scenario = load_scenario(scenarios / f"{name}.toml", [], fmu_dir=native_dir, changes=changes)
    _, summary, mem = run_scenario(scenario, None, progress=False, memory=True)
    assert summary["status"] == "ok"
    return np.asarray(mem.time), mem


#: bodies of each scenario: every instance (all drives are elastic)
BODIES = {"paper_bogie": 5, "locomotive1": 6 + 2 + 6 + 1}


def test_the_end_record_is_every_bodys_state_at_the_runs_end(each, scenarios, native_dir):
    _, top, _, name = each
    record = top["study"]["end"]
    instances = set(load_scenario(scenarios / f"{name}.toml", []).system.instances)
    assert len(instances) == BODIES[name]
    assert set(record) == {f"instances.{b}.parameters.{p}" for b in instances for p in STATE}
    t, mem = by_hand(scenarios, native_dir, top, name=name)
    assert t[-1] == pytest.approx(CASES[name][2], abs=1e-9)
    for path, value in record.items():
        _, body, _, param = path.split(".")
        assert value == pytest.approx(float(mem[f"{body}.{STATE[param]}"][-1]), abs=1e-12), path
    assert any(abs(v) > 1e-3 for k, v in record.items() if k.endswith(("vy0", "vpsi0")))  # moving, not at rest


def test_the_continued_run_starts_on_its_neighbours_end_state(each, scenarios, native_dir):
    out, top, continued, name = each
    record = top["study"]["end"]
    rows = list(csv.DictReader((out / "bifurcation.csv").read_text().splitlines()))
    large = next(r for r in rows if r["branch"] == "large" and float(r["speed_kmh"]) == CASES[name][1])
    assert float(large["started_from_kmh"]) == CASES[name][0]
    step = load_scenario(scenarios / f"{name}.toml", []).system.step
    t, mem = by_hand(scenarios, native_dir, continued, stop=step, name=name)
    assert t[0] == 0.0
    for path, value in record.items():
        _, body, _, param = path.split(".")
        assert float(mem[f"{body}.{STATE[param]}"][0]) == pytest.approx(value, abs=1e-12), path


def test_started_on_the_neighbours_cycle_the_run_is_on_its_own_from_the_start(diagram, scenarios, native_dir):
    """The trailing amplitude of the leading wheelset (max |y| over 0.5 s) against the cycle (max |y| over the
    window) after the first 0.5 s: within 1 % all along from the end state (0.3 % measured); from the
    neighbour's amplitude only, off by more than 20 % (54 % measured) and still off after 2 s."""
    continued = diagram[2]
    cycle = continued["study"]["peak"]

    def deviation(row):
        t, mem = by_hand(scenarios, native_dir, row)
        n = round(WINDOW_S / (t[1] - t[0]))
        a = sliding_amplitude(np.asarray(mem["wheelset_front.y"]), n)
        return t[n:], np.abs(a[n:] - cycle) / cycle

    _, full = deviation(continued)
    assert continued["study"]["state"] == "limit cycle" and full.max() < 0.01
    top = diagram[1]["study"]
    scaled = {k: v for k, v in continued.items() if "parameters" not in k or k.endswith("wheelset_front.parameters.y0")}
    scaled["instances.wheelset_front.parameters.y0"] = json.dumps(top["peak"])
    t, off = deviation(scaled)
    assert off.max() > 0.2 and off[t >= 2.0].max() > 0.02
