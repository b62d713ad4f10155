"""Bad input to the native FMUs gives fmi2Error or fmi2Discard with a message, never a crash,
as the pythonfmu FMUs do (docs/reliability.md); the FMU state is complete and its bytes are checked.
"""

from __future__ import annotations

import ctypes

import pytest
from fmpy.fmi2 import FMU2Slave

from orchestrator.slave import FmuModel, fmi2_callbacks
from tests.fmu.raw_fmi import DISCARD, ERROR, OK, RawInstance

from .test_one_source import set_string


@pytest.fixture(scope="module")
def models(native_dir):
    return {name: FmuModel(native_dir / f"{name}.fmu") for name in ("WheelRail", "BogieFrame", "DriveUnit", "CarBody")}


@pytest.fixture
def wheelrail(models):
    inst = RawInstance(models["WheelRail"])
    yield inst
    inst.free()


def test_non_finite_input_is_refused(wheelrail):
    wheelrail.initialize()
    assert wheelrail.set_real(["frame.y"], [float("nan")]) == ERROR
    assert "frame.y" in wheelrail.log[-1] and "finite" in wheelrail.log[-1]
    assert wheelrail.do_step(0.0, 0.005) == ERROR  # the error state is terminal


@pytest.mark.parametrize("h", [-0.005, 0.0, float("inf"), float("nan")])
def test_bad_step_is_refused(wheelrail, h):
    wheelrail.initialize()
    assert wheelrail.do_step(0.0, h) == ERROR
    assert "step size" in wheelrail.log[-1]


def test_calls_out_of_order_are_refused(models):
    for name, model in models.items():
        inst = RawInstance(model)
        try:
            assert inst.do_step(0.0, 0.005) == ERROR, name
            assert "instantiated state" in inst.log[-1]
        finally:
            inst.free()
        inst = RawInstance(model)
        try:
            assert inst.get_real(["y"])[0] == ERROR  # outputs are not readable before initialisation
            inst = RawInstance(model)
            inst.initialize()
            assert inst.exit() == ERROR and "stepping state" in inst.log[-1]
        finally:
            inst.free()


def test_fixed_parameter_after_initialisation_is_refused(wheelrail):
    wheelrail.initialize()
    assert wheelrail.set_real(["m_w"], [3000.0]) == ERROR
    assert "m_w is a fixed parameter" in wheelrail.log[-1]


@pytest.mark.parametrize(("model", "name", "value", "words"), [
    ("WheelRail", "m_w", -1.0, ("m_w = -1", "m_w > 0")),
    ("WheelRail", "delta", -0.001, ("delta", ">= 0")),
    ("WheelRail", "v", 0.5, ("v = 0.5", ">= 1 m/s")),
    ("WheelRail", "rk4_step_s", 0.0, ("rk4_step_s", "> 0")),
    ("WheelRail", "sample_step_max_s", 0.0, ("sample_step_max_s = 0", "> 0 s")),
    ("WheelRail", "track_fade_in_m", 5.0, ("track_fade_in_m = 5", "pythonfmu WheelRail")),
    ("CarBody", "x_pivot2", 7.0, ("x_pivot1", "x_pivot2")),
    ("DriveUnit", "f_y", 0.0, ("f_y = 0", "f_y > 0")),
    ("BogieFrame", "c_sy", -5.0, ("c_sy = -5", ">= 0")),
])
def test_invalid_parameter_is_refused_at_initialisation(models, model, name, value, words):
    inst = RawInstance(models[model])
    try:
        assert inst.setup() == OK and inst.set_real([name], [value]) == OK and inst.enter() == OK
        assert inst.exit() == ERROR
        assert all(w in inst.log[-1] for w in words), inst.log[-1]
    finally:
        inst.free()


@pytest.mark.parametrize(("name", "value", "words"), [
    ("irregularity", "DB-high", ("irregularity = 'DB-high'", "bogie-cosim track", "track_file")),
    ("creep_model", "shen-hedrick-elkins", ("creep_model", "linear creep only", "fmus/WheelRail.fmu")),
    ("contact_model", "profile", ("contact_table = ''", "law table", "set contact_table")),
    ("contact_model", "wheel", ("contact_model = 'wheel'", "expected 'conicity' or 'profile'")),
    ("track_file", "/nonexistent/track.csv", ("track_file = '/nonexistent/track.csv'", "readable")),
])
def test_unsupported_feature_is_refused_naming_the_alternative(wheelrail, name, value, words):
    assert wheelrail.setup() == OK and set_string(wheelrail, name, value) == OK and wheelrail.enter() == OK
    assert wheelrail.exit() == ERROR
    assert all(w in wheelrail.log[-1] for w in words), wheelrail.log[-1]


