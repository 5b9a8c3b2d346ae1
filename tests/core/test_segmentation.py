"""Multi-level segmentation (thesis 4.6): both methods against independent truths.

* Synthetic curves A-D (``synthetic_curves.py``) with known corners and cusps:
  every one is found, nothing is proposed inside a straight run or an arc.
* The thesis rule's pieces against brute force: curvature sign changes of
  curves with known inflections, the baseline level rule over all levels, the
  threshold formula on graphs with known maxima, the distance graph by an
  independent evaluation, the proposals as the local maxima above ``tr``.
* The multiscale rule's formula on exact arcs and corners, its invariance
  under similarity transforms and reversal, the pen-speed cue.
* The documented results for straight, closed, spiky, very short and
  back-and-forth strokes, and the real strokes' implied corner counts.
"""

import json
import math

import numpy as np
import pytest

from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots
from sketchwb_core.fitting import chord_parameters, fit_stroke
from sketchwb_core.smoothing import tremor_filter
from sketchwb_core.multires import Multiresolution
from sketchwb_core.segmentation import (
    CORNER_TURN,
    END_FRACTION,
    GRAPH_SAMPLES,
    MERGE_RADIUS,
    Segmentation,
    _turning_excess,
    baseline_level,
    corner_curve,
    curvature_sign_changes,
    drop_spikes,
    plane_coordinates,
    segment,
    segment_stroke,
    thesis_threshold,
)
from oracles import cox_de_boor, cox_de_boor_derivative
from synthetic_curves import ALL_TESTS

#: A true feature must be found this close (in the curve's parameter, i.e. chord length).
FEATURE_TOL = 0.01
#: Outside this distance from any join a proposal lies "inside" a run.
RUN_MARGIN = 0.025


def line(a, b, n):
    return np.c_[np.linspace(a[0], b[0], n), np.linspace(a[1], b[1], n)]


# ---------------------------------------------------------------- tests A-D
@pytest.mark.parametrize("make", ALL_TESTS, ids=lambda f: f.__name__)
@pytest.mark.parametrize("noise,seed", [(0.0, 0), (0.002, 1), (0.002, 2), (0.004, 3)])
@pytest.mark.parametrize("with_times", [False, True])
def test_synthetic_features_found_and_nothing_inside_runs(make, noise, seed, with_times):
    c = make(noise=noise, seed=seed, slow_corners=with_times)
    seg = segment_stroke(c.points, c.times if with_times else None)
    got = seg.params
    for q in c.required():
        assert got.size and np.min(np.abs(got - q)) < FEATURE_TOL, f"feature at {q:.4f} missed: {got}"
    joins = c.params()[[i for i, _ in c.joins]]
    for p in got:
        assert np.min(np.abs(joins - p)) < RUN_MARGIN, f"point at {p:.4f} inside a run ({joins})"
    # no join gets two points
    nearest = [int(np.argmin(np.abs(joins - p))) for p in got]
    assert len(set(nearest)) == len(nearest)
    # and the points are on the curve that was segmented
    assert np.allclose(seg.points, seg.curve(got))


