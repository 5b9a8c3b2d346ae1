"""Knot removal: exactness, the tolerance, end conditions, methods, errors."""

from types import SimpleNamespace
import warnings

import numpy as np
import pytest

import sketchwb_core.knot_removal as kr
from sketchwb_core.bspline import BSplineCurve, CurveError
from sketchwb_core.knot_insertion import insert_knot
from sketchwb_core.knot_removal import remove_knot, remove_knots
from sketchwb_core.refit import lsq_refit
from oracles import cox_de_boor, cox_de_boor_derivative, gauss_nodes, polyline_hausdorff


def curve(p, n_inner=8, seed=0, a=0.0, b=1.0, mults=None, dim=2, rational=False, wiggle=0.3):
    rng = np.random.default_rng(seed)
    vals = np.sort(rng.uniform(a, b, n_inner))
    t = np.r_[[a] * (p + 1), np.repeat(vals, mults or 1), [b] * (p + 1)]
    n = t.size - p - 1
    s = np.linspace(0, 1, n)
    P = np.c_[np.cos(3 * s), np.sin(2 * s), s][:, :dim] + wiggle * rng.normal(size=(n, dim)) / n
    w = rng.uniform(0.7, 1.5, n) if rational else None
    return BSplineCurve(p, t, P, w)


def dense_hausdorff(a, b, n=6001, fine=60001):
    """Brute force: samples of each curve against a fine polyline of the other."""
    return polyline_hausdorff(a, b, n, fine)


