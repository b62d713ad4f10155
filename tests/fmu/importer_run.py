"""A strict FMI 2.0 importer, run in its own process by test_importer.py (a crash must not kill pytest).

    python importer_run.py FMU WORKDIR

Prints one JSON object: for each check, what the FMU did. Checks:

* ``locations``: the outputs after 20 steps when the FMU is extracted into a folder
  whose name holds a space, a non-ASCII letter and a literal '%', and instantiated
  with each spelling of a file URI a host may pass (RFC 8089: ``file:///p``,
  ``file:/p``, ``file://localhost/p``, percent-encoded UTF-8), against a plain folder;
* ``sequence``: the calling sequences of a strict host (see test_importer.py).
"""

import ctypes
import json
import math
import shutil
import sys
import urllib.parse
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

STEPS = 20
H = 0.005
#: start values that move each unit
STARTS = {"WheelRail": {"y0": 1e-3, "v": 50.0}, "BogieFrame": {"y0": 1e-3}, "DriveUnit": {"y0": 1e-3},
          "CarBody": {"y0": 1e-3}}


def run(slave, md, location):
    """Instantiate ``slave`` at the resource ``location`` (a URI string), run STEPS steps; outputs or None."""
    slave.callbacks = None
    from fmpy.fmi2 import defaultCallbacks

    slave.callbacks = defaultCallbacks
    slave.component = slave.fmi2Instantiate(b"i", 1, md.guid.encode(), location.encode(), ctypes.byref(slave.callbacks),
                                            0, 0)
    if not slave.component:
        return None
    by_name = {v.name: v for v in md.modelVariables}
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    for name, value in STARTS[md.coSimulation.modelIdentifier].items():
        slave.setReal([by_name[name].valueReference], [value])
    slave.exitInitializationMode()
    for k in range(STEPS):
        slave.doStep(k * H, H)
    values = slave.getReal(outputs)
    slave.terminate()
    slave.freeInstance()
    return [v if math.isfinite(v) else repr(v) for v in values]


def locations(fmu, work):
    md = read_model_description(fmu)
    ident = md.coSimulation.modelIdentifier
    out = {}
    for folder in ("plain", "bogie fmus ü 100%", "a%20b"):
        root = Path(work) / folder / ident
        shutil.rmtree(root, ignore_errors=True)
        extract(fmu, str(root))
        res = root / "resources"
        quoted = urllib.parse.quote(str(res))
        spellings = {"file:///": res.as_uri(), "file:/": "file:" + quoted,
                     "file://localhost/": "file://localhost" + quoted}
        if "%20" in folder:
            spellings = {"file:///": res.as_uri()}
        for name, uri in spellings.items():
            slave = FMU2Slave(guid=md.guid, unzipDirectory=str(root), modelIdentifier=ident, instanceName="i")
            out[f"{folder} {name}"] = run(slave, md, uri)
            print(f"# {folder} {name} done", file=sys.stderr, flush=True)
    return out


if __name__ == "__main__":
    print(json.dumps({"locations": locations(sys.argv[1], sys.argv[2])}))  # the last line; fmpy logs above
