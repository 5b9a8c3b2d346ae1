"""Bounded work: time budgets with progress and the best result so far, sizes refused
up front with an estimate, honest results (poles, rational removals, huge coordinates).

Every check compares with a fact computed here: a brute-force distance, a closed-form
integral, the number of calls made, the memory actually allocated, the wall clock.
"""

from __future__ import annotations

import doctest
import math
import time
import tracemalloc
import warnings

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq
from scipy.spatial import cKDTree

import sketchwb_core.budget as budget_module
import sketchwb_core.knot_removal as kr
import sketchwb_core.l1_linear as l1l
from sketchwb_core.bspline import BSplineCurve, CurveError
from sketchwb_core.distance_certified import certified_deviation
from sketchwb_core.expr import parse_expression
from sketchwb_core.knot_removal import remove_knots
from sketchwb_core.l1_error import BLOCK, l1_error
from sketchwb_core.l1_linear import hamideh_knots
from sketchwb_core.optimal_knots import curve_knots, optimal_cubic, optimal_knots
from sketchwb_core.tiller import removal_step


def wiggly(n: int, seed: int = 0, a: float = -3.0, b: float = 7.5) -> BSplineCurve:
    rng = np.random.default_rng(seed)
    t = np.r_[[a] * 4, np.sort(rng.uniform(a, b, n - 4)), [b] * 4]
    s = np.linspace(0, 1, n)
    return BSplineCurve(3, t, np.c_[10 * np.cos(2 * s), 10 * np.sin(3 * s)] + 0.01 * rng.normal(size=(n, 2)))


def brute_hausdorff(a: BSplineCurve, b: BSplineCurve, n: int = 4001, fine: int = 80001) -> float:
    out = 0.0
    for c, o in ((a, b), (b, a)):
        d, _ = cKDTree(o(np.linspace(*o.domain, fine))).query(c(np.linspace(*c.domain, n)))
        out = max(out, float(d.max()))
    return out


def parametric_gap(a: BSplineCurve, b: BSplineCurve, n: int = 20001) -> float:
    u = np.linspace(*a.domain, n)
    return float(np.max(np.linalg.norm(a(u) - b(u), axis=1)))


def l1_by_quad(f, knots, values) -> float:
    """int |f - s| for the linear spline s: every piece split at the sign changes, then quad."""
    g = lambda x: f(x) - np.interp(x, knots, values)  # noqa: E731
    total = 0.0
    for lo, hi in zip(knots[:-1], knots[1:]):
        x = np.linspace(lo, hi, 2001)
        v = g(x)
        cuts = [brentq(g, x[i], x[i + 1], xtol=1e-15) for i in np.flatnonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)]
        pts = [lo, *cuts, hi]
        total += sum(quad(lambda t: abs(g(t)), p, q, epsabs=1e-15, epsrel=1e-13, limit=200)[0]
                     for p, q in zip(pts[:-1], pts[1:]))
    return total


def sleeper(seconds: float, calls: list):
    """A progress callback that records its calls and takes ``seconds`` each time."""

    def progress(done, total, message):
        calls.append((done, total, message))
        time.sleep(seconds)

    return progress


# ------------------------------------------------------------- the budget itself
def test_budget_module_examples_run():
    finder, runner = doctest.DocTestFinder(), doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in finder.find(budget_module, budget_module.__name__):
        runner.run(test)
    assert runner.failures == 0 and runner.tries > 0


@pytest.mark.parametrize("bad", [-1, float("nan"), float("inf"), "soon"])
def test_budget_refuses_bad_seconds(bad):
    with pytest.raises(CurveError, match="max_seconds must be"):
        remove_knots(wiggly(20), count=1, max_seconds=bad)
    with pytest.raises(CurveError, match="max_seconds must be"):
        optimal_knots(np.exp, 0, 1, 3, max_seconds=bad)


def test_budget_refuses_a_progress_that_is_not_callable():
    with pytest.raises(CurveError, match="progress must be a callable"):
        remove_knots(wiggly(20), count=1, progress="yes")


# ------------------------------------------------------------ the default method's cost
def test_auto_tries_the_optimal_step_on_one_candidate_per_removal(monkeypatch):
    calls = []
    real = kr.optimal_removal

    def counting(curve, knot, **kw):
        calls.append(knot)
        return real(curve, knot, **kw)

    monkeypatch.setattr(kr, "optimal_removal", counting)
    res = remove_knots(wiggly(60), count=3)
    assert res.poles_after == 57
    assert len(calls) == 3 * kr.AUTO_OPTIMAL_CANDIDATES


