"""Periodic curves, their multiresolution, closed smoothing and closed fitting.

Oracles: the closed form of the uniform cubic B-spline (its four blending
polynomials and their derivatives), dense Gauss-Legendre quadrature of those
polynomials for inner products and L2 projections (dense solves), dense
brute-force distances, and exact identities (the seam's one-sided derivatives
of the clamped form, reconstruction).
"""

from __future__ import annotations

import doctest
import importlib
import json

import numpy as np
import pytest
from numpy.polynomial.legendre import leggauss

from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots
from sketchwb_core.periodic import (
    PeriodicCurve,
    PeriodicMultiresolution,
    analysis_step,
    gram_column,
    gram_solve,
    periodic_design_matrix,
    refine,
    refinement_matrix,
)
from sketchwb_core.periodic_fitting import closed_chord_parameters, fit_closed
from sketchwb_core.periodic_smoothing import (
    SEAM_TANGENT_DEG,
    closed_pole_cap,
    refit_closed,
    seam_info,
    smooth_closed,
    smooth_closed_to_tolerance,
)


# ---------------------------------------------------------------- oracles
def _blend(t: np.ndarray, nu: int) -> np.ndarray:
    """The four uniform cubic B-spline blending polynomials on a unit span (and derivatives), shape (n, 4)."""
    t = np.asarray(t, float)
    if nu == 0:
        return np.c_[(1 - t) ** 3, 3 * t**3 - 6 * t**2 + 4, -3 * t**3 + 3 * t**2 + 3 * t + 1, t**3] / 6
    if nu == 1:
        return np.c_[-3 * (1 - t) ** 2, 9 * t**2 - 12 * t, -9 * t**2 + 6 * t + 3, 3 * t**2] / 6
    if nu == 2:
        return np.c_[6 * (1 - t), 18 * t - 12, -18 * t + 6, 6 * t] / 6
    raise ValueError(nu)


def closed_form(P: np.ndarray, u: np.ndarray, nu: int = 0, side: str = "right") -> np.ndarray:
    """The periodic curve with poles ``P`` at ``u`` by the closed form; ``side="left"`` takes the span ending at u."""
    P = np.asarray(P, float)
    m = len(P)
    x = np.mod(np.asarray(u, float), 1.0) * m
    i = np.floor(x).astype(int)
    if side == "left":
        i = np.where(x == i, i - 1, i)
    t = x - i
    W = _blend(t, nu) * m**nu
    idx = (i[:, None] + np.arange(4)[None, :]) % m
    return np.einsum("nk,nkd->nd", W, P[idx])


def dense_gram_and_nodes(m: int, per_span: int = 6, spans: int | None = None):
    """Basis values of the m-pole periodic basis at Gauss nodes on ``spans`` equal pieces (default m), and weights."""
    g, w = leggauss(per_span)
    br = np.linspace(0.0, 1.0, (spans or m) + 1)
    a, b = br[:-1, None], br[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * g).ravel()
    wx = ((b - a) / 2 * w).ravel()
    B = np.stack([closed_form(np.eye(m)[:, [k]].repeat(2, axis=1), x)[:, 0] for k in range(m)], axis=1)
    return B, x, wx


