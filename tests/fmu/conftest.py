"""Fixtures of the FMU tests: the plain C host and a recipient's Python (see tests/fmu/hosts.py)."""

from __future__ import annotations

from pathlib import Path

import pytest

from . import hosts


@pytest.fixture(scope="session")
def c_host(tmp_path_factory) -> Path:
    """The plain C FMI host (c_host/host.c) built for Linux; skips without a C compiler."""
    try:
        return hosts.build_c_host(tmp_path_factory.mktemp("c_host"))
    except hosts.HostUnavailable as e:
        pytest.skip(str(e))


@pytest.fixture(scope="session")
def recipient_python() -> Path:
    """python of a venv of another CPython minor with only fmpy, numpy, scipy; skips if none is installed."""
    try:
        return hosts.recipient_python()
    except hosts.HostUnavailable as e:
        pytest.skip(str(e))
