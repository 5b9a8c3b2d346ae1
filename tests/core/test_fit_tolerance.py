"""Fitting and segment smoothing to a tolerance, against brute-force distances.

Every claim is checked independently: the deviation of the returned curve by
dense sampling (exact point-to-segment distances to the samples' polyline,
dense samples of the curve), and "no fewer poles in the family" by fitting
every coarser level here (:func:`fit_stroke` at that level, or
:func:`smooth_segment` at the integer level below) and measuring it the same
way.  The degree-``p`` fit against a dense least-squares solve on the
Cox-de Boor basis.
"""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sketchwb_core.bspline import BSplineCurve, CurveError, bounding_diagonal
from sketchwb_core.fit_tolerance import DEFAULT_TOLERANCE_FRACTION, default_tolerance, fit_to_tolerance
from sketchwb_core.fitting import chord_parameters, finest_well_posed_level, fit_stroke
from sketchwb_core.segment_tolerance import segment_pole_cap, smooth_segment_to_tolerance
from sketchwb_core.splitting import smooth_segment, split_curve
from oracles import cox_de_boor

CURVE_SAMPLES = 20001


def noisy_stroke(N, seed=0, noise=0.01):
    rng = np.random.default_rng(seed)
    s = np.sort(rng.uniform(0, 1, N))
    s[0], s[-1] = 0, 1
    return np.c_[np.cos(5 * s) + 2 * s, np.sin(4 * s)] + rng.normal(0, noise, (N, 2))


def _segment_distances(P, A, B):
    """Distance of each point of ``P`` to the polyline of segments ``A[k] -> B[k]`` (exact)."""
    out = np.full(P.shape[0], np.inf)
    for k0 in range(0, A.shape[0], 64):
        a, d = A[k0:k0 + 64], B[k0:k0 + 64] - A[k0:k0 + 64]
        w = P[:, None, :] - a[None]
        dd = np.maximum(np.einsum("kj,kj->k", d, d), 1e-300)
        s = np.clip(np.einsum("ikj,kj->ik", w, d) / dd, 0.0, 1.0)
        out = np.minimum(out, np.linalg.norm(w - s[..., None] * d[None], axis=2).min(axis=1))
    return out


def _pairwise(P, A, B):
    """Distance of each ``P[i]`` to the segment ``A[i] -> B[i]``."""
    d = B - A
    dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    s = np.clip(np.einsum("ij,ij->i", P - A, d) / dd, 0.0, 1.0)
    return np.linalg.norm(P - A - s[:, None] * d, axis=1)


def to_curve(P, curve, n=CURVE_SAMPLES):
    """Distance of each point of ``P`` to ``curve``: to the nearest of ``n`` dense samples and the
    chords on either side, and the chords' largest sagitta (how far this can be off)."""
    u = np.linspace(*curve.domain, n)
    C = curve(u)
    sag = float(np.linalg.norm(curve(0.5 * (u[1:] + u[:-1])) - 0.5 * (C[1:] + C[:-1]), axis=1).max())
    _, idx = cKDTree(C).query(P)
    lo = np.clip(idx - 1, 0, n - 2)
    d = np.minimum(_pairwise(P, C[lo], C[lo + 1]), _pairwise(P, C[lo + 1], C[np.minimum(lo + 2, n - 1)]))
    return d, 2.0 * sag


def brute_deviation(X, curve):
    """Two-sided distance of ``curve`` from the polyline through ``X`` by brute force: the largest
    distance attained between a curve sample and the polyline (exact point-segment distances) or a
    point of the polyline (each segment subdivided 8 times) and the curve."""
    C = curve(np.linspace(*curve.domain, 6001))
    curve_to_poly = _segment_distances(C, X[:-1], X[1:]).max()
    t = np.linspace(0.0, 1.0, 9)[:-1]
    Q = np.vstack([X[:-1] + s * (X[1:] - X[:-1]) for s in t] + [X[-1:]])
    d, sag = to_curve(Q, curve)
    return float(max(curve_to_poly, d.max())), sag


def check_tolerance_fit(X, tol, degree=3):
    """The fit within ``tol`` (no attained distance above it; the certificate at least every attained
    one), and every coarser level of the family attains a distance above ``tol``."""
    res = fit_to_tolerance(X, tol, degree)
    slack = 1e-9 * bounding_diagonal(X)
    value, sag = brute_deviation(res.fit.points, res.curve)
    assert value <= tol + slack + sag, (value, tol)
    assert value - slack - sag <= res.deviation <= tol
    assert res.n_poles == 2**res.level + degree and res.degree == degree
    for j in range(res.level):
        coarse = fit_stroke(X, level=j, degree=degree)
        v, sag = brute_deviation(coarse.points, coarse.curve)
        assert v - sag > tol, (j, v, tol)
    if res.level > 0:
        assert res.coarser_deviation > tol
    return res