def test_synthetic_truth_is_what_it_claims():
    """The test curves themselves: corners turn, runs are straight or circular."""
    for make in ALL_TESTS:
        c = make(n=4000)
        X = c.points
        for kind, i0, i1 in c.runs:
            P = X[i0 : i1 + 1]
            if kind == "line":
                d = P[-1] - P[0]
                nrm = np.array([-d[1], d[0]]) / np.linalg.norm(d)
                assert np.abs((P - P[0]) @ nrm).max() < 1e-9
            else:  # an arc: all points at one distance from the circumcentre
                A, B, C = P[0], P[len(P) // 2], P[-1]
                M = 2 * np.array([B - A, C - A])
                ctr = np.linalg.solve(M, [B @ B - A @ A, C @ C - A @ A])
                r = np.linalg.norm(P - ctr, axis=1)
                assert np.ptp(r) < 1e-9 * r.mean()
        for i, kind in c.joins:
            t1, t2 = X[i] - X[i - 1], X[i + 1] - X[i]
            ang = math.degrees(math.atan2(t1[0] * t2[1] - t1[1] * t2[0], t1 @ t2))
            if kind == "corner":
                assert abs(ang) > 55
            elif kind == "cusp":
                assert abs(ang) > 175
            else:
                assert abs(ang) < 2


# ------------------------------------------------------- thesis pieces
def spline_of(f, level=7, n=4000):
    """The L2 fit of a parametric function on a fine uniform level (an accurate stand-in)."""
    t = np.linspace(0, 1, n)
    return fit_stroke(f(t), level=level).curve


@pytest.mark.parametrize("k", [0, 1, 2, 3, 5])
def test_curvature_sign_changes_of_a_sine(k):
    # y = a sin((k + 1) pi x): y'' changes sign at the k interior zeros
    c = spline_of(lambda t: np.c_[t, 0.05 * np.sin((k + 1) * np.pi * t)])
    assert curvature_sign_changes(c) == k


def test_curvature_sign_changes_ignore_numerical_zero():
    c = BSplineCurve(3, uniform_knots(8), np.c_[np.linspace(0, 1, 11), np.zeros(11)])
    assert curvature_sign_changes(c) == 0
    # a circle arc has constant curvature sign
    arc = spline_of(lambda t: np.c_[np.cos(3 * t), np.sin(3 * t)])
    assert curvature_sign_changes(arc) == 0


def _dense_changes(poles, j, n=8001):
    """Sign changes of x'y'' - y'x'' of level-j poles by the Cox-de Boor oracle."""
    t = np.r_[[0.0] * 3, np.linspace(0, 1, 2**j + 1), [1.0] * 3]
    x = np.linspace(0, 1, n)
    d1 = cox_de_boor_derivative(t, 3, x, 1) @ poles
    d2 = cox_de_boor_derivative(t, 3, x, 2) @ poles
    cr = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    k = cr / np.linalg.norm(d1, axis=1) ** 3
    P = cox_de_boor(t, 3, x) @ poles
    ell = np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1))
    s = np.sign(k[np.abs(k) * ell >= 1e-3])
    return int(np.count_nonzero(s[1:] != s[:-1]))


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_baseline_level_rule_brute_force(seed):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, 600)
    wav = sum(rng.uniform(0.01, 0.08) * np.sin((i + 1) * np.pi * t + rng.uniform(0, 6)) for i in range(6))
    c = fit_stroke(np.c_[t, wav + 0.003 * rng.normal(size=t.size)], level=6).curve
    mr = Multiresolution.from_curve(c)
    j_star, counts = baseline_level(mr)
    cc = _dense_changes(c.poles, 6)
    dense = [_dense_changes(mr.poles(j, "C0"), j) for j in range(6)]
    assert counts == dense
    # the rule as the thesis words it: same number of changes if any level has
    # it, else the number immediately lower; the coarsest such level
    ok = [j for j in range(6) if dense[j] <= cc]
    best = max(dense[j] for j in ok)
    assert j_star == min(j for j in ok if dense[j] == best)


def test_thesis_threshold_formula():
    x = np.linspace(0, 1, 1001)
    # three bumps of heights 1.0, 0.6, 0.3 (smooth, one maximum each)
    g = sum(h * np.exp(-(((x - m) / 0.05) ** 2)) for h, m in [(1.0, 0.2), (0.6, 0.5), (0.3, 0.8)])
    g = g / g.max()
    d_m = g[800]  # the smallest maximum
    assert thesis_threshold(g, 1) == pytest.approx(1 - d_m)
    assert thesis_threshold(g, 0) == pytest.approx(1 - d_m)  # c = 0 read as c = 1
    assert thesis_threshold(g, 3) == pytest.approx((1 - d_m) / 3)
    assert thesis_threshold(np.zeros(11), 2) == 1.0  # no maximum, no point


def _wavy_curve():
    t = np.linspace(0, 1, 800)
    y = 0.15 * np.sin(2 * np.pi * t) + 0.04 * np.sin(9 * np.pi * t)
    return fit_stroke(np.c_[t, y], level=6).curve


