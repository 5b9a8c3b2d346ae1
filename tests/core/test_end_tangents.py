"""End tangents of pen strokes with C1 ends: robust directions, no hooks (thesis 4.7).

* The C1 end direction of a noisy straight or circular stroke against the known
  direction of the line or arc there (bounds computed from the noise and the
  length of the end piece the direction is fitted on).
* No hook or loop at the ends of synthetic noisy strokes at levels 2-6, by a
  hook test written here from its definition.
* Curves that are not pen strokes keep their exact end derivatives with C1.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, uniform_knots
from sketchwb_core.smoothing import smooth
from sketchwb_core.splitting import smooth_segment, split_curve
from sketchwb_core.stroke_session import END_TANGENT_FRACTION, StrokeModel, end_tangent

LEVELS = np.arange(2.0, 6.01, 0.25)


def angle_deg(u, v) -> float:
    c = float(np.dot(u, v) / (np.linalg.norm(u) * np.linalg.norm(v)))
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def c1_ends(model: StrokeModel, level: float):
    """First and last segments of the stroke, every segment at ``level`` (clipped), C1."""
    p = model.proposed
    fin = model.finest_levels(p)
    first = model.smoothed_segment(p, 0, min(level, fin[0]), "C1")
    last = model.smoothed_segment(p, len(fin) - 1, min(level, fin[-1]), "C1")
    return first, last


def noisy(X: np.ndarray, sigma: float, seed: int) -> np.ndarray:
    return X + np.random.default_rng(seed).normal(0.0, sigma, X.shape)


# ------------------------------------------------------------- directions
@pytest.mark.parametrize("seed", range(6))
def test_end_direction_of_a_noisy_line(seed):
    """A line of 300 units, 301 samples, noise 0.5: over the end piece of 5 % (15 units,
    about 15 samples) a line fit's direction has a standard error of about
    sigma * sqrt(12 / n) / length = 0.03 rad; five of those bound it."""
    theta = 0.3 + seed
    d = np.array([math.cos(theta), math.sin(theta)])
    t = np.linspace(0.0, 300.0, 301)
    X = noisy(t[:, None] * d, 0.5, seed)
    m = StrokeModel(X)
    assert m.proposed == ()
    n_tail = END_TANGENT_FRACTION * 300.0  # one sample a unit
    bound = math.degrees(5 * 0.5 * math.sqrt(12.0 / n_tail) / (END_TANGENT_FRACTION * 300.0))
    for L in (2.0, 4.0, 6.0):
        first, last = c1_ends(m, L)
        assert angle_deg(first(first.domain[0], 1), d) < bound
        assert angle_deg(last(last.domain[1], 1), d) < bound


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("sweep", [90.0, 180.0])
def test_end_direction_of_a_noisy_arc(seed, sweep):
    """A circular arc: a line fitted to its last 5 % is the chord direction of that
    piece, half its turning (5 % of the sweep) from the end tangent; plus the noise
    bound of the line test."""
    R = 100.0
    phi = np.linspace(0.0, math.radians(sweep), 400)
    X = noisy(R * np.c_[np.cos(phi), np.sin(phi)], 0.3, seed)
    m = StrokeModel(X)
    assert m.proposed == ()
    ell = R * math.radians(sweep)
    end_t = np.array([-math.sin(phi[-1]), math.cos(phi[-1])])
    start_t = np.array([0.0, 1.0])
    bias = 0.5 * END_TANGENT_FRACTION * sweep
    n_tail = END_TANGENT_FRACTION * 400
    noise = math.degrees(5 * 0.3 * math.sqrt(12.0 / n_tail) / (END_TANGENT_FRACTION * ell))
    for L in (2.0, 4.0, 6.0):
        first, last = c1_ends(m, L)
        assert angle_deg(first(first.domain[0], 1), start_t) < bias + noise + 1.0
        assert angle_deg(last(last.domain[1], 1), end_t) < bias + noise + 1.0


def test_end_tangent_of_an_exact_line_and_its_size():
    """On a line traced at constant speed (a cubic Bezier with equally spaced poles on
    a line) the direction is the line's and the size the speed."""
    P = np.c_[np.linspace(0, 6, 4), 0.5 * np.linspace(0, 6, 4)]
    c = BSplineCurve(3, uniform_knots(1), P)
    v = end_tangent(c, "end", 1.0)
    np.testing.assert_allclose(v, c(1.0, 1), rtol=1e-6)
    v0 = end_tangent(c, "start", 1.0)
    np.testing.assert_allclose(v0, c(0.0, 1), rtol=1e-6)


# ------------------------------------------------------------------ hooks
#: Hook test: within the last 5 % of the arc length the tangent leaves the chord of
#: the last 10 % by more than 45 degrees, or the last 25 % crosses itself.
TAIL, CHORD, ANGLE, LOOP = 0.05, 0.10, 45.0, 0.25