def test_invalid_sub_step_count_is_refused(wheelrail):
    assert wheelrail.setup() == OK and wheelrail.set_integer(["samples_per_wavelength"], [0]) == OK
    assert wheelrail.enter() == OK and wheelrail.exit() == ERROR
    assert "samples_per_wavelength = 0" in wheelrail.log[-1] and ">= 1" in wheelrail.log[-1], wheelrail.log[-1]


def test_wrong_guid_is_refused_at_instantiation(models):
    model, log = models["CarBody"], []
    callbacks, _key = fmi2_callbacks(log)
    fmu = FMU2Slave(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=model.directory,
                    modelIdentifier=model.identifier, instanceName="wrong-guid")
    with pytest.raises(Exception, match="nstantiate"):
        fmu.instantiate(callbacks=callbacks)
    assert "GUID does not match" in log[-1], log


def test_unsupported_structure_is_refused(models):
    inst = RawInstance(models["BogieFrame"])
    try:
        assert inst.setup() == OK and inst.set_integer(["n_axles"], [4]) == OK and inst.enter() == OK
        assert inst.exit() == ERROR and "n_axles = 2" in inst.log[-1] and "n_axles = 3" in inst.log[-1]
    finally:
        inst.free()


def test_step_beyond_the_bounds_is_discarded(wheelrail):
    wheelrail.initialize()
    assert wheelrail.set_real(["F_drive"], [5e7]) == OK
    assert wheelrail.do_step(0.0, 0.005) == DISCARD
    assert "derailed" in wheelrail.log[-1] or "exceeds the bound" in wheelrail.log[-1]
    assert wheelrail.do_step(0.005, 0.005) == ERROR  # step failed: no further steps


# -- FMU state --------------------------------------------------------------------------------------------
def _run(inst, steps, first=0, ramp=False):
    rows = []
    for k in range(first, first + steps):
        if ramp:  # a changing speed: the step matrices are interpolated, depending on the last step's speed
            assert inst.set_real(["v"], [50.0 + 0.1 * k]) == OK
        assert inst.do_step(k * 0.005, 0.005) == OK, inst.log
        rows.append(inst.get_real(["y", "psi", "H", "F_flange", "H_lp", "H_2m", "H_max", "y_r_min", "H_2m_max"])[1])
    return rows


def _serialize(inst, state):
    size = ctypes.c_size_t()
    assert inst.call("fmi2SerializedFMUstateSize", state, ctypes.byref(size)) == OK
    buf = (ctypes.c_char * size.value)()
    assert inst.call("fmi2SerializeFMUstate", state, buf, size) == OK
    return bytes(buf)


def _deserialize(inst, data):
    state = ctypes.c_void_p()
    buf = (ctypes.c_char * len(data)).from_buffer_copy(data)
    return inst.call("fmi2DeSerializeFMUstate", buf, ctypes.c_size_t(len(data)), ctypes.byref(state)), state


def test_state_restores_bit_for_bit_through_serialisation(models):
    inst = RawInstance(models["WheelRail"])
    try:
        inst.setup()
        inst.set_real(["y0", "vy0", "delta"], [0.0, 0.5, 0.003])
        inst.enter()
        inst.exit()
        _run(inst, 1, ramp=True)
        status, state = inst.get_state()  # mid-ramp: the next step interpolates from the last step's speed
        assert status == OK
        data = _serialize(inst, state)
        inst.free_state(state)
        first = _run(inst, 60, 1, ramp=True)
        status, restored = _deserialize(inst, data)
        assert status == OK, inst.log
        assert inst.set_state(restored) == OK
        assert _run(inst, 60, 1, ramp=True) == first
        assert any(row[3] != 0.0 for row in first)  # the replayed steps include flange contact
        inst.free_state(restored)
    finally:
        inst.free()


@pytest.mark.parametrize(("damage", "words"), [
    (lambda b: b[:-1], "bytes"),
    (lambda b: b[:10], "too short"),
    (lambda b: b"XXXX" + b[4:], "not a serialised state"),
    (lambda b: b[:200] + bytes([b[200] ^ 1]) + b[201:], "checksum"),
    (lambda b: b[:4] + b"\x07" + b[5:], "version"),
    (lambda b: b[:9] + (b"1" if b[9:10] == b"0" else b"0") + b[10:], "another FMU"),  # a GUID digit changed
])
def test_damaged_state_bytes_are_refused(models, damage, words):
    inst = RawInstance(models["WheelRail"])
    try:
        inst.initialize()
        _, state = inst.get_state()
        data = _serialize(inst, state)
        status, _ = _deserialize(inst, damage(data))
        assert status == ERROR and words in inst.log[-1], inst.log[-1:]
    finally:
        inst.free()
