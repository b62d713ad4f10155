"""The co-simulation master: slave adapter, algorithms, execution, observers, system files.

The FMUs' numerics are tiny dense matrices, for which a multithreaded BLAS is
only overhead: on a loaded 2-core machine OpenBLAS with 2 threads took 8 ms for
a 12×12 matrix exponential that takes 40 µs on one thread. The master limits
BLAS to one thread in its process (and in the processes it starts).
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")


def single_threaded_blas() -> None:
    """Limit BLAS/OpenMP to one thread in this process (idempotent)."""
    global _LIMITER
    if _LIMITER is None:
        from threadpoolctl import threadpool_limits

        _LIMITER = threadpool_limits(limits=1)


_LIMITER = None
