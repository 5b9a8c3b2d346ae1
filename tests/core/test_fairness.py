"""The fairness report against closed forms and an independent dense evaluation.

The reference curvature here comes from the Cox-de Boor basis of ``oracles`` (no
scipy spline, no project code), derivatives by the quotient rule for rational
curves; counts come from sign changes of finite differences on a grid of
200,001 parameters, positions from the closed forms where there are some.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots
from sketchwb_core.fairness import fairness_report

from oracles import cox_de_boor_derivative

DENSE = 200_001


# ------------------------------------------------------------ reference
def dense_derivatives(c: BSplineCurve, u: np.ndarray, upto: int = 3) -> list[np.ndarray]:
    """Points and derivatives 1..upto from the Cox-de Boor basis (quotient rule if rational)."""
    w = np.ones(c.n_poles) if c.weights is None else np.asarray(c.weights, float)
    H = [cox_de_boor_derivative(c.knots, c.degree, u, k) @ np.c_[c.poles * w[:, None], w] for k in range(upto + 1)]
    A = [h[:, :-1] for h in H]
    W = [h[:, -1:] for h in H]
    out: list[np.ndarray] = []
    for k in range(upto + 1):
        v = A[k].copy()
        for i in range(1, k + 1):
            v -= math.comb(k, i) * W[i] * out[k - i]
        out.append(v / W[0])
    return out


def dense_curvature(c: BSplineCurve, u: np.ndarray) -> np.ndarray:
    """Signed curvature of a 2-D curve, unsigned of a 3-D one."""
    _, d1, d2 = dense_derivatives(c, u, 2)
    if c.dim == 2:
        return (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.linalg.norm(d1, axis=1) ** 3
    return np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3


def dense_turns(k: np.ndarray, floor: float) -> int:
    """Direction changes of ``k`` on a grid, steps below ``floor`` ignored."""
    d = np.diff(k)
    s = np.sign(d[np.abs(d) > floor])
    return int(np.sum(s[1:] != s[:-1]))


def rotation(ax: float, ay: float) -> np.ndarray:
    rx = np.array([[1, 0, 0], [0, math.cos(ax), -math.sin(ax)], [0, math.sin(ax), math.cos(ax)]])
    ry = np.array([[math.cos(ay), 0, math.sin(ay)], [0, 1, 0], [-math.sin(ay), 0, math.cos(ay)]])
    return ry @ rx


# ------------------------------------------------------------ curves
def circle(r: float, centre=(0.0, 0.0)) -> BSplineCurve:
    w = math.sqrt(0.5)
    sq = np.array([[1, 0], [1, 1], [0, 1], [-1, 1], [-1, 0], [-1, -1], [0, -1], [1, -1], [1, 0]], float)
    return BSplineCurve(2, [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4], r * sq + np.asarray(centre),
                        [1, w, 1, w, 1, w, 1, w, 1])


def ellipse(a: float, b: float, start_deg: float = 10.0) -> BSplineCurve:
    """Three 120-degree rational quadratic arcs of the unit circle from ``start_deg``, stretched by (a, b)."""
    ang = np.deg2rad(start_deg + 60.0 * np.arange(7))
    w = math.cos(math.radians(60.0))
    P = np.c_[np.cos(ang), np.sin(ang)]
    P[1::2] /= w
    return BSplineCurve(2, [0, 0, 0, 1, 1, 2, 2, 3, 3, 3], P * [a, b], [1, w, 1, w, 1, w, 1])


def arc(r: float, centre, a0: float, a1: float) -> BSplineCurve:
    """A circular arc (counter-clockwise from angle a0 to a1 < a0 + pi) as one rational quadratic."""
    half = 0.5 * (a1 - a0)
    w = math.cos(half)
    c = np.asarray(centre, float)
    p0 = c + r * np.array([math.cos(a0), math.sin(a0)])
    p2 = c + r * np.array([math.cos(a1), math.sin(a1)])
    pm = c + r / w * np.array([math.cos(a0 + half), math.sin(a0 + half)])
    return BSplineCurve(2, [0, 0, 0, 1, 1, 1], [p0, pm, p2], [1, w, 1])


def bezier_graph(coeffs, x0: float = 0.0, x1: float = 1.0) -> BSplineCurve:
    """The graph y = sum coeffs[i] x**i (a cubic) for x in [x0, x1] as a cubic Bezier with x linear in u."""
    xs = np.linspace(x0, x1, 4)
    ys = np.polynomial.polynomial.polyval(xs, coeffs)
    u = np.linspace(0.0, 1.0, 4)
    M = np.array([[math.comb(3, j) * t**j * (1 - t) ** (3 - j) for j in range(4)] for t in u])
    return BSplineCurve(3, uniform_knots(1), np.linalg.solve(M, np.c_[xs, ys]))


# ------------------------------------------------------------ circle, ellipse
@pytest.mark.parametrize("r", [0.01, 3.0, 250.0])
def test_circle_has_constant_curvature_and_no_extrema(r):
    c = circle(r, (5.0, -2.0))
    rep = fairness_report(c)
    assert rep.closed and rep.planar
    assert rep.curvature_extrema == 0 and rep.extrema == []
    assert rep.curvature_sign_changes == 0
    np.testing.assert_allclose([rep.curvature_min.curvature, rep.curvature_max.curvature], 1 / r, rtol=1e-12)
    np.testing.assert_allclose([rep.radius_min, rep.radius_max], r, rtol=1e-12)
    np.testing.assert_allclose(rep.length, 2 * math.pi * r, rtol=1e-12)
    assert rep.max_knot_jump.absolute <= 1e-12 / r and rep.max_knot_jump.angle_degrees < 1e-9
    (seam,) = rep.joins
    assert seam.g0 <= 1e-14 * r and seam.g1_degrees < 1e-9 and seam.g2_relative < 1e-12
    # the comb: 95th percentile of 1/r, teeth 0.2 of the box diagonal 2 sqrt(2) r
    np.testing.assert_allclose(rep.comb_curvature, 1 / r, rtol=1e-12)
    np.testing.assert_allclose(rep.comb_scale, 0.2 * 2 * math.sqrt(2) * r * r, rtol=1e-6)


def test_circle_in_a_tilted_plane_in_space_is_a_plane_curve():
    c = circle(2.0)
    R = rotation(0.7, -0.4)
    c3 = BSplineCurve(2, c.knots, np.c_[c.poles, np.zeros(9)] @ R.T + [1.0, 2.0, 3.0], c.weights)
    rep = fairness_report(c3)
    assert rep.planar and rep.dim == 3 and rep.torsion_sign_changes is None
    n = np.array(rep.plane_normal)
    assert abs(abs(n @ R[:, 2]) - 1) < 1e-12
    assert rep.curvature_extrema == 0 and rep.curvature_sign_changes == 0
    np.testing.assert_allclose(rep.curvature_max.curvature, 0.5, rtol=1e-12)


@pytest.mark.parametrize("start", [10.0, 0.0])
def test_ellipse_has_four_extrema_at_the_axis_ends(start):
    a, b = 3.0, 1.25
    if start == 0.0:  # the standard 9-pole circle stretched: the seam is an axis end
        c0 = circle(1.0)
        c = BSplineCurve(2, c0.knots, c0.poles * [a, b], c0.weights)
    else:  # every axis end inside a span
        c = ellipse(a, b, start)
    rep = fairness_report(c)
    assert rep.closed and rep.curvature_extrema == 4 and rep.curvature_sign_changes == 0
    got = sorted((round(e.point[0], 9), round(e.point[1], 9), e.kind) for e in rep.extrema)
    want = sorted([(-a, 0.0, "max"), (a, 0.0, "max"), (0.0, -b, "min"), (0.0, b, "min")])
    for g, w in zip(got, want):
        assert abs(g[0] - w[0]) < 1e-8 and abs(g[1] - w[1]) < 1e-8 and g[2] == w[2]
    for e in rep.extrema:
        np.testing.assert_allclose(e.curvature, a / b**2 if e.kind == "max" else b / a**2, rtol=1e-10)
    np.testing.assert_allclose(rep.curvature_max.curvature, a / b**2, rtol=1e-12)
    np.testing.assert_allclose(rep.curvature_min.curvature, b / a**2, rtol=1e-12)
    np.testing.assert_allclose(rep.radius_min, b**2 / a, rtol=1e-12)
    np.testing.assert_allclose(rep.radius_max, a**2 / b, rtol=1e-12)
    perimeter = quad(lambda t: math.hypot(a * math.sin(t), b * math.cos(t)), 0, 2 * math.pi, epsabs=0, epsrel=1e-13)[0]
    np.testing.assert_allclose(rep.length, perimeter, rtol=1e-11)


def test_open_ellipse_arc_does_not_count_its_ends():
    # from 10 to 250 degrees: the axis ends at 90 and 180 degrees are inside, the ends are not extrema
    a, b = 2.0, 1.0
    full = ellipse(a, b, 10.0)
    part = BSplineCurve(2, [0, 0, 0, 1, 1, 2, 2, 2], full.poles[:5], full.weights[:5])
    rep = fairness_report(part)
    assert not rep.closed and rep.joins == []
    assert rep.curvature_extrema == 2
    u = np.linspace(0, 2, DENSE)
    k = dense_curvature(part, u)
    assert dense_turns(k, 1e-13) == 2


# ------------------------------------------------------------ inflections
def test_cubic_graph_with_a_known_inflection():
    # y = (x - 0.5)**3 on [0, 1]: k = 6 (x - .5) / (1 + 9 (x - .5)**4)**1.5, one inflection at x = 0.5,
    # curvature extrema where d/dx of that vanishes: 1 + 9 s^4 = 6 * 9 s^4 / ... (solved numerically below)
    c = bezier_graph([-0.125, 0.75, -1.5, 1.0])
    rep = fairness_report(c)
    assert rep.curvature_sign_changes == 1
    (infl,) = rep.inflections
    assert abs(infl.u - 0.5) < 1e-12 and abs(infl.point[1]) < 1e-12

    def dk(x):  # derivative of the closed-form curvature in x
        s = x - 0.5
        return (6 * (1 + 9 * s**4) - 6 * s * 1.5 * 36 * s**3) / (1 + 9 * s**4) ** 2.5

    x_ext = [brentq(dk, 0.5 + 1e-9, 1.0, xtol=1e-15), 1.0 - brentq(dk, 0.5 + 1e-9, 1.0, xtol=1e-15)]
    assert rep.curvature_extrema == 2
    np.testing.assert_allclose(sorted(e.u for e in rep.extrema), sorted(x_ext), atol=1e-10)
    kmax = 6 * (x_ext[0] - 0.5) / (1 + 9 * (x_ext[0] - 0.5) ** 4) ** 1.5
    np.testing.assert_allclose(rep.curvature_max.curvature, kmax, rtol=1e-11)
    assert rep.curvature_min.curvature == 0.0 and math.isinf(rep.radius_max)
    assert json.loads(json.dumps(rep.to_dict(), allow_nan=False))["radius_max"] is None


def test_random_curves_against_dense_evaluation():
    rng = np.random.default_rng(4)
    for trial in range(6):
        n = 9
        P = np.cumsum(rng.normal(size=(n, 2)), axis=0)
        w = rng.uniform(0.5, 2.0, n) if trial % 2 else None
        c = BSplineCurve(3, uniform_knots(n - 3), P, w)
        rep = fairness_report(c)
        u = np.linspace(0, 1, 40001)
        k = dense_curvature(c, u)
        assert rep.curvature_extrema == dense_turns(k, 1e-12 * np.abs(k).max()), trial
        s = np.sign(k)
        assert rep.curvature_sign_changes == int(np.sum(s[1:] != s[:-1])), trial
        np.testing.assert_allclose(rep.curvature_max.curvature, np.abs(k).max(), rtol=1e-6)
        d = np.diff(k)
        turns = u[1:-1][np.sign(d[1:]) != np.sign(d[:-1])]
        for e in rep.extrema:  # each reported extremum is one of the grid's, to the grid spacing
            assert np.min(np.abs(turns - e.u)) <= 2.0 / (u.size - 1), (trial, e)
            np.testing.assert_allclose(e.curvature, dense_curvature(c, np.array([e.u]))[0], rtol=1e-9)
        for f in rep.inflections:
            assert abs(dense_curvature(c, np.array([f.u]))[0]) < 1e-9 * np.abs(k).max()


def test_space_curve_extrema_and_torsion_against_dense_evaluation():
    c = BSplineCurve(3, uniform_knots(3), [[0, 0, 0], [1, 1, 0.3], [2, 0, 1], [3, 1, 1], [4, 0, 0], [5, 1, 2]])
    rep = fairness_report(c)
    assert not rep.planar and rep.curvature_sign_changes is None and rep.inflections == []
    u = np.linspace(0, 1, DENSE)
    k = dense_curvature(c, u)
    assert rep.curvature_extrema == dense_turns(k, 1e-12)
    np.testing.assert_allclose(rep.curvature_max.curvature, k.max(), rtol=1e-8)
    np.testing.assert_allclose(rep.curvature_min.curvature, k.min(), rtol=1e-6)
    _, d1, d2, d3 = dense_derivatives(c, u, 3)
    tau = np.einsum("ij,ij->i", np.cross(d1, d2), d3)
    s = np.sign(tau)
    assert rep.torsion_sign_changes == int(np.sum(s[1:] != s[:-1])) >= 1


# ------------------------------------------------------------ knots and joins
def test_curvature_jump_at_a_knot_of_reduced_continuity():
    # two cubic Bezier pieces with a common tangent (C1 at a triple knot): the end curvatures
    # of a Bezier are (2/3) cross(P1 - P0, P2 - P1) / |P1 - P0|^3 (at its start)
    P = np.array([[0, 0], [1, 1], [2, 1.5], [3, 1.5], [4, 1.5], [5, 0.5], [6, 0]], float)
    c = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 2], P)

    def cross(a, b):
        return a[0] * b[1] - a[1] * b[0]

    k_left = (2 / 3) * cross(P[2] - P[1], P[3] - P[2]) / np.linalg.norm(P[3] - P[2]) ** 3  # at the end: reversed
    k_right = (2 / 3) * cross(P[4] - P[3], P[5] - P[4]) / np.linalg.norm(P[4] - P[3]) ** 3
    rep = fairness_report(c)
    (j,) = rep.knot_jumps
    assert j.u == 1.0 and j.angle_degrees < 1e-12
    np.testing.assert_allclose([j.left, j.right], [k_left, k_right], rtol=1e-12)
    np.testing.assert_allclose(j.absolute, abs(k_right - k_left), rtol=1e-12)
    np.testing.assert_allclose(j.relative, abs(k_right - k_left) / max(abs(k_left), abs(k_right)), rtol=1e-12)
    assert rep.max_knot_jump == j == rep.max_relative_knot_jump
    # the dense reference on both sides of the knot
    kd = dense_curvature(c, np.array([1 - 1e-7, 1 + 1e-7]))
    np.testing.assert_allclose(kd, [k_left, k_right], rtol=1e-5)


def test_a_corner_knot_reports_its_angle():
    c = BSplineCurve(1, [0, 0, 1, 2, 2], [[0, 0], [1, 0], [1, 1]])
    rep = fairness_report(c)
    assert rep.curvature_extrema == 0 and rep.curvature_max.curvature == 0.0
    (j,) = rep.knot_jumps
    np.testing.assert_allclose(j.angle_degrees, 90.0, rtol=1e-12)


def test_gaps_at_the_joins_of_a_chain():
    quarter = arc(1.0, (0, 0), 0.0, math.pi / 2)  # ends at (0, 1) heading -x, curvature +1
    g1 = BSplineCurve(1, [0, 0, 1, 1], [[0, 1], [-2, 1]])  # tangent, straight: curvature 1 -> 0
    g2 = arc(2.0, (0, -1), math.pi / 2, math.pi)  # tangent, radius 2: curvature 1 -> 0.5
    c0 = BSplineCurve(1, [0, 0, 1, 1], [[0, 1], [-1, 0]])  # a corner of 45 degrees
    gap = BSplineCurve(1, [0, 0, 1, 1], [[0, 1.01], [-2, 1.01]])  # 0.01 off
    for second, g0, angle, rel, kr in [(g1, 0, 0, 1.0, 0.0), (g2, 0, 0, 0.5, 0.5), (c0, 0, 45, 1.0, 0.0),
                                       (gap, 0.01, 0, 1.0, 0.0)]:
        rep = fairness_report([quarter, second])
        (j,) = rep.joins
        assert (j.first, j.second) == (0, 1) and not rep.closed
        np.testing.assert_allclose(j.g0, g0, atol=1e-14)
        np.testing.assert_allclose(j.g1_degrees, angle, atol=1e-10)
        np.testing.assert_allclose([j.curvature_left, j.curvature_right], [1.0, kr], atol=1e-12)
        np.testing.assert_allclose(j.g2_relative, rel, atol=1e-12)
        np.testing.assert_allclose(rep.max_g2_relative, rel, atol=1e-12)
        # the second piece given backwards: chained the right way round, the same numbers
        back = BSplineCurve(second.degree, second.knots, second.poles[::-1],
                            None if second.weights is None else second.weights[::-1])
        rb = fairness_report([quarter, back])
        assert rb.reversed == [False, True]
        np.testing.assert_allclose([rb.joins[0].g0, rb.joins[0].g1_degrees, rb.joins[0].g2_relative],
                                   [j.g0, j.g1_degrees, j.g2_relative], atol=1e-10)
    # two arcs of one circle: G2, and the join is no extremum
    rep = fairness_report([quarter, arc(1.0, (0, 0), math.pi / 2, math.pi)])
    assert rep.joins[0].g2_relative < 1e-12 and rep.curvature_extrema == 0


def test_a_closed_chain_has_a_seam_join_and_a_cyclic_count():
    # a circle in four arcs: constant curvature all round, the seam is a join like the others
    rep = fairness_report([arc(1.0, (0, 0), k * math.pi / 2, (k + 1) * math.pi / 2) for k in range(4)])
    assert rep.closed and len(rep.joins) == 4 and rep.curvature_extrema == 0 and rep.max_g0 < 1e-15
    # a stadium: two half circles and two lines: curvature 1, 0, 1, 0 around (steps, not extrema counted twice)
    top = BSplineCurve(1, [0, 0, 1, 1], [[0, 1], [-3, 1]])
    bottom = BSplineCurve(1, [0, 0, 1, 1], [[-3, -1], [0, -1]])
    left = [arc(1.0, (-3, 0), math.pi / 2, math.pi), arc(1.0, (-3, 0), math.pi, 1.5 * math.pi)]
    right = [arc(1.0, (0, 0), -math.pi / 2, 0.0), arc(1.0, (0, 0), 0.0, math.pi / 2)]
    rep = fairness_report(right + [top] + left + [bottom])
    assert rep.closed and len(rep.joins) == 6
    assert rep.curvature_extrema == 4  # two plateaus of 1 and two of 0: a max and a min each
    assert sorted((e.kind, round(e.curvature, 12)) for e in rep.extrema) == [("max", 1.0)] * 2 + [("min", 0.0)] * 2
    np.testing.assert_allclose(rep.max_g2_relative, 1.0, atol=1e-12)


def test_an_end_where_the_parametrisation_stops():
    # coincident last poles: the speed is 0 at u = 1 and the curvature grows like 1 / (1 - u) towards it
    c = BSplineCurve(3, uniform_knots(2), [[0, 0], [1, 1], [2, 0.5], [3, 1], [3, 1]])
    rep = fairness_report(c)
    (stop,) = rep.singular_ends
    assert stop.u == 1.0 and stop.point == [3.0, 1.0] and math.isinf(rep.curvature_max.curvature)
    assert rep.radius_min == 0.0
    assert json.loads(json.dumps(rep.to_dict(), allow_nan=False))["curvature_max"]["curvature"] is None
    u = np.linspace(0, 1, DENSE)[:-1]
    k = dense_curvature(c, u)
    assert rep.curvature_extrema == dense_turns(k, 1e-12)
    s = np.sign(k)
    assert rep.curvature_sign_changes == int(np.sum(s[1:] != s[:-1]))
    # joined to a line: the tangent at the stop is the limit direction -r''(1), the G2 gap infinite
    rep = fairness_report([c, BSplineCurve(1, [0, 0, 1, 1], [[3, 1], [5, 1]])])
    (j,) = rep.joins
    d2 = dense_derivatives(c, np.array([1.0]), 2)[2][0]
    want = math.degrees(math.atan2(abs(-d2[1]), -d2[0]))  # the angle between -r''(1) and +x
    np.testing.assert_allclose(j.g1_degrees, want, rtol=1e-12)
    assert math.isinf(j.g2_relative) and rep.to_dict()["joins"][0]["g2_relative"] is None
    # the comb scale still comes out (the report's own percentile: auto_scale cannot sample the end)
    assert math.isfinite(fairness_report(c).comb_scale)


# ------------------------------------------------------------ comb scale, deviation, magnitudes
def test_comb_scale_ignores_a_tight_turn():
    big1 = arc(10.0, (0, 0), 0.0, math.pi / 2)
    tiny = arc(0.1, (0, 9.9), math.pi / 2, math.pi)
    big2 = arc(10.0, (0, 0), math.pi, 1.5 * math.pi)
    # not a chain in the plane's sense, but three curves: the percentile pools them by arc length
    rep = fairness_report([big1, tiny, big2], orient=False)
    lengths = np.array([5 * math.pi, 0.05 * math.pi, 5 * math.pi])
    curv = np.array([0.1, 10.0, 0.1])
    order = np.argsort(curv)
    cw = np.cumsum(lengths[order]) / lengths.sum()
    want = curv[order][np.searchsorted(cw, 0.95)]
    np.testing.assert_allclose(rep.comb_curvature, want, rtol=1e-12)  # 0.1: the spike is 0.5 % of the length
    assert rep.curvature_max.curvature == pytest.approx(10.0, rel=1e-12)
    pts = np.vstack([dense_derivatives(c, np.linspace(0, 1, 4001), 0)[0] for c in (big1, tiny, big2)])
    D = float(np.linalg.norm(pts.max(axis=0) - pts.min(axis=0)))
    np.testing.assert_allclose(rep.comb_scale, 0.2 * D / 0.1, rtol=1e-3)


def test_deviation_from_a_source():
    # a straight cubic moved 0.3 sideways: two-sided distance 0.3
    src = BSplineCurve(3, uniform_knots(2), np.c_[np.linspace(0, 4, 5), np.zeros(5)])
    moved = BSplineCurve(3, src.knots, src.poles + [0.0, 0.3])
    rep = fairness_report(moved, source=src)
    (d,) = rep.deviation
    np.testing.assert_allclose(d.hausdorff, 0.3, rtol=1e-9)
    assert d.hausdorff_lower <= d.hausdorff + 1e-15 and rep.max_deviation == d.hausdorff
    assert fairness_report(moved).deviation == [] and fairness_report(moved).max_deviation is None
    # a bent cubic against a perturbed copy: brute force on dense samples (k-d trees both ways)
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(2)
    P = np.c_[np.linspace(0, 5, 7), np.sin(np.linspace(0, 3, 7))]
    a = BSplineCurve(3, uniform_knots(4), P)
    b = BSplineCurve(3, uniform_knots(4), P + rng.normal(0, 0.02, P.shape))
    rep = fairness_report([a, b], source=[None, a], orient=False)
    (d,) = rep.deviation
    assert d.curve == 1
    u = np.linspace(0, 1, 20001)
    pa, pb = dense_derivatives(a, u, 0)[0], dense_derivatives(b, u, 0)[0]
    brute = max(cKDTree(pa).query(pb)[0].max(), cKDTree(pb).query(pa)[0].max())
    np.testing.assert_allclose(d.hausdorff, brute, rtol=1e-4)


def test_magnitudes_do_not_overflow():
    for r in (1e-150, 1e150):
        rep = fairness_report(ellipse(2 * r, r))
        assert rep.curvature_extrema == 4
        np.testing.assert_allclose(rep.curvature_max.curvature, 2 / r, rtol=1e-10)


def test_to_dict_is_plain_json():
    rep = fairness_report([arc(1.0, (0, 0), 0, 1), BSplineCurve(1, [0, 0, 1, 1], [[0.5, 0.9], [0, 3]])])
    d = json.loads(json.dumps(rep.to_dict(), allow_nan=False))
    assert d["curves"] == 2 and isinstance(d["curvature_extrema"], int)
    assert set(d["joins"][0]) >= {"g0", "g1_degrees", "g2_relative", "g2_absolute"}
    assert d["curvature_max"]["curvature"] == pytest.approx(1.0)


# ------------------------------------------------------------ bad input
def test_bad_input_is_refused_clearly():
    c = circle(1.0)
    with pytest.raises(CurveError, match="BSplineCurve or a list"):
        fairness_report("curve.json")
    with pytest.raises(CurveError, match="at least one curve"):
        fairness_report([])
    with pytest.raises(CurveError, match="curve 1 of the chain"):
        fairness_report([c, 3])
    with pytest.raises(CurveError, match="all be 2-D or all 3-D"):
        fairness_report([c, BSplineCurve(1, [0, 0, 1, 1], [[0, 0, 0], [1, 0, 0]])])
    with pytest.raises(CurveError, match="single point"):
        fairness_report(BSplineCurve(1, [0, 0, 1, 1], [[1, 1], [1, 1]]))
    with pytest.raises(CurveError, match="zero speed.* u = 0.5"):  # a cusp: r'(1/2) = 0 exactly
        fairness_report(BSplineCurve(3, uniform_knots(1), [[0, 0], [1, 1], [0, 1], [1, 0]]))
    with pytest.raises(CurveError, match="rel_tol"):
        fairness_report(c, rel_tol=0)
    with pytest.raises(CurveError, match="rel_tol"):
        fairness_report(c, rel_tol=float("nan"))
    with pytest.raises(CurveError, match="sources for 2 curves"):
        fairness_report([c, c], source=[c])
    with pytest.raises(CurveError, match="source 0"):
        fairness_report(c, source=["x"])
    from sketchwb_core.fairness import MAX_SPANS

    n = MAX_SPANS + 2  # a polyline of n poles has n - 1 spans
    many = BSplineCurve(1, np.r_[0.0, np.arange(n), n - 1], np.c_[np.arange(n), np.zeros(n)])
    with pytest.raises(CurveError, match=f"{MAX_SPANS + 1} spans; a fairness report takes at most {MAX_SPANS}"):
        fairness_report(many)


@pytest.mark.parametrize("name", ["sketchwb_core.fairness", "sketchwb_core.curvature_polynomials"])
def test_the_docstring_examples_run(name):
    import doctest
    import importlib

    module = importlib.import_module(name)
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    out: list[str] = []
    for test in doctest.DocTestFinder().find(module, module.__name__):
        runner.run(test, out=out.append)
    failed, attempted = runner.summarize(verbose=False)
    assert failed == 0 and attempted > 0, "".join(out)


def test_real_roots_of_polynomials_with_known_roots():
    from sketchwb_core.curvature_polynomials import real_roots

    rng = np.random.default_rng(7)
    for degree in (1, 3, 6, 12, 24):  # the degrees of cubic to septic spans; roots apart (clusters are ill-posed)
        gap = 1.9 / max(degree, 1)
        inside = np.linspace(-0.95, 0.95, degree) + rng.uniform(-0.3, 0.3, degree) * gap
        outside = rng.uniform(1.2, 3.0, 3) * rng.choice([-1, 1], 3)
        c = np.array([1.0])
        for r in np.r_[inside, outside]:  # prod (t - r), built coefficient by coefficient
            c = np.r_[0.0, c] - r * np.r_[c, 0.0]
        c = c * (1 + rng.random())
        got = real_roots(c, float(np.abs(c).sum()))
        assert got.size == degree
        np.testing.assert_allclose(got, inside, atol=1e-6)  # the roots of a product of 27 factors move ~1e-7
    # a close pair of real roots (1e-3 apart) is found as two
    c = np.polynomial.polynomial.polyfromroots([0.3, 0.301, -0.5, 2.0])
    np.testing.assert_allclose(real_roots(c, float(np.abs(c).sum())), [-0.5, 0.3, 0.301], atol=1e-9)
    # complex pairs are no roots; a zero polynomial next to big terms has none
    assert real_roots(np.array([1.0, 0.0, 1.0]), 2.0).size == 0
    assert real_roots(np.array([1e-14, -2e-14]), 10.0).size == 0