def test_auto_costs_a_small_factor_over_standard():
    # the case: --count 1 on 400 poles took 188 s with auto, 1.7 s with standard
    c = wiggly(400, seed=4)
    remove_knots(wiggly(30, seed=5), count=1)  # imports and caches out of the way
    best = {"standard": math.inf, "auto": math.inf}
    for _ in range(2):  # interleaved, the best of two: load on the machine hits both
        for m in best:
            t0 = time.perf_counter()
            remove_knots(c, count=1, method=m)
            best[m] = min(best[m], time.perf_counter() - t0)
    assert best["auto"] <= 5.0 * best["standard"], best


def test_a_tight_tolerance_ends_quickly():
    c = wiggly(215, seed=2)
    t0 = time.perf_counter()
    res = remove_knots(c, tol=1e-9 * c.extent)
    assert time.perf_counter() - t0 < 60
    assert res.max_deviation <= 1e-9 * c.extent


# ------------------------------------------------------------- knot removal: budget
def test_count_removal_stops_at_the_budget_with_the_best_curve_so_far():
    c = wiggly(40, seed=1)
    calls = []
    with pytest.warns(RuntimeWarning, match="time budget of 1.5 s reached after 1 of 5 removals"):
        res = remove_knots(c, count=5, max_seconds=1.5, progress=sleeper(2.0, calls))
    assert res.stopped == "time budget of 1.5 s reached after 1 of 5 removals"
    assert res.summary()["stopped"] == res.stopped
    assert res.curve.n_poles == c.n_poles - 1 == res.poles_after
    assert calls[0][:2] == (1, 5)
    # the result is still measured honestly: not below a brute-force distance
    assert res.max_deviation >= brute_hausdorff(c, res.curve) - 2e-4


def test_tolerance_removal_stops_at_the_budget_within_tolerance():
    c = wiggly(80, seed=3)
    tol = 0.02
    calls = []
    with pytest.warns(RuntimeWarning, match="time budget"):
        res = remove_knots(c, tol=tol, max_seconds=2.0, progress=sleeper(3.0, calls))
    assert res.stopped.startswith("time budget of 2 s reached after")
    full = remove_knots(c, tol=tol)
    assert full.stopped == "" and full.summary()["stopped"] is None
    assert c.n_poles > res.poles_after >= full.poles_after
    assert res.max_deviation <= tol
    assert brute_hausdorff(c, res.curve) <= tol + 2e-4
    assert calls and calls[0][1] is None  # no total in tolerance mode


def test_a_zero_budget_returns_the_input_unchanged():
    c = wiggly(30)
    with pytest.warns(RuntimeWarning):
        res = remove_knots(c, count=3, max_seconds=0)
    assert res.stopped.endswith("after 0 of 3 removals")
    assert np.array_equal(res.curve.poles, c.poles) and res.max_deviation == 0.0


def test_progress_counts_every_removal():
    calls = []
    res = remove_knots(wiggly(30), count=4, method="standard", progress=lambda *a: calls.append(a))
    assert [d for d, _, _ in calls] == [1, 2, 3, 4] and all(t == 4 for _, t, _ in calls)
    assert res.stopped == ""


# --------------------------------------------------------- optimal knots: budget
def test_hamideh_stops_at_the_budget_with_an_honest_error():
    f = lambda x: np.exp(3 * x)  # noqa: E731
    calls = []
    with pytest.warns(RuntimeWarning, match="time budget of 3 s reached after 1 sweeps"):
        r = hamideh_knots(f, 0.0, 1.0, 30, max_seconds=3, progress=sleeper(2.0, calls), xtol=0.0)
    assert not r.converged and r.stopped == "time budget of 3 s reached after 1 sweeps"
    assert r.iterations == 1 and r.to_dict()["stopped"] == r.stopped and calls[0][:2] == (1, None)
    # the reported error is the true L1 distance of the spline returned
    assert r.l1_error == pytest.approx(l1_by_quad(f, r.knots, r.values), rel=1e-9)


def test_optimal_knots_with_a_zero_budget_returns_the_start():
    with pytest.warns(RuntimeWarning, match="after 0 Newton steps"):
        r = optimal_knots(lambda x: x**3 + x**2, 0.0, 1.0, 5, max_seconds=0)
    assert np.allclose(r.knots, np.linspace(0, 1, 7)) and not r.converged


@pytest.mark.parametrize("n", [5, 400])  # the dense and the banded solver
def test_curve_knots_with_a_zero_budget_returns_the_start(n):
    with pytest.warns(RuntimeWarning, match="time budget of 0 s"):
        r = curve_knots([np.cos, np.sin], 0.0, 3.0, n, max_seconds=0)
    assert np.allclose(r.knots, np.linspace(0, 3, n + 2)) and r.stopped and not r.converged


