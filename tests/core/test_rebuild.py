"""Rebuild to a tolerance, against brute-force distances and independent refits."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.interpolate import BSpline
from scipy.spatial import cKDTree

from sketchwb_core.bspline import BSplineCurve, CurveError
from sketchwb_core.rebuild import MAX_POLES, RebuildResult, foot_parameters, rebuild_refit, rebuild_to_tolerance


# ------------------------------------------------------------------ oracles
def _one_sided(a: BSplineCurve, b: BSplineCurve, m: int = 20000, rounds: int = 60) -> float:
    """max over dense points of ``a`` of the distance to ``b``.

    Each point's nearest dense sample of ``b`` (a k-d tree), then a golden-section search of the
    distance over the parameters of the two sample gaps beside it, for all points at once.
    """
    ua = np.linspace(*a.domain, m)
    ub = np.linspace(*b.domain, 4 * m)
    Pa = a(ua)
    _, idx = cKDTree(b(ub)).query(Pa)
    lo, hi = ub[np.maximum(idx - 1, 0)], ub[np.minimum(idx + 1, ub.size - 1)]
    g = (math.sqrt(5) - 1) / 2

    def f(u):
        return np.linalg.norm(b(u) - Pa, axis=1)

    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(rounds):
        left = f1 < f2
        hi = np.where(left, x2, hi)
        lo = np.where(left, lo, x1)
        x1n, x2n = hi - g * (hi - lo), lo + g * (hi - lo)
        x1, x2 = x1n, x2n
        f1, f2 = f(x1), f(x2)
    return float(np.minimum(f1, f2).max())


def brute_hausdorff(a: BSplineCurve, b: BSplineCurve) -> float:
    return max(_one_sided(a, b), _one_sided(b, a))


class ByArc:
    """``C(u(s))``, ``s`` proportional to arc length on C's domain: ``u(s)`` by inverting the
    chord lengths of 200001 samples (np.interp); the end derivatives unit tangent * L / (b - a)."""

    def __init__(self, c: BSplineCurve):
        self.c = c
        self.a, self.b = c.domain
        u = np.linspace(self.a, self.b, 200001)
        L = np.r_[0, np.cumsum(np.linalg.norm(np.diff(c(u), axis=0), axis=1))]
        self.u, self.s, self.length = u, self.a + (self.b - self.a) * L / L[-1], L[-1]

    def __call__(self, s, nu=0):
        u = np.interp(s, self.s, self.u)
        if nu == 0:
            return self.c(u)
        d = self.c(u, 1)
        return d / np.linalg.norm(d, axis=-1, keepdims=True) * self.length / (self.b - self.a)


def independent_l2(src, n: int, p: int, r: int, by_arc: bool = False) -> BSplineCurve:
    """The constrained continuous L2 refit on uniform knots, by weighted dense least squares.

    The integral by 16 Gauss-Legendre nodes a span of both knot vectors (and 400 equal pieces)
    merged, solved by numpy's lstsq with the end poles fixed: no code of the library but the
    curves' evaluation.  ``by_arc``: of the source by arc length (:class:`ByArc`).
    """
    a, b = src.domain
    f = ByArc(src) if by_arc else src
    t = np.r_[[a] * (p + 1), np.linspace(a, b, n - p + 1)[1:-1], [b] * (p + 1)]
    br = np.unique(np.r_[t, src.knots, np.linspace(a, b, 401)])
    g, gw = np.polynomial.legendre.leggauss(16)
    x = ((br[:-1, None] + br[1:, None]) / 2 + np.diff(br)[:, None] / 2 * g[None, :]).ravel()
    sw = np.sqrt((np.diff(br)[:, None] / 2 * gw[None, :]).ravel())[:, None]
    A = BSpline.design_matrix(x, t, p).toarray()
    Y = f(x)
    P = np.zeros((n, Y.shape[1]))
    P[0], P[-1] = src(a), src(b)
    if r == 1:
        P[1] = P[0] + f(a, 1) * (t[p + 1] - t[1]) / p
        P[-2] = P[-1] - f(b, 1) * (t[n + p - 1] - t[n - 1]) / p
    fixed = [0, n - 1] if r == 0 else [0, 1, n - 2, n - 1]
    free = [j for j in range(n) if j not in fixed]
    rhs = Y - A[:, fixed] @ P[fixed]
    P[free] = np.linalg.lstsq(sw * A[:, free], sw * rhs, rcond=None)[0]
    return BSplineCurve(p, t, P)


# ------------------------------------------------------------------ sources
def wave_2d() -> BSplineCurve:
    s = np.linspace(0, 1, 40)
    t = np.r_[[0.0] * 4, np.linspace(0, 1, 38)[1:-1], [1.0] * 4]
    return BSplineCurve(3, t, np.c_[4 * s, np.sin(3 * s) + 0.2 * np.sin(11 * s)])


def helix_3d() -> BSplineCurve:
    s = np.linspace(0, 2 * np.pi, 30)
    t = np.r_[[0.0] * 6, np.sort(np.r_[np.linspace(0, 1, 24)[1:-1], 0.33, 0.71]), [1.0] * 6]
    P = np.c_[np.cos(s), np.sin(s), 0.3 * s]
    return BSplineCurve(5, t, P)


def rational_circle(radius: float = 2.0) -> BSplineCurve:
    w = math.sqrt(0.5)
    P = radius * np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
    W = [1, w, 1, w, 1, w, 1, w, 1]
    t = [0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1]
    return BSplineCurve(2, t, P, W)


def _diag(c: BSplineCurve) -> float:
    X = c(np.linspace(*c.domain, 2001))
    return float(np.linalg.norm(X.max(axis=0) - X.min(axis=0)))


# ------------------------------------------------------------------ tests
@pytest.mark.parametrize("make, degree, continuity, how", [
    (wave_2d, 3, "C0", "source"), (wave_2d, 5, "C1", "arclength"), (wave_2d, "keep", "C0", "arclength"),
    (wave_2d, 4, "C1", "source"),
    (helix_3d, 3, "C1", "source"), (helix_3d, 7, "C0", "arclength:1e-5"), (helix_3d, "keep", "C1", "arclength"),
    (helix_3d, 3, "C0", "source"),
])
def test_within_tol_and_fewer_fails(make, degree, continuity, how):
    how, _, rel = (how + ":1e-3").partition(":")
    src = make()
    tol = float(rel.split(":")[0]) * _diag(src)
    res = rebuild_to_tolerance(src, tol, degree=degree, continuity=continuity, allow_more_poles=True,
                               parametrization=how)
    assert res.parametrization == how
    assert isinstance(res, RebuildResult)
    p = src.degree if degree == "keep" else degree
    c = res.curve
    assert c.degree == res.degree == p and c.n_poles == res.n_poles and not c.is_rational
    assert c.dim == src.dim and c.domain == src.domain
    # uniform knots
    a, b = src.domain
    np.testing.assert_allclose(c.knots, np.r_[[a] * (p + 1), np.linspace(a, b, res.n_poles - p + 1)[1:-1],
                                              [b] * (p + 1)], atol=1e-14)
    # certified and brute force agree, and the result is within tol
    brute = brute_hausdorff(src, c)
    assert brute <= res.deviation * (1 + 1e-6) + 1e-12
    assert brute >= res.deviation * (1 - 1e-3)
    assert res.deviation <= tol
    # end conditions kept exactly
    for u in (a, b):
        np.testing.assert_allclose(c(u), src(u), rtol=0, atol=1e-12 * _diag(src))
        if continuity == "C1":
            want = src(u, 1) if how == "source" else ByArc(src)(u, 1)
            np.testing.assert_allclose(c(u, 1), want, rtol=1e-6, atol=1e-6 * np.abs(want).max())
    # one pole fewer fails: the search's own measure, and an independent L2 refit measured by brute force
    r = 0 if continuity == "C0" else 1
    n = res.n_poles
    assert n - 1 >= max(p + 1, 2 * (r + 1))
    assert res.fewer_deviation is not None and res.fewer_deviation > tol
    assert brute_hausdorff(src, independent_l2(src, n - 1, p, r, how == "arclength")) > tol
    tried = dict(res.tries)
    assert tried[n] == res.deviation and tried[n - 1] == res.fewer_deviation


def test_independent_l2_is_the_refit():
    """Without minimax and parameter correction, a rebuild's curve is the constrained L2 refit
    (independent dense least squares)."""
    src = wave_2d()
    for r, cont in ((0, "C0"), (1, "C1")):
        for how in ("source", "arclength"):
            c, dev = rebuild_refit(src, 12, 4, cont, parametrization=how, minimax=False, foot_points=0)
            ref = independent_l2(src, 12, 4, r, how == "arclength")
            assert np.abs(c.poles - ref.poles).max() < 1e-6 * _diag(src)
            assert dev >= brute_hausdorff(src, c) * (1 - 1e-9)


def test_rational_source_circle():
    """A rational full circle rebuilt at degree 3: the distance to the circle is | |P| - R | exactly."""
    R = 2.0
    src = rational_circle(R)
    tol = 1e-4 * R
    res = rebuild_to_tolerance(src, tol, degree=3, allow_more_poles=True, parametrization="source")
    c = res.curve
    assert not c.is_rational and c.degree == 3
    X = c(np.linspace(0, 1, 200001))
    exact_out = float(np.abs(np.linalg.norm(X, axis=1) - R).max())  # rebuild -> circle, closed form
    assert exact_out <= res.deviation * (1 + 1e-6)
    assert brute_hausdorff(src, c) <= tol
    np.testing.assert_allclose(c(0.0), [R, 0.0], atol=1e-12)
    np.testing.assert_allclose(c(1.0), [R, 0.0], atol=1e-12)
    assert res.fewer_deviation > tol
    assert brute_hausdorff(src, independent_l2(src, res.n_poles - 1, 3, 0)) > tol


def test_more_poles_needed():
    """A wiggly degree-7 Bezier (8 poles) at degree 3 needs more poles than the source has."""
    P = np.array([[0, 0], [1, 3], [2, -3], [3, 3], [4, -3], [5, 3], [6, -3], [7, 0]], float)
    src = BSplineCurve(7, [0] * 8 + [1] * 8, P)
    tol = 1e-4 * _diag(src)
    with pytest.raises(CurveError, match=r"up to 8 poles .* closest is .*allow more poles"):
        rebuild_to_tolerance(src, tol, degree=3)
    res = rebuild_to_tolerance(src, tol, degree=3, allow_more_poles=True)
    assert res.n_poles > 8 and res.deviation <= tol < res.fewer_deviation
    assert brute_hausdorff(src, res.curve) <= tol
    # keeping the degree 7, the source itself (8 uniform-knot poles) is reached exactly
    keep = rebuild_to_tolerance(src, tol, degree="keep")
    assert keep.n_poles == 8 and keep.deviation <= tol and keep.fewer_deviation is None


def test_fewest_allowed_passes():
    """A straight source: the fewest poles the degree allows already pass, so no count is below."""
    src = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 1], [2, 2], [3, 3], [4, 4]])
    res = rebuild_to_tolerance(src, 1e-6, degree=3)
    assert res.n_poles == 4 and res.fewer_deviation is None and res.deviation <= 1e-6
    res = rebuild_to_tolerance(src, 1e-6, degree=5, continuity="C1", allow_more_poles=True)
    assert res.n_poles == 6 and res.curve.degree == 5


def test_arclength_parametrization_and_auto():
    """By arc length, equal knot spans cover equal lengths of the rebuild; auto keeps the fewer poles."""
    s = np.linspace(0, 1, 12) ** 2
    src = BSplineCurve(3, np.r_[[0.0] * 4, np.linspace(0, 1, 10)[1:-1], [1.0] * 4], np.c_[s * 5, np.sin(4 * s)])
    tol = 1e-3 * _diag(src)
    arc = rebuild_to_tolerance(src, tol, parametrization="arclength")
    own = rebuild_to_tolerance(src, tol, parametrization="source")
    auto = rebuild_to_tolerance(src, tol)
    assert auto.n_poles == min(arc.n_poles, own.n_poles)
    assert auto.parametrization == (arc if arc.n_poles <= own.n_poles else own).parametrization
    c = arc.curve
    u = np.linspace(0, 1, 200001)
    L = np.r_[0, np.cumsum(np.linalg.norm(np.diff(c(u), axis=0), axis=1))]
    inner = c.knots[4:-4]
    np.testing.assert_allclose(np.interp(inner, u, L / L[-1]), inner, atol=5e-3)
    for r in (arc, own, auto):
        assert brute_hausdorff(src, r.curve) <= r.deviation * (1 + 1e-6) <= tol * (1 + 1e-6)


def test_time_budget_returns_best_so_far():
    src = helix_3d()
    with pytest.warns(RuntimeWarning, match="time budget of 0 s"):
        res = rebuild_to_tolerance(src, 1e-4 * _diag(src), max_seconds=0)
    assert res.stopped.startswith("time budget of 0 s") and len(res.tries) == 1
    assert res.n_poles == 4 and res.deviation == pytest.approx(brute_hausdorff(src, res.curve), rel=1e-3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert rebuild_to_tolerance(src, 1e-2 * _diag(src), max_seconds=600).stopped == ""


def test_progress_reports_each_refit():
    seen = []
    res = rebuild_to_tolerance(wave_2d(), 1e-3, parametrization="source",
                               progress=lambda d, t, m: seen.append((d, t, m)))
    assert [d for d, _, _ in seen] == list(range(1, len(res.tries) + 1))
    both = []
    rebuild_to_tolerance(wave_2d(), 1e-3, progress=lambda d, t, m: both.append((d, t, m)))
    assert [d for d, _, _ in both] == list(range(1, len(both) + 1))
    assert any("(arclength)" in m for _, _, m in both) and any("(source)" in m for _, _, m in both)
    assert all(t is None and "poles (source): deviation" in m for _, t, m in seen)


@pytest.mark.parametrize("kwargs, message", [
    (dict(tol=0), r"^tol must be a finite number > 0, got 0$"),
    (dict(tol=-1), r"^tol must be a finite number >= 0, got -1$"),
    (dict(tol=float("nan")), r"^tol must be a finite number"),
    (dict(tol="abc"), r"^tol must be a number, got 'abc'$"),
    (dict(tol=1e-3, degree=2), r"^degree must be one of 3, 4, 5, 6, 7 or 'keep', got 2$"),
    (dict(tol=1e-3, degree=8), r"^degree must be one of 3, 4, 5, 6, 7 or 'keep', got 8$"),
    (dict(tol=1e-3, degree="high"), r"^degree must be one of .* got 'high'$"),
    (dict(tol=1e-3, degree=3.5), r"^degree must be a whole number"),
    (dict(tol=1e-3, continuity="C2"), r"^continuity must be C0 or C1, got 'C2'$"),
    (dict(tol=1e-3, parametrization="chord"),
     r"^parametrization must be one of source, arclength, auto, got 'chord'$"),
    (dict(tol=1e-3, max_seconds=-1), r"^max_seconds must be a finite number >= 0"),
])
def test_bad_input(kwargs, message):
    with pytest.raises(CurveError, match=message) as err:
        rebuild_to_tolerance(wave_2d(), **kwargs)
    assert "\n" not in str(err.value)


def test_bad_curves():
    with pytest.raises(CurveError, match=r"^a rebuild needs a BSplineCurve, got list$"):
        rebuild_to_tolerance([[0, 0], [1, 1]], 1e-3)
    point = BSplineCurve(3, [0] * 4 + [1] * 4, [[1, 1]] * 4)
    with pytest.raises(CurveError, match=r"single point"):
        rebuild_to_tolerance(point, 1e-3)
    with pytest.raises(CurveError, match=r"^n_poles must be a finite number >= 4"):
        rebuild_refit(wave_2d(), 3, 3)
    with pytest.raises(CurveError, match=r"^n_poles must be a finite number >= 4"):
        rebuild_refit(wave_2d(), 3, 3, "C1")


def test_max_poles_constant():
    assert MAX_POLES >= 1024


# ------------------------------------------------------------------ parameter correction
def test_foot_parameters_orthogonal_and_nearest():
    """Foot points of points off a smooth curve: the residual is orthogonal to the tangent (1e-8
    relative) and as near as the nearest of 400001 dense samples (golden-section refined)."""
    src = wave_2d()
    u0 = np.linspace(0.02, 0.98, 300)
    n = src(u0, 1)[:, ::-1] * [1, -1]
    P = src(u0) + 0.05 * np.sin(7 * u0)[:, None] * n / np.linalg.norm(n, axis=1, keepdims=True)
    start = np.clip(u0 + 0.01 * np.cos(5 * u0), 0, 1)
    u = foot_parameters(src, P, start)
    assert np.all(np.diff(u) >= 0) and u.min() >= 0 and u.max() <= 1
    e, d1 = src(u) - P, src(u, 1)
    cos = np.abs(np.einsum("ij,ij->i", e, d1)) / (np.linalg.norm(e, axis=1) * np.linalg.norm(d1, axis=1))
    assert cos.max() < 1e-8
    dense = np.linspace(0, 1, 400001)
    _, idx = cKDTree(src(dense)).query(P)
    near = np.linalg.norm(src(dense[idx]) - P, axis=1)
    assert np.all(np.linalg.norm(e, axis=1) <= near + 1e-12)
    assert np.all(np.linalg.norm(e, axis=1) >= near - 1e-6)


def test_foot_parameters_clamped_and_ordered():
    """Points beyond a segment's ends project onto its end points; the parameters are non-decreasing."""
    c = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [2, 0]])
    P = np.array([[-1.0, 1.0], [0.5, 2.0], [1.0, -1.0], [3.0, 0.5]])
    u = foot_parameters(c, P, np.array([0.5, 0.5, 0.5, 0.5]))
    np.testing.assert_allclose(u, [0.0, 0.25, 0.5, 1.0], atol=1e-15)


