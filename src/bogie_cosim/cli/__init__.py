"""The ``bogie-cosim`` command line: parses, calls the library, prints (see :mod:`.main`)."""

from .main import build_parser, main

__all__ = ["build_parser", "main"]
