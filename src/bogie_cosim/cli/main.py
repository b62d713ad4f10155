"""The ``bogie-cosim`` command line: parse, call the library, write files.

Each subcommand has a module in :mod:`bogie_cosim.cli`, listed in
:data:`~bogie_cosim.cli.commands.COMMANDS` and imported only when it runs. Library
errors become one-line messages: bad input exits with status 2, a failed simulation
with 1, and no traceback is printed.
"""

from __future__ import annotations

import argparse
import contextlib
import signal
import sys
from collections.abc import Sequence

from .commands import register_commands

EXIT_FAILED, EXIT_USAGE = 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The argument parser: every subcommand, the one that ``argv`` names with its options."""
    parser = _Parser(prog="bogie-cosim", description="FMI co-simulation of a locomotive bogie with "
                                                     "flexibly suspended drive units.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    register_commands(sub, argv)
    return parser


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt  # SIGTERM ends a run like Ctrl-C: partial results and summary are kept


def _failure(e: Exception) -> tuple[int, str] | None:
    """(exit status, one-line message) of a library error; None for a bug (its traceback is shown).

    The error classes are imported here, on failure only: they bring the master and the FMU
    builder with them, which ``bogie-cosim --help`` does not need.
    """
    from bogie_fmu_base.build import BuildError
    from orchestrator.errors import FmiCallError
    from orchestrator.execution import SimulationFailed

    if isinstance(e, SimulationFailed):
        return EXIT_FAILED, f"simulation failed: {e}"
    if isinstance(e, FmiCallError):
        return EXIT_FAILED, f"error: {e}"
    if isinstance(e, BuildError):
        return EXIT_FAILED, f"build failed: {' '.join(str(e).split())}"
    if isinstance(e, (ValueError, OSError)):  # ConfigError, ParameterError, FmuLoadError are ValueErrors
        return EXIT_USAGE, f"error: {e}"
    return None


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(argv).parse_args(argv)
    with contextlib.suppress(ValueError):  # only possible in the main thread
        signal.signal(signal.SIGTERM, _interrupt)
    try:
        return int(args.func(args) or 0)
    except Exception as e:
        failure = _failure(e)
        if failure is None:
            raise
        status, message = failure
        print(f"bogie-cosim: {message}", file=sys.stderr)
        return status
    except KeyboardInterrupt as e:
        print(f"bogie-cosim: interrupted{f': {e}' if str(e) else ''}", file=sys.stderr)
        return 130


