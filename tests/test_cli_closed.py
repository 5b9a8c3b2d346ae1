"""Closed curves on the command line: ``fit --closed`` and ``smooth --tol`` of a closed curve are periodic, C2 at the
seam, within the tolerance; ``smooth --open`` keeps ends at the seam."""

import json

import numpy as np
import pytest
from scipy.interpolate import BSpline
from scipy.spatial import cKDTree

from freecad_sketchwb.cli import main


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def ellipse_csv(path, n=300, noise=0.004, start=0.7):
    a = start + 2 * np.pi * np.arange(n) / n
    X = np.c_[3 * np.cos(a), 2 * np.sin(a)] + np.random.default_rng(5).normal(0.0, noise, (n, 2))
    np.savetxt(path, X, delimiter=",", header="x,y", comments="")
    return X


def test_closed_fit_is_c2_at_the_seam_and_within_the_tolerance(tmp_path, capsys):
    X = ellipse_csv(tmp_path / "e.csv")
    out = tmp_path / "c.json"
    code, text, _ = run(capsys, "fit", tmp_path / "e.csv", "--closed", "--tol", "0.02", "-o", out, "--json")
    assert code == 0
    d = json.loads(text)
    c = json.loads(out.read_text())
    spline = BSpline(np.array(c["knots"]), np.array(c["poles"]), c["degree"])
    a, b = c["knots"][0], c["knots"][-1]
    for nu in range(3):  # the two ends of the clamped form are the two sides of the seam
        left, right = spline(b, nu), spline(a, nu)
        assert np.allclose(left, right, rtol=1e-9, atol=1e-9 * np.abs(right).max()), nu
    assert d["closed"] and d["poles"] == len(c["poles"]) - 3 and d["poles"] % 4 == 0
    # every sample within the tolerance of the curve (dense samples, brute force)
    S = spline(np.linspace(a, b, 40001))
    dist, _ = cKDTree(S).query(X)
    assert dist.max() <= 0.02 + 1e-4
    # a coarser periodic level (half the poles) misses it: fewest poles
    if d["level"] > 0:
        code, text, _ = run(capsys, "fit", tmp_path / "e.csv", "--closed", "--level", d["level"] - 1,
                            "-o", tmp_path / "k.json", "--json")
        assert code == 0 and json.loads(text)["max_residual"] > 0.02


@pytest.mark.parametrize("extra, words", [(["--degree", "4"], "periodic cubic"), (["--filter"], "tremor filter")])
def test_closed_fit_refuses_what_it_cannot_do(tmp_path, capsys, extra, words):
    ellipse_csv(tmp_path / "e.csv")
    code, _, err = run(capsys, "fit", tmp_path / "e.csv", "--closed", *extra, "-o", tmp_path / "c.json")
    assert code == 2 and words in err and not (tmp_path / "c.json").exists()


def closed_curve_json(path, wiggle=0.05):
    """A closed clamped cubic: 24 poles on an ellipse with a wiggle, its seam C2 (a periodic curve opened)."""
    from sketchwb_core.periodic import PeriodicCurve

    a = 2 * np.pi * np.arange(24) / 24
    c = PeriodicCurve(np.c_[3 * np.cos(a) + wiggle * np.cos(7 * a), 2 * np.sin(a)]).to_clamped()
    path.write_text(json.dumps(c.to_dict()))
    return c


def _dense(c, n=20001):
    spline = BSpline(np.array(c["knots"]), np.array(c["poles"]), c["degree"])
    return spline, spline(np.linspace(c["knots"][0], c["knots"][-1], n))


def test_smoothing_a_closed_curve_to_a_tolerance_is_periodic(tmp_path, capsys):
    src = closed_curve_json(tmp_path / "c.json")
    code, text, _ = run(capsys, "smooth", tmp_path / "c.json", "--tol", "0.08", "-o", tmp_path / "s.json", "--json")
    assert code == 0
    d = json.loads(text)
    assert d["periodic"] and d["continuity"] == "periodic C2" and d["poles_out"] < src.n_poles
    c = json.loads((tmp_path / "s.json").read_text())
    spline, S = _dense(c)
    a, b = c["knots"][0], c["knots"][-1]
    for nu in range(3):  # C2 across the seam
        assert np.allclose(spline(b, nu), spline(a, nu), rtol=1e-9, atol=1e-9 * np.abs(spline(a, nu)).max())
    R = src.sample(20001)
    two_sided = max(cKDTree(S).query(R)[0].max(), cKDTree(R).query(S)[0].max())
    assert two_sided <= 0.08 * (1 + 1e-3) and abs(two_sided - d["max_deviation"]) <= 2e-3
    # with ends at the seam instead: the end points stay, the seam keeps the source's point only
    code, text, _ = run(capsys, "smooth", tmp_path / "c.json", "--tol", "0.08", "--open", "-o", tmp_path / "o.json",
                        "--json")
    d2 = json.loads(text)
    assert code == 0 and "periodic" not in d2 and d2["continuity"] == "C0"
    o = json.loads((tmp_path / "o.json").read_text())
    assert np.allclose(o["poles"][0], src.poles[0]) and np.allclose(o["poles"][-1], src.poles[-1])


def test_a_closed_curve_with_a_corner_at_its_seam_keeps_its_ends(tmp_path, capsys):
    # a closed quadratic polygon-like curve whose seam is a corner of 90 degrees
    P = [[0, 0], [2, 0], [4, 0], [4, 2], [4, 4], [2, 4], [0, 4], [0, 2], [0, 0]]
    knots = [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4]
    (tmp_path / "sq.json").write_text(json.dumps({"degree": 2, "knots": knots, "poles": P}))
    code, text, _ = run(capsys, "smooth", tmp_path / "sq.json", "--tol", "0.3", "--allow-more-poles", "-o",
                        tmp_path / "s.json", "--json")
    d = json.loads(text)
    assert code == 0 and "periodic" not in d and d["continuity"] == "C0"
