"""``sketchwb smooth``: tolerance mode, geometric continuity, matched ends, bad combinations.

Oracles: a brute-force two-sided distance on dense samples, scipy's BSpline
for the end derivatives, the closed-form tangent and curvature of a circle.
"""

import json

import numpy as np
import pytest
from scipy.interpolate import BSpline
from scipy.spatial import cKDTree

from sketchwb_core.bspline import BSplineCurve, clamped_knots
from sketchwb_core.points_io import read_curve
from freecad_sketchwb.cli import main


def wavy(n=40, seed=0, start=(0.0, 0.0)):
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, n)
    P = np.array(start) + np.c_[4 * s, np.sin(5 * s) + 0.03 * np.sin(40 * s)] + 0.01 * rng.normal(size=(n, 2))
    P[0] = start
    t = clamped_knots(np.r_[0.0, np.sort(rng.uniform(0, 1, n - 4)), 1.0], 3)
    return BSplineCurve(3, t, P)


def brute_hausdorff(a, b, n=40001):
    A, B = a(np.linspace(*a.domain, n)), b(np.linspace(*b.domain, n))
    return max(cKDTree(B).query(A)[0].max(), cKDTree(A).query(B)[0].max())


def geometry(c, u):
    spl = BSpline(np.array(c.knots, dtype=float), np.array(c.poles, dtype=float), c.degree)
    p, d1, d2 = spl(u), spl(u, 1), spl(u, 2)
    T = d1 / np.linalg.norm(d1)
    return p, T, (d2 - (d2 @ T) * T) / (d1 @ d1)


def run(tmp_path, capsys, *args):
    code = main(["smooth", *map(str, args), "-o", str(tmp_path / "out.json"), "--json"])
    out = capsys.readouterr()
    return code, (json.loads(out.out) if code == 0 else out.err)


def test_tolerance_mode_gives_the_fewest_poles_within_the_tolerance(tmp_path, capsys):
    c = wavy()
    (tmp_path / "c.json").write_text(c.to_json())
    tol = 0.05
    code, s = run(tmp_path, capsys, tmp_path / "c.json", "--tol", tol)
    assert code == 0
    out = read_curve(tmp_path / "out.json")
    assert s["mode"] == "tolerance" and s["continuity"] == "C0" and s["tolerance"] == tol
    assert s["poles_out"] == out.n_poles <= c.n_poles
    d = brute_hausdorff(out, c)
    assert d <= tol * (1 + 1e-6) and abs(s["max_deviation"] - d) <= 2e-3 * d + 1e-9
    # the next coarser integer level (fewer poles) is out of the tolerance
    k = int(np.ceil(s["level"]))
    assert out.n_poles == 2**k + 3 and k >= 1
    assert main(["smooth", str(tmp_path / "c.json"), "--level", str(k - 1), "--continuity", "C0",
                 "-o", str(tmp_path / "coarse.json")]) == 0
    capsys.readouterr()
    assert brute_hausdorff(read_curve(tmp_path / "coarse.json"), c) > tol


def test_g2_ends_keep_tangent_and_curvature(tmp_path, capsys):
    c = wavy(seed=2)
    (tmp_path / "c.json").write_text(c.to_json())
    code, s = run(tmp_path, capsys, tmp_path / "c.json", "--tol", 0.05, "--continuity", "g2")
    assert code == 0 and s["continuity"] == "G2"
    out = read_curve(tmp_path / "out.json")
    for u in (0.0, 1.0):
        p0, T0, K0 = geometry(c, u)
        p1, T1, K1 = geometry(out, u)
        assert np.linalg.norm(p1 - p0) < 1e-12 and np.linalg.norm(T1 - T0) < 1e-9
        assert np.linalg.norm(K1 - K0) <= 1e-9 * max(1.0, np.linalg.norm(K0))


def test_match_takes_the_neighbours_end(tmp_path, capsys):
    R, ang = 2.0, np.pi / 3
    h = ang / 2
    arc = BSplineCurve(2, [0, 0, 0, 1, 1, 1],
                       [[R, 0], [R * np.cos(h) / np.cos(h), R * np.sin(h) / np.cos(h)], [R * np.cos(ang), R * np.sin(ang)]],
                       [1, np.cos(h), 1])
    end = np.array([R * np.cos(ang), R * np.sin(ang)])
    c = wavy(seed=3, start=tuple(end))
    (tmp_path / "c.json").write_text(c.to_json())
    (tmp_path / "arc.json").write_text(arc.to_json())
    code, s = run(tmp_path, capsys, tmp_path / "c.json", "--level", 3.5, "--continuity", "G2",
                  "--match", tmp_path / "arc.json")
    assert code == 0 and s["matched"] == ["start"] and s["mode"] == "level"
    out = read_curve(tmp_path / "out.json")
    p, T, K = geometry(out, 0.0)
    assert np.linalg.norm(p - end) < 1e-12
    assert np.linalg.norm(T - np.array([-np.sin(ang), np.cos(ang)])) < 1e-9  # the circle's tangent there
    assert np.linalg.norm(K - (-end / R**2)) < 1e-9  # curvature 1/R towards the centre


@pytest.mark.parametrize(
    "extra, message",
    [
        ([], "exactly one of --level L and --tol T"),
        (["--level", "2", "--tol", "0.1"], "exactly one of --level L and --tol T (not both)"),
        (["--tol", "0"], "--tol must be a positive distance"),
        (["--tol", "-1"], "--tol must be a positive distance"),
        (["--tol", "0.1", "--continuity", "none"], "keeps the end points"),
        (["--level", "2", "--continuity", "G3"], "continuity must be one of none, C0, C1, C2, G1, G2"),
        (["--level", "2", "--match", "{c}"], "--match needs end conditions"),
        (["--level", "2", "--continuity", "G1", "--match", "{far}"], "does not meet"),
        (["--level", "2", "--continuity", "G1"] + ["--match", "{c}"] * 3, "at most twice"),
    ],
)
def test_bad_combinations_are_one_line_errors(tmp_path, capsys, extra, message):
    c = wavy()
    (tmp_path / "c.json").write_text(c.to_json())
    far = BSplineCurve(1, [0, 0, 1, 1], [[100, 100], [101, 100]])
    (tmp_path / "far.json").write_text(far.to_json())
    args = [a.format(c=tmp_path / "c.json", far=tmp_path / "far.json") for a in extra]
    code, err = run(tmp_path, capsys, tmp_path / "c.json", *args)
    assert code == 2 and message in err and err.count("\n") == 1
    assert not (tmp_path / "out.json").exists()
