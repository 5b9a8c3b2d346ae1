"""Smoothing of arbitrary curves and the tremor filter."""

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, CurveError, clamped_knots, uniform_knots
from sketchwb_core.distance_estimate import estimate_hausdorff_distance, estimate_parametric_distance, estimate_point_distances
from sketchwb_core.fitting import fit_stroke
from sketchwb_core.multires import Multiresolution, to_uniform_level
from sketchwb_core.distance_estimate import GridDistanceEstimate
from sketchwb_core.smoothing import (
    SEARCH_BISECTIONS,
    default_tremor_strength,
    resolve_level,
    smooth,
    smooth_to_tolerance,
    tremor_filter,
)


def nonuniform_curve(degree=3, seed=0, a=2.0, b=7.0):
    rng = np.random.default_rng(seed)
    inner = np.sort(rng.uniform(a, b, 9))
    t = clamped_knots(np.r_[a, inner, b], degree)
    n = t.size - degree - 1
    return BSplineCurve(degree, t, np.cumsum(rng.normal(size=(n, 2)), axis=0))


@pytest.mark.parametrize("degree", [2, 3, 4])
def test_refit_keeps_ends_and_tangents_and_reports_the_deviation(degree):
    c = nonuniform_curve(degree)
    fit, dev = to_uniform_level(c)
    a, b = c.domain
    assert fit.domain == (a, b)
    for u in (a, b):
        assert np.allclose(fit(u), c(u), atol=1e-12)
        assert np.allclose(fit(u, 1), c(u, 1), atol=1e-10 * np.abs(c(u, 1)).max())
    # the reported deviation is the true one (dense independent check)
    x = np.linspace(a, b, 20001)
    true = np.linalg.norm(fit(x) - c(x), axis=1).max()
    assert dev >= 0.99 * true
    # a C2 cubic is matched to the refit tolerance; a quadratic's curvature
    # jumps off the uniform grid, so it converges only as h^2 within the levels tried
    limit = 2e-6 if degree == 3 else 1e-3
    assert dev < limit * np.ptp(c.poles, axis=0).max()


def test_uniform_level_curve_is_used_as_is():
    P = np.random.default_rng(1).normal(size=(19, 2))
    c = BSplineCurve(3, uniform_knots(16, 3, -1.0, 3.0), P)
    same, dev = to_uniform_level(c)
    assert same is c and dev == 0.0


@pytest.mark.parametrize("cont", ["none", "C0", "C1"])
def test_smooth_any_curve(cont):
    c = nonuniform_curve(3, seed=4)
    r = smooth(c, 2.5, cont)
    assert r.curve.n_poles == 2**3 + 3
    assert r.curve.domain == c.domain
    a, b = c.domain
    if cont != "none":
        assert np.allclose(r.curve(a), c(a), atol=1e-11) and np.allclose(r.curve(b), c(b), atol=1e-11)
    if cont == "C1":
        assert np.allclose(r.curve(a, 1), c(a, 1), rtol=1e-9, atol=1e-9)
        assert np.allclose(r.curve(b, 1), c(b, 1), rtol=1e-9, atol=1e-9)
    # the deviation reported is the two-sided distance: brute force over dense samples
    A, B = r.curve(np.linspace(a, b, 3000)), c(np.linspace(a, b, 3000))
    D = np.linalg.norm(A[:, None, :] - B[None, :, :], axis=2)
    brute = max(D.min(axis=0).max(), D.min(axis=1).max())
    assert abs(r.deviation - brute) < 2e-3 * brute
    assert r.deviation <= estimate_parametric_distance(r.curve, c) + 1e-12


def test_smooth_rational_curve_by_refit():
    s = np.sqrt(0.5)
    c = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, s, 1])
    r = smooth(c, 3.0, "C1", allow_more_poles=True)  # 3 poles: level 3 (11 poles) only when asked
    assert r.refit_deviation < 1e-6
    p = r.curve(np.linspace(0, 1, 100))
    assert np.abs(np.linalg.norm(p, axis=1) - 1).max() < 1e-5


def test_smooth_bad_level():
    c = nonuniform_curve()
    with pytest.raises(CurveError, match="level"):
        smooth(c, 99, "C0")
    with pytest.raises(CurveError, match="level"):
        smooth(c, float("nan"), "C0")


def test_tremor_filter_brings_the_stroke_closer_to_the_truth():
    rng = np.random.default_rng(11)
    s = np.linspace(0, 1, 2000)
    truth = np.c_[3 * s, np.sin(2 * np.pi * s)]
    fit = fit_stroke(truth + rng.normal(0, 0.01, truth.shape))
    strength = default_tremor_strength(fit)
    assert 0.0 < strength <= 1.5
    filtered, level = tremor_filter(fit)
    assert level == pytest.approx(fit.level - strength)
    d_fit = np.sqrt(np.mean(estimate_point_distances(truth, fit.curve) ** 2))
    d_filt = np.sqrt(np.mean(estimate_point_distances(truth, filtered) ** 2))
    assert d_filt < 0.8 * d_fit
    # the ends are kept (C0)
    assert np.allclose(filtered(0.0), fit.curve(0.0)) and np.allclose(filtered(1.0), fit.curve(1.0))


def test_tremor_filter_strength_is_checked():
    fit = fit_stroke(np.c_[np.linspace(0, 1, 100), np.linspace(0, 1, 100) ** 2])
    with pytest.raises(CurveError, match="strength"):
        tremor_filter(fit, strength=-1)


