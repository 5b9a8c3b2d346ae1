"""Knot insertion (Boehm) and Tiller's knot removal (The NURBS Book A5.1, A5.8)."""

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, CurveError
from sketchwb_core.knot_insertion import insert_knot, refine_knots
from sketchwb_core.tiller import (
    rational_tolerance,
    remove_knot,
    remove_knots_bounded,
    removal_bounds,
    removal_step,
)
from oracles import cox_de_boor


def random_curve(p, n_inner=5, dim=2, seed=0, a=-1.0, b=2.5, mults=None, rational=False):
    rng = np.random.default_rng(seed)
    vals = np.sort(rng.uniform(a, b, n_inner))
    reps = [1] * n_inner if mults is None else mults
    t = np.r_[[a] * (p + 1), np.repeat(vals, reps), [b] * (p + 1)]
    n = t.size - p - 1
    w = rng.uniform(0.5, 2.0, n) if rational else None
    return BSplineCurve(p, t, rng.normal(size=(n, dim)), w)


def oracle_points(c: BSplineCurve, x):
    """Evaluate with the Cox-de Boor basis (independent of scipy), rational or not."""
    N = cox_de_boor(c.knots, c.degree, x)
    if c.weights is None:
        return N @ c.poles
    W = N * c.weights[None, :]
    return (W @ c.poles) / W.sum(axis=1, keepdims=True)


@pytest.mark.parametrize("p", [1, 2, 3, 4, 5, 7])
def test_insertion_keeps_the_curve(p):
    c = random_curve(p, seed=p)
    x = np.linspace(*c.domain, 401)
    for u, times in [(0.1234, 1), (1.7, p)]:
        d = insert_knot(c, u, times)
        assert d.n_poles == c.n_poles + times and np.count_nonzero(d.knots == u) == times
        assert np.abs(oracle_points(d, x) - oracle_points(c, x)).max() < 1e-12


def test_insertion_of_a_rational_curve_keeps_it():
    c = random_curve(3, rational=True, dim=3, seed=4)
    d = refine_knots(c, [0.3, 0.3, 1.9])
    x = np.linspace(*c.domain, 301)
    assert np.abs(oracle_points(d, x) - oracle_points(c, x)).max() < 1e-12


def test_insertion_errors():
    c = random_curve(2, seed=1)
    with pytest.raises(CurveError, match="inside the domain"):
        insert_knot(c, c.domain[1])
    with pytest.raises(CurveError, match="multiplicity 3 > degree 2"):
        insert_knot(c, 0.5, 3)


@pytest.mark.parametrize("p", [1, 2, 3, 4, 5, 6])
def test_an_inserted_knot_is_removed_exactly_any_degree_and_multiplicity(p):
    c = random_curve(p, seed=10 + p, dim=3)
    x = np.linspace(*c.domain, 301)
    for s in range(1, p + 1):
        d = insert_knot(c, 0.777, s)
        res = remove_knot(d, 0.777, num=s, tol=1e-12)
        assert res.removed == s
        assert np.array_equal(res.curve.knots, c.knots)
        assert np.abs(res.curve.poles - c.poles).max() < 1e-12
        assert np.abs(oracle_points(res.curve, x) - oracle_points(c, x)).max() < 1e-12
        assert res.bound < 1e-12


def test_an_inserted_knot_is_removed_exactly_from_a_rational_curve():
    c = random_curve(3, rational=True, seed=5)
    d = insert_knot(c, 0.4, 2)
    res = remove_knot(d, 0.4, num=2, tol=1e-12)
    assert res.removed == 2
    assert np.abs(res.curve.poles - c.poles).max() < 1e-12
    assert np.abs(res.curve.weights - c.weights).max() < 1e-12