def test_thesis_graph_and_proposals_against_brute_force():
    c = _wavy_curve()
    seg = segment(c, "thesis")
    mr = Multiresolution.from_curve(c)
    u = np.linspace(0, 1, GRAPH_SAMPLES)
    knots = np.r_[[0.0] * 3, np.linspace(0, 1, 2**seg.baseline_level + 1), [1.0] * 3]
    base = cox_de_boor(knots, 3, u) @ mr.poles(seg.baseline_level, "C0")
    d = np.linalg.norm(cox_de_boor(c.knots, 3, u) @ c.poles - base, axis=1)
    assert np.allclose(seg.graph, d / d.max(), atol=1e-9)
    assert seg.graph[0] == pytest.approx(0, abs=1e-12) and seg.graph[-1] == pytest.approx(0, abs=1e-12)
    # maxima by brute force: strictly above the left neighbour, not below the right one
    g = seg.graph
    maxima = [k for k in range(1, g.size - 1) if g[k] > g[k - 1] and g[k] >= g[k + 1]]
    d_m = min(g[k] for k in maxima)
    assert seg.threshold == pytest.approx((1 - d_m) / max(seg.curvature_changes, 1))
    above = [k for k in maxima if g[k] >= seg.threshold]
    for p in seg.params:  # every proposal is such a maximum
        k = int(round(p * (GRAPH_SAMPLES - 1)))
        assert k in above
    for k in above:  # every such maximum is proposed, or merged into a higher one
        near = [p for p in seg.params if abs(p - u[k]) <= MERGE_RADIUS + 1e-12]
        assert near and max(np.interp(near, u, g)) >= g[k] - 1e-12


def test_thesis_threshold_override():
    c = _wavy_curve()
    g = segment(c, "thesis").graph
    all_max = segment(c, "thesis", threshold=0.0)
    none = segment(c, "thesis", threshold=1.01)
    assert none.params.size == 0 and none.threshold == 1.01
    assert all_max.threshold == 0.0
    assert all_max.params.size >= segment(c, "thesis").params.size
    top = segment(c, "thesis", threshold=0.999)
    assert top.params.size == 1 and np.interp(top.params[0], all_max.graph_params, g) == pytest.approx(1.0)


def test_thesis_method_on_a_smooth_bump_finds_its_top():
    # a smooth single bump: curve and level-0 baseline differ most at the top
    c = spline_of(lambda t: np.c_[t, 0.3 * np.exp(-(((t - 0.4) / 0.08) ** 2))], level=5)
    seg = segment(c, "thesis")
    assert seg.params.size >= 1
    assert np.min(np.abs(seg.params - 0.4)) < 0.03


# ---------------------------------------------------------- multiscale
def test_turning_excess_is_zero_on_a_circle_and_exact_at_a_corner():
    n = 20001
    a = np.linspace(0, 1.5 * np.pi, n)
    X = np.c_[np.cos(a), np.sin(a)]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    E = _turning_excess(s, X, 0.1, 6.0, np.zeros(n), np.full(n, s[-1]))
    assert np.abs(E).max() < 1e-6  # clipped windows included
    for phi in (30.0, 90.0, 150.0):
        r = math.radians(phi)
        P = np.r_[line((-2, 0), (0, 0), 2001), np.c_[np.cos(r), np.sin(r)] * np.linspace(0, 2, 2001)[1:, None]]
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
        E = _turning_excess(s, P, 0.1, 6.0, np.zeros(s.size), np.full(s.size, s[-1]))
        assert E[2000] == pytest.approx(r * (1 - 1 / 6.0), rel=1e-9)
        assert np.abs(E[:1000]).max() < 1e-9 and np.abs(E[3001:]).max() < 1e-9


