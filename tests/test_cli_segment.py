"""``sketchwb segment``: output form, agreement with the API, JSON lines, plot, errors."""

import contextlib
import json
import os
import subprocess
import sys
import threading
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
    code, out, err = run(capsys, "segment", "--jsonl", f)
    lines = out.strip().splitlines()
    assert code == 0 and len(lines) == 4
    for k, (line, (X, t)) in enumerate(zip(lines, strokes)):
        d = json.loads(line)
        assert set(d) == KEYS | {"line", "id"}
        assert d["line"] == k + 1 and d["id"] == f"sx/c{k}/{k}"
        assert d["params"] == pytest.approx(segment_stroke(X, t).params.tolist(), abs=1e-12)
    assert err.strip() == "sketchwb segment: 4 strokes, 0 errors"


def test_jsonl_bad_stroke_keeps_its_place_and_fails(tmp_path, capsys):
    good = curve_a(n=300)
    f = tmp_path / "s.jsonl"
    _write_jsonl(f, [(good.points, good.times), (np.array([[0, 0], [1, 1], [2, 0]]), [0, 1, 2]),
                     (good.points, good.times)])
    code, out, err = run(capsys, "segment", "--jsonl", f)
    lines = [json.loads(x) for x in out.strip().splitlines()]
    assert code == 2 and len(lines) == 3
    assert lines[1] == {"line": 2, "id": "sx/c1/1", "error": lines[1]["error"]}
    assert "at least 4 distinct points" in lines[1]["error"]
    assert lines[0]["params"] == lines[2]["params"] and [d["line"] for d in lines] == [1, 2, 3]
    assert err == "sketchwb: error: 3 strokes, 1 error (file line 2)\n"


def _stroke_line(X, t=None, **keys):
    rows = [[float(x), float(y)] + ([float(t[i])] if t is not None else []) for i, (x, y) in enumerate(X)]
    return json.dumps({**keys, "points": rows})


def _bad_lines_file(path):
    """A stroke file written by hand: good strokes on lines 1, 4, 14 and 16, the rest bad or blank."""
    V = v_points(61)
    W = curve_a(n=200).points
    lines = [
        _stroke_line(V, np.arange(len(V)) * 10.0, id="first"),                # 1  good, times, id
        '{"id": "broken", "points": [[0, 0], [1, 1]',                          # 2  bad JSON (cut short)
        '{"subject": "s02", "speed": "fast", "class": "arrow", "rep": 1}',    # 3  no points key
        _stroke_line(W, subject="s05", speed="slow", **{"class": "v"}, rep=3),  # 4  good, compound id
        "",                                                                    # 5  blank
        '{"id": 7, "points": [[0, 0, 0], [1, 1, 1], [2, 0]]}',                # 6  ragged rows
        '{"id": "none", "points": []}',                                        # 7  no points
        '{"points": [[0, 0], [1, "a"], [2, 0], [3, 1]]}',                      # 8  not a number
        '{"points": [[0, 0], [1, NaN], [2, 0], [3, 1]]}',                      # 9  NaN literal
        '{"points": [[0, 0], [1, 1e400], [2, 0], [3, 1]]}',                    # 10 overflows to inf
        '{"points": [[0, 0], [1, true], [2, 0], [3, 1]]}',                     # 11 a boolean
        '{"id": "three", "points": [[0, 0], [1, 1], [2, 0]]}',                 # 12 too few points
        "   \t",                                                               # 13 blank (spaces)
        _stroke_line(V[::-1]),                                                 # 14 good, no id
        '"just a string"',                                                     # 15 not an object
        _stroke_line(W[::-1], id="last"),                                      # 16 good
        "[" * 100000 + "]" * 100000,                                           # 17 nested too deeply
        '{"points": [[0, 0], [1, ' + "9" * 5000 + '], [2, 0], [3, 1]]}',       # 18 a 5000-digit integer
    ]
    path.write_text("\n".join(lines) + "\n")
    return {1: (V, np.arange(len(V)) * 10.0), 4: (W, None), 14: (V[::-1], None), 16: (W[::-1], None)}


