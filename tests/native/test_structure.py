"""The declared structure (bogie_native.structure, traced) against the core's own outputs, perturbed.

For every variant of every unit, in free running and in flange contact on an irregular track, the
core unit (built by the slave's ``build_unit``, as both FMU kinds build it) is stepped a little; then
each input alone is perturbed and the linear outputs at the same state are recomputed
(``outputs_at``). An output that moves must be declared dependent on that input, and every declared
dependency must be seen to move in some variant and contact state: the declaration is exact over
the unit's variants, neither missing a dependency nor adding one.
"""

from __future__ import annotations

import numpy as np
import pytest

from bogie_native.export import slave_instance
from bogie_native.specs import SPECS
from bogie_native.structure import unit_structure

H = 0.005


def _unit(model: str, fixed: dict, extra: dict):
    """The core unit of ``model`` as its slave builds it, at other parameter values than the defaults: every
    Real parameter scaled by a random factor in [0.9, 1.1], and about 0.05 where its default is 0 (the dampers,
    the initial rates), so that no dependency hides behind a value that happens to cancel it."""
    slave = slave_instance(SPECS[model].slave)
    rng = np.random.default_rng(5)
    other = {slave.vars[vr].name: x * rng.uniform(0.9, 1.1) if x else 0.05 * rng.uniform(0.5, 1.5)
             for vr, x in enumerate(slave._r)
             if slave._kind[vr] == 0 and vr not in slave._strings and vr not in slave._ints}
    for name, value in {**other, **fixed, **extra}.items():
        vr = slave._names[name]
        if vr in slave._strings:
            slave._strings[vr] = value
        elif vr in slave._ints:
            slave._ints[vr] = int(value)
        else:
            slave._r[vr] = float(value)
    return slave.build_unit()


def _cases(model: str, fixed: dict) -> list[dict]:
    """Extra parameters: free running, and (WheelRail) in flange contact on an irregular track (with the profile
    contact law, whose table ends at 15 mm: starting near the centre, and where its flange contact begins,
    S1002 on 60E1 at about 7 mm)."""
    if model != "WheelRail":
        return [{}]
    if fixed.get("contact_model") == "profile":
        return [{"y0": 1e-3, "psi0": 1e-3}, {"irregularity": "DB-high", "track_length_m": 200.0, "y0": 0.0075,
                                            "psi0": 1e-3, "x": 1.25}]
    return [{}, {"irregularity": "DB-high", "track_length_m": 200.0, "y0": 0.0125, "x": 1.25}]


@pytest.mark.parametrize("model", list(SPECS))
def test_declared_dependencies_are_exactly_the_cores(model):
    structure = unit_structure(model)
    ports = list(structure.inputs)
    seen: set[tuple[str, str]] = set()
    rng = np.random.default_rng(11)
    for fixed in SPECS[model].variants:
        for extra in _cases(model, fixed):
            unit = _unit(model, fixed, extra)
            linear = list(type(unit).LINEAR)
            values = np.array([55.0 if p == "v" else 1e-4 * rng.normal() for p in ports])
            unit.start(values)
            for _ in range(3):
                values = np.array([55.0 if p == "v" else 1e-4 * rng.normal() for p in ports])
                unit.step(values, H)
            base = unit.outputs_at(values)
            for j, port in enumerate(ports):
                moved = values.copy()
                moved[j] += 1.0 if port == "v" else 1e-3
                changed = np.flatnonzero(unit.outputs_at(moved) != base)
                for r in changed:
                    declared = {d for d, _ in structure.stepping[linear[r]]}
                    assert port in declared, (fixed, extra, linear[r], port)
                    seen.add((linear[r], port))
            assert np.array_equal(unit.outputs_at(values), base), "outputs_at changed the unit"
    declared_all = {(o, d) for o in structure.outputs for d, _ in structure.stepping[o]}
    assert declared_all == seen, sorted(declared_all - seen)
