"""Helpers of the sweep tests: tiny sweep files next to the real scenarios."""

from __future__ import annotations

from pathlib import Path

import pytest

FRONT, REAR = "instances.drive_front.parameters.f_y", "instances.drive_rear.parameters.f_y"


def toml_value(v) -> str:
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {toml_value(x)}" for k, x in v.items()) + "}"
    return repr(v)


def write_sweep_file(directory: Path, scenario: Path, axes: list[dict], stop: float = 0.2,
                     metrics: list[str] | None = None, name: str = "tiny") -> Path:
    """A sweep of ``scenario`` with ``axes`` and simulation.stop = ``stop``, written to ``directory``."""
    lines = [f'name = "{name}"', f'scenario = "{scenario}"', f'set = ["simulation.stop = {stop}"]']
    for axis in axes:
        lines += ["[[axes]]", *(f"{k} = {toml_value(v)}" for k, v in axis.items())]
    if metrics is not None:
        lines += ["[metrics]", f"collect = {toml_value(metrics)}"]
    path = directory / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.fixture
def write_sweep(tmp_path, scenarios):
    """write_sweep(axes, stop=0.2, metrics=None, name="tiny") -> a sweep of paper_bogie.toml in tmp_path."""

    def write(axes, **kwargs) -> Path:
        return write_sweep_file(tmp_path, scenarios / "paper_bogie.toml", axes, **kwargs)

    return write
