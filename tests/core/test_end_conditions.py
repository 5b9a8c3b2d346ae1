"""Geometric end conditions (G1, G2), matched ends and tolerance mode, against independent oracles.

Oracles: scipy's BSpline for every derivative, the closed-form tangent and
curvature of a circle, dense-quadrature least squares (substituted
constraints, then a general-purpose minimiser over the free tangent lengths)
for the L2-best levels, and a brute-force polyline distance for tolerances.
"""

import numpy as np
import pytest
from scipy.interpolate import BSpline
from scipy.optimize import minimize

from sketchwb_core.bspline import BSplineCurve, CurveError, clamped_knots, uniform_knots
from sketchwb_core.end_conditions import EndTarget, match_end, match_targets
from sketchwb_core.multires import Multiresolution, parse_continuity
from sketchwb_core.smoothing import default_tolerance, smooth, smooth_to_tolerance
from oracles import cox_de_boor, gauss_nodes, polyline_hausdorff, uniform_level_knots


def fine_curve(n=6, seed=0):
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, 2**n + 3)
    P = np.c_[3 * s, np.sin(5 * s) + 0.4 * s**2] + 0.03 * rng.normal(size=(s.size, 2))
    return BSplineCurve(3, uniform_knots(2**n), P)


def nonuniform_curve(seed=0, a=2.0, b=7.0, dim=2):
    rng = np.random.default_rng(seed)
    t = clamped_knots(np.r_[a, np.sort(rng.uniform(a, b, 9)), b], 3)
    n = t.size - 4
    return BSplineCurve(3, t, np.cumsum(rng.normal(size=(n, dim)), axis=0))


def scipy_derivs(c, u):
    """Position, first and second derivative by scipy (independent of the code under test)."""
    spl = BSpline(np.array(c.knots, dtype=float), np.array(c.poles, dtype=float), c.degree)  # writable (scipy 1.10)
    return spl(u), spl(u, 1), spl(u, 2)


def geometry(c, u):
    """Point, unit tangent and curvature vector at ``u`` (scipy derivatives)."""
    p, d1, d2 = scipy_derivs(c, u)
    T = d1 / np.linalg.norm(d1)
    return p, T, (d2 - (d2 @ T) * T) / (d1 @ d1)


def curvature_close(got, want, rel=1e-9):
    return np.linalg.norm(got - want) <= rel * max(1.0, np.linalg.norm(want))


# ---------------------------------------------------------------- continuity names
def test_parse_continuity_takes_the_geometric_names():
    assert [parse_continuity(c) for c in ("g1", " G2 ", "c1", "None")] == ["G1", "G2", "C1", "none"]
    with pytest.raises(CurveError, match="continuity must be one of none, C0, C1, C2, G1, G2; got 'G3'"):
        parse_continuity("G3")


# ---------------------------------------------------------------- G1 / G2 at levels
@pytest.mark.parametrize("level", [0, 1, 2, 2.5, 3, 3.25, 4.7])
def test_g1_keeps_end_points_and_tangent_directions(level):
    c = nonuniform_curve(seed=4)
    r = smooth(c, level, "G1", allow_more_poles=True)
    a, b = c.domain
    for u in (a, b):
        p0, T0, _ = geometry(c, u)
        p1, T1, _ = geometry(r.curve, u)
        assert np.linalg.norm(p1 - p0) <= 1e-12 * np.abs(c.poles).max()
        assert np.linalg.norm(T1 - T0) <= 1e-9


@pytest.mark.parametrize("level", [2, 2.5, 3, 3.3, 4, 5.75])
def test_g2_keeps_tangent_direction_and_curvature_vector(level):
    c = nonuniform_curve(seed=4)
    r = smooth(c, level, "G2", allow_more_poles=True)
    a, b = c.domain
    speeds = []
    for u in (a, b):
        p0, T0, K0 = geometry(c, u)
        p1, T1, K1 = geometry(r.curve, u)
        assert np.linalg.norm(p1 - p0) <= 1e-12 * np.abs(c.poles).max()
        assert np.linalg.norm(T1 - T0) <= 1e-9
        assert curvature_close(K1, K0), (K1, K0)
        speeds.append(np.linalg.norm(scipy_derivs(r.curve, u)[1]) / np.linalg.norm(scipy_derivs(c, u)[1]))
    assert any(abs(s - 1.0) > 1e-3 for s in speeds)  # the magnitude moved: G2, not C2


