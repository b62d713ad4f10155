"""The ``bogie-cosim`` command line: parse, call the library, write files.

Each subcommand has a module in :mod:`bogie_cosim.cli`, listed in
:data:`~bogie_cosim.cli.commands.COMMANDS` and imported only when it runs. Library
errors become one-line messages: bad input exits with status 2, a failed simulation
with 1, and no traceback is printed.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import signal
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path

from .commands import register_commands

EXIT_FAILED, EXIT_USAGE = 1, 2
#: numpy's floating-point RuntimeWarnings ("overflow encountered in matmul", ...).
NUMPY_FLOAT_WARNINGS = r"(overflow|invalid value|divide by zero|underflow) encountered"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message}\n")


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The argument parser: every subcommand, the one that ``argv`` names with its options."""
    parser = _Parser(prog="bogie-cosim", description="FMI co-simulation of a locomotive bogie with "
                                                     "flexibly suspended drive units.",
                     epilog="The documents cited in the help texts and messages (docs/model.md, docs/sweeps.md, "
                            "fmus/README.md, ...) are installed with the package: bogie-cosim docs TOPIC prints one "
                            "(bogie-cosim docs lists them).")
    parser.add_argument("--version", action=_VersionAction, help="print the version and exit")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    register_commands(sub, argv)
    return parser


class _VersionAction(argparse.Action):
    """``--version``: the installed version, looked up only when asked (``importlib.metadata`` costs
    about 30 ms of every command's start-up)."""

    def __init__(self, option_strings: Sequence[str], dest: str = argparse.SUPPRESS, help: str | None = None):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, help=help)

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(f"{parser.prog} {_version()}")  # on stdout, as argparse's "version" action
        parser.exit()


def _version() -> str:
    from importlib import metadata

    try:
        return metadata.version("bogie-cosim")
    except metadata.PackageNotFoundError:  # pragma: no cover - run from a source tree
        return "unknown"


#: Commands whose --out is not a results folder they own: build writes the FMUs into fmus/ (which
#: holds the README), and the others take no --out.
NOT_OWNED = ("build",)
#: Files a command always writes (removed when it runs again and does not write them).
#: Commands whose studies (this positional argument) share one --out: each study is its own entry of
#: the manifest, so `drive-study step` keeps what `drive-study vcrit` wrote there (docs/drive.md).
STUDY_ARGUMENT = {"drive-study": "study", "study": "name"}
KNOWN_OUTPUTS = {"run": ("results.csv", "results.npz", "results.partial.csv", "summary.json", "lateral.png",
                         "track_shift_force.png")}


def _manifest_key(args: argparse.Namespace) -> str:
    """The command's entry in the manifest of its --out: its name, with the study where studies share a folder."""
    if args.command in STUDY_ARGUMENT:
        return f"{args.command} {getattr(args, STUDY_ARGUMENT[args.command])}"
    return args.command


def _output_folder(args: argparse.Namespace):
    """The --out folder the command owns (claimed), or a null context."""
    out = getattr(args, "out", None)
    if out is None or args.command in NOT_OWNED:
        return contextlib.nullcontext()
    from ..output.folder import OutputFolder

    return OutputFolder(out, _manifest_key(args), known=KNOWN_OUTPUTS.get(args.command, ()),
                        clean=not getattr(args, "resume", False))


def _json_result(args: argparse.Namespace, status: int, text: str) -> None:
    """--json of a command without its own JSON output: the lines it printed, the files it wrote and,
    for a command that names them, its result values."""
    from ..output.folder import read_manifest

    out = getattr(args, "out", None)
    files = []
    if out is not None and Path(out).is_dir():
        files = [str(Path(out) / f) for f in (read_manifest(Path(out)) or {"commands": {}})["commands"]
                 .get(_manifest_key(args), [])]
    record = {"command": args.command, "exit_status": status, "out": None if out is None else str(out),
              "files": files, "lines": text.splitlines()}
    if out is not None and getattr(args, "json_results", ()):  # the result values (options.json_results)
        from ..output.results import read_result

        record["results"] = {name: read_result(Path(out) / name) for name in args.json_results
                             if (Path(out) / name).is_file()}
    print(json.dumps(record, indent=2))


def _quiet_broken_pipe() -> int:
    """``bogie-cosim ... | head``: stop quietly, as a Unix filter does (exit 141 = 128 + SIGPIPE)."""
    with contextlib.suppress(OSError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    return 141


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
    # the handlers first: a Ctrl-C or SIGTERM during the imports below (numpy, fmpy, a command) or
    # while the FMUs load ends with exit 130 and one line, as during the run
    with contextlib.suppress(ValueError):  # only possible in the main thread
        signal.signal(signal.SIGTERM, _interrupt)  # SIGINT raises KeyboardInterrupt already
    # numpy's floating-point warnings (overflow, invalid value) from the units' arithmetic never reach
    # the user: a unit's non-finite output ends the run as a fault, with one line naming it
    warnings.filterwarnings("ignore", category=RuntimeWarning, message=NUMPY_FLOAT_WARNINGS)
    warnings.formatwarning = _one_line_warning
    try:
        argv = sys.argv[1:] if argv is None else list(argv)
        args = build_parser(argv).parse_args(argv)
        return _call(args)
    except BrokenPipeError:
        return _quiet_broken_pipe()
    except Exception as e:
        failure = _failure(e)
        if failure is None:
            raise
        status, message = failure
        print(f"bogie-cosim: {message}", file=sys.stderr)
        return status
    except KeyboardInterrupt as e:
        text = str(e)  # "interrupted after ... macro steps; partial results in ...", or empty for a bare Ctrl-C
        message = text if text.startswith("interrupted") else f"interrupted: {text}" if text else "interrupted"
        print(f"bogie-cosim: {message}", file=sys.stderr)
        return 130


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    """A warning as the CLI prints it: one line, its category and message, no source line."""
    return f"bogie-cosim: warning: {category.__name__}: {' '.join(str(message).split())}\n"


def _call(args: argparse.Namespace) -> int:
    """Run the command in its claimed --out folder; with --json (and no JSON of its own) wrap its text."""
    wrap = getattr(args, "json", False) and not getattr(args, "native_json", False)
    with _output_folder(args):
        if not wrap:
            return int(args.func(args) or 0)
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            status = int(args.func(args) or 0)
    _json_result(args, status, buffer.getvalue())
    return status
