"""Reading points, strokes and curves; what the readers refuse (devices, endless pipes, hostile JSON)."""

import json
import os
import threading
import time

import numpy as np
import pytest

from sketchwb_core import points_io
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


# --- limits: what a reader refuses, in one line naming the file ------------------------------

def test_devices_are_refused_without_reading():
    for read in (read_points, read_curve, load_curve_or_points):
        with pytest.raises(CurveError, match=r"^/dev/zero: cannot read: not a regular file or a pipe"):
            read("/dev/zero")


def test_a_pipe_is_read(tmp_path):
    r, w = os.pipe()
    data = b"x,y\n" + b"".join(f"{i},{i * i}\n".encode() for i in range(50))

    def feed():
        with os.fdopen(w, "wb") as fh:
            fh.write(data)

    t = threading.Thread(target=feed)
    t.start()
    try:
        s = read_points(f"/proc/self/fd/{r}")
    finally:
        t.join(timeout=10)
        os.close(r)
    assert s.xy.tolist() == [[i, i * i] for i in range(50)]


def test_a_named_pipe_without_a_writer_does_not_wait(tmp_path):
    fifo = tmp_path / "p.csv"
    os.mkfifo(fifo)
    with pytest.raises(CurveError, match="no points"):
        read_points(fifo)


def test_an_endless_pipe_stops_at_the_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(points_io, "MAX_INPUT_BYTES", 2**20)
    fifo = tmp_path / "endless.csv"
    os.mkfifo(fifo)
    stop = threading.Event()

    def feed():  # writes "1,2" lines for as long as the test runs, to every reader in turn
        while not stop.is_set():
            fd = os.open(fifo, os.O_WRONLY)
            try:
                while not stop.is_set():
                    os.write(fd, b"1,2\n" * 4096)
            except BrokenPipeError:
                pass
            finally:
                os.close(fd)

    t = threading.Thread(target=feed, daemon=True)
    t.start()
    try:
        with pytest.raises(CurveError, match=r"endless.csv: the input is larger than 1 MiB"):
            for _ in range(1000):  # until the writer has its end open (before, the pipe reads empty)
                try:
                    read_points(fifo)
                except CurveError as err:
                    if "no points" not in str(err):
                        raise
    finally:
        stop.set()
        fd = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)  # lets a writer waiting in open() go on and stop
        end = time.monotonic() + 30
        while t.is_alive() and time.monotonic() < end:  # and one blocked in a full pipe's write()
            try:
                os.read(fd, 1 << 16)
            except BlockingIOError:
                pass
            t.join(timeout=0.01)
        os.close(fd)
    assert not t.is_alive()


def test_a_file_over_the_limit_is_refused(tmp_path, monkeypatch):
    p = tmp_path / "big.csv"
    p.write_text("1,2\n" * 1000)
    monkeypatch.setattr(points_io, "MAX_INPUT_BYTES", 3999)
    with pytest.raises(CurveError, match=r"big.csv: the file is larger than"):
        read_points(p)
    monkeypatch.setattr(points_io, "MAX_INPUT_BYTES", 4000)
    assert read_points(p).xy.shape == (1000, 2)


@pytest.mark.parametrize(
    "token, words",
    [("NaN", "NaN is not a finite number"), ("Infinity", "Infinity is not a finite number"),
     ("-Infinity", "-Infinity is not a finite number"), ("1e400", "1e400 is not finite"),
     ("-1e400", "-1e400 is not finite"), ("9" * 400, "(400 characters) is not finite"),
     ("-" + "9" * 5000, "(5001 characters) is not finite")],
)
def test_json_numbers_that_are_no_finite_float(tmp_path, token, words):
    pts = tmp_path / "p.json"
    pts.write_text('{"points": [[0, 0], [1, %s], [2, 0], [3, 1]]}' % token)
    crv = tmp_path / "c.json"
    crv.write_text('{"degree": 1, "knots": [0, 0, 1, 1], "poles": [[0, 0], [1, %s]]}' % token)
    lines = tmp_path / "s.jsonl"
    lines.write_text('{"points": [[0, 0, 0]]}\n{"points": [[0, 0, 0], [1, %s, 1]]}\n' % token)
    for read, path in ((read_points, pts), (read_curve, crv), (load_curve_or_points, crv), (read_strokes, lines)):
        with pytest.raises(CurveError) as info:
            list(read(path)) if read is read_strokes else read(path)
        msg = str(info.value)
        assert msg.startswith(str(path)) and words in msg and "\n" not in msg


