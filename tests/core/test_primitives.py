"""Primitive fits and the classification of a segment, against closed forms and known truth."""

import math

import numpy as np
import pytest

from sketchwb_core.bspline import CurveError
from sketchwb_core.primitives import (Arc, BSpline, Circle, Line, circle_arc, classify_segment, estimate_noise,
                                      fit_circle, fit_closed_curve, fit_line, point_distances, stroke_tolerance)


def test_line_fit_is_the_closed_form_total_least_squares_line():
    rng = np.random.default_rng(0)
    t = rng.uniform(-5, 5, 200)
    X = np.c_[2 + t * math.cos(0.7), -1 + t * math.sin(0.7)] + rng.normal(0, 0.1, (200, 2))
    c, d = fit_line(X)
    # closed form: the principal direction angle is 0.5 atan2(2 Sxy, Sxx - Syy)
    m = X.mean(axis=0)
    Y = X - m
    theta = 0.5 * math.atan2(2 * np.sum(Y[:, 0] * Y[:, 1]), np.sum(Y[:, 0] ** 2) - np.sum(Y[:, 1] ** 2))
    assert np.allclose(c, m)
    assert abs(abs(d @ [math.cos(theta), math.sin(theta)]) - 1) < 1e-12
    # and no other direction through the centroid has a smaller sum of squared distances
    def ssd(a):
        n = np.array([-math.sin(a), math.cos(a)])
        return float(np.sum((Y @ n) ** 2))
    best = min(np.linspace(0, math.pi, 3601), key=ssd)
    assert ssd(math.atan2(d[1], d[0])) <= ssd(best) + 1e-9


def test_line_direction_follows_the_drawing_order():
    _, d = fit_line([[3, 3], [2, 2], [1, 1], [0, 0]])
    assert d @ [-1, -1] > 0


def test_circle_fit_is_exact_on_exact_points_even_on_a_short_arc():
    a = np.linspace(0.3, 0.9, 15)  # 34 degrees of arc
    c, r = fit_circle(np.c_[-4 + 7 * np.cos(a), 11 + 7 * np.sin(a)])
    assert np.allclose(c, [-4, 11], atol=1e-9) and abs(r - 7) < 1e-9


def test_circle_fit_minimises_the_geometric_distances():
    rng = np.random.default_rng(2)
    a = rng.uniform(0, 2.5, 60)
    X = np.c_[np.cos(a), np.sin(a)] * 3 + rng.normal(0, 0.05, (60, 2))
    c, r = fit_circle(X)

    def cost(cx, cy, rr):
        return float(np.sum((np.hypot(X[:, 0] - cx, X[:, 1] - cy) - rr) ** 2))

    base = cost(*c, r)
    # a brute-force neighbourhood never does better
    for dx in (-1e-3, 0, 1e-3):
        for dy in (-1e-3, 0, 1e-3):
            for dr in (-1e-3, 0, 1e-3):
                assert cost(c[0] + dx, c[1] + dy, r + dr) >= base - 1e-12


def test_circle_fit_refuses_collinear_points():
    with pytest.raises(CurveError, match="line"):
        fit_circle(np.c_[np.arange(10.0), 2 * np.arange(10.0)])


def test_bad_points_are_named():
    with pytest.raises(CurveError, match="plane points"):
        fit_line(np.zeros((4, 3)))
    with pytest.raises(CurveError, match="finite"):
        fit_circle([[0, 0], [1, np.nan], [2, 0]])
    with pytest.raises(CurveError, match="at least 3"):
        fit_circle([[0, 0], [1, 1]])


def test_arc_from_points_keeps_the_drawing_direction():
    a = np.linspace(1.0, -0.5, 20)  # decreasing angle: clockwise with y up
    arc = circle_arc(np.c_[np.cos(a), np.sin(a)], np.zeros(2), 1.0)
    assert not arc.ccw and arc.sweep == pytest.approx(-1.5)
    assert np.allclose(arc.vertex("start"), [math.cos(1.0), math.sin(1.0)])
    # the tangent at the start points along the drawing
    step = np.array([math.cos(0.99), math.sin(0.99)]) - np.array([math.cos(1.0), math.sin(1.0)])
    assert arc.tangent("start") @ step > 0


def test_arc_distances_are_radial_inside_the_sweep_and_to_the_ends_outside():
    arc = Arc(np.zeros(2), 2.0, 0.0, math.pi / 2, True)
    d = arc.distances(np.array([[3.0 / math.sqrt(2), 3.0 / math.sqrt(2)], [0.0, -2.0]]))
    assert d[0] == pytest.approx(1.0)
    assert d[1] == pytest.approx(math.hypot(2.0, 2.0))  # nearest end is (2, 0)


def test_point_distances_to_a_polyline_match_brute_force():
    rng = np.random.default_rng(4)
    P = np.cumsum(rng.normal(0, 1, (30, 2)), axis=0)
    X = rng.normal(0, 3, (50, 2))
    got = point_distances(X, P)
    ref = [min(Line(P[i], P[i + 1]).distances(x[None, :])[0] for i in range(len(P) - 1)) for x in X]
    # the nearest vertex's two edges hold the nearest point except in rare layouts; never below the truth
    assert np.all(got >= np.array(ref) - 1e-12)
    assert np.mean(np.isclose(got, ref)) > 0.9


