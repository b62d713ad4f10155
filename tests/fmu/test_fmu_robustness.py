"""FMI API robustness of the three FMUs, call by call through fmpy (docs/reliability.md).

Each refused call must return the FMI status the standard prescribes (fmi2Error
for a call out of order or a bad argument, fmi2Discard for a step the model
cannot take), log one line naming the variable or call to the host (even with
loggingOn = false), and never let a non-finite value into the model.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import zipfile

import pytest

from bogie_fmu_base.build import FMUS
from orchestrator.slave import FmuModel

from .raw_fmi import DISCARD, ERROR, FATAL, OK, RawInstance

#: model -> (a fixed parameter, an input, an output)
PORTS = {
    "WheelRail": ("m_w", "frame.y", "y"),
    "BogieFrame": ("m_f", "wheelset1.y", "y"),
    "DriveUnit": ("m_d", "frame.y", "y"),
    "CarBody": ("m_c", "bogie1.F", "y"),
}
H = 0.005


@pytest.fixture(scope="module", params=sorted(PORTS))
def model(request, fmu_dir):
    m = FmuModel(fmu_dir / f"{request.param}.fmu")
    yield m
    m.close()


@pytest.fixture
def inst(model):
    i = RawInstance(model)
    yield i
    i.free()


def ports(model):
    return PORTS[model.identifier]


def outputs(model):
    return model.names("output")


def test_fixed_parameter_after_initialisation_is_an_error(model, inst):
    param = ports(model)[0]
    _, (before,) = inst.get_real([param])
    assert inst.set_real([param], [2 * before]) == OK  # allowed before initialisation
    inst.initialize()
    assert inst.set_real([param], [3 * before]) == ERROR
    assert param in inst.log[-1] and "fixed parameter" in inst.log[-1]
    status, (after,) = inst.get_real([param])
    assert status == OK and after == 2 * before
    assert inst.do_step(0.0, H) == ERROR  # the FMI error state
    assert "error state" in inst.log[-1]


@pytest.mark.parametrize("h", [0.0, -H, math.nan, math.inf, -math.inf])
def test_non_positive_or_non_finite_step_is_an_error(inst, h):
    inst.initialize()
    assert inst.do_step(0.0, h) == ERROR
    assert "step size" in inst.log[-1]


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_is_refused_and_never_propagates(model, inst, bad):
    _, inp, _ = ports(model)
    outs = outputs(model)
    inst.initialize()
    assert inst.set_real([inp], [1e-3]) == OK
    assert inst.do_step(0.0, H) == OK
    _, before = inst.get_real(outs)
    assert inst.set_real([inp], [bad]) == ERROR
    assert inp in inst.log[-1] and "finite" in inst.log[-1]
    status, (value,) = inst.get_real([inp])
    assert status == OK and value == 1e-3  # the refused value was not stored
    status, after = inst.get_real(outs)
    assert status == OK and after == before and all(math.isfinite(x) for x in after)
    assert inst.do_step(H, H) == ERROR


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_parameter_is_refused(model, inst, bad):
    param = ports(model)[0]
    assert inst.set_real([param], [bad]) == ERROR
    assert param in inst.log[-1]


def test_invalid_parameter_refused_at_initialisation_naming_the_field(model, inst):
    param = ports(model)[0]
    assert inst.set_real([param], [-1.0]) == OK  # checked when the unit is built
    assert inst.setup() == OK and inst.enter() == OK
    assert inst.exit() == ERROR
    assert f"{param} = -1.0: expected a value > 0" in inst.log[-1]


#: model -> (parameters, inputs) that make the first steps leave the physical bounds
DIVERGE = {
    "WheelRail": ({"vy0": 20.0}, {}),  # flange contact cannot stop 20 m/s within 38 mm
    "BogieFrame": ({"vy0": 50.0}, {}),  # 0.25 m in one step: beyond Y_MAX = 0.1 m
    "DriveUnit": ({"y0": 0.09}, {"frame.y": 1.0}),  # dragged beyond 0.1 m within a few steps
    "CarBody": ({"vy0": 50.0}, {}),  # 0.25 m in one step: beyond Y_MAX = 0.1 m
}


def test_every_fmu_is_covered():
    assert set(PORTS) == set(DIVERGE) == set(FMUS)


def test_diverging_state_is_discarded(model, inst):
    params, inputs = DIVERGE[model.identifier]
    assert inst.set_real(list(params), list(params.values())) == OK
    inst.initialize()
    assert inst.set_real(list(inputs), list(inputs.values())) == OK
    status, t = OK, 0.0
    for _ in range(100):
        status = inst.do_step(t, H)
        if status != OK:
            break
        t += H
    assert status == DISCARD
    assert "discarded" in inst.log[-1] and ("exceeds the bound" in inst.log[-1] or "derailed" in inst.log[-1])
    status, _ = inst.get_real(outputs(model))  # stepFailed: values may be read ...
    assert status == OK
    assert inst.terminate() == OK  # ... and the run terminated, but not stepped again
    assert inst.do_step(t, H) == ERROR


def test_calls_out_of_order_are_errors(model, inst):
    param, inp, out = ports(model)
    checks = [
        ("fmi2DoStep before initialisation", lambda: inst.do_step(0.0, H)),
        ("exit before enter", inst.exit),
        ("terminate before initialisation", inst.terminate),
        ("output read before initialisation", lambda: inst.get_real([out])[0]),
    ]
    for what, call in checks:
        assert call() == ERROR, what
        assert inst.log, what
        assert inst.reset() == OK
    assert inst.get_real([param])[0] == OK  # parameters may be read any time
    assert inst.setup() == OK and inst.enter() == OK
    assert inst.setup() == ERROR  # setup after entering initialisation
    assert inst.reset() == OK
    inst.initialize()
    assert inst.enter() == ERROR
    assert inst.reset() == OK
    inst.initialize()
    assert inst.terminate() == OK
    assert inst.set_real([inp], [0.0]) == ERROR
    assert inst.reset() == OK
    inst.initialize()
    assert inst.terminate() == OK
    assert inst.do_step(0.0, H) == ERROR


def test_reset_returns_to_the_initial_state(model, inst):
    param, inp, _ = ports(model)
    outs = outputs(model)
    _, default = inst.get_real([param])

    def trajectory():
        assert inst.set_real(["y0"], [1e-3]) == OK
        inst.initialize()
        rows = []
        for k in range(20):
            assert inst.set_real([inp], [1e-3 * math.sin(k)]) == OK
            assert inst.do_step(k * H, H) == OK
            rows.append(inst.get_real(outs)[1])
        return rows

    first = trajectory()
    assert inst.set_real([inp], [math.nan]) == ERROR  # reset also leaves the error state
    assert inst.reset() == OK
    assert inst.get_real([param]) == (OK, default)
    assert trajectory() == first  # bit for bit


def test_fatal_inside_pythonfmu_does_not_crash_the_host(model, inst):
    """A Python exception that does reach pythonfmu (a state with a valid header whose payload is not
    pythonfmu's JSON) is fmi2Fatal, and the shim then refuses every call instead of calling into
    released objects. (Bytes without the shim's header never reach pythonfmu: test_fmu_state_guid.)"""
    from .test_fmu_state_guid import deserialize, with_header

    inst.initialize()
    assert deserialize(inst, with_header(b"notjson!", model.description.guid))[0] == FATAL
    for _ in range(3):
        assert inst.do_step(0.0, H) == ERROR
        assert "unusable after an earlier fmi2Fatal" in inst.log[-1]
    assert inst.reset() == ERROR


def test_stock_pythonfmu_reports_a_refusal_as_fatal(fmu_dir, tmp_path):
    """Why the shim exists: pythonfmu 0.7's own binary turns the same refusal into fmi2Fatal.

    Run in a subprocess, since the stock binary may crash on later calls.
    """
    stock = tmp_path / "WheelRail.fmu"
    with zipfile.ZipFile(fmu_dir / "WheelRail.fmu") as zf, zipfile.ZipFile(stock, "w") as out:
        inner = zf.read("binaries/linux64/libpythonfmu-export.so")
        for info in zf.infolist():
            if info.filename.endswith(("libpythonfmu-export.so", "status_shim.txt")):
                continue
            out.writestr(info, inner if info.filename == "binaries/linux64/WheelRail.so" else zf.read(info))
    script = f"""
import sys
sys.path.insert(0, {str(__file__.rsplit('/', 1)[0])!r})
from bogie_fmu_base.build import FMUS
from orchestrator.slave import FmuModel
from raw_fmi import RawInstance
m = FmuModel({str(stock)!r})
i = RawInstance(m, logging_on=True)
i.initialize()
print(i.set_real(["m_w"], [1.0]), i.log[-1].splitlines()[0], flush=True)
"""
    env = {**os.environ, "TMPDIR": str(tmp_path)}  # the extracted FMU stays out of /tmp, even after a crash
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60, env=env)
    assert done.stdout.startswith(f"{FATAL} Fatal py exception encountered"), done.stdout + done.stderr