def test_the_plain_blend_of_two_g2_levels_loses_the_curvature_and_the_g2_fraction_keeps_it():
    c = fine_curve()
    mr = Multiresolution.from_curve(c)
    j, t = 3, 0.5
    coarse, fine = mr.poles(j, "G2"), mr.poles(j + 1, "G2")
    refined = BSpline(uniform_level_knots(j + 1), np.eye(2 ** (j + 1) + 3), 3)
    # the level-j curve written on level j+1's knots: least squares at many points (exact: nested spaces)
    x = np.linspace(0, 1, 400)
    coarse_fine = np.linalg.lstsq(refined(x), BSpline(uniform_level_knots(j), coarse, 3)(x), rcond=None)[0]
    blend = BSplineCurve(3, uniform_level_knots(j + 1), (1 - t) * coarse_fine + t * fine)
    _, _, K = geometry(c, 0.0)
    _, _, Kb = geometry(blend, 0.0)
    assert not curvature_close(Kb, K, 1e-3)  # the speeds differ: the plain blend is not G2
    got = mr.curve(j + t, "G2")
    _, _, Kg = geometry(got, 0.0)
    assert curvature_close(Kg, K)
    _, _, Kg1 = geometry(got, 1.0)
    assert curvature_close(Kg1, geometry(c, 1.0)[2])


def _dense_objective(c, j):
    """``(B, fvals, w)``: level-j design at quadrature nodes, the fine curve's values, weights."""
    x, w = gauss_nodes(np.unique(c.knots), 6)
    return cox_de_boor(uniform_level_knots(j), 3, x), c(x), w


def test_g1_level_is_the_dense_constrained_least_squares():
    c = fine_curve()
    j = 3
    B, f, w = _dense_objective(c, j)
    m = 2**j + 3
    P0, T0, _ = geometry(c, 0.0)
    P1, T1, _ = geometry(c, 1.0)
    # unknowns: a0, a1 and the interior poles 2..m-3 (x and y); substituted constraints
    cols, base = [], np.zeros((B.shape[0], 2))
    base += np.outer(B[:, 0] + B[:, 1], P0) + np.outer(B[:, -1] + B[:, -2], P1)
    cols.append((np.outer(B[:, 1], T0)).ravel())
    cols.append((np.outer(B[:, -2], -T1)).ravel())
    for i in range(2, m - 2):
        for k in range(2):
            e = np.zeros((B.shape[0], 2))
            e[:, k] = B[:, i]
            cols.append(e.ravel())
    A = np.array(cols).T
    sw = np.repeat(np.sqrt(w), 2)
    sol = np.linalg.lstsq(A * sw[:, None], (f - base).ravel() * sw, rcond=None)[0]
    want = np.zeros((m, 2))
    want[0], want[1], want[-1], want[-2] = P0, P0 + sol[0] * T0, P1, P1 - sol[1] * T1
    want[2 : m - 2] = sol[2:].reshape(-1, 2)
    assert sol[0] > 0 and sol[1] > 0
    got = Multiresolution.from_curve(c).poles(j, "G1")
    assert np.abs(got - want).max() < 1e-9


def test_g2_level_is_the_best_over_the_free_tangent_lengths():
    c = fine_curve()
    j = 3
    B, f, w = _dense_objective(c, j)
    m = 2**j + 3
    P0, T0, K0 = geometry(c, 0.0)
    P1, T1, K1 = geometry(c, 1.0)
    Tb = -T1  # the end seen backwards
    spl = BSpline(uniform_level_knots(j), np.eye(m), 3)
    D1, D2 = spl(0.0, 1)[:3], spl(0.0, 2)[:3]

    def poles_for(a0, a1):
        """For fixed tangent lengths: the dense least squares over beta0, beta1 and the interior."""
        c2 = lambda P, T, K, a: P + a * (-D2[1] / D2[2]) * T + a * a * D1[1] ** 2 / D2[2] * K  # noqa: E731
        fixed = np.zeros((m, 2))
        fixed[0], fixed[1], fixed[2] = P0, P0 + a0 * T0, c2(P0, T0, K0, a0)
        fixed[-1], fixed[-2], fixed[-3] = P1, P1 + a1 * Tb, c2(P1, Tb, K1, a1)
        cols = [np.outer(B[:, 2], T0 / D2[2]).ravel(), np.outer(B[:, -3], Tb / D2[2]).ravel()]
        for i in range(3, m - 3):
            for k in range(2):
                e = np.zeros((B.shape[0], 2))
                e[:, k] = B[:, i]
                cols.append(e.ravel())
        A = np.array(cols).T
        sw = np.repeat(np.sqrt(w), 2)
        rhs = (f - B @ fixed).ravel()
        sol = np.linalg.lstsq(A * sw[:, None], rhs * sw, rcond=None)[0]
        res = (rhs - A @ sol) * sw
        return float(res @ res)

    got = Multiresolution.from_curve(c).poles(j, "G2")
    a_got = (float((got[1] - got[0]) @ T0), float((got[-2] - got[-1]) @ Tb))
    best = minimize(lambda a: poles_for(*a), a_got, method="Nelder-Mead",
                    options={"xatol": 1e-10, "fatol": 1e-16, "maxiter": 4000})
    ours = poles_for(*a_got)
    assert ours <= best.fun * (1 + 1e-7) + 1e-15
    # and the curvature of the result is the source's (scipy derivatives)
    crv = BSplineCurve(3, uniform_level_knots(j), got)
    assert curvature_close(geometry(crv, 0.0)[2], K0) and curvature_close(geometry(crv, 1.0)[2], K1)