@pytest.mark.parametrize("N, seed, rel", [(200, 0, 0.01), (200, 1, 0.003), (500, 2, 0.02), (60, 3, 0.05)])
def test_tolerance_fit_is_within_and_the_coarser_level_is_not(N, seed, rel):
    X = noisy_stroke(N, seed, noise=0.002)
    tol = rel * bounding_diagonal(X)
    check_tolerance_fit(X, tol)


@pytest.mark.parametrize("degree", [4, 5, 7])
def test_tolerance_fit_of_higher_degree(degree):
    X = noisy_stroke(300, 7, noise=0.001)
    res = check_tolerance_fit(X, 0.01 * bounding_diagonal(X), degree)
    assert res.curve.degree == degree


def test_smooth_curve_needs_few_poles():
    t = np.linspace(0.0, np.pi, 200)
    res = check_tolerance_fit(np.c_[np.cos(t), np.sin(t)], 1e-3)
    assert res.n_poles < fit_stroke(np.c_[np.cos(t), np.sin(t)]).curve.n_poles


def test_unreachable_tolerance_names_the_best():
    X = noisy_stroke(100, 4, noise=0.05)
    with pytest.raises(CurveError, match=r"no fit of degree 3 up to level 5 .* the best is level \d+"):
        fit_to_tolerance(X, 1e-6)


@pytest.mark.parametrize("tol", [0, -1, float("nan"), float("inf"), "a"])
def test_bad_tolerance(tol):
    with pytest.raises(CurveError, match="tolerance"):
        fit_to_tolerance(noisy_stroke(50), tol)


@pytest.mark.parametrize("degree", [2, 8, 3.5])
def test_bad_degree(degree):
    with pytest.raises(CurveError, match="degree"):
        fit_stroke(noisy_stroke(50), degree=degree)


def test_default_tolerance_is_a_fraction_of_the_diagonal():
    X = noisy_stroke(80)
    diag = np.linalg.norm(X.max(axis=0) - X.min(axis=0))
    assert default_tolerance(X) == pytest.approx(DEFAULT_TOLERANCE_FRACTION * diag, rel=1e-12)
    with pytest.raises(CurveError, match="equal"):
        default_tolerance([[1, 1], [1, 1]])


@pytest.mark.parametrize("p, j", [(4, 2), (5, 3), (7, 1)])
def test_degree_p_fit_is_the_least_squares_solution(p, j):
    X = noisy_stroke(150, seed=p)
    fit = fit_stroke(X, level=j, degree=p)
    assert not fit.regularised and fit.curve.degree == p and fit.curve.n_poles == 2**j + p
    u = chord_parameters(X)
    t = np.r_[np.zeros(p), np.linspace(0, 1, 2**j + 1), np.ones(p)]
    B = cox_de_boor(t, p, u)
    c = np.zeros((B.shape[1], 2))
    c[0], c[-1] = X[0], X[-1]
    rhs = X - np.outer(B[:, 0], c[0]) - np.outer(B[:, -1], c[-1])
    c[1:-1] = np.linalg.lstsq(B[:, 1:-1], rhs, rcond=None)[0]
    assert np.abs(fit.curve.poles - c).max() < 1e-8


@pytest.mark.parametrize("p", [4, 6])
def test_degree_p_fit_of_a_straight_stroke_is_straight(p):
    s = np.sort(np.random.default_rng(p).uniform(0, 1, 40))
    X = np.c_[s, 2 * s - 1] * 3.0
    fit = fit_stroke(X, level=1, degree=p)
    u = np.linspace(0, 1, 501)
    C = fit.curve(u)
    assert np.abs(C[:, 1] - (2 * C[:, 0] - 3.0)).max() < 1e-12 and fit.max_residual < 1e-12


def test_finest_well_posed_level_by_degree():
    for p in range(3, 8):
        for n in (p + 1, 20, 64, 1000):
            j = finest_well_posed_level(n, p)
            assert 2**j + p <= n and 2 * 2**j <= n
            assert 2 ** (j + 1) + p > n or 2 * 2 ** (j + 1) > n


