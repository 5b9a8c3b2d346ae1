"""True maximum deviation between curves, against brute force and exact cases."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sketchwb_core.bspline import BSplineCurve, CurveError
from sketchwb_core.distance_certified import (
    certified_deviation,
    refined_hausdorff_distance,
    local_distances,
    refined_one_sided_distance,
    hausdorff_bound,
    parametric_bound,
    project_points,
)
from oracles import cox_de_boor
from sketchwb_core.fitting import fit_stroke


def pts(c: BSplineCurve, x):
    """Cox-de Boor evaluation (no scipy), rational or not."""
    N = cox_de_boor(c.knots, c.degree, x)
    if c.weights is None:
        return N @ c.poles
    W = N * c.weights[None, :]
    return (W @ c.poles) / W.sum(axis=1, keepdims=True)


def to_polyline(P, Y):
    """Distance of each point of P to the polyline Y, and the index of the nearest vertex."""
    tree = cKDTree(Y)
    _, idx = tree.query(P, k=2)
    best = np.full(P.shape[0], np.inf)
    for j in range(idx.shape[1]):
        for lo in (idx[:, j] - 1, idx[:, j]):
            lo = np.clip(lo, 0, Y.shape[0] - 2)
            a, d = Y[lo], Y[lo + 1] - Y[lo]
            s = np.clip(np.einsum("ij,ij->i", P - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-300), 0, 1)
            best = np.minimum(best, np.linalg.norm(P - a - s[:, None] * d, axis=1))
    return best, idx[:, 0]


def brute_parametric(a, b, n=100001):
    """Largest distance at n equal parameters, every knot of both curves included."""
    ua = np.unique(np.r_[np.linspace(*a.domain, n), a.knots, np.interp(b.knots, b.domain, a.domain)])
    return np.linalg.norm(a(ua) - b(np.interp(ua, a.domain, b.domain)), axis=1).max()


def brute_one_sided(c, other, n=20001, fine=100001):
    """sup over c of the distance to ``other``, by brute force: ``n`` samples of c
    against a ``fine`` polyline of ``other``; around the largest ones, c resampled
    400 times finer and ``other`` 200 times finer near the nearest vertex, so the
    polyline's own error (curvature x spacing^2 / 8) is far below 1e-12."""
    V = np.linspace(*other.domain, fine)
    Y = other(V)
    u = np.linspace(*c.domain, n)
    d, _ = to_polyline(c(u), Y)
    h, hv = u[1] - u[0], V[1] - V[0]
    top = np.argsort(d)[-6:]
    loc = np.clip((u[top, None] + h * np.linspace(-2, 2, 401)[None, :]).ravel(), *c.domain)
    P = c(loc)
    _, near = to_polyline(P, Y)
    W = np.clip(V[near][:, None] + hv * np.linspace(-3, 3, 1201)[None, :], *other.domain)
    Q = other(W.ravel()).reshape(W.shape + (P.shape[1],))  # a local polyline per point
    A, D = Q[:, :-1], np.diff(Q, axis=1)
    R = P[:, None, :] - A
    s = np.clip(np.einsum("ijk,ijk->ij", R, D) / np.maximum(np.einsum("ijk,ijk->ij", D, D), 1e-300), 0, 1)
    dk = np.linalg.norm(R - s[..., None] * D, axis=2).min(axis=1)
    return max(float(dk.max()), float(d.max()))


def brute(a, b):
    return brute_parametric(a, b), max(brute_one_sided(a, b), brute_one_sided(b, a))