def test_g2_needs_level_2():
    c = fine_curve()
    with pytest.raises(CurveError, match="G2 fixes 3 poles at each end; level 1 has only 5 poles"):
        smooth(c, 1.5, "G2")


# ---------------------------------------------------------------- matching
def circle_arc(R=2.0, centre=(1.0, -0.5), a0=0.0, a1=np.pi / 3):
    """A rational quadratic arc of the circle, counter-clockwise from angle a0 to a1."""
    h = 0.5 * (a1 - a0)
    cx, cy = centre
    mid = 0.5 * (a0 + a1)
    P = [[cx + R * np.cos(a0), cy + R * np.sin(a0)],
         [cx + R * np.cos(mid) / np.cos(h), cy + R * np.sin(mid) / np.cos(h)],
         [cx + R * np.cos(a1), cy + R * np.sin(a1)]]
    return BSplineCurve(2, [0, 0, 0, 1, 1, 1], P, [1, np.cos(h), 1])


def circle_end(R, centre, angle):
    """Closed form at an angle of a counter-clockwise circle: point, unit tangent, curvature vector."""
    p = np.array(centre) + R * np.array([np.cos(angle), np.sin(angle)])
    return p, np.array([-np.sin(angle), np.cos(angle)]), (np.array(centre) - p) / R**2


