"""The native WheelRail with the profile contact law equals the pythonfmu one, and refuses a bad law table.

Both FMUs read the same law table (ProfileContactLaw.to_csv of S1002 on 60E1 1:40 with Hertz-Kalker creep
coefficients, as the pythonfmu unit builds it by default) and step the same discretisation (the exponential
integrator with error control inside each sample sub-step), so they differ by rounding only: every output within
1e-9 of its range on the cross-check replay (free oscillation from y0 = 3 mm, FMI 2.0 and 3.0, Polach and
linear creep), on a DB-high track at 200 km/h, on a speed ramp and in flange contact. The table is the native
unit's input: missing, unreadable, not a regular file or not a law table, it is refused in one line naming
contact_table.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

from bogie_core import irregularity, parameters
from bogie_core.track import track_csv_text
from bogie_core.wheelrail import settings
from bogie_core.wheelrail.wheelset import ProfileContactLaw
from bogie_fmu_base.build import package_dir
from orchestrator.slave import FmuModel
from tests.fmu.raw_fmi import ERROR, OK, RawInstance
from tests.native.test_one_source import set_string

#: Native against pythonfmu, relative to each signal's range (as tests/native/test_crosscheck.py).
SAME_TOL = 1e-9
H = 0.005
#: the left wheel's flange: tan γ_l of the law table beyond this is flange contact (S1002 on 60E1 from 5 mm)
FLANGE_TAN = 0.5


@pytest.fixture(scope="module")
def law_table(tmp_path_factory) -> Path:
    """The default profile law of the WheelRail's parameters, written as a law table."""
    p = parameters.BogieParams()
    law = settings.profile_law(settings.ProfileSettings(), p.P_0, p.r_0, p.l_0, p.f_xi, p.f_eta)
    path = tmp_path_factory.mktemp("law") / "law.csv"
    law.to_csv(path)
    return path


def _inputs(t_end: float, v: float, F: float = 0.0) -> np.ndarray:
    return np.array([(0.0, v, F, 0.0), (t_end, v, F, 0.0)],
                    dtype=[("time", float), ("v", float), ("F_drive", float), ("der(F_drive)", float)])


def _run(fmu: Path, start: dict, inputs: np.ndarray, t_end: float) -> np.ndarray:
    return simulate_fmu(str(fmu), start_time=0.0, stop_time=t_end, output_interval=H, input=inputs,
                        start_values=start)


def _assert_same(nat: np.ndarray, py: np.ndarray) -> None:
    assert nat.dtype.names == py.dtype.names
    for name in py.dtype.names[1:]:  # every output, the in-step extremes and H_lp, H_2m included
        span, size = np.ptp(py[name]), np.abs(py[name]).max()
        err = np.abs(nat[name] - py[name]).max()
        assert err <= SAME_TOL * span + 1e-14 * size, f"{name}: native - pythonfmu = {err:.3g}, range {span:.3g}"


def _cross_check_inputs() -> np.ndarray:
    return read_csv(package_dir("wheelrail_fmu") / "doc" / "WheelRail_in.csv")


@pytest.mark.parametrize(("fmi", "creep"), [(2, "polach"), (2, "linear"), (3, "polach")])
def test_native_profile_unit_equals_pythonfmu_on_the_cross_check_replay(native_dir, native3_dir, fmu_dir, law_table,
                                                                        fmi, creep):
    start = {"contact_model": "profile", "contact_table": str(law_table), "profile_creep": creep, "y0": 3e-3}
    inputs, t_end = _cross_check_inputs(), 1.0
    nat = _run((native_dir if fmi == 2 else native3_dir) / "WheelRail.fmu", start, inputs, t_end)
    py = _run(fmu_dir / "WheelRail.fmu", start, inputs, t_end)
    _assert_same(nat, py)
    conicity = _run(native_dir / "WheelRail.fmu", {"y0": 3e-3}, inputs, t_end)
    assert np.abs(conicity["H"] - py["H"]).max() > 0.1 * np.ptp(py["H"])  # the profile law, not the conicity one


def test_native_profile_unit_equals_pythonfmu_on_db_high_at_200_kmh(native_dir, fmu_dir, law_table, tmp_path):
    track = irregularity.generated_track("DB-high", 3, 120.0)
    path = tmp_path / "track.csv"
    path.write_text(track_csv_text(track.s, track.y, track.wavelength_min))
    start = {"contact_model": "profile", "contact_table": str(law_table), "track_file": str(path), "x": 1.25}
    inputs, t_end = _inputs(2.0, 200.0 / 3.6), 2.0
    nat = _run(native_dir / "WheelRail.fmu", start, inputs, t_end)
    py = _run(fmu_dir / "WheelRail.fmu", start, inputs, t_end)
    _assert_same(nat, py)
    assert np.ptp(py["H"]) > 5e3 and np.ptp(py["H_2m"]) > 0.0  # the track excites the wheelset


def test_native_profile_unit_equals_pythonfmu_on_a_speed_ramp(native_dir, fmu_dir, law_table):
    """50 to 60 m/s in 1 s after y0 = 3 mm: while the speed changes the linear part is taken at the speed grid's
    nearest node, the law at the speed itself."""
    start = {"contact_model": "profile", "contact_table": str(law_table), "y0": 3e-3}
    inputs = np.array([(0.0, 50.0, 0.0, 0.0), (1.0, 60.0, 0.0, 0.0)],
                      dtype=[("time", float), ("v", float), ("F_drive", float), ("der(F_drive)", float)])
    nat = _run(native_dir / "WheelRail.fmu", start, inputs, 1.0)
    py = _run(fmu_dir / "WheelRail.fmu", start, inputs, 1.0)
    _assert_same(nat, py)


