"""The headless sketching state: smoothing per segment, joins, undo/redo (thesis ch. 5)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sketchwb_core.bspline import CurveError
from sketchwb_core.splitting import smooth_segment, split_curve
from sketchwb_core.stroke_session import LEVEL_STEP, SketchSession, StrokeModel, close_points


def corner_stroke(n: int = 240, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """An L-shaped stroke (one sharp corner) with a little noise, and its times."""
    rng = np.random.default_rng(seed)
    a = np.c_[np.linspace(0, 100, n // 2), np.zeros(n // 2)]
    b = np.c_[np.full(n // 2, 100.0), np.linspace(0, 80, n // 2)][1:]
    X = np.r_[a, b] + rng.normal(0, 0.3, (n - 1, 2))
    return X, np.arange(n - 1) * 10.0


def wave_stroke(n: int = 300) -> np.ndarray:
    s = np.linspace(0, 1, n)
    return np.c_[200 * s, 30 * np.sin(2 * math.pi * s)]


@pytest.fixture(scope="module")
def corner_model():
    X, T = corner_stroke()
    return StrokeModel(X, T)


def test_corner_is_proposed_and_split(corner_model):
    m = corner_model
    assert len(m.proposed) == 1 and not m.closed
    st0 = m.initial_state()
    assert st0.n_segments == 2 and st0.continuity == ("C0", "C0")
    P = m.curve(np.array(m.proposed))
    assert np.linalg.norm(P[0] - [100, 0]) < 5


@pytest.mark.parametrize("level", [0.0, 1.5, 2.75])
def test_cached_smoothing_matches_core_smooth_segment(corner_model, level):
    """C0: the cached smoothing is the core's smooth_segment of the same split."""
    m = corner_model
    params = m.proposed
    segs = split_curve(m.curve, list(params))
    for i in range(len(segs)):
        L = min(level, m.finest_levels(params)[i])
        want = smooth_segment(segs, i, L, "C0").segments[i]
        got = m.smoothed_segment(params, i, L, "C0")
        assert got.n_poles == want.n_poles
        np.testing.assert_allclose(got.poles, want.poles, rtol=0, atol=1e-9)
        np.testing.assert_allclose(got.knots, want.knots, rtol=0, atol=1e-12)


@pytest.mark.parametrize("level", [1.0, 1.5, 2.75])
def test_c1_conditions_of_a_stroke(corner_model, level):
    """C1: the joins take the mean of the one-sided derivatives, the stroke ends a
    direction along the stroke's known sides (the L is horizontal, then vertical)."""
    m = corner_model
    params = m.proposed
    segs = split_curve(m.curve, list(params))
    fin = m.finest_levels(params)
    got = [m.smoothed_segment(params, i, min(level, fin[i]), "C1") for i in range(len(segs))]
    u = params[0]
    mean = 0.5 * (segs[0](u, 1) + segs[1](u, 1))
    np.testing.assert_allclose(got[0](u, 1), mean, rtol=1e-9, atol=1e-9 * np.linalg.norm(mean))
    np.testing.assert_allclose(got[1](u, 1), mean, rtol=1e-9, atol=1e-9 * np.linalg.norm(mean))
    d0 = got[0](got[0].domain[0], 1)
    d1 = got[-1](got[-1].domain[1], 1)
    # noise 0.3 on sides of 100 and 80: the end directions of a line fit over 5 %
    # of the length (about 9 units, 12 samples) are within a few degrees
    assert abs(math.degrees(math.atan2(d0[1], d0[0]))) < 5
    assert abs(math.degrees(math.atan2(d1[1], d1[0])) - 90) < 5
    # the end point is kept exactly
    assert np.array_equal(got[0].poles[0], segs[0].poles[0])
    assert np.array_equal(got[-1].poles[-1], segs[-1].poles[-1])