def _random_similarity(seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 2 * np.pi)
    R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return R * rng.uniform(0.01, 100.0), rng.uniform(-1e3, 1e3, 2)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_multiscale_is_invariant_under_similarity_and_reversal(seed):
    c = ALL_TESTS[seed % 4](noise=0.002, seed=seed)
    base = segment_stroke(c.points).params
    M, b = _random_similarity(seed)
    moved = segment_stroke(c.points @ M.T + b).params
    assert moved.shape == base.shape and np.abs(moved - base).max() <= 2.0 / (GRAPH_SAMPLES - 1)
    rev = segment_stroke(c.points[::-1]).params
    assert rev.shape == base.shape and np.abs(np.sort(1 - rev) - base).max() <= 2.0 / (GRAPH_SAMPLES - 1)


def _rounded_l(radius=0.15):
    th = np.linspace(-np.pi / 2, 0, 30)
    arc = np.c_[1 - radius + radius * np.cos(th), radius + radius * np.sin(th)]
    P = np.r_[line((0, 0), (1 - radius, 0), 80), arc[1:], line((1, radius), (1, 1), 80)[1:]]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))]
    return P, s


def test_speed_cue_finds_a_rounded_corner_the_pen_slowed_down_at():
    P, s = _rounded_l()
    steady = s * 1000 / s[-1]
    mid = s[-1] / 2
    speed = 0.2 + 0.8 * np.clip(np.abs(s - mid) / (0.1 * s[-1]), 0, 1)
    slow = np.r_[0.0, np.cumsum(np.diff(s) / (0.5 * (speed[1:] + speed[:-1])))]
    geo = segment_stroke(P)
    # precondition: the corner's turning excess is between half the threshold and the threshold
    thr = CORNER_TURN / 180
    peak = geo.strength[np.abs(geo.graph_params - 0.5) < 0.1].max()
    assert 0.5 * thr < peak < thr
    assert geo.params.size == 0
    assert segment_stroke(P, steady).params.size == 0
    got = segment_stroke(P, slow).params
    assert got.size == 1 and abs(got[0] - 0.5) < 0.02


def test_threshold_override_multiscale():
    c = ALL_TESTS[1]()
    seg = segment_stroke(c.points, threshold=0.9)  # 162 degrees: no corner of test B turns that much
    assert seg.params.size == 0 and seg.threshold == 0.9
    assert segment_stroke(c.points, threshold=0.1).params.size >= len(c.required())


# ----------------------------------------------------- defined results
def test_straight_stroke_has_no_points():
    rng = np.random.default_rng(5)
    noisy = line((0, 0), (10, 1), 300) + 0.01 * rng.normal(size=(300, 2))
    assert segment_stroke(noisy).params.size == 0
    exact = line((0, 0), (10, 1), 100)
    for m in ("multiscale", "thesis"):
        seg = segment_stroke(exact, method=m)
        assert seg.params.size == 0 and seg.points.shape == (0, 2)
        assert np.all(seg.graph == 0)


def test_closed_strokes():
    sq = np.r_[line((0, 0), (1, 0), 40), line((1, 0), (1, 1), 40)[1:], line((1, 1), (0, 1), 40)[1:],
               line((0, 1), (0, 0), 40)[1:]]
    got = segment_stroke(sq).params  # starts at a corner: three interior corners
    assert np.allclose(got, [0.25, 0.5, 0.75], atol=FEATURE_TOL)
    shifted = np.r_[sq[20:], sq[1:21]]  # starts mid-side: all four corners are interior
    assert segment_stroke(shifted).params.size == 4
    a = np.linspace(0, 2 * np.pi, 200)
    assert segment_stroke(np.c_[np.cos(a), np.sin(a)]).params.size == 0


def test_one_wild_sample_is_dropped():
    c = ALL_TESTS[0](n=400, noise=0.001, seed=4)
    X, T = c.points, c.times
    k = 150
    spike = (X[k] + X[k + 1]) / 2 + np.array([0.0, 3.0])  # far off, between two samples
    Xs = np.insert(X, k + 1, spike, axis=0)
    Ts = np.insert(T, k + 1, (T[k] + T[k + 1]) / 2)
    keep = drop_spikes(Xs)
    assert np.nonzero(~keep)[0].tolist() == [k + 1]
    clean, spiky = segment_stroke(X, T), segment_stroke(Xs, Ts)
    assert spiky.info["dropped_spikes"] == 1
    assert np.array_equal(clean.params, spiky.params)