BAD = {2: "not valid JSON", 3: "no 'points'", 6: "points[2] has 2 values", 7: "empty", 8: "not a number",
       9: "NaN is not a finite number", 10: "1e400 is not finite", 11: "not a number", 12: "4 distinct points",
       15: "'points'", 17: "nested too deeply", 18: "(5000 characters) is not finite"}
IDS = {1: "first", 2: None, 3: "s02/fast/arrow/1", 4: "s05/slow/v/3", 6: 7, 7: "none", 12: "three", 16: "last"}


def test_jsonl_each_bad_line_reported_by_its_file_line_and_the_run_goes_on(tmp_path, capsys):
    f = tmp_path / "mixed.jsonl"
    good = _bad_lines_file(f)
    code, out, err = run(capsys, "segment", "--jsonl", f)
    entries = [json.loads(x) for x in out.splitlines()]
    assert code == 2
    assert [e["line"] for e in entries] == sorted(set(good) | set(BAD))  # blank lines 5 and 13 skipped
    for e in entries:
        n = e["line"]
        assert e.get("id") == IDS.get(n), n
        if n in BAD:
            assert set(e) <= {"line", "id", "error"} and BAD[n] in e["error"], (n, e)
        else:
            X, t = good[n]
            assert "error" not in e and set(e) >= KEYS
            assert e["params"] == pytest.approx(segment_stroke(X, t).params.tolist(), abs=1e-12)
    assert len(err.splitlines()) == 1
    assert err.startswith("sketchwb: error: 16 strokes, 12 errors "
                          "(file lines 2, 3, 6, 7, 8, 9, 10, 11, 12, 15 and 2 more)")


def test_jsonl_real_strokes_carry_their_ids(shared_data, tmp_path, capsys):
    src = (shared_data / "strokes" / "dollar1-s02-s05.jsonl").read_text().splitlines()[:12]
    f = tmp_path / "real.jsonl"
    f.write_text("\n".join(src[:6] + ["{oops"] + src[6:]) + "\n")
    code, out, err = run(capsys, "segment", "--jsonl", f)
    entries = [json.loads(x) for x in out.splitlines()]
    assert code == 2 and len(entries) == 13
    for k, e in enumerate(entries):
        assert e["line"] == k + 1
        if k == 6:
            assert "not valid JSON" in e["error"] and "id" not in e
            continue
        o = json.loads(src[k if k < 6 else k - 1])
        assert e["id"] == f"{o['subject']}/{o['speed']}/{o['class']}/{o['rep']}" and "params" in e
    assert "12 strokes" not in err and "13 strokes, 1 error (file line 7)" in err


def test_jsonl_empty_file_and_unreadable_input(tmp_path, capsys):
    f = tmp_path / "empty.jsonl"
    f.write_text("\n  \n")
    code, out, err = run(capsys, "segment", "--jsonl", f)
    assert code == 2 and out == "" and err.strip().endswith("no strokes in the file")
    code, out, err = run(capsys, "segment", "--jsonl", tmp_path)
    assert code == 2 and out == "" and "is a folder" in err
    code, out, err = run(capsys, "segment", "--jsonl", tmp_path / "missing.jsonl")
    assert code == 2 and out == "" and "no such file" in err
    f.write_bytes(b'{"points": [[0, 0]]}\n\xff\xfe\n')
    code, out, err = run(capsys, "segment", "--jsonl", f)
    assert code == 2 and [json.loads(x)["line"] for x in out.splitlines()] == [1, 2]
    assert "UTF-8" in out.splitlines()[1]


