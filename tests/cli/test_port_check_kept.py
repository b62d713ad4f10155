"""The bogie port check of a loaded model is made once per model and unit (a sweep's points check
the same loaded FMUs again): the same refusal every time, and forgotten with the model."""

from __future__ import annotations

import gc
import weakref
from types import SimpleNamespace

import pytest

import bogie_cosim.scenario.ports as ports
from bogie_cosim.scenario.ports import check_bogie_ports
from orchestrator.errors import ConfigError
from orchestrator.slave import Variable


class Model:
    """A loaded model as the check sees it (weakly referenceable, as FmuModel)."""

    def __init__(self, identifier: str, variables: dict) -> None:
        self.identifier, self.variables, self.path = identifier, variables, SimpleNamespace(name=f"{identifier}.fmu")


def _counted(monkeypatch) -> list[str]:
    calls = []
    check = ports.missing_ports

    def counting(variables, unit):
        calls.append(unit)
        return check(variables, unit)

    monkeypatch.setattr(ports, "missing_ports", counting)
    return calls


def test_a_models_problems_are_found_once_and_refused_every_time(monkeypatch):
    calls = _counted(monkeypatch)
    lacking = Model("DriveUnit", {"y": Variable("y", 1, "Real", "output", "continuous", None, None, None, 0)})
    vehicle = SimpleNamespace(units={"drive_front": "DriveUnit", "other": "WheelRail"})
    sim = SimpleNamespace(slaves={"drive_front": SimpleNamespace(model=lacking)})
    for _ in range(3):
        with pytest.raises(ConfigError, match=r"no input 'frame\.y'") as e:
            check_bogie_ports(sim, vehicle)
        assert e.value.key == "instances.drive_front.fmu"
    assert calls == ["DriveUnit"]
    # the same model in the place of another unit is checked as that unit
    with pytest.raises(ConfigError, match="lacks the ports"):
        check_bogie_ports(SimpleNamespace(slaves={"other": SimpleNamespace(model=lacking)}), vehicle)
    assert calls == ["DriveUnit", "WheelRail"]


def test_the_kept_check_goes_with_the_model(monkeypatch):
    calls = _counted(monkeypatch)
    vehicle = SimpleNamespace(units={})
    model = Model("NotABogieUnit", {})
    check_bogie_ports(SimpleNamespace(slaves={"x": SimpleNamespace(model=model)}), vehicle)
    assert model in ports._CHECKED
    gone = weakref.ref(model)
    del model
    gc.collect()
    assert gone() is None  # the kept check does not keep the model alive
    assert calls == ["NotABogieUnit"]