def test_a_cusp_is_not_a_wild_sample():
    bf = np.r_[line((0, 0), (1, 0.2), 60), line((1, 0.2), (0, 0), 60)[1:]]
    assert drop_spikes(bf).all()


def test_back_and_forth_gives_one_point_at_the_reversal():
    rng = np.random.default_rng(2)
    bf = np.r_[line((0, 0), (1, 0.2), 60), line((1, 0.2), (0, 0), 60)[1:]] + 0.002 * rng.normal(size=(119, 2))
    got = segment_stroke(bf).params
    assert got.size == 1 and abs(got[0] - 0.5) < FEATURE_TOL


def test_very_short_strokes():
    with pytest.raises(CurveError, match="at least 4 distinct points"):
        segment_stroke([[0, 0], [1, 1], [2, 0]])
    with pytest.raises(CurveError, match="at least 4 distinct points"):
        segment_stroke([[0, 0], [1, 1], [1, 1], [2, 0]])
    for n in (4, 5, 7, 9):
        P = np.r_[line((0, 1), (1, 0), 50), line((1, 0), (2, 1), 50)[1:]]
        P = P[np.linspace(0, len(P) - 1, n).round().astype(int)]
        for m in ("multiscale", "thesis"):
            seg = segment_stroke(P, method=m)
            assert np.all((seg.params > 0) & (seg.params < 1))
    # interior points never fall in the end zones
    seg = segment_stroke(ALL_TESTS[0]().points)
    assert np.all((seg.params > END_FRACTION * 0.9) & (seg.params < 1 - END_FRACTION * 0.9))


def test_bad_input_is_refused_clearly():
    c = _wavy_curve()
    with pytest.raises(CurveError, match="unknown segmentation method"):
        segment(c, "nope")
    with pytest.raises(CurveError, match="threshold must be a finite number"):
        segment(c, threshold=-1)
    with pytest.raises(CurveError, match="threshold must be a number"):
        segment(c, threshold="x")
    c3 = BSplineCurve(3, uniform_knots(2), np.random.default_rng(0).normal(size=(5, 3)))
    with pytest.raises(CurveError, match="plane curves"):
        segment(c3)
    with pytest.raises(CurveError, match="not finite"):
        segment_stroke([[0, 0], [1, np.nan], [2, 0], [3, 1]])
    with pytest.raises(CurveError, match="plane points"):
        segment_stroke(np.zeros((10, 3)))
    with pytest.raises(CurveError, match="one value per point"):
        segment_stroke(np.random.default_rng(0).normal(size=(10, 2)), times=[1, 2])


def test_unusable_times_leave_the_speed_cue_out():
    c = ALL_TESTS[1]()
    t = c.times.copy()
    t[5] = t[4] - 1  # time goes backwards
    assert segment_stroke(c.points, t).info["speed_cue"] is False
    assert segment_stroke(c.points, c.times).info["speed_cue"] is True


def test_user_edits():
    c = ALL_TESTS[1]()
    seg = segment_stroke(c.points)
    p = seg.params
    out = seg.edited(remove=[p[1] + 0.003], add=[0.05, 0.95])
    assert isinstance(out, Segmentation)
    assert np.allclose(out.params, np.sort(np.r_[np.delete(p, 1), 0.05, 0.95]))
    assert np.allclose(out.points, seg.curve(out.params))
    assert np.array_equal(seg.params, p)  # the original is unchanged
    with pytest.raises(CurveError, match="no proposed point near"):
        seg.edited(remove=[p[0] + 0.05])
    with pytest.raises(CurveError, match="strictly inside"):
        seg.edited(add=[1.0])
    empty = seg.edited(remove=list(p))
    assert empty.params.size == 0 and empty.points.shape == (0, 2)


def test_result_json_form():
    c = ALL_TESTS[2]()
    d = segment_stroke(c.points).to_dict()
    assert set(d) == {"method", "params", "points", "threshold", "baseline_level", "curvature_changes"}
    json.dumps(d)
    assert len(d["params"]) == len(d["points"]) and all(0 < p < 1 for p in d["params"])


