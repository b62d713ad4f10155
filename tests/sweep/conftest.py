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
    return repr(v)


@pytest.fixture
def write_sweep(tmp_path, scenarios):
    """write_sweep(axes=[{path, values}], stop=0.2, metrics=None, name) -> path of a sweep file in tmp_path."""

    def write(axes, stop=0.2, metrics=None, name="tiny", extra_set=()) -> Path:
        lines = [f'name = "{name}"', f'scenario = "{scenarios / "paper_bogie.toml"}"',
                 "set = " + toml_value([f"simulation.stop = {stop}", *extra_set])]
        for axis in axes:
            lines.append("[[axes]]")
            lines += [f"{k} = {toml_value(v)}" for k, v in axis.items()]
        if metrics is not None:
            lines += ["[metrics]", f"collect = {toml_value(metrics)}"]
        path = tmp_path / f"{name}.toml"
        path.write_text("\n".join(lines) + "\n")
        return path

    return write
