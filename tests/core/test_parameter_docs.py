"""The parameter pages say what the code does: docs/model.md's tables (§2 Table 1, §5b Table 2)
are the defaults of bogie_core.parameters, and docs/deviations.md's validation rules are the
rules of the parameter fields. Tolerance: exact for the tables (1e-12 relative), except P_0,
which docs/model.md rounds to 206.0e3 N (1e-3)."""

from __future__ import annotations

import re
from dataclasses import fields
from pathlib import Path

import pytest

from bogie_core.locomotive import CarBodyParams
from bogie_core.parameters import DRIVE_PRESETS, BogieParams, ModalDrive, PhysicalDrive

ROOT = Path(__file__).resolve().parents[2]
NUMBER = re.compile(r"[-−]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")
#: docs/model.md §2 symbols -> (object, field, factor: the table gives factor × the field).
TABLE1 = {"m_w": ("bogie", "m_w", 1), "I_w": ("bogie", "I_w", 1), "m_f": ("bogie", "m_f", 1),
          "I_f": ("bogie", "I_f", 1), "m_d": ("modal", "m_d", 1), "I_d": ("modal", "I_d", 1),
          "k_px": ("bogie", "k_px", 1), "k_py": ("bogie", "k_py", 1), "k_sx": ("bogie", "k_sx", 1),
          "k_sy": ("bogie", "k_sy", 1), "c_sx": ("bogie", "c_sx", 1), "c_sy": ("bogie", "c_sy", 1),
          "2b": ("bogie", "b", 2), "2l_0": ("bogie", "l_0", 2), "2l_1": ("bogie", "l_1", 2),
          "2l_2": ("bogie", "l_2", 2), "r_0": ("bogie", "r_0", 1), "λ_e": ("bogie", "lambda_e", 1),
          "f_ξ": ("bogie", "f_xi", 1), "f_η": ("bogie", "f_eta", 1), "k_gy": ("bogie", "k_gy", 1),
          "k_gψ": ("bogie", "k_gpsi", 1), "k_r": ("bogie", "k_r", 1), "δ": ("bogie", "delta", 1),
          "c_r": ("bogie", "c_r", 1)}


def _number(text: str) -> float:
    return float(NUMBER.search(text).group(0).replace("−", "-"))


def _section(text: str, heading: str) -> list[str]:
    lines = text.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(heading))
    end = next((i for i in range(start + 1, len(lines)) if lines[i].startswith("#")), len(lines))
    return lines[start:end]


def _rows(lines: list[str]) -> list[list[str]]:
    rows = [[c.strip() for c in line.strip().strip("|").split("|")] for line in lines if line.startswith("|")]
    return [r for r in rows if not set("".join(r)) <= set("-: ")]


def test_model_page_table_1_is_the_defaults():
    objects = {"bogie": BogieParams(), "modal": ModalDrive()}
    seen = set()
    for symbols, _, values in _rows(_section((ROOT / "docs/model.md").read_text(), "## 2."))[1:]:
        names = [s.strip() for s in symbols.split(",")]
        if names == ["P_0"]:
            assert _number(values.split("=")[1]) == pytest.approx(BogieParams().P_0, rel=1e-3)
            seen.add("P_0")
            continue
        if names == ["v"]:
            continue
        for name, value in zip(names, values.split(","), strict=True):
            obj, field, factor = TABLE1[name]
            assert _number(value) == pytest.approx(factor * getattr(objects[obj], field), rel=1e-12), name
            seen.add(name)
    assert seen == set(TABLE1) | {"P_0"}


def test_model_page_table_2_is_the_drive_presets():
    rows = _rows(_section((ROOT / "docs/model.md").read_text(), "### 5b."))
    header, body = rows[0], rows[1:]
    assert header[1:] == ["h", "l", "l_1", "l_2", "l_3", "k_c", "c_y", "m_d", "I_d"]
    assert [r[0][0] for r in body] == ["A", "B"]
    for row in body:
        preset = DRIVE_PRESETS[row[0][0]]
        for field, cell in zip(header[1:], row[1:], strict=True):
            assert _number(cell) == pytest.approx(getattr(preset, field), rel=1e-12), (row[0][0], field)
    joint = re.search(r"stiffness k_j \*\*\(assumption: (\S+) N/m", (ROOT / "docs/model.md").read_text())
    assert PhysicalDrive().k_j == _number(joint.group(1))


def _rules(rule: str) -> set[str]:
    return {f.name for cls in (BogieParams, ModalDrive, PhysicalDrive, CarBodyParams) for f in fields(cls)
            if f.metadata.get("rule", "pos") == rule}


def test_deviations_page_lists_the_validation_rules():
    text = (ROOT / "docs/deviations.md").read_text()
    bullet = " ".join(text.split("**Validation.**")[1].split("\n- ")[0].split())
    any_sign = re.search(r"([^.]*) may have any sign", bullet)
    non_negative = bullet.split("must be ≥ 0:")[1].split(any_sign.group(1))[0]
    assert set(re.findall(r"`(\w+)`", any_sign.group(1))) == _rules("any")
    assert set(re.findall(r"`(\w+)`", non_negative)) == _rules("nonneg")
