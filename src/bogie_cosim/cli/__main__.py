"""``python -m bogie_cosim.cli``: the same as the ``bogie-cosim`` command."""

import sys

from .main import main

sys.exit(main())
