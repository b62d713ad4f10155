"""The locomotives on the worn profile: the contact choice of the loco-* commands, the reproduce stages on
it, and the Fig. 27 verdict from the nonlinear critical speeds."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from bogie_cosim.cli import main
from bogie_cosim.reproduce import cosim
from bogie_cosim.reproduce.stage import StageContext
from bogie_cosim.studies.loco_contact import WORN, Contact
from bogie_cosim.studies.loco_critical import STABLE_UP_TO, optimal_rods

PROFILE = {"parameters.contact_model": "profile", "parameters.wheel_profile": "JM3"}


def _rows(nonlinear: dict[float, float | None], linear: dict[float, float], hi: float = 400.0) -> list[dict]:
    """loco_critical rows: a None nonlinear speed is stable up to ``hi``."""
    return [{"h": h, "nonlinear_critical_speed_kmh": v, "linear_critical_speed_kmh": linear[h],
             "bracket": "bracketed" if v is not None else f"{STABLE_UP_TO} {hi:g} km/h"} for h, v in nonlinear.items()]


def test_optimal_rods_ties_within_the_tolerance_and_stable_rows_at_the_top():
    rows = _rows({0.0: 182.0, 0.15: 252.0, 0.3: 248.0, 0.5: 243.0}, dict.fromkeys((0.0, 0.15, 0.3, 0.5), 200.0))
    assert optimal_rods(rows, 400.0, 5.0) == ([0.15, 0.3], 252.0)  # 248 is within one bisection step of 252
    assert optimal_rods(rows, 400.0, 3.0) == ([0.15], 252.0)
    stable = _rows({0.0: 189.0, 0.1: None, 0.2: None}, dict.fromkeys((0.0, 0.1, 0.2), 200.0))
    assert optimal_rods(stable, 400.0, 10.0) == ([0.1, 0.2], 400.0)  # stable to the top: a lower bound of 400
    hunting = [{"h": 0.0, "nonlinear_critical_speed_kmh": None, "bracket": "hunting already at 150 km/h"}]
    assert optimal_rods(hunting, 400.0, 10.0) == ([], None)


def test_fig27_is_judged_from_the_nonlinear_critical_speeds():
    """The linear critical speeds peak at the same h for both locomotives, the nonlinear ones at different h:
    the claim holds. With the nonlinear optima swapped to coincide it does not, whatever the linear ones say."""
    hs = (0.0, 0.1, 0.2, 0.5)
    linear = dict(zip(hs, (180.0, 200.0, 260.0, 250.0)))  # both peak at 0.2 m
    one = _rows(dict(zip(hs, (180.0, 300.0, 250.0, 240.0))), linear)  # nonlinear: 0.1 m
    two = _rows(dict(zip(hs, (160.0, 170.0, 175.0, 190.0))), linear)  # nonlinear: 0.5 m
    claim = cosim.fig27_claim("x.1", {"locomotive1": one, "locomotive2": two}, 400.0, 10.0, WORN.label(), True)
    assert claim.holds is True and claim.contact == "profile: JM3 on 60E1 1:40"
    assert claim.numbers["locomotive1"]["optimal_h"] == [0.1] and claim.numbers["locomotive2"]["optimal_h"] == [0.5]
    assert "at h = 0.1 m" in claim.ours and "at h = 0.5 m" in claim.ours
    same = _rows(dict(zip(hs, (160.0, 290.0, 175.0, 170.0))), dict(zip(hs, (180.0, 200.0, 210.0, 300.0))))
    assert cosim.fig27_claim("x.1", {"locomotive1": one, "locomotive2": same}, 400.0, 10.0, "p", True).holds is False
    reported = cosim.fig27_claim("x.1", {"locomotive1": one, "locomotive2": two}, 400.0, 5.0, "conicity", False)
    assert reported.holds is None and reported.verdict == "reported" and "loco-critical-worn" in reported.explanation


def test_contact_changes_and_bad_choices_exit_2(capsys, scenarios):
    assert Contact().changes() == {} and Contact().label() == "conicity"
    assert WORN.changes() == PROFILE == Contact("profile").changes()
    assert Contact("profile", "my.prw").changes()["parameters.wheel_profile"] == "my.prw"
    loco = str(scenarios / "locomotive1.toml")
    assert main(["loco-h", loco, "--wheel-profile", "JM3", "--out", "x"]) == 2
    err = capsys.readouterr().err
    assert "--wheel-profile JM3: only with --contact profile" in err and err.count("\n") == 1
    with pytest.raises(SystemExit) as e:
        main(["loco-critical", loco, "--contact", "cone", "--out", "x"])
    assert e.value.code == 2 and "--contact" in capsys.readouterr().err


def _csv(path: Path) -> list[dict[str, str]]:
    return list(csv.DictReader(path.read_text().splitlines()))


def _engine_changes(out: Path, study: str) -> dict:
    """The changes the sweep engine ran every point of ``study`` with (its sweep.json)."""
    return json.loads((out / "sweeps" / study / "sweep.json").read_text())["definition"]["set"]


def test_loco_h_on_the_worn_profile_runs_the_profile_wheelrail(tmp_path, scenarios, fmu_dir):
    """--contact profile puts every WheelRail unit on JM3: the engine's record has the changes and the forces
    differ from the conicity model's on the same ideal-track run."""
    args = ["loco-h", str(scenarios / "locomotive1.toml"), "--h", "0.1", "--kc", "340000", "--stop", "0.4",
            "--ideal-track", "--fmu-dir", str(fmu_dir)]
    worn, cone = tmp_path / "worn", tmp_path / "cone"
    assert main([*args, "--contact", "profile", "--out", str(worn)]) == 0
    assert main([*args, "--out", str(cone)]) == 0
    assert _engine_changes(worn, "loco_h") == {**PROFILE, "simulation.stop": 0.4}
    assert _engine_changes(cone, "loco_h") == {"simulation.stop": 0.4}
    h_worn, h_cone = (float(_csv(d / "loco_h_runs.csv")[0]["max_H_kN"]) for d in (worn, cone))
    assert h_worn > 0 and abs(h_worn / h_cone - 1) > 0.01


