"""The linear commands on a scenario whose wheelsets run the profile contact model name the λ_e they used.

No unit reads the ``lambda_e`` parameter on that model; the commands linearise the profile contact at the
equivalent conicity of --amplitude-mm. So their labels, titles and CSVs show that λ_e, computed here from the
core alone (S1002 on 60E1 1:40 at the scenario's gauge), and never the parameter, set here to a value (0.33)
that appears nowhere else.
"""

from __future__ import annotations

import csv
import functools
import json

import pytest

from bogie_core.bogie import bogie_model
from bogie_core.linear import critical_speed
from bogie_core.monolithic import profile_linearised
from bogie_core.parameters import BogieParams, ModalDrive
from bogie_core.wheelrail import settings
from bogie_core.wheelrail.geometry import Track
from bogie_core.wheelrail.profiles import rail_60e1, s1002
from bogie_core.wheelrail.wheelset import ProfileContactLaw
from bogie_cosim.analysis import linear_figures
from bogie_cosim.cli import main

PROFILE = ['parameters.contact_model="profile"', "parameters.lambda_e=0.33"]
AMPLITUDE_MM = 2.0


@functools.cache
def law() -> ProfileContactLaw:
    p, s = BogieParams(), settings.ProfileSettings()
    return ProfileContactLaw.from_track(Track(s1002(), rail_60e1(), s.gauge, s.flange_back, s.inclination, p.r_0),
                                        p.P_0, creep=s.creep, mu=s.mu)


def used() -> str:
    """The λ_e of the linearisation at AMPLITUDE_MM, as the labels print it."""
    return f"lambda_e = {law().equivalent_conicity(AMPLITUDE_MM * 1e-3):.4f}"


def assert_names_the_used_conicity(label: str) -> None:
    assert "S1002 on 60E1 1:40" in label and used() in label and f"amplitude {AMPLITUDE_MM:g} mm" in label, label
    assert "0.33" not in label and "λe =" not in label, label


def test_stability_labels_each_scenario_with_the_conicity_of_its_linearisation(capsys):
    argv = ["--amplitude-mm", str(AMPLITUDE_MM), "--vmax-kmh", "400", *(a for s in PROFILE for a in ("--set", s))]
    assert main(["stability", "config1_no_drive", "paper_bogie", *argv, "--json"]) == 0
    records = json.loads(capsys.readouterr().out)["configurations"]
    for record in records:
        assert_names_the_used_conicity(record["label"])
    assert "drives: f_y = 3 Hz" in records[1]["label"]
    assert main(["stability", "config1_no_drive", *argv]) == 0
    (line,) = capsys.readouterr().out.splitlines()[1:]
    assert used() in line and "0.33" not in line
    # the conicity model reads the parameter, and its label says so
    assert main(["stability", "config1_no_drive", "--set", "parameters.lambda_e=0.33", "--json"]) == 0
    assert "λe = 0.33" in json.loads(capsys.readouterr().out)["label"]


def test_rootlocus_csv_names_the_conicity_of_its_linearisation(tmp_path):
    assert main(["rootlocus", "config1_no_drive", *(a for s in PROFILE for a in ("--set", s)), "--amplitude-mm",
                 str(AMPLITUDE_MM), "--points", "3", "--out", str(tmp_path)]) == 0
    rows = list(csv.DictReader((tmp_path / "rootlocus.csv").read_text().splitlines()))
    assert rows and {r["configuration"] for r in rows} == {rows[0]["configuration"]}
    assert_names_the_used_conicity(rows[0]["configuration"])


def test_fy_sweep_analyses_the_linearised_profile_contact_and_says_so(tmp_path, monkeypatch):
    """Its critical speeds are those of the paper bogie's model with the law linearised at AMPLITUDE_MM, built
    here from the core alone (not the conicity model at the parameter); its title names that λ_e."""
    titles = []
    save = linear_figures.savefig

    def keep_title(fig, path):
        titles.append(fig.axes[0].get_title())
        return save(fig, path)

    monkeypatch.setattr(linear_figures, "savefig", keep_title)
    assert main(["fy-sweep", "paper_bogie", *(a for s in PROFILE for a in ("--set", s)), "--amplitude-mm",
                 str(AMPLITUDE_MM), "--fy", "1", "10", "--xi", "0.3", "--out", str(tmp_path)]) == 0
    assert_names_the_used_conicity(titles[0])
    rows = list(csv.DictReader((tmp_path / "fy_sweep.csv").read_text().splitlines()))
    p, base = BogieParams(lambda_e=0.33), ModalDrive()
    for row in rows:
        drive = ModalDrive(float(row["f_y_hz"]), 0.3, base.m_d, base.I_d)
        model = bogie_model(p, "flexible", drive, drive)
        expected = critical_speed(profile_linearised(model, law(), AMPLITUDE_MM * 1e-3), 720 / 3.6).speed_kmh
        assert expected is not None and float(row["critical_speed_kmh"]) == pytest.approx(expected, rel=1e-9), row
        assert critical_speed(model, 720 / 3.6).speed_kmh != pytest.approx(expected, rel=1e-3)


def test_hunting_frequency_refuses_a_profile_scenario(tmp_path, capsys):
    """Its curves are the conicity model at --conicities: on a profile scenario one line, exit 2, nothing written."""
    out = tmp_path / "out"
    code = main(["hunting-frequency", "config1_no_drive", *(a for s in PROFILE for a in ("--set", s)),
                 "--out", str(out)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and 'contact_model = "profile"' in err[-1] and "Traceback" not in "".join(err), err
    assert not out.exists()