def test_jsonl_an_overlong_line_stops_the_run(tmp_path, capsys, monkeypatch):
    from sketchwb_core import points_io

    monkeypatch.setattr(points_io, "MAX_LINE_BYTES", 2000)
    f = tmp_path / "long.jsonl"
    V = v_points(41)
    f.write_text(_stroke_line(V) + "\n" + _stroke_line(v_points(401)) + "\n" + _stroke_line(V) + "\n")
    assert len(_stroke_line(V)) < 2000 < len(_stroke_line(v_points(401)))
    code, out, err = run(capsys, "segment", "--jsonl", f)
    entries = [json.loads(x) for x in out.splitlines()]
    assert code == 2 and [e["line"] for e in entries] == [1, 2]
    assert "params" in entries[0] and "stopped here" in entries[1]["error"]
    assert "2 strokes, 1 error (file line 2)" in err


def test_jsonl_from_a_device_is_refused_before_reading(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "freecad_sketchwb.cli", "segment", "--jsonl", "/dev/zero"],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr == "sketchwb: error: /dev/zero: cannot read: not a regular file or a pipe (a device or a socket)\n"


def test_jsonl_from_a_pipe_without_line_breaks_stops_at_the_line_limit(tmp_path, monkeypatch, capsys):
    from sketchwb_core import points_io

    monkeypatch.setattr(points_io, "MAX_LINE_BYTES", 2**16)
    r, w = os.pipe()

    def feed():  # zeros, as /dev/zero would give, until the reader stops
        with contextlib.suppress(BrokenPipeError), os.fdopen(w, "wb") as fh:
            for _ in range(64):
                fh.write(bytes(2**12))
    t = threading.Thread(target=feed)
    t.start()
    try:
        code, out, err = run(capsys, "segment", "--jsonl", f"/proc/self/fd/{r}")
    finally:
        os.close(r)
        t.join(timeout=10)
    assert code == 2 and [json.loads(x)["line"] for x in out.splitlines()] == [1]
    assert "longer than 0.0625 MiB; stopped here" in out and err.count("\n") == 1


def test_jsonl_help_names_the_exit_status(capsys):
    with pytest.raises(SystemExit):
        main(["segment", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "exit status 0 if every line worked, 2 if any failed" in text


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


def test_multiscale_corner_angle_is_given_in_degrees(tmp_path, capsys):
    # a zigzag with turns of about 90 degrees (the V) and 30 degrees (a bend): the angle decides the bend
    X = np.r_[v_points(), np.c_[2 + np.linspace(0, 1, 51)[1:] * np.cos(np.radians(75)),
                                1 + np.linspace(0, 1, 51)[1:] * np.sin(np.radians(75))]]
    f = tmp_path / "z.csv"
    write_csv(f, X)
    for angle in (20.0, 40.0, 120.0):
        code, out, _ = run(capsys, "segment", f, "--json", "--angle", angle)
        d = json.loads(out)
        ref = segment_stroke(X, threshold=angle / 180.0)
        assert code == 0 and d["threshold"] == pytest.approx(angle / 180.0)
        assert d["params"] == pytest.approx(ref.params.tolist(), abs=1e-12)
    default = json.loads(run(capsys, "segment", f, "--json")[1])
    forty = json.loads(run(capsys, "segment", f, "--json", "--angle", "40")[1])
    assert default["params"] == pytest.approx(forty["params"], abs=1e-12)
    code, out, _ = run(capsys, "segment", f, "--angle", "40")
    assert code == 0 and "corner angle 40 degrees" in out


@pytest.mark.parametrize("argv, words", [
    (["--angle", "200"], "0 to 180"),
    (["--angle", "-1"], "0 to 180"),
    (["--method", "thesis", "--angle", "40"], "--threshold TR"),
    (["--threshold", "0.3"], "--angle DEG"),
])
def test_angle_and_threshold_belong_to_their_methods(tmp_path, capsys, argv, words):
    f = tmp_path / "v.csv"
    write_csv(f, v_points())
    code, _, err = run(capsys, "segment", f, *argv)
    assert code == 2 and words in err and "Traceback" not in err
