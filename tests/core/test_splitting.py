"""Exact splitting by knot insertion and local smoothing of one segment (thesis 4.6-4.7, ch. 5).

Oracles: the Cox-de Boor evaluation of the original curve (exactness of the
split), the KKT solution of the end-constrained L2 projection (the smoothed
segment), and exact equalities at the joins.
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sketchwb_core.bspline import BSplineCurve, CurveError, clamped_knots, uniform_knots
from sketchwb_core.multires import to_uniform_level
from sketchwb_core.splitting import insert_knot, join_segments, segment_level, smooth_segment, split_curve
from oracles import cox_de_boor, dense_projection, gauss_nodes


def oracle_eval(c: BSplineCurve, u: np.ndarray) -> np.ndarray:
    N = cox_de_boor(c.knots, c.degree, u)
    if c.weights is None:
        return N @ c.poles
    w = N @ c.weights
    return (N @ (c.poles * c.weights[:, None])) / w[:, None]


def random_curve(seed, degree=3, nonuniform=True, rational=False, a=-1.0, b=2.0, n_inner=9, dim=2):
    rng = np.random.default_rng(seed)
    if nonuniform:
        inner = np.sort(rng.uniform(a, b, n_inner))
        t = clamped_knots(np.r_[a, inner, b], degree)
    else:
        t = uniform_knots(n_inner + 1, degree, a, b)
    n = t.size - degree - 1
    P = np.cumsum(rng.normal(size=(n, dim)), axis=0)
    w = rng.uniform(0.5, 2.0, n) if rational else None
    return BSplineCurve(degree, t, P, w)


@pytest.mark.parametrize("degree", [1, 2, 3, 4])
@pytest.mark.parametrize("rational", [False, True])
@pytest.mark.parametrize("seed", [0, 1])
def test_split_is_exact(degree, rational, seed):
    c = random_curve(seed, degree, rational=rational)
    rng = np.random.default_rng(seed + 10)
    a, b = c.domain
    params = list(rng.uniform(a + 0.05, b - 0.05, 3)) + [float(c.knots[degree + 3])]  # one at an existing knot
    segs = split_curve(c, params)
    edges = np.r_[a, np.sort(params), b]
    assert len(segs) == len(params) + 1
    for s, lo, hi in zip(segs, edges[:-1], edges[1:]):
        assert s.domain == (lo, hi) and s.degree == degree
        u = np.linspace(lo, hi, 301)
        ref = oracle_eval(c, u)
        assert np.abs(oracle_eval(s, u) - ref).max() < 1e-10 * max(1.0, np.abs(ref).max())
    for s0, s1 in zip(segs[:-1], segs[1:]):  # joined: the same pole (and weight) at the join
        assert np.array_equal(s0.poles[-1], s1.poles[0])
        if rational:
            assert s0.weights[-1] == s1.weights[0]


def test_split_keeps_the_derivatives_at_the_joins():
    c = random_curve(3, 3, nonuniform=False, n_inner=15)
    segs = split_curve(c, [-0.3, 0.77, 1.5])
    for s0, s1 in zip(segs[:-1], segs[1:]):
        x = s0.domain[1]
        for d in (1, 2):
            assert np.allclose(s0(x, d), c(x, d), rtol=1e-9, atol=1e-9)
            assert np.allclose(s1(x, d), c(x, d), rtol=1e-9, atol=1e-9)


def test_split_with_no_parameters_and_in_3d():
    c = random_curve(4, dim=3)
    (only,) = split_curve(c, [])
    u = np.linspace(*c.domain, 101)
    assert np.allclose(only(u), c(u))
    segs = split_curve(c, [0.5])
    assert segs[0].dim == 3 and np.allclose(segs[1](1.0), c(1.0))


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.001, 0.999), min_size=1, max_size=6, unique=True), st.integers(0, 50))
def test_split_then_join_is_the_same_curve(params, seed):
    c = random_curve(seed, 3, a=0.0, b=1.0)
    params = sorted(params)
    if np.min(np.diff(np.r_[0.0, params, 1.0])) < 1e-6:
        return
    segs = split_curve(c, params)
    J = join_segments(segs)
    u = np.linspace(0, 1, 501)
    assert np.abs(J(u) - c(u)).max() < 1e-9 * max(1.0, np.abs(c.poles).max())
    # multiplicity 3 at each split value
    for x in params:
        assert np.count_nonzero(J.knots == x) >= 3


def test_insert_knot_is_exact_and_raises_the_multiplicity():
    c = random_curve(5, 3)
    x = 0.123
    c2 = insert_knot(c, x, 2)
    assert np.count_nonzero(c2.knots == x) == 2 and c2.n_poles == c.n_poles + 2
    u = np.linspace(*c.domain, 401)
    assert np.abs(oracle_eval(c2, u) - oracle_eval(c, u)).max() < 1e-10
    with pytest.raises(CurveError, match="multiplicity 4 > degree 3"):
        insert_knot(c2, x, 2)
    with pytest.raises(CurveError, match="inside the domain"):
        insert_knot(c, c.domain[1])


def test_split_refuses_bad_parameters():
    c = random_curve(6)
    a, b = c.domain
    with pytest.raises(CurveError, match="strictly inside"):
        split_curve(c, [a])
    with pytest.raises(CurveError, match="strictly inside"):
        split_curve(c, [b + 1])
    with pytest.raises(CurveError, match="distinct"):
        split_curve(c, [0.5, 0.5])
    with pytest.raises(CurveError, match="finite"):
        split_curve(c, [np.nan])
    with pytest.raises(CurveError, match="numbers"):
        split_curve(c, ["x"])
    with pytest.raises(CurveError, match="BSplineCurve"):
        split_curve({"degree": 3}, [0.5])


# ------------------------------------------------------------ smoothing
def stroke_curve(seed=0):
    """A wiggly level-7 curve on [0, 1], as a fitted stroke."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0, 1, 2**7 + 3)
    P = np.c_[4 * s, np.sin(5 * s) + 0.3 * np.cos(17 * s)] + 0.02 * rng.normal(size=(s.size, 2))
    return BSplineCurve(3, uniform_knots(2**7), P)


