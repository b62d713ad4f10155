"""Every class of bad input gets one line naming the key and the expected form, exit status 2, no traceback.

Each case runs ``bogie-cosim run`` in-process on the paper bogie with one bad
value (docs/reliability.md has the table of cases and messages). Physically
invalid FMU parameters are refused by the FMU itself at initialisation; the
message must still name the dotted key the value came from.
"""

from __future__ import annotations

import os
import shutil
import zipfile

import pytest

from bogie_cosim.cli import main

QUICK = ["--quiet", "--no-plots", "--stop", "0.02"]

#: (id, extra arguments, the start of the message after "bogie-cosim: error: ", a fragment of the rest)
CASES = [
    ("unknown key", ["--set", "simulation.stepp=0.01"], "simulation.stepp", "did you mean 'step'?"),
    ("unknown parameter", ["--set", "instances.wheelset_front.parameters.m_ww=1"],
     "instances.wheelset_front.parameters.m_ww", "did you mean 'm_w'?"),
    ("unknown speed key", ["--set", "speed.kph=200"], "speed.kph", "did you mean 'kmh'?"),
    ("wrong type", ["--set", 'simulation.step="fast"'], "simulation.step", "expected a number, got 'fast'"),
    ("wrong parameter type", ["--set", "instances.frame.parameters.n_axles=2.5"],
     "instances.frame.parameters.n_axles", "expected an integer, got 2.5"),
    ("string for a number", ["--set", 'instances.wheelset_front.parameters.x="front"'],
     "instances.wheelset_front.parameters.x", "expected a number"),
    ("output as parameter", ["--set", "instances.wheelset_front.parameters.H=1"],
     "instances.wheelset_front.parameters.H", "is an output, not a parameter"),
    ("nan", ["--set", "output.interval=nan"], "output.interval", "expected a finite number"),
    ("inf", ["--set", "speed.kmh=inf"], "speed.kmh", "expected a finite number"),
    ("nan parameter", ["--set", "instances.frame.parameters.m_f=nan"], "instances.frame.parameters.m_f",
     "expected a finite number"),
    ("mass <= 0", ["--set", "instances.wheelset_front.parameters.m_w=0"],
     "instances.wheelset_front.parameters.m_w", "m_w = 0.0: expected a value > 0 in kg"),
    ("drive mass < 0", ["--set", "instances.drive_rear.parameters.m_d=-1765"],
     "instances.drive_rear.parameters.m_d", "m_d = -1765.0: expected a value > 0 in kg"),
    ("inertia <= 0", ["--set", "instances.frame.parameters.I_f=0"], "instances.frame.parameters.I_f",
     "I_f = 0.0: expected a value > 0 in kg.m2"),
    ("stiffness <= 0", ["--set", "parameters.k_py=-6e6"], "parameters.k_py",
     "k_py = -6000000.0: expected a value > 0 in N/m"),
    ("frequency <= 0", ["--set", "instances.drive_front.parameters.f_y=0"], "instances.drive_front.parameters.f_y",
     "expected a value > 0 in Hz"),
    ("speed below minimum", ["--set", "speed.kmh=2"], "speed.kmh", "below the minimum 3.6 km/h"),
    ("one wheelset's own speed", ["--set", "instances.wheelset_rear.inputs.v=0.5"],
     "instances.wheelset_rear.inputs.v", "the scenario's [speed] sets v on every wheelset"),
    ("speed <= 0", ["--set", "speed.kmh=-10"], "speed.kmh", "expected a value > 0"),
    ("step = 0", ["--step", "0"], "simulation.step", "expected a value > 0"),
    ("step < 0", ["--step", "-0.005"], "simulation.step", "expected a value > 0"),
    ("step longer than the run", ["--step", "0.05"], "simulation.step", "longer than the run"),
    ("run not a whole number of steps", ["--stop", "0.0123"], "simulation.stop", "not a whole number of steps"),
    ("interval not a multiple", ["--set", "output.interval=0.007"], "output.interval",
     "not a positive multiple of the step 0.005 s"),
    ("tolerance out of range", ["--tolerance", "2"], "simulation.tolerance", "0 < tolerance <= 0.1, got 2"),
    ("tolerance beyond the estimate", ["--tolerance", "0.5"], "simulation.tolerance",
     "got 0.5 (beyond 0.1 the step-doubling estimate no longer bounds the error)"),
    ("max step not a power of two", ["--tolerance", "1e-3", "--max-step", "0.015"], "simulation.max_step",
     "0.015 s is not simulation.step (0.005 s) times a power of two"),
    ("max step without tolerance", ["--max-step", "0.01"], "simulation.max_step", "needs simulation.tolerance"),
    ("estimated signal matching no output", ["--tolerance", "1e-3", "--set",
                                              'simulation.tolerance_signals=["wheelset_*.Hx"]'],
     "simulation.tolerance_signals[0]", "'wheelset_*.Hx' matches no output"),
    ("unknown algorithm", ["--set", 'simulation.algorithm="gaus-seidel"'],
     "simulation.algorithm", "did you mean 'gauss-seidel'?"),
    ("initial state beyond the bounds", ["--set", "instances.wheelset_front.parameters.y0=0.05"],
     "instances.wheelset_front", "wheelset derailed"),
    ("missing track file", ["--set", 'instances.wheelset_front.parameters.track_file="/nonexistent.csv"'],
     "instances.wheelset_front.parameters.track_file", "expected a readable track CSV"),
    ("missing FMU", ["--set", 'instances.frame.fmu="nonexistent.fmu"'], "instances.frame.fmu", "FMU not found"),
    ("malformed --set", ["--set", "simulation.step"], "simulation.step", "expected dotted.key=VALUE"),
    ("misspelt instance", ["--set", "instances.fram.parameters.m_f=7500"], "instances.fram",
     "unknown instance (it has no 'fmu'); did you mean 'frame'?"),
    ("unknown instance", ["--set", "instances.nobody.parameters.f_y=2"], "instances.nobody",
     "unknown instance (it has no 'fmu'); the instances are drive_front, drive_rear, frame, wheelset_front, "
     "wheelset_rear"),
]