def pair(p, q=None, seed=0, scale=0.05, dim=2, rational=False):
    """A random curve and a perturbed copy on other knots (one knot fewer, one more)."""
    rng = np.random.default_rng(seed)
    q = p if q is None else q
    t = np.r_[[0.0] * (p + 1), np.sort(rng.uniform(0, 3, 6)), [3.0] * (p + 1)]
    n = t.size - p - 1
    w = rng.uniform(0.6, 1.8, n) if rational else None
    a = BSplineCurve(p, t, np.cumsum(rng.normal(size=(n, dim)), axis=0), w)
    s = np.r_[[0.0] * (q + 1), np.sort(rng.uniform(0, 3, 5)), [3.0] * (q + 1)]
    m = s.size - q - 1
    base = pts(a, np.linspace(0, 3, m))
    b = BSplineCurve(q, s, base + scale * rng.normal(size=(m, dim)))
    return a, b


@pytest.mark.parametrize("p, q, seed", [(1, 1, 0), (2, 3, 1), (3, 3, 2), (3, 5, 3), (5, 4, 4), (8, 8, 5)])
def test_parametric_is_a_certified_upper_bound(p, q, seed):
    a, b = pair(p, q, seed)
    r = parametric_bound(a, b)
    par = brute_parametric(a, b)
    assert r.value >= par * (1 - 1e-12)  # never below what the curves attain
    assert r.value <= par * (1 + 2e-6)
    assert r.lower <= r.value
    assert np.linalg.norm(pts(a, [r.at]) - pts(b, [r.at])) == pytest.approx(r.lower, rel=1e-12)


@pytest.mark.parametrize("p, q, seed", [(1, 1, 0), (2, 3, 1), (3, 3, 2), (3, 5, 3), (5, 4, 4), (8, 8, 5), (3, 3, 6)])
def test_hausdorff_matches_brute_force_from_above(p, q, seed):
    a, b = pair(p, q, seed)
    dv = certified_deviation(a, b)
    _, haus = brute(a, b)
    assert dv.hausdorff.value >= haus * (1 - 1e-12)  # never below what brute force attains
    # sampled brute force misses corner maxima of degree-1 curves by up to (slope x spacing)
    assert dv.hausdorff.value <= haus * (1 + (1e-4 if p == 1 else 1e-7))
    assert dv.hausdorff.value <= dv.parametric.value * (1 + 1e-12)
    assert refined_hausdorff_distance(a, b).value == dv.hausdorff.value


def test_same_geometry_other_parametrisation():
    # a(u) = (u, 0) and b(u) = (u^2, 0): one segment, Hausdorff 0, parametric max |u - u^2| = 1/4
    a = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[0, 0], [0.5, 0], [1, 0]])
    b = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[0, 0], [0, 0], [1, 0]])
    dv = certified_deviation(a, b)
    assert dv.parametric.value == pytest.approx(0.25, rel=1e-6) and dv.parametric.value >= 0.25
    assert dv.parametric.at == pytest.approx(0.5, abs=1e-3)
    assert dv.hausdorff.value < 1e-12


def test_offset_segments_and_one_sided_distances():
    a = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1, 0]])
    b = BSplineCurve(1, [0, 0, 2, 2], [[0, 0.1], [2, 0.1]])  # longer, and on another range
    # b is mapped onto a's range; from a every point is 0.1 away, from b's far end sqrt(1 + 0.01)
    assert refined_one_sided_distance(a, b).value == pytest.approx(0.1, abs=1e-12)
    assert refined_one_sided_distance(b, a).value == pytest.approx(np.hypot(1.0, 0.1), rel=1e-12)
    assert refined_hausdorff_distance(a, b).value == pytest.approx(np.hypot(1.0, 0.1), rel=1e-12)


@pytest.mark.parametrize("p, q, seed, rational", [(1, 1, 0, False), (2, 3, 1, False), (3, 3, 2, False),
                                                  (3, 5, 3, False), (5, 4, 4, False), (3, 3, 6, False),
                                                  (2, 3, 7, True), (3, 3, 8, True)])
