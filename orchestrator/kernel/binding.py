"""ctypes binding of the compiled stepping loop (``kernel.c``) and its status mapping.

:class:`KernelLoop` holds what one run's loop needs (every slave's C functions, value references,
buffers and input gathers, kept alive here) and runs blocks of macro steps with :meth:`KernelLoop.run`.
:func:`outcome_error` is the one place where what stopped the loop becomes the master's error, with
the same exception, function name and status as the Python loop raises.
"""

from __future__ import annotations

import copy
import ctypes
from collections.abc import Sequence

import numpy as np

from ..errors import DISCARD, FmiCallError
from ..slave import KernelPorts
from .typed import BcTyped, TypedFailure, TypedPorts

#: what stopped the loop (bc_outcome.what), and which call it was (bc_outcome.function)
DONE, STATUS, NONFINITE, TERMINATE, EARLY = range(5)
SET, DO_STEP, GET, SET_DERIVATIVES = range(4)
#: the implicit step's state calls (implicit.c)
GET_STATE, SET_STATE, FREE_STATE = 4, 5, 6
#: how a slave's inputs are gathered (bc_slave.gather)
COPY, PRODUCT, SUMMED = range(3)

_P = ctypes.c_void_p
_I = ctypes.c_int64


class BcSlave(ctypes.Structure):
    _fields_ = [("component", _P), ("set_real", _P), ("get_real", _P), ("do_step", _P), ("fmi3", _I),
                ("n_in", _I), ("n_out", _I), ("n_gather", _I), ("gather", _I), ("in_vr", _P), ("out_vr", _P),
                ("in_buf", _P), ("out_buf", _P), ("col", _P), ("n_dense", _I), ("dense", _P), ("w", _P),
                ("n_x", _I), ("m_x", _I), ("x_from", _P), ("x_at", _P), ("x", _P), ("product", _P), ("dgemv", _P),
                ("dgemv_int64", _I), ("plain", _P), ("n_rows", _I), ("row", _P), ("ptr", _P), ("t_col", _P),
                ("t_w", _P), ("t_lane", _P), ("set_derivatives", _P), ("n_der", _I), ("val_at", _P),
                ("val_buf", _P), ("der_vr", _P), ("der_order", _P), ("der_at", _P), ("der_buf", _P),
                ("n_typed_in", _I), ("n_typed_out", _I), ("typed_in", _P), ("typed_out", _P), ("typed_failed", _P)]


class BcOutcome(ctypes.Structure):
    _fields_ = [("done", _I), ("what", _I), ("slave", _I), ("function", _I), ("status", _I),
                ("last", ctypes.c_double)]
    #: set by :meth:`KernelLoop.run` where a typed group's set or get failed (not part of the C struct)
    typed_failure: TypedFailure | None = None


#: the ABI of kernel.c the binding was written for (its bc_abi()): 6, the manipulators' writes in bc_run
ABI = 1000 * ctypes.sizeof(BcSlave) + ctypes.sizeof(BcOutcome) + 1000000 * 6 + 100000000 * ctypes.sizeof(BcTyped)


def load_library(path: str) -> ctypes.CDLL:
    """The compiled kernel at ``path`` with its functions' signatures; ValueError if its ABI differs."""
    lib = ctypes.CDLL(path)
    lib.bc_abi.restype = _I
    if lib.bc_abi() != ABI:
        raise ValueError(f"{path} has another layout than this binding")
    lib.bc_run.restype = _I
    lib.bc_run.argtypes = [_P, _I, _I, _P, _I, _I, ctypes.c_double, ctypes.c_double, _I, _I, _P, _I, _P, _I, _P, _P]
    lib.bc_gather_inputs.restype = None
    lib.bc_gather_inputs.argtypes = [_P, _P, _I, _I]
    return lib


#: SIMD lanes times unrolling of a BLAS dot product, at most: a short product keeps each value's
#: column modulo this, so each value is summed in the same lane and order as in the full product
LANES = 16
#: the rows and lanes of the BLAS kernel the SUMMED gather sums as (kernel.c's bc_summed)
KERNEL_ROWS, KERNEL_LANES = 4, 4


