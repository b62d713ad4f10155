"""Typed systems through SSP: export a mixed FMI 2.0/3.0 system with start values of every type,
read it back and run it: the same results as the system it came from."""

from __future__ import annotations

import numpy as np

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