@pytest.mark.parametrize("p", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("method", ["standard", "lsq", "auto"])
def test_an_inserted_knot_is_removed_exactly(p, method):
    c = curve(p, seed=p, mults=[1, 2, 1, 1, p, 1, 1, 1] if p > 1 else None)
    for s in range(1, p + 1):
        d = insert_knot(c, 0.4321, s)
        u = 0.4321
        out = d
        for _ in range(s):
            res = remove_knot(out, u, method=method)
            out = res.curve
        assert out.n_poles == c.n_poles and np.array_equal(out.knots, c.knots)
        assert np.abs(out.poles - c.poles).max() < 1e-12
        assert remove_knot(d, u, method=method).max_deviation < 1e-12


def test_tolerance_mode_takes_out_every_inserted_knot():
    c = curve(3, seed=11)
    d = c
    for u in (0.05, 0.33, 0.61, 0.62, 0.9):
        d = insert_knot(d, u)
    res = remove_knots(d, tol=1e-10)
    assert res.curve.n_poles <= c.n_poles
    assert res.max_deviation < 1e-10


def test_remove_knot_by_index_and_value():
    c = curve(3, seed=2)
    u = float(c.knots[6])
    r1 = remove_knot(c, 6, method="standard")
    r2 = remove_knot(c, u, method="standard")
    assert np.array_equal(r1.curve.poles, r2.curve.poles)
    assert u not in r1.curve.knots and r1.steps[0].knot == u and r1.method == "standard"
    with pytest.raises(CurveError, match="end knot"):
        remove_knot(c, 0)
    with pytest.raises(CurveError, match="out of range"):
        remove_knot(c, 99)
    with pytest.raises(CurveError, match="not an interior knot"):
        remove_knot(c, 0.123456)
    with pytest.raises(CurveError, match="knot index .* or a knot value"):
        remove_knot(c, "first")


def lsq_oracle(c, t, r):
    """Dense KKT solve of the constrained L2 problem with Cox-de Boor matrices."""
    p = c.degree
    x, w = gauss_nodes(np.unique(np.r_[c.knots, t]), 12)
    B = cox_de_boor(t, p, x)
    G = B.T @ (w[:, None] * B)
    rhs = B.T @ (w[:, None] * (cox_de_boor(c.knots, p, x) @ c.poles))
    rows, vals = [], []
    a, b = c.domain
    for d in range(r + 1):
        for end in (a, b):
            rows.append(cox_de_boor_derivative(t, p, np.array([end]), d)[0])
            vals.append(c(end, d))
    A = np.array(rows)
    K = np.block([[G, A.T], [A, np.zeros((A.shape[0], A.shape[0]))]])
    sol = np.linalg.solve(K, np.vstack([rhs, np.array(vals)]))
    return sol[: G.shape[0]]


@pytest.mark.parametrize("p, r, mults", [(2, 0, None), (3, 0, None), (3, 1, None), (4, 1, [1, 2, 1, 1, 3, 1, 1, 1]), (5, 1, None)])
def test_lsq_refit_equals_a_dense_constrained_solve(p, r, mults):
    c = curve(p, seed=5, mults=mults, a=-2.0, b=3.0)
    t = np.r_[c.knots[: p + 1], np.unique(c.knots[p + 1 : -p - 1])[::2], c.knots[-p - 1 :]]
    out = lsq_refit(c, t, "C1" if r else "C0")
    assert np.allclose(out.poles, lsq_oracle(c, t, r), atol=1e-10)


@pytest.mark.parametrize(
    "p, mults, continuity, seed",
    [(1, None, "C0", 0), (2, None, "C1", 1), (3, None, "C0", 2), (3, [1, 3, 1, 2, 1, 1, 1, 1, 1, 1], "C1", 3),
     (4, None, "C0", 4), (5, [1, 1, 5, 1, 1, 2, 1, 1, 1, 1], "C1", 5)],
)
def test_tolerance_reduction_stays_within_tolerance_and_keeps_the_ends(p, mults, continuity, seed):
    c = curve(p, n_inner=10, seed=seed, mults=mults, a=-1.0, b=4.0, dim=3)
    diag = np.linalg.norm(np.ptp(c.poles, axis=0))
    tol = (1e-2 if p < 3 else 2e-3) * diag
    res = remove_knots(c, tol=tol, continuity=continuity)
    assert res.poles_after < res.poles_before and res.curve.n_poles == res.poles_after
    assert res.max_deviation <= tol
    brute = dense_hausdorff(c, res.curve)
    assert brute <= tol * (1 + 1e-9)
    assert res.max_deviation >= brute * (1 - 1e-6)  # the report is never below the truth
    a, b = c.domain
    assert res.curve.domain == (a, b)
    for end in (a, b):
        assert np.allclose(res.curve(end), c(end), atol=1e-12 * diag)
        if continuity == "C1":
            assert np.allclose(res.curve(end, 1), c(end, 1), rtol=1e-9, atol=1e-9 * diag)
    assert sum(1 for _ in res.steps) == res.poles_before - res.poles_after


def test_count_mode_removes_that_many_and_reports_the_true_deviation():
    c = curve(3, n_inner=9, seed=7)
    res = remove_knots(c, count=4, method="auto")
    assert res.curve.n_poles == c.n_poles - 4 and len(res.steps) == 4
    brute = dense_hausdorff(c, res.curve)
    assert brute * (1 - 1e-6) <= res.max_deviation <= brute * (1 + 1e-3)
    # each step took the best of the methods tried: auto is never worse than standard alone
    std = remove_knots(c, count=4, method="standard")
    assert res.max_deviation <= std.max_deviation * (1 + 1e-9)


def test_lsq_beats_tiller_on_random_cubic_plane_curves():
    # thesis table 3.6 setting: cubic plane curves with 6 and 9 interior knots, best knot for each method
    ratios = []
    for seed in range(6):
        c = curve(3, n_inner=6 + 3 * (seed % 2), seed=100 + seed, wiggle=3.0)
        errs = {}
        for m in ("standard", "lsq"):
            errs[m] = min(remove_knot(c, float(u), method=m).max_deviation for u in np.unique(c.knots[4:-4]))
        ratios.append(errs["lsq"] / errs["standard"])
    assert np.median(ratios) < 0.8 and max(ratios) <= 1.0 + 1e-9


def test_rational_curves_take_the_standard_method():
    c = curve(3, seed=8, rational=True)
    d = insert_knot(c, 0.55)
    res = remove_knots(d, tol=1e-9)
    assert res.curve.n_poles <= c.n_poles and res.max_deviation < 1e-9
    assert all(s.method == "standard" for s in res.steps)
    with pytest.raises(CurveError, match="non-rational"):
        remove_knots(c, count=1, method="lsq")


def test_optimal_method_plugs_in_through_the_registry(monkeypatch):
    calls = []

    def fake_optimal(crv, knot=None, **budget):
        # a stand-in for sketchwb_core.optimal_knots.optimal_removal: the remaining knots, the L2 refit
        calls.append(knot)
        t = np.array(crv.knots)
        i = int(np.searchsorted(t, knot, side="right") - 1)
        t = np.delete(t, i)
        return SimpleNamespace(knots=t, integrated=lsq_refit(crv, t))

    monkeypatch.setattr(kr, "optimal_removal", fake_optimal)
    c = curve(3, seed=3)
    res = remove_knots(c, count=2, method="optimal")
    assert res.method == "optimal" and calls and res.curve.n_poles == c.n_poles - 2
    assert "optimal" in kr.available_methods(c)
    # not cubic: refused with the reason
    with pytest.raises(CurveError, match="cubic"):
        remove_knots(curve(4, seed=3), count=1, method="optimal")


def test_bad_arguments():
    c = curve(3, seed=1)
    with pytest.raises(CurveError, match="exactly one of count"):
        remove_knots(c)
    with pytest.raises(CurveError, match="exactly one of count"):
        remove_knots(c, count=1, tol=0.1)
    with pytest.raises(CurveError, match="tol must be a finite"):
        remove_knots(c, tol=-1)
    with pytest.raises(CurveError, match=r"count must be a whole number >= 0, got 1\.5"):
        remove_knots(c, count=1.5)
    with pytest.raises(CurveError, match="interior knot copies"):
        remove_knots(c, count=100)
    with pytest.raises(CurveError, match="method must be one of"):
        remove_knots(c, count=1, method="best")
    with pytest.raises(CurveError, match="continuity must be C0 or C1"):
        remove_knots(c, count=1, continuity="G2")
    line = BSplineCurve(1, [0, 0, 0.5, 1, 1], [[0, 0], [1, 1], [2, 0]])
    with pytest.raises(CurveError, match="too few"):
        lsq_refit(line, [0, 0, 1, 1], "C1")
    with pytest.raises(CurveError, match="span the curve's domain"):
        lsq_refit(line, [0, 0, 2, 2])


# ------------------------------------------------ inputs the fuzz suite found
FUZZ_POLES = [[0, 0], [0, 0], [0, 0], [0, 1e20]]


def test_fuzz_knots_at_1e300_are_refused_up_front():
    # tests/fuzz test_remove_knots_tol: LinAlgError "the normal equations of the refit are
    # singular" (lsq, C0, tol 0) and scipy's "data must be finite" in the certified distance
    from sketchwb_core.bspline import BSplineCurve, CurveError

    with pytest.raises(CurveError, match="knots must lie within") as err:
        BSplineCurve(1, [0, 0, 3.33e299, 6.67e299, 1e300, 1e300], FUZZ_POLES)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("length", [1.0, 1e30, 1e-30])
@pytest.mark.parametrize("method", ["lsq", "standard", "auto"])
@pytest.mark.parametrize("continuity", ["C0", "C1"])
@pytest.mark.parametrize("tol", [0.0, 1e-6, 0.05])
def test_fuzz_curve_reparametrised_gives_checked_results(length, method, continuity, tol):
    # the same curve on ranges at the limits: a result within tol (the "auto"/C1 case ran
    # the knot mover on too few poles and raised TypeError before)
    from sketchwb_core.bspline import BSplineCurve

    c = BSplineCurve(1, [0, 0, length / 3, 2 * length / 3, length, length], FUZZ_POLES)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = remove_knots(c, tol=tol * 1e20, method=method, continuity=continuity)
    out = res.curve
    assert np.all(np.isfinite(out.poles)) and out.n_poles <= c.n_poles
    assert res.max_deviation <= tol * 1e20 * (1 + 1e-9)
    assert np.allclose(out(out.domain[0]), c(0.0), atol=1e8) and np.allclose(out(out.domain[1]), c(length), atol=1e8)


def test_refit_never_raises_numpy_errors():
    from sketchwb_core.bspline import BSplineCurve, CurveError
    from sketchwb_core.refit import Refitter

    c = BSplineCurve(1, [0, 0, 1 / 3, 2 / 3, 1, 1], FUZZ_POLES)
    f = Refitter(c, 1)
    assert f.move(np.array([0, 0, 1, 1.0])) is None  # too few poles for C1 ends: None, not TypeError
    try:
        f.fit(np.array([0, 0, 1e-17, 2e-17, 1, 1.0]))
    except CurveError as err:
        assert "\n" not in str(err)
