"""A minimal fmpy-based host for FMU-level tests (independent of the orchestrator)."""

from __future__ import annotations

import shutil
from contextlib import contextmanager
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class Host:
    """One instance of an FMU driven directly through fmpy's FMU2Slave."""

    def __init__(self, fmu: Path, name: str = "instance", unzip: str | None = None) -> None:
        self.md = read_model_description(str(fmu))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self._own_dir = unzip is None
        self.dir = unzip or extract(str(fmu))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()

    def vr(self, names):
        return [self.vars[n].valueReference for n in names]

    def set(self, values: dict) -> None:
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            elif v.type == "String":
                self.fmu.setString([v.valueReference], [str(value)])

    def init(self, params: dict | None = None, t0: float = 0.0) -> None:
        self.fmu.setupExperiment(startTime=t0)
        self.set(params or {})
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def get(self, names) -> list[float]:
        return list(self.fmu.getReal(self.vr(names)))

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        if self._own_dir:
            shutil.rmtree(self.dir, ignore_errors=True)


@contextmanager
def hosted(fmu: Path, params: dict | None = None, name: str = "instance"):
    """An initialised instance of ``fmu`` with ``params``; terminated and freed afterwards."""
    h = Host(fmu, name)
    try:
        h.init(params)
        yield h
    finally:
        h.close()