def test_a_fast_oscillation_ends_within_its_budget():
    f = parse_expression("sin(1000*x)")
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = optimal_knots(f, 0.0, 1.0, 4, df=f.derivative(), d2f=f.derivative(2), max_seconds=3)
    assert time.perf_counter() - t0 < 3 * 1.5 + 2
    assert r.converged or r.stopped.startswith("time budget of 3 s")


def test_the_history_stays_bounded(monkeypatch):
    monkeypatch.setattr(l1l, "HISTORY_VALUES", 3 * 12)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = hamideh_knots(lambda x: np.exp(x), 0.0, 1.0, 10, max_iter=40, xtol=0.0)
    assert r.history_knots.shape[0] <= 3 and r.history_step.size == r.iterations + 1
    assert np.allclose(r.history_knots[0], np.linspace(0, 1, 12))
    assert np.array_equal(r.history_knots[-1], r.knots)


# ------------------------------------------------------------------ sizes
def test_huge_knot_counts_are_refused_before_any_allocation():
    tracemalloc.start()
    try:
        t0 = time.perf_counter()
        for call in (lambda: optimal_knots(np.exp, 0, 1, 10**8),
                     lambda: curve_knots([np.cos, np.sin], 0, 1, 10**8),
                     lambda: optimal_knots(np.exp, 0, 1, 2 * 10**6)):
            with pytest.raises(CurveError, match=r"interior knots .* need about .* of memory .*the limits are"):
                call()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 20 * 2**20 and time.perf_counter() - t0 < 30


def test_many_curve_knots_take_linear_memory():
    # a parabola: f'' constant, so the optimal knots are uniform (and the jumps vanish)
    n = 20000
    tracemalloc.start()
    try:
        r = curve_knots([lambda t: t, lambda t: t * t], 0.0, 1.0, n, derivs=[np.ones_like, lambda t: 2 * t])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    # a dense Jacobian would hold (2 n)^2 doubles, 3.2 GB; linear memory is ~ 100 MB
    assert peak < 600 * 2**20
    assert np.allclose(r.knots, np.linspace(0, 1, n + 2), atol=1e-9) and r.resnorm < 1e-20


def test_a_run_that_cannot_fit_its_budget_is_refused_with_the_estimate():
    def slow(x):  # about a microsecond per point
        x = np.asarray(x, dtype=float)
        time.sleep(1e-6 * x.size)
        return x * x

    t0 = time.perf_counter()
    with pytest.raises(CurveError, match=r"100000 interior knots need about .* s .*time budget of 5 s"):
        optimal_knots(slow, 0.0, 1.0, 100000, max_seconds=5)
    assert time.perf_counter() - t0 < 5


def test_integrals_over_many_pieces_are_done_in_blocks_and_exact():
    # |x^2 - chord| on [a, a + h] integrates to h^3 / 6
    u = np.linspace(0.0, 1.0, 3 * BLOCK + 2)
    err = l1_error(lambda x: x * x, u, u * u)
    assert err == pytest.approx(np.sum(np.diff(u) ** 3) / 6, rel=1e-10)


# ------------------------------------------------------------------ poles
@pytest.mark.parametrize(
    "text, a, b, where",
    [("tan(x)", 0, 3, 1.5708), ("tan(x)", 0, math.pi, 1.5708), ("1/(x - 0.3)**2", 0, 1, 0.3),
     ("1/sqrt(abs(x - 0.7))", 0, 1, 0.7)],
)
def test_an_unbounded_function_is_an_error_naming_where(text, a, b, where):
    f = parse_expression(text)
    with pytest.raises(CurveError, match=rf"{re_escape(text)} is unbounded near x = {where}\b.* in \[{a:g}, {b:g}\]"):
        optimal_knots(f, a, b, 4, df=f.derivative(), d2f=f.derivative(2))


def re_escape(text: str) -> str:
    import re

    return re.escape(text)


def test_a_coordinate_with_a_pole_is_an_error_too():
    with pytest.raises(CurveError, match=r"coordinate x\(t\) = tan\(t\) is unbounded near t = 1.5708"):
        curve_knots([parse_expression("tan(t)", "t"), parse_expression("t", "t")], 0, 3, 4)


@pytest.mark.parametrize("f", [lambda x: 1 / (1 + 1e4 * (x - 0.5) ** 2), np.exp, lambda x: np.sin(1000 * x),
                               lambda x: np.abs(x - 0.3) ** 0.5])
def test_bounded_functions_with_steep_parts_are_accepted(f):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        r = optimal_knots(f, 0.0, 1.0, 3, max_iter=5)
    assert np.isfinite(r.l1_error)


