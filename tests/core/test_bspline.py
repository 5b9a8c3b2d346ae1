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


@pytest.mark.parametrize("rational", [False, True])
def test_reversed_is_the_curve_run_backwards(rational):
    rng = np.random.default_rng(4)
    knots = np.r_[[0.5] * 4, 0.9, 1.3, 1.3, 2.0, [2.5] * 4]
    P = rng.standard_normal((8, 3))
    w = rng.uniform(0.5, 2.0, 8) if rational else None
    c = BSplineCurve(3, knots, P, w)
    r = c.reversed()
    assert r.domain == c.domain
    u = np.linspace(0.5, 2.5, 41)
    np.testing.assert_allclose(r(u), c(3.0 - u), atol=1e-12)  # r(u) = c(a + b - u)
    np.testing.assert_allclose(r(u, 1), -c(3.0 - u, 1), atol=1e-10)
    BSplineCurve(r.degree, r.knots, r.poles, r.weights)  # a valid curve for the checked constructor
    rr = r.reversed()
    np.testing.assert_allclose(rr.knots, c.knots, rtol=0, atol=1e-15)  # a + b - (a + b - t): round-off only
    np.testing.assert_array_equal(rr.poles, c.poles)


def test_curves_are_immutable():
    c = BSplineCurve(3, uniform_knots(1), np.zeros((4, 2)))
    with pytest.raises(ValueError):
        c.poles[0, 0] = 1.0


# ------------------------------------------------------------------ magnitudes
def test_documented_examples_run():
    import doctest

    import sketchwb_core.bspline as mod

    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 2 and result.failed == 0


@pytest.mark.parametrize("value", [3.0, 1.0, 0.75, 1e300, 1.7e308, 1e-300, 5e-324, -6.0])
def test_magnitude_scale_is_the_power_of_two_just_below(value):
    from sketchwb_core.bspline import magnitude_scale

    s = magnitude_scale([value, 0.0])
    k = np.log2(s)
    assert k == int(k)  # a power of two
    if abs(value) >= 2.0**-1022:
        assert 1.0 <= abs(value) / s < 2.0
    else:  # subnormal: the smallest normal power of two, so that 1 / s is finite (and exact)
        assert s == 2.0**-1022 and np.isfinite(1.0 / s) and (value / s) * s == value
    assert magnitude_scale([0.0, 0.0]) == 1.0 and magnitude_scale([]) == 1.0


def test_norms_and_diagonals_do_not_overflow():
    from sketchwb_core.bspline import bounding_diagonal, row_norms, scale_back

    v = np.array([[3.0, 4.0], [1.0, 0.0]])
    big = 2.0**1000
    assert np.array_equal(row_norms(v * big), row_norms(v) * big)  # 5 * 2**1000 is finite
    assert bounding_diagonal(v * big) == bounding_diagonal(v) * big
    assert bounding_diagonal([[-1.5e308, 0.0], [1.5e308, 0.0]]) == float("inf")  # beyond the range: inf, honestly
    with pytest.raises(CurveError, match="not finite"):
        scale_back([1e300], 1e10, "the result")


def test_scaled_curves_and_points():
    rng = np.random.default_rng(4)
    c = random_curve(rng, weights=True)
    s = c.scaled(2.0**-700)
    u = np.linspace(*c.domain, 33)
    assert np.array_equal(s(u), c(u) * 2.0**-700)  # weights scaled by a power of two inside: the same curve
    assert not c.is_point()
    P = BSplineCurve(2, [0, 0, 0, 1, 1, 1], np.full((3, 2), 1e200))
    assert P.is_point() and P.extent == 0.0
    near = BSplineCurve(1, [0, 0, 1, 1], [[1e5, 0.0], [1e5 + 1e-9, 0.0]])
    assert near.is_point()  # 1e-14 of its magnitude apart: rounding
    assert not BSplineCurve(1, [0, 0, 1, 1], [[1e5, 0.0], [1e5 + 1e-3, 0.0]]).is_point()