def test_loco_h_stage_on_the_worn_profile(tmp_path, scenarios, fmu_dir, monkeypatch):
    """The worn stage runs its locomotive on the profile (one seed, its own h grid) and marks its claims."""
    monkeypatch.setattr(cosim, "WORN_H_VALUES", (0.0, 0.1))
    monkeypatch.setattr(cosim, "WORN_STOP_S", 0.3)
    ctx = StageContext(tmp_path, "loco1-h-worn", False, scenarios, fmu_dir)
    out = cosim.loco_h("locomotive1", ctx, contact=WORN)
    assert [v.id for v in out.verdicts] == ["loco1-h-worn.1", "loco1-h-worn.2", "loco1-h-worn.3"]
    assert {v.contact for v in out.verdicts} == {"profile: JM3 on 60E1 1:40"}
    assert PROFILE.items() <= _engine_changes(ctx.out, "loco_h").items()
    assert _engine_changes(ctx.out, "loco_h")["simulation.stop"] == 0.3
    runs = _csv(ctx.out / "loco_h_runs.csv")
    assert len(runs) == 4 and {r["seed"] for r in runs} == {"1"} and {r["status"] for r in runs} == {"ok"}
    # the operating point of the claim is the profile model's: linearised on JM3 the h = 0.1 m locomotive 1
    # is stable to 600 km/h (the conicity model: 240 km/h)
    assert out.verdicts[0].numbers["critical_speed_best_kmh"] is None
    # the cut of the first claim is that of max |H| at the Table 2 k_c, from the table's rows
    table = [r for r in _csv(ctx.out / "loco_h.csv") if float(r["k_c"]) == cosim.K_C]
    h0 = next(float(r["max_H_kN"]) for r in table if float(r["h"]) == 0)
    cut = 100 * (1 - min(float(r["max_H_kN"]) for r in table if float(r["h"]) > 0) / h0)
    assert f"k_c 0.34 kN/mm: {cut:.0f} %" in out.verdicts[0].ours
    assert out.verdicts[0].holds == (abs(cut - 45.0) <= 10.0)


