"""The compiled stepping loop: fixed-step Jacobi, Gauss–Seidel and the linearly implicit step in C
over the FMUs' C functions.

:func:`compiled_loop` gives a :class:`~orchestrator.kernel.binding.KernelLoop` for a run when every
instance's hot path is plain fmi*SetReal, fmi*DoStep and fmi*GetReal, with the typed calls of its
other ports but String (FMI 2.0 or 3.0, native or pythonfmu: both are C binaries; :mod:`.typed`),
else None and the Python loop runs as before. The loop does the
Python loop's calls in the same order with the same arithmetic (``kernel.c``), so results are bit-
identical; it is compiled once per user into a cache (:mod:`orchestrator.kernel.build`). Without a
C compiler the Python loop runs, with one note.

``BOGIE_COSIM_KERNEL=off`` in the environment (or :data:`ENABLED` = False) keeps the Python loop.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import warnings
from collections.abc import Sequence

import numpy as np

from ..errors import MasterWarning
from ..notes import note
from .binding import COPY, DONE, SUMMED, Gather, KernelLoop, load_library
from .build import KernelUnavailable, built_kernel
from .implicit_loop import ImplicitLoop, implicit_loop

#: False: never use the compiled loop (the environment's BOGIE_COSIM_KERNEL=off sets it at import)
ENABLED = os.environ.get("BOGIE_COSIM_KERNEL", "").strip().lower() not in ("0", "off", "no", "false")
#: random vectors each gather is checked on against numpy (once per process and set of gathers)
CHECKS = 4
#: and, for a gather that sums in the BLAS kernel's lanes, random vectors of nearby magnitudes (where
#: another order of the sums or a fused multiply-add would show)
LANE_CHECKS = 64


class KernelFallback(MasterWarning):
    """The compiled loop is not available here: the Python loop runs the fixed steps."""


_LIB: list = []  # [library] or [reason it is unavailable], decided once per process
_BLAS: list = []  # [(address of cblas_dgemv, 64-bit integers) or None]
_DDOT: list = []  # [(address of cblas_ddot, 64-bit integers) or None]
_CHECKED: dict[bytes, bool] = {}  # digest of a loop's gathers -> whether they equal numpy's
_CANDIDATES: dict[tuple, list[Gather]] = {}  # a weight matrix's non-zeros -> its candidate gathers
#: weight matrices whose candidates are kept (a process that runs many step sizes starts anew)
KEPT_CANDIDATES = 256


def library() -> ctypes.CDLL | None:
    """The loaded kernel, built into the cache on first use (None, with one note per process, if
    it cannot be built or loaded)."""
    if not _LIB:
        try:
            _LIB.append(load_library(str(built_kernel())))
        except (KernelUnavailable, OSError, ValueError) as e:
            _LIB.append(f"the compiled stepping loop is not available ({e}): the Python loop steps the run")
    lib = _LIB[0]
    if isinstance(lib, str):
        if len(_LIB) == 1:
            _LIB.append(True)
            note(KernelFallback(lib), stacklevel=3)
        return None
    return lib


def numpy_dgemv() -> tuple[int, bool] | None:
    """The address of cblas_dgemv in the BLAS numpy's products use, and whether its integers are
    64-bit (None if it cannot be found)."""
    if not _BLAS:
        _BLAS.append(_find_dgemv())
    return _BLAS[0]


def numpy_ddot() -> tuple[int, bool] | None:
    """cblas_ddot in that BLAS (numpy's dot of two vectors), as :func:`numpy_dgemv`."""
    if not _DDOT:
        _DDOT.append(blas_function("ddot"))
    return _DDOT[0]


def _find_dgemv() -> tuple[int, bool] | None:
    return blas_function("dgemv")


def blas_function(name: str) -> tuple[int, bool] | None:
    """The address of cblas_``name`` (dgemv, ddot) in the BLAS numpy uses, and whether its integers
    are 64-bit (None if it cannot be found)."""
    from threadpoolctl import threadpool_info

    numpy_dir = os.path.dirname(os.path.dirname(np.__file__))
    libs = sorted((i for i in threadpool_info() if i.get("user_api") == "blas"),
                  key=lambda i: not str(i.get("filepath", "")).startswith(numpy_dir))
    for info in libs:
        try:
            blas = ctypes.CDLL(info["filepath"])
        except OSError:
            continue
        for symbol, wide in ((f"scipy_cblas_{name}64_", True), (f"cblas_{name}64_", True),
                             (f"scipy_cblas_{name}", False), (f"cblas_{name}", False)):
            f = getattr(blas, symbol, None)
            if f is not None:
                return ctypes.cast(f, ctypes.c_void_p).value, wide
    return None


def compiled_loop(algorithm, plans: Sequence, stacked: np.ndarray, n_outputs: int,
                  retrying=None, kept: KernelLoop | None = None) -> KernelLoop | ImplicitLoop | None:
    """The compiled loop for ``algorithm`` (a prepared Jacobi or GaussSeidel of
    :mod:`orchestrator.algorithms`, or LinearlyImplicit of :mod:`orchestrator.implicit`) over ``plans``
    (stepping order), or None where the Python loop must run: another algorithm, an instance whose hot
    path is not plain C calls, the BLAS or the compiler missing, or a gather that does not equal
    numpy's (checked here on random vectors; the implicit step's products when it binds a system).
    ``retrying``: the run's :class:`~orchestrator.retry.RetryingStep` (only the implicit step runs
    with retries here). ``kept``: the loop of the same simulation's last run, returned again (its
    gathers checked then) when :func:`loop_signature` is unchanged and that run ended normally."""
    from ..algorithms import GaussSeidel, Jacobi
    from ..implicit import LinearlyImplicit

    if not ENABLED:
        return None
    if type(algorithm) is LinearlyImplicit:
        lib = library()
        if lib is None:
            return None
        return implicit_loop(lib, algorithm, stacked, n_outputs, numpy_dgemv(), numpy_ddot(), retrying, KernelFallback)
    if type(algorithm) not in (Jacobi, GaussSeidel) or retrying is not None:
        return None
    ports = []
    for p in plans:
        port = getattr(p.slave, "kernel_ports", lambda: None)()
        if port is None or port.in_buf is not p.buf:
            return None
        ports.append(port)
    gauss_seidel = isinstance(algorithm, GaussSeidel)
    signature = loop_signature(algorithm, plans, ports, stacked, n_outputs)
    if kept is not None and signature is not None and kept.signature == signature and kept.outcome.what == DONE:
        return kept
    n = stacked.size // 2
    lib = library()
    if lib is None:
        return None
    if gauss_seidel:  # each slave's fastest gather that equals numpy's product, checked here
        options = [_candidates(W) for W in algorithm._weights]
    else:
        options = [[Gather(COPY, col=n + p.src)] for p in plans]  # np.take(prev, src)
    dgemv = numpy_dgemv() if any(g.needs_blas for o in options for g in o) else None
    if dgemv is None:
        options = [[g for g in o if not g.needs_blas] for o in options]
        if not all(options):
            return None
    loop = KernelLoop(lib, [p.slave for p in plans], ports, [o[0] for o in options], gauss_seidel, stacked,
                      n_outputs, dgemv)
    for k, choices in enumerate(options):
        if not plans[k].inputs:
            continue
        for g in choices:
            if g is not loop.gathers[k]:
                loop.use(k, g)
            key = _digest(g, gauss_seidel, stacked.size)
            if key not in _CHECKED:
                want = algorithm._weights[k] if gauss_seidel else None
                _CHECKED[key] = _same_as_numpy(loop, k, plans[k], want, stacked, g.mode == SUMMED)
            if _CHECKED[key]:
                break
        else:
            warnings.warn(f"the compiled loop's inputs of {plans[k].slave.name} differ from numpy's here: the "
                          "Python loop steps the run", KernelFallback, stacklevel=2)
            return None
    loop.signature = signature
    return loop


def loop_signature(algorithm, plans: Sequence, ports: Sequence, stacked: np.ndarray, n_outputs: int) -> tuple | None:
    """What a :class:`KernelLoop` is made of: the algorithm's kind, the slaves and their C functions,
    instances, value references and buffers (arrays by identity: a kept loop holds them, so no other
    array takes their place), the stacked vector, and the inputs' sources (Jacobi) or Gauss–Seidel's
    weights (their bytes: a -0.0 weight is not a 0.0 one). None where a loop must not be reused: an
    instance with typed ports (their groups' watched members and failure slots belong to one run)."""
    if any(p.typed_in or p.typed_out for p in ports):
        return None

    def port(p) -> tuple:
        d = p.derivatives
        derivatives = None if d is None else tuple(id(v) if isinstance(v, np.ndarray) else v for v in d)
        return (p.component, p.set_real, p.get_real, p.do_step, p.fmi3, p.in_refs, p.n_in, id(p.in_buf),
                p.out_refs, p.n_out, id(p.out_buf), derivatives)

    weights = getattr(algorithm, "_weights", None)
    sources = ([(W.shape, W.tobytes()) for W in weights] if weights is not None
               else [np.asarray(p.src).tobytes() for p in plans])
    return (type(algorithm), id(stacked), stacked.size, n_outputs, tuple(id(p.slave) for p in plans),
            tuple(bool(p.inputs) for p in plans), tuple(map(port, ports)), tuple(sources))


def _candidates(W: np.ndarray) -> list[Gather]:
    """Gather.candidates(W), made once per process for the same non-zero weights (each run gets
    its own copies of the gathers' scratch arrays)."""
    nz = np.flatnonzero(W)
    key = (W.shape, nz.tobytes(), W.ravel()[nz].tobytes())
    hit = _CANDIDATES.get(key)
    if hit is None:
        if len(_CANDIDATES) >= KEPT_CANDIDATES:
            _CANDIDATES.clear()
        hit = _CANDIDATES[key] = Gather.candidates(W)
    return [g.fresh() for g in hit]


def _digest(g: Gather, gauss_seidel: bool, size: int) -> bytes:
    """What decides whether a gather equals numpy's: its mode, sources, weights and short vector
    (kept on the gather and its copies)."""
    known = g.digests.get((gauss_seidel, size))
    if known is not None:
        return known
    g.digests[(gauss_seidel, size)] = digest = _gather_digest(g, gauss_seidel, size)
    return digest


def _gather_digest(g: Gather, gauss_seidel: bool, size: int) -> bytes:
    h = hashlib.sha256(f"{gauss_seidel} {size} {g.mode} {g.m_x}".encode())
    for part in (g.col, g.dense, g.W, g.x_from, g.x_at, g.plain, g.row, g.ptr, g.t_col, g.t_w, g.t_lane):
        h.update(np.ascontiguousarray(part).tobytes())
    return h.digest()


def _same_as_numpy(loop: KernelLoop, k: int, plan, W: np.ndarray | None, stacked: np.ndarray,
                   lanes: bool = False) -> bool:
    """Whether slave ``k``'s gathered inputs equal, bit for bit, what the Python loop computes
    (np.dot(W, stacked), or np.take(prev, src) without W) on random vectors with signed zeros (and,
    for ``lanes``, on :data:`LANE_CHECKS` more of nearby magnitudes, both as while every value is
    finite and as after a non-finite one); ``stacked`` and the input buffer are restored."""
    saved, buf = stacked.copy(), plan.buf.copy()
    rng = np.random.default_rng(20261225)
    n = stacked.size // 2
    try:
        for i in range(CHECKS + (LANE_CHECKS if lanes else 0)):
            spread = 30 if i < CHECKS else 2
            stacked[:] = rng.standard_normal(stacked.size) * np.exp2(rng.integers(-spread, spread, stacked.size))
            stacked[rng.random(stacked.size) < 0.1] = -0.0
            stacked[rng.random(stacked.size) < 0.1] = 0.0
            want = np.dot(W, stacked) if W is not None else np.take(stacked[n:], plan.src)
            for finite in (True, False) if lanes else (True,):
                if not np.array_equal(loop.gathered(k, finite).view(np.int64), want.view(np.int64)):
                    return False
        return True
    finally:
        stacked[:] = saved
        plan.buf[:] = buf