class Gather:
    """How one slave's inputs come from the stacked [signals, prev] vector: COPY (``col``: the source
    of each input) or PRODUCT, W @ stacked as np.dot gives it (``col``: the source of each row that
    is one weight 1.0, -1 for the others; ``dense``: those others, whose values are rows ``W`` of the
    product through numpy's BLAS, over stacked or over a short vector that holds the values at
    ``x_from`` of stacked at ``x_at``)."""

    def __init__(self, mode: int, col: np.ndarray, dense: np.ndarray | None = None, W: np.ndarray | None = None,
                 x_from: np.ndarray | None = None, x_at: np.ndarray | None = None, m_x: int = 0) -> None:
        def ints(a) -> np.ndarray:
            return np.ascontiguousarray(a if a is not None else [], dtype=np.int64)

        self.mode, self.col, self.dense, self.x_from, self.x_at = mode, ints(col), ints(dense), ints(x_from), ints(x_at)
        self.W = np.ascontiguousarray(W if W is not None else np.zeros((0, 0)), dtype=np.float64)
        self.m_x = m_x
        self.x = np.zeros(m_x)
        self.product = np.zeros(len(self.dense))
        self.plain = self.row = self.t_col = self.t_lane = ints(None)
        self.ptr, self.t_w = ints([0]), np.zeros(0)
        self.digests: dict = {}  # what decides whether it equals numpy's, per loop shape (kernel/__init__.py)
        self._addresses: tuple[int, ...] | None = None

    def addresses(self) -> tuple[int, ...]:
        """The addresses of the arrays it shares with its copies (bc_slave's col .. t_lane), found once."""
        if self._addresses is None:
            self._addresses = tuple(a.ctypes.data for a in (self.col, self.dense, self.W, self.x_from, self.x_at,
                                                             self.plain, self.row, self.ptr, self.t_col, self.t_w,
                                                             self.t_lane))
        return self._addresses

    def fresh(self) -> Gather:
        """A copy with its own scratch arrays (the short vector, the product), sharing the rest."""
        self.addresses()
        g = copy.copy(self)
        g.x, g.product = np.zeros(self.m_x), np.zeros(len(self.dense))
        return g

    def summed_here(self, W: np.ndarray) -> Gather | None:
        """This product gather (the BLAS's, used while a value is not finite) with the rows of the
        full weights ``W`` also as terms summed in the BLAS kernel's lanes (mode SUMMED), or None
        where that is not known (a row's term in the columns after the last group of four)."""
        n, m = W.shape
        nz = W != 0.0
        plain = (nz.sum(axis=1) == 1) & (np.where(nz, W, 0.0).sum(axis=1) == 1.0)
        main_rows = n - n % KERNEL_ROWS
        rows, ptr, cols, weights, lanes = [], [0], [], [], []
        for j in np.flatnonzero(~plain):
            c = np.flatnonzero(nz[j])
            if c.size and c[-1] >= m - m % KERNEL_LANES:
                return None
            rows.append(j)  # lanes 0..3 by fused multiply-adds, 4..7 (remainder rows) by products and sums
            cols.extend(c)
            weights.extend(W[j, c])
            lanes.extend(c % KERNEL_LANES + (0 if j < main_rows else KERNEL_LANES))
            ptr.append(len(cols))
        g = Gather(SUMMED, self.col, self.dense, self.W, self.x_from, self.x_at, self.m_x)
        g.plain = np.ascontiguousarray(np.where(plain, np.argmax(nz, axis=1), -1), dtype=np.int64)
        g.row, g.ptr, g.t_col = (np.array(a, dtype=np.int64) for a in (rows, ptr, cols))
        g.t_w = np.array(weights, dtype=np.float64)
        g.t_lane = np.array(lanes, dtype=np.int64)
        return g

    @classmethod
    def candidates(cls, W: np.ndarray) -> list[Gather]:
        """Gauss–Seidel's gathers for the weights W (inputs x 2n), fastest first: with one weight 1.0
        in every row (plain connections) by index; else the product of all of W's rows over a short
        vector of the values they use (in their lanes, :data:`LANES`), then over all of stacked."""
        nz = W != 0.0
        plain = (nz.sum(axis=1) == 1) & (np.where(nz, W, 0.0).sum(axis=1) == 1.0)
        rows = np.arange(len(W))
        if plain.all():
            return [cls(PRODUCT, np.argmax(nz, axis=1))]
        used = np.flatnonzero(nz.any(axis=0))
        at, k = [], -1
        for c in used:  # the next place after the last with the same column modulo LANES
            k += 1 + (c - k - 1) % LANES
            at.append(k)
        m = -(-(k + 1) // LANES) * LANES
        short = np.zeros((len(W), m))
        short[:, at] = W[:, used]
        full = -np.ones(len(W), dtype=np.int64)
        product = cls(PRODUCT, full, rows, short, used, np.array(at), m)
        here = product.summed_here(W)
        return ([here] if here is not None else []) + [product, cls(PRODUCT, full, rows, W)]

    @property
    def needs_blas(self) -> bool:
        return self.mode in (PRODUCT, SUMMED) and len(self.dense) > 0


class KernelLoop:
    """The compiled loop over ``slaves`` (adapters in stepping order) with their ``ports``
    (:meth:`~orchestrator.slave.SlaveAdapter.kernel_ports`) and ``gathers``; ``stacked`` is the master's
    [signals, prev] vector, of which the first ``n_outputs`` signals are outputs. ``dgemv``: the
    address of the BLAS's cblas_dgemv and whether its integers are 64-bit (needed by DENSE gathers)."""

    def __init__(self, lib: ctypes.CDLL, slaves: Sequence, ports: Sequence[KernelPorts], gathers: Sequence[Gather],
                 gauss_seidel: bool, stacked: np.ndarray, n_outputs: int,
                 dgemv: tuple[int, bool] | None = None) -> None:
        if stacked.dtype != np.float64 or not stacked.flags.c_contiguous or stacked.size % 2:
            raise ValueError("stacked must be a contiguous float64 array of two halves")
        self.lib, self.slaves, self.stacked = lib, list(slaves), stacked
        self.n_sig, self.n_outputs, self.gauss_seidel = stacked.size // 2, n_outputs, gauss_seidel
        self._ports, self._gathers, self._dgemv = list(ports), list(gathers), dgemv
        self._c = (BcSlave * len(self.slaves))()
        for k, (c, p) in enumerate(zip(self._c, ports)):
            c.component, c.set_real, c.get_real, c.do_step = p.component, p.set_real, p.get_real, p.do_step
            c.fmi3, c.n_in, c.n_out, c.n_gather = int(p.fmi3), p.n_in, p.n_out, p.in_buf.size
            c.in_vr, c.out_vr, c.in_buf, c.out_buf = p.in_refs, p.out_refs, p.in_buf.ctypes.data, p.out_buf.ctypes.data
            if p.derivatives is not None:  # fmi2SetReal of the values only, then fmi2SetRealInputDerivatives
                d = p.derivatives
                c.in_vr, c.n_in, c.n_der = d.val_refs, d.val_at.size, d.der_at.size
                c.set_derivatives = d.set_derivatives
                c.val_at, c.val_buf, c.der_at, c.der_buf = (a.ctypes.data for a in (d.val_at, d.val_buf, d.der_at,
                                                                                     d.der_buf))
                c.der_vr, c.der_order = d.der_refs, d.der_orders
            self.use(k, self._gathers[k])
        self._typed = [self._bind_typed(c, p) for c, p in zip(self._c, ports)]
        self.outcome = BcOutcome()
        #: what the loop was made of (:func:`orchestrator.kernel.loop_signature`), set by compiled_loop
        self.signature: tuple | None = None

    @staticmethod
    def _bind_typed(c: BcSlave, p: KernelPorts) -> TypedPorts | None:
        """Slave ``c``'s typed groups (None: it has none)."""
        if not (p.typed_in or p.typed_out):
            return None
        typed = TypedPorts(p.typed_in, p.typed_out, p.in_buf)
        c.n_typed_in, c.n_typed_out = len(typed.typed_in), len(typed.typed_out)
        c.typed_in, c.typed_out = ctypes.addressof(typed.c_in), ctypes.addressof(typed.c_out)
        c.typed_failed = typed.failed.ctypes.data
        return typed

    @property
    def gathers(self) -> list[Gather]:
        """Each slave's gather (stepping order)."""
        return self._gathers

    def use(self, k: int, g: Gather) -> None:
        """Gather slave ``k``'s inputs with ``g``."""
        c, size = self._c[k], self._ports[k].in_buf.size
        dense_w = g.m_x if g.m_x else self.stacked.size
        if g.col.shape != (size,) or (g.needs_blas and g.W.shape != (g.dense.size, dense_w)):
            raise ValueError("a gather needs one source per input and a weight row per dense row")
        if g.needs_blas and self._dgemv is None:
            raise ValueError("a product gather needs the BLAS")
        if g.mode == SUMMED and g.plain.shape != (size,):
            raise ValueError("a SUMMED gather needs a plain source (or -1) per input")
        self._gathers[k] = g
        c.gather, c.n_dense, c.n_x, c.m_x, c.n_rows = g.mode, g.dense.size, g.x_from.size, g.m_x, g.row.size
        c.col, c.dense, c.w, c.x_from, c.x_at, c.plain, c.row, c.ptr, c.t_col, c.t_w, c.t_lane = g.addresses()
        c.x, c.product = g.x.ctypes.data, g.product.ctypes.data
        c.dgemv, c.dgemv_int64 = (self._dgemv or (0, False))[0], int((self._dgemv or (0, False))[1])

    def run(self, t0: float, h: float, n_first: int, n_steps: int, rows: np.ndarray | None, resume: int = -1,
            writes: tuple[np.ndarray, np.ndarray] | None = None) -> int:
        """Macro steps n_first .. n_first + n_steps - 1 from t = t0 + n h (s); the signals after each
        into the rows of ``rows`` (n_steps x n_sig, or None). Returns the steps done; ``outcome`` says
        why it stopped early. ``resume`` >= 0: the first step goes on after that slave's doStep, which
        asked to terminate the simulation (the slaves before it have taken the step). ``writes``:
        (signal indices, values n_steps x their number), row j written into the signals before step j
        (a later index of the same signal wins)."""
        if rows is not None and (rows.dtype != np.float64 or not rows.flags.c_contiguous
                                 or rows.shape[1] != self.n_sig or rows.shape[0] < n_steps):
            raise ValueError("rows must be a contiguous float64 array of n_steps x n_sig")
        n_writes, at, values = 0, None, None
        if writes is not None:
            at, values = writes
            if (at.dtype != np.int64 or values.dtype != np.float64 or not at.flags.c_contiguous
                    or not values.flags.c_contiguous or values.shape != (n_steps, at.size)
                    or (at.size and not 0 <= int(at.min()) <= int(at.max()) < self.n_sig)):
                raise ValueError("writes must be int64 signal indices and contiguous float64 values of "
                                 "n_steps x their number")
            n_writes, at, values = at.size, at.ctypes.data, values.ctypes.data
        done = self.lib.bc_run(self._c, len(self.slaves), int(self.gauss_seidel), self.stacked.ctypes.data,
                               self.n_sig, self.n_outputs, t0, h, n_first, n_steps,
                               None if rows is None else rows.ctypes.data, resume, ctypes.byref(self.outcome),
                               n_writes, at, values)
        out = self.outcome
        typed = self._typed[out.slave] if out.what == STATUS and out.function in (SET, GET) else None
        out.typed_failure = typed.failure(out.function == SET, out.status) if typed is not None else None
        return done

    def gathered(self, k: int, finite: bool = True) -> np.ndarray:
        """Slave ``k``'s inputs as the loop gathers them from the current stacked vector (a copy);
        ``finite``: as while every value is finite (False: as after a non-finite one)."""
        self.lib.bc_gather_inputs(ctypes.byref(self._c[k]), self.stacked.ctypes.data, self.n_sig, int(finite))
        return self._ports[k].in_buf.copy()


def outcome_error(slave, outcome: BcOutcome, t: float, h: float) -> BaseException | None:
    """The error the Python loop raises for what stopped the compiled loop in the step from ``t`` by
    ``h`` (s) at ``slave`` (None for a non-finite output, which the master reports itself). The one
    place where the loop's statuses become errors: an fmi*DoStep/Set/Get (or, in the implicit step,
    fmi*Get/Set/FreeFMUstate) status above fmi2Warning
    (:meth:`~orchestrator.slave.SlaveAdapter._fail`), a typed group's fmi*Set<Type>/Get<Type> status
    or 64-bit integer beyond ±2**53 (:class:`~orchestrator.typed_ports.TypedGroup`) or what the group's
    own conversion raised, FMI 3.0's early return. A request to terminate is no error (:func:`termination`)."""
    what = outcome.what
    if what == NONFINITE:
        return None
    if outcome.function in (DO_STEP, GET):
        slave.time = t  # as do_step sets it before the call
    typed = outcome.typed_failure
    if what == STATUS and typed is not None:
        if typed.raised is not None:
            return typed.raised
        if typed.member >= 0:
            return typed.group.beyond_error(typed.member)
        verb = "Set" if outcome.function == SET else "Get"
        return slave._fail(f"{slave.FMI}{verb}{slave.TYPES[typed.group.type][1]}", int(outcome.status))
    if what == STATUS:
        fmi, direct = slave.FMI, slave.TYPES[slave.DIRECT][1]
        state = "FMUstate" if fmi == "fmi2" else "FMUState"
        function = {SET: f"{fmi}Set{direct}", DO_STEP: f"{fmi}DoStep", GET: f"{fmi}Get{direct}",
                    SET_DERIVATIVES: "fmi2SetRealInputDerivatives", GET_STATE: f"{fmi}Get{state}",
                    SET_STATE: f"{fmi}Set{state}", FREE_STATE: f"{fmi}Free{state}"}[outcome.function]
        return slave._fail(function, int(outcome.status))
    from ..slave3 import EarlyReturn

    if what == EARLY:
        return EarlyReturn(slave.name, t, outcome.last, slave.log)
    raise ValueError(f"unknown kernel outcome {what}")



def is_termination(slave, outcome: BcOutcome, t: float) -> bool:
    """Whether the compiled loop stopped at ``slave``'s doStep from ``t`` (s) on a request to
    terminate the simulation: FMI 3 terminateSimulation, or FMI 2 fmi2Discard with
    fmi2GetBooleanStatus(fmi2Terminated) true (asked as the adapter's do_step asks it)."""
    if outcome.what == TERMINATE:
        return True
    if outcome.what != STATUS or outcome.function != DO_STEP or outcome.status != DISCARD or slave.FMI != "fmi2":
        return False
    asks = getattr(slave, "_asks_to_terminate", None)  # (an adapter that cannot be asked never terminates)
    slave.time = t
    return asks is not None and asks()


def record_termination(slave, outcome: BcOutcome, t: float, h: float) -> FmiCallError | None:
    """Append ``slave``'s request to terminate (:func:`is_termination`) in the step from ``t`` by ``h``
    (s) to the run's list, as the adapters' do_step does; the error of an FMI 3.0 early return before
    the step's end if the FMU also returned early, else None (the step then goes on)."""
    from ..slave3 import EarlyReturn, ended_early
    from ..termination import TerminationRequest

    slave.time = t
    if outcome.what == TERMINATE:
        slave.termination_requests.append(TerminationRequest(slave.name, "fmi3DoStep", t, outcome.last))
        if outcome.status and ended_early(outcome.last, t + h):
            return EarlyReturn(slave.name, t, outcome.last, slave.log)
        return None
    slave.termination_requests.append(
        TerminationRequest(slave.name, "fmi2DoStep", t, slave._last_successful_time(t + h)))
    return None
