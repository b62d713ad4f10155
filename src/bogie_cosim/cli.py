"""The ``bogie-cosim`` command line: parse, call the library, write files.

Each subcommand lives in :mod:`bogie_cosim.commands` and registers itself in
``COMMANDS``. Library errors become one-line messages: bad input exits with
status 2, a failed simulation with 1, and no traceback is printed.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
from collections.abc import Sequence

from bogie_fmu_base.build import BuildError
from orchestrator.errors import FmiCallError
from orchestrator.execution import SimulationFailed

from .commands import COMMANDS

EXIT_FAILED, EXIT_USAGE = 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every subcommand."""
    parser = _Parser(prog="bogie-cosim", description="FMI co-simulation of a locomotive bogie with "
                                                     "flexibly suspended drive units.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for module in COMMANDS:
        module.register(sub)
    return parser


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt  # SIGTERM ends a run like Ctrl-C: partial results and summary are kept


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    with contextlib.suppress(ValueError):  # only possible in the main thread
        signal.signal(signal.SIGTERM, _interrupt)
    try:
        return int(args.func(args) or 0)
    except SimulationFailed as e:
        print(f"bogie-cosim: simulation failed: {e}", file=sys.stderr)
        return EXIT_FAILED
    except FmiCallError as e:
        print(f"bogie-cosim: error: {e}", file=sys.stderr)
        return EXIT_FAILED
    except BuildError as e:
        print(f"bogie-cosim: build failed: {' '.join(str(e).split())}", file=sys.stderr)
        return EXIT_FAILED
    except (ValueError, OSError) as e:  # ConfigError, ParameterError, FmuLoadError are ValueErrors
        print(f"bogie-cosim: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt as e:
        print(f"bogie-cosim: interrupted{f': {e}' if str(e) else ''}", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
