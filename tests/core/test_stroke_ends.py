"""C1 ends of pen strokes: no hook where the pen curls as it lands or lifts, and a tangent seam.

* A pen that curls at its ends (a turn of about a right angle within the first
  or last few percent of the length, too gentle for the pen-hook removal of
  the segmentation) leaves samples that hook; with C1 the stroke's ends follow
  their robust end line instead and do not hook at levels 2-6 (hook test
  written here from its definition, on dense samples of the curve).
* The same on the shared real strokes (all classes, every 16th stroke and the
  strokes whose own samples hook at an end).
* :func:`straight_end_poles` reproduces its line exactly over the window.
* A closed stroke without a corner where the pen met itself gets a tangent
  closing join with C1 (same derivative on both sides, and dense samples of
  the two sides meet without a turn); with a corner there, the ends keep their
  own directions.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, uniform_knots
from sketchwb_core.stroke_session import SketchSession, StrokeModel, StrokeState, straight_end_poles

LEVELS = np.arange(2.0, 6.01, 0.5)
#: Hook: within the last TAIL of the arc length the tangent leaves the chord of the last CHORD by
#: more than ANGLE degrees, or the last LOOP of the curve crosses itself.
TAIL, CHORD, ANGLE, LOOP = 0.05, 0.10, 45.0, 0.25


def _angle_deg(u: np.ndarray, v: np.ndarray) -> float:
    c = float(np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v)))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def _crosses(P: np.ndarray) -> bool:
    """Two non-adjacent edges of the polyline ``P`` cross (all pairs)."""
    A, B = P[:-1], P[1:]
    i, j = np.triu_indices(A.shape[0], 2)

    def side(p, q, r):
        return (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0])

    a, b, c, d = A[i], B[i], A[j], B[j]
    return bool(np.any((side(a, b, c) * side(a, b, d) < 0) & (side(c, d, a) * side(c, d, b) < 0)))


def polyline_hooks(X: np.ndarray, T: np.ndarray) -> bool:
    """The hook test at the last point of a dense polyline ``X`` with tangents ``T`` (drawing order)."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    ell = float(s[-1])
    if ell <= 0:
        return False
    k = int(np.searchsorted(s, (1 - CHORD) * ell))
    chord = X[-1] - X[k]
    for i in np.nonzero(s >= (1 - TAIL) * ell)[0]:
        if np.linalg.norm(T[i]) == 0 or _angle_deg(T[i], chord) > ANGLE:
            return True
    return _crosses(X[s >= (1 - LOOP) * ell])


def curve_hooks(curve: BSplineCurve, end: str) -> bool:
    a, b = curve.domain
    u = np.linspace(a, b, 1201)
    if end == "start":
        u = u[::-1]
    return polyline_hooks(curve(u), curve(u, 1) * (1.0 if end == "end" else -1.0))


def sample_hooks(X: np.ndarray, end: str) -> bool:
    """The hook test on the samples themselves (edge directions as tangents)."""
    Y = X if end == "end" else X[::-1]
    T = np.diff(Y, axis=0)
    return polyline_hooks(Y[1:], T)


def c1_ends(m: StrokeModel, level: float):
    p = m.proposed
    fin = m.finest_levels(p)
    first = m.smoothed_segment(p, 0, min(level, fin[0]), "C1")
    last = m.smoothed_segment(p, len(fin) - 1, min(level, fin[-1]), "C1")
    return first, last


