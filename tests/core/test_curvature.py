"""Curvature, arc length and combs against closed forms (circle: 1/r; parabola y = a x^2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots
from sketchwb_core.curvature import arc_length, auto_scale, comb, curvature, curvature_vector, signed_curvature


def circle(r: float, centre=(0.0, 0.0), dim: int = 2) -> BSplineCurve:
    """The full circle as the standard rational quadratic NURBS (9 poles, weights 1, 1/sqrt2)."""
    w = math.sqrt(0.5)
    sq = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
    P = r * sq + np.asarray(centre)
    if dim == 3:
        P = np.c_[P, np.full(9, 2.0)]
    knots = [0, 0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1, 1]
    return BSplineCurve(2, knots, P, [1, w, 1, w, 1, w, 1, w, 1])


def parabola(a: float, x0: float, x1: float) -> BSplineCurve:
    """y = a x^2 on [x0, x1] as a quadratic Bezier; parameter u in [0, 1], x linear in u."""
    xm = 0.5 * (x0 + x1)
    P = [[x0, a * x0**2], [xm, a * x0 * x1], [x1, a * x1**2]]
    return BSplineCurve(2, [0, 0, 0, 1, 1, 1], P)


def parabola_k(a, x):
    return 2 * a / (1 + 4 * a**2 * x**2) ** 1.5


def parabola_s(a, x):
    """Arc length from 0 to x of y = a x^2 (closed form)."""
    q = 2 * a * x
    return (q * np.sqrt(1 + q**2) + np.arcsinh(q)) / (4 * a)


@pytest.mark.parametrize("r", [0.5, 3.0, 120.0])
def test_circle_curvature_is_one_over_r(r):
    c = circle(r, (4.0, -1.0))
    u = np.linspace(0, 1, 97)
    np.testing.assert_allclose(curvature(c, u), 1 / r, rtol=1e-11)
    np.testing.assert_allclose(signed_curvature(c, u), 1 / r, rtol=1e-11)  # counter-clockwise: left turn
    # kappa N points to the centre, length 1/r
    P = c(u)
    kN = curvature_vector(c, u)
    np.testing.assert_allclose(P + kN / np.sum(kN**2, axis=1)[:, None] ** 0.5 * r, np.tile([4.0, -1.0], (97, 1)),
                               atol=1e-9 * r)


def test_space_circle_and_reversed_sign():
    c3 = circle(2.0, dim=3)
    np.testing.assert_allclose(curvature(c3, np.linspace(0, 1, 33)), 0.5, rtol=1e-11)
    np.testing.assert_allclose(signed_curvature(c3, [0.1, 0.6]), 0.5, rtol=1e-11)  # z constant: plane
    rev = BSplineCurve(2, 1 - circle(2.0).knots[::-1], circle(2.0).poles[::-1], circle(2.0).weights[::-1])
    np.testing.assert_allclose(signed_curvature(rev, [0.3]), -0.5, rtol=1e-11)


def test_parabola_curvature_and_arc_length_closed_form():
    a = 0.7
    c = parabola(a, -2.0, 3.0)
    u = np.linspace(0, 1, 101)
    x = -2.0 + 5.0 * u
    np.testing.assert_allclose(signed_curvature(c, u), parabola_k(a, x), rtol=1e-12)
    np.testing.assert_allclose(arc_length(c, u), parabola_s(a, x) - parabola_s(a, -2.0), rtol=1e-10)


def test_line_has_zero_curvature_and_cubic_parabola_on_uniform_knots():
    line = BSplineCurve(3, uniform_knots(4), np.c_[np.linspace(0, 7, 7), np.linspace(1, 2, 7)])
    assert np.allclose(curvature(line, np.linspace(0, 1, 20)), 0.0, atol=1e-14)
    # the parabola as a cubic Bezier (exact degree elevation of the quadratic)
    a = 0.3
    P = parabola(a, -1.0, 2.0).poles
    Q = np.array([P[0], P[0] / 3 + 2 * P[1] / 3, 2 * P[1] / 3 + P[2] / 3, P[2]])
    cub = BSplineCurve(3, uniform_knots(1), Q)
    u = np.linspace(0.0, 1.0, 9)
    np.testing.assert_allclose(signed_curvature(cub, u), parabola_k(a, -1.0 + 3.0 * u), rtol=1e-12)


def test_comb_teeth_are_equally_spaced_in_arc_length_and_point_away_from_the_centre():
    r = 5.0
    c = circle(r)
    cb = comb(c, 41, scale=10.0)
    assert cb.base.shape == (41, 2) and cb.tips.shape == (41, 2)
    np.testing.assert_allclose(np.diff(cb.arc_length), 2 * math.pi * r / 40, rtol=1e-9)
    # equal arc steps on a circle: equal angles between consecutive bases
    ang = np.unwrap(np.arctan2(cb.base[:, 1], cb.base[:, 0]))
    np.testing.assert_allclose(np.diff(ang), 2 * math.pi / 40, rtol=1e-6)
    # tips at radius r + scale / r, outside the circle
    np.testing.assert_allclose(np.linalg.norm(cb.tips, axis=1), r + 10.0 / r, rtol=1e-9)


def test_parabola_comb_tip_lengths():
    a = 1.5
    c = parabola(a, -1.0, 1.0)
    cb = comb(c, 64, scale=0.2)
    X = cb.base[:, 0]
    np.testing.assert_allclose(np.linalg.norm(cb.tips - cb.base, axis=1), 0.2 * parabola_k(a, X), rtol=1e-9)
    # the parabola opens upwards: the teeth point down (away from the centre of curvature)
    assert np.all(cb.tips[:, 1] < cb.base[:, 1])
    np.testing.assert_allclose(cb.arc_length[-1], parabola_s(a, 1.0) - parabola_s(a, -1.0), rtol=1e-9)


@pytest.mark.parametrize("r", [0.05, 2.0, 300.0])
def test_auto_scale_circle_teeth_are_a_fifth_of_the_diagonal(r):
    # circle of radius r: kappa = 1/r, bounding-box diagonal 2 sqrt(2) r; rule: tooth = 0.2 * diagonal
    c = circle(r, (7.0, -3.0))
    s = auto_scale([c])
    np.testing.assert_allclose(s, 0.2 * 2 * math.sqrt(2) * r * r, rtol=1e-6)
    cb = comb(c, 16, scale=s)
    np.testing.assert_allclose(np.linalg.norm(cb.tips - cb.base, axis=1), 0.2 * 2 * math.sqrt(2) * r, rtol=1e-6)
    line = BSplineCurve(3, uniform_knots(1), [[0, 0], [1, 0], [2, 0], [3, 0]])
    assert auto_scale([line]) == 1.0


def test_auto_scale_ignores_a_short_spike():
    # a big circle (r = 10) and, inside it, a tiny one (r = 0.1, 1 % of the total length): the 95th
    # percentile of the curvature over arc length is the big circle's 1/10, the box is the big one's
    big, tiny = circle(10.0), circle(0.1, (2.0, 1.0))
    s = auto_scale([big, tiny])
    np.testing.assert_allclose(s * (1 / 10.0), 0.2 * 2 * math.sqrt(2) * 10.0, rtol=1e-6)
    # the maximum rule would have made every big-circle tooth 100 times shorter
    assert s > 50 * auto_scale([big, tiny], percentile=100.0)
    # straight but for a short bend: the bend sets the scale (not 1)
    arc = parabola(5.0, -0.02, 0.02)
    seg = BSplineCurve(1, [0, 0, 1, 1], [[0.02, 0.002], [40.0, 0.002]])
    kmax = parabola_k(5.0, 0.0)
    D = float(np.hypot(40.0 + 0.02, 0.002))
    np.testing.assert_allclose(auto_scale([seg, arc]), 0.2 * D / kmax, rtol=1e-3)


def test_bad_input_is_refused_clearly():
    c = circle(1.0)
    with pytest.raises(CurveError, match="teeth"):
        comb(c, 1)
    with pytest.raises(CurveError, match="teeth"):
        comb(c, 2.5)
    with pytest.raises(CurveError, match="scale"):
        comb(c, 10, scale=float("nan"))
    with pytest.raises(CurveError, match="range"):
        curvature(c, [1.5])
    with pytest.raises(CurveError, match="finite"):
        curvature(c, [float("nan")])
    # zero speed: all poles equal at the start (a degenerate parametrisation)
    cusp = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0], [0, 0], [1, 1], [2, 0]])
    with pytest.raises(CurveError, match="singular"):
        curvature(cusp, [0.0])
    helix_like = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0, 0], [1, 0, 1], [1, 1, 2], [0, 1, 3]])
    with pytest.raises(CurveError, match="plane curve"):
        signed_curvature(helix_like, [0.5])
    with pytest.raises(CurveError, match="BSplineCurve"):
        curvature("circle", [0.5])