def test_hausdorff_of_offset_circles():
    # two concentric circles of radius 1 and 1.1: distance 0.1 either way
    s = np.sqrt(0.5)
    q = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, s, 1])
    q2 = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1.1, 0], [1.1, 1.1], [0, 1.1]], [1, s, 1])
    assert estimate_hausdorff_distance(q, q2) == pytest.approx(0.1, abs=1e-6)


def test_negative_levels_count_down_from_the_finest():
    c = nonuniform_curve(3, seed=4)
    n = Multiresolution.of_curve(c).multires.finest
    r = smooth(c, -1.5, "C1", allow_more_poles=True)  # the refit's levels: more poles than the 13 of c
    assert r.level == n - 1.5 and r.finest_level == n
    assert np.array_equal(r.curve.poles, smooth(c, n - 1.5, "C1", allow_more_poles=True).curve.poles)
    assert smooth(c, -100, "C0").level == 0.0
    assert resolve_level(-1, 6) == 5 and resolve_level(-100, 6) == 0.0 and resolve_level(2.5, 6) == 2.5
    with pytest.raises(CurveError, match=r"level must be a finite number in \[0, 6\] or negative .* "
                                         r"finer than the curve's finest level 6"):
        resolve_level(6.5, 6)
    with pytest.raises(CurveError, match="level must be a number, got 'fine'"):
        smooth(c, "fine")
    with pytest.raises(CurveError, match="level must be a finite number, got nan"):
        resolve_level(float("nan"), 6)


def test_smooth_to_tolerance_takes_the_smoothest_level_within_it():
    from oracles import polyline_hausdorff

    c = nonuniform_curve(3, seed=2)
    tol = 0.05 * np.ptp(c.poles, axis=0).max()
    res = smooth_to_tolerance(c, tol, "C1", allow_more_poles=True)  # the capped level 3 is out of tol
    mr = Multiresolution.of_curve(c).multires

    def dist(L):  # two-sided distance, brute force on dense polylines
        return polyline_hausdorff(mr.curve(L, "C1"), c)

    assert res.deviation <= tol and dist(res.level) <= tol * (1 + 1e-6)
    # a little coarser is out of tolerance (the search stops within 2**-SEARCH_BISECTIONS of a level),
    # and so is the coarser integer level, which has fewer poles
    k = int(np.ceil(res.level))
    assert res.curve.n_poles == 2**k + 3
    assert dist(max(0.0, res.level - 2.0 ** -(SEARCH_BISECTIONS - 1))) > tol and dist(k - 1) > tol
    # the reported deviation is certified from above, within 0.1 % (dense samples: from below)
    est = estimate_hausdorff_distance(res.curve, c)
    assert est * (1 - 1e-12) <= res.deviation <= est * (1 + 2e-3)
    fixed = smooth_to_tolerance(c, tol, "C1", level=-1, allow_more_poles=True)
    assert fixed.level == mr.finest - 1
    with pytest.raises(CurveError, match="tolerance must be a finite number > 0, got 0"):
        smooth_to_tolerance(c, 0)
    with pytest.raises(CurveError, match="tolerance must be a finite number > 0, got -1"):
        smooth_to_tolerance(c, -1)
    with pytest.raises(CurveError, match="tolerance must be a finite number, got nan"):
        smooth_to_tolerance(c, float("nan"))
    with pytest.raises(CurveError, match="keeps the end points: use continuity C0, C1, C2, G1 or G2"):
        smooth_to_tolerance(c, tol, "none")
    with pytest.raises(CurveError, match="cannot be refitted onto a uniform level within the tolerance"):
        smooth_to_tolerance(nonuniform_curve(2, seed=2), 1e-12, "C1")


def test_grid_distance_estimate_is_the_parametric_distance_on_its_grid():
    c = nonuniform_curve(3, seed=5)
    other = smooth(c, 2.0, "C0").curve
    est = GridDistanceEstimate(c, 4)
    u = np.linspace(*c.domain, est.params.size)
    assert est.params.size == 8192 and np.array_equal(est.params, u)
    assert est(other) == np.linalg.norm(other(u) - c(u), axis=1).max()
    assert est(other) == pytest.approx(estimate_parametric_distance(other, c), rel=1e-3)
    assert GridDistanceEstimate(c, 10**6).params.size == 400_000


def test_extreme_weights_and_subnormal_poles_are_smoothed():
    """Inputs the fuzz suite found: a weight of 1.5e56 (no finite Bezier-hull bound: the
    deviation falls back to sampling) and a subnormal pole (2.2e-316: its scale's inverse
    must stay finite).  Both curves are a point but for one pole: the result is finite and
    its deviation finite and at most the pole's size."""
    k1 = [0.0] * 5 + [0.25, 0.28125] + [0.375] * 4 + [0.5] * 4 + [0.75] * 3 + [1.0] * 5
    P = np.zeros((18, 2))
    P[-1, 1] = 1e-150
    w = np.ones(18)
    w[6] = 1.4774707911593336e56
    k2 = [0.0] * 5 + [0.001] * 3 + list(np.linspace(0.18, 0.95, 10)) + [1.0] * 5
    Q = np.zeros((18, 2))
    Q[-1, 1] = 2.22044603e-316
    for c, size in ((BSplineCurve(4, k1, P, w), 1e-150), (BSplineCurve(4, k2, Q), 2.22044603e-316)):
        r = smooth(c, 0, "none")
        assert np.all(np.isfinite(r.curve.poles)) and np.isfinite(r.deviation)
        assert 0.0 <= r.deviation <= size * (1 + 1e-9)