def test_joins_kept_exactly_and_tangent_where_both_sides_c1(corner_model):
    m = corner_model
    sess = SketchSession()
    sess._push((m,), (m.initial_state(),))  # reuse the analysed model
    sess.set_level(0, None, 1.0)
    c = sess.curves(0)
    assert np.array_equal(c[0].poles[-1], c[1].poles[0])  # C0: the same numbers
    # C0 at a sharp corner: the two straight-ish sides meet at a large angle
    t0 = c[0](c[0].domain[1], 1)
    t1 = c[1](c[1].domain[0], 1)
    angle = math.degrees(math.acos(np.dot(t0, t1) / np.linalg.norm(t0) / np.linalg.norm(t1)))
    assert angle > 60 and sess.tangent_joins(0) == [False]
    sess.set_continuity(0, None, "C1")
    c = sess.curves(0)
    assert sess.tangent_joins(0) == [True]
    t0 = c[0](c[0].domain[1], 1)
    t1 = c[1](c[1].domain[0], 1)
    np.testing.assert_allclose(t0, t1, rtol=1e-9, atol=1e-9 * np.linalg.norm(t0))
    # one side C0 only: no tangent join
    sess.set_continuity(0, 1, "C0")
    assert sess.tangent_joins(0) == [False]


def test_finest_level_reproduces_the_segment(corner_model):
    m = corner_model
    params = m.proposed
    segs = m.segments(params)
    for i, f in enumerate(m.finest_levels(params)):
        got = m.smoothed_segment(params, i, float(f), "C0")
        u = np.linspace(*segs[i].domain, 201)
        ext = np.ptp(segs[i].poles, axis=0).max()
        assert np.max(np.linalg.norm(got(u) - segs[i](u), axis=1)) < 1e-5 * ext


