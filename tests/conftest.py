"""Shared fixtures: the built FMUs (built once per session if fmus/ has none) and paths."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

import orchestrator  # noqa: F401  (one BLAS thread; also enforced at run time by Simulation)

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory) -> Path:
    """Directory with DriveUnit.fmu, WheelRail.fmu and BogieFrame.fmu built from this checkout."""
    from bogie_fmu_base.build import FMUS, build_fmu, up_to_date

    repo = ROOT / "fmus"
    if up_to_date(repo):
        return repo
    out = Path(os.environ.get("BOGIE_TEST_FMU_DIR") or tmp_path_factory.mktemp("fmus"))
    for m in FMUS:
        build_fmu(m, out)
    return out


@pytest.fixture(scope="session")
def scenarios() -> Path:
    """The scenarios/ directory."""
    return SCENARIOS
