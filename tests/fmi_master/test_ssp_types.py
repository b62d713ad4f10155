"""Typed systems through SSP: export a mixed FMI 2.0/3.0 system with start values of every type,
read it back and run it: the same results as the system it came from."""

from __future__ import annotations

import re
import zipfile

import numpy as np
import pytest

from orchestrator.errors import ConfigError
from orchestrator.execution import Simulation
from orchestrator.observers import MemoryRecorder
from orchestrator.ssp import export_ssp, read_ssp
from orchestrator.system import Connection, Instance, System, system_from_dict


def record(system: System) -> MemoryRecorder:
    rec = MemoryRecorder()
    with Simulation(system) as sim:
        sim.run([rec])
    return rec


def test_typed_bindings_and_connections_survive_an_ssp_round_trip(typed2_fmu, typed3_fmu, tmp_path):
    system = System(
        {"a": Instance("a", typed2_fmu, {"gain": 3, "label": "A", "k": 0.5},
                       {"u_i": 4, "u_b": True, "u_e": 2, "u_s": "x y", "u_r": 0.25}),
         "c": Instance("c", typed3_fmu, {"label": "C"}, {"u_UInt16": 9, "u_Float32": 0.5, "u_Int64": -5}),
         "b": Instance("b", typed2_fmu, {"label": "B"})},
        [Connection(("a", "y_i"), ("c", "u_Int32")), Connection(("a", "y_s"), ("c", "u_String")),
         Connection(("a", "y_b"), ("c", "u_Boolean")), Connection(("c", "y_Enumeration"), ("b", "u_e")),
         Connection(("c", "y_String"), ("b", "u_s")), Connection(("c", "y_Int8"), ("b", "u_r"))],
        step=0.125, stop=1.0, algorithm="gauss-seidel")
    path = export_ssp(system, tmp_path / "typed.ssp")
    table = read_ssp(path, tmp_path / "unpacked")
    assert table["instances"]["a"]["inputs"] == {"u_i": 4, "u_b": True, "u_e": 2, "u_s": "x y", "u_r": 0.25}
    assert table["instances"]["c"]["inputs"] == {"u_UInt16": 9, "u_Float32": 0.5, "u_Int64": -5}
    again = system_from_dict(table, tmp_path / "unpacked")
    ours, theirs = record(system), record(again)
    assert ours.names == theirs.names
    for name in ours.names:
        assert np.array_equal(ours[name], theirs[name]), name
    assert ours["b.y_s"][-1] == "B:8(C:8(A:8(x y)))"  # Gauss-Seidel in declaration order: no delay


def test_enumeration_values_by_item_name_in_toml_and_ssp(typed2_fmu, typed3_fmu, tmp_path):
    """An Enumeration start value may be given as its item name (SSP's ssv:Enumeration holds the name):
    u_e = "high" is 3 in Typed2's type Mode, in a TOML table and after an SSP round trip."""
    table = {"simulation": {"step": 0.125, "stop": 0.5},
             "instances": {"a": {"fmu": str(typed2_fmu), "inputs": {"u_e": "high"}},
                           "c": {"fmu": str(typed3_fmu), "inputs": {"u_Enumeration": "mid"}}}}
    by_name = record(system_from_dict(table, tmp_path))
    table["instances"]["a"]["inputs"]["u_e"] = 3
    table["instances"]["c"]["inputs"]["u_Enumeration"] = 2
    by_value = record(system_from_dict(table, tmp_path))
    assert np.array_equal(by_name["a.y_e"], by_value["a.y_e"]) and by_name["a.y_e"][0] == 3
    assert np.array_equal(by_name["c.y_Enumeration"], by_value["c.y_Enumeration"])
    table["instances"]["a"]["inputs"]["u_e"] = "high"
    exported = export_ssp(system_from_dict(table, tmp_path), tmp_path / "enum.ssp")  # writes the value, 3
    with zipfile.ZipFile(exported) as z:
        ssd = z.read("SystemStructure.ssd").decode()
        named = re.sub(r'(<ssv:Parameter name="u_e">\s*)<ssv:Integer value="3" />',
                       r'\1<ssv:Enumeration value="high" />', ssd)
        assert named != ssd
        with zipfile.ZipFile(tmp_path / "named.ssp", "w") as out:
            for name in z.namelist():
                out.writestr(name, named if name == "SystemStructure.ssd" else z.read(name))
    again = read_ssp(tmp_path / "named.ssp", tmp_path / "unpacked")
    assert again["instances"]["a"]["inputs"]["u_e"] == "high"
    assert np.array_equal(record(system_from_dict(again, tmp_path / "unpacked"))["a.y_e"], by_value["a.y_e"])


def test_an_unknown_enumeration_item_is_refused_naming_the_items(typed2_fmu, tmp_path):
    table = {"simulation": {"step": 0.125, "stop": 0.5},
             "instances": {"a": {"fmu": str(typed2_fmu), "inputs": {"u_e": "top"}}}}
    with pytest.raises(ConfigError, match=re.escape("instances.a.inputs.u_e: u_e is Enumeration: expected an "
                                                    "integer or an item name (low, mid, high), got 'top'")):
        Simulation(system_from_dict(table, tmp_path))