def test_close_points():
    s = np.linspace(0, 2 * math.pi, 200)
    X = np.c_[np.cos(s), np.sin(s)][:-3]  # a gap of 3 steps, about 1 % of the length
    Y, closed = close_points(X)
    assert closed and np.array_equal(Y[0], Y[-1])
    ell = np.sum(np.linalg.norm(np.diff(X, axis=0), axis=1))
    sk = np.r_[0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    untouched = sk <= 0.85 * ell
    assert np.array_equal(Y[untouched], X[untouched])
    gap = np.linalg.norm(X[0] - X[-1])
    assert np.max(np.linalg.norm(Y - X, axis=1)) <= gap + 1e-12
    half = X[:100]  # a half circle: far from closed
    Z, closed = close_points(half)
    assert not closed and np.array_equal(Z, half)


def test_real_strokes_rectangle_closes_with_four_segments(shared_data):
    from sketchwb_core.points_io import read_strokes

    strokes = [s for s in read_strokes(shared_data / "strokes" / "dollar1-s02-s05.jsonl")
               if s.meta["class"] == "rectangle" and s.meta["subject"] == "s02"][:5]
    sess = SketchSession()
    for s in strokes:
        k = sess.add_stroke(s.xy, s.t)
        assert sess.closed(k)
        c = sess.curves(k)
        assert len(c) == 4, f"rectangle stroke {s.meta} gave {len(c)} segments"
        assert np.array_equal(c[0].poles[0], c[-1].poles[-1])  # closed exactly
        for a, b in zip(c[:-1], c[1:]):
            assert np.array_equal(a.poles[-1], b.poles[0])
    assert sess.n_strokes == 5 and sess.history_length == 5


def test_whole_stroke_level_clipped_and_steps(corner_model):
    m = corner_model
    sess = SketchSession()
    sess._push((m,), (m.initial_state(),))
    fin = m.finest_levels(m.proposed)
    sess.set_level(0, None, 99)
    assert sess.state(0).levels == tuple(float(f) for f in fin)
    sess.set_level(0, None, 2.5)
    assert sess.state(0).levels == (min(2.5, fin[0]), min(2.5, fin[1])) and sess.level(0) == 2.5
    sess.coarser(0)
    assert sess.level(0) == 2.5 - LEVEL_STEP
    sess.finer(0, 1)
    sess.finer(0, 1)
    assert sess.level(0, 1) == min(2.25 + 2 * LEVEL_STEP, fin[1])
    sess.set_level(0, 0, -3)
    assert sess.level(0, 0) == 0.0
    assert [cv.n_poles for cv in sess.curves(0)][0] == 4  # level 0: one cubic Bezier


def test_remove_and_restore_points():
    X = np.r_[np.c_[np.linspace(0, 100, 80), np.zeros(80)],
              np.c_[np.full(80, 100.0), np.linspace(0, 100, 80)][1:],
              np.c_[np.linspace(100, 0, 80), np.full(80, 100.0)][1:]]
    sess = SketchSession(close_tol=0)
    sess.add_stroke(X)
    assert len(sess.state(0).params) == 2
    sess.set_level(0, 2, 1.0)
    kept = sess.state(0).levels[2]
    sess.remove_point(0, 0)
    st1 = sess.state(0)
    assert st1.n_segments == 2 and st1.levels[1] == kept  # the untouched segment keeps its level
    c = sess.curves(0)
    np.testing.assert_allclose(c[0].poles[0], X[0], atol=1e-9)
    sess.restore_points(0)
    assert sess.state(0).n_segments == 3
    sess.undo()
    assert sess.state(0) == st1


def test_errors_are_clear():
    sess = SketchSession()
    with pytest.raises(CurveError, match="at least 4 distinct points"):
        sess.add_stroke([[0, 0], [1, 1], [0, 0]])
    assert sess.n_strokes == 0 and not sess.can_undo
    sess.add_stroke(wave_stroke())
    with pytest.raises(CurveError, match="stroke index"):
        sess.set_level(3, None, 1.0)
    with pytest.raises(CurveError, match="segment index"):
        sess.set_level(0, 7, 1.0)
    with pytest.raises(CurveError, match="continuity"):
        sess.set_continuity(0, 0, "G2")
    with pytest.raises(CurveError, match="number"):
        sess.set_level(0, None, "fine")
    with pytest.raises(CurveError, match="split point"):
        sess.remove_point(0, 5)
    with pytest.raises(CurveError, match="plane points"):
        StrokeModel(np.zeros((10, 3)))


OPS = st.lists(
    st.one_of(
        st.tuples(st.just("level"), st.sampled_from([None, 0, 1]), st.floats(-1, 9, allow_nan=False)),
        st.tuples(st.just("coarser"), st.sampled_from([None, 0, 1]), st.just(0)),
        st.tuples(st.just("finer"), st.sampled_from([None, 0, 1]), st.just(0)),
        st.tuples(st.just("cont"), st.sampled_from([None, 0, 1]), st.sampled_from(["C0", "C1"])),
        st.tuples(st.just("undo"), st.just(None), st.just(0)),
        st.tuples(st.just("redo"), st.just(None), st.just(0)),
    ),
    max_size=25,
)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(ops=OPS)
def test_undo_redo_against_a_plain_history(corner_model, ops):
    """Oracle: a plain list of the states seen, with a cursor (the textbook undo model)."""
    m = corner_model
    sess = SketchSession()
    sess._push((m,), (m.initial_state(),))
    seen = [sess.state(0)]
    pos = 0
    for op, seg, val in ops:
        before = sess.state(0)
        if op == "undo":
            moved = sess.undo()
            assert moved == (pos > 0) or pos == 0
            if pos > 0:
                pos -= 1
            else:  # the first state is the stroke's addition; one more undo removes the stroke
                assert sess.n_strokes == 0
                sess.redo()
            continue
        if op == "redo":
            if pos + 1 < len(seen):
                assert sess.redo()
                pos += 1
            else:
                assert not sess.redo()
            continue
        if op == "level":
            sess.set_level(0, seg, val)
        elif op == "coarser":
            sess.coarser(0, seg)
        elif op == "finer":
            sess.finer(0, seg)
        else:
            sess.set_continuity(0, seg, val)
        after = sess.state(0)
        if after != before:
            del seen[pos + 1:]
            seen.append(after)
            pos += 1
        assert sess.state(0) == seen[pos]
    # unwind everything: every state comes back in reverse order
    for k in range(pos, -1, -1):
        assert sess.state(0) == seen[k]
        if k:
            assert sess.undo()


# ------------------------------------------------------------ joining strokes end to end
def _pieces(xy, t, n):
    """A stroke cut into n pieces; each piece after the first starts one sample after the cut
    (the pen lifted and put down again a sample later), so the ends do not meet exactly."""
    cuts = [int(round(len(xy) * k / n)) for k in range(n + 1)]
    return [(xy[a + (1 if a else 0):b], t[a + (1 if a else 0):b]) for a, b in zip(cuts[:-1], cuts[1:])]


def _polyline_length(P):
    return float(np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1)))