def test_subnormal_knot_spans_are_refused():
    # the basis functions divide by the spans: on a subnormal one every value is NaN
    with pytest.raises(CurveError, match="knot spans must be 0 or at least"):
        BSplineCurve(2, [0, 0, 0, 1e-310, 1e-310, 1e-310], [[0, 0], [1, 0], [0, 1]])
    tiny = BSplineCurve(2, [0, 0, 0, 1e-30, 1e-30, 1e-30], [[0, 0], [1, 0], [0, 1]])
    assert np.all(np.isfinite(tiny(np.linspace(0, 1e-30, 9))))


# ------------------------------------------------- extreme parameter ranges (fuzz)
@pytest.mark.parametrize("knots", [
    [0, 0, 3.33e299, 6.67e299, 1e300, 1e300],   # tests/fuzz test_remove_knots_tol: LinAlgError in the refit
    [1e300, 1e300, 1.5e300, 2e300, 2e300],
    [0, 0, 1e-300 / 3, 2e-300 / 3, 1e-300, 1e-300],  # "data must be finite" in the certified distance
    [-1e31, -1e31, 0, 1, 1],
])
def test_extreme_parameter_ranges_are_refused_in_one_line(knots):
    n = len(knots) - 2
    poles = np.zeros((n, 2))
    poles[-1, 1] = 1e20
    with pytest.raises(CurveError, match=r"knots must lie within|parameter range .* is shorter") as err:
        BSplineCurve(1, knots, poles)
    assert "\n" not in str(err.value) and "reparametrise" in str(err.value)


def test_parameter_ranges_at_the_limits_are_accepted():
    for a, b in [(0.0, 1e30), (-1e30, 1e30), (0.0, 1e-30), (5.0, 5.0 + 1e-6)]:
        c = BSplineCurve(1, [a, a, b, b], [[0, 0], [1, 1]])
        assert np.all(np.isfinite(c(np.linspace(a, b, 5))))


def test_rational_weights_far_apart_split_to_finite_curves():
    # tests/fuzz test_split_curve: weights 1 and 1.8e288 with a pole at 1e20 overflowed
    # the homogeneous form (w P) of knot insertion: the segment had infinite poles
    from sketchwb_core.splitting import split_curve

    n = 19
    P = np.zeros((n, 3))
    P[-1, 2] = 1e20
    w = np.ones(n)
    w[-1] = 1.7976931348623158e288
    with pytest.raises(CurveError, match=r"the weights span a factor 2\*\*958 .* more than 2\*\*500"):
        BSplineCurve(1, uniform_knots(n - 1, 1), P, w)  # derivatives (w**2) could not be formed
    w[-1] = 1e140  # far apart still, within the range: weight x pole 1e160
    c = BSplineCurve(1, uniform_knots(n - 1, 1), P, w)
    for cuts in ([], [0.5], [0.97, 0.3]):
        segs = split_curve(c, cuts)
        assert len(segs) == len(cuts) + 1
        for s in segs:
            assert np.all(np.isfinite(s.poles)) and np.all(np.isfinite(s.weights)) and np.all(s.weights > 0)
            u = np.linspace(*s.domain, 7)
            assert np.allclose(s(u), c(u), rtol=1e-12, atol=1e20 * 1e-12)


def test_weights_that_cannot_be_evaluated_are_refused():
    with pytest.raises(CurveError, match="weights span"):
        BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1e300, 1e300]], [1e-300, 1e300])


def test_ordinary_rational_curves_keep_their_weights_through_insertion():
    from sketchwb_core.knot_insertion import homogeneous, insert_knot

    c = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, 0.5**0.5, 1])
    assert np.array_equal(homogeneous(c)[:, -1], c.weights)
    d = insert_knot(c, 0.5)
    assert d.weights[0] == 1.0 and d.weights[-1] == 1.0
