"""The optimal knot removal (thesis 2.6) and the minimax refit it uses.

Oracles: a convex minimax problem solved independently by SLSQP in epigraph
form; the L2 refit (the minimax fit is never farther in the maximum norm);
the thesis's one-knot comparison (table 3.6 kind) measured by the project's
two-sided distance, with Tiller's removal and the L2 refit as the yardsticks.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.optimize import minimize

from sketchwb_core.bspline import BSplineCurve, CurveError, clamped_knots
from sketchwb_core.knot_removal import remove_knot
from sketchwb_core.refit import lsq_refit, minimax_refit


def random_cubic(n_inner: int, rng) -> BSplineCurve:
    """As in the thesis's table 3.6: a cubic plane curve, random knots and poles."""
    t = np.r_[[0.0] * 4, np.sort(rng.uniform(0.05, 0.95, n_inner)), [1.0] * 4]
    return BSplineCurve(3, t, rng.uniform(0, 1, (n_inner + 4, 2)))


def max_dist(c: BSplineCurve, d: BSplineCurve, x: np.ndarray) -> float:
    return float(np.max(np.linalg.norm(c(x) - d(x), axis=1)))


def slsqp_minimax(C: BSplineCurve, t: np.ndarray, x: np.ndarray) -> float:
    """min s subject to s >= |C(x_k) - D(x_k)| for all k, D on ``t`` with D(a), D(b) fixed."""
    from scipy.interpolate import BSpline

    A = BSpline.design_matrix(x, t, 3).toarray()
    Y = C(x)
    n = A.shape[1]
    ends = np.array([C(t[0]), C(t[-1])])
    rhs = Y - A[:, [0, n - 1]] @ ends
    Af = A[:, 1 : n - 1]
    start = np.linalg.lstsq(Af, rhs, rcond=None)[0]

    def resid(z):
        return np.linalg.norm(rhs - Af @ z[:-1].reshape(-1, 2), axis=1)

    z0 = np.r_[start.ravel(), resid(np.r_[start.ravel(), 0.0]).max()]
    sol = minimize(lambda z: z[-1], z0, method="SLSQP",
                   constraints=[{"type": "ineq", "fun": lambda z: z[-1] - resid(z)}],
                   options={"maxiter": 500, "ftol": 1e-12})
    return float(resid(sol.x).max())


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_minimax_refit_reaches_the_minimax_of_an_independent_solver(seed):
    rng = np.random.default_rng(seed)
    C = random_cubic(4, rng)
    t = clamped_knots([0.0, 0.5, 1.0], 3)  # 5 poles, 3 free
    x = np.linspace(0.0, 1.0, 401)
    ref = slsqp_minimax(C, t, x)
    got = max_dist(C, minimax_refit(C, t), x)
    assert got <= ref * 1.03 + 1e-12
    # and it is really better than the L2 fit in this norm
    assert got < max_dist(C, lsq_refit(C, t), x)


@pytest.mark.parametrize("seed", range(4))
def test_minimax_refit_never_farther_than_the_l2_refit(seed):
    rng = np.random.default_rng(10 + seed)
    C = random_cubic(8, rng)
    inner = np.unique(C.knots[4:-4])
    t = clamped_knots(np.r_[0.0, np.sort(rng.choice(inner, 5, replace=False)), 1.0], 3)
    x = np.linspace(0.0, 1.0, 20001)
    for cont in ("C0", "C1"):
        m, l2 = minimax_refit(C, t, cont), lsq_refit(C, t, cont)
        assert max_dist(C, m, x) <= max_dist(C, l2, x) * 1.01
        for u in (0.0, 1.0):
            assert np.allclose(m(u), C(u), atol=1e-12)
            if cont == "C1":
                assert np.allclose(m(u, 1), C(u, 1), rtol=1e-9, atol=1e-9)


def test_minimax_refit_bad_input():
    C = random_cubic(3, np.random.default_rng(0))
    with pytest.raises(CurveError, match="span the curve's domain"):
        minimax_refit(C, clamped_knots([0.0, 0.5, 2.0], 3))
    with pytest.raises(CurveError, match="too few"):
        minimax_refit(BSplineCurve(1, [0, 0, 0.5, 1, 1], [[0, 0], [1, 1], [2, 0]]), [0, 0, 1, 1], "C1")
    with pytest.raises(CurveError, match="bad knot vector"):
        minimax_refit(C, [0, 0, 1, 0.5, 1, 1, 1, 1])


def test_optimal_method_keeps_c1_ends():
    C = random_cubic(6, np.random.default_rng(5))
    u = float(np.unique(C.knots[4:-4])[2])
    res = remove_knot(C, u, method="optimal", continuity="C1")
    assert res.method == "optimal" and res.curve.n_poles == C.n_poles - 1
    for a in C.domain:
        assert np.allclose(res.curve(a), C(a), atol=1e-12)
        assert np.allclose(res.curve(a, 1), C(a, 1), rtol=1e-9, atol=1e-9)


def test_one_knot_table_optimal_at_least_as_good_as_the_refit():
    """Thesis table 3.6 kind: best knot per method, median two-sided error over random curves
    with 6 and 9 interior knots.  The L2 refit is about 0.4 of Tiller's error;
    the optimal method must do at least as well (a 5% margin for the sample)."""
    rng = np.random.default_rng(2009)
    for n_inner in (6, 9):
        errs = {m: [] for m in ("standard", "lsq", "optimal")}
        for _ in range(5):
            C = random_cubic(n_inner, rng)
            knots = np.unique(C.knots[4:-4])
            for m in errs:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    errs[m].append(min(remove_knot(C, float(u), method=m).max_deviation for u in knots))
        med = {m: float(np.median(v)) for m, v in errs.items()}
        assert med["lsq"] < 0.6 * med["standard"], (n_inner, med)
        assert med["optimal"] <= 1.05 * med["lsq"], (n_inner, med)
        assert med["optimal"] <= 0.45 * med["standard"], (n_inner, med)
