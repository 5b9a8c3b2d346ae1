"""``sketchwb sketch``: output shape, agreement with the API, JSON lines with error entries, bad input."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]

from sketchwb_core.stroke_sketch import sketch_stroke  # noqa: E402
from freecad_sketchwb.cli import main  # noqa: E402

RECT = np.array([[0, 0], [200, 0], [200, 100], [0, 100], [0, 0]], float)


def rectangle(seed=0):
    pts = np.vstack([np.linspace(RECT[k], RECT[k + 1], 40, endpoint=False) for k in range(4)] + [RECT[:1]])
    return pts + np.random.default_rng(seed).normal(0, 0.5, pts.shape)


def circle(n=150):
    a = np.linspace(0, 2 * math.pi, n)
    return np.c_[80 + 40 * np.cos(a), 60 + 40 * np.sin(a)]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def write_csv(path, X):
    with open(path, "w") as fh:
        fh.write("x,y\n")
        for p in X:
            fh.write(f"{float(p[0])!r},{float(p[1])!r}\n")


def test_points_json_is_the_documented_shape_and_the_apis_result(tmp_path, capsys):
    X = rectangle()
    f = tmp_path / "rect.csv"
    write_csv(f, X)
    code, out, _ = run(capsys, "sketch", f, "--json")
    assert code == 0
    d = json.loads(out)
    assert set(d) == {"primitives", "constraints"}
    assert [p["type"] for p in d["primitives"]] == ["line"] * 4
    types = sorted(c["type"] for c in d["constraints"])
    assert types == ["coincident"] * 4 + ["horizontal"] * 2 + ["vertical"] * 2
    ref = sketch_stroke(X).to_dict()
    assert len(ref["primitives"]) == 4
    for a, b in zip(d["primitives"], ref["primitives"]):
        assert np.allclose(a["start"], b["start"], atol=1e-9) and np.allclose(a["end"], b["end"], atol=1e-9)
    # each line starts where the one before ends (the coincident joins), and the loop closes
    ends = [(np.array(p["start"]), np.array(p["end"])) for p in d["primitives"]]
    for k in range(4):
        assert np.allclose(ends[k][1], ends[(k + 1) % 4][0], atol=1e-7)


def test_text_output_sums_the_sketch_up(tmp_path, capsys):
    f = tmp_path / "c.json"
    f.write_text(json.dumps({"points": circle().tolist()}))
    code, out, _ = run(capsys, "sketch", f)
    assert code == 0
    assert out.startswith("1 circle (closed)") and "constraints: none" in out


def test_jsonl_prints_one_line_per_stroke_and_an_error_entry_for_each_bad_one(tmp_path, capsys):
    f = tmp_path / "s.jsonl"
    lines = [
        json.dumps({"id": "r1", "points": [[float(x), float(y), 10.0 * i] for i, (x, y) in enumerate(rectangle(1))]}),
        "{not json",
        json.dumps({"subject": "s02", "speed": "fast", "class": "v", "rep": 3, "points": [[0, 0, 0], [1, 1, 5]]}),
        "",
        json.dumps({"points": circle().tolist()}),
    ]
    f.write_text("\n".join(lines) + "\n")
    code, out, err = run(capsys, "sketch", "--jsonl", f)
    assert code == 2
    rows = [json.loads(x) for x in out.splitlines()]
    assert [r["line"] for r in rows] == [1, 2, 3, 5]
    assert rows[0]["id"] == "r1" and [p["type"] for p in rows[0]["primitives"]] == ["line"] * 4
    assert "error" in rows[1] and "primitives" not in rows[1]
    assert rows[2]["id"] == "s02/fast/v/3" and "at least 4" in rows[2]["error"]
    assert [p["type"] for p in rows[3]["primitives"]] == ["circle"]
    assert "4 strokes, 2 errors" in err and "lines 2, 3" in err


def test_jsonl_all_good_exits_0(tmp_path, capsys):
    f = tmp_path / "s.jsonl"
    f.write_text(json.dumps({"points": circle().tolist()}) + "\n")
    code, out, err = run(capsys, "sketch", "--jsonl", f)
    assert code == 0 and "1 stroke, 0 errors" in err
    assert json.loads(out)["primitives"][0]["type"] == "circle"


def test_tolerance_options_reach_the_recognition(tmp_path, capsys):
    a = math.radians(7)
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    f = tmp_path / "r.csv"
    write_csv(f, rectangle(2) @ R.T)
    _, out, _ = run(capsys, "sketch", f, "--json")
    assert "horizontal" in {c["type"] for c in json.loads(out)["constraints"]}
    _, out, _ = run(capsys, "sketch", f, "--json", "--hv-deg", "3", "--perpendicular-deg", "3")
    assert "horizontal" not in {c["type"] for c in json.loads(out)["constraints"]}


def test_bad_input_is_one_error_line(tmp_path, capsys):
    f = tmp_path / "bad.csv"
    f.write_text("x,y\n0,0\n1,1\n")
    code, out, err = run(capsys, "sketch", f)
    assert code == 2 and out == "" and err.startswith("sketchwb: error:") and "at least 4" in err
    code, _, err = run(capsys, "sketch")
    assert code == 2 and "either" in err
    code, _, err = run(capsys, "sketch", f, "--jsonl", f)
    assert code == 2 and "not both" in err
    with pytest.raises(SystemExit) as e:
        main(["sketch", str(f), "--hv-deg", "nan"])
    assert e.value.code == 2
    code, _, err = run(capsys, "sketch", f, "--hv-deg", "100")
    assert code == 2 and "hv_deg" in err