def test_large_but_finite_numbers_are_read(tmp_path):
    p = tmp_path / "p.json"
    p.write_text('{"points": [[0, 0], [1, 1e300], [2, -1e308], [3, %s]]}' % ("9" * 300))
    assert np.all(np.isfinite(read_points(p).xy)) and read_points(p).xy[3, 1] == pytest.approx(1e300)


def test_deep_nesting_is_one_line(tmp_path):
    deep = "[" * 100000 + "]" * 100000
    (tmp_path / "p.json").write_text(deep)
    (tmp_path / "c.json").write_text('{"degree": 1, "knots": %s, "poles": []}' % deep)
    (tmp_path / "s.jsonl").write_text(deep + "\n")
    for read, name in ((read_points, "p.json"), (read_curve, "c.json"), (load_curve_or_points, "p.json"),
                       (read_strokes, "s.jsonl")):
        with pytest.raises(CurveError, match="nested too deeply"):
            list(read(tmp_path / name)) if read is read_strokes else read(tmp_path / name)


def test_csv_non_finite_values_and_odd_text(tmp_path):
    p = tmp_path / "a.csv"
    for bad in ("nan", "inf", "-inf", "1e400"):
        p.write_text(f"x,y\n0,0\n1,{bad}\n2,0\n")
        with pytest.raises(CurveError, match=r"a.csv: data row 2 is not finite"):
            read_points(p)
    p.write_text("x" * 200000 + "\n")
    with pytest.raises(CurveError, match="a.csv: not a CSV points file"):
        read_points(p)
    p.write_bytes(b"\xef\xbb\xbfx,y\r\n0,0\r\n1,2\r\n")  # a BOM and CRLF line ends, as some editors write
    assert read_points(p).xy.tolist() == [[0, 0], [1, 2]]
    p.write_bytes(b"0,0\n\xff\xfe\n")
    with pytest.raises(CurveError, match="a.csv: not a text file"):
        read_points(p)


def test_a_folder_is_refused_by_every_reader(tmp_path):
    for read in (read_points, read_curve, load_curve_or_points):
        with pytest.raises(CurveError, match="is a folder, not a file"):
            read(tmp_path)
    with pytest.raises(CurveError, match="is a folder, not a file"):
        list(read_strokes(tmp_path))


def test_stroke_lines_each_line_on_its_own(tmp_path):
    from sketchwb_core.points_io import read_stroke_lines

    lines = [
        json.dumps({"id": "a", "points": [[0, 0, 0], [1, 1, 10]]}),  # 1 good, with times
        "{cut short",                                                 # 2 bad JSON
        "",                                                           # 3 blank: skipped
        json.dumps({"id": "b", "pts": []}),                           # 4 no points key, meta kept
        json.dumps({"points": [[0, 0], ["1", 2]]}),                   # 5 a string is no number
        json.dumps({"points": [[0, 0], [1, True]]}),                  # 6 nor is a boolean
        json.dumps([[0, 0, 1, 2], [1, 1, 2, 3]]),                     # 7 a bare list: x, y, z, t
    ]
    f = tmp_path / "s.jsonl"
    f.write_text("\n".join(lines) + "\n")
    got = list(read_stroke_lines(f))
    assert [e.line for e in got] == [1, 2, 4, 5, 6, 7]
    assert got[0].problem is None and got[0].meta == {"id": "a"} and got[0].stroke.t.tolist() == [0, 10]
    assert got[1].stroke is None and got[1].problem.startswith("not valid JSON") and got[1].meta == {}
    assert got[2].meta == {"id": "b", "pts": []} and "no 'points'" in got[2].problem
    assert got[3].problem == 'points[1] holds "1", not a number'
    assert got[4].problem == "points[1] holds true, not a number"
    assert got[5].stroke.xy.shape == (2, 3) and got[5].stroke.t.tolist() == [2, 3]
    with pytest.raises(CurveError, match=r"s.jsonl, line 2: not valid JSON"):
        list(read_strokes(f))
    with pytest.raises(CurveError, match="not a regular file or a pipe"):
        list(read_stroke_lines("/dev/zero"))


def test_json_rows_are_numbers_of_one_width(tmp_path):
    p = tmp_path / "p.json"
    for text, words in (('[[0, 0], ["1", 2]]', "not a number"), ('[[0, 0], [1, false]]', "not a number"),
                        ('[[0, 0], [1, 1, 1]]', "points[1] has 3 values"), ('{"points": []}', "empty"),
                        ('[[0]]', "points[0] has 1 values"), ('"text"', "'points' list")):
        p.write_text(text)
        with pytest.raises(CurveError, match=r"p.json: .*" + words.replace("[", r"\[").replace("]", r"\]")):
            read_points(p)
