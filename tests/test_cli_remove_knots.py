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


def rational_curve():
    """A valid NURBS one of whose Tiller removals would make a weight zero."""
    t = [0, 0, 0, 0, 0.25, 0.5, 0.75, 1, 1, 1, 1]
    P = [[3, 3], [-3, -2], [-2, -2], [1, -1], [0, -2], [3, 1], [1, -3]]
    return BSplineCurve(3, t, P, [0.25, 2, 0.5, 2, 2, 0.25, 0.5])


def test_rational_curve_loses_two_knots(tmp_path, capsys):
    c = rational_curve()
    (tmp_path / "c.json").write_text(c.to_json())
    out = tmp_path / "o.json"
    assert main(["remove-knots", str(tmp_path / "c.json"), "--count", "2", "-o", str(out), "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    r = read_curve(out)
    assert r.n_poles == s["poles_after"] == c.n_poles - 2 and np.all(r.weights > 0)
    assert np.all(np.isfinite(r(np.linspace(0, 1, 10001))))
    assert s["max_deviation"] >= brute_hausdorff(c, r) - 1e-3


@pytest.mark.parametrize(
    "value, match",
    [("0", "finite number of seconds > 0"), ("-1", "finite number of seconds > 0"),
     ("nan", "finite number of seconds > 0"), ("inf", "finite number of seconds > 0"),
     ("soon", "takes a number of seconds")],
)
def test_max_seconds_range_is_checked(tmp_path, capsys, value, match):
    (tmp_path / "c.json").write_text(make_curve().to_json())
    out = tmp_path / "o.json"
    with pytest.raises(SystemExit) as err:
        main(["remove-knots", str(tmp_path / "c.json"), "--count", "1", "--max-seconds", value, "-o", str(out)])
    assert err.value.code == 2 and match in capsys.readouterr().err
    assert not out.exists()


def test_time_budget_writes_the_best_curve_so_far(tmp_path, capsys):
    import re

    c = make_curve(2, n=300)
    (tmp_path / "c.json").write_text(c.to_json())
    out = tmp_path / "o.json"
    code = main(["remove-knots", str(tmp_path / "c.json"), "--count", "50", "--max-seconds", "0.001",
                 "-o", str(out), "--json"])
    cap = capsys.readouterr()
    assert code == 0
    s = json.loads(cap.out)
    m = re.fullmatch(r"time budget of 0.001 s reached after (\d+) of 50 removals", s["stopped"])
    assert m, s["stopped"]
    r = read_curve(out)
    assert r.n_poles == s["poles_after"] == c.n_poles - int(m.group(1))
    assert "sketchwb: warning: knot removal: time budget of 0.001 s" in cap.err
    assert s["max_deviation"] >= brute_hausdorff(c, r) - 2e-4


def test_progress_goes_to_standard_error(tmp_path, capsys):
    (tmp_path / "c.json").write_text(make_curve().to_json())
    out = tmp_path / "o.json"
    assert main(["remove-knots", str(tmp_path / "c.json"), "--count", "3", "--method", "standard", "--progress",
                 "-o", str(out), "--json"]) == 0
    cap = capsys.readouterr()
    assert json.loads(cap.out)["stopped"] is None
    assert "sketchwb remove-knots: 3/3 knots removed" in cap.err


def test_help_documents_the_budget(capsys):
    with pytest.raises(SystemExit):
        main(["remove-knots", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--max-seconds S" in text and "default 120" in text and "--progress" in text


def test_rebuild_to_tolerance(tmp_path, capsys):
    c = make_curve(3, n=30)
    (tmp_path / "c.json").write_text(c.to_json())
    out = tmp_path / "o.json"
    tol = 0.05
    for degree, want, cont in (("4", 4, "C0"), ("keep", 3, "C1")):
        assert main(["remove-knots", str(tmp_path / "c.json"), "--tol", str(tol), "--method", "rebuild",
                     "--degree", degree, "--continuity", cont, "-o", str(out), "--json"]) == 0
        s = json.loads(capsys.readouterr().out)
        r = read_curve(out)
        assert s["method"] == "rebuild" and s["degree"] == r.degree == want and s["stopped"] is None
        assert s["poles_before"] == c.n_poles and s["poles_after"] == r.n_poles < c.n_poles
        assert r.domain == c.domain and s["parametrization"] in ("arclength", "source")
        np.testing.assert_allclose(r(np.array(c.domain)), c(np.array(c.domain)), atol=1e-12)
        if cont == "C1":
            for u in c.domain:
                d0, d1 = c(u, 1), r(u, 1)
                assert np.linalg.norm(d0 / np.linalg.norm(d0) - d1 / np.linalg.norm(d1)) < 1e-9
        # interior knots on equal spans
        inner = np.unique(r.knots)
        np.testing.assert_allclose(np.diff(inner), np.diff(inner)[0], rtol=1e-9)
        brute = brute_hausdorff(c, r)
        assert brute - 2e-4 <= s["max_deviation"] <= tol
        # one pole fewer misses the tolerance, unless the result already has the fewest the degree allows
        assert (s["fewer_deviation"] is None and r.n_poles == r.degree + 1) or s["fewer_deviation"] > tol


def test_rebuild_text_line_and_more_poles(tmp_path, capsys):
    P = [[0, 0], [1, 3], [2, -3], [3, 3], [4, -3], [5, 3], [6, -3], [7, 0]]
    c = BSplineCurve(7, [0] * 8 + [1] * 8, P)
    (tmp_path / "c.json").write_text(c.to_json())
    out = tmp_path / "o.json"
    assert main(["remove-knots", str(tmp_path / "c.json"), "--tol", "1e-3", "--method", "rebuild",
                 "-o", str(out)]) == 2
    assert "allow more poles" in capsys.readouterr().err and not out.exists()
    assert main(["remove-knots", str(tmp_path / "c.json"), "--tol", "1e-3", "--method", "rebuild",
                 "--allow-more-poles", "-o", str(out)]) == 0
    line = capsys.readouterr().out
    r = read_curve(out)
    assert line.startswith("rebuilt at degree 3 (8 -> ") and r.n_poles > 8 and r.degree == 3
    assert brute_hausdorff(c, r) <= 1e-3 + 2e-4


@pytest.mark.parametrize(
    "args, match",
    [
        (["--count", "1", "--method", "rebuild"], "--method rebuild takes --tol T, not --count"),
        (["--tol", "0.1", "--method", "rebuild", "--degree", "9"], "degree must be one of 3, 4, 5, 6, 7 or 'keep'"),
        (["--tol", "0.1", "--method", "rebuild", "--degree", "x"], "--degree takes 3 to 7 or keep"),
        (["--tol", "0.1", "--degree", "4"], "apply to --method rebuild only"),
        (["--tol", "0.1", "--allow-more-poles"], "apply to --method rebuild only"),
        (["--tol", "0.1", "--method", "rebuild", "--continuity", "G1"], "continuity must be C0 or C1"),
    ],
)
def test_rebuild_bad_arguments(tmp_path, capsys, args, match):
    (tmp_path / "c.json").write_text(make_curve().to_json())
    out = tmp_path / "o.json"
    try:
        code = main(["remove-knots", str(tmp_path / "c.json"), *args, "-o", str(out)])
    except SystemExit as err:
        code = err.code
    assert code == 2
    err = capsys.readouterr().err
    assert match in err.strip().splitlines()[-1]
    assert not out.exists()
