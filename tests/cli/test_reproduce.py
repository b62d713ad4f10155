"""``bogie-cosim reproduce``: a minimal run checks the report against claims.json and a failing stage;
the slow test runs the whole ``--quick`` reproduction."""

import json
from html.parser import HTMLParser
from pathlib import Path

import pytest

from bogie_cosim.cli import main
from bogie_cosim.reproduce import STAGES, reproduce, select
from bogie_cosim.reproduce.stages import Stage
from bogie_cosim.studies import fy_sweep


class ReportParser(HTMLParser):
    """Claim rows (id, verdict) and embedded images (data-file, src) of report.html."""

    def __init__(self) -> None:
        super().__init__()
        self.claims: list[tuple[str, str]] = []
        self.images: list[tuple[str, str]] = []
        self.sections: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "tr" and a.get("class") == "claim":
            self.claims.append((a["id"].removeprefix("claim-"), a["data-verdict"]))
        elif tag == "img":
            self.images.append((a.get("data-file"), a.get("src", "")))
        elif tag == "h3" and a.get("id", "").startswith("stage-"):
            self.sections.append(a["id"].removeprefix("stage-"))


def parse(out: Path) -> tuple[ReportParser, dict, dict]:
    p = ReportParser()
    p.feed((out / "report.html").read_text())
    return p, json.loads((out / "claims.json").read_text()), json.loads((out / "reproduce.json").read_text())


def check_consistent(out: Path, names: list[str]) -> tuple[ReportParser, dict, dict]:
    """The report shows exactly claims.json's claims (same order and verdicts) and every stage figure."""
    page, claims, record = parse(out)
    assert page.claims == [(c["id"], c["verdict"]) for c in claims["claims"]]
    assert len({c["id"] for c in claims["claims"]}) == len(claims["claims"])
    for c in claims["claims"]:
        assert c["verdict"] == {None: "reported", True: "holds", False: "does not hold"}[c["holds"]]
        assert c["paper"] and c["ours"] and c["criterion"] and c["explanation"]
    counts = {k: sum(1 for c in claims["claims"] if c["verdict"] == k) for k in ("holds", "does not hold", "reported")}
    assert claims["summary"] == counts == record["claims"]
    assert page.sections == names == [s["name"] for s in record["stages"]]
    shown = {f for f, _ in page.images}
    assert all(src.startswith("data:image/png;base64,") for _, src in page.images)
    for s in record["stages"]:
        if s["status"] == "ok":
            stage_dir = out / s["name"]
            for png in stage_dir.rglob("*.png"):
                rel = png.relative_to(out).as_posix()
                if not rel.startswith(f"{s['name']}/scenarios"):
                    assert rel in shown or "track_db_high" in rel, rel
    for f in shown:
        assert (out / f).is_file()
    return page, claims, record


def test_minimal_reproduce_report_and_a_failing_stage(tmp_path, scenarios, fmu_dir, monkeypatch, capsys):
    monkeypatch.setattr(fy_sweep, "grid", lambda quick: [1.5, 3.0])  # fig6 on 4 runs of 1 s
    monkeypatch.setattr(fy_sweep, "duration", lambda quick: 1.0)

    def boom(ctx):
        raise RuntimeError("deliberate failure")

    monkeypatch.setitem(STAGES, "fig12", Stage("fig12", "a stage that fails", boom, 1, 1))
    out = tmp_path / "r"
    names = ["fig6", "fig11", "fig12", "fig18-19"]
    status = main(["reproduce", "--out", str(out), "--quick", "--stages", *names, "--workers", "1", "--quiet",
                   "--scenarios", str(scenarios), "--fmu-dir", str(fmu_dir)])
    assert status == 1
    assert "failed stages: fig12" in capsys.readouterr().out
    page, claims, record = check_consistent(out, names)
    by_stage = {s["name"]: s for s in record["stages"]}
    assert by_stage["fig12"]["status"] == "failed" and "deliberate failure" in by_stage["fig12"]["error"]
    assert "RuntimeError: deliberate failure" in (out / "fig12" / "log.txt").read_text()
    assert record["failed_stages"] == ["fig12"] and all(by_stage[n]["status"] == "ok" for n in names if n != "fig12")
    ids = [c["id"] for c in claims["claims"]]
    assert ids[:4] == ["fig6.1", "fig6.2", "fig6.3", "fig6.4"] and "fig11.2" in ids and "fig18-19.1" in ids
    assert {"fig6/fig6.png", "fig11/absorber.png", "fig18-19/drive_frequency_A.png"} <= {f for f, _ in page.images}
    html = (out / "report.html").read_text()
    assert "deliberate failure" in html and "stage-missing" in html
    assert record["versions"]["numpy"] and record["options"]["stages"] == names
    check_base_scenarios(by_stage["fig6"]["scenarios"], fmu_dir)
    assert by_stage["fig11"]["scenarios"] == []  # an analysis of the paper's parameters: no scenario file
    assert "scenarios" not in json.dumps(claims["stages"])  # claims.json stays the claims