def test_noise_estimate_recovers_the_noise_of_a_smooth_stroke():
    from sketchwb_core.fitting import chord_parameters, fit_stroke
    from sketchwb_core.smoothing import tremor_filter

    rng = np.random.default_rng(5)
    t = np.linspace(0, 1, 800)
    X = np.c_[300 * t, 80 * np.sin(2 * t)] + rng.normal(0, 0.7, (800, 2))
    fit = fit_stroke(X)
    curve, _ = tremor_filter(fit)
    sigma = estimate_noise(X, curve, chord_parameters(X))
    assert 0.5 < sigma < 0.9


def test_tolerance_takes_the_larger_of_noise_and_size():
    assert stroke_tolerance(1.0, 100.0, 4.0, 0.025) == 4.0
    assert stroke_tolerance(0.1, 100.0, 4.0, 0.025) == 2.5
    with pytest.raises(CurveError):
        stroke_tolerance(0.0, 100.0, 4.0, 0.0)


def noisy(X, sigma=0.3, seed=0):
    return X + np.random.default_rng(seed).normal(0, sigma, X.shape)


def test_a_slightly_bent_line_stays_a_line():
    t = np.linspace(0, 1, 120)
    X = noisy(np.c_[200 * t, 3 * np.sin(np.pi * t)])  # sagitta 1.5% of the length
    cls = classify_segment(X, tol=0.025 * 200)
    assert cls.primitive.type == "line"
    assert cls.max_residuals["line"] <= cls.tolerance


def test_an_arc_stays_an_arc_with_its_centre_and_radius():
    a = np.linspace(0.2, 2.2, 120)
    X = noisy(np.c_[50 + 40 * np.cos(a), 20 + 40 * np.sin(a)], 0.2)
    cls = classify_segment(X, tol=2.0)
    arc = cls.primitive
    assert arc.type == "arc" and arc.ccw
    assert np.allclose(arc.center, [50, 20], atol=0.5) and abs(arc.radius - 40) < 0.5
    assert abs(arc.sweep - 2.0) < 0.05


def test_a_real_s_curve_stays_a_free_curve_within_the_tolerance():
    t = np.linspace(0, 1, 200)
    X = noisy(np.c_[300 * t, 60 * np.sin(2 * np.pi * t)], 0.3)
    tol = 0.025 * float(np.hypot(*np.ptp(X, axis=0)))
    cls = classify_segment(X, tol=tol)
    assert cls.primitive.type == "bspline"
    assert "line" not in cls.admissible and "arc" not in cls.admissible
    # the fewest poles within the tolerance: far fewer than the fit's, and every sample within it
    assert cls.primitive.curve.n_poles <= 16
    assert float(cls.primitive.distances(X).max()) <= tol


def test_closed_free_curve_is_periodic_and_within_the_tolerance():
    a = np.linspace(0, 2 * math.pi, 200)[:-1]
    X = np.c_[3 * np.cos(a), np.sin(a) + 0.3 * np.sin(3 * a)]
    curve, Q = fit_closed_curve(np.r_[X, X[:1]], 0.01)
    ends = curve(np.array([0.0, 1.0]))
    assert np.allclose(ends[0], ends[1], atol=1e-12)
    for nu in (1, 2):  # the seam is C2 (the curve came from a periodic fit)
        d = curve(np.array([0.0, 1.0]), nu)
        assert np.allclose(d[0], d[1], rtol=1e-8, atol=1e-8 * np.abs(d).max())
    assert float(point_distances(X, curve(np.linspace(0, 1, 4000))).max()) <= 0.01
    # the periodic poles describe the same curve: the uniform cubic B-spline basis by hand
    m = len(Q)
    x = 0.37 * m
    i = int(x)
    f = x - i
    w = np.array([(1 - f) ** 3, 3 * f**3 - 6 * f**2 + 4, -3 * f**3 + 3 * f**2 + 3 * f + 1, f**3]) / 6
    p = sum(w[j] * Q[(i + j) % m] for j in range(4))  # on [i, i + 1): poles i .. i + 3
    assert np.allclose(p, curve(np.array([0.37]))[0], atol=1e-9)
    assert BSpline(curve, True, Q).to_dict()["periodic_knots"] == list(map(float, range(m + 1)))


def test_to_dict_shapes():
    assert Line(np.zeros(2), np.ones(2)).to_dict() == {"type": "line", "start": [0.0, 0.0], "end": [1.0, 1.0]}
    d = Arc(np.zeros(2), 1.0, 0.0, math.pi / 2, True).to_dict()
    assert d["type"] == "arc" and d["end"] == pytest.approx([0.0, 1.0]) and d["mid"] == pytest.approx(
        [math.sqrt(0.5), math.sqrt(0.5)])
    assert Circle(np.zeros(2), 2.0).to_dict() == {"type": "circle", "center": [0.0, 0.0], "radius": 2.0}


@pytest.mark.parametrize("name", ["sketchwb_core.primitives", "sketchwb_core.stroke_sketch"])
def test_docstring_examples_run_as_written(name):
    import doctest
    import importlib

    mod = importlib.import_module(name)
    res = doctest.testmod(mod, optionflags=doctest.NORMALIZE_WHITESPACE | doctest.ELLIPSIS)
    assert res.attempted > 0 and res.failed == 0
