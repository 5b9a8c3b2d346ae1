"""Optimal knots for functions (dispatch), plane curves (2.4) and cubic B-splines (2.5)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import make_interp_spline

from sketchwb_core.bspline import BSplineCurve, CurveError, clamped_knots, uniform_knots
from sketchwb_core.l1_linear import hamideh_knots, ks_knots, nonconvex_knots
from sketchwb_core.optimal_knots import (
    curve_knots,
    curve_l1_error,
    integrate_twice,
    optimal_cubic,
    optimal_knots,
    remove_knot_optimal,
)


def spiral(rho=1.0):
    return [lambda t: rho * t * np.cos(t), lambda t: rho * t * np.sin(t)]


def rotated(funcs, theta, centre):
    c, s = math.cos(theta), math.sin(theta)
    fx, fy = funcs
    return [
        lambda t: centre[0] + c * (fx(t) - centre[0]) - s * (fy(t) - centre[1]),
        lambda t: centre[1] + s * (fx(t) - centre[0]) + c * (fy(t) - centre[1]),
    ]


def rotate_points(p, theta, centre):
    c, s = math.cos(theta), math.sin(theta)
    R = np.array([[c, -s], [s, c]])
    return (np.asarray(p) - centre) @ R.T + centre


def jumps_oracle(fs, u):
    """Thesis (2.2.4) for every coordinate: f(b_i1) - 3 f(b_i2) + 3 f(b_(i+1),1) - f(b_(i+1),2), halved."""
    out = []
    for f in fs:
        for i in range(1, len(u) - 1):
            q = lambda j, w: f((1 - w) * u[j - 1] + w * u[j])  # noqa: E731
            out.append(0.5 * (q(i, 0.25) - 3 * q(i, 0.75) + 3 * q(i + 1, 0.25) - q(i + 1, 0.75)))
    return np.array(out, dtype=float)


# --------------------------------------------------------------- functions
def test_dispatch_and_methods():
    f = lambda x: x**3 + x**2  # noqa: E731
    r = optimal_knots(f, 0, 1, 3)
    assert r.method == "ks"
    for m, fn in (("ks", ks_knots), ("hamideh", hamideh_knots), ("nonconvex", nonconvex_knots)):
        assert np.allclose(optimal_knots(f, 0, 1, 3, method=m).knots, fn(f, 0, 1, 3).knots, atol=1e-12)
    q = optimal_knots(lambda x: x**4 - x**2 - 1, 0, 1, 3)
    assert q.method == "nonconvex"
    with pytest.raises(CurveError, match="unknown method 'newton'"):
        optimal_knots(f, 0, 1, 3, method="newton")
    # start knots, ends included or not
    s1 = optimal_knots(f, 0, 1, knots=[0.1, 0.2, 0.3])
    s2 = optimal_knots(f, 0, 1, knots=[0.0, 0.1, 0.2, 0.3, 1.0])
    assert np.allclose(s1.knots, r.knots, atol=1e-11) and np.allclose(s2.knots, r.knots, atol=1e-11)
    assert np.allclose(s1.history_knots[0], [0, 0.1, 0.2, 0.3, 1])


def test_result_type():
    r = optimal_knots(np.cosh, -3, 3, 4)
    x = np.linspace(-3, 3, 101)
    assert np.allclose(r(x), np.interp(x, r.knots, r.values))
    c = r.curve
    assert c.degree == 1 and np.allclose(c(x)[:, 0], x) and np.allclose(c(x)[:, 1], r(x))
    d = r.to_dict()
    assert d["knots"] == r.knots.tolist() and d["iterations"] == r.iterations and d["converged"] is True


# ------------------------------------------------------------ plane curves
def test_graph_of_a_convex_function_gives_the_ks_knots():
    f = lambda x: x**3 + x**2  # noqa: E731
    r = curve_knots([lambda x: x, f], 0, 1, 4)
    k = ks_knots(f, 0, 1, 4)
    assert np.allclose(r.knots, k.knots, atol=1e-9)
    assert r.resnorm < 1e-20
    assert np.allclose(r.values[:, 1], k.values, atol=1e-9) and np.allclose(r.values[:, 0], r.knots)


def test_curve_residual_is_2_4_1_and_locally_minimal():
    fs = spiral()
    r = curve_knots(fs, 0, 2 * math.pi, 6)
    assert r.converged
    res = jumps_oracle(fs, r.knots)
    assert r.resnorm == pytest.approx(float(res @ res), rel=1e-12)
    rng = np.random.default_rng(0)
    for _ in range(20):
        u = r.knots.copy()
        u[1:-1] += rng.normal(scale=1e-3, size=6)
        p = jumps_oracle(fs, u)
        assert float(p @ p) > r.resnorm


def test_spiral_resnorm_falls_as_knots_grow():
    fs = spiral()
    norms = [curve_knots(fs, 0, 2 * math.pi, n).resnorm for n in (4, 8, 12, 16, 24)]
    assert all(b < a for a, b in zip(norms, norms[1:]))
    assert norms[-1] < 1e-3 * norms[0]


@pytest.mark.parametrize(
    "funcs, a, b, N",
    [
        (spiral(), 0.0, 2 * math.pi, 8),  # figure 3.8
        ([lambda x: x, lambda x: x**3 + x**2], 0.0, 1.0, 4),  # figure 3.6
        ([lambda x: x, lambda x: x**4 - x**2 - 1], 0.0, 1.0, 5),  # figure 3.7
    ],
)
@pytest.mark.parametrize("theta, centre", [(math.pi / 2, (0.0, 0.0)), (0.7, (1.5, -2.0))])
def test_rotated_curve_gives_rotated_result_with_the_same_knots(funcs, a, b, N, theta, centre):
    r = curve_knots(funcs, a, b, N)
    q = curve_knots(rotated(funcs, theta, np.array(centre)), a, b, N)
    assert np.max(np.abs(q.knots - r.knots)) < 1e-8
    scale = np.abs(r.values).max()
    assert np.max(np.abs(q.values - rotate_points(r.values, theta, np.array(centre)))) < 1e-8 * scale
    assert q.l1_error == pytest.approx(r.l1_error, rel=1e-8)
    assert q.resnorm == pytest.approx(r.resnorm, rel=1e-6, abs=1e-20)


def test_curve_l1_error_against_plain_quadrature():
    fs = spiral()
    u = np.linspace(0, 2 * math.pi, 6)
    rng = np.random.default_rng(2)
    v = np.column_stack([f(u) for f in fs]) + rng.normal(scale=0.3, size=(6, 2))

    def dist(t):
        s = np.array([np.interp(t, u, v[:, 0]), np.interp(t, u, v[:, 1])])
        return math.hypot(fs[0](t) - s[0], fs[1](t) - s[1])

    ref = sum(quad(dist, u[i], u[i + 1], limit=400, epsabs=1e-13, epsrel=1e-12)[0] for i in range(5))
    assert curve_l1_error(fs, u, v) == pytest.approx(ref, rel=1e-10)


def test_space_curves_and_vector_callables():
    helix = lambda t: np.stack([np.cos(t), np.sin(t), 0.3 * t**2], axis=-1)  # noqa: E731
    r = curve_knots(helix, 0, 4, 5)
    assert r.values.shape == (7, 3)
    parts = [lambda t: np.cos(t), lambda t: np.sin(t), lambda t: 0.3 * t**2]
    s = curve_knots(parts, 0, 4, 5, derivs=[lambda t: -np.sin(t), np.cos, lambda t: 0.6 * t])
    assert np.allclose(r.knots, s.knots, atol=1e-8)
    with pytest.raises(CurveError, match="one derivative per coordinate"):
        curve_knots(parts, 0, 4, 5, derivs=[np.cos])
    with pytest.raises(CurveError, match=r"shape \(m, d\)"):
        curve_knots(lambda t: t, 0, 1, 2)
    with pytest.raises(CurveError, match="coordinate y\\(t\\) is not finite"):
        curve_knots([lambda t: t, lambda t: np.log(t)], 0, 1, 2)
    with pytest.raises(CurveError, match="reversed"):
        curve_knots(spiral(), 1, 0, 2)
    with pytest.raises(CurveError, match="N >= 1"):
        curve_knots(spiral(), 0, 1, 0)


# ----------------------------------------------------------- cubic B-splines
def interpolated_spiral(n=33):
    tt = np.linspace(0, 2 * math.pi, n)
    spl = make_interp_spline(tt, np.column_stack([tt * np.cos(tt), tt * np.sin(tt)]), k=3)
    return BSplineCurve(3, spl.t, spl.c)


def l1_distance(c1, c2, n=200001):
    a, b = c1.domain
    t = np.linspace(a, b, n)
    d = np.linalg.norm(c1(t) - c2(t), axis=1)
    return float(np.sum((d[1:] + d[:-1]) / 2 * np.diff(t)))


def test_integrate_twice_has_the_given_second_derivative_and_ends():
    rng = np.random.default_rng(5)
    u = np.concatenate([[1.0], np.sort(rng.uniform(1, 4, 4)), [4.0]])
    second = rng.normal(size=(6, 2))
    start, end = np.array([0.5, -1.0]), np.array([2.0, 3.0])
    S = integrate_twice(u, second, start, end)
    assert np.array_equal(S.knots, clamped_knots(u, 3))
    t = np.linspace(1, 4, 301)
    expect = np.column_stack([np.interp(t, u, second[:, k]) for k in range(2)])
    assert np.allclose(S(t, 2), expect, atol=1e-10)
    assert np.allclose(S(1.0), start, atol=1e-13) and np.allclose(S(4.0), end, atol=1e-12)


def test_cubic_with_as_many_knots_is_recovered_exactly():
    rng = np.random.default_rng(3)
    inner = np.linspace(0, 1, 7)[1:-1] + rng.uniform(-0.03, 0.03, 5)
    t = clamped_knots(np.r_[0, inner, 1], 3)
    C = BSplineCurve(3, t, rng.normal(size=(t.size - 4, 2)))
    fit = optimal_cubic(C, 5)
    assert np.allclose(fit.knots[1:-1], inner, atol=1e-8)
    assert fit.l1_error < 1e-10
    x = np.linspace(0, 1, 101)
    assert np.allclose(fit.curve(x), C(x), atol=1e-9)


@pytest.mark.parametrize("N", [4, 8])
def test_cubic_approximation_keeps_ends_and_obeys_the_bound(N):
    C = interpolated_spiral()
    fit = optimal_cubic(C, N)
    S = fit.curve
    a, b = C.domain
    assert S.degree == 3 and np.array_equal(S.knots, clamped_knots(fit.knots, 3))
    assert np.allclose(S(a), C(a), atol=1e-12) and np.allclose(S(b), C(b), atol=1e-11)
    t = np.linspace(a, b, 2001)
    # S'' is the optimal linear spline of C''; S is C2 at the new knots
    assert np.allclose(S(t, 2), fit.second_derivative(t), atol=1e-9)
    for k in fit.knots[1:-1]:
        assert np.allclose(S(k - 1e-9, 2), S(k + 1e-9, 2), atol=1e-6)
    # the reported distances are right, and (2.5.1) with the sharp constant (b - a)^2 / 8 holds
    dist = l1_distance(C, S)
    assert fit.l1_error == pytest.approx(dist, rel=1e-6)
    D2 = C.derivative(2)
    lin = BSplineCurve(1, clamped_knots(fit.knots, 1), fit.second_derivative.values)
    d2 = l1_distance(D2, lin)
    assert fit.second_derivative.l1_error == pytest.approx(d2, rel=1e-6)
    assert dist <= (b - a) ** 2 / 8 * d2
    assert fit.bound == pytest.approx((b - a) ** 2 / 8 * fit.second_derivative.l1_error)


def test_more_knots_approximate_better_and_beat_uniform_knots():
    C = interpolated_spiral()
    errs = [optimal_cubic(C, n).l1_error for n in (4, 8, 16)]
    assert errs[0] > errs[1] > errs[2]
    # against the same construction on uniform knots (no optimisation)
    from sketchwb_core.l1_error import quarter_lines

    a, b = C.domain
    u = np.linspace(a, b, 10)
    D2 = C.derivative(2)
    vals = np.stack([quarter_lines(lambda t, k=k: D2(t)[..., k], u).joined_values() for k in range(2)], axis=-1)
    S = integrate_twice(u, vals, C(a), C(b))
    assert errs[1] < l1_distance(C, S)


def test_cubic_refuses_other_curves():
    P = np.random.default_rng(0).normal(size=(6, 2))
    with pytest.raises(CurveError, match="cubic"):
        optimal_cubic(BSplineCurve(2, uniform_knots(4, 2), P), 2)
    with pytest.raises(CurveError, match="rational"):
        optimal_cubic(BSplineCurve(3, uniform_knots(3, 3), P, weights=[1, 2, 1, 1, 1, 1]), 2)
    with pytest.raises(CurveError, match="BSplineCurve"):
        optimal_cubic("curve", 2)  # type: ignore[arg-type]
    with pytest.raises(CurveError, match="N >= 1"):
        optimal_cubic(BSplineCurve(3, uniform_knots(3, 3), P), 0)


def test_remove_knot_optimal():
    C = interpolated_spiral(12)
    inner = np.unique(C.knots[4:-4])
    S = remove_knot_optimal(C, inner[3], poles="integrate")  # the thesis's own curve
    assert S is not None and S.n_poles == C.n_poles - 1
    a, b = C.domain
    assert np.allclose(S(a), C(a), atol=1e-12) and np.allclose(S(b), C(b), atol=1e-11)
    assert l1_distance(C, S) < 0.05 * l1_distance(C, BSplineCurve(3, clamped_knots([a, b], 3), C.poles[[0, 1, -2, -1]]))
    # the default takes the closest of integrate / lsq / minimax on the same knots
    best = remove_knot_optimal(C, inner[3])
    assert np.array_equal(best.knots, S.knots)
    x = np.linspace(*C.domain, 5001)
    assert np.linalg.norm(best(x) - C(x), axis=1).max() <= np.linalg.norm(S(x) - C(x), axis=1).max() * (1 + 1e-9)
    with pytest.raises(CurveError, match="end points only"):
        remove_knot_optimal(C, inner[3], poles="integrate", continuity="C1")
    with pytest.raises(CurveError, match="poles must be one of"):
        remove_knot_optimal(C, inner[3], poles="magic")
    assert remove_knot_optimal(C, 0.123456) is None
    # one interior knot: removing it leaves a single Bezier segment with the same ends
    one = BSplineCurve(3, clamped_knots([0, 0.4, 1], 3), np.random.default_rng(1).normal(size=(5, 2)))
    B = remove_knot_optimal(one, 0.4)
    assert B.n_poles == 4 and np.allclose(B(0.0), one(0.0)) and np.allclose(B(1.0), one(1.0))
    assert remove_knot_optimal(BSplineCurve(2, uniform_knots(4, 2), np.zeros((6, 2))), 0.5) is None