def _uneven() -> BSplineCurve:
    s = np.linspace(0, 1, 14) ** 1.7
    t = np.r_[[0.0] * 4, np.linspace(0, 1, 12)[1:-1] ** 1.3, [1.0] * 4]
    return BSplineCurve(3, t, np.c_[3 * s, np.sin(5 * s) + 0.3 * s ** 2, 0.4 * np.cos(3 * s)])


@pytest.mark.parametrize("make, n, degree, continuity, how", [
    (wave_2d, 7, 3, "C0", "arclength"), (wave_2d, 9, 4, "C1", "source"),
    (_uneven, 6, 3, "C0", "source"), (_uneven, 8, 5, "C1", "arclength"), (helix_3d, 8, 3, "C0", "arclength"),
])
def test_corrected_refit_never_worse(make, n, degree, continuity, how):
    """Parameter correction: certified deviation never above the plain least-squares refit's, measured
    by brute force too, end conditions exact."""
    src = make()
    plain, dev0 = rebuild_refit(src, n, degree, continuity, parametrization=how, minimax=False, foot_points=0)
    corr, dev1 = rebuild_refit(src, n, degree, continuity, parametrization=how, minimax=False, foot_points=5)
    assert dev1 <= dev0
    b0, b1 = brute_hausdorff(src, plain), brute_hausdorff(src, corr)
    assert b1 <= dev1 * (1 + 1e-6) + 1e-12
    assert b1 <= b0 * (1 + 1e-3)
    assert corr.n_poles == n and corr.degree == degree
    a, b = src.domain
    for u in (a, b):
        np.testing.assert_allclose(corr(u), src(u), rtol=0, atol=1e-12 * _diag(src))
        if continuity == "C1":
            want = src(u, 1) if how == "source" else ByArc(src)(u, 1)
            np.testing.assert_allclose(corr(u, 1), want, rtol=1e-6, atol=1e-6 * np.abs(want).max())


