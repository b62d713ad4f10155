"""A resumed sweep keeps the rows of its points whose swept values are text (a study's run label).

The studies sweep a ``name`` (a text label per run); on --resume the rows were dropped as "damaged"
and every finished point ran again. A swept cell is checked against the point's own value instead.
"""

from __future__ import annotations

from bogie_cosim.sweep.results import ResultsFile, encode

HEADER = ["point_id", "index", "name", "status", "error", "H_kN", "point_time_s", "setup_s", "worker"]


def test_a_text_valued_point_survives_resume(tmp_path):
    path = tmp_path / "results.csv"
    with ResultsFile(path, HEADER) as results:
        results.open(resume=False)
        results.append({"point_id": "p0", "index": 0, "name": "no drive 200kmh", "status": "ok", "error": "",
                        "H_kN": 41.4, "point_time_s": 1.0, "setup_s": 0.1, "worker": "w"})
    expected = {"p0": {"index": encode(0), "name": encode("no drive 200kmh")},
                "p1": {"index": encode(1), "name": encode("rigid 200kmh")}}
    again = ResultsFile(path, HEADER)
    rows = again.open(resume=True, expected=expected)
    again.close()
    assert list(rows) == ["p0"] and again.discarded == 0, again.problems


def test_a_text_in_a_metric_column_is_still_damage(tmp_path):
    path = tmp_path / "results.csv"
    path.write_text(",".join(HEADER) + "\np0,0,no drive 200kmh,ok,,garbage,1.0,0.1,w\n")
    again = ResultsFile(path, HEADER)
    rows = again.open(resume=True, expected={"p0": {"index": encode(0), "name": encode("no drive 200kmh")}})
    again.close()
    assert rows == {} and again.discarded == 1 and "H_kN" in again.problems[0]
