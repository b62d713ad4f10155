"""The one-source rule: the native FMUs compute what the core computes, for any parameters.

* The traced expression graph, evaluated at random parameter values and
  speeds, gives the core's own matrices (state matrix, forcing maps, outputs
  over the basis, switch rows, flange law, initial state) built numerically
  with those values, to 1e-12: no parameter is frozen at its traced value.
* Each native FMU, instantiated with random parameters (and for WheelRail a
  random speed and an initial displacement beyond the flange clearance, so
  that the steps go through contact events), steps like the core unit that
  the pythonfmu slave builds from the same values, to 1e-9 of each output's
  range.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from bogie_core.track import track_csv_text
from bogie_native import export, trace
from bogie_native.specs import SPECS
from orchestrator.slave import FmuModel
from tests.fmu.raw_fmi import OK, RawInstance

RNG_SEED = 20261216


def random_values(spec, variant, rng):
    """Random parameter values (p[] order) around the defaults, keeping signs, plus the speed."""
    values = []
    for name in variant.graph.symbols:
        if name == "v":
            values.append(rng.uniform(10.0, 90.0))
            continue
        var = next(v for v in export.variables(export.slave_instance(spec.slave)) if v.name == name)
        start = float(variant.fixed.get(name, var.start))
        if var.type == "I" or name in variant.fixed:
            values.append(start)
        else:
            values.append(start * rng.uniform(0.7, 1.3) if start else rng.uniform(0.0, 0.01))
    return values


def core_matrices(spec, variant, values, folder):
    """The same matrices from the core with plain floats (the slave's build_unit at these values; a file the
    runtime reads itself, such as the profile law's table, is the exporter's placeholder, written into folder)."""
    slave = export.slave_instance(spec.slave)
    names = variant.graph.symbols
    for var in export.variables(slave):
        if var.kind != "p":
            continue
        if var.type == "S" and var.name in spec.placeholders and var.name not in variant.fixed:
            slave._strings[var.vr] = str(spec.placeholders[var.name](folder))
        elif var.type == "S":
            slave._strings[var.vr] = variant.fixed.get(var.name, var.start)
        elif var.type == "I":
            slave._ints[var.vr] = int(values[names.index(var.name)])
        else:
            slave._r[var.vr] = values[names.index(var.name)]
    unit = slave.build_unit()
    st = unit.stepper
    v = values[names.index("v")] if "v" in names else 1.0
    out = {}
    for region in variant.regions:
        B = st.basis_matrix(region, v)
        out[region] = {"A": st._state_matrix(region, v) if st.n else np.zeros((0, 0)),
                       "L": np.vstack(st._forcing(region, v)) if st.n else np.zeros((0, st.lay.n_in)),
                       "OB": unit.output_matrix(region, v) @ B,
                       "SW": st._switch_rows() @ B if st._contacts else np.zeros((0, B.shape[1]))}
    law = [x for _, _, lw in st._contacts for x in (lw.k_r, lw.c_r, lw.delta)]
    return out, law, list(st.z)


VARIANTS = [(name, k) for name, spec in SPECS.items() for k in range(len(spec.variants))]


class _Traced(dict):
    """The traced variants per unit, exported when first asked for (units that cannot be exported skip)."""

    def __missing__(self, name: str):
        self[name] = export.export(SPECS[name])[1]
        return self[name]


@pytest.fixture(scope="module")
def traced():
    return _Traced()


@pytest.mark.parametrize(("name", "k"), VARIANTS, ids=[f"{n}-{k}" for n, k in VARIANTS])
def test_traced_graph_is_the_core_at_other_parameters(traced, tmp_path, name, k):
    spec, variant = SPECS[name], traced[name][k]
    rng = np.random.default_rng(RNG_SEED + k)
    for _ in range(3):
        values = random_values(spec, variant, rng)
        assert all(trace.guard_holds(variant.graph, g, values) for g in variant.guards)
        ref, law, z0 = core_matrices(spec, variant, values, tmp_path)
        for region in variant.regions:
            for key, mat in variant.mats[region].items():
                got = np.array(trace.evaluate(variant.graph, list(np.ravel(mat)), values)).reshape(mat.shape)
                want = np.asarray(ref[region][key], dtype=float)
                scale = max(np.abs(want).max(initial=0.0), 1e-300)
                np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale, err_msg=f"{name} {region} {key}")
        assert trace.evaluate(variant.graph, variant.law, values) == pytest.approx(law, rel=1e-12)
        assert trace.evaluate(variant.graph, variant.z0, values) == pytest.approx(z0, rel=1e-12, abs=1e-300)


def test_a_frozen_parameter_is_caught(traced, tmp_path):
    """Guard of the test above: a graph that lost a parameter (here: f_eta frozen) differs from the core."""
    spec, variant = SPECS["WheelRail"], traced["WheelRail"][0]
    values = random_values(spec, variant, np.random.default_rng(1))
    frozen = list(values)
    frozen[variant.graph.symbols.index("f_eta")] = spec.slave and export.variables(
        export.slave_instance(spec.slave))[variant.graph.symbols.index("f_eta")].start
    ref, _, _ = core_matrices(spec, variant, values, tmp_path)
    mat = variant.mats[(0,)]["OB"]
    got = np.array(trace.evaluate(variant.graph, list(np.ravel(mat)), frozen)).reshape(mat.shape)
    assert np.abs(got - ref[(0,)]["OB"]).max() > 1e-6 * np.abs(ref[(0,)]["OB"]).max()


# -- the compiled FMUs against the core unit ---------------------------------------------------------------
CASES = {
    "WheelRail": {"ports": {"frame.y": 2e-3, "der(frame.y)": 0.02, "der(frame.y,2)": 0.1, "F_drive": 500.0,
                            "der(F_drive)": 1e4},
                  "init": {"y0": 0.0095, "vy0": 0.05}},
    "BogieFrame": {"ports": {"wheelset1.y": 1e-3, "der(wheelset1.y)": 0.01, "der(wheelset2.psi,2)": 0.01,
                             "drive2.M": 50.0, "carbody.psi": 1e-4},
                   "init": {"y0": 1e-3, "vpsi0": 1e-3}},
    "DriveUnit": {"ports": {"frame.y": 2e-3, "der(frame.psi)": 1e-3, "wheelset.y": 3e-3}, "init": {"y0": 1e-3}},
    "CarBody": {"ports": {"bogie1.F": 300.0, "der(bogie2.M)": 1e3}, "init": {"y0": 1e-3}},
}
STEPS, H = 150, 0.005


def perturbed(spec, rng, fixed):
    """Random Real parameters of the slave (starts scaled by 0.8..1.2), keeping the structural ones."""
    params = {}
    for var in export.variables(export.slave_instance(spec.slave)):
        if var.kind == "p" and var.type == "R" and var.name not in fixed and var.start and not var.name.endswith("0"):
            params[var.name] = float(var.start) * rng.uniform(0.8, 1.2)
    return params


def set_string(inst, name, text):
    """fmi2SetString of one variable."""
    refs = (ctypes.c_uint * 1)(inst.vr(name))
    vals = (ctypes.c_char_p * 1)(text.encode())
    return inst.call("fmi2SetString", refs, 1, vals)


def core_unit(spec, values, strings, ints):
    slave = export.slave_instance(spec.slave)
    for var in export.variables(slave):
        if var.kind == "p" and var.name in values:
            slave._r[var.vr] = values[var.name]
        elif var.kind == "p" and var.name in strings:
            slave._strings[var.vr] = strings[var.name]
        elif var.kind == "p" and var.name in ints:
            slave._ints[var.vr] = ints[var.name]
    return slave.build_unit()


PHYSICAL = {"parameterization": "physical"}
#: a WheelRail on a track file: many sub-steps per step, the 2 m window filled (``TRACK`` becomes the file)
ON_TRACK = {"track_file": "TRACK"}
FMU_CASES = [("WheelRail", {}, {}), ("WheelRail", ON_TRACK, {}), ("BogieFrame", {}, {"n_axles": 3}),
             ("DriveUnit", {}, {}), ("DriveUnit", PHYSICAL, {"sigma": -1}), ("CarBody", {}, {})]


@pytest.mark.parametrize(("name", "strings", "ints"), FMU_CASES,
                         ids=[f"{n}-{'-'.join(map(str, s.values()))}{i}" for n, s, i in FMU_CASES])
def test_native_fmu_steps_like_the_core_at_random_parameters(native_dir, tmp_path, name, strings, ints):
    spec = SPECS[name]
    rng = np.random.default_rng(RNG_SEED)
    if strings.get("track_file") == "TRACK":
        s = np.arange(-5.0, 60.0, 0.05)
        path = tmp_path / "track.csv"
        path.write_text(track_csv_text(s, 2e-3 * np.sin(s / 1.3) + 5e-4 * rng.normal(size=s.size)))
        strings = {**strings, "track_file": str(path)}
    case = CASES[name]
    values = {**perturbed(spec, rng, {**strings, **ints}), **case["init"]}
    ports = dict(case["ports"])
    if name == "WheelRail":
        ports["v"] = rng.uniform(20.0, 80.0)
    unit = core_unit(spec, values, strings, ints)
    inputs = [ports.get(p, 0.0) for p in type(unit).INPUTS]

    inst = RawInstance(FmuModel(native_dir / f"{name}.fmu"))
    try:
        assert inst.setup() == OK
        assert inst.set_real(list(values), list(values.values())) == OK
        if ints:
            assert inst.set_integer(list(ints), list(ints.values())) == OK
        for k, text in strings.items():
            assert set_string(inst, k, text) == OK, inst.log
        assert inst.set_real(list(type(unit).INPUTS), inputs) == OK
        assert inst.enter() == OK and inst.exit() == OK, inst.log
        outputs = list(type(unit).OUTPUTS)
        got, want = [], [list(unit.start(inputs))]
        got.append(inst.get_real(outputs)[1])
        for n in range(STEPS):
            assert inst.do_step(n * H, H) == OK, inst.log
            got.append(inst.get_real(outputs)[1])
            want.append(list(unit.step(inputs, H)))
    finally:
        inst.free()
    got, want = np.array(got), np.array(want)
    if name == "WheelRail":
        assert unit.events > 0  # the run went through flange contact events
    moved = 0
    for j, out in enumerate(outputs):
        span, size = np.ptp(want[:, j]), np.abs(want[:, j]).max()
        err = np.abs(got[:, j] - want[:, j]).max()
        # 1e-9 of the range; a signal that is zero up to rounding (|x| ~ 1e-17) is held to rounding
        assert err <= 1e-9 * span + 1e-14 * size + 1e-300, f"{name}.{out}: {err:.3g} (range {span:.3g})"
        moved += span > 1e-6 * size
    assert moved >= 4  # the inputs and initial state excite the unit


def test_parameters_without_effect_are_found(traced):
    """A parameter the traced core never uses is refused unless declared (here WheelRail's generated-track ones);
    the only one left, a track file's fade-in, is refused at a value other than its default (docs/native.md)."""
    spec = SPECS["WheelRail"]
    names = [v.name for v in export.variables(export.slave_instance(spec.slave)) if v.kind == "p" and v.type != "S"]
    assert export.unused_parameters(spec, traced["WheelRail"], names) == ["track_fade_in_m"]
    bare = export.NativeSpec(spec.name, spec.slave, speed_port="v", track=True, runtime=spec.runtime)
    assert export.unused_parameters(bare, traced["WheelRail"], names) == sorted(
        [*spec.ignored, "track_fade_in_m"], key=names.index)


def test_drive_values_keep_traced_numbers():
    """The core hook the tracer needs: drive_from_values keeps a float subclass (parameters.real), so a
    traced f_y stays traced; plain values are converted as before."""
    from bogie_core.parameters import drive_from_values, real

    class Marked(float):
        pass

    f_y = Marked(2.5)
    drive = drive_from_values("modal", {"f_y": f_y, "xi_y": 0.3, "m_d": 1765, "I_d": 1019})
    assert drive.f_y is f_y and type(drive.m_d) is float and drive.m_d == 1765.0
    assert real("1.5") == 1.5 and type(real(3)) is float
