"""Slave adapter: one FMI 2.0 co-simulation instance over fmpy.

Two layers, as in fmpy: the checked layer (``instantiate``, ``set_parameters``,
``initialize``, ...) goes through fmpy's ``FMU2Slave`` and turns every bad
status into :class:`~orchestrator.errors.FmiCallError`; the hot path
(``set_inputs``/``do_step``/``get_outputs``) calls the raw ctypes functions
with preallocated buffers and checks the status itself. Value references come
from the model description, never from code.
"""

from __future__ import annotations

import atexit
import contextlib
import ctypes
import itertools
import shutil
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2StepFinishedTYPE,
)

from .errors import DISCARD, FATAL, WARNING, FmiCallError, FmuLoadError, VariableError
from .safezip import NOT_RUN, check_model_description, extract_fmu
from .termination import TerminationRequest
from .typed_ports import FMI2_TYPES, make_groups
from .vartypes import KINDS, StringCodes, value_refusal

_WARNING, _DISCARD, _FATAL = WARNING, DISCARD, FATAL
#: fmi2StatusKind values of fmi2GetRealStatus/fmi2GetBooleanStatus.
_LAST_SUCCESSFUL_TIME, _TERMINATED = 2, 3
#: Messages per instance kept for error reports.
LOG_LINES = 200
#: componentEnvironment key -> the log list of its SlaveAdapter.
_LOGS: dict[int, list[str]] = {}
_LOG_KEYS = itertools.count(1)


def _dispatch(env, instance, status, category, message) -> None:
    """The one logger of every instance: routes by componentEnvironment to the adapter's log."""
    log = _LOGS.get(env or 0)
    if log is not None:
        log.append(message.decode("utf-8", "replace") if message else "")
        del log[:-LOG_LINES]


_DISPATCH = fmi2CallbackLoggerTYPE(_dispatch)


def fmi2_callbacks(log: list[str]) -> tuple[fmi2CallbackFunctions, int]:
    """Callbacks for fmi2Instantiate whose logger appends to ``log``; returns (callbacks, key).

    fmpy's logger proxy (it formats the printf-style message) calls the logger it
    was given last, for every FMU of the process, so there is one logger,
    :func:`_dispatch`, and each instance's componentEnvironment is the key of its
    log. Call :func:`forget_log` with the key after fmi2FreeInstance.
    """
    from fmpy import calloc, free
    from fmpy.logging import addLoggerProxy

    key = next(_LOG_KEYS)
    _LOGS[key] = log
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _DISPATCH
    callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    callbacks.stepFinished = fmi2StepFinishedTYPE()
    callbacks.componentEnvironment = ctypes.c_void_p(key)
    addLoggerProxy(ctypes.byref(callbacks))
    return callbacks, key


def forget_log(key: int) -> None:
    """Stop routing messages to the log registered under ``key``."""
    _LOGS.pop(key, None)


def split_derivative(name: str) -> tuple[str, int]:
    """(x, k) for the FMI structured names ``der(x)`` (k = 1) and ``der(x,k)``; (name, 0) otherwise."""
    if name.startswith("der(") and name.endswith(")"):
        base, _, order = name[4:-1].rpartition(",") if "," in name else (name[4:-1], "", "1")
        if order.isdigit() and int(order) >= 1:
            return base, int(order)
    return name, 0


@dataclass(frozen=True)
class Variable:
    """A model variable: name, value reference, type, causality, variability, start, unit.

    ``type`` is the FMI type name (FMI 2.0: Real, Integer, ...; FMI 3.0: Float64, Int32, ...);
    ``dimensions`` is the number of array dimensions (FMI 3.0; 0 for a scalar); ``items`` the
    (name, value) pairs of an Enumeration's declared type.
    """

    name: str
    vr: int
    type: str
    causality: str
    variability: str
    start: str | None
    unit: str | None
    description: str | None
    dimensions: int = 0
    items: tuple[tuple[str, int], ...] = ()


#: folders this process extracted FMUs to and has not removed yet
EXTRACTED: set[str] = set()


def remove_extracted() -> None:
    """Remove every folder in :data:`EXTRACTED` (at exit, and from a worker's SIGTERM handler: only
    file-system calls, no FMU call)."""
    for path in list(EXTRACTED):
        shutil.rmtree(path, ignore_errors=True)
        EXTRACTED.discard(path)


atexit.register(remove_extracted)


#: model descriptions parsed in this process, by (file, inode, size, mtime): a study
#: loads the same FMU files for every run (read-only use; about 50 ms per parse saved).
_PARSED: dict[tuple, tuple] = {}
PARSED_MAX = 64