def test_correction_helps_and_is_within_tol():
    """On a source whose parameter runs unevenly, correction lowers the deviation at equal poles, and a
    rebuild to a tolerance with it is within tol by brute force, with no more poles than without."""
    for make, n, how in ((wave_2d, 8, "source"), (_uneven, 6, "arclength")):
        src = make()
        plain, dev0 = rebuild_refit(src, n, 3, "C0", parametrization=how, minimax=False, foot_points=0)
        corr, dev1 = rebuild_refit(src, n, 3, "C0", parametrization=how, minimax=False, foot_points=5)
        assert dev1 < 0.8 * dev0
        assert brute_hausdorff(src, corr) < 0.8 * brute_hausdorff(src, plain)
    src = _uneven()
    tol = 2e-3 * _diag(src)
    with_fp = rebuild_to_tolerance(src, tol, allow_more_poles=True)
    without = rebuild_to_tolerance(src, tol, allow_more_poles=True, foot_points=0)
    assert brute_hausdorff(src, with_fp.curve) <= tol
    assert with_fp.n_poles <= without.n_poles


def test_foot_points_bad_input():
    with pytest.raises(CurveError, match=r"^foot_points must be"):
        rebuild_to_tolerance(wave_2d(), 1e-3, foot_points=-1)
    with pytest.raises(CurveError, match=r"^foot_points must be"):
        rebuild_refit(wave_2d(), 6, 3, foot_points="many")
