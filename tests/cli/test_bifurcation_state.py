"""The bifurcation diagram's continuation starts each speed on its neighbour's full end state.

On the paper bogie with the conicity model (native FMUs) the flange-limited limit cycle exists at 240 and
250 km/h. The run at 250 km/h starts from the large disturbance; the continued run at 240 km/h must start
on the state the 250 km/h run ended on: every body of the vehicle (wheelsets, frame, drives), its
displacement, yaw and their rates, read here from the outputs of both runs repeated by hand. Started on
the neighbour's cycle, the continued run is on its own cycle from the start, where a start from the
neighbour's amplitude alone (the leading wheelset displaced, every other body at rest) takes seconds.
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

TOP, NEXT, STOP = 250.0, 240.0, 6.0
#: the trailing window of the transient's amplitude, s
WINDOW_S = 0.5
#: the unit's initial-state parameters and the outputs they are the start values of (fmus/README.md)
STATE = {"y0": "y", "psi0": "psi", "vy0": "der(y)", "vpsi0": "der(psi)"}


@pytest.fixture(scope="module")
def diagram(tmp_path_factory, scenarios, native_dir):
    """(out folder, the large branch's run at TOP, the continued run at NEXT): their rows of the sweeps'
    results.csv, each with its study row parsed ("study")."""
    out = tmp_path_factory.mktemp("bifurcation_state") / "out"
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = main(["bifurcation", str(scenarios / "paper_bogie.toml"), "--speeds", f"{NEXT:g},{TOP:g}",
                     "--stop", str(STOP), "--ramp-rate", "20", "--fmu-dir", str(native_dir), "--out", str(out),
                     "--workers", "1", "--quiet", "--no-plots"])
    assert code == 0, err.getvalue()

    def points(name):
        rows = csv.DictReader((out / "sweeps" / name / "results.csv").read_text().splitlines())
        return [{**r, "study": unpack_row(json.loads(r["study_row"]))} for r in rows if r["speed.kmh"]]

    # round 0: the small disturbance at both speeds and the large one at the top; round 1: the continuation
    top = max((p for p in points("round_00") if float(p["speed.kmh"]) == TOP),
              key=lambda p: float(p["instances.wheelset_front.parameters.y0"]))
    (continued,) = points("round_01")
    assert float(continued["speed.kmh"]) == NEXT
    return out, top, continued


def by_hand(scenarios, native_dir, row, stop=None):
    """The sweep point ``row`` run again as a scenario with its changes (``stop``: another duration), every
    body's state recorded at each step; (time, memory recorder)."""
    changes = {k: json.loads(v) for k, v in row.items() if "." in k and v != ""}  # the point's changed paths
    if stop is not None:
        changes["simulation.stop"] = stop
    scenario = load_scenario(scenarios / "paper_bogie.toml", [], fmu_dir=native_dir, changes=changes)
    _, summary, mem = run_scenario(scenario, None, progress=False, memory=True)
    assert summary["status"] == "ok"
    return np.asarray(mem.time), mem


def bodies(scenarios):
    """Every instance of the paper bogie: all have a body (its drives are elastic)."""
    return set(load_scenario(scenarios / "paper_bogie.toml", []).system.instances)


def test_the_end_record_is_every_bodys_state_at_the_runs_end(diagram, scenarios, native_dir):
    top = diagram[1]
    record = top["study"]["end"]
    expected = {f"instances.{b}.parameters.{p}" for b in bodies(scenarios) for p in STATE}
    assert set(record) == expected and len(expected) == 4 * 5  # 2 wheelsets, frame, 2 drives
    t, mem = by_hand(scenarios, native_dir, top)
    assert t[-1] == pytest.approx(STOP, abs=1e-9)
    for path, value in record.items():
        _, body, _, param = path.split(".")
        assert value == pytest.approx(float(mem[f"{body}.{STATE[param]}"][-1]), abs=1e-12), path
    assert any(abs(v) > 1e-3 for k, v in record.items() if k.endswith(("vy0", "vpsi0")))  # moving, not at rest


def test_the_continued_run_starts_on_its_neighbours_end_state(diagram, scenarios, native_dir):
    record = diagram[1]["study"]["end"]
    continued = diagram[2]
    rows = list(csv.DictReader((diagram[0] / "bifurcation.csv").read_text().splitlines()))
    large = next(r for r in rows if r["branch"] == "large" and float(r["speed_kmh"]) == NEXT)
    assert float(large["started_from_kmh"]) == TOP
    step = load_scenario(scenarios / "paper_bogie.toml", []).system.step
    t, mem = by_hand(scenarios, native_dir, continued, stop=step)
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
