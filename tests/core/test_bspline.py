"""The curve value type: validation, evaluation against Cox-de Boor, JSON."""

import json

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, CurveError, clamped_knots, uniform_knots
from oracles import cox_de_boor, cox_de_boor_derivative


def random_curve(rng, degree=3, n=9, dim=2, a=-2.0, b=5.0, weights=False):
    inner = np.sort(rng.uniform(a, b, n - degree - 1))
    t = clamped_knots(np.r_[a, inner, b], degree)
    w = rng.uniform(0.5, 2.0, n) if weights else None
    return BSplineCurve(degree, t, rng.normal(size=(n, dim)), w)


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
@pytest.mark.parametrize("dim", [2, 3])
def test_evaluation_matches_cox_de_boor(degree, dim):
    rng = np.random.default_rng(degree * 10 + dim)
    c = random_curve(rng, degree, n=degree + 6, dim=dim)
    x = np.linspace(*c.domain, 101)
    ref = cox_de_boor(c.knots, degree, x) @ c.poles
    assert np.allclose(c(x), ref, atol=1e-12)
    for nu in range(1, degree):
        ref = cox_de_boor_derivative(c.knots, degree, x, nu) @ c.poles
        assert np.allclose(c(x, nu), ref, rtol=1e-9, atol=1e-9)
        assert np.allclose(c.derivative(nu)(x), ref, rtol=1e-9, atol=1e-9)


def test_rational_evaluation_and_derivative():
    rng = np.random.default_rng(3)
    c = random_curve(rng, 3, 8, 2, weights=True)
    assert c.is_rational
    x = np.linspace(*c.domain, 51)
    N = cox_de_boor(c.knots, 3, x)
    w = c.weights
    ref = (N @ (c.poles * w[:, None])) / (N @ w)[:, None]
    assert np.allclose(c(x), ref, atol=1e-12)
    # derivative against a central difference of the exact rational formula
    h = 1e-6
    xi = x[1:-1]
    num = lambda s: (cox_de_boor(c.knots, 3, s) @ (c.poles * w[:, None])) / (cox_de_boor(c.knots, 3, s) @ w)[:, None]
    fd = (num(xi + h) - num(xi - h)) / (2 * h)
    assert np.allclose(c(xi, 1), fd, rtol=1e-5, atol=1e-5)
    with pytest.raises(CurveError, match="rational"):
        c.derivative()
    with pytest.raises(CurveError, match="non-rational"):
        c.require_polynomial("knot removal")


def test_quarter_circle_is_exact():
    s = np.sqrt(0.5)
    c = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, s, 1])
    p = c(np.linspace(0, 1, 50))
    assert np.allclose(np.linalg.norm(p, axis=1), 1.0, atol=1e-14)


@pytest.mark.parametrize(
    "args, match",
    [
        ((0, uniform_knots(1), np.zeros((4, 2))), "degree"),
        ((3, uniform_knots(1), np.zeros((4, 4))), "shape"),
        ((3, uniform_knots(2), np.zeros((4, 2))), "len\\(knots\\)"),
        ((3, [0, 0, 0, 0, 1, 1, 1, 0.5], np.zeros((4, 2))), "non-decreasing"),
        ((3, [0, 0, 0, 0.1, 1, 1, 1, 1], np.zeros((4, 2))), "clamped"),
        ((3, uniform_knots(1), [[0, 0], [1, np.nan], [2, 0], [3, 0]]), "NaN"),
        ((3, uniform_knots(1), np.zeros((4, 2)), [1, 1, -1, 1]), "positive"),
        ((3, [0, 0, 0, 0, 0, 0, 0, 0], np.zeros((4, 2))), "empty"),
        ((3, [0, 0, 0, 0, .5, .5, .5, .5, 1, 1, 1, 1], np.zeros((8, 2))), "multiplicity"),
        ((3, uniform_knots(1), "abc"), "numbers"),
    ],
)
def test_invalid_curves_are_refused_clearly(args, match):
    with pytest.raises(CurveError, match=match):
        BSplineCurve(*args)


def test_json_round_trip_and_reparametrisation():
    rng = np.random.default_rng(5)
    c = random_curve(rng, 3, 10, 3, weights=True)
    d = BSplineCurve.from_dict(json.loads(c.to_json()))
    assert np.array_equal(d.knots, c.knots) and np.array_equal(d.poles, c.poles)
    assert np.array_equal(d.weights, c.weights)
    r = c.reparametrized(0.0, 1.0)
    x = np.linspace(0, 1, 40)
    a, b = c.domain
    assert np.allclose(r(x), c(a + x * (b - a)), atol=1e-12)
    with pytest.raises(CurveError, match="missing poles"):
        BSplineCurve.from_dict({"degree": 3, "knots": [0, 1]})


def test_curves_are_immutable():
    c = BSplineCurve(3, uniform_knots(1), np.zeros((4, 2)))
    with pytest.raises(ValueError):
        c.poles[0, 0] = 1.0