def test_dollar_strokes_at_the_default_tolerance(shared_data):
    lines = (shared_data / "strokes" / "dollar1-s02-s05.jsonl").read_text().splitlines()
    rng = np.random.default_rng(5)
    for k in rng.choice(len(lines), 8, replace=False):
        X = np.array(json.loads(lines[k])["points"], float)[:, :2]
        check_tolerance_fit(X, default_tolerance(X))


# ------------------------------------------------------------- segment smoothing
def chain(level=5, cuts=(0.4, 0.7)):
    t = np.linspace(0.0, 1.0, 300)
    stroke = fit_stroke(np.c_[t, np.abs(np.sin(3 * t))], level=level).curve
    return split_curve(stroke, list(cuts))


def curve_hausdorff(a, b):
    """Brute-force two-sided distance of two curves: the largest distance attained from 4001
    samples of each to the other (:func:`to_curve`)."""
    A, B = a(np.linspace(*a.domain, 4001)), b(np.linspace(*b.domain, 4001))
    (da, sa), (db, sb) = to_curve(A, b), to_curve(B, a)
    return float(max(da.max(), db.max())), max(sa, sb)


@pytest.mark.parametrize("tol, cont", [(0.05, "C0"), (0.01, "C1"), (0.002, "C0"), (0.002, "C1")])
def test_segment_to_tolerance_within_and_coarser_out(tol, cont):
    segs = chain()
    out = smooth_segment_to_tolerance(segs, 1, tol, cont)
    new, old = out.segment, segs[1]
    assert not out.kept and out.n_poles == new.n_poles <= old.n_poles
    v, sag = curve_hausdorff(new, old)
    assert v <= tol + sag + 1e-12 and v - sag - 1e-12 <= out.deviation <= tol
    j = int(np.ceil(out.level))
    assert new.n_poles == 2**j + 3
    for k in range(j):   # every integer level with fewer poles is out (computed here from the chain)
        coarse = smooth_segment(segs, 1, k, cont).segments[1]
        vk, sag = curve_hausdorff(coarse, old)
        assert vk - sag > tol, (k, vk, tol)
    # joins: C0 the neighbours' end points exactly, C1 also their derivatives
    assert np.array_equal(new.poles[0], segs[0].poles[-1]) and np.array_equal(new.poles[-1], segs[2].poles[0])
    if cont == "C1":
        a, b = new.domain
        assert np.allclose(new(a, 1), segs[0](a, 1), atol=1e-9) and np.allclose(new(b, 1), segs[2](b, 1), atol=1e-9)
    assert out.segments[0] is segs[0] and out.segments[2] is segs[2]


def test_segment_never_gets_more_poles_than_it_has():
    # a 7-pole segment: only levels 0..2 (4, 5, 7 poles) are searched
    src = BSplineCurve(3, [0, 0, 0, 0, 0.1, 0.5, 0.6, 1, 1, 1, 1],
                       [[0, 0], [1, 2], [2, -1], [3, 3], [4, 0], [5, 2], [6, 0]])
    segs = [src]
    out = smooth_segment_to_tolerance(segs, 0, 0.05 * bounding_diagonal(src.poles), "C1")
    assert out.n_poles <= 7 and out.cap_level == segment_pole_cap(7) == 2
    tight = smooth_segment_to_tolerance(segs, 0, 1e-9, "C1")
    assert tight.kept and tight.segment is src and tight.deviation == 0.0 and tight.n_poles == 7
    more = smooth_segment_to_tolerance(segs, 0, 1e-3, "C1", allow_more_poles=True)
    v, sag = curve_hausdorff(more.segment, src)
    assert v <= 1e-3 + sag and more.n_poles > 7


def test_segment_tolerance_bad_input():
    segs = chain()
    with pytest.raises(CurveError, match="tolerance"):
        smooth_segment_to_tolerance(segs, 1, 0.0)
    with pytest.raises(CurveError, match="C0 or C1"):
        smooth_segment_to_tolerance(segs, 1, 0.01, "C2")
    with pytest.raises(CurveError, match="segment index"):
        smooth_segment_to_tolerance(segs, 5, 0.01)


@pytest.mark.parametrize("name", ["sketchwb_core.fit_tolerance", "sketchwb_core.segment_tolerance"])
def test_docstring_examples_run(name):
    import doctest
    import importlib

    module = importlib.import_module(name)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    out = []
    for test in doctest.DocTestFinder().find(module, module.__name__):
        runner.run(test, out=out.append)
    failed, attempted = runner.summarize(verbose=False)
    assert failed == 0 and attempted > 0, "".join(out)
