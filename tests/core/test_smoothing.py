"""Smoothing of arbitrary curves and the tremor filter."""

import numpy as np
import pytest

from core.bspline import BSplineCurve, CurveError, clamped_knots, uniform_knots
from core.deviation import hausdorff_deviation, parametric_deviation, point_to_curve_distances
from core.fitting import fit_stroke
from core.smoothing import default_tremor_strength, smooth, to_uniform_level, tremor_filter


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
    assert r.deviation <= parametric_deviation(r.curve, c) + 1e-12


def test_smooth_rational_curve_by_refit():
    s = np.sqrt(0.5)
    c = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, s, 1])
    r = smooth(c, 3.0, "C1")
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
    d_fit = np.sqrt(np.mean(point_to_curve_distances(truth, fit.curve) ** 2))
    d_filt = np.sqrt(np.mean(point_to_curve_distances(truth, filtered) ** 2))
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
    assert hausdorff_deviation(q, q2) == pytest.approx(0.1, abs=1e-6)
