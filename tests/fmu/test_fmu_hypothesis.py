"""Random FMI call sequences with random values through each FMU, against a model of FMI 2.0.

The oracle is the co-simulation state machine of the FMI 2.0 standard
(instantiated → initialisation mode → stepping → terminated, plus the error and
stepFailed states), as documented in docs/reliability.md; values are random
finite and non-finite numbers. Every call's status must be the predicted one
(fmi2Discard is accepted for a valid step, whose physics the oracle does not
predict), every refusal must log a message, no call may return fmi2Fatal, no
value read after a successful call may be non-finite, and the process must
survive. Bounded: a few dozen sequences of up to 25 calls per FMU.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from bogie_fmu_base.build import FMUS
from orchestrator.slave import FmuModel

from .raw_fmi import DISCARD, ERROR, OK, RawInstance

INST, INIT, STEP, TERM, ERR, FAILED = "instantiated", "init", "stepping", "terminated", "error", "stepFailed"
V_MIN = 1.0  # docs/model.md §3: the creep model is refused below about 1 m/s

SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf])
SMALL = st.floats(-0.01, 0.01)
STEP_SIZES = st.sampled_from([0.005] * 6 + [0.001] * 3 + [1e-6, 0.0, -0.005, math.nan, math.inf])
#: Life-cycle prefixes, so that most sequences get to stepping before they wander off.
PREFIXES = st.sampled_from([[], [("setup",), ("enter",)], [("setup",), ("enter",), ("exit",)],
                            [("setup",), ("enter",), ("exit",)]])


def values_for(name: str):
    """Random input values: mostly small, some non-finite, and speeds around V_MIN for v."""
    if name == "v":
        return st.sampled_from(["low"] + ["ok"] * 8 + ["special"]).flatmap(
            lambda k: {"low": st.floats(0.0, V_MIN), "ok": st.floats(V_MIN, 80.0), "special": SPECIAL}[k])
    return st.sampled_from(["small"] * 9 + ["special"]).flatmap(lambda k: SMALL if k == "small" else SPECIAL)


def ops(model: FmuModel):
    inputs = model.names("input")
    outputs = model.names("output")
    reals = [v.name for v in model.variables.values() if v.causality == "parameter" and v.type == "Real"]
    set_input = st.sampled_from(inputs).flatmap(lambda n: st.tuples(st.just("set_input"), st.just(n), values_for(n)))
    set_param = st.tuples(st.just("set_param"), st.sampled_from(reals),
                          st.one_of(st.floats(0.5, 2.0), SPECIAL))  # factor on the default, or non-finite
    strategies = {
        "step": st.tuples(st.just("step"), STEP_SIZES),
        "get_outputs": st.tuples(st.just("get_outputs"), st.lists(st.sampled_from(outputs), min_size=1, max_size=4)),
        "set_input": set_input,
        "set_param": set_param,
        **{k: st.tuples(st.just(k)) for k in ("setup", "enter", "exit", "terminate", "reset", "get_state",
                                             "set_state")},
    }
    # weights: mostly calls that keep a valid run going, so that sequences reach and stay in stepping
    kinds = ["step"] * 10 + ["get_outputs"] * 3 + ["set_input"] * 6 + ["reset"] * 2 + [
        "set_param", "setup", "enter", "exit", "terminate", "get_state", "set_state"]
    return st.sampled_from(kinds).flatmap(strategies.__getitem__)


class Oracle:
    """What FMI 2.0 says each call returns, and the state it leaves."""

    def __init__(self, model: FmuModel) -> None:
        self.model = model
        self.reset()

    def reset(self) -> None:
        self.mode = INST
        start = self.model.variables.get("v")
        self.v = float(start.start) if start is not None else None  # WheelRail's speed input

    def expect(self, op: tuple) -> set[int]:
        kind, mode = op[0], self.mode
        if kind == "reset":
            return {OK}
        if kind == "setup":
            return {OK} if mode == INST else {ERROR}
        if kind == "enter":
            return {OK} if mode == INST else {ERROR}
        if kind == "exit":
            return {OK} if mode == INIT and self.speed_ok() else {ERROR}
        if kind == "terminate":
            return {OK} if mode in (STEP, FAILED) else {ERROR}
        if kind == "step":
            h = op[1]
            if mode != STEP or not (h > 0 and math.isfinite(h)) or not self.speed_ok():
                return {ERROR}
            return {OK, DISCARD}
        if kind == "get_outputs":
            if mode == INST or (mode == INIT and not self.speed_ok()):
                return {ERROR}
            return {OK}
        if kind == "set_input":
            return {OK} if mode in (INST, INIT, STEP) and math.isfinite(op[2]) else {ERROR}
        if kind == "set_param":
            return {OK} if mode in (INST, INIT) and math.isfinite(op[2]) else {ERROR}
        if kind == "get_state":
            return {ERROR} if mode == ERR else {OK}
        raise AssertionError(kind)

    def speed_ok(self) -> bool:
        return self.v is None or self.v >= V_MIN

    def apply(self, op: tuple, status: int) -> None:
        kind = op[0]
        if kind == "reset":
            self.reset()
        elif status == ERROR:
            self.mode = ERR
        elif status == DISCARD:
            self.mode = FAILED
        elif kind == "enter":
            self.mode = INIT
        elif kind == "exit":
            self.mode = STEP
        elif kind == "terminate":
            self.mode = TERM
        elif kind == "set_input" and op[1] == "v":
            self.v = op[2]


@pytest.fixture(scope="module", params=list(FMUS))
def model(request, fmu_dir):
    m = FmuModel(fmu_dir / f"{request.param}.fmu")
    yield m
    m.close()


def run_sequence(model: FmuModel, sequence: list[tuple]) -> None:
    inst = RawInstance(model)
    oracle = Oracle(model)
    saved: list[tuple] = []  # (fmu state, oracle mode, oracle speed)
    t = 0.0
    try:
        for op in sequence:
            n_log = len(inst.log)
            kind = op[0]
            if kind == "set_state":
                if not saved:
                    continue
                state, mode, v = saved[-1]
                assert inst.set_state(state) == OK, inst.log[-1:]
                oracle.mode, oracle.v = mode, v
                continue
            expected = oracle.expect(op)
            if kind == "setup":
                status = inst.setup()
            elif kind == "enter":
                status = inst.enter()
            elif kind == "exit":
                status = inst.exit()
            elif kind == "terminate":
                status = inst.terminate()
            elif kind == "reset":
                status = inst.reset()
            elif kind == "step":
                status = inst.do_step(t, op[1])
                if status == OK:
                    t += op[1]
            elif kind == "get_outputs":
                status, values = inst.get_real(op[1])
                if status == OK:
                    assert all(math.isfinite(x) for x in values), (op, values)
            elif kind == "set_input":
                status = inst.set_real([op[1]], [op[2]])
            elif kind == "set_param":
                default = float(model.variable(op[1]).start)
                value = default * op[2] if math.isfinite(op[2]) else op[2]
                status = inst.set_real([op[1]], [value])
            else:  # get_state
                status, state = inst.get_state()
                if status == OK:
                    saved.append((state, oracle.mode, oracle.v))
            assert status in expected, (op, oracle.mode, status, inst.log[-1:])
            if status in (ERROR, DISCARD):
                assert len(inst.log) > n_log, (op, "refused without a log message")
            event(f"{kind}:{status}")
            oracle.apply(op, status)
    finally:
        for state, *_ in saved:
            inst.free_state(state)
        inst.free()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                 HealthCheck.too_slow])
@given(data=st.data())
def test_random_call_sequences(model, data):
    prefix = data.draw(PREFIXES, label="prefix")
    sequence = prefix + data.draw(st.lists(ops(model), min_size=3, max_size=30), label="calls")
    run_sequence(model, sequence)
