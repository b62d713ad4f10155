"""Fixtures of the FMU tests: the plain C host (see tests/fmu/hosts.py)."""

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