def curled_stroke(kind: str, seed: int) -> np.ndarray:
    """A screen-like stroke (a few hundred pixels, a sample about every 2.5) whose pen curls at
    both ends: 11 pixels (about 4 % of the length) turning by 108 degrees on a radius of 6 before
    its first and after its last sample; jitter 0.5."""
    rng = np.random.default_rng(seed)
    if kind == "line":
        t = np.linspace(0, 1, 110)[:, None]
        X = t * np.array([[260.0, 50.0]])
    elif kind == "arc":
        phi = np.linspace(0, 1.3 * math.pi, 160)
        X = 100 * np.c_[np.cos(phi), np.sin(phi)]
    else:  # "wave"
        t = np.linspace(0, 1, 140)
        X = np.c_[320 * t, 35 * np.sin(2.5 * math.pi * t)]

    def curl(P0: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Five samples on a circle of radius 6, turning by 108 degrees, drawn into ``P0`` with
        direction ``d`` there: p(a) = c - 6 n cos a - 6 d sin a, c = P0 + 6 n, a from 0.6 pi
        down to (not including) 0."""
        n = np.array([-d[1], d[0]])
        c = P0 + 6.0 * n
        a = np.linspace(0.6 * math.pi, 0.0, 6)[:-1]
        return c - 6.0 * np.cos(a)[:, None] * n - 6.0 * np.sin(a)[:, None] * d

    d0 = (X[1] - X[0]) / np.linalg.norm(X[1] - X[0])
    d1 = (X[-1] - X[-2]) / np.linalg.norm(X[-1] - X[-2])
    head = curl(X[0], d0)
    tail = curl(X[-1], -d1)[::-1]
    Y = np.r_[head, X, tail]
    return Y + rng.normal(0, 0.5, Y.shape)


@pytest.mark.parametrize("kind", ["line", "arc", "wave"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_no_hooks_where_the_pen_curls(kind, seed):
    X = curled_stroke(kind, seed)
    assert sample_hooks(X, "start") and sample_hooks(X, "end")  # the samples themselves hook
    m = StrokeModel(X)
    for L in LEVELS:
        first, last = c1_ends(m, float(L))
        assert not curve_hooks(first, "start"), f"hook at the start, level {L}"
        assert not curve_hooks(last, "end"), f"hook at the end, level {L}"


def test_the_hook_test_sees_a_curl_and_passes_a_line():
    t = np.linspace(0.0, 100.0, 201)
    line = np.c_[t, 0.2 * t]
    assert not sample_hooks(line, "end") and not sample_hooks(line, "start")
    bent = np.r_[line, line[-1] + np.c_[np.zeros(4), np.arange(1.0, 5.0)]]
    assert sample_hooks(bent, "end")


def test_c1_ends_keep_the_end_points_and_stay_near_a_clean_stroke():
    """The straight end pieces replace the curls only: the end points are the curve's own, and
    beyond the end pieces (0.3 rad = 30 px from the ends; the pieces are 5 % of the 408 px
    stroke) the C1 curve at the finest level stays within 2 of the noiseless arc."""
    X = curled_stroke("arc", 3)
    m = StrokeModel(X)
    first, last = c1_ends(m, 6.0)
    np.testing.assert_array_equal(first.poles[0], m.end_point("start"))
    np.testing.assert_array_equal(last.poles[-1], m.end_point("end"))
    fin = m.finest_levels(m.proposed)
    st = StrokeState(m.proposed, tuple(float(f) for f in fin), ("C1",) * len(fin))
    Y = np.vstack([c(np.linspace(*c.domain, 800)) for c in m.curves(st)])
    r = np.linalg.norm(Y, axis=1)
    ang = np.unwrap(np.arctan2(Y[:, 1], Y[:, 0]))
    inner = (ang > 0.3) & (ang < 1.3 * math.pi - 0.3)  # past the curl and the straight end piece (5 %)
    assert np.max(np.abs(r[inner] - 100.0)) < 2.0


def test_straight_end_poles_reproduce_the_line():
    rng = np.random.default_rng(4)
    P = rng.normal(size=(35, 2)) * 10
    Q, D = np.array([1.0, 2.0]), np.array([30.0, -12.0])
    for end in ("start", "end"):
        R = straight_end_poles(P, end, Q, D, 0.1)
        c = BSplineCurve(3, uniform_knots(32), R)
        if end == "start":
            u = np.linspace(0.0, 0.1 - 3.0 / 32, 50)  # the window less the support of the first kept pole
            want = Q + u[:, None] * D
        else:
            u = np.linspace(0.9 + 3.0 / 32, 1.0, 50)
            want = Q - (1.0 - u)[:, None] * D
        np.testing.assert_allclose(c(u), want, atol=1e-9)
        np.testing.assert_allclose(c(1.0 if end == "end" else 0.0, 1), D, rtol=1e-9)
        changed = np.nonzero(np.any(R != P, axis=1))[0]
        assert 2 <= len(changed) <= 35 // 3
        assert (changed.max() < 17) if end == "start" else (changed.min() > 17)


def test_c1_ends_of_the_shared_strokes_do_not_hook(shared_data):
    rows = [json.loads(line) for line in (shared_data / "strokes" / "dollar1-s02-s05.jsonl").read_text().splitlines()
            if line.strip()]
    picked = []
    for k, r in enumerate(rows):
        P = np.array(r["points"], dtype=float)
        if k % 16 == 0 or (len(picked) < 150 and (sample_hooks(P[:, :2], "start") or sample_hooks(P[:, :2], "end"))):
            picked.append(P)
    assert len(picked) >= 150
    bad = []
    for P in picked:
        m = StrokeModel(P[:, :2], P[:, 2])
        for L in LEVELS:
            first, last = c1_ends(m, float(L))
            if curve_hooks(first, "start") or curve_hooks(last, "end"):
                bad.append((P[0].tolist(), float(L)))
    assert not bad, f"{len(bad)} hooks: {bad[:5]}"


# ------------------------------------------------------------------ seams
def blob(n: int = 240, seed: int = 0, start: float = 0.4) -> np.ndarray:
    """A closed smooth blob (r = 100 + 15 cos 3t) drawn from angle ``start``, jitter 0.5, back to its start."""
    t = start + np.linspace(0.0, 2 * math.pi, n)
    r = 100 + 15 * np.cos(3 * t)
    X = np.c_[r * np.cos(t), r * np.sin(t)]
    X = X + np.random.default_rng(seed).normal(0, 0.5, X.shape)
    X[-1] = X[0]
    return X


def teardrop(n: int = 240, seed: int = 0) -> np.ndarray:
    """A closed teardrop drawn from its tip: the pen meets itself at a corner of about 90 degrees."""
    t = np.linspace(0.0, 1.0, n)
    phi = 2 * math.pi * t
    x = 120 * np.sin(phi / 2)
    y = 70 * np.sin(phi)
    X = np.c_[x, y] + np.random.default_rng(seed).normal(0, 0.4, (n, 2))
    X[-1] = X[0]
    return X


def _seam_turn(curves, steps: float = 1e-5) -> float:
    """Degrees between the chords of the last and the first ``steps`` of the parameter at the seam."""
    last, first = curves[-1], curves[0]
    a, b = last.domain
    c, d = first.domain
    u = last(b) - last(b - steps * (b - a))
    v = first(c + steps * (d - c)) - first(c)
    return _angle_deg(u, v)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_closed_stroke_without_a_seam_corner_closes_tangent(seed):
    sess = SketchSession()
    sess.add_stroke(blob(seed=seed))
    assert sess.closed(0)
    for L in (2.0, 3.5, 5.0):
        sess.set_continuity(0, None, "C1")
        sess.set_level(0, None, L)
        cs = sess.curves(0)
        assert np.array_equal(cs[-1].poles[-1], cs[0].poles[0])
        assert sess.closing_tangent(0)
        # the same derivative (with respect to the stroke's own parameter) on both sides
        np.testing.assert_allclose(cs[-1](cs[-1].domain[1], 1), cs[0](cs[0].domain[0], 1), rtol=1e-9, atol=1e-9)
        assert _seam_turn(cs) < 0.05
    sess.set_continuity(0, 0, "C0")
    assert not sess.closing_tangent(0)


def test_closed_stroke_with_a_seam_corner_keeps_its_corner():
    sess = SketchSession()
    sess.add_stroke(teardrop())
    assert sess.closed(0)
    sess.set_continuity(0, None, "C1")
    assert not sess.closing_tangent(0)
    assert _seam_turn(sess.curves(0)) > 45.0


def test_straight_end_poles_refuses_bad_input():
    from sketchwb_core.bspline import CurveError

    P = np.zeros((7, 2))
    with pytest.raises(CurveError, match="end must be one of"):
        straight_end_poles(P, "middle", np.zeros(2), np.ones(2), 0.1)
    with pytest.raises(CurveError, match="poles of a cubic"):
        straight_end_poles(np.zeros((3, 2)), "start", np.zeros(2), np.ones(2), 0.1)