def _segments_cross(P: np.ndarray) -> bool:
    """Whether two non-adjacent edges of the polyline ``P`` cross (brute force over all pairs)."""
    A, B = P[:-1], P[1:]
    i, j = np.triu_indices(A.shape[0], 2)

    def side(p, q, r):
        return (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (q[:, 1] - p[:, 1]) * (r[:, 0] - p[:, 0])

    a, b, c, d = A[i], B[i], A[j], B[j]
    return bool(np.any((side(a, b, c) * side(a, b, d) < 0) & (side(c, d, a) * side(c, d, b) < 0)))


def hooked(curve: BSplineCurve, end: str) -> bool:
    a, b = curve.domain
    u = np.linspace(a, b, 801)
    if end == "start":
        u = u[::-1]
    X = curve(u)
    D = curve(u, 1) * (1 if end == "end" else -1)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    ell = s[-1]
    k = int(np.searchsorted(s, (1 - CHORD) * ell))
    chord = X[-1] - X[k]
    for i in np.nonzero(s >= (1 - TAIL) * ell)[0]:
        if np.linalg.norm(D[i]) == 0 or angle_deg(D[i], chord) > ANGLE:
            return True
    return _segments_cross(X[s >= (1 - LOOP) * ell][::4])


def hooked_stroke(kind: str, seed: int) -> np.ndarray:
    """Screen-like strokes (a few hundred pixels, jitter 0.7 px) with sharp pen ticks
    of a few pixels at both ends, as pens leave them."""
    rng = np.random.default_rng(seed)
    if kind == "line":
        t = np.linspace(0, 1, 120)[:, None]
        X = t * np.array([[250.0, 40.0]])
    elif kind == "arc":
        phi = np.linspace(0, 1.4 * math.pi, 200)
        X = 90 * np.c_[np.cos(phi), np.sin(phi)]
    elif kind == "corner":
        X = np.r_[np.c_[np.linspace(0, 200, 80), np.zeros(80)], np.c_[np.full(60, 200.0), np.linspace(0, 150, 61)[1:]]]
    else:  # "wave"
        t = np.linspace(0, 1, 220)
        X = np.c_[300 * t, 40 * np.sin(3 * math.pi * t)]
    d0 = X[1] - X[0]
    d1 = X[-1] - X[-2]
    d0, d1 = d0 / np.linalg.norm(d0), d1 / np.linalg.norm(d1)
    turn = np.array([[0.0, -1.0], [1.0, 0.0]])
    head = X[0] + np.array([2.0, 4.0, 6.0])[::-1, None] * (0.4 * d0 + turn @ d0)[None, :]
    tail = X[-1] + np.array([2.0, 4.0, 6.0])[:, None] * (-0.4 * d1 + turn @ d1)[None, :]
    return np.r_[head, X, tail] + rng.normal(0, 0.7, (X.shape[0] + 6, 2))


@pytest.mark.parametrize("kind", ["line", "arc", "corner", "wave"])
@pytest.mark.parametrize("seed", [0, 1])
def test_no_hooks_at_levels_2_to_6(kind, seed):
    m = StrokeModel(hooked_stroke(kind, seed))
    for L in LEVELS:
        first, last = c1_ends(m, float(L))
        assert not hooked(first, "start"), f"hook at the start, level {L}"
        assert not hooked(last, "end"), f"hook at the end, level {L}"


def test_hook_test_sees_a_hook():
    """The hook test itself: a line ending in a sharp return, and a small loop, are hooks."""
    P = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [3.1, 0.4], [2.9, 0.5], [2.8, 0.4]])
    c = BSplineCurve(3, np.r_[[0.0] * 4, np.linspace(0, 1, 5)[1:-1], [1.0] * 4], P)
    assert hooked(c, "end")
    assert not hooked(BSplineCurve(3, uniform_knots(4), np.c_[np.arange(7.0), np.zeros(7)]), "end")


# ------------------------------------------------------ CAD edges unchanged
def test_curves_that_are_not_strokes_keep_their_exact_end_derivatives():
    rng = np.random.default_rng(2)
    P = np.cumsum(rng.normal(size=(35, 2)), axis=0)
    c = BSplineCurve(3, uniform_knots(32), P)
    for L in (2.0, 3.5):
        out = smooth(c, L, "C1").curve
        np.testing.assert_allclose(out(0.0, 1), c(0.0, 1), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(out(1.0, 1), c(1.0, 1), rtol=1e-9, atol=1e-9)
    segs = split_curve(c, [0.5])
    sm = smooth_segment(segs, 0, 2.0, "C1").segments[0]
    np.testing.assert_allclose(sm(0.0, 1), c(0.0, 1), rtol=1e-9, atol=1e-6)