# ------------------------------------------------------------- real data
#: Implied interior corner counts (../shared/data/README.md).
CORNERS = {"caret": 1, "v": 1, "check": 1, "x": 2, "left_sq_bracket": 2, "right_sq_bracket": 2,
           "triangle": 2, "rectangle": 3, "star": 4, "circle": 0}


def test_real_strokes_corner_counts(shared_data):
    """Every third stroke of the classes with an implied corner count: the share
    with exactly that many points (all or nothing) is high, and circles get none."""
    hits, circles = [], []
    with open(shared_data / "strokes" / "dollar1-s02-s05.jsonl") as fh:
        rows = [json.loads(line) for line in fh]
    rows = [r for r in rows if r["class"] in CORNERS][::3]
    for r in rows:
        P = np.array(r["points"], float)
        k = segment_stroke(P[:, :2], P[:, 2]).params.size
        hits.append(k == CORNERS[r["class"]])
        if r["class"] == "circle":
            circles.append(k)
    assert np.mean(hits) >= 0.9
    assert np.mean(np.array(circles) == 0) >= 0.97


def test_plane_coordinates_is_a_rigid_map_and_refuses_space_curves():
    rng = np.random.default_rng(4)
    P2 = rng.normal(size=(7, 2))
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))  # a random rotation (or reflection) of space
    P3 = np.c_[P2, np.zeros(7)] @ Q.T + np.array([1.0, -2.0, 3.0])
    c3 = BSplineCurve(3, uniform_knots(4), P3)
    p = plane_coordinates(c3)
    assert p.dim == 2 and np.array_equal(p.knots, c3.knots)
    # pairwise distances of the poles (hence of every curve point) are kept
    d3 = np.linalg.norm(P3[:, None] - P3[None], axis=-1)
    d2 = np.linalg.norm(p.poles[:, None] - p.poles[None], axis=-1)
    assert np.allclose(d2, d3, atol=1e-12)
    flat = BSplineCurve(3, uniform_knots(4), P2)
    assert plane_coordinates(flat) is flat
    bent = BSplineCurve(3, uniform_knots(4), P3 + np.r_[0, 0, 1e-3, 0, 0, 0, 0][:, None] * Q[:, 2])
    with pytest.raises(CurveError, match="plane curves; this curve leaves its best plane"):
        plane_coordinates(bent)


# ------------------------------------------------- corners in place, pen hooks
def polyline_samples(vertices, step):
    """Samples every ``step`` of arc length along the polyline through ``vertices``,
    every vertex a sample; returns the samples and the vertices' sample indices."""
    V = np.asarray(vertices, float)
    out, at = [V[:1]], [0]
    for a, b in zip(V[:-1], V[1:]):
        k = max(1, int(round(np.linalg.norm(b - a) / step)))
        t = np.linspace(0, 1, k + 1)[1:, None]
        out.append(a + t * (b - a))
        at.append(at[-1] + k)
    return np.vstack(out), at


@pytest.mark.parametrize("step", [2.0, 6.0])  # dense and sparse (fast) pen
@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("turn", [90.0, 120.0, 150.0])
def test_refined_corner_is_at_the_known_vertex(step, seed, turn):
    """A noisy two-line stroke with an exactly known vertex: the proposed point lies
    within one sample step plus four noise widths of the vertex, on the returned
    curve, nearer than the one-piece filtered fit ever comes."""
    rng = np.random.default_rng(seed)
    sigma = 0.15 * step
    a = math.radians(turn)
    V = np.array([[0.0, 0.0], [200.0, 0.0], [200.0 + 160 * math.cos(a), 160 * math.sin(a)]])
    X, at = polyline_samples(V, step)
    X = X + rng.normal(0, sigma, X.shape)
    seg = segment_stroke(X)
    assert seg.params.size == 1
    bound = step + 4 * sigma
    assert np.linalg.norm(seg.points[0] - V[1]) <= bound
    assert np.allclose(seg.curve(seg.params), seg.points)
    # the curve goes through a sample there: the corner is not rounded off
    assert np.min(np.linalg.norm(X - seg.points[0], axis=1)) < 1e-9 * 200
    # one fit of the whole stroke rounds the corner off: it passes farther from the vertex
    fit = fit_stroke(X, level=seg.info["fit_level"])
    one_piece, _ = tremor_filter(fit)
    s = np.linspace(0, 1, 4001)
    assert np.min(np.linalg.norm(one_piece(s) - V[1], axis=1)) > np.linalg.norm(seg.points[0] - V[1])


