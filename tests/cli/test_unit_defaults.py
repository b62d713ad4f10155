"""The units' default parameters a vehicle resolves its values over are the core's, made once per
process, and every vehicle gets its own copy (a scenario's values never change another's)."""

from __future__ import annotations

import pytest

from bogie_cosim.scenario import load_scenario
from bogie_cosim.scenario.vehicle import UNIT_DEFAULTS, unit_defaults


@pytest.mark.parametrize("unit", sorted(UNIT_DEFAULTS))
def test_the_defaults_are_the_cores_in_its_order(unit):
    want = UNIT_DEFAULTS[unit]()
    got = unit_defaults(unit)
    assert got == want and list(got) == list(want)
    got[next(iter(got))] = "changed"
    assert unit_defaults(unit) == want  # a copy each time


def test_a_vehicles_values_are_its_own(scenarios):
    before = load_scenario(scenarios / "paper_bogie.toml").vehicle
    want = {name: dict(values) for name, values in before.values.items()}
    for values in before.values.values():  # every value of every unit changed in this vehicle
        for key in values:
            values[key] = "changed"
    again = load_scenario(scenarios / "paper_bogie.toml").vehicle
    assert again.values == want
    assert want["wheelset_front"]["r_0"] == UNIT_DEFAULTS["WheelRail"]()["r_0"]  # a default, not a scenario value