def curve_leaving(p, seed=3, n=40):
    """A wavy cubic starting at ``p`` (roughly continuing away from it)."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, n)
    P = p + np.c_[-2.5 * s, 1.5 * s + 0.3 * np.sin(7 * s)] + 0.02 * rng.normal(size=(n, 2))
    P[0] = p
    t = clamped_knots(np.r_[0.0, np.sort(rng.uniform(0, 1, n - 4)), 1.0], 3)
    return BSplineCurve(3, t, P)


def test_match_end_finds_the_meeting_end_and_orients_the_tangent():
    R, centre = 2.0, (1.0, -0.5)
    arc = circle_arc(R, centre)
    p, T, K = circle_end(R, centre, np.pi / 3)
    c = curve_leaving(p)
    side, t = match_end(c, arc)
    assert side == 0  # the arc's end meets the curve's start
    assert np.allclose(t.point, p, atol=1e-12) and np.allclose(t.tangent, T, atol=1e-12)
    assert np.allclose(t.curvature, K, atol=1e-12)
    # the same arc reversed: its start meets the curve's start, the tangent is still along the curve
    rev = BSplineCurve(2, [0, 0, 0, 1, 1, 1], arc.poles[::-1], arc.weights[::-1])
    side, t = match_end(c, rev)
    assert side == 0 and np.allclose(t.tangent, T, atol=1e-12) and np.allclose(t.curvature, K, atol=1e-12)
    far = BSplineCurve(1, [0, 0, 1, 1], [[50, 50], [60, 50]])
    with pytest.raises(CurveError, match="the neighbour does not meet no end of the curve|does not meet"):
        match_end(c, far)
    with pytest.raises(CurveError, match="at most 2 neighbours"):
        match_targets(c, [arc, arc, arc])
    with pytest.raises(CurveError, match="two neighbours meet the start"):
        match_targets(c, [arc, rev])


@pytest.mark.parametrize("cont", ["C0", "C1", "C2", "G1", "G2"])
def test_a_matched_end_takes_the_neighbours_point_tangent_and_curvature(cont):
    R, centre = 2.0, (1.0, -0.5)
    arc = circle_arc(R, centre)
    p, T, K = circle_end(R, centre, np.pi / 3)
    c = curve_leaving(p + np.array([3e-5, -2e-5]))  # meets the arc within the match tolerance
    side, target = match_end(c, arc)
    level = 3.4
    r = smooth(c, level, cont, match=(target, None))
    p1, T1, K1 = geometry(r.curve, 0.0)
    assert np.linalg.norm(p1 - p) <= 1e-12
    if cont != "C0":
        assert np.linalg.norm(T1 - T) <= 1e-9
    if cont in ("C2", "G2"):
        assert curvature_close(K1, K)
    # the other end is the curve's own
    q0, Tq0, Kq0 = geometry(c, 1.0)
    q1, Tq1, Kq1 = geometry(r.curve, 1.0)
    assert np.linalg.norm(q1 - q0) <= 1e-12 * np.abs(c.poles).max()
    if cont != "C0":
        assert np.linalg.norm(Tq1 - Tq0) <= 1e-9


def test_match_needs_end_conditions_and_a_target_of_the_curves_dimension():
    arc = circle_arc()
    p, _, _ = circle_end(2.0, (1.0, -0.5), np.pi / 3)
    c = curve_leaving(p)
    _, t = match_end(c, arc)
    with pytest.raises(CurveError, match="needs end conditions"):
        smooth(c, 2, "none", match=(t, None))
    bad = EndTarget(np.zeros(3), np.array([1.0, 0, 0]), np.zeros(3))
    with pytest.raises(CurveError, match="EndTarget of a 2-D curve"):
        smooth(c, 2, "G1", match=(None, bad))
    with pytest.raises(CurveError, match="match is"):
        smooth(c, 2, "G1", match="start")


# ---------------------------------------------------------------- tolerance mode
@pytest.mark.parametrize("cont", ["C0", "C1", "G1", "G2"])
def test_tolerance_mode_returns_the_fewest_poles_within_the_tolerance(cont):
    c = nonuniform_curve(seed=2, dim=3)
    tol = 0.02 * np.ptp(c(np.linspace(*c.domain, 2000)), axis=0).max()
    res = smooth_to_tolerance(c, tol, cont, allow_more_poles=True)
    brute = polyline_hausdorff(res.curve, c)
    assert brute <= tol * (1 + 1e-6) and res.deviation <= tol
    assert brute * (1 - 1e-6) <= res.deviation <= brute * (1 + 2e-3) + 1e-12
    k = int(np.ceil(res.level))
    assert res.curve.n_poles == 2**k + 3
    lowest = 2 if cont in ("C2", "G2") else 0
    if k > lowest:  # the next coarser integer level (fewer poles) is out of the tolerance
        coarser = smooth(c, k - 1, cont, allow_more_poles=True).curve
        assert coarser.n_poles < res.curve.n_poles and polyline_hausdorff(coarser, c) > tol


def test_tolerance_mode_with_g2_and_a_match():
    R, centre = 2.0, (1.0, -0.5)
    arc = circle_arc(R, centre)
    p, T, K = circle_end(R, centre, np.pi / 3)
    c = curve_leaving(p, n=70)
    target = match_end(c, arc)[1]
    tol = 0.1
    res = smooth_to_tolerance(c, tol, "G2", match=(target, None))
    assert res.curve.n_poles <= c.n_poles
    assert polyline_hausdorff(res.curve, c) <= tol * (1 + 1e-6)
    p1, T1, K1 = geometry(res.curve, 0.0)
    assert np.linalg.norm(p1 - p) <= 1e-12 and np.linalg.norm(T1 - T) <= 1e-9 and curvature_close(K1, K)


def test_tolerance_mode_never_more_poles_than_the_source_unless_asked():
    c = nonuniform_curve(seed=5)
    tol = 1e-3 * np.ptp(c.poles, axis=0).max()
    with pytest.raises(CurveError, match="allow_more_poles"):
        smooth_to_tolerance(c, tol * 1e-2, "C0")
    more = smooth_to_tolerance(c, tol * 1e-2, "C0", allow_more_poles=True)
    assert more.curve.n_poles > c.n_poles and more.deviation <= tol * 1e-2
    res = smooth_to_tolerance(c, 200 * tol, "G1")
    assert res.curve.n_poles <= c.n_poles and polyline_hausdorff(res.curve, c) <= 200 * tol


def test_default_tolerance_is_a_thousandth_of_the_size_rounded_down():
    c = nonuniform_curve(seed=1)
    X = c(np.linspace(*c.domain, 100001))
    size = np.linalg.norm(X.max(axis=0) - X.min(axis=0))
    t = default_tolerance(c)
    assert 1e-4 * size < t <= 1e-3 * size * (1 + 1e-6)
    assert float(f"{t:.1g}") == t  # one significant digit
    with pytest.raises(CurveError, match="single point"):
        default_tolerance(BSplineCurve(1, [0, 0, 1, 1], [[1, 1], [1, 1]]))
