"""Reading points, strokes and curves."""

import json

import pytest

from sketchwb_core.bspline import CurveError
from sketchwb_core.points_io import load_curve_or_points, read_curve, read_points, read_strokes


def test_csv_variants(tmp_path):
    p = tmp_path / "a.csv"
    p.write_text("0,0\n1,2\n2,3\n")
    assert read_points(p).xy.tolist() == [[0, 0], [1, 2], [2, 3]]
    p.write_text("# comment\n0,0,5\n1,2,6\n")
    s = read_points(p)
    assert s.xy.shape == (2, 3) and s.t is None  # no header: x, y, z
    p.write_text("x,y,t\n0,0,5\n1,2,6\n")
    s = read_points(p)
    assert s.xy.shape == (2, 2) and s.t.tolist() == [5, 6]
    p.write_text("time,y,x\n5,0,1\n6,2,3\n")
    s = read_points(p)
    assert s.xy.tolist() == [[1, 0], [3, 2]] and s.t.tolist() == [5, 6]
    p.write_text("x,y,z,t\n0,0,1,5\n1,2,3,6\n")
    s = read_points(p)
    assert s.xy.tolist() == [[0, 0, 1], [1, 2, 3]] and s.t.tolist() == [5, 6]


@pytest.mark.parametrize(
    "text, match",
    [("a,b\n1,2\n", "need columns"), ("1,2\n1,2,3\n", "same number"), ("1,2,3,4,5\n", "need columns")],
)
def test_csv_errors(tmp_path, text, match):
    p = tmp_path / "a.csv"
    p.write_text(text)
    with pytest.raises(CurveError, match=match):
        read_points(p)


def test_json_and_jsonl(tmp_path):
    (tmp_path / "a.json").write_text(json.dumps({"points": [[0, 0], [1, 1]]}))
    assert read_points(tmp_path / "a.json").xy.shape == (2, 2)
    lines = [json.dumps({"class": "v", "points": [[0, 0, 0], [1, 1, 10]]}), "", json.dumps({"points": [[2, 2, 0]]})]
    (tmp_path / "s.jsonl").write_text("\n".join(lines))
    strokes = list(read_strokes(tmp_path / "s.jsonl"))
    assert len(strokes) == 2 and strokes[0].meta == {"class": "v"} and strokes[0].t.tolist() == [0, 10]
    (tmp_path / "bad.jsonl").write_text("{not json}\n")
    with pytest.raises(CurveError, match="line 1"):
        list(read_strokes(tmp_path / "bad.jsonl"))


def test_curve_or_points(tmp_path):
    (tmp_path / "c.json").write_text(json.dumps({"degree": 1, "knots": [0, 0, 1, 1], "poles": [[0, 0], [1, 1]]}))
    assert read_curve(tmp_path / "c.json").n_poles == 2
    assert load_curve_or_points(tmp_path / "c.json").degree == 1
    (tmp_path / "p.json").write_text(json.dumps([[0, 0], [1, 1]]))
    assert load_curve_or_points(tmp_path / "p.json").xy.shape == (2, 2)
    with pytest.raises(CurveError, match="no such file"):
        read_points(tmp_path / "none.csv")


def test_real_strokes(shared_data):
    strokes = list(read_strokes(shared_data / "strokes" / "dollar1-s02-s05.jsonl"))
    assert len(strokes) == 1920
    assert all(s.xy.shape[1] == 2 and s.t is not None and s.t.shape[0] == s.xy.shape[0] for s in strokes)
    assert {s.meta["class"] for s in strokes} >= {"caret", "v", "circle", "star", "rectangle"}