def test_native_profile_unit_equals_pythonfmu_in_flange_contact(native_dir, fmu_dir, law_table):
    """A lateral force of 80 kN pushes the wheelset onto the left flange (steep part of the table)."""
    start = {"contact_model": "profile", "contact_table": str(law_table)}
    inputs, t_end = _inputs(0.5, 55.0, 80e3), 0.5
    nat = _run(native_dir / "WheelRail.fmu", start, inputs, t_end)
    py = _run(fmu_dir / "WheelRail.fmu", start, inputs, t_end)
    _assert_same(nat, py)
    law = ProfileContactLaw.from_csv(law_table, 1.0, (1.0, 1.0), 1.0, 1.0)
    assert law.row(py["y_r_max"].max())[1] > FLANGE_TAN  # tan γ_l: the run reached flange contact


def _refusal(fmu: Path | FmuModel, strings: dict[str, str]) -> tuple[int, list[str]]:
    """(status of entering and leaving initialisation, the log) of a WheelRail with the String parameters."""
    inst = RawInstance(fmu if isinstance(fmu, FmuModel) else FmuModel(fmu))
    try:
        inst.setup()
        for name, text in strings.items():
            assert set_string(inst, name, text) == OK, inst.log
        status = inst.enter()
        if status == OK:
            status = inst.exit()
        return status, inst.log
    finally:
        inst.free()


def _bad_tables(tmp: Path) -> dict[str, tuple[str, str]]:
    """{case: (contact_table, what the message says)}."""
    fifo = tmp / "fifo.csv"
    os.mkfifo(fifo)
    link = tmp / "zero.csv"
    link.symlink_to("/dev/zero")
    columns = tmp / "columns.csv"
    columns.write_text("y_m,delta_r_m,gamma_left_rad\n-1e-3,0,0\n0,0,0\n1e-3,0,0\n")
    text = tmp / "text.csv"
    text.write_text("y_m,delta_r_m,gamma_left_rad,gamma_right_rad\n-1e-3,0,0,0\n0,x,0,0\n1e-3,0,0,0\n")
    short = tmp / "short.csv"
    short.write_text("y_m,delta_r_m,gamma_left_rad,gamma_right_rad\n-1e-3,0,0,0\n1e-3,0,0,0\n")
    return {"missing": ("", "set contact_table"), "absent": (str(tmp / "absent.csv"), "expected a readable"),
            "fifo": (str(fifo), "not a regular file"), "dev-zero": ("/dev/zero", "not a regular file"),
            "symlink": (str(link), "not a regular file"), "columns": (str(columns), "missing column gamma_right_rad"),
            "text": (str(text), "line 3 is not a row"), "short": (str(short), "at least 3 rows")}


CASES = ["missing", "absent", "fifo", "dev-zero", "symlink", "columns", "text", "short"]


@pytest.mark.parametrize("case", CASES)
def test_a_bad_or_missing_law_table_is_refused_in_one_line(native_dir, tmp_path, case):
    table, says = _bad_tables(tmp_path)[case]
    status, log = _refusal(native_dir / "WheelRail.fmu", {"contact_model": "profile", "contact_table": table})
    assert status == ERROR, log
    message = log[-1]
    assert "\n" not in message and "contact_table" in message and says in message, message


def test_a_bad_profile_creep_is_refused_naming_it(native_dir, law_table):
    status, log = _refusal(native_dir / "WheelRail.fmu", {"contact_model": "profile", "contact_table": str(law_table),
                                                          "profile_creep": "fastsim"})
    assert status == ERROR and "profile_creep = 'fastsim': expected 'linear' or 'polach'" in log[-1], log


def test_a_relative_law_table_is_read_from_the_fmu_resources(native_dir, law_table):
    model = FmuModel(native_dir / "WheelRail.fmu")  # extracted into a folder of its own
    shutil.copy(law_table, Path(model.directory) / "resources" / "my_law.csv")
    status, log = _refusal(model, {"contact_model": "profile", "contact_table": "my_law.csv"})
    assert status == OK, log
    status, log = _refusal(model, {"contact_model": "profile", "contact_table": "other_law.csv"})
    assert status == ERROR and "resources" in log[-1] and "other_law.csv" in log[-1], log


def test_model_exchange_refuses_the_profile_law_in_one_line(native_dir, law_table, tmp_path):
    """The Model Exchange interface integrates the linear generator only: the profile law is refused there."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model

    from orchestrator.slave import fmi2_callbacks, forget_log

    fmu = native_dir / "WheelRail.fmu"
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    model = FMU2Model(guid=md.guid, unzipDirectory=extract(str(fmu), str(tmp_path / "me")),
                      modelIdentifier=md.modelExchange.modelIdentifier, instanceName="me")
    log: list[str] = []
    callbacks, key = fmi2_callbacks(log)
    model.instantiate(callbacks=callbacks)
    try:
        model.setString([vr["contact_model"], vr["contact_table"]], ["profile", str(law_table)])
        model.setupExperiment()
        model.enterInitializationMode()
        with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
            model.exitInitializationMode()
        assert "Model Exchange" in log[-1] and "contact_model = 'profile'" in log[-1] and "\n" not in log[-1], log
    finally:
        model.freeInstance()
        forget_log(key)
