"""The .scap reader against hand-written files and an independent line count of the real ones."""

from __future__ import annotations

import re

import numpy as np
import pytest

from sketchwb_core.bspline import CurveError
from sketchwb_core.sketch_io import parse_scap, read_scap

SMALL = """#100\t50
@2
{
\t#7\t3
\t@1.5
\t1\t2\t0.5
\t3.25\t4\t0
}

{
\t#8\t3
\t5 6 1
\t7 8 0
\t9 10 0
}
{
\t#9\t1
\t-1 -2 0
\t0 0 0
}
"""


def test_small_file_parsed_exactly():
    sk = parse_scap(SMALL)
    assert (sk.width, sk.height) == (100.0, 50.0)
    assert [(s.stroke_id, s.cluster_id, s.thickness) for s in sk.strokes] == [(7, 3, 1.5), (8, 3, 2.0), (9, 1, 2.0)]
    np.testing.assert_array_equal(sk.strokes[0].xy, [[1, 2], [3.25, 4]])
    np.testing.assert_array_equal(sk.strokes[0].pressure, [0.5, 0])
    np.testing.assert_array_equal(sk.strokes[1].xy, [[5, 6], [7, 8], [9, 10]])
    assert {k: [s.stroke_id for s in v] for k, v in sk.clusters().items()} == {3: [7, 8], 1: [9]}


@pytest.mark.parametrize(
    "text, match",
    [
        ("", "empty file"),
        ("{\n1 2 0\n}\n", "starts with"),
        ("#10\n", "header"),
        ("#10 -5\n", "header"),
        ("#10 10\n1 2 0\n", "outside a stroke"),
        ("#10 10\n{\n#1 2\n1 x 0\n}\n", "expected numbers"),
        ("#10 10\n{\n#1 2\n1 2 3 4\n}\n", "x y pressure"),
        ("#10 10\n{\n#1 2\n}\n", "no samples"),
        ("#10 10\n{\n#1 2\n1 2 0\n", "not closed"),
        ("#10 10\n}\n", "without a stroke"),
        ("#10 10\n{\n{\n", "inside a stroke"),
        ("#10 10\n{\n#a 2\n1 2 0\n}\n", "stroke id must be an integer"),
        ("#10 10\n{\n#1 2\n1 nan 0\n}\n", "finite"),
    ],
)
def test_bad_files_refused_with_line(text, match):
    with pytest.raises(CurveError, match=match):
        parse_scap(text, "t.scap")


def test_missing_file():
    with pytest.raises(CurveError, match="cannot read"):
        read_scap("/nonexistent/file.scap")


def test_real_sketches_match_an_independent_count(shared_data):
    files = sorted((shared_data / "sketches").glob("*.scap"))
    assert len(files) == 5
    for f in files:
        text = f.read_text()
        sk = read_scap(f)
        # independent: braces, and sample lines = lines of 3 numbers
        assert len(sk.strokes) == text.count("{") == text.count("}")
        samples = [ln for ln in text.splitlines() if re.fullmatch(r"\s*-?[\d.]+\s+-?[\d.]+\s+-?[\d.]+\s*", ln)]
        assert sum(s.xy.shape[0] for s in sk.strokes) == len(samples)
        first = [float(v) for v in samples[0].split()]
        np.testing.assert_array_equal(sk.strokes[0].xy[0], first[:2])
        w, h = (float(v) for v in text.splitlines()[0][1:].split())
        assert (sk.width, sk.height) == (w, h)
        for s in sk.strokes:
            assert np.all(np.isfinite(s.xy)) and np.all((s.pressure >= 0) & (s.pressure <= 1))
