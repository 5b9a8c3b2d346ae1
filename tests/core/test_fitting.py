"""Stroke fitting against a dense constrained least-squares solve."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from sketchwb_core.bspline import CurveError
from sketchwb_core.fitting import chord_parameters, default_level, fit_stroke
from oracles import cox_de_boor, uniform_level_knots


def noisy_stroke(N, seed=0, noise=0.01):
    rng = np.random.default_rng(seed)
    s = np.sort(rng.uniform(0, 1, N))
    s[0], s[-1] = 0, 1
    return np.c_[np.cos(5 * s) + 2 * s, np.sin(4 * s)] + rng.normal(0, noise, (N, 2))


def dense_fit(X, j):
    """Minimise sum |B c - X|^2 with c_0 = X_0, c_last = X_last, by numpy lstsq."""
    u = chord_parameters(X)
    B = cox_de_boor(uniform_level_knots(j), 3, u)
    m = B.shape[1]
    c = np.zeros((m, X.shape[1]))
    c[0], c[-1] = X[0], X[-1]
    rhs = X - np.outer(B[:, 0], c[0]) - np.outer(B[:, -1], c[-1])
    c[1:-1] = np.linalg.lstsq(B[:, 1:-1], rhs, rcond=None)[0]
    return c


@pytest.mark.parametrize("N, j", [(50, 3), (200, 5), (1000, 7), (137, 0), (137, 1)])
def test_fit_is_the_least_squares_solution(N, j):
    X = noisy_stroke(N, seed=N)
    fit = fit_stroke(X, level=j)
    assert not fit.regularised
    ref = dense_fit(X, j)
    assert np.abs(fit.curve.poles - ref).max() < 1e-8
    assert np.array_equal(fit.curve(0.0), X[0]) or np.allclose(fit.curve(0.0), X[0], atol=1e-14)
    assert np.allclose(fit.curve(1.0), X[-1], atol=1e-14)


def test_default_level_and_large_input():
    assert default_level(4) == 0 and default_level(100) == 4 and default_level(10**5) == 14
    X = noisy_stroke(100_000, seed=1, noise=1e-3)
    fit = fit_stroke(X)
    assert fit.level == 14 and fit.curve.n_poles == 2**14 + 3
    # with 6 samples a span on a smooth path, the residual is the noise
    assert 0.5e-3 < fit.rms < 2e-3


def test_straight_line_is_reproduced():
    X = np.c_[np.linspace(0, 3, 40), np.linspace(1, -1, 40)]
    fit = fit_stroke(X, level=3)
    assert fit.max_residual < 1e-12


def test_three_dimensional_points():
    s = np.linspace(0, 1, 300)
    X = np.c_[np.cos(6 * s), np.sin(6 * s), s]
    fit = fit_stroke(X, level=5)
    assert fit.curve.dim == 3 and fit.max_residual < 1e-4


def test_empty_spans_are_filled_smoothly():
    X = np.r_[np.c_[np.linspace(0, 1, 62), np.zeros(62)], [[4.0, 0.0], [5.0, 0.0]]]  # 64: two a span at level 5
    fit = fit_stroke(X, level=5)
    assert fit.regularised
    assert np.all(np.isfinite(fit.curve.poles))
    assert fit.max_residual < 1e-6  # collinear data: the gap is bridged by the same line
    assert np.abs(fit.curve.poles[:, 1]).max() < 1e-6


def test_repeated_consecutive_points_are_dropped():
    X = noisy_stroke(40)
    Xr = np.repeat(X, 3, axis=0)
    a, b = fit_stroke(X, level=2), fit_stroke(Xr, level=2)
    assert b.dropped_duplicates == 80
    assert np.allclose(a.curve.poles, b.curve.poles, atol=1e-12)


@pytest.mark.parametrize(
    "X, match",
    [
        (np.zeros((3, 2)) + [[0, 0], [1, 0], [2, 0]], "at least 4 distinct"),
        (np.ones((10, 2)), "all points are equal"),
        ([[0, 0], [1, np.nan], [2, 0], [3, 1]], "not finite"),
        ([[0, 0], [1, np.inf], [2, 0], [3, 1]], "not finite"),
        (np.zeros((5, 4)), "shape"),
        ([[0, 0], [0, 0], [1, 1], [1, 1], [2, 2]], "at least 4 distinct"),
        ("text", "numbers|shape"),
    ],
)
def test_bad_points_get_clear_errors(X, match):
    with pytest.raises(CurveError, match=match):
        fit_stroke(X)


def test_bad_level():
    with pytest.raises(CurveError, match="level"):
        fit_stroke(noisy_stroke(50), level=-1)
    with pytest.raises(CurveError, match="level"):
        fit_stroke(noisy_stroke(50), level=2.5)


@settings(max_examples=40, deadline=None)
@given(
    pts=arrays(np.float64, st.tuples(st.integers(4, 120), st.just(2)),
               elements=st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)),
    level=st.one_of(st.none(), st.integers(0, 6)),
)
def test_property_random_strokes_fit_or_fail_clearly(pts, level):
    try:
        fit = fit_stroke(pts, level=level)
    except CurveError as err:
        assert "distinct" in str(err) or "equal" in str(err)
        return
    assert np.all(np.isfinite(fit.curve.poles))
    assert np.allclose(fit.curve(0.0), fit.points[0], atol=1e-9 * (1 + np.abs(pts).max()))
    assert np.allclose(fit.curve(1.0), fit.points[-1], atol=1e-9 * (1 + np.abs(pts).max()))
    if not fit.regularised:
        # first-order optimality: the residual is orthogonal to every free basis function
        B = cox_de_boor(uniform_level_knots(fit.level), 3, fit.params)
        g = B[:, 1:-1].T @ (fit.curve(fit.params) - fit.points)
        scale = np.abs(B[:, 1:-1]).sum() * (1 + np.abs(pts).max())
        assert np.abs(g).max() <= 1e-8 * scale