def test_hull_bound_is_certified_against_brute_force(p, q, seed, rational):
    """The hull bound is never below brute force, and within its accuracy of it."""
    a, b = pair(p, q, seed, rational=rational)
    _, haus = brute(a, b)
    r = hausdorff_bound(a, b, 1e-6)
    assert r.value >= haus * (1 - 1e-12)
    assert r.value <= haus * (1 + (1e-4 if p == 1 else 1e-6))
    assert r.lower <= r.value
    loose = hausdorff_bound(a, b, 1e-2)
    assert haus * (1 - 1e-12) <= loose.value <= haus * 1.0101


def test_hull_bound_on_closed_and_self_approaching_curves():
    """Where the nearest point jumps: a closed circle's seam, and a hairpin whose legs
    are closer to each other than to their smoothed copy."""
    t = np.linspace(0, 2 * np.pi, 200)
    rng = np.random.default_rng(3)
    for X in (np.c_[np.cos(t), np.sin(t)] * 3.0,
              np.c_[np.r_[np.linspace(0, 10, 100), np.linspace(10, 0, 100)], np.r_[np.zeros(100), np.full(100, 0.3)]]):
        a = fit_stroke(X + rng.normal(0, 0.01, X.shape), level=5).curve
        b = fit_stroke(X, level=3).curve
        _, haus = brute(a, b)
        r = hausdorff_bound(a, b, 1e-6)
        # (the brute force's polyline overshoots by ~1e-9 where the maximum sits at a closed curve's end)
        assert haus * (1 - 1e-7) <= r.value <= haus * (1 + 1e-6)


def test_hull_bound_of_a_reparametrised_copy_is_zero():
    a = BSplineCurve(3, [0, 0, 0, 0, 1, 2, 2, 2, 2], [[0, 0], [1, 2], [2, -1], [3, 1], [4, 0]])
    assert hausdorff_bound(a, a).value == 0.0
    b = BSplineCurve(3, a.knots * 5.0, a.poles)  # another domain, the same geometry
    assert hausdorff_bound(a, b).value < 1e-10


def test_rational_circle_against_exact_distance():
    # exact quarter circle of radius 1 (rational quadratic) and a cubic approximation
    w = np.sqrt(0.5)
    circle = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, w, 1])
    k = 4 / 3 * np.tan(np.pi / 8)
    cubic = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[1, 0], [1, k], [k, 1], [0, 1]])
    dv = certified_deviation(cubic, circle)
    radial = np.abs(np.linalg.norm(pts(cubic, np.linspace(0, 1, 200001)), axis=1) - 1).max()
    # both one-sided distances equal the radial error here (a convex arc and its offset-like copy)
    assert dv.hausdorff.value == pytest.approx(radial, rel=1e-6)
    assert dv.hausdorff.value >= radial * (1 - 1e-9)


def test_projection_and_local_distances_never_go_below_the_truth():
    a, b = pair(3, 3, 7)
    X = pts(a, np.linspace(0, 3, 500))
    v, d = project_points(X, b)
    dense = pts(b, np.linspace(0, 3, 400001))
    true, _ = to_polyline(X, dense)
    assert np.all(d >= true - 1e-9) and np.allclose(d, true, atol=1e-8)
    assert np.allclose(np.linalg.norm(pts(b, v) - X, axis=1), d, atol=1e-12)
    loc = local_distances(X, b, np.linspace(0, 3, 500))
    assert np.all(loc >= true - 1e-9)


def test_inserted_knot_gives_zero_distance():
    from sketchwb_core.knot_insertion import insert_knot

    a, _ = pair(4, seed=3)
    b = insert_knot(a, 1.1111, 2)
    dv = certified_deviation(a, b)
    assert dv.parametric.value < 1e-12 and dv.hausdorff.value < 1e-12


def test_errors():
    a = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1, 0]])
    b = BSplineCurve(1, [0, 0, 1, 1], [[0, 0, 0], [1, 0, 0]])
    with pytest.raises(CurveError, match="dimensions"):
        certified_deviation(a, b)
    with pytest.raises(CurveError, match="BSplineCurve"):
        parametric_bound(a, [[0, 0]])