def check_base_scenarios(used: list[dict], fmu_dir: Path) -> None:
    """Each scenario a stage used: its SHA-256, and every parameter of every instance as a simulation of
    that file starts with (an independent path: the loaded FMUs' start values)."""
    import hashlib

    from bogie_cosim.scenario.load import load_scenario
    from read_back import started_parameters

    assert used and all(u["parameters"] for u in used)
    for u in used:
        assert u["sha256"] == hashlib.sha256(Path(u["file"]).read_bytes()).hexdigest()
        scenario = load_scenario(u["file"], fmu_dir=fmu_dir)
        assert u["parameters"] == json.loads(json.dumps(started_parameters(scenario.system))), u["file"]


def test_stages_run_on_worker_processes(tmp_path, scenarios, fmu_dir):
    out = tmp_path / "p"
    record = reproduce(out, quick=True, stages=["fig11", "fig18-19"], workers=2, scenarios=scenarios,
                       fmu_dir=fmu_dir, progress=False)
    assert record["failed_stages"] == []
    assert len({s["pid"] for s in record["stages"]}) == 2  # one stage per worker
    check_consistent(out, ["fig11", "fig18-19"])


def test_with_native_fmus_a_stage_runs_its_sweep_points_in_its_own_process(tmp_path, scenarios, native_dir):
    import socket

    from bogie_cosim.sweep.results import read_results

    out = tmp_path / "n"
    record = reproduce(out, quick=True, stages=["fig6", "fig7"], workers=2, scenarios=scenarios,
                       fmu_dir=native_dir, progress=False)
    assert record["failed_stages"] == []
    for stage in record["stages"]:
        files = sorted((out / stage["name"]).rglob("results.csv"))
        assert files
        for results in files:
            assert {r["worker"] for r in read_results(results)[1]} == {f"{socket.gethostname()}:{stage['pid']}"}


def test_where_a_stage_runs_its_sweep_points(native_dir, fmu_dir):
    from bogie_cosim.reproduce.run_stages import stage_points
    from bogie_cosim.studies import study_points
    from bogie_cosim.sweep.backends import LocalProcesses

    with stage_points(native_dir):  # native FMUs: in the stage's process
        assert isinstance(study_points._shared_backend(1), study_points.InThisProcess)
    with stage_points(fmu_dir):  # pythonfmu FMUs import their slave classes where they load: a worker
        assert isinstance(study_points._shared_backend(1), LocalProcesses)


def test_stage_selection(capsys):
    assert select(None, quick=True) == [n for n, s in STAGES.items() if not s.full_only]
    assert select(None, quick=False) == list(STAGES)
    assert select(["loco", "fig2"], quick=True) == ["fig2", "loco1-h", "loco1-h-worn", "loco2-h", "loco2-h-worn",
                                                    "loco-cy", "loco-critical", "loco-critical-worn"]
    with pytest.raises(ValueError, match="fig99"):
        select(["fig99"], quick=True)
    assert main(["reproduce", "--out", "/nonexistent/x", "--stages", "fig99"]) == 2
    err = capsys.readouterr().err
    assert "--stages fig99: unknown stage" in err and "Traceback" not in err


@pytest.mark.slow
def test_reproduce_quick_end_to_end(tmp_path, scenarios, fmu_dir):
    out = tmp_path / "quick"
    status = main(["reproduce", "--out", str(out), "--quick", "--quiet", "--scenarios", str(scenarios),
                   "--fmu-dir", str(fmu_dir)])
    assert status == 0
    names = select(None, quick=True)
    page, claims, record = check_consistent(out, names)
    assert record["failed_stages"] == [] and len(claims["claims"]) >= 40
    assert {c["stage"] for c in claims["claims"]} == set(names)
    assert len(page.images) >= 20
