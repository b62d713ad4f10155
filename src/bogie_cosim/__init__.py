"""bogie-cosim: the application (CLI, scenarios, runner, studies).

The physics works on matrices of at most a few dozen rows, for which BLAS
threads only cost time (on a busy two-core machine a 12×12 matrix exponential
takes 100× longer with OpenBLAS's default threads), so the application runs
BLAS single-threaded unless the user asked otherwise.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
