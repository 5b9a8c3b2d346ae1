"""Tolerance removal in rounds of local removals: exact pieces, the tolerance kept, bounded work.

Every check is against an independent computation: a dense constrained least-squares
solve on Cox-de Boor basis values, Tiller's step of :mod:`sketchwb_core.tiller`, a
brute-force two-sided distance from dense samples, or counts of the work done.  No
timing asserts (benchmarks/bench_knot_removal.py prints the times).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.interpolate import make_lsq_spline

import sketchwb_core.knot_removal_local as krl
from sketchwb_core.bspline import BSplineCurve
from sketchwb_core.knot_removal import SAFETY, remove_knots
from sketchwb_core.knot_removal_local import LocalRemoval, certified_state, local_tolerance_removal
from sketchwb_core.tiller import removal_step
from oracles import cox_de_boor, gauss_nodes, polyline_hausdorff


def wavy(n: int, p: int = 3, seed: int = 0, mults: bool = False, dim: int = 2) -> BSplineCurve:
    rng = np.random.default_rng(seed)
    v = np.sort(rng.uniform(0.0, 1.0, n - p - 1))
    if mults and v.size > 12:
        v[5] = v[6]
        v[10] = v[11]
        if p >= 3:
            v[12] = v[11]
    t = np.r_[[0.0] * (p + 1), v, [1.0] * (p + 1)]
    s = np.linspace(0, 1, n)
    P = np.c_[10 * np.cos(2 * s), 10 * np.sin(3 * s), 2 * s][:, :dim] + 0.01 * rng.normal(size=(n, dim))
    return BSplineCurve(p, t, P)


def stroke(n: int, seed: int = 0) -> BSplineCurve:
    """Noisy samples of a pen-like curve, least-squares fitted with n poles on equal spans."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, 6 * n + 50)
    X = np.c_[100 * s + 20 * np.sin(7 * s), 40 * np.sin(5 * s) + 10 * np.cos(13 * s)]
    X = X + rng.normal(0.0, 0.05, X.shape)
    t = np.r_[[0.0] * 3, np.linspace(0.0, 1.0, n - 2), [1.0] * 3]
    return BSplineCurve(3, t, make_lsq_spline(s, X, t, k=3).c)


def brute_hausdorff(a, b, n=20001, fine=200001):
    """Brute force: samples of each curve against a fine polyline of the other."""
    return polyline_hausdorff(a, b, n, fine)


def dense_constrained_fit(c: BSplineCurve, t: np.ndarray, r: int) -> np.ndarray:
    """L2-best poles on ``t`` with the end derivatives 0..r of ``c`` kept: a dense KKT solve."""
    p = c.degree
    x, w = gauss_nodes(np.unique(np.r_[c.knots, t]), 12)
    A = cox_de_boor(t, p, x)
    n = A.shape[1]
    Y = c(x)
    rows, rhs = [], []
    for end, u in ((0, c.domain[0]), (1, c.domain[1])):
        for d in range(r + 1):
            e = np.zeros(n)
            for j in range(n):
                cj = np.zeros(n)
                cj[j] = 1.0
                e[j] = BSplineCurve(p, t, np.c_[cj, cj])(u, d)[0]
            rows.append(e)
            rhs.append(c(u, d))
    Cm = np.array(rows)
    K = np.block([[A.T @ (w[:, None] * A), Cm.T], [Cm, np.zeros((len(rows), len(rows)))]])
    R = np.vstack([A.T @ (w[:, None] * Y), np.array(rhs)])
    return np.linalg.solve(K, R)[:n]


# ----------------------------------------------------------------- the pieces
@pytest.mark.parametrize("p", [1, 2, 3, 5])
@pytest.mark.parametrize("r", [0, 1])
def test_a_local_refit_over_every_pole_is_the_global_least_squares_fit(monkeypatch, p, r):
    # with a margin wider than the curve every free pole is refitted: the dense oracle's answer
    monkeypatch.setattr(krl, "MARGIN", 100)
    c = wavy(18, p=p, seed=p, mults=p > 2)
    rm = krl._Remover(c, r, standard=False)
    t, P = np.array(c.knots), np.array(c.poles)
    J = krl._distinct_last(t, p)
    err, blocks = rm.evaluate(t, P, J)
    _, _, lo_r, hi_r, _, _ = rm._ranges(t, P.shape[0], J)
    scale = np.abs(P).max()
    for k in range(0, J.size, 3):
        w = hi_r[k] - lo_r[k] + 1
        newP = P.copy()
        newP[lo_r[k]: lo_r[k] + w] = blocks[k, :w]
        mine = np.delete(newP, lo_r[k] + w, axis=0)
        oracle = dense_constrained_fit(c, np.delete(t, J[k]), r)
        assert np.abs(mine - oracle).max() < 1e-8 * scale
        # its deviation: the largest distance at dense samples of the same curve, never far below
        d = BSplineCurve(p, np.delete(t, J[k]), mine)
        u = np.linspace(0, 1, 20001)
        par = np.linalg.norm(d(u) - c(u), axis=1).max()
        assert err[k] <= par * (1 + 1e-9) + 1e-12
        assert err[k] >= 0.5 * brute_hausdorff(c, d, 4001, 40001)