def projection_oracle(seg: BSplineCurve, j: int, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """KKT solution of the end-constrained L2 projection of the segment's refit
    onto level j (on the segment's range mapped to [0, 1])."""
    fine, _ = to_uniform_level(seg)
    a, b = seg.domain
    x, w = gauss_nodes(np.linspace(0, 1, 2 ** max(j, 8) + 1), 6)
    f = fine(a + (b - a) * x)
    scale = (b - a) ** np.arange(left.shape[0])[:, None]
    return dense_projection(f, x, w, j, scale * left, scale * right)


@pytest.mark.parametrize("cont", ["C0", "C1"])
@pytest.mark.parametrize("index", [0, 1, 2])
def test_smoothed_segment_is_the_constrained_projection_and_stays_joined(cont, index):
    c = stroke_curve()
    segs = split_curve(c, [0.31, 0.62])
    r = {"C0": 0, "C1": 1}[cont]
    j = 3
    res = smooth_segment(segs, index, j, cont)
    new = res.segments
    for k in range(3):  # neighbours untouched
        if k != index:
            assert new[k] is segs[k]
    s = new[index]
    assert s.domain == segs[index].domain and s.n_poles == 2**j + 3
    # the join conditions: neighbours' values (own values at the chain's ends)
    a, b = segs[index].domain
    src_l = segs[index - 1] if index > 0 else segs[index]
    src_r = segs[index + 1] if index < 2 else segs[index]
    left = np.array([c(a, d) for d in range(r + 1)])
    right = np.array([c(b, d) for d in range(r + 1)])
    ref = projection_oracle(segs[index], j, left, right)
    assert np.abs(s.poles - ref).max() < 1e-7 * np.abs(ref).max()
    # joins exact: the very same numbers
    if index > 0:
        assert np.array_equal(s.poles[0], new[index - 1].poles[-1])
    if index < 2:
        assert np.array_equal(s.poles[-1], new[index + 1].poles[0])
    if cont == "C1":  # the derivative vectors at the joins, in the common parametrisation
        assert np.allclose(s(a, 1), src_l(a, 1), rtol=1e-9, atol=1e-9)
        assert np.allclose(s(b, 1), src_r(b, 1), rtol=1e-9, atol=1e-9)
    # the reported deviation is the largest distance at equal parameters
    u = np.linspace(a, b, 20001)
    true = np.linalg.norm(s(u) - segs[index](u), axis=1).max()
    assert res.deviation == pytest.approx(true, rel=1e-3)


def test_fractional_level_is_the_blend_of_the_two_levels():
    segs = split_curve(stroke_curve(1), [0.5])
    f3 = smooth_segment(segs, 1, 3, "C1").segments[1]
    f4 = smooth_segment(segs, 1, 4, "C1").segments[1]
    f35 = smooth_segment(segs, 1, 3.25, "C1").segments[1]
    u = np.linspace(*f35.domain, 777)
    assert np.abs(f35(u) - (0.75 * f3(u) + 0.25 * f4(u))).max() < 1e-10
    assert np.allclose(f35(0.5, 1), segs[0](0.5, 1), rtol=1e-9)


def test_c1_shares_the_tangent_a_neighbour_got_from_a_c0_smoothing():
    segs = split_curve(stroke_curve(2), [0.3, 0.6])
    step1 = smooth_segment(segs, 0, 2, "C0").segments  # segment 0's tangent at 0.3 changes
    assert not np.allclose(step1[0](0.3, 1), segs[0](0.3, 1), rtol=1e-3)
    step2 = smooth_segment(step1, 1, 2.5, "C1").segments
    d_left, d_mid = step2[0](0.3, 1), step2[1](0.3, 1)
    assert np.allclose(d_left, d_mid, rtol=1e-9, atol=1e-9)
    cosang = d_left @ d_mid / (np.linalg.norm(d_left) * np.linalg.norm(d_mid))
    assert cosang == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(step2[1](0.6, 1), segs[2](0.6, 1), rtol=1e-9)
    J = join_segments(step2)
    assert np.allclose(J(0.3), segs[0](0.3)) and np.allclose(J(0.6), segs[1](0.6))


def test_level_range_and_the_top_level_keeps_the_refit():
    segs = split_curve(stroke_curve(3), [0.4])
    n = segment_level(segs[1])
    res = smooth_segment(segs, 1, n, "C1")
    assert res.finest_level == n
    fine, dev = to_uniform_level(segs[1])
    u = np.linspace(*fine.domain, 501)
    assert np.abs(res.segments[1](u) - fine(u)).max() < 1e-9 and res.refit_deviation == pytest.approx(dev)
    with pytest.raises(CurveError, match=r"level must be a finite number in \[0, "):
        smooth_segment(segs, 1, n + 0.5)
    with pytest.raises(CurveError, match=r"level must be a finite number in \[0, "):
        smooth_segment(segs, 1, -1)


def test_smooth_segment_refuses_bad_input():
    segs = split_curve(stroke_curve(4), [0.5])
    with pytest.raises(CurveError, match="segment index"):
        smooth_segment(segs, 2, 2)
    with pytest.raises(CurveError, match="segment index"):
        smooth_segment(segs, 0.5, 2)
    with pytest.raises(CurveError, match="C0 or C1"):
        smooth_segment(segs, 0, 2, "C2")
    with pytest.raises(CurveError, match="continuity must be one of"):
        smooth_segment(segs, 0, 2, "G7")
    moved = segs[1].with_poles(segs[1].poles + 1.0)
    with pytest.raises(CurveError, match="do not meet"):
        smooth_segment([segs[0], moved], 0, 2)
    with pytest.raises(CurveError, match="no segments"):
        smooth_segment([], 0, 2)
    rat = random_curve(7, rational=True, a=0.0, b=1.0)
    with pytest.raises(CurveError, match="rational"):
        smooth_segment(split_curve(rat, [0.5]), 0, 1)


def test_segmentation_then_split_then_smooth_end_to_end():
    from sketchwb_core.segmentation import segment_stroke
    from synthetic_curves import curve_c

    c = curve_c(noise=0.002, seed=5)
    seg = segment_stroke(c.points, c.times)
    segs = split_curve(seg.curve, seg.params)
    assert len(segs) == seg.params.size + 1
    for k in range(len(segs)):
        out = smooth_segment(segs, k, 1.5, "C1").segments
        for s0, s1 in zip(out[:-1], out[1:]):
            x = s0.domain[1]
            assert np.array_equal(s0.poles[-1], s1.poles[0])
            assert np.allclose(s0(x, 1), s1(x, 1), rtol=1e-8, atol=1e-8 * np.abs(s1(x, 1)).max())
        assert math.isfinite(smooth_segment(segs, k, 1.5, "C1").deviation)
