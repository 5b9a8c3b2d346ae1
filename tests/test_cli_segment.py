"""``sketchwb segment``: output form, agreement with the API, JSON lines, plot, errors."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "core"))

from sketchwb_core.fitting import fit_stroke  # noqa: E402
from sketchwb_core.segmentation import segment, segment_stroke  # noqa: E402
from freecad_sketchwb.cli import main  # noqa: E402
from synthetic_curves import curve_a, curve_b  # noqa: E402

KEYS = {"method", "params", "points", "threshold", "baseline_level", "curvature_changes"}


def v_points(n=101):
    h = n // 2 + 1
    return np.r_[np.c_[np.linspace(0, 1, h), np.linspace(1, 0, h)], np.c_[np.linspace(1, 2, h), np.linspace(0, 1, h)][1:]]


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def write_csv(path, X, t=None):
    with open(path, "w") as fh:
        fh.write("x,y,t\n" if t is not None else "x,y\n")
        for i, p in enumerate(X):
            fh.write(",".join(repr(float(v)) for v in p) + (f",{float(t[i])!r}" if t is not None else "") + "\n")


def test_points_json_output_matches_the_api(tmp_path, capsys):
    X = v_points()
    f = tmp_path / "v.csv"
    write_csv(f, X)
    code, out, _ = run(capsys, "segment", f, "--json")
    assert code == 0
    d = json.loads(out)
    assert set(d) == KEYS
    ref = segment_stroke(X)
    assert d["params"] == pytest.approx(ref.params.tolist(), abs=1e-12)
    assert len(d["params"]) == 1 and abs(d["params"][0] - 0.5) < 0.01
    assert np.allclose(d["points"], ref.points, rtol=0, atol=1e-9)
    assert d["baseline_level"] == ref.baseline_level and d["curvature_changes"] == ref.curvature_changes
    assert 0 < d["params"][0] < 1  # ends excluded


def test_times_in_the_file_feed_the_speed_cue(tmp_path, capsys):
    c = curve_b(noise=0.002, seed=3, slow_corners=True)
    f = tmp_path / "b.csv"
    write_csv(f, c.points, c.times)
    code, out, _ = run(capsys, "segment", f, "--json")
    ref = segment_stroke(c.points, c.times)
    assert code == 0 and json.loads(out)["params"] == pytest.approx(ref.params.tolist(), abs=1e-12)
    assert ref.info["speed_cue"]


def test_curve_input_and_thesis_method_and_threshold(tmp_path, capsys):
    c = fit_stroke(v_points(), level=4).curve
    f = tmp_path / "c.json"
    f.write_text(json.dumps(c.to_dict()))
    code, out, _ = run(capsys, "segment", f, "--json", "--method", "thesis")
    d = json.loads(out)
    ref = segment(c, "thesis")
    assert code == 0 and d["method"] == "thesis"
    assert d["params"] == pytest.approx(ref.params.tolist()) and d["threshold"] == pytest.approx(ref.threshold)
    code, out, _ = run(capsys, "segment", f, "--json", "--method", "thesis", "--threshold", "0.999")
    d = json.loads(out)
    assert d["threshold"] == 0.999 and len(d["params"]) == 1
    code, out, _ = run(capsys, "segment", f)  # plain text
    assert code == 0 and "feature points at t =" in out


def _write_jsonl(path, strokes):
    with open(path, "w") as fh:
        for k, (X, t) in enumerate(strokes):
            pts = [[float(x), float(y), float(tt)] for (x, y), tt in zip(X, t)]
            fh.write(json.dumps({"subject": "sx", "class": f"c{k}", "rep": k, "points": pts}) + "\n")


def test_jsonl_one_object_a_line_in_order(tmp_path, capsys):
    strokes = []
    for k in range(4):
        c = (curve_a if k % 2 else curve_b)(n=300, noise=0.001, seed=k, slow_corners=True)
        strokes.append((c.points * 100, c.times))
    f = tmp_path / "s.jsonl"
    _write_jsonl(f, strokes)
    code, out, _ = run(capsys, "segment", "--jsonl", f)
    lines = out.strip().splitlines()
    assert code == 0 and len(lines) == 4
    for line, (X, t) in zip(lines, strokes):
        d = json.loads(line)
        assert set(d) == KEYS
        assert d["params"] == pytest.approx(segment_stroke(X, t).params.tolist(), abs=1e-12)


def test_jsonl_bad_stroke_keeps_its_place_and_fails(tmp_path, capsys):
    good = curve_a(n=300)
    f = tmp_path / "s.jsonl"
    _write_jsonl(f, [(good.points, good.times), (np.array([[0, 0], [1, 1], [2, 0]]), [0, 1, 2]),
                     (good.points, good.times)])
    code, out, err = run(capsys, "segment", "--jsonl", f)
    lines = [json.loads(x) for x in out.strip().splitlines()]
    assert code == 2 and len(lines) == 3
    assert lines[1]["line"] == 2 and "at least 4 distinct points" in lines[1]["error"]
    assert lines[0] == lines[2] and "params" in lines[0]
    assert "1 of 3 strokes" in err


def test_plot_writes_a_png(tmp_path, capsys):
    f = tmp_path / "v.csv"
    write_csv(f, v_points())
    for method in ("multiscale", "thesis"):
        png = tmp_path / f"{method}.png"
        code, out, _ = run(capsys, "segment", f, "--method", method, "--plot", png)
        assert code == 0 and "plot written to" in out
        data = png.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_errors(tmp_path, capsys):
    f = tmp_path / "v.csv"
    write_csv(f, v_points())
    code, _, err = run(capsys, "segment")
    assert code == 2 and "give either" in err
    code, _, err = run(capsys, "segment", f, "--jsonl", f)
    assert code == 2 and "not both" in err
    code, _, err = run(capsys, "segment", "--jsonl", f, "--plot", tmp_path / "x.png")
    assert code == 2 and "--plot" in err
    code, _, err = run(capsys, "segment", tmp_path / "missing.csv")
    assert code == 2 and "no such file" in err
    code, _, err = run(capsys, "segment", f, "--threshold", "-1")
    assert code == 2 and "threshold" in err
    with pytest.raises(SystemExit):
        main(["segment", str(f), "--threshold", "abc"])
    capsys.readouterr()
    bad = tmp_path / "three.csv"
    write_csv(bad, np.array([[0, 0], [1, 1], [2, 0]]))
    code, _, err = run(capsys, "segment", bad)
    assert code == 2 and "sketchwb: error:" in err and "4 distinct points" in err
    p3 = tmp_path / "p3.csv"
    p3.write_text("x,y,z\n" + "\n".join(f"{i},{i * i},{i}" for i in range(10)) + "\n")
    code, _, err = run(capsys, "segment", p3)
    assert code == 2 and "plane points" in err