def test_corner_near_an_end_is_found():
    """A corner at 6 % of the length from the end is found, at its place."""
    rng = np.random.default_rng(5)
    V = np.array([[0.0, 0.0], [300.0, 0.0], [300.0, 19.0]])
    X, at = polyline_samples(V, 2.0)
    X = X + rng.normal(0, 0.2, X.shape)
    ell = 319.0
    assert END_FRACTION * ell < ell - 300.0 < 0.08 * ell
    seg = segment_stroke(X)
    assert seg.params.size == 1
    assert np.linalg.norm(seg.points[0] - V[1]) < 2.0 + 4 * 0.2


def test_pen_hooks_at_the_ends_are_dropped():
    """A straight stroke with a sharp tick of 3 samples at each end: the ticks go,
    the curve runs between the turning samples, no point is proposed."""
    line_pts = np.c_[np.linspace(0, 300, 151), np.zeros(151)]
    tick_end = np.array([[299.0, -2.0], [298.0, -4.0], [297.0, -6.0]])
    X = np.r_[np.array([[3.0, 6.0], [2.0, 4.0], [1.0, 2.0]]), line_pts, tick_end]
    seg = segment_stroke(X)
    assert seg.info["dropped_hook_samples"] == 6
    assert seg.params.size == 0
    np.testing.assert_allclose(seg.curve(seg.curve.domain[0]), [0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(seg.curve(seg.curve.domain[1]), [300.0, 0.0], atol=1e-9)
    # without the ticks nothing is dropped
    assert segment_stroke(line_pts).info["dropped_hook_samples"] == 0


def test_corner_curve_through_the_corner_samples_and_close_to_the_samples():
    rng = np.random.default_rng(7)
    V = np.array([[0.0, 0.0], [100.0, 0.0], [100.0, 80.0], [20.0, 90.0]])
    X, at = polyline_samples(V, 1.5)
    X = X + rng.normal(0, 0.2, X.shape)
    u = chord_parameters(X)
    c = corner_curve(X, [u[at[1]], u[at[2]]])
    np.testing.assert_allclose(c(np.array([u[at[1]], u[at[2]]])), X[[at[1], at[2]]], atol=1e-9)
    np.testing.assert_allclose(c(np.array([0.0, 1.0])), X[[0, -1]], atol=1e-9)
    # within a few noise widths of every sample (a line fit leaves about the noise)
    assert np.max(np.linalg.norm(c(u) - X, axis=1)) < 6 * 0.2
    # a piece of fewer than 4 samples cannot be fitted: no curve
    assert corner_curve(X, [u[2]]) is None


@pytest.mark.parametrize("scale", [1e-200, 1e200])
def test_refinement_and_hook_removal_at_any_magnitude(scale):
    """The refined point and the removed hook do not depend on the units (exact scaling)."""
    rng = np.random.default_rng(1)
    X, _ = polyline_samples([[0.0, 0.0], [200.0, 0.0], [200.0, 150.0]], 2.0)
    X = np.r_[np.array([[3.0, 6.0], [2.0, 4.0], [1.0, 2.0]]), X + rng.normal(0, 0.3, X.shape)]
    a = segment_stroke(X)
    b = segment_stroke(X * scale)
    assert a.info["dropped_hook_samples"] == b.info["dropped_hook_samples"] == 3
    np.testing.assert_allclose(a.params, b.params, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.points / scale, a.points, rtol=1e-12, atol=1e-9)