def _to_polyline(P: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Distance of each point of ``P`` to the polyline through ``Y`` (nearest vertex, then its two segments)."""
    from scipy.spatial import cKDTree

    n = len(Y)
    _, k = cKDTree(Y).query(P)
    best = np.linalg.norm(P - Y[k], axis=1)
    for lo in (k - 1, k):
        lo = np.clip(lo, 0, n - 2)
        a, d = Y[lo], Y[lo + 1] - Y[lo]
        s = np.clip(np.einsum("ij,ij->i", P - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
        best = np.minimum(best, np.linalg.norm(P - (a + s[:, None] * d), axis=1))
    return best


def brute_distance(A: np.ndarray, B: np.ndarray) -> float:
    """Two-sided distance between densely sampled curves (each sample to the other's polyline)."""
    return float(max(_to_polyline(A, B).max(), _to_polyline(B, A).max()))


def point_to_curve(P: np.ndarray, curve: PeriodicCurve, n: int = 20000) -> np.ndarray:
    return _to_polyline(np.asarray(P, float), closed_form(curve.poles, np.linspace(0.0, 1.0, n)))


def assert_c2_at_seam(curve: PeriodicCurve, rel: float = 1e-9) -> None:
    """Left and right derivatives 0..2 at the seam agree: of the clamped form at u = 1 (left) and u = 0
    (right), and of the closed form on the spans either side of the seam."""
    c = curve.to_clamped()
    scale = [max(1.0, float(np.abs(curve(np.linspace(0, 1, 257), nu)).max())) for nu in range(3)]
    for nu in range(3):
        left, right = c(1.0, nu), c(0.0, nu)
        assert np.max(np.abs(left - right)) <= rel * scale[nu], (nu, left, right)
        lf = closed_form(curve.poles, np.array([1.0]), nu, side="left")[0]
        rf = closed_form(curve.poles, np.array([0.0]), nu)[0]
        assert np.max(np.abs(lf - rf)) <= rel * scale[nu]
        assert np.max(np.abs(lf - right)) <= rel * scale[nu]


def ellipse_curve(a=3.0, b=2.0, m=64, wobble=0.0, k=13) -> PeriodicCurve:
    s = 2 * np.pi * np.arange(m) / m
    r = 1 + wobble * np.cos(k * s)
    return PeriodicCurve(np.c_[a * np.cos(s) * r, b * np.sin(s) * r])


def nonuniform_closed_curve() -> BSplineCurve:
    """A closed, smooth-seamed quartic on non-uniform knots (a rounded triangle)."""
    th = np.linspace(0, 2 * np.pi, 400)
    r = 2 + 0.3 * np.cos(3 * th)
    from scipy.interpolate import make_lsq_spline

    inner = np.sort(np.r_[np.linspace(0.05, 0.95, 17), [0.31, 0.62]])
    t = np.r_[[0.0] * 5, inner, [1.0] * 5]
    u = th / th[-1]
    X = np.c_[r * np.cos(th), r * np.sin(th)]
    spl = make_lsq_spline(u, X, t, k=4)
    P = np.array(spl.c)
    P[-1] = P[0]
    return BSplineCurve(4, t, P)


# ---------------------------------------------------------------- the value type
@pytest.mark.parametrize("m", [4, 5, 7, 16, 33])
def test_evaluation_matches_the_closed_form(m):
    rng = np.random.default_rng(m)
    P = rng.normal(size=(m, 3))
    c = PeriodicCurve(P)
    u = np.r_[np.linspace(-1.0, 2.0, 1201), rng.uniform(0, 1, 300)]
    for nu in range(3):
        ref = closed_form(P, u, nu)
        assert np.max(np.abs(c(u, nu) - ref)) <= 1e-12 * np.abs(ref).max()
    B = periodic_design_matrix(u, m)
    assert np.max(np.abs(B @ P - closed_form(P, u))) <= 1e-13 * np.abs(P).max()


@pytest.mark.parametrize("m", [4, 6, 8, 31])
def test_to_clamped_is_the_same_curve_with_the_seam_as_its_ends(m):
    rng = np.random.default_rng(10 + m)
    P = rng.normal(size=(m, 2)) * 5.0
    c = PeriodicCurve(P)
    cl = c.to_clamped()
    assert cl.degree == 3 and cl.n_poles == m + 3 and cl.domain == (0.0, 1.0)
    assert np.allclose(cl.knots, np.r_[[0.0] * 4, np.arange(1, m) / m, [1.0] * 4], rtol=0, atol=1e-15)
    u = np.linspace(0.0, 1.0, 4001)
    for nu in range(3):
        ref = closed_form(P, u, nu)
        assert np.max(np.abs(cl(u, nu) - ref)) <= 1e-12 * np.abs(ref).max()
    assert np.array_equal(cl.poles[0], cl.poles[-1])
    assert np.allclose(cl.poles[0], closed_form(P, np.array([0.0]))[0], rtol=0, atol=1e-14 * 5)
    assert_c2_at_seam(c)


def test_periodic_poles_and_json_form():
    c = ellipse_curve(m=8)
    assert np.array_equal(c.periodic_poles, c.poles)
    d = c.to_dict()
    assert d["periodic"] and d["degree"] == 3 and np.allclose(d["knots"], np.arange(9) / 8)
    back = PeriodicCurve.from_dict(json.loads(json.dumps(d)))
    assert np.array_equal(back.poles, c.poles)
    with pytest.raises(CurveError, match="knots"):
        PeriodicCurve.from_dict({**d, "knots": [0, 0.5, 1]})
    with pytest.raises(CurveError, match="poles"):
        PeriodicCurve.from_dict({"degree": 3})
    assert c.level == 1 and PeriodicCurve(np.zeros((5, 2)) + np.arange(5)[:, None]).level is None


@pytest.mark.parametrize(
    "bad, words",
    [
        ([[0, 0], [1, 0], [0, 1]], "at least 4 poles"),
        ([[0, 0, 0, 0]], "shape"),
        ([[0, 0], [1, np.nan], [0, 1], [1, 1]], "NaN"),
        ("abc", "numbers"),
    ],
)
def test_bad_periodic_poles_are_refused_clearly(bad, words):
    with pytest.raises(CurveError, match=words):
        PeriodicCurve(bad)


# ---------------------------------------------------------------- filter bank
@pytest.mark.parametrize("n", [4, 8, 16, 64])
def test_refinement_is_the_same_curve_on_twice_the_knots(n):
    rng = np.random.default_rng(n)
    C = rng.normal(size=(n, 2))
    u = np.linspace(0, 1, 3001)
    assert np.max(np.abs(closed_form(refine(C), u) - closed_form(C, u))) <= 1e-13
    j = int(np.log2(n // 4)) + 1
    assert np.allclose(refinement_matrix(j).toarray() @ C, refine(C), rtol=0, atol=1e-15)


@pytest.mark.parametrize("m", [4, 5, 6, 8, 32])
def test_gram_matrix_is_the_dense_quadrature_of_the_basis(m):
    B, _, wx = dense_gram_and_nodes(m)
    G = B.T @ (wx[:, None] * B)
    col = gram_column(m)
    circ = np.array([np.roll(col, k) for k in range(m)]).T
    assert np.max(np.abs(G - circ)) <= 1e-15
    rhs = np.random.default_rng(m).normal(size=(m, 2))
    assert np.allclose(gram_solve(rhs), np.linalg.solve(G, rhs), rtol=0, atol=1e-10)


@pytest.mark.parametrize("n", [8, 16, 64])
def test_analysis_is_the_dense_l2_projection_and_the_detail_is_orthogonal(n):
    rng = np.random.default_rng(3 * n)
    C = rng.normal(size=(n, 2))
    coarse, detail = analysis_step(C)
    # independent: dense normal equations of the projection of the fine curve onto the coarse basis
    Bc, x, wx = dense_gram_and_nodes(n // 2, per_span=6, spans=n)
    f = closed_form(C, x)
    ref = np.linalg.solve(Bc.T @ (wx[:, None] * Bc), Bc.T @ (wx[:, None] * f))
    assert np.max(np.abs(coarse - ref)) <= 1e-11
    # the detail curve is L2-orthogonal to every coarse basis function
    d = closed_form(detail, x)
    inner = Bc.T @ (wx[:, None] * d)
    assert np.max(np.abs(inner)) <= 1e-13 * max(1.0, np.abs(C).max())
    # and the fine curve is coarse + detail
    assert np.max(np.abs(refine(coarse) + detail - C)) <= 1e-13


def test_details_of_different_levels_are_orthogonal_and_reconstruction_is_exact():
    c = ellipse_curve(m=128, wobble=0.05, k=21)
    mr = PeriodicMultiresolution.from_curve(c)
    assert mr.finest == 5 and sorted(mr.levels) == list(range(6))
    assert np.max(np.abs(mr.reconstruct() - c.poles)) <= 1e-12
    B, x, wx = dense_gram_and_nodes(128, per_span=6)
    ups = []
    for j in range(mr.finest):
        D = mr.details[j]
        for _ in range(j + 1, mr.finest):
            D = refine(D)
        ups.append(closed_form(D, x))
    for a in range(len(ups)):
        for b in range(a + 1, len(ups)):
            ip = np.sum(wx[:, None] * ups[a] * ups[b])
            assert abs(ip) <= 1e-12, (a, b, ip)
    e = mr.energies()
    assert np.allclose(e, [np.sum(wx[:, None] * u * u) for u in ups], rtol=1e-10, atol=1e-16)


def test_fractional_levels_blend_two_levels_and_stay_c2_at_the_seam():
    c = ellipse_curve(m=64, wobble=0.04, k=9)
    mr = PeriodicMultiresolution.from_curve(c)
    u = np.linspace(0, 1, 2001)
    for L in (0.25, 1.5, 2.75, 3.999):
        j, t = int(np.floor(L)), L - np.floor(L)
        f = mr.curve(L)
        assert f.n_poles == 4 * 2 ** (j + 1)
        ref = (1 - t) * closed_form(mr.levels[j], u) + t * closed_form(mr.levels[j + 1], u)
        assert np.max(np.abs(f(u) - ref)) <= 1e-13
        assert_c2_at_seam(f)
    assert mr.curve(4).n_poles == 64 and np.array_equal(mr.curve().poles, c.poles)
    with pytest.raises(CurveError, match="level"):
        mr.curve(4.5)


# ---------------------------------------------------------------- seam detection
def test_seam_info_tells_a_smooth_seam_from_a_corner():
    assert seam_info(ellipse_curve().to_clamped()).smooth
    assert seam_info(ellipse_curve()).closed
    drop = BSplineCurve(2, [0, 0, 0, 0.5, 1, 1, 1], [[0, 0], [2, 1], [2, -1], [0, 0]])
    info = seam_info(drop)
    ref = np.degrees(np.arccos(np.dot([2, 1], [-2, 1]) / 5.0))
    assert info.closed and not info.smooth and abs(info.angle_deg - ref) < 1e-9
    # a turn below the threshold is smooth, above it is not
    for deg, smooth in ((SEAM_TANGENT_DEG - 1, True), (SEAM_TANGENT_DEG + 1, False)):
        a = np.radians(deg)
        P = [[0, 0], [1, 0], [2, 2], [-1, 2], [-np.cos(a), -np.sin(a)], [0, 0]]
        c = BSplineCurve(3, [0, 0, 0, 0, 1 / 3, 2 / 3, 1, 1, 1, 1], P)
        i = seam_info(c)
        assert abs(i.angle_deg - deg) < 1e-9 and i.smooth is smooth
    opened = BSplineCurve(3, uniform_knots(2), [[0, 0], [1, 0], [1, 1], [0, 1], [0, 0.5]])
    assert not seam_info(opened).closed
    with pytest.raises(CurveError, match="not closed"):
        smooth_closed(opened, 1)


# ---------------------------------------------------------------- refit and smoothing
def test_refit_of_a_periodic_level_curve_is_exact():
    c = ellipse_curve(m=32, wobble=0.03, k=7)
    fit, dev = refit_closed(c.to_clamped())
    assert fit.n_poles == 32 and dev <= 1e-12
    assert np.max(np.abs(fit.poles - c.poles)) <= 1e-12
    same, dev0 = refit_closed(c)
    assert same is c and dev0 == 0.0


def test_refit_of_a_nonuniform_closed_curve_reports_an_upper_bound():
    src = nonuniform_closed_curve()
    fit, dev = refit_closed(src)
    u = np.linspace(0, 1, 20001)
    dense = float(np.max(np.linalg.norm(closed_form(fit.poles, u) - src(u), axis=1)))
    assert dense <= dev * (1 + 1e-6) + 1e-15
    assert dev <= 1e-6 * src.extent
    assert_c2_at_seam(fit)


@pytest.mark.parametrize("level", [0, 1, 1.5, 2, -0.5])
def test_smooth_closed_is_c2_at_the_seam_and_reports_its_distance(level):
    src = nonuniform_closed_curve()
    res = smooth_closed(src, level)
    assert res.finest_level == closed_pole_cap(src) == 2  # 24 poles: 16 is the most without more
    assert res.curve.n_poles <= src.n_poles
    assert_c2_at_seam(res.curve)
    P = res.curve(np.linspace(0, 1, 20001))
    Q = src(np.linspace(0, 1, 20001))
    brute = brute_distance(P, Q)
    assert brute <= res.deviation * (1 + 1e-3) + 1e-9
    assert res.deviation <= brute * 1.01 + 1e-6
    assert abs(res.clamped(0.3) - res.curve(0.3)).max() < 1e-12


def test_smooth_closed_caps_the_poles_unless_asked():
    src = nonuniform_closed_curve()
    with pytest.raises(CurveError, match="allow_more_poles"):
        smooth_closed(src, 6)
    res = smooth_closed(src, 6, allow_more_poles=True)
    assert res.curve.n_poles == 256 and res.finest_level >= 6


def test_smooth_closed_of_a_corner_seam_rounds_it():
    drop = BSplineCurve(2, [0, 0, 0, 0.5, 1, 1, 1], [[0, 0], [2, 1], [2, -1], [0, 0]])
    res = smooth_closed(drop, 1, allow_more_poles=True)
    assert_c2_at_seam(res.curve)


@pytest.mark.parametrize("tol", [0.02, 0.005, 0.001])
def test_smooth_closed_to_tolerance_is_within_tol_and_the_next_coarser_level_is_not(tol):
    src = ellipse_curve(m=128, wobble=0.01, k=23).to_clamped()
    res = smooth_closed_to_tolerance(src, tol)
    u = np.linspace(0, 1, 20001)
    S = src(u)
    par = float(np.max(np.linalg.norm(closed_form(res.curve.poles, u) - S, axis=1)))
    assert par <= tol * (1 + 1e-6)
    assert brute_distance(res.curve(u), S) <= tol
    assert res.deviation <= tol
    coarser = int(np.ceil(res.level)) - 1
    if coarser >= 0:
        mr = PeriodicMultiresolution.from_curve(refit_closed(src)[0])
        d = float(np.max(np.linalg.norm(closed_form(mr.levels[coarser], u) - S, axis=1)))
        assert d > tol
    assert_c2_at_seam(res.curve)


def test_smooth_closed_to_tolerance_refuses_what_it_cannot_meet():
    src = nonuniform_closed_curve()
    with pytest.raises(CurveError, match="allow_more_poles"):
        smooth_closed_to_tolerance(src, 1e-4)
    with pytest.raises(CurveError, match="cannot be refitted"):
        smooth_closed_to_tolerance(src, 1e-9)
    with pytest.raises(CurveError, match="tolerance"):
        smooth_closed_to_tolerance(src, -1.0)


def test_magnitudes_scale_exactly():
    src = nonuniform_closed_curve()
    a = smooth_closed(src, 1.5)
    for k in (600, -600):
        b = smooth_closed(src.scaled(2.0**k), 1.5)
        assert np.allclose(b.curve.poles * 2.0**-k, a.curve.poles, rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------- closed strokes
def _ellipse_samples(n=300, a=3.0, b=1.5, noise=0.0, start=0.7, seed=0):
    rng = np.random.default_rng(seed)
    s = start + 2 * np.pi * np.sort(rng.uniform(0, 1, n))
    return np.c_[a * np.cos(s), b * np.sin(s)] + rng.normal(0, noise, (n, 2))


@pytest.mark.parametrize("tol", [1e-2, 1e-3, 1e-4])
def test_fit_closed_to_tolerance_of_an_ellipse(tol):
    X = _ellipse_samples()
    fit = fit_closed(X, tol=tol)
    assert fit.max_residual <= tol
    assert point_to_curve(X, fit.curve).max() <= tol
    assert_c2_at_seam(fit.curve)
    # the true ellipse is within tol of the fit too (no corner or bulge at the seam)
    s = np.linspace(0, 2 * np.pi, 4000)
    E = np.c_[3 * np.cos(s), 1.5 * np.sin(s)]
    assert point_to_curve(E, fit.curve).max() <= 3 * tol
    if fit.level > 0:
        coarser = fit_closed(X, level=fit.level - 1)
        assert coarser.max_residual > tol


def test_fit_closed_does_not_depend_on_where_the_stroke_starts():
    X = _ellipse_samples(n=400, noise=0.002)
    a = fit_closed(X, level=3)
    b = fit_closed(np.roll(X, 137, axis=0), level=3)
    Pa = a.curve(np.linspace(0, 1, 2000))
    Pb = b.curve(np.linspace(0, 1, 2000))
    assert brute_distance(Pa, Pb) <= 2e-3


def test_fit_closed_parameters_include_the_wrap_segment():
    X = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    assert np.allclose(closed_chord_parameters(X), [0, 0.25, 0.5, 0.75])
    sq = np.r_[np.c_[np.linspace(0, 1, 10, endpoint=False), np.zeros(10)],
               np.c_[np.ones(10), np.linspace(0, 1, 10, endpoint=False)],
               np.c_[np.linspace(1, 0, 10, endpoint=False), np.ones(10)],
               np.c_[np.zeros(10), np.linspace(1, 0, 10, endpoint=False)]]
    fit = fit_closed(np.r_[sq, sq[:1]], level=1)  # a closing repeat is dropped
    assert len(fit.points) == 40 and np.isclose(fit.params[10], 0.25)


def test_fit_closed_bad_input():
    with pytest.raises(CurveError, match="at least 8"):
        fit_closed([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])
    X = _ellipse_samples(n=40)
    with pytest.raises(CurveError, match="allow level"):
        fit_closed(X, level=4)
    with pytest.raises(CurveError, match="not both"):
        fit_closed(X, level=1, tol=0.1)
    with pytest.raises(CurveError, match="misses the tolerance"):
        fit_closed(_ellipse_samples(n=40, noise=0.05), tol=1e-6)
    with pytest.raises(CurveError, match="not finite"):
        fit_closed(np.r_[X, [[np.nan, 0]]])


def test_fit_closed_fills_empty_spans_smoothly():
    s = np.r_[np.linspace(0, 1.5, 60), np.linspace(2.5, 2 * np.pi, 100, endpoint=False)]
    X = np.c_[np.cos(s), np.sin(s)]
    fit = fit_closed(X, level=3)
    assert fit.regularised
    assert point_to_curve(X, fit.curve).max() < 0.01
    assert np.abs(fit.curve.poles).max() < 1.5


def test_real_closed_strokes_fit_without_a_seam_corner(shared_data):
    from sketchwb_core.points_io import read_strokes

    path = shared_data / "strokes" / "dollar1-s02-s05.jsonl"
    if not path.is_file():
        pytest.skip(f"real strokes not found ({path})")
    done = 0
    for s in read_strokes(path):
        if s.meta["class"] != "circle":
            continue
        X = np.asarray(s.xy, float)
        ext = float(np.linalg.norm(X.max(0) - X.min(0)))
        if np.linalg.norm(X[-1] - X[0]) > 0.1 * ext:
            continue
        tol = 0.05 * ext
        fit = fit_closed(X, tol=tol)
        assert point_to_curve(X, fit.curve).max() <= tol
        assert_c2_at_seam(fit.curve)
        sm = smooth_closed(fit.curve, -1.0)
        assert_c2_at_seam(sm.curve)
        done += 1
        if done == 10:
            break
    assert done >= 3


@pytest.mark.parametrize(
    "name", ["sketchwb_core.periodic", "sketchwb_core.periodic_smoothing", "sketchwb_core.periodic_fitting"]
)
def test_docstring_examples(name):
    res = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert res.failed == 0 and res.attempted > 0
