"""The robust comb scale against closed forms and an independent dense evaluation.

Reference curvature: the Cox-de Boor basis of ``oracles`` (no project code), on a
dense parameter grid, each sample weighted by the arc length it covers
(trapezoids of the dense polyline); percentiles of that weighted distribution.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, CurveError
from sketchwb_core.curvature import auto_scale
from sketchwb_core.fairness import ROBUST_SPREAD, robust_comb_scale

from oracles import cox_de_boor_derivative

DENSE = 100_001


def arc(r: float, x: float, angle: float) -> BSplineCurve:
    """A circular arc of radius r and the given angle (< pi), one rational quadratic, starting at (x + r, 0)."""
    w = math.cos(angle / 2)
    P = [[x + r, 0.0], [x + r, r * math.tan(angle / 2)], [x + r * math.cos(angle), r * math.sin(angle)]]
    return BSplineCurve(2, [0, 0, 0, 1, 1, 1], P, [1, w, 1])


def bowed_square(eps: float, bow: float = 0.05, per_side: int = 6) -> BSplineCurve:
    """An open cubic around a 10 x 10 square with slightly bowed sides; each corner has poles
    ``eps`` before and after it (a rounded corner whose radius shrinks with ``eps``)."""
    corners = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    pts = []
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        d = (b - a) / 10
        n = np.array([d[1], -d[0]])
        pts += ([a - eps * (a - corners[i - 1]) / 10] if i else []) + [a, a + eps * d]
        pts += [a + t * 10 * d + bow * 10 * math.sin(math.pi * t) * n for t in np.linspace(0, 1, per_side + 1)[1:-1]]
    pts += [corners[0] - eps * (corners[0] - corners[3]) / 10, corners[0]]
    P = np.array(pts)
    m, p = len(P), 3
    return BSplineCurve(p, np.r_[np.zeros(p + 1), np.linspace(0, 1, m - p + 1)[1:-1], np.ones(p + 1)], P)


def dense(c: BSplineCurve) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(points, curvature, arc-length weights) on a dense grid, from the Cox-de Boor basis."""
    u = np.linspace(c.domain[0], c.domain[1], DENSE)
    w = np.ones(c.n_poles) if c.weights is None else np.asarray(c.weights, float)
    H = [cox_de_boor_derivative(c.knots, c.degree, u, k) @ np.c_[c.poles * w[:, None], w] for k in range(3)]
    P = H[0][:, :2] / H[0][:, 2:]
    d1 = (H[1][:, :2] - H[1][:, 2:] * P) / H[0][:, 2:]
    d2 = (H[2][:, :2] - 2 * H[1][:, 2:] * d1 - H[2][:, 2:] * P) / H[0][:, 2:]
    k = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.linalg.norm(d1, axis=1) ** 3
    seg = np.linalg.norm(np.diff(P, axis=0), axis=1)
    wt = np.r_[seg, 0.0] / 2 + np.r_[0.0, seg] / 2
    return P, k, wt


def weighted_quantile(k: np.ndarray, w: np.ndarray, q: float) -> float:
    o = np.argsort(k)
    cw = np.cumsum(w[o])
    return float(k[o][np.searchsorted(cw, q * cw[-1])])


def diagonal(points: np.ndarray) -> float:
    return float(np.linalg.norm(points.max(axis=0) - points.min(axis=0)))


def test_a_circle_gets_the_percentile_scale():
    c = arc(3.0, 0.0, 2.0)
    P, _, _ = dense(c)
    np.testing.assert_allclose(robust_comb_scale(c), 0.2 * diagonal(P) * 3.0, rtol=1e-3)
    np.testing.assert_allclose(robust_comb_scale([c]), auto_scale([c]), rtol=1e-3)


def test_tight_bends_over_a_fifth_of_the_length_are_capped_by_the_median():
    # curvature 0.1 over 4 units of length, 1 over 1 unit: q90 = 1, median 0.1
    arcs = [arc(10, 0, 0.2), arc(1, 5, 1.0), arc(10, 20, 0.2)]
    P = np.vstack([dense(a)[0] for a in arcs])
    D = diagonal(P)
    s = robust_comb_scale(arcs)
    np.testing.assert_allclose(s, 0.2 * D / (ROBUST_SPREAD * 0.1), rtol=1e-3)
    # the plain percentile is taken over by the bend: the median tooth 2 % of D there, 4 % here
    np.testing.assert_allclose(auto_scale(arcs) * 0.1 / D, 0.02, rtol=2e-3)
    np.testing.assert_allclose(s * 0.1 / D, 0.04, rtol=2e-3)


def test_a_short_spike_is_ignored():
    arcs = [arc(10, 0, 0.2), arc(0.01, 5, 1.0), arc(10, 20, 0.2)]  # the spike: 0.25 % of the length
    P = np.vstack([dense(a)[0] for a in arcs])
    np.testing.assert_allclose(robust_comb_scale(arcs), 0.2 * diagonal(P) / 0.1, rtol=1e-3)


@pytest.mark.parametrize("eps", [1.0, 0.5, 0.2, 0.05, 0.01])
def test_near_corners_leave_the_median_tooth_readable(eps):
    c = bowed_square(eps)
    P, k, w = dense(c)
    D = diagonal(P)
    assert k.max() > 20 * weighted_quantile(k, w, 0.5)  # the corners are spikes
    s = robust_comb_scale(c)
    median_tooth = s * weighted_quantile(k, w, 0.5) / D
    assert 0.02 <= median_tooth <= 0.2, median_tooth
    # the teeth at the reference curvature are a fifth of the size, never those of the spikes
    assert s * k.max() / D > 0.2


def test_the_plain_percentile_fails_where_the_robust_one_does_not():
    c = bowed_square(1.0)
    _, k, w = dense(c)
    P = dense(c)[0]
    D = diagonal(P)
    med = weighted_quantile(k, w, 0.5)
    assert auto_scale([c]) * med / D < 0.02 <= robust_comb_scale(c) * med / D


def test_straight_curves_get_scale_one():
    line = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [3, 4]])
    assert robust_comb_scale([line, line]) == 1.0


def test_rounded_polygon_is_scaled_to_its_corners():
    # a straight segment and a quarter circle of radius 2: only the arc has curvature
    seg = BSplineCurve(1, [0, 0, 1, 1], [[2, -20], [2, 0]])
    quarter = arc(2.0, 0.0, math.pi / 2)
    P = np.vstack([dense(seg)[0], dense(quarter)[0]])
    np.testing.assert_allclose(robust_comb_scale([seg, quarter]), 0.2 * diagonal(P) * 2.0, rtol=1e-3)


def test_bad_input_is_refused_clearly():
    c = arc(1, 0, 1)
    for bad, msg in [([], "non-empty list"), ("x", "non-empty list"), ([c, 3], "item 1 is a int"),
                     ((c,), None)]:
        if msg is None:
            assert robust_comb_scale(bad) > 0
            continue
        with pytest.raises(CurveError, match=msg):
            robust_comb_scale(bad)
    with pytest.raises(CurveError, match="fraction"):
        robust_comb_scale(c, fraction=0)
    with pytest.raises(CurveError, match="spread"):
        robust_comb_scale(c, spread=0.5)
    with pytest.raises(CurveError, match="percentile"):
        robust_comb_scale(c, percentile=float("nan"))