@pytest.mark.parametrize("p", [2, 3, 4])
def test_the_standard_variant_makes_tillers_step(p):
    c = wavy(20, p=p, seed=10 + p, mults=True)
    rm = krl._Remover(c, 0, standard=True)
    t, P = np.array(c.knots), np.array(c.poles)
    J = krl._distinct_last(t, p)
    err, blocks = rm.evaluate(t, P, J)
    _, _, lo_r, hi_r, _, _ = rm._ranges(t, P.shape[0], J)
    for k in range(J.size):
        st = removal_step(c, t[J[k]])
        w = hi_r[k] - lo_r[k] + 1
        newP = P.copy()
        newP[lo_r[k]: lo_r[k] + w] = blocks[k, :w]
        mine = np.delete(newP, lo_r[k] + w, axis=0)
        assert np.allclose(mine, st.curve.poles, rtol=0, atol=1e-9 * np.abs(P).max())
        u = np.linspace(0, 1, 20001)
        assert err[k] <= np.linalg.norm(st.curve(u) - c(u), axis=1).max() * (1 + 1e-9) + 1e-12


# ------------------------------------------------------------ the tolerance
@pytest.mark.parametrize(
    "p, continuity, mults, method",
    [(1, "C0", False, "auto"), (2, "C1", False, "auto"), (3, "C0", True, "auto"), (3, "C1", True, "lsq"),
     (5, "C0", False, "auto"), (3, "C0", False, "standard"), (4, "C1", True, "standard")],
)
def test_tolerance_holds_against_a_dense_brute_force(p, continuity, mults, method):
    c = wavy(300, p=p, seed=p, mults=mults, dim=3)
    tol = 0.05
    res = remove_knots(c, tol=tol, method=method, continuity=continuity)
    assert res.poles_after < c.n_poles / 2
    brute = brute_hausdorff(c, res.curve)
    assert brute <= tol
    assert res.max_deviation <= tol
    assert res.max_deviation >= brute * (1 - 1e-6)  # the report is an upper bound
    u = np.linspace(0, 1, 20001)
    assert res.parametric_deviation >= np.linalg.norm(res.curve(u) - c(u), axis=1).max() * (1 - 1e-6)
    a, b = c.domain
    for end in (a, b):
        assert np.allclose(res.curve(end), c(end), atol=1e-9)
        if continuity == "C1":
            assert np.allclose(res.curve(end, 1), c(end, 1), rtol=1e-7, atol=1e-7)
    assert len(res.steps) == res.poles_before - res.poles_after


def test_a_large_noisy_stroke_within_tolerance_and_far_below_tiller():
    c = stroke(3000)
    tol = 0.2
    res = remove_knots(c, tol=tol)
    std = remove_knots(c, tol=tol, method="standard")
    assert brute_hausdorff(c, res.curve, 40001, 400001) <= tol
    assert brute_hausdorff(c, std.curve, 40001, 400001) <= tol
    assert res.poles_after < 0.1 * std.poles_after  # the least-squares rounds beat Tiller's steps
    assert res.poles_after <= 40


# ---------------------------------------------------------- bounded work
def counts(n: int) -> LocalRemoval:
    c = stroke(n)
    return local_tolerance_removal(c, 0.2 * (1 - SAFETY), 0)


def test_the_work_grows_about_linearly_with_the_poles():
    small, large = counts(400), counts(3200)
    # rounds: about the same (a share of the knots goes every round), never one per knot
    assert large.rounds <= small.rounds + 25
    assert large.rounds < 0.05 * len(large.removed)
    # candidate evaluations (local refits): about proportional to the knots, at most ~n log n
    ratio = large.evaluations / small.evaluations
    assert ratio < 8 * np.log2(3200) / np.log2(400), ratio
    assert large.global_refits <= small.global_refits + 10


def test_removals_in_a_round_do_not_overlap_and_keep_their_measure():
    c = wavy(200, seed=3)
    limit = 0.05
    res = local_tolerance_removal(c, limit, 0)
    prev = c
    for cur, k in res.history:
        # every state is within the limit, up to the estimate of the geometric distance
        assert brute_hausdorff(c, cur, 8001, 80001) <= limit * 1.02
        assert cur.n_poles < prev.n_poles
        prev = cur
    assert res.curve.n_poles == c.n_poles - len(res.removed)


def test_a_failed_certificate_falls_back_to_an_earlier_state():
    c = wavy(60, seed=4)
    good = local_tolerance_removal(c, 0.02, 0)
    bad = local_tolerance_removal(c, 0.5, 0)
    fake = LocalRemoval(bad.curve, removed=good.removed + bad.removed,
                        history=good.history + [(bad.curve, len(good.removed) + len(bad.removed))])
    curve, k, m = certified_state(c, fake, 0.03)
    assert k <= len(good.removed) and curve.n_poles >= good.curve.n_poles
    assert brute_hausdorff(c, curve, 8001, 80001) <= 0.03
    assert m.hausdorff >= brute_hausdorff(c, curve, 8001, 80001) * (1 - 1e-6)


def test_the_budget_returns_the_best_so_far_within_tolerance():
    c = stroke(1500)
    calls = []

    def slow(done, total, msg):
        calls.append((done, total, msg))
        if len(calls) == 2:
            import time

            time.sleep(1.2)

    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        res = remove_knots(c, tol=0.2, max_seconds=1.0, progress=slow)
    assert res.stopped.startswith("time budget of 1 s reached after")
    assert any(issubclass(x.category, RuntimeWarning) for x in w)
    assert c.n_poles > res.poles_after
    assert brute_hausdorff(c, res.curve, 20001, 200001) <= 0.2
    assert calls and all(total is None for _, total, _ in calls)
