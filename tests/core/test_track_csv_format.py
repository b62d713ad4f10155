"""track.csv holds each value as the shortest text that reads back to the same float (as results.csv),
and the reader still reads files of the earlier ``%.17g`` format."""

from __future__ import annotations

import numpy as np

from bogie_core.track import read_track_csv, track_csv_text


def _values(text: str) -> list[str]:
    return [cell for line in text.splitlines()[1:] for cell in line.split(",")]


def test_track_csv_is_shortest_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    s = np.linspace(0.0, 41.4, 24)  # 41.4 and 0.1-steps: %.17g writes 41.399999999999999
    y = np.concatenate([[0.1, -2.5e-3, 1e-300, 0.0], 1e-3 * rng.normal(size=20)])
    text = track_csv_text(s, y)
    assert text.splitlines()[0] == "distance_m,alignment_m"
    cells = _values(text)
    assert cells == [repr(float(v)) for pair in zip(s, y) for v in pair]  # shortest: repr
    assert "41.4" in cells and "0.1" in cells
    path = tmp_path / "track.csv"
    path.write_text(text)
    back = read_track_csv(str(path))
    assert np.array_equal(back.s, s) and np.array_equal(back.y, y)  # exact, bit for bit


def test_reader_reads_the_earlier_17g_format(tmp_path):
    s = np.linspace(0.0, 41.4, 24)
    y = 1e-3 * np.sin(s)
    old = tmp_path / "old.csv"
    with open(old, "w") as fh:
        fh.write("distance_m,alignment_m\n")
        np.savetxt(fh, np.column_stack([s, y]), delimiter=",", fmt="%.17g")
    assert "41.399999999999999" in old.read_text()
    back = read_track_csv(str(old))
    assert np.array_equal(back.s, s) and np.array_equal(back.y, y)
