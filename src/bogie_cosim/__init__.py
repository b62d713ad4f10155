"""bogie-cosim: the application (CLI, scenarios, runner, studies).

Importing it first imports :mod:`orchestrator`, which runs BLAS single-threaded
(the matrices here have at most a few dozen rows; see orchestrator/__init__.py).
"""

import orchestrator  # noqa: F401  (before numpy: one BLAS thread)