def _items(v) -> tuple[tuple[str, int], ...]:
    """(name, value) of the items of an Enumeration variable's declared type (() for other types)."""
    if v.type != "Enumeration" or v.declaredType is None:
        return ()
    return tuple((item.name, int(item.value)) for item in getattr(v.declaredType, "items", None) or ())


class FmuDescription:
    """An FMU file's model description, read without extracting the binary: its variables by name.

    Enough to resolve a system's parameter values (:func:`orchestrator.wiring.start_values`)
    without loading the FMU; :class:`FmuModel` adds the extracted binary.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise FmuLoadError(f"FMU not found: {self.path}")
        st = self.path.stat()
        key = (str(self.path.resolve()), st.st_ino, st.st_size, st.st_mtime_ns)
        parsed = _PARSED.get(key)
        if parsed is None:
            parsed = self._parse()
            if len(_PARSED) >= PARSED_MAX:
                _PARSED.pop(next(iter(_PARSED)))
            _PARSED[key] = parsed
        self.description, self.variables = parsed
        self.fmi_version = self.description.fmiVersion
        self.identifier = self.description.coSimulation.modelIdentifier

    def _parse(self) -> tuple:
        """(fmpy model description, variables by name) of the file; raises :class:`FmuLoadError`."""
        check_model_description(self.path)  # size limit, no DTD/entities, before lxml sees it
        try:
            description = read_model_description(str(self.path))
        except Exception as e:  # fmpy raises plain exceptions for corrupt archives
            raise FmuLoadError(f"{self.path}: not a readable FMU ({' '.join(str(e).split())})") from e
        if description.fmiVersion not in ("2.0", "3.0") or description.coSimulation is None:
            has = [what for what, attr in (("Model Exchange", "modelExchange"),
                                           ("Scheduled Execution", "scheduledExecution"))
                   if getattr(description, attr, None) is not None]
            it = f"FMI {description.fmiVersion}" + (f", {' and '.join(has)} only" if has else "")
            raise FmuLoadError(f"{self.path}: expected an FMI 2.0 or 3.0 co-simulation FMU, not {it}")
        variables = {
            v.name: Variable(v.name, v.valueReference, v.type, v.causality, v.variability, v.start,
                             v.unit or (getattr(v.declaredType, "unit", None) if v.declaredType is not None else None),
                             v.description, len(getattr(v, "dimensions", None) or ()), _items(v))
            for v in description.modelVariables
        }
        return description, variables

    def variable(self, name: str) -> Variable:
        """The variable ``name``; raises :class:`FmuLoadError` with a suggestion if absent."""
        try:
            return self.variables[name]
        except KeyError:
            from difflib import get_close_matches

            hint = get_close_matches(name, self.variables, n=1)
            tip = f"; did you mean {hint[0]!r}?" if hint else ""
            raise FmuLoadError(f"{self.path.name} has no variable {name!r}{tip}") from None

    def names(self, causality: str) -> list[str]:
        """Names of the variables with ``causality``, in value-reference order."""
        return [v.name for v in sorted(self.variables.values(), key=lambda v: v.vr) if v.causality == causality]


class FmuModel(FmuDescription):
    """An FMU file read once: its model description and extracted binary.

    Several :class:`SlaveAdapter` instances share one ``FmuModel``.
    """

    def __init__(self, path: str | Path) -> None:
        super().__init__(path)
        self._dir = tempfile.mkdtemp(prefix=f"bogie_{self.identifier}_")
        EXTRACTED.add(self._dir)
        try:
            extract_fmu(self.path, self._dir, skip=NOT_RUN)  # the documentation and sources stay zipped
        except BaseException as e:
            shutil.rmtree(self._dir, ignore_errors=True)
            EXTRACTED.discard(self._dir)
            if isinstance(e, OSError):  # disk full or a file-size limit in the temporary folder
                raise FmuLoadError(f"{self.path}: cannot extract it into {Path(self._dir).parent} "
                                   f"({e.strerror or e})") from None
            raise

    @property
    def directory(self) -> str:
        """Directory the FMU is extracted to."""
        return self._dir

    def close(self) -> None:
        """Remove the extracted files, and what a pythonfmu FMU left in the host's interpreter.

        A pythonfmu FMU runs in the host's interpreter: it prepends its resources
        directory to ``sys.path`` at every fmi2Instantiate and imports its slave
        module and its bundled copy of pythonfmu from there. Without this, every
        loaded FMU would leave ``sys.path`` entries of a deleted directory behind,
        and the FMU's pythonfmu copy (which has no binaries) would shadow the
        installed one for the rest of the process. The bogie FMUs' own modules
        have content-hashed names and no lazy imports, so they stay loaded and
        are reused by later instances (an FMU built from other sources has other
        names).
        """
        root = self._dir.rstrip("/") + "/"
        resources = root + "resources"
        sys.path[:] = [p for p in sys.path if p.rstrip("/") != resources]
        for key in [k for k in sys.path_importer_cache if k.startswith(root)]:
            del sys.path_importer_cache[key]
        for name in [n for n, m in sys.modules.items() if (n == "pythonfmu" or n.startswith("pythonfmu."))
                     and (getattr(m, "__file__", None) or "").startswith(root)]:
            del sys.modules[name]
        shutil.rmtree(self._dir, ignore_errors=True)
        EXTRACTED.discard(self._dir)


class KernelPorts(NamedTuple):
    """What the compiled loop (:mod:`orchestrator.kernel`) needs to step one instance: the addresses of
    the instance and of its fmi*SetReal/GetReal/DoStep (fmi3*Float64 for FMI 3.0), the value-reference
    arrays and the float64 buffers the adapter bound (kept alive by the adapter)."""

    component: int
    set_real: int
    get_real: int
    do_step: int
    fmi3: bool
    in_refs: int
    n_in: int
    in_buf: np.ndarray
    out_refs: int
    n_out: int
    out_buf: np.ndarray
    #: the standard route of chained inputs (None: every bound Real input by fmi2SetReal)
    derivatives: DerivativePorts | None = None
    #: the other types' inputs and outputs (TypedGroups with their fmi*Set<Type>/Get<Type>), after the Real ones
    typed_in: tuple = ()
    typed_out: tuple = ()


class DerivativePorts(NamedTuple):
    """An FMI 2.0 instance's inputs split by :meth:`SlaveAdapter._route_derivatives`: the values
    ``in_buf[val_at]`` by fmi2SetReal (references ``val_refs``), the derivatives ``in_buf[der_at]`` by
    fmi2SetRealInputDerivatives (the chains' value references ``der_refs``, orders ``der_orders``), each
    copied first into its own buffer (addresses of ctypes arrays and of the C function, int)."""

    set_derivatives: int
    val_refs: int
    val_at: np.ndarray
    val_buf: np.ndarray
    der_refs: int
    der_orders: int
    der_at: np.ndarray
    der_buf: np.ndarray


class KernelStatePorts(NamedTuple):
    """What the compiled implicit step needs besides :class:`KernelPorts`: the addresses of
    fmi*GetFMUstate, fmi*SetFMUstate and fmi*FreeFMUstate (FMI 3.0: fmi3*FMUState), and of
    fmi2GetBooleanStatus and fmi2GetRealStatus (0 where a discard is never a request to terminate)."""

    get_state: int
    set_state: int
    free_state: int
    boolean_status: int = 0
    real_status: int = 0


def _address(function) -> int:
    """The C address of a ctypes function object."""
    return ctypes.cast(function, ctypes.c_void_p).value or 0


class SlaveAdapter:
    """One instance of an FMI 2.0 FMU, stepped by the master."""

    #: FMI function prefix, the C types of the FMI types, and the type exchanged without conversion.
    FMI, TYPES, DIRECT = "fmi2", FMI2_TYPES, "Real"
    #: Pass the derivatives of chained inputs through fmi2SetRealInputDerivatives where the FMU declares
    #: canInterpolateInputs (set before ``bind``; see _route_derivatives), in the Python and the compiled
    #: loop. False: every bound input by fmi2SetReal (for an FMU whose derivative call misbehaves).
    standard_derivatives: bool = True

    def __init__(self, model: FmuModel, name: str) -> None:
        self.model = model
        self.name = name
        self.log: list[str] = []
        self._log_key = 0
        self._fmu = self._load(model, name)
        self._raw = self._fmu._functions
        self._component = None
        self._dead = False
        self._in_refs = (ctypes.c_uint * 0)()
        self._out_refs = (ctypes.c_uint * 0)()
        self._in_buf: np.ndarray = np.zeros(0)
        self._out_buf: np.ndarray = np.zeros(0)
        self.time = 0.0
        #: where this instance's requests to end the run go (the master shares one list among all)
        self.termination_requests: list[TerminationRequest] = []

    def _load(self, model: FmuModel, name: str) -> FMU2Slave:
        """fmpy's slave object of the FMU's binary, with the FMI 2.0 logger callbacks."""
        self._callbacks, self._log_key = fmi2_callbacks(self.log)
        return FMU2Slave(guid=model.description.guid, unzipDirectory=model.directory,
                         modelIdentifier=model.identifier, instanceName=name)

    def _fail(self, function: str, status: int) -> FmiCallError:
        if status >= _FATAL:
            # FMI 2.0: after fmi2Fatal no other function may be called on the instance (not even
            # fmi2FreeInstance); pythonfmu 0.7 has already released its Python object by then.
            self._dead = True
        return FmiCallError(self.name, function, status, self.time, self.log)

    def _checked(self, function: str, call, *args):
        if self._dead:
            raise FmiCallError(self.name, function, _FATAL, self.time, [*self.log, "instance is dead after fmi2Fatal"])
        try:
            return call(*args)
        except FMICallException as e:
            raise self._fail(function, e.status) from None

    # -- life cycle ----------------------------------------------------------------------
    def instantiate(self) -> None:
        """fmi2Instantiate with our logger; raises if the FMU refuses."""
        try:
            self._fmu.instantiate(callbacks=self._callbacks, loggingOn=True)  # cppfmu logs only then
        except Exception as e:
            raise FmiCallError(self.name, "fmi2Instantiate", 3, None, [*self.log, str(e)]) from None
        self._component = self._fmu.component

    def setup(self, start_time: float, stop_time: float | None = None) -> None:
        """fmi2SetupExperiment."""
        self.time = start_time
        self._checked("fmi2SetupExperiment", self._fmu.setupExperiment, None, start_time, stop_time)

    def enter_initialization(self) -> None:
        """fmi2EnterInitializationMode."""
        self._checked("fmi2EnterInitializationMode", self._fmu.enterInitializationMode)

    def exit_initialization(self) -> None:
        """fmi2ExitInitializationMode (fmi3... for FMI 3.0)."""
        self._checked(f"{self.FMI}ExitInitializationMode", self._fmu.exitInitializationMode)

    def terminate(self) -> None:
        """fmi2Terminate (skipped for an instance that returned fmi2Fatal)."""
        self._release_kept_state()
        if not self._dead:
            self._checked(f"{self.FMI}Terminate", self._fmu.terminate)

    def reset(self) -> None:
        """fmi2Reset: back to the state after instantiation."""
        self._release_kept_state()
        self._checked(f"{self.FMI}Reset", self._fmu.reset)

    def free(self) -> None:
        """fmi2FreeInstance (idempotent)."""
        if self._component is not None:
            self._release_kept_state()
        if self._component is not None and not self._dead:
            self._fmu.freeInstance()
        self._component = None
        forget_log(self._log_key)

    # -- values --------------------------------------------------------------------------
    def _check_port(self, name: str) -> None:
        """Raise :class:`VariableError` for a variable this adapter cannot exchange (FMI 3.0 arrays...)."""

    def set_values(self, values: dict[str, float | int | bool | str]) -> None:
        """Set variables by name (any type), batched per type; a value of the wrong type is refused
        (:class:`VariableError`) before the FMU sees it."""
        groups: dict[str, tuple[list[int], list]] = {}
        for name, value in values.items():
            self._check_port(name)
            var = self.model.variable(name)
            why = value_refusal(var.type, value)
            if why is not None:
                raise VariableError(self.name, name, var.type, why)
            refs, vals = groups.setdefault(var.type, ([], []))
            refs.append(var.vr)
            vals.append(value)
        for typ, (refs, vals) in groups.items():
            suffix = self.TYPES[typ][1]
            if KINDS[typ] == "string":
                vals = [str(v) for v in vals]  # fmpy encodes
            elif KINDS[typ] == "float":
                vals = [float(v) for v in vals]
            self._checked(f"{self.FMI}Set{suffix}", getattr(self._fmu, f"set{suffix}"), refs, vals)

    def get_values(self, names: Sequence[str]) -> list[float | int | bool | str]:
        """Get variables by name (any type) with the matching get function (checked layer)."""
        out: list = [None] * len(names)
        by_type: dict[str, list[int]] = {}
        for k, n in enumerate(names):
            self._check_port(n)
            by_type.setdefault(self.model.variable(n).type, []).append(k)
        for typ, ks in by_type.items():
            suffix = self.TYPES[typ][1]
            refs = [self.model.variable(names[k]).vr for k in ks]
            values = self._checked(f"{self.FMI}Get{suffix}", getattr(self._fmu, f"get{suffix}"), refs)
            for k, v in zip(ks, values):
                out[k] = bool(v) if typ == "Boolean" else (v.decode("utf-8") if isinstance(v, bytes) else v)
        return out

    def get_reals(self, names: Sequence[str]) -> list[float]:
        """Get Real (Float64) variables by name (checked layer)."""
        return [float(v) for v in self.get_values(names)]

    # -- hot path ---------------------------------------------------------------------------
    def bind(self, inputs: Sequence[str], outputs: Sequence[str], out_buffer: np.ndarray,
             codes: StringCodes | None = None) -> np.ndarray:
        """Precompute value references; outputs are written straight into ``out_buffer``.

        ``inputs`` and ``outputs`` must be sorted by :func:`~orchestrator.typed_ports.port_order`
        (Real/Float64 first). Those are exchanged straight from and into the float64 buffers; the
        others through one :class:`~orchestrator.typed_ports.TypedGroup` per type. Returns this
        instance's input buffer, which the master fills before each step.
        """
        if out_buffer.dtype != np.float64 or not out_buffer.flags.c_contiguous or len(out_buffer) != len(outputs):
            raise ValueError("output buffer must be a contiguous float64 array of the output count")
        for n in (*inputs, *outputs):
            self._check_port(n)
        codes = codes if codes is not None else StringCodes()
        in_vars = [self.model.variable(n) for n in inputs]
        out_vars = [self.model.variable(n) for n in outputs]
        n_in, self._in_groups = make_groups(self.name, in_vars, 0, self.TYPES, codes)
        n_out, self._out_groups = make_groups(self.name, out_vars, 0, self.TYPES, codes)
        self._in_refs = (ctypes.c_uint * n_in)(*[v.vr for v in in_vars[:n_in]])
        self._out_refs = (ctypes.c_uint * n_out)(*[v.vr for v in out_vars[:n_out]])
        self._in_buf = np.zeros(len(inputs))
        self._out_buf = out_buffer
        self._in_ptr = self._in_buf.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._out_ptr = out_buffer.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._n_in, self._n_out = n_in, n_out
        direct = self.TYPES[self.DIRECT][1]
        self._set_real = self._raw[f"{self.FMI}Set{direct}"]
        self._get_real = self._raw[f"{self.FMI}Get{direct}"]
        self._do_step = self._raw[f"{self.FMI}DoStep"]
        # [lean hot path] fmi2SetReal/GetReal through own function objects whose arguments
        # are plain c_void_p/c_size_t, with the addresses of the (kept) buffers taken once here:
        # fmpy's typed POINTER arguments are converted on every call. Same C call, same values.
        if self.FMI == "fmi2":  # (Slave3Adapter has its own set_inputs/get_outputs)
            self._set_fast = self._plain("fmi2SetReal")
            self._get_fast = self._plain("fmi2GetReal")
        self._in_addr = (ctypes.addressof(self._in_refs), self._n_in, self._in_buf.ctypes.data)
        self._out_addr = (ctypes.addressof(self._out_refs), self._n_out, out_buffer.ctypes.data)
        for group in self._in_groups:
            group.call = self._raw[f"{self.FMI}Set{self.TYPES[group.type][1]}"]
        for group in self._out_groups:
            group.call = self._raw[f"{self.FMI}Get{self.TYPES[group.type][1]}"]
        # a Real-only FMI 2.0 instance keeps the plain methods; others get the typed ones
        for attr in ("set_inputs", "get_outputs"):
            self.__dict__.pop(attr, None)
        if self._in_groups:
            self.set_inputs = self._set_inputs_typed
        if self._out_groups:
            self.get_outputs = self._get_outputs_typed
        self._route_derivatives(inputs)
        return self._in_buf

    # -- standard input derivatives -------------------------------------------------------------------
    def _route_derivatives(self, inputs: Sequence[str]) -> None:
        """Pass bound inputs ``der(x,k)`` (FMI structured names) whose ``x`` is bound too through
        fmi2SetRealInputDerivatives(x, k) instead of fmi2SetReal, when the FMU declares
        canInterpolateInputs (FMI 2.0, Real inputs only). The values are the same: only the route changes."""
        cs = self.model.description.coSimulation
        if not self.standard_derivatives or self.FMI != "fmi2" or self._in_groups or not (
                cs is not None and cs.canInterpolateInputs):
            return
        real = list(inputs[:self._n_in])
        position = {n: k for k, n in enumerate(real)}
        derivatives = [(k, *split_derivative(n)) for k, n in enumerate(real)]
        derivatives = [(k, base, order) for k, base, order in derivatives if order and base in position]
        if not derivatives:
            return
        routed = {k for k, _, _ in derivatives}
        values = [k for k in range(len(real)) if k not in routed]
        self._value_index = np.array(values, dtype=np.int64)
        self._value_buf = np.zeros(len(values))
        self._value_refs = (ctypes.c_uint * len(values))(*[self._in_refs[k] for k in values])
        self._der_index = np.array([k for k, _, _ in derivatives], dtype=np.int64)
        self._der_buf = np.zeros(len(derivatives))
        self._der_refs = (ctypes.c_uint * len(derivatives))(*[self._in_refs[position[b]] for _, b, _ in derivatives])
        self._der_orders = (ctypes.c_int32 * len(derivatives))(*[order for _, _, order in derivatives])
        self._set_derivatives = self._fmu.dll["fmi2SetRealInputDerivatives"]
        self._set_derivatives.argtypes = [ctypes.c_void_p] * 5
        self._set_derivatives.restype = ctypes.c_int
        self._route_addr = (ctypes.addressof(self._value_refs), len(values), self._value_buf.ctypes.data,
                            ctypes.addressof(self._der_refs), len(derivatives), ctypes.addressof(self._der_orders),
                            self._der_buf.ctypes.data)
        self.set_inputs = self._set_inputs_with_derivatives

    def _set_inputs_with_derivatives(self) -> None:
        """fmi2SetReal of the bound values, fmi2SetRealInputDerivatives of the bound derivatives."""
        np.take(self._in_buf, self._value_index, out=self._value_buf)
        np.take(self._in_buf, self._der_index, out=self._der_buf)
        refs, n, values, der_refs, n_der, orders, der_values = self._route_addr
        if n:
            status = self._set_fast(self._component, refs, n, values)
            if status > _WARNING:
                raise self._fail("fmi2SetReal", status)
        status = self._set_derivatives(self._component, der_refs, n_der, orders, der_values)
        if status > _WARNING:
            raise self._fail("fmi2SetRealInputDerivatives", status)

    # [shared input buffers] the implicit coupling computes every block instance's inputs in
    # one product into one array; each instance then reads its inputs from its slice of it.
    def use_input_buffer(self, buffer: np.ndarray) -> np.ndarray:
        """Read the bound inputs from ``buffer`` (a C-contiguous float64 array or view of the input
        count, which the caller keeps) instead of the buffer :meth:`bind` made; returns ``buffer``."""
        if buffer.dtype != np.float64 or not buffer.flags.c_contiguous or buffer.shape != self._in_buf.shape:
            raise ValueError("input buffer must be a contiguous float64 array of the input count")
        np.copyto(buffer, self._in_buf)
        self._in_buf = buffer
        self._in_ptr = buffer.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
        self._in_addr = (self._in_addr[0], self._in_addr[1], buffer.ctypes.data)
        return buffer

    def _plain(self, function: str):
        """A new ctypes function object for ``function`` of the FMU's library taking (instance, vr
        array address, count, value array address) as c_void_p, c_void_p, c_size_t, c_void_p."""
        f = self._fmu.dll[function]
        f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
        f.restype = ctypes.c_int
        return f

    def set_inputs(self) -> None:
        """fmi2SetReal of the bound inputs from the input buffer."""
        if self._n_in:
            refs, n, values = self._in_addr
            status = self._set_fast(self._component, refs, n, values)
            if status > _WARNING:
                raise self._fail("fmi2SetReal", status)

    def get_outputs(self) -> None:
        """fmi2GetReal of the bound outputs into the output buffer."""
        if self._n_out:
            refs, n, values = self._out_addr
            status = self._get_fast(self._component, refs, n, values)
            if status > _WARNING:
                raise self._fail("fmi2GetReal", status)

    def _set_inputs_typed(self) -> None:
        """Real inputs, then one fmi2Set<Type> per other type."""
        SlaveAdapter.set_inputs(self)
        for g in self._in_groups:
            g.from_signals(self._in_buf)
            status = g.call(self._component, g.refs, g.n, g.native)
            if status > _WARNING:
                raise self._fail(f"fmi2Set{FMI2_TYPES[g.type][1]}", status)

    def _get_outputs_typed(self) -> None:
        """Real outputs, then one fmi2Get<Type> per other type."""
        SlaveAdapter.get_outputs(self)
        for g in self._out_groups:
            status = g.call(self._component, g.refs, g.n, g.native)
            if status > _WARNING:
                raise self._fail(f"fmi2Get{FMI2_TYPES[g.type][1]}", status)
            g.to_signals(self._out_buf)

    def used_outputs(self, names: set[str]) -> None:
        """Only the outputs ``names`` (connected or recorded) must hold exact values in the float64
        signals: a 64-bit integer output beyond 2**53 outside them does not stop the run."""
        for g in self._out_groups:
            if g.wide:
                g.watch(names)

    #: the class whose set_inputs/get_outputs/do_step the compiled loop does in C (a subclass that
    #: overrides one of them is stepped by the Python loop unless it sets this to itself)
    KERNEL_CLASS: type | None = None
    _HOT_PATH = ("set_inputs", "get_outputs", "do_step")

    def kernel_ports(self) -> KernelPorts | None:
        """The C functions and bound buffers of this instance's hot path, or None if the hot path is
        more than fmi*SetReal, fmi*DoStep, fmi*GetReal and the typed groups' fmi*Set<Type>/Get<Type>
        (String ports, an overridden method, a dead or unbound instance): the compiled loop then
        leaves the run to the Python loop."""
        base = self.KERNEL_CLASS or SlaveAdapter
        routed = self.__dict__.get("set_inputs") == self._set_inputs_with_derivatives
        typed = {m for m, f in (("set_inputs", "_set_inputs_typed"), ("get_outputs", "_get_outputs_typed"))
                 if self.__dict__.get(m) == getattr(self, f) and getattr(type(self), f) is getattr(base, f)}
        own = {m for m in self._HOT_PATH if m in self.__dict__} - ({"set_inputs"} if routed else set()) - typed
        if self._dead or self._component is None or not hasattr(self, "_do_step") \
                or any(g.string for g in (*self._in_groups, *self._out_groups)) or own \
                or any(getattr(type(self), m) is not getattr(base, m) for m in self._HOT_PATH) \
                or (routed and type(self)._set_inputs_with_derivatives
                    is not SlaveAdapter._set_inputs_with_derivatives):
            return None
        derivatives = None
        if routed:
            derivatives = DerivativePorts(_address(self._set_derivatives), ctypes.addressof(self._value_refs),
                                          self._value_index, self._value_buf, ctypes.addressof(self._der_refs),
                                          ctypes.addressof(self._der_orders), self._der_index, self._der_buf)
        return KernelPorts(int(self._component), _address(self._set_real), _address(self._get_real),
                           _address(self._do_step), self.FMI == "fmi3", ctypes.addressof(self._in_refs), self._n_in,
                           self._in_buf, ctypes.addressof(self._out_refs), self._n_out, self._out_buf, derivatives,
                           tuple(self._in_groups), tuple(self._out_groups))

    def do_step(self, t: float, h: float) -> None:
        """fmi2DoStep from t by h (s)."""
        self.time = t
        status = self._do_step(self._component, t, h, 1)
        if status > _WARNING:
            if status == _DISCARD and self._asks_to_terminate():
                self.termination_requests.append(
                    TerminationRequest(self.name, "fmi2DoStep", t, self._last_successful_time(t + h)))
                return
            raise self._fail("fmi2DoStep", status)

    def _asks_to_terminate(self) -> bool:
        """fmi2GetBooleanStatus(fmi2Terminated) after a discarded step (False if the FMU cannot say;
        what it logs then is dropped, so that the discard's own message stays the last one)."""
        value = ctypes.c_int(0)
        logged = len(self.log)
        status = self._raw["fmi2GetBooleanStatus"](self._component, _TERMINATED, ctypes.byref(value))
        if status > _WARNING:
            del self.log[logged:]
        return status <= _WARNING and bool(value.value)

    def _last_successful_time(self, t_end: float) -> float:
        """fmi2GetRealStatus(fmi2LastSuccessfulTime) (s), ``t_end`` if the FMU cannot say."""
        value = ctypes.c_double(t_end)
        status = self._raw["fmi2GetRealStatus"](self._component, _LAST_SUCCESSFUL_TIME, ctypes.byref(value))
        return value.value if status <= _WARNING else t_end

    # -- FMU state ------------------------------------------------------------------------------
    # the implicit coupling saves and restores the block's states every macro step,
    # so these call the FMU's functions directly, as do_step does (fmpy's wrapper costs ~50 us a call).
    def _state_call(self, function: str, *args) -> None:
        if self._dead:
            raise FmiCallError(self.name, function, _FATAL, self.time, [*self.log, "instance is dead after fmi2Fatal"])
        status = self._raw[function](self._component, *args)
        if status > _WARNING:
            raise self._fail(function, status)

    # -- directional derivatives ---------------------------------------------------------------
    def output_sensitivities(self) -> np.ndarray:
        """d (bound Real outputs) / d (bound Real inputs) at the current communication point, by one
        fmi2GetDirectionalDerivative per input (a unit seed): an array (outputs x inputs). FMI's
        co-simulation derivatives are instantaneous (the outputs' direct feedthrough), not the
        sensitivities of a step."""
        if self._in_groups or self._out_groups:
            raise ValueError(f"{self.name}: directional derivatives of Real ports only")
        unknowns, knowns = list(self._out_refs), list(self._in_refs)
        D = np.zeros((len(unknowns), len(knowns)))
        function = f"{self.FMI}GetDirectionalDerivative"
        for k, vr in enumerate(knowns):
            if unknowns:
                D[:, k] = self._checked(function, self._fmu.getDirectionalDerivative, unknowns, [vr], [1.0])
        return D

    def save_state(self):
        """fmi2GetFMUstate (for retries and the implicit coupling): a new state."""
        state = ctypes.c_void_p()
        self._state_call("fmi2GetFMUstate", ctypes.byref(state))
        return state

    def restore_state(self, state) -> None:
        """fmi2SetFMUstate (a request to terminate made since is withdrawn with the step that made it)."""
        self._state_call("fmi2SetFMUstate", state)
        if self.termination_requests:  # (no call on the implicit coupling's hot path)
            self._withdraw_termination_requests()

    def _withdraw_termination_requests(self) -> None:
        requests = self.termination_requests
        requests[:] = [r for r in requests if r.instance != self.name]

    def free_state(self, state) -> None:
        """fmi2FreeFMUstate."""
        self._state_call("fmi2FreeFMUstate", ctypes.byref(state))

    # [one kept state per instance] The implicit coupling saves the block's states at every
    # macro step. FMI 2.0 lets fmi2GetFMUstate overwrite a state it returned before (a non-NULL
    # *FMUstate), so each instance keeps one state and the step neither allocates nor frees one.
    #: generators whose fmi2GetFMUstate ignores a non-NULL *FMUstate (pythonfmu 0.7 makes a new object
    #: and drops the old one without its reference: a leak), matched on the start of generationTool
    NO_IN_PLACE_STATE = ("PythonFMU",)
    _kept: ctypes.c_void_p | None = None
    _in_place: bool | None = None  # None: not decided yet

    def keep_state(self) -> ctypes.c_void_p:
        """Save the state into this instance's kept state and return it (valid until the next
        keep_state, terminate, reset or free). The first call allocates it; later calls overwrite it in
        place. For an FMU that cannot (FMI 3.0 here, :data:`NO_IN_PLACE_STATE`, or one that returned
        another pointer when asked to overwrite) each call frees the previous state and saves a new one."""
        if self._in_place is None:
            tool = getattr(self.model.description, "generationTool", None) or ""
            self._in_place = self.FMI == "fmi2" and not tool.startswith(self.NO_IN_PLACE_STATE)
        kept = self._kept
        if kept is not None and self._in_place:
            before = kept.value
            self._state_call("fmi2GetFMUstate", ctypes.byref(kept))
            if kept.value != before:  # a new state: the FMU disposed of the old one; ask for new ones from now on
                self._in_place = False
            return kept
        self._kept = None
        if kept is not None:
            self.free_state(kept)
        self._kept = kept = self.save_state()
        return kept

    def kernel_state_ports(self) -> KernelStatePorts | None:
        """The C functions of the FMU state and of a request to terminate (:class:`KernelStatePorts`)
        for the compiled implicit step, or None if the FMU lacks one of them."""
        try:
            if self.FMI == "fmi2":
                names = ("fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2GetBooleanStatus",
                         "fmi2GetRealStatus")
            else:
                names = ("fmi3GetFMUState", "fmi3SetFMUState", "fmi3FreeFMUState")
            return KernelStatePorts(*(_address(self._raw[n]) for n in names))
        except (KeyError, AttributeError):
            return None

    def _release_kept_state(self) -> None:
        """Free the kept state (before fmi2Terminate, fmi2Reset and fmi2FreeInstance)."""
        kept, self._kept = self._kept, None
        if kept is not None and not self._dead:
            with contextlib.suppress(FmiCallError):
                self.free_state(kept)
