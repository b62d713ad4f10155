"""Scenarios from SSP archives: the system an ``.ssp`` describes, ready for :func:`runner.run_scenario`."""

from __future__ import annotations

from pathlib import Path

from orchestrator import config as C
from orchestrator.ssp import read_ssp
from orchestrator.system import system_from_dict

from .load import Scenario


def load_ssp_scenario(path: str | Path, workdir: str | Path, overrides: list[str] = ()) -> Scenario:
    """Read the SSP ``path`` (extracted into ``workdir``, which must outlive the run).

    ``overrides`` are 'dotted.key=VALUE' strings on the system table, as for a
    TOML scenario (``instances.<name>.parameters.<p>``, ``simulation.step``, ...).
    """
    data = read_ssp(path, workdir)
    for text in overrides:
        parts, value = C.parse_override(text)
        C.apply_override(data, parts, value)
    system = system_from_dict(data, Path(workdir) if Path(path).suffix != ".ssd" else Path(path).parent)
    speeds = {inst.inputs["v"] for inst in system.instances.values() if "v" in inst.inputs}
    return Scenario(system, data, Path(path), speeds.pop() if len(speeds) == 1 else None, overrides=list(overrides))