@pytest.mark.slow
def test_loco_critical_stage_on_the_worn_profile(tmp_path, scenarios, fmu_dir, monkeypatch):
    """The worn Fig. 27 stage bisects on the profile: the trials run JM3, the linear speed beside them is the
    linearised profile model's (locomotive 1 at h = 0.1 m stable to 600 km/h, against 240 km/h on the conicity
    model), and its claim is the judged one. One locomotive, one h, the bracket's two ends (4.5 s each)."""
    monkeypatch.setattr(cosim, "LOCOS", {"locomotive1": cosim.LOCOS["locomotive1"]})
    monkeypatch.setattr(cosim, "WORN_H_VALUES", (0.1,))
    monkeypatch.setattr(cosim, "WORN_STOP_S", 4.5)
    monkeypatch.setattr(cosim, "WORN_BRACKET", (150.0, 400.0, 300.0))
    ctx = StageContext(tmp_path, "loco-critical-worn", False, scenarios, fmu_dir)
    out = cosim.loco_critical(ctx, contact=WORN)
    (claim,) = out.verdicts
    assert claim.id == "loco-critical-worn.1" and claim.contact == WORN.label() and claim.holds is not None
    assert PROFILE.items() <= _engine_changes(ctx.out / "locomotive1", "loco_critical_0").items()
    (row,) = _csv(ctx.out / "locomotive1" / "loco_critical.csv")
    assert 1 <= int(row["trials"]) <= 2 and row["linear_critical_speed_kmh"] == ""


def test_claims_table_names_each_claims_contact_model(tmp_path):
    """report.html's claims table has a contact-model cell per claim: the worn stage's profile, the others
    the conicity model."""
    from html.parser import HTMLParser

    from bogie_cosim.reproduce import report
    from bogie_cosim.reproduce.stage import verdict

    class Cells(HTMLParser):
        def __init__(self):
            super().__init__()
            self.contact, self._in = [], False

        def handle_starttag(self, tag, attrs):
            self._in = tag == "td" and ("class", "contact") in attrs

        def handle_data(self, data):
            if self._in:
                self.contact.append(data)
                self._in = False

    worn = verdict("loco-critical-worn.1", "27", "p", "o", "c", True, "w", contact=WORN.label())
    cone = verdict("loco-critical.1", "27", "p", "o", "c", None, "w")
    stages = [{"name": n, "title": n, "status": "ok", "error": None, "wall_s": 1.0, "log": None, "notes": [],
               "figures": [], "data": [], "verdicts": [c.as_dict()]}
              for n, c in (("loco-critical", cone), ("loco-critical-worn", worn))]
    record = {"versions": {"python": "3"}, "claims": {"holds": 1, "does not hold": 0, "reported": 1},
              "options": {"quick": False, "workers": 1}, "failed_stages": [], "started": "now", "wall_s": 1.0,
              "load_average": {"start": 1.0}}
    page = Cells()
    page.feed(report.render(record, stages, tmp_path))
    assert page.contact == ["conicity", "profile: JM3 on 60E1 1:40"]
    assert cone.as_dict()["contact"] == "conicity" and worn.as_dict()["contact"] == WORN.label()


def test_a_trial_still_beyond_its_disturbance_is_hunting():
    """Locomotive 2 at h = 0, 400 km/h on the worn profile: a flange-contact oscillation of 10.4 then 9.7 mm
    after a 5 mm disturbance has not decayed although it fell by more than 5 % between the windows; one of
    0.23 then 0.16 mm has."""
    from bogie_cosim.studies.loco_critical import _verdict

    y0 = 5e-3
    assert _verdict(400.0, {"early_m": 10.41e-3, "late_m": 9.68e-3}, y0).hunting
    assert _verdict(400.0, {"early_m": 6.48e-3, "late_m": 6.47e-3}, y0).hunting
    assert not _verdict(212.5, {"early_m": 0.225e-3, "late_m": 0.158e-3}, y0).hunting
    assert not _verdict(150.0, {"early_m": 4.9e-6, "late_m": 1.1e-7}, y0).hunting
