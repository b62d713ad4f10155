"""A raw FMI 2.0 driver over fmpy for the robustness tests: every call returns its status.

Unlike the master's SlaveAdapter it never raises on a bad status, so tests can
check the exact status of each call and the messages the FMU logged.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence

from fmpy.fmi2 import FMU2Slave

from orchestrator.slave import FmuModel, fmi2_callbacks, forget_log

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4


class RawInstance:
    """One instance of an extracted FMU, driven call by call."""

    def __init__(self, model: FmuModel, name: str = "probe", logging_on: bool = False) -> None:
        self.model = model
        self.log: list[str] = []
        self._fmu = FMU2Slave(guid=model.description.guid, unzipDirectory=model.directory,
                              modelIdentifier=model.identifier, instanceName=name)
        self._callbacks, self._key = fmi2_callbacks(self.log)
        self._fmu.instantiate(callbacks=self._callbacks, loggingOn=logging_on)
        self._c = self._fmu.component
        self._f = self._fmu._functions

    def vr(self, name: str) -> int:
        return self.model.variable(name).vr

    def call(self, function: str, *args) -> int:
        """Call ``function`` (e.g. "fmi2Terminate") with ``args``; its status."""
        return self._f[function](self._c, *args)

    # -- life cycle --------------------------------------------------------------------------
    def setup(self, start: float = 0.0) -> int:
        return self.call("fmi2SetupExperiment", 0, 0.0, start, 0, 0.0)

    def enter(self) -> int:
        return self.call("fmi2EnterInitializationMode")

    def exit(self) -> int:
        return self.call("fmi2ExitInitializationMode")

    def initialize(self) -> None:
        assert (self.setup(), self.enter(), self.exit()) == (OK, OK, OK), self.log

    def do_step(self, t: float, h: float) -> int:
        return self.call("fmi2DoStep", t, h, 1)

    def terminate(self) -> int:
        return self.call("fmi2Terminate")

    def reset(self) -> int:
        return self.call("fmi2Reset")

    def free(self) -> None:
        if self._c is not None:
            self._fmu.freeInstance()
            self._c = None
            forget_log(self._key)

    # -- values -------------------------------------------------------------------------------
    def set_real(self, names: Sequence[str], values: Sequence[float]) -> int:
        refs = (ctypes.c_uint * len(names))(*[self.vr(n) for n in names])
        vals = (ctypes.c_double * len(values))(*values)
        return self.call("fmi2SetReal", refs, len(names), vals)

    def get_real(self, names: Sequence[str]) -> tuple[int, list[float]]:
        refs = (ctypes.c_uint * len(names))(*[self.vr(n) for n in names])
        vals = (ctypes.c_double * len(names))()
        status = self.call("fmi2GetReal", refs, len(names), vals)
        return status, list(vals)

    def set_integer(self, names: Sequence[str], values: Sequence[int]) -> int:
        refs = (ctypes.c_uint * len(names))(*[self.vr(n) for n in names])
        vals = (ctypes.c_int * len(values))(*values)
        return self.call("fmi2SetInteger", refs, len(names), vals)

    def get_state(self) -> tuple[int, ctypes.c_void_p]:
        state = ctypes.c_void_p()
        return self.call("fmi2GetFMUstate", ctypes.byref(state)), state

    def set_state(self, state: ctypes.c_void_p) -> int:
        return self.call("fmi2SetFMUstate", state)

    def free_state(self, state: ctypes.c_void_p) -> int:
        return self.call("fmi2FreeFMUstate", ctypes.byref(state))