# --------------------------------------------------------- rational removal
def failing_rational() -> BSplineCurve:
    """A valid NURBS one of whose Tiller removals makes a weight zero (once: "data must be finite")."""
    t = [0, 0, 0, 0, 0.25, 0.5, 0.75, 1, 1, 1, 1]
    P = [[3, 3], [-3, -2], [-2, -2], [1, -1], [0, -2], [3, 1], [1, -3]]
    return BSplineCurve(3, t, P, [0.25, 2, 0.5, 2, 2, 0.25, 0.5])


def test_rational_removal_of_two_knots_keeps_a_valid_curve_within_tillers_bounds():
    c = failing_rational()
    res = remove_knots(c, count=2)
    out = res.curve
    assert out.n_poles == c.n_poles - 2 and np.all(out.weights > 0)
    u = np.linspace(0, 1, 20001)
    assert np.all(np.isfinite(out(u)))
    # the same two steps by Tiller's formulas: their bounds add up (triangle inequality)
    (u1, u2) = [s.knot for s in res.steps]
    s1 = removal_step(c, u1)
    s2 = removal_step(s1.curve, u2)
    assert math.isfinite(s1.bound) and math.isfinite(s2.bound)
    assert parametric_gap(out, s2.curve) <= 1e-9 * (1 + np.abs(c.poles).max())
    assert parametric_gap(c, out) <= (s1.bound + s2.bound) * (1 + 1e-9)
    assert res.max_deviation >= brute_hausdorff(c, out) - 1e-3


def test_a_removal_that_would_make_a_weight_non_positive_has_no_finite_bound():
    c = failing_rational()
    verdicts = []
    for k in (0.25, 0.5, 0.75):
        st = removal_step(c, k)
        w = None
        if math.isfinite(st.bound):
            w = st.curve.weights
            assert np.all(w > 0) and np.all(np.isfinite(st.curve(np.linspace(0, 1, 2001))))
        verdicts.append(w is not None)
    assert not all(verdicts)  # this curve has such a knot: its removal is refused, not taken


# ----------------------------------------------------------- huge coordinates
@pytest.mark.parametrize("scale", [2.0**1000, 2.0**-1000])
def test_knot_removal_at_extreme_magnitudes_is_the_scaled_result(scale):
    c = wiggly(24, seed=6)
    big = c.scaled(scale)
    for kw in (dict(count=2), dict(count=2, method="standard"), dict(tol=0.05)):
        ref = remove_knots(c, **kw)
        kw2 = dict(kw, tol=kw["tol"] * scale) if "tol" in kw else kw
        res = remove_knots(big, **kw2)
        assert res.poles_after == ref.poles_after
        assert np.allclose(res.curve.poles / scale, ref.curve.poles, rtol=1e-9, atol=1e-9)
        assert res.max_deviation / scale == pytest.approx(ref.max_deviation, rel=1e-9)


def test_certified_distance_at_1e300_is_the_scaled_distance():
    c, d = wiggly(20, seed=1), wiggly(20, seed=2)
    ref = certified_deviation(c, d)
    got = certified_deviation(c.scaled(1e300), d.scaled(1e300))
    assert got.value / 1e300 == pytest.approx(ref.value, rel=1e-9)
    assert got.parametric.value / 1e300 == pytest.approx(ref.parametric.value, rel=1e-9)


def test_optimal_cubic_at_1e300_is_finite_and_scaled():
    c = wiggly(16, seed=3)
    ref = optimal_cubic(c, 5)
    got = optimal_cubic(c.scaled(2.0**996), 5)
    assert np.all(np.isfinite(got.curve.poles))
    assert got.l1_error / 2.0**996 == pytest.approx(ref.l1_error, rel=1e-9)
    assert np.allclose(got.knots, ref.knots, atol=1e-12)


# ------------------------------------------------------------------ ranges
@pytest.mark.parametrize(
    "kw, match",
    [(dict(xtol=2.0), "xtol must be a finite number in"), (dict(xtol=float("nan")), "xtol must be"),
     (dict(max_iter=0), "max_iter must be"), (dict(max_iter=2.5), "max_iter must be a whole number")],
)
def test_optimal_knots_checks_its_numbers(kw, match):
    with pytest.raises(CurveError, match=match):
        optimal_knots(np.exp, 0.0, 1.0, 3, **kw)


def test_curve_knots_checks_its_numbers():
    with pytest.raises(CurveError, match="max_nfev must be"):
        curve_knots([np.cos, np.sin], 0, 1, 3, max_nfev=0)
    with pytest.raises(CurveError, match="xtol must be"):
        curve_knots([np.cos, np.sin], 0, 1, 3, xtol=-1)
    with pytest.raises(CurveError, match="interval must be finite"):
        curve_knots([np.cos, np.sin], 0, float("inf"), 3)


def test_remove_knots_checks_candidates():
    with pytest.raises(CurveError, match="candidates must be"):
        remove_knots(wiggly(20), count=1, candidates=0)