def run_cli(args, capsys):
    code = main(args)
    err = capsys.readouterr().err
    return code, err


def assert_one_line_error(code, err, key, fragment):
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"bogie-cosim: error: {key}: "), err
    assert fragment in err, err


@pytest.mark.parametrize("case, extra, key, fragment", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_one_line_exit_2(case, extra, key, fragment, tmp_path, scenarios, fmu_dir, capsys):
    args = ["run", str(scenarios / "paper_bogie.toml"), "--out", str(tmp_path / "out"), "--fmu-dir", str(fmu_dir),
            *QUICK, *extra]
    assert_one_line_error(*run_cli(args, capsys), key, fragment)


@pytest.mark.parametrize("study_value", ["instances.drive_front.parameters.k_c=0", "parameters.c_py=0",
                                         "parameters.k_gpsi=-5e4"])
def test_legitimate_study_values_are_accepted(study_value, tmp_path, scenarios, fmu_dir, capsys):
    """k_c = 0 (no hollow-shaft stiffness), zero damping and a negative k_gpsi are valid model inputs."""
    args = ["run", str(scenarios / "paper_bogie.toml"), "--out", str(tmp_path), "--fmu-dir", str(fmu_dir),
            *QUICK, "--set", 'instances.drive_front.parameters.parameterization="physical"', "--set", study_value]
    code, err = run_cli(args, capsys)
    assert code == 0, err


def write(path, text):
    path.write_text(text)
    return path


def test_missing_required_value(tmp_path, fmu_dir, capsys):
    scenario = write(tmp_path / "s.toml", '[simulation]\nstop = 1.0\n[instances.w]\nfmu = "WheelRail"\n')
    code, err = run_cli(["run", str(scenario), "--out", str(tmp_path / "o"), "--fmu-dir", str(fmu_dir)], capsys)
    assert_one_line_error(code, err, "simulation.step", "missing required value (a number)")


def test_invalid_toml_and_missing_file(tmp_path, fmu_dir, capsys):
    bad = write(tmp_path / "bad.toml", "[simulation\nstep = 0.005\n")
    code, err = run_cli(["run", str(bad), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, str(bad), "invalid TOML")
    code, err = run_cli(["run", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, str(tmp_path / "none.toml"), "cannot read the file")


def test_include_never_executes_code(tmp_path, capsys):
    marker = tmp_path / "executed"
    write(tmp_path / "evil.py", f"open({str(marker)!r}, 'w').write('pwned')\n")
    scenario = write(tmp_path / "s.toml", 'include = "evil.py"\n')
    code, err = run_cli(["run", str(scenario), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, str(tmp_path / "evil.py"), "invalid TOML")
    assert not marker.exists()


def test_include_cycle(tmp_path, capsys):
    scenario = write(tmp_path / "s.toml", 'include = "s.toml"\n')
    code, err = run_cli(["run", str(scenario), "--out", str(tmp_path / "o")], capsys)
    assert code == 2 and "nested includes" in err and err.count("\n") == 1


@pytest.mark.skipif(not hasattr(os, "symlink"), reason="no symbolic links here")
def test_an_include_through_a_link_loop_is_one_line(tmp_path, capsys):
    (tmp_path / "a.toml").symlink_to("b.toml")
    (tmp_path / "b.toml").symlink_to("a.toml")
    scenario = write(tmp_path / "s.toml", 'include = "a.toml"\nname = "x"\n')
    code, err = run_cli(["run", str(scenario), "--out", str(tmp_path / "o")], capsys)
    assert_one_line_error(code, err, str(tmp_path / "a.toml"), "cannot read the file")


@pytest.fixture
def fmu_copy(tmp_path, fmu_dir):
    """A writable copy of the FMU directory."""
    d = tmp_path / "fmus"
    shutil.copytree(fmu_dir, d, ignore=shutil.ignore_patterns("*.md"))
    return d


def run_with(fmus, scenarios, tmp_path, capsys):
    return run_cli(["run", str(scenarios / "paper_bogie.toml"), "--out", str(tmp_path / "out"),
                    "--fmu-dir", str(fmus), *QUICK], capsys)


def test_corrupt_fmu(fmu_copy, scenarios, tmp_path, capsys):
    (fmu_copy / "BogieFrame.fmu").write_bytes(b"PK\x03\x04 this is not an FMU")
    assert_one_line_error(*run_with(fmu_copy, scenarios, tmp_path, capsys), "instances.frame.fmu",
                          "not a valid zip archive")


def test_truncated_fmu(fmu_copy, scenarios, tmp_path, capsys):
    path = fmu_copy / "DriveUnit.fmu"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    assert_one_line_error(*run_with(fmu_copy, scenarios, tmp_path, capsys), "instances.drive_front.fmu",
                          "not a valid zip archive")


def test_fmu_with_other_ports(fmu_copy, scenarios, tmp_path, capsys):
    """A DriveUnit FMU under the name WheelRail: the connection to F_drive has no endpoint."""
    shutil.copy(fmu_copy / "DriveUnit.fmu", fmu_copy / "WheelRail.fmu")
    code, err = run_with(fmu_copy, scenarios, tmp_path, capsys)
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("bogie-cosim: error: connections[") and "has no variable 'F_drive'" in err, err


def rename_variable(fmu, old, new):
    """Rewrite ``fmu`` with the variable ``old`` renamed to ``new`` in its model description."""
    tmp = fmu.with_suffix(".tmp")
    with zipfile.ZipFile(fmu) as zf, zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as out:
        for info in zf.infolist():
            data = zf.read(info)
            if info.filename == "modelDescription.xml":
                data = data.replace(f'name="{old}"'.encode(), f'name="{new}"'.encode())
            out.writestr(info, data)
    tmp.replace(fmu)


def test_bogie_fmu_without_its_port_set(fmu_copy, scenarios, tmp_path, capsys):
    """An FMU that says it is WheelRail but lacks an (unconnected) output the bogie systems use."""
    rename_variable(fmu_copy / "WheelRail.fmu", "F_creep", "F_creep_renamed")
    code, err = run_with(fmu_copy, scenarios, tmp_path, capsys)
    assert_one_line_error(code, err, "instances.wheelset_front.fmu", "lacks the ports the bogie systems need")
    assert "no output 'F_creep'" in err


@pytest.mark.parametrize("text, flags, key, fragment", [
    ("parameters.m_w = -1\n", [], "parameters.m_w", "m_w = -1.0: expected a value > 0 in kg"),
    ("", ["--set", "instances.drive_front.parameters.f_y=0"], "instances.drive_front.parameters.f_y",
     "f_y = 0.0: expected a value > 0 in Hz"),
    ("[instances.drive_rear.parameters]\nxi_y = -0.1\n", [], "instances.drive_rear.parameters.xi_y",
     "expected a value >= 0"),
    ("", ["--set", "instances.drive_front.parameters.xi_y=nan"], "instances.drive_front.parameters.xi_y",
     "expected a finite number"),
    ("", ["--set", "parameters.lambda_e=-0.1"], "parameters.lambda_e", "expected a value >= 0"),
], ids=["mass in the file", "frequency", "damping in the file", "nan", "conicity"])
def test_stability_bad_input(text, flags, key, fragment, scenarios, tmp_path, capsys):
    """A value the core refuses names the scenario key that set it, in the file or by --set."""
    scenario = write(tmp_path / "s.toml", f'include = "{scenarios / "paper_bogie.toml"}"\n{text}')
    assert_one_line_error(*run_cli(["stability", str(scenario), *flags], capsys), key, fragment)


def test_every_fmu_has_its_required_ports(fmu_dir):
    """Each built FMU provides the ports REQUIRED_PORTS lists for it, and every FMU is listed."""
    from bogie_cosim.scenario.ports import REQUIRED_PORTS, missing_ports
    from bogie_fmu_base.build import FMUS
    from orchestrator.slave import FmuModel

    assert set(REQUIRED_PORTS) == set(FMUS)
    for name in FMUS:
        model = FmuModel(fmu_dir / f"{name}.fmu")
        try:
            assert missing_ports(model.variables, model.identifier) == [], name
        finally:
            model.close()
