"""L1-best linear splines of functions (thesis 2.2-2.3), against independent computations.

The oracles here are the test's own: the L1 error of a piecewise linear
function against a *polynomial* is computed exactly (crossings from the
companion matrix, integrals from the antiderivative), and the free-knot
optimum is found by brute force (Nelder-Mead, then Powell, over knots *and*
values, from random starts).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from numpy.polynomial import polynomial as P
from scipy.integrate import quad
from scipy.optimize import minimize

from sketchwb_core.bspline import CurveError
from sketchwb_core.l1_error import best_values, l1_error, quarter_lines
from sketchwb_core.l1_linear import asymptotic_l1_error, convexity, hamideh_knots, ks_knots, nonconvex_knots
from sketchwb_core.real_function import Function

CUBIC = [0.0, 0.0, 1.0, 1.0]  # x^2 + x^3 on [0, 1] (thesis ch. 3)
QUARTIC = [0.0, 0.3, 0.0, 0.0, 1.0]  # x^4 + 0.3 x on [-1, 1]: strictly convex, f''(0) = 0


def poly(coef):
    return lambda x: P.polyval(np.asarray(x, dtype=float), coef)


# ----------------------------------------------------------------- oracles
def exact_l1(coef, knots, vals, left=None, slope=None):
    """Exact sum over pieces of int |p - line|; lines from (knots, vals) or per piece (left, slope)."""
    coef = np.asarray(coef, float)
    knots = np.asarray(knots, float)
    a, b = knots[:-1], knots[1:]
    if np.any(b <= a):
        return 1e3
    if left is None:
        vals = np.asarray(vals, float)
        slope = np.diff(vals) / (b - a)
        left = vals[:-1]
    c = left - slope * a  # line = c + slope x
    n, deg = a.size, coef.size - 1
    G = np.tile(coef, (n, 1))
    G[:, 0] -= c
    G[:, 1] -= slope
    C = np.zeros((n, deg, deg))
    C[:, 1:, :-1] = np.eye(deg - 1)
    C[:, :, -1] = -G[:, :-1] / G[:, -1:]
    r = np.linalg.eigvals(C)
    rr = np.where(np.abs(r.imag) <= 1e-9 * (1 + np.abs(r.real)), r.real, np.nan)
    rr = np.where((rr > a[:, None]) & (rr < b[:, None]), rr, np.nan)
    pts = np.sort(np.concatenate([a[:, None], rr, b[:, None]], axis=1), axis=1)
    X = np.where(np.isnan(pts), b[:, None], pts)
    I = np.column_stack([np.zeros(n), G / np.arange(1, deg + 2)])  # antiderivative coefficients
    V = np.zeros_like(X)
    for k in range(I.shape[1] - 1, -1, -1):
        V = V * X + I[:, k : k + 1]
    return float(np.sum(np.abs(np.diff(V, axis=1))))


def nm_powell(fun, z, nm_fev=3000, rounds=3):
    res = minimize(fun, z, method="Nelder-Mead", options=dict(maxfev=nm_fev, adaptive=True))
    z = res.x
    for _ in range(rounds):
        res = minimize(fun, z, method="Powell", options=dict(xtol=1e-10, ftol=1e-16, maxfev=6000))
        z = res.x
    return res


def brute_force_free_knots(coef, a, b, N, starts=1, seed=0):
    """Free-knot L1 optimum over knots and values, by derivative-free search."""
    f = poly(coef)
    rng = np.random.default_rng(seed)

    def obj(z):
        k = np.concatenate([[a], z[:N], [b]])
        return exact_l1(coef, k, z[N:])

    best = None
    for _ in range(starts):
        k = np.sort(rng.uniform(a + 0.1 * (b - a), b - 0.1 * (b - a), N))
        kk = np.concatenate([[a], k, [b]])
        res = nm_powell(obj, np.concatenate([k, f(kk)]))
        if best is None or res.fun < best.fun:
            best = res
    return np.concatenate([[a], best.x[:N], [b]]), best.x[N:], best.fun


def brute_force_values(coef, knots):
    """Best L1 continuous linear spline on fixed knots, by derivative-free search over the values."""
    f = poly(coef)
    res = nm_powell(lambda v: exact_l1(coef, knots, v), f(np.asarray(knots)))
    return res.x, res.fun


# ------------------------------------------------------------------ lemma
@pytest.mark.parametrize("lo, hi", [(0.0, 1.0), (0.2, 0.45), (-1.0, -0.3)])
def test_quarter_point_line_is_the_L1_best_line(lo, hi):
    coef = CUBIC if lo >= 0 else [0.0, 0.0, 1.0, 0.0, 1.0]  # convex on the interval
    lines = quarter_lines(poly(coef), np.array([lo, hi]))
    ours = exact_l1(coef, [lo, hi], [lines.left[0], lines.right[0]])
    res = nm_powell(lambda v: exact_l1(coef, [lo, hi], v), poly(coef)(np.array([lo, hi])))
    assert ours <= res.fun * (1 + 1e-12)
    assert np.allclose([lines.left[0], lines.right[0]], res.x, atol=1e-6)


def test_jumps_are_the_continuity_conditions_2_2_4():
    f = poly(CUBIC)
    u = np.array([0.0, 0.2, 0.45, 0.8, 1.0])
    lines = quarter_lines(f, u)
    # thesis (2.2.4): f(b_i1) - 3 f(b_i2) + 3 f(b_(i+1),1) - f(b_(i+1),2), b at quarter points
    q1 = lambda i: f((3 * u[i - 1] + u[i]) / 4)  # noqa: E731
    q2 = lambda i: f((u[i - 1] + 3 * u[i]) / 4)  # noqa: E731
    ks = np.array([q1(i) - 3 * q2(i) + 3 * q1(i + 1) - q2(i + 1) for i in range(1, 4)])
    assert np.allclose(lines.jumps, -0.5 * ks, rtol=0, atol=1e-15)
    # and the jump is the difference of the two lines at the knot
    for i in range(1, 4):
        li = np.polyfit([(3 * u[i - 1] + u[i]) / 4, (u[i - 1] + 3 * u[i]) / 4], [q1(i), q2(i)], 1)
        lj = np.polyfit([(3 * u[i] + u[i + 1]) / 4, (u[i] + 3 * u[i + 1]) / 4], [q1(i + 1), q2(i + 1)], 1)
        assert lines.jumps[i - 1] == pytest.approx(np.polyval(li, u[i]) - np.polyval(lj, u[i]), abs=1e-14)


# --------------------------------------------------------------- L1 error
def test_l1_error_is_exact_for_polynomials():
    rng = np.random.default_rng(3)
    f = poly(CUBIC)
    for _ in range(5):
        u = np.concatenate([[0.0], np.sort(rng.uniform(0, 1, 4)), [1.0]])
        v = f(u) + rng.normal(scale=0.2, size=u.size)
        assert l1_error(f, u, v) == pytest.approx(exact_l1(CUBIC, u, v), rel=1e-12, abs=1e-15)


def test_l1_error_against_plain_quadrature_for_a_transcendental_function():
    u = np.array([-3.0, -1.0, 0.5, 3.0])
    v = np.array([9.0, 1.0, 1.5, 8.0])
    ref = sum(
        quad(lambda x: abs(np.cosh(x) - np.interp(x, u, v)), u[i], u[i + 1], limit=500, epsabs=1e-14, epsrel=1e-13)[0]
        for i in range(3)
    )
    assert l1_error(np.cosh, u, v) == pytest.approx(ref, rel=1e-10)


# ------------------------------------------------------ free-knot optimum
@pytest.mark.parametrize("coef, a, b, N", [(CUBIC, 0.0, 1.0, 2), (CUBIC, 0.0, 1.0, 3), (QUARTIC, -1.0, 1.0, 2)])
def test_ks_knots_are_the_brute_force_free_knot_optimum(coef, a, b, N):
    f = poly(coef)
    r = ks_knots(f, a, b, N)
    assert r.converged and r.method == "ks"
    k_bf, v_bf, e_bf = brute_force_free_knots(coef, a, b, N)
    assert np.max(np.abs(r.knots - k_bf)) < 1e-6
    assert np.max(np.abs(r.values - v_bf)) < 1e-6 * (1 + np.abs(v_bf).max())
    # our error is the exact error of our spline, and not above the brute-force one
    assert r.l1_error == pytest.approx(exact_l1(coef, r.knots, r.values), rel=1e-12)
    assert r.l1_error <= e_bf * (1 + 1e-12)
    # the optimum's lines meet at the knots: the free ends take l_1(a), l_n(b), not f(a), f(b)
    assert np.max(np.abs(quarter_lines(f, r.knots).jumps)) < 1e-12
    assert abs(r.values[0] - f(a)) > 1e-3


@pytest.mark.parametrize("N", [2, 5])
def test_error_is_never_above_the_best_spline_on_uniform_knots(N):
    f = poly(CUBIC)
    u = np.linspace(0, 1, N + 2)
    _, e_uniform = brute_force_values(CUBIC, u)
    for r in (ks_knots(f, 0, 1, N), hamideh_knots(f, 0, 1, N)):
        assert r.l1_error <= e_uniform * (1 + 1e-12)


def test_best_values_on_fixed_knots_match_brute_force():
    rng = np.random.default_rng(7)
    for coef, a, b in [(CUBIC, 0.0, 1.0), ([0.0, 0.0, -1.0, 0.0, 1.0], 0.0, 1.0)]:  # convex; x^4 - x^2 not
        u = np.concatenate([[a], np.sort(rng.uniform(a, b, 3)), [b]])
        v, e = best_values(poly(coef), u)
        v_bf, e_bf = brute_force_values(coef, u)
        assert e <= e_bf * (1 + 1e-10)
        assert e == pytest.approx(exact_l1(coef, u, v), rel=1e-12)
        assert np.allclose(v, v_bf, atol=2e-6)


def test_hamideh_converges_to_the_same_knots_with_monotone_errors():
    f = poly(CUBIC)
    for start in (None, [0.35, 0.7], [0.05, 0.1]):
        h = hamideh_knots(f, 0.0, 1.0, 2, knots=start)
        k = ks_knots(f, 0.0, 1.0, 2, knots=start)
        assert h.converged and k.converged
        assert np.max(np.abs(h.knots - k.knots)) < 1e-10
        # E(u^k), recomputed independently for every iterate, decreases monotonically
        E = []
        for u in h.history_knots:
            lines = quarter_lines(f, u)
            E.append(exact_l1(CUBIC, u, None, left=lines.left, slope=lines.slope))
        E = np.array(E)
        assert np.allclose(h.history_error, E, rtol=1e-11, atol=1e-16)
        assert np.all(np.diff(E) <= 1e-13 * E[0])  # non-increasing up to rounding
        assert E[-1] < E[0] or start is None and E[-1] <= E[0]


def test_hamideh_needs_no_derivative_and_ks_uses_one_if_given():
    f = lambda x: np.exp(x)  # noqa: E731
    r1 = ks_knots(f, 0.0, 2.0, 4)
    r2 = ks_knots(f, 0.0, 2.0, 4, df=np.exp)
    r3 = hamideh_knots(f, 0.0, 2.0, 4)
    assert np.allclose(r1.knots, r2.knots, atol=1e-10) and np.allclose(r1.knots, r3.knots, atol=1e-9)
    assert r2.iterations <= 8


def test_asymptotic_error_ratio_tends_to_one():
    f = poly(CUBIC)
    # int_0^1 (6x + 2)^(1/3) dx = (8^(4/3) - 2^(4/3)) / 8, exactly
    c = ((16.0 - 2.0 ** (4.0 / 3.0)) / 8.0) ** 3
    assert asymptotic_l1_error(f, 0, 1, 5) == pytest.approx(c / (32 * 25), rel=1e-8)
    dev = []
    for N in (3, 7, 15, 31, 63):
        r = ks_knots(f, 0, 1, N)
        dev.append(abs(r.l1_error / (c / (32 * (N + 1) ** 2)) - 1))
    assert all(d2 < d1 for d1, d2 in zip(dev, dev[1:]))
    assert dev[-1] < 1e-4


def test_concave_functions_mirror_convex_ones():
    r = ks_knots(np.cosh, -3, 3, 6)
    s = ks_knots(lambda x: -np.cosh(x), -3, 3, 6)
    assert np.allclose(r.knots, s.knots, atol=1e-12) and np.allclose(r.values, -s.values, atol=1e-12)
    # symmetric function, symmetric knots
    assert np.allclose(r.knots, -r.knots[::-1], atol=1e-10)
    assert hamideh_knots(lambda x: -np.cosh(x), -3, 3, 6).knots == pytest.approx(s.knots, abs=1e-9)


def test_scalar_callables_are_accepted():
    r = ks_knots(math.cosh, -3, 3, 2)
    assert np.allclose(r.knots, ks_knots(np.cosh, -3, 3, 2).knots, atol=1e-12)


# ------------------------------------------------------------- not convex
def test_inflection_rule_puts_knots_on_inflection_points():
    f = poly([-1.0, 0.0, -1.0, 0.0, 1.0])  # x^4 - x^2 - 1: inflection at 1/sqrt(6)
    r = nonconvex_knots(f, 0, 1, 2, d2f=lambda x: 12 * x**2 - 2)
    assert r.converged
    assert np.min(np.abs(r.knots - 1 / math.sqrt(6))) < 1e-10
    g = lambda x: np.cos(x) ** 3  # noqa: E731  inflections at atan(1/sqrt 2), pi/2, pi - atan(1/sqrt 2)
    q = nonconvex_knots(g, 0, math.pi, 4)
    infl = math.atan(1 / math.sqrt(2))
    for p in (infl, math.pi - infl):
        assert np.min(np.abs(q.knots - p)) < 1e-6
    # the values are the L1-best ones on the knots (independent search)
    v_bf, e_bf = brute_force_values([-1.0, 0.0, -1.0, 0.0, 1.0], r.knots)
    assert r.l1_error <= e_bf * (1 + 1e-10)


@pytest.mark.parametrize("start", [None, [0.2, 0.5]])
def test_inflection_rule_beats_the_start_knots(start):
    coef = [-1.0, 0.0, -1.0, 0.0, 1.0]
    r = nonconvex_knots(poly(coef), 0, 1, 2, knots=start)
    u0 = np.linspace(0, 1, 4) if start is None else np.r_[0, start, 1]
    _, e0 = brute_force_values(coef, u0)
    assert r.l1_error <= e0 * (1 + 1e-10)


def test_inflection_rule_on_a_convex_function_is_hamideh():
    f = poly(CUBIC)
    r = nonconvex_knots(f, 0, 1, 3)
    assert np.allclose(r.knots, ks_knots(f, 0, 1, 3).knots, atol=1e-10)


def test_convexity_detection():
    assert convexity(poly(CUBIC), 0, 1)[0] == 1
    assert convexity(lambda x: -np.exp(x), 0, 1)[0] == -1
    assert convexity(lambda x: x**4, -1, 1)[0] == 1
    s, where = convexity(lambda x: np.sin(x), 0.5, 5.0)
    assert s == 0 and np.min(np.abs(where - math.pi)) < 5e-3
    assert convexity(lambda x: 2 * x + 1, 0, 1)[0] == 0


# -------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(a=1.0, b=1.0, n_interior=2), r"empty: a == b"),
        (dict(a=1.0, b=0.0, n_interior=2), r"reversed"),
        (dict(a=0.0, b=math.inf, n_interior=2), r"finite"),
        (dict(a="x", b=1.0, n_interior=2), r"two numbers"),
        (dict(a=0.0, b=1.0, n_interior=0), r"N >= 1"),
        (dict(a=0.0, b=1.0, n_interior=-3), r"N >= 1"),
        (dict(a=0.0, b=1.0, n_interior=2.5), r"the number of interior knots must be a whole number, got 2\.5"),
        (dict(a=0.0, b=1.0, n_interior=None), r"the number of interior knots must be a number, got None"),
        (dict(a=0.0, b=1.0, n_interior=None, knots=[0.5, 0.2]), r"strictly increasing"),
        (dict(a=0.0, b=1.0, n_interior=None, knots=[0.5, 1.2]), r"strictly inside"),
        (dict(a=0.0, b=1.0, n_interior=3, knots=[0.5, 0.7]), r"2 start knots given but 3"),
        (dict(a=0.0, b=1.0, n_interior=None, knots=[]), r"N >= 1"),
    ],
)
@pytest.mark.parametrize("method", [ks_knots, hamideh_knots, nonconvex_knots])
def test_bad_input_is_refused_clearly(method, kwargs, match):
    with pytest.raises(CurveError, match=match):
        method(poly(CUBIC), **kwargs)


@pytest.mark.parametrize(
    "f, a, b, match",
    [
        (np.log, 0.0, 1.0, r"not finite on \[0, 1\]: at x = 0 it is -inf"),
        (lambda x: 1 / x, -1.0, 1.0, r"not finite"),
        (lambda x: np.sqrt(x), -1.0, 1.0, r"not finite.*nan"),
        (lambda x: [1.0, 2.0], 0.0, 1.0, r"one number per x"),
        ("x**2", 0.0, 1.0, r"callable"),
    ],
)
def test_functions_that_are_not_finite_or_not_functions(f, a, b, match):
    with pytest.raises(CurveError, match=match):
        ks_knots(f, a, b, 2)


def test_a_failing_function_becomes_a_curve_error():
    def bad(x):
        raise ZeroDivisionError("boom")

    with pytest.raises(CurveError, match="evaluating f failed: ZeroDivisionError: boom"):
        Function(bad, 0, 1)


@pytest.mark.parametrize("method", [ks_knots, hamideh_knots])
def test_non_convex_function_refused_by_convex_methods(method):
    with pytest.raises(CurveError, match=r"strictly convex or concave.*changes sign near x = 0\.40"):
        method(lambda x: x**4 - x**2, 0, 1, 2)
    with pytest.raises(CurveError, match=r"linear"):
        method(lambda x: 3 * x, 0, 1, 2)


def test_non_convergence_warns_and_returns_the_best_so_far():
    f = poly(CUBIC)
    with pytest.warns(RuntimeWarning, match="no convergence after 3 iterations"):
        r = hamideh_knots(f, 0, 1, 4, max_iter=3)
    assert not r.converged and r.iterations == 3
    assert r.history_knots.shape == (4, 6)
    # even stopped early, not worse than the best spline on the (uniform) start knots, nor E of the last knots
    _, e_uniform = brute_force_values(CUBIC, np.linspace(0, 1, 6))
    assert r.l1_error <= e_uniform
    assert r.l1_error <= r.history_error[-2] * (1 + 1e-12)
    assert r.l1_error == pytest.approx(exact_l1(CUBIC, r.knots, r.values), rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ks_knots(f, 0, 1, 4)  # converges: no warning


def test_finite_difference_derivatives_stay_inside_the_interval():
    seen = []

    def f(x):
        seen.extend([np.min(x), np.max(x)])
        return np.sqrt(x) + np.sin(x)  # nan left of 0

    F = Function(f, 0.0, 1.0)
    x = np.array([0.01, 0.3, 1.0 - 1e-9, 1.0])
    assert np.allclose(F.d1(x), 0.5 / np.sqrt(x) + np.cos(x), rtol=1e-6)
    assert np.allclose(F.d2(x), -0.25 * x**-1.5 - np.sin(x), rtol=1e-3)
    F.d1(np.array([0.0]))  # at the end itself: one-sided, no evaluation left of 0
    assert min(seen) >= 0.0 and max(seen) <= 1.0
    g = Function(np.sin, 0.0, 1.0)
    ends = np.array([0.0, 1e-9, 0.5, 1.0])
    assert np.allclose(g.d1(ends), np.cos(ends), atol=1e-9)
    assert np.allclose(g.d2(ends), -np.sin(ends), atol=1e-6)
