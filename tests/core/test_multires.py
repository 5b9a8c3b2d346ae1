"""Levels, constraints, fractional levels and sweep edits against dense oracles."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots
from sketchwb_core.multires import Multiresolution
from oracles import cox_de_boor, cox_de_boor_derivative, dense_projection, gauss_nodes


def fine_curve(n=7, dim=2, seed=0):
    rng = np.random.default_rng(seed)
    # a smooth sweep plus noise, so that every level has something to keep
    s = np.linspace(0, 1, 2**n + 3)
    P = np.c_[np.cos(4 * s), np.sin(3 * s), s**2][:, :dim] + 0.05 * rng.normal(size=(s.size, dim))
    return BSplineCurve(3, uniform_knots(2**n), P)


def dense_inputs(curve):
    x, w = gauss_nodes(np.unique(curve.knots), 6)
    return x, w, cox_de_boor(curve.knots, 3, x) @ curve.poles


def end_derivs(curve, r):
    t, P = curve.knots, curve.poles
    left = np.array([cox_de_boor_derivative(t, 3, np.array([0.0]), d)[0] @ P for d in range(r + 1)])
    right = np.array([cox_de_boor_derivative(t, 3, np.array([1.0]), d)[0] @ P for d in range(r + 1)])
    return left, right


@pytest.mark.parametrize("j", [0, 1, 2, 3, 5, 6])
def test_level_curve_is_the_dense_l2_projection(j):
    crv = fine_curve()
    mr = Multiresolution.from_curve(crv)
    x, w, f = dense_inputs(crv)
    ref = dense_projection(f, x, w, j)
    assert np.abs(mr.poles(j) - ref).max() < 1e-9


@pytest.mark.parametrize("cont, r", [("C0", 0), ("C1", 1), ("C2", 2)])
@pytest.mark.parametrize("j", [0, 1, 2, 3, 5])
def test_constrained_level_is_the_dense_constrained_least_squares(cont, r, j):
    if 2 * (r + 1) > 2**j + 3:
        pytest.skip("too few poles on this level for the constraint")
    crv = fine_curve(dim=3, seed=j)
    mr = Multiresolution.from_curve(crv)
    x, w, f = dense_inputs(crv)
    left, right = end_derivs(crv, r)
    ref = dense_projection(f, x, w, j, left, right)
    got = mr.poles(j, cont)
    assert np.abs(got - ref).max() < 1e-9
    # the end conditions hold exactly
    out = mr.curve(j, cont)
    for d in range(r + 1):
        scale = max(1.0, np.abs(left[d]).max(), np.abs(right[d]).max())
        assert np.abs(out(0.0, d) - left[d]).max() <= 1e-12 * scale
        assert np.abs(out(1.0, d) - right[d]).max() <= 1e-12 * scale


def test_constraint_needs_enough_poles():
    mr = Multiresolution.from_curve(fine_curve(n=4))
    with pytest.raises(CurveError, match="C2 fixes 3 poles"):
        mr.poles(1, "C2")
    with pytest.raises(CurveError, match="G2 fixes 3 poles"):
        mr.poles(1, "G2")
    with pytest.raises(CurveError, match="continuity must be one of none, C0, C1, C2, G1, G2"):
        mr.poles(1, "G3")


@pytest.mark.parametrize("cont", ["none", "C0", "C1"])
def test_fractional_levels_reproduce_integers_and_move_continuously(cont):
    crv = fine_curve(n=6)
    mr = Multiresolution.from_curve(crv)
    u = np.linspace(0, 1, 400)
    for j in range(0, 6):
        lo, hi = mr.curve(j, cont)(u), mr.curve(j + 1, cont)(u)
        assert np.allclose(mr.curve(j + 1e-12, cont)(u), lo, atol=1e-9)
        assert np.allclose(mr.curve(j + 1.0 - 1e-12, cont)(u), hi, atol=1e-9)
        assert mr.curve(j + 0.5, cont).n_poles == 2 ** (j + 1) + 3
        # linear in t: the midpoint is the average, and small steps move little
        assert np.allclose(mr.curve(j + 0.5, cont)(u), 0.5 * (lo + hi), atol=1e-12)
        gap = np.abs(hi - lo).max()
        step = np.abs(mr.curve(j + 0.31, cont)(u) - mr.curve(j + 0.3, cont)(u)).max()
        assert step <= 0.01 * gap + 1e-12


def test_reconstruction_and_sweep_edit():
    crv = fine_curve(n=7)
    mr = Multiresolution.from_curve(crv)
    assert np.abs(mr.reconstruct() - crv.poles).max() < 1e-12
    delta = np.zeros_like(mr.levels[2])
    delta[3] = [0.3, -0.2]
    edited = mr.with_coarse_poles(2, mr.levels[2] + delta)
    # linearity: the change at the finest level is delta refined without details
    from sketchwb_core import filterbank as fb

    d = delta
    for k in range(3, 8):
        d = fb.synthesis_step(d, None, k)
    assert np.abs(edited.levels[7] - (crv.poles + d)).max() < 1e-12
    # the character (details) is kept
    for k in range(2, 7):
        assert np.array_equal(edited.details[k], mr.details[k])
    with pytest.raises(CurveError, match="shape"):
        mr.with_coarse_poles(2, np.zeros((3, 2)))


def test_non_uniform_curve_is_refused_by_the_filter_bank():
    t = np.r_[[0.0] * 4, 0.3, [1.0] * 4]
    with pytest.raises(CurveError, match="uniform"):
        Multiresolution.from_curve(BSplineCurve(3, t, np.zeros((5, 2))))
    with pytest.raises(CurveError, match="2\\*\\*j \\+ 3"):
        Multiresolution.from_curve(BSplineCurve(3, uniform_knots(3), np.zeros((6, 2))))


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(1, 7),
    seed=st.integers(0, 10**6),
    level=st.floats(0, 1, allow_nan=False),
    cont=st.sampled_from(["none", "C0", "C1"]),
)
def test_property_any_level_keeps_ends_and_never_beats_the_finer_level(n, seed, level, cont):
    rng = np.random.default_rng(seed)
    P = np.cumsum(rng.normal(size=(2**n + 3, 2)), axis=0)
    crv = BSplineCurve(3, uniform_knots(2**n), P)
    mr = Multiresolution.from_curve(crv)
    L = level * n
    out = mr.curve(L, cont)
    scale = np.abs(P).max() + 1
    if cont != "none":
        assert np.abs(out(0.0) - crv(0.0)).max() <= 1e-11 * scale
        assert np.abs(out(1.0) - crv(1.0)).max() <= 1e-11 * scale
    if cont == "C1":
        d = np.abs(crv(0.0, 1)).max() + np.abs(crv(1.0, 1)).max() + 1
        assert np.abs(out(0.0, 1) - crv(0.0, 1)).max() <= 1e-11 * d
    # projections: a finer integer level is never farther from the curve (L2)
    j = int(np.floor(L))
    if j < n:
        x, w, f = dense_inputs(crv)
        err = lambda c: np.sum(w * np.sum((c(x) - f) ** 2, axis=1))
        assert err(mr.curve(j + 1, cont)) <= err(mr.curve(j, cont)) * (1 + 1e-9) + 1e-20


@pytest.mark.parametrize("cont", ["C0", "C1", "C2"])
def test_fractional_levels_keep_the_end_points_exactly(cont):
    # the blend (1 - t) a + t a of two equal end poles may round; the end points may not move
    for seed in range(6):
        crv = fine_curve(n=6, seed=seed)
        crv = crv.with_poles(crv.poles * 97.3 + 41.0)
        mr = Multiresolution.from_curve(crv)
        for L in (2.3, 3.71, 4.5, 5.999):
            c = mr.curve(L, cont)
            assert np.array_equal(c.poles[[0, -1]], crv.poles[[0, -1]]), (seed, L)


def test_of_curve_is_the_refit_and_its_decomposition():
    from sketchwb_core.bspline import clamped_knots
    from sketchwb_core.multires import RefitDecomposition, to_uniform_level

    rng = np.random.default_rng(3)
    t = clamped_knots(np.r_[0.0, np.sort(rng.uniform(0, 2, 7)), 2.0], 3)
    c = BSplineCurve(3, t, np.cumsum(rng.normal(size=(t.size - 4, 2)), axis=0))
    dec = Multiresolution.of_curve(c)
    assert isinstance(dec, RefitDecomposition)
    fine, dev = to_uniform_level(c)
    assert np.array_equal(dec.refit.poles, fine.poles) and dec.refit.domain == c.domain
    assert dec.refit_deviation == dev > 0
    assert 2**dec.multires.finest + 3 == fine.n_poles
    assert np.array_equal(dec.multires.levels[dec.multires.finest], fine.poles)
    uniform = fine_curve(n=5)
    same = Multiresolution.of_curve(uniform)
    assert same.refit is uniform and same.refit_deviation == 0.0 and same.multires.finest == 5
    with pytest.raises(CurveError, match="takes a BSplineCurve"):
        Multiresolution.of_curve(np.zeros((7, 2)))