def _shoelace(P):
    x, y = P[:, 0], P[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_pieces_of_a_real_rectangle_join_into_one_closed_profile(shared_data):
    from sketchwb_core.points_io import read_strokes

    rects = [s for s in read_strokes(shared_data / "strokes" / "dollar1-s02-s05.jsonl") if s.meta["class"] == "rectangle"]
    tested = 0
    for s in rects[:12]:
        xy = np.c_[s.xy[:, 0], -s.xy[:, 1]]
        for n in (2, 3, 4):
            pcs = _pieces(xy, s.t, n)
            # the oracle's rule, from the raw samples: consecutive pieces and last -> first meet when the
            # gap is within 8 % of the longer piece's polyline length; keep the clear cases only
            gaps = [(np.linalg.norm(pcs[i][0][-1] - pcs[(i + 1) % n][0][0]),
                     0.08 * max(_polyline_length(pcs[i][0]), _polyline_length(pcs[(i + 1) % n][0]))) for i in range(n)]
            if any(g > 0.8 * tol for g, tol in gaps) or close_points(pcs[-1][0])[1]:
                continue
            tested += 1
            sess = SketchSession()
            for P, T in pcs:
                sess.add_stroke(P, T)
            want = sorted([(i + 1, "start", i, "end") for i in range(n - 1)] + [(n - 1, "end", 0, "start")])
            assert sorted(sess.joins()) == want
            assert sess.free_ends() == []
            # ends exactly equal at every join, whatever level is chosen
            sess.set_level(0, None, 1.5)
            first = [sess.curves(k)[0].poles[0] for k in range(n)]
            last = [sess.curves(k)[-1].poles[-1] for k in range(n)]
            for k in range(n):
                assert np.array_equal(last[k], first[(k + 1) % n])
            # the joined profile encloses the rectangle the pen drew (area within 3 %)
            P = np.vstack([c(np.linspace(*c.domain, 400)) for k in range(n) for c in sess.curves(k)])
            assert abs(_shoelace(P) / _shoelace(xy) - 1) < 0.03
    assert tested >= 5, f"only {tested} clear cases among the rectangles"


def test_snapping_is_local_and_undoable():
    X, T = corner_stroke()
    sess = SketchSession()
    sess.add_stroke(X, T)
    end = sess.curves(0)[-1].poles[-1]
    s = np.linspace(0, 1, 200)
    tail = np.c_[end[0] + 3.0 + 60 * s, end[1] + 2.0 + 20 * s**2]  # starts 3.6 from the end: within 8 % of 100+
    ref = StrokeModel(tail, None)
    k = sess.add_stroke(tail)
    assert sess.joins() == [(1, "start", 0, "end")]
    m = sess.model(k)
    assert np.array_equal(m.end_point("start"), end)
    # only the poles next to the start moved (SNAP_RAMP of them, linearly less): the far half is untouched
    a, b = m.curve.domain
    u = np.linspace(a + 0.5 * (b - a), b, 50)
    np.testing.assert_allclose(m.curve(u), ref.curve(u), rtol=0, atol=1e-12)
    # undo: the joined stroke is gone, the first stroke's end is free again; a far stroke does not snap
    sess.undo()
    assert sess.joins() == [] and len(sess.free_ends()) == 2
    far = tail + [0.0, 40.0]
    sess.add_stroke(far)
    assert sess.joins() == []
    # a deleted stroke's join disappears with it
    sess.undo()
    sess.redo()
    sess.undo()
    sess.add_stroke(tail)
    sess.delete_stroke(0)
    assert sess.joins() == [] and len(sess.free_ends()) == 2
