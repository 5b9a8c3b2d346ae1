"""``sketchwb remove-knots``: the JSON summary, the output file, errors."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sketchwb_core.bspline import BSplineCurve
from sketchwb_core.knot_insertion import insert_knot
from sketchwb_core.points_io import read_curve
from freecad_sketchwb.cli import main


def make_curve(seed=0, n=18, a=-3.0, b=7.5):
    rng = np.random.default_rng(seed)
    t = np.r_[[a] * 4, np.sort(rng.uniform(a, b, n - 4)), [b] * 4]
    s = np.linspace(0, 1, n)
    return BSplineCurve(3, t, np.c_[10 * np.cos(2 * s), 10 * np.sin(3 * s)] + 0.01 * rng.normal(size=(n, 2)))


def brute_hausdorff(a, b, n=4001, fine=80001):
    out = 0.0
    for c, o in ((a, b), (b, a)):
        P = c(np.linspace(*c.domain, n))
        Y = o(np.linspace(*o.domain, fine))
        d, _ = cKDTree(Y).query(P)
        out = max(out, float(d.max()))
    return out  # nearest fine sample: within |C'| h / 2 ~ 1e-4 above the true distance


def test_tolerance_run_writes_a_curve_within_tolerance(tmp_path, capsys):
    c = make_curve()
    (tmp_path / "c.json").write_text(c.to_json())
    out = tmp_path / "o.json"
    assert main(["remove-knots", str(tmp_path / "c.json"), "--tol", "0.05", "-o", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    assert {"poles_before", "poles_after", "max_deviation", "method"} <= set(s)
    r = read_curve(out)
    assert s["poles_before"] == c.n_poles and s["poles_after"] == r.n_poles < c.n_poles
    assert r.domain == c.domain
    assert s["max_deviation"] <= 0.05
    brute = brute_hausdorff(c, r)
    # brute is at most ~1e-4 above the truth (nearest fine sample), and below it by
    # what its 4001 samples miss at the peak (about f'' h^2 / 8, h = 2.6e-3: ~1e-6)
    assert brute - 2e-4 <= s["max_deviation"] <= brute + 1e-6
    assert s["method"] in ("standard", "lsq", "optimal", "lsq+moved", "standard+moved", "optimal+moved")


def test_count_run_and_continuity(tmp_path, capsys):
    c = insert_knot(make_curve(1), 1.234)
    (tmp_path / "c.json").write_text(c.to_json())
    out = tmp_path / "o.json"
    assert main(["remove-knots", str(tmp_path / "c.json"), "--count", "1", "--continuity", "C1",
                 "--method", "standard", "-o", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    r = read_curve(out)
    # the inserted knot is the one taken, exactly
    assert s["poles_after"] == c.n_poles - 1 and s["max_deviation"] < 1e-10 and s["method"] == "standard"
    assert 1.234 not in r.knots
    assert main(["remove-knots", str(tmp_path / "c.json"), "--count", "3", "-o", str(out)]) == 0
    line = capsys.readouterr().out
    assert "poles" in line and read_curve(out).n_poles == c.n_poles - 3


@pytest.mark.parametrize(
    "args, match",
    [
        (["--count", "1", "--tol", "1"], "not allowed with"),
        ([], "one of the arguments --count --tol is required"),
        (["--count", "-2"], "--count must be >= 0"),
        (["--tol", "abc"], "--tol takes a number"),
        (["--tol", "0"], "--tol must be a positive"),
        (["--count", "99"], "interior knot copies"),
        (["--count", "1", "--method", "fastest"], "method must be one of"),
        (["--count", "1", "--continuity", "C3"], "continuity must be C0 or C1"),
    ],
)
def test_bad_arguments(tmp_path, capsys, args, match):
    (tmp_path / "c.json").write_text(make_curve().to_json())
    out = tmp_path / "o.json"
    try:
        code = main(["remove-knots", str(tmp_path / "c.json"), *args, "-o", str(out)])
    except SystemExit as err:  # argparse's own errors
        code = err.code
    assert code == 2
    assert match in capsys.readouterr().err
    assert not out.exists()


def test_missing_file(tmp_path, capsys):
    assert main(["remove-knots", str(tmp_path / "none.json"), "--count", "1", "-o", str(tmp_path / "o.json")]) == 2
    assert "no such file" in capsys.readouterr().err
