"""Slave adapter for FMI 3.0 co-simulation FMUs over fmpy's ``FMU3Slave``.

The same interface as :class:`~orchestrator.slave.SlaveAdapter` (checked life
cycle, batched typed get/set, a raw hot path with preallocated buffers), for
scalar variables of every FMI 3.0 type but Binary and Clock. The instance is
created without event mode, early return or intermediate update; arrays,
clocks and Binary variables are refused when the system uses them.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence

import numpy as np
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64

from .errors import FmiCallError, VariableError
from .slave import _WARNING, LOG_LINES, FmuModel, SlaveAdapter
from .typed_ports import FMI3_TYPES, make_groups
from .vartypes import StringCodes, value_refusal


def check_scalar(model: FmuModel, instance: str, name: str) -> None:
    """Raise :class:`VariableError` for an array, Clock or Binary variable of an FMI 3.0 FMU."""
    var = model.variable(name)
    if var.dimensions:
        raise VariableError(instance, name, var.type, "array variables are not supported by this master")
    if var.type not in FMI3_TYPES:
        raise VariableError(instance, name, var.type, f"{var.type} variables are not supported by this master")


class Slave3Adapter(SlaveAdapter):
    """One instance of an FMI 3.0 co-simulation FMU, stepped by the master."""

    def __init__(self, model: FmuModel, name: str) -> None:  # not super().__init__: that one is FMI 2.0
        self.model = model
        self.name = name
        self.log: list[str] = []
        self._fmu = FMU3Slave(guid=model.description.guid, unzipDirectory=model.directory,
                              modelIdentifier=model.identifier, instanceName=name)
        self._raw = self._fmu._functions
        self._component = None
        self._dead = False
        self._log_key = None
        self._start, self._stop = 0.0, None
        self.time = 0.0
        self._flags = (fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64())
        self._flag_refs = tuple(ctypes.byref(f) for f in self._flags)

    def _log_message(self, env, status, category, message) -> None:
        self.log.append(message.decode("utf-8", "replace") if message else "")
        del self.log[:-LOG_LINES]

    # -- life cycle ----------------------------------------------------------------------
    def instantiate(self) -> None:
        """fmi3InstantiateCoSimulation with our logger; raises if the FMU refuses."""
        try:
            self._fmu.instantiate(loggingOn=True, logMessage=self._log_message)
        except Exception as e:
            raise FmiCallError(self.name, "fmi3InstantiateCoSimulation", 3, None, [*self.log, str(e)]) from None
        self._component = self._fmu.component

    def setup(self, start_time: float, stop_time: float | None = None) -> None:
        """Keep the experiment's start and stop time (FMI 3.0 passes them at initialisation)."""
        self.time = start_time
        self._start, self._stop = start_time, stop_time

    def enter_initialization(self) -> None:
        """fmi3EnterInitializationMode with the start and stop time."""
        self._checked("fmi3EnterInitializationMode", self._fmu.enterInitializationMode, None,
                      self._start, self._stop)

    def exit_initialization(self) -> None:
        """fmi3ExitInitializationMode."""
        self._checked("fmi3ExitInitializationMode", self._fmu.exitInitializationMode)

    def terminate(self) -> None:
        """fmi3Terminate (skipped for an instance that returned fmi3Fatal)."""
        if not self._dead:
            self._checked("fmi3Terminate", self._fmu.terminate)

    def reset(self) -> None:
        """fmi3Reset."""
        self._checked("fmi3Reset", self._fmu.reset)

    def free(self) -> None:
        """fmi3FreeInstance (idempotent)."""
        if self._component is not None and not self._dead:
            self._fmu.freeInstance()
        self._component = None

    # -- values --------------------------------------------------------------------------
    def set_values(self, values: dict[str, float | int | bool | str]) -> None:
        """Set variables by name (any FMI 3.0 scalar type), batched per type."""
        groups: dict[str, tuple[list[int], list]] = {}
        for name, value in values.items():
            check_scalar(self.model, self.name, name)
            var = self.model.variable(name)
            why = value_refusal(var.type, value)
            if why is not None:
                raise VariableError(self.name, name, var.type, why)
            refs, vals = groups.setdefault(var.type, ([], []))
            refs.append(var.vr)
            vals.append(value)
        for typ, (refs, vals) in groups.items():
            suffix = FMI3_TYPES[typ][1]
            if typ == "String":
                vals = [str(v) for v in vals]
            elif typ in ("Float64", "Float32"):
                vals = [float(v) for v in vals]
            self._checked(f"fmi3Set{suffix}", getattr(self._fmu, f"set{suffix}"), refs, vals)

    def get_values(self, names: Sequence[str]) -> list[float | int | bool | str]:
        """Get variables by name with the matching fmi3Get<Type> (checked layer)."""
        out: list = [None] * len(names)
        by_type: dict[str, list[int]] = {}
        for k, n in enumerate(names):
            check_scalar(self.model, self.name, n)
            by_type.setdefault(self.model.variable(n).type, []).append(k)
        for typ, ks in by_type.items():
            suffix = FMI3_TYPES[typ][1]
            refs = [self.model.variable(names[k]).vr for k in ks]
            values = self._checked(f"fmi3Get{suffix}", getattr(self._fmu, f"get{suffix}"), refs)
            for k, v in zip(ks, values):
                out[k] = v.decode("utf-8") if isinstance(v, bytes) else v
        return out

    def get_reals(self, names: Sequence[str]) -> list[float]:
        """Get Float64 variables by name (checked layer)."""
        return [float(v) for v in self.get_values(names)]

    # -- hot path ---------------------------------------------------------------------------
    def bind(self, inputs: Sequence[str], outputs: Sequence[str], out_buffer: np.ndarray,
             codes: StringCodes | None = None) -> np.ndarray:
        """As :meth:`SlaveAdapter.bind`: Float64 ports direct, one typed group per other type."""
        for n in (*inputs, *outputs):
            check_scalar(self.model, self.name, n)
        codes = codes if codes is not None else StringCodes()
        in_vars = [self.model.variable(n) for n in inputs]
        out_vars = [self.model.variable(n) for n in outputs]
        n_in, self._in_groups = make_groups(self.name, in_vars, 0, FMI3_TYPES, codes)
        n_out, self._out_groups = make_groups(self.name, out_vars, 0, FMI3_TYPES, codes)
        self._in_refs = (ctypes.c_uint * n_in)(*[v.vr for v in in_vars[:n_in]])
        self._out_refs = (ctypes.c_uint * n_out)(*[v.vr for v in out_vars[:n_out]])
        self._in_buf = np.zeros(len(inputs))
        self._out_buf = out_buffer
        self._in_ptr = self._in_buf.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._out_ptr = out_buffer.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._n_in, self._n_out = n_in, n_out
        self._set_f64 = self._raw["fmi3SetFloat64"]
        self._get_f64 = self._raw["fmi3GetFloat64"]
        self._do_step = self._raw["fmi3DoStep"]
        for g in self._in_groups:
            g.call = self._raw[f"fmi3Set{FMI3_TYPES[g.type][1]}"]
        for g in self._out_groups:
            g.call = self._raw[f"fmi3Get{FMI3_TYPES[g.type][1]}"]
        return self._in_buf

    def set_inputs(self) -> None:
        """fmi3SetFloat64 of the Float64 inputs, then one fmi3Set<Type> per other type."""
        if self._n_in:
            status = self._set_f64(self._component, self._in_refs, self._n_in, self._in_ptr, self._n_in)
            if status > _WARNING:
                raise self._fail("fmi3SetFloat64", status)
        for g in self._in_groups:
            g.from_signals(self._in_buf)
            status = g.call(self._component, g.refs, g.n, g.native, g.n)
            if status > _WARNING:
                raise self._fail(f"fmi3Set{FMI3_TYPES[g.type][1]}", status)

    def get_outputs(self) -> None:
        """fmi3GetFloat64 of the Float64 outputs, then one fmi3Get<Type> per other type."""
        if self._n_out:
            status = self._get_f64(self._component, self._out_refs, self._n_out, self._out_ptr, self._n_out)
            if status > _WARNING:
                raise self._fail("fmi3GetFloat64", status)
        for g in self._out_groups:
            status = g.call(self._component, g.refs, g.n, g.native, g.n)
            if status > _WARNING:
                raise self._fail(f"fmi3Get{FMI3_TYPES[g.type][1]}", status)
            g.to_signals(self._out_buf)

    def do_step(self, t: float, h: float) -> None:
        """fmi3DoStep from t by h (s); a request to terminate the simulation is an error."""
        self.time = t
        event, terminate, early, _last = self._flag_refs
        status = self._do_step(self._component, t, h, False, event, terminate, early, _last)
        if status > _WARNING:
            raise self._fail("fmi3DoStep", status)
        if self._flags[1].value:
            self.log.append(f"fmi3DoStep from t = {t:.9g} s asked to terminate the simulation")
            raise FmiCallError(self.name, "fmi3DoStep", 3, t, self.log)

    # -- FMU state ------------------------------------------------------------------------------
    def save_state(self):
        """fmi3GetFMUState."""
        return self._checked("fmi3GetFMUState", self._fmu.getFMUState)

    def restore_state(self, state) -> None:
        """fmi3SetFMUState."""
        self._checked("fmi3SetFMUState", self._fmu.setFMUState, state)

    def free_state(self, state) -> None:
        """fmi3FreeFMUState."""
        self._checked("fmi3FreeFMUState", self._fmu.freeFMUState, state)

