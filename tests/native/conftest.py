"""Native FMUs built once per session from this checkout (bogie_native.pack)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def native_dir(tmp_path_factory) -> Path:
    """Directory with the four native FMUs (linux64, and win64 when mingw-w64 is installed)."""
    from bogie_native.pack import build_native_fmus

    out = Path(os.environ.get("BOGIE_TEST_NATIVE_DIR") or tmp_path_factory.mktemp("native"))
    build_native_fmus(out)
    return out
