"""The model arguments of the linear-analysis commands: SCENARIO... and --set.

Every linear command takes scenarios, as ``run`` does: the core model of a scenario's vehicle at its
values (:mod:`bogie_cosim.scenario.core_model`) is the model a co-simulation of it is compared with.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass
from typing import TypeVar

from bogie_core.errors import ParameterError
from bogie_core.multibody import Model
from orchestrator.errors import ConfigError

from ..run.plots import profile_contact, vehicle_title
from ..scenario.core_model import (
    LINEARISATION_AMPLITUDE,
    BogieParts,
    bogie_parts,
    contact_values,
    linear_model,
    profile_linearisation,
)
from ..scenario.load import Scenario, load_scenario
from ..scenario.vehicle import Vehicle, parameter_tables
from .shipped import scenario_path

T = TypeVar("T")

#: The paper's six configurations of docs/model.md §6, as shipped scenarios.
PAPER_CONFIGURATIONS = ("config1_no_drive", "config2_rigid_drive", "config3_single_wheelset",
                        "config4_flexible_fy3_xi1", "paper_bogie", "config6_flexible_fy4_xi03")


def add_scenario_arguments(p: argparse.ArgumentParser, several: bool = True) -> None:
    """SCENARIO (``several``: one or more) and --set."""
    p.add_argument("scenarios", type=scenario_path, nargs="+" if several else 1, metavar="SCENARIO",
                   help="scenario file or shipped scenario by name: the core model of its vehicle at its values, "
                        "the model a co-simulation of it is compared with (the paper's configurations: "
                        f"{', '.join(PAPER_CONFIGURATIONS)})")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a value of the scenario by its dotted path, e.g. "
                        "instances.drive_front.parameters.f_y=4 or parameters.lambda_e=0.2 (repeatable)")
    p.add_argument("--amplitude-mm", type=float, default=LINEARISATION_AMPLITUDE * 1e3, metavar="MM",
                   help="a scenario with contact_model = \"profile\": the lateral amplitude at which its contact is "
                        f"linearised (its EN 15302 equivalent conicity; default {LINEARISATION_AMPLITUDE * 1e3:g} mm)")


def _model(scenario: Scenario, build: Callable[[Vehicle], T]) -> T:
    """``build(scenario.vehicle)``; a value the core refuses (ParameterError) names the scenario's key that
    set it (an instance's own before the shared one), a vehicle it cannot model the scenario."""
    try:
        return build(scenario.vehicle)
    except ParameterError as e:
        keys = [f"{where}.{e.field}" for where, table in parameter_tables(scenario.data)
                if e.field in table and table[e.field] == e.value]
        raise ConfigError(keys[-1] if keys else str(scenario.path), str(e)) from None
    except ValueError as e:
        raise ConfigError(str(scenario.path), str(e)) from None


def _amplitude(args: argparse.Namespace) -> float:
    """--amplitude-mm in m (ValueError naming it outside (0, 15] mm)."""
    amplitude = getattr(args, "amplitude_mm", LINEARISATION_AMPLITUDE * 1e3)
    if not 0.0 < amplitude <= 15.0:
        raise ValueError(f"--amplitude-mm = {amplitude:g}: expected an amplitude in (0, 15] mm")
    return amplitude * 1e-3


def contact_label(scenario: Scenario, note: str) -> str:
    """The label of the contact a linear command analysed: for a profile contact its profiles and the
    linearisation's ``note`` (the λ_e it used), "" for the conicity model (its parameter lambda_e is used)."""
    return f"{profile_contact({'axles': scenario.vehicle.wheelsets}, contact_values(scenario))}, {note}" if note else ""


def scenario_models(args: argparse.Namespace) -> list[tuple[str, str, Model]]:
    """[(scenario name, label, core model of its vehicle)] of the SCENARIO arguments."""
    amplitude = _amplitude(args)
    out = []
    for path in args.scenarios:
        scenario = load_scenario(path, args.overrides)
        model, note = _model(scenario, lambda _vehicle, s=scenario: linear_model(s, amplitude))
        name = scenario.system.name
        out.append((name, vehicle_title(name, scenario.vehicle, contact_label(scenario, note)), model))
    return out


@dataclass(frozen=True)
class ScenarioBogie:
    """The bogie of a linear study: the core's parameter objects, the map that linearises a profile
    contact in a model of it (None: the conicity model) and the label of that contact ("" for the
    conicity model)."""

    parts: BogieParts
    linearise: Callable[[Model], Model] | None
    contact: str


def scenario_bogie(args: argparse.Namespace) -> ScenarioBogie:
    """The :class:`ScenarioBogie` of the one SCENARIO argument (one two-axle bogie)."""
    (path,) = args.scenarios
    amplitude = _amplitude(args)
    scenario = load_scenario(path, args.overrides)
    parts = _model(scenario, bogie_parts)
    linearise, note = _model(scenario, lambda _vehicle: profile_linearisation(scenario, amplitude))
    return ScenarioBogie(parts, linearise, contact_label(scenario, note))