@pytest.mark.parametrize("p, mults", [(1, None), (2, None), (3, None), (3, [1, 2, 1, 3, 1]), (4, [2, 1, 4, 1, 1]), (5, None)])
def test_one_removal_changes_one_pole_and_the_bound_holds(p, mults):
    c = random_curve(p, seed=20 + p, mults=mults)
    x = np.linspace(*c.domain, 4001)
    vals, _ = np.unique(c.knots[p + 1 : -p - 1], return_counts=True)
    for u in vals:
        st = removal_step(c, u)
        assert st.curve.n_poles == c.n_poles - 1
        # written back on the old knots (insertion, checked above), exactly one pole moves
        back = insert_knot(st.curve, u)
        moved = np.flatnonzero(np.linalg.norm(back.poles - c.poles, axis=1) > 1e-12)
        assert moved.size <= 1
        if moved.size:
            assert moved[0] == st.changed_pole
        dev = np.linalg.norm(oracle_points(st.curve, x) - oracle_points(c, x), axis=1)
        assert dev.max() <= st.bound * (1 + 1e-12) + 1e-14
        # and the bound is no worse than A5.8's check distance
        assert st.bound <= st.check * (1 + 1e-12) + 1e-14
        # the end points never move
        assert np.allclose(st.curve.poles[[0, -1]], c.poles[[0, -1]], atol=0)
        # the deviation is confined to the support of the moved basis function
        if st.changed_pole >= 0:
            lo, hi = st.support
            out = (x < lo) | (x > hi)
            assert dev[out].max(initial=0.0) < 1e-12


def test_a5_8_removes_only_within_its_tolerance():
    c = random_curve(3, seed=3)
    u = float(np.unique(c.knots[4:-4])[2])
    st = removal_step(c, u)
    assert st.check > 1e-3
    assert remove_knot(c, u, tol=st.check * 0.99).removed == 0
    res = remove_knot(c, u, tol=st.check * 1.01)
    assert res.removed == 1 and np.allclose(res.curve.poles, st.curve.poles)
    # without a tolerance (standard removal), always removed
    assert remove_knot(c, u).removed == 1


def test_rational_removal_bound_uses_the_book_tolerance():
    c = random_curve(3, rational=True, seed=8)
    d = 0.05
    assert rational_tolerance(c, d) == pytest.approx(
        d * c.weights.min() / (1 + np.linalg.norm(c.poles, axis=1).max())
    )
    x = np.linspace(*c.domain, 3001)
    for u in np.unique(c.knots[4:-4]):
        st = removal_step(c, u)
        dev = np.linalg.norm(oracle_points(st.curve, x) - oracle_points(c, x), axis=1).max()
        assert dev <= st.bound * (1 + 1e-12)


def test_removal_bounds_rank_an_inserted_knot_first():
    c = random_curve(3, seed=9)
    d = insert_knot(c, 1.2345)
    vals, bounds = removal_bounds(d)
    assert vals[np.argmin(bounds)] == 1.2345 and bounds.min() < 1e-12


@pytest.mark.parametrize("end_order", [0, 1])
def test_bounded_greedy_removal_stays_within_tolerance(end_order):
    rng = np.random.default_rng(2)
    s = np.linspace(0, 1, 30)
    t = np.r_[[0.0] * 4, np.sort(rng.uniform(0, 1, 26)), [1.0] * 4]
    c = BSplineCurve(3, t, np.c_[np.cos(2 * s), np.sin(3 * s)])
    tol = 2e-3
    res = remove_knots_bounded(c, tol, end_order=end_order)
    assert 0 < res.removed < 26 and res.curve.n_poles == 30 - res.removed
    x = np.linspace(0, 1, 20001)
    dev = np.linalg.norm(oracle_points(res.curve, x) - oracle_points(c, x), axis=1).max()
    assert dev <= res.bound * (1 + 1e-9) <= tol * (1 + 1e-9)
    for end in (0.0, 1.0):
        assert np.allclose(res.curve(end), c(end), atol=1e-13)
        if end_order:
            assert np.allclose(res.curve(end, 1), c(end, 1), rtol=1e-9, atol=1e-9)


def test_removal_errors():
    c = random_curve(3, seed=1)
    with pytest.raises(CurveError, match="not a knot"):
        removal_step(c, 0.123456)
    with pytest.raises(CurveError, match="end of the domain"):
        removal_step(c, c.domain[0])
    u = float(c.knots[4])
    with pytest.raises(CurveError, match="multiplicity 1"):
        remove_knot(c, u, num=2)
    with pytest.raises(CurveError, match="tolerance"):
        remove_knot(c, u, tol=-1.0)
    with pytest.raises(CurveError, match="must be a number"):
        removal_step(c, "x")
