"""Bad and extreme input to fitting, smoothing, segmentation and the curve type.

Each case ends in a result that passes an independent check, or in one
CurveError naming the problem: fit levels the samples cannot support, sizes
beyond the memory budget, coordinates at 1e200 / 1e300 (results must equal the
results at 1, scaled), degenerate curves (a point, a line, a single cubic),
smoothing that would add poles, exact conics, and every numeric option out of
its range.
"""

import json
import math
import time
import warnings

import numpy as np
import pytest

from freecad_sketchwb.cli.main import main
from sketchwb_core import fitting
from sketchwb_core.bspline import BSplineCurve, CurveError, clamped_knots, uniform_knots
from sketchwb_core.curvature import arc_length, auto_scale, comb, curvature, extent, signed_curvature
from sketchwb_core.distance_estimate import estimate_hausdorff_distance, estimate_parametric_distance
from sketchwb_core.filterbank import analysis_step, synthesis_step
from sketchwb_core.fitting import fit_stroke, finest_well_posed_level
from sketchwb_core.multires import Multiresolution, to_uniform_level
from sketchwb_core.points_io import read_curve
from sketchwb_core.segmentation import segment, segment_stroke
from sketchwb_core.slider import LevelSlider
from sketchwb_core.smoothing import is_exact_conic, pole_cap, smooth, smooth_to_tolerance, tremor_filter
from sketchwb_core.stroke_session import SketchSession, StrokeModel, close_points

W = math.sqrt(0.5)


def pen_stroke(n, seed=0, noise=0.01):
    """A wavy stroke drawn at a varying speed, with tremor."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n)
    s = np.cumsum(1.0 + 0.9 * np.sin(7 * t + seed))
    s = (s - s[0]) / (s[-1] - s[0])
    return np.c_[np.cos(5 * s) + 2 * s, np.sin(4 * s)] + rng.normal(0, noise, (n, 2))


def clustered_stroke(n, seed):
    """Samples bunched at both ends (beta(0.3, 0.3) parameters): sparse in the middle."""
    rng = np.random.default_rng(seed)
    s = np.sort(rng.beta(0.3, 0.3, n))
    return np.c_[np.cos(5 * s) + 2 * s, np.sin(4 * s)] + rng.normal(0, 0.01, (n, 2))


def outside_box(curve, X, n=100_001):
    """How far the dense curve leaves the samples' bounding box, over its diagonal."""
    Y = curve(np.linspace(*curve.domain, n))
    lo, hi = X.min(axis=0), X.max(axis=0)
    out = np.maximum(lo - Y, 0.0) + np.maximum(Y - hi, 0.0)
    return float(np.linalg.norm(out, axis=1).max() / np.linalg.norm(hi - lo))


def nonuniform(n_poles, seed=0, degree=3, dim=2):
    rng = np.random.default_rng(seed)
    inner = np.sort(rng.uniform(0.05, 0.95, n_poles - degree - 1))
    t = clamped_knots(np.r_[0.0, inner, 1.0], degree)
    s = np.linspace(0, 1, n_poles)
    P = np.c_[10 * s, np.sin(6 * s) + 0.05 * rng.normal(size=n_poles)]
    if dim == 3:
        P = np.c_[P, 0.3 * np.cos(3 * s)]
    return BSplineCurve(degree, t, P)


def rel_close(a, b, size, rtol=1e-12):
    return np.abs(np.asarray(a) - np.asarray(b)).max() <= rtol * size


# ------------------------------------------------------- 1. well-posed fit levels
def brute_finest(n):
    """The rule, by enumeration: 2**j + 3 <= n poles and 2 * 2**j <= n (two samples a span)."""
    ok = [j for j in range(25) if 2**j + 3 <= n and 2 * 2**j <= n]
    return max(ok) if ok else -1


@pytest.mark.parametrize("n", [4, 5, 6, 7, 10, 63, 64, 67, 2000, 2048])
def test_the_finest_well_posed_level_is_the_last_accepted(n):
    X = pen_stroke(n, seed=n, noise=0.0)
    top = brute_finest(n)
    assert finest_well_posed_level(n) == top
    fit = fit_stroke(X, level=top)
    assert fit.curve.n_poles == 2**top + 3 <= n
    with pytest.raises(CurveError, match=f"finest well-posed level is {top}"):
        fit_stroke(X, level=top + 1)


def test_level_17_on_2000_points_is_refused_at_once_naming_the_finest_level(tmp_path, capsys):
    X = pen_stroke(2000)
    t0 = time.perf_counter()
    with pytest.raises(CurveError) as err:
        fit_stroke(X, level=17)
    assert time.perf_counter() - t0 < 0.5
    msg = str(err.value)
    assert "level 17 needs 131075 poles" in msg and "2000 distinct samples" in msg
    assert "finest well-posed level is 9" in msg  # 2 * 2**9 <= 2000 < 2 * 2**10
    # the command line: one line, exit status 2, no output file
    pts = tmp_path / "p.csv"
    pts.write_text("x,y\n" + "\n".join(f"{float(x)!r},{float(y)!r}" for x, y in X))
    out = tmp_path / "c.json"
    t0 = time.perf_counter()
    code = main(["fit", str(pts), "--level", "17", "-o", str(out)])
    err_text = capsys.readouterr().err
    assert time.perf_counter() - t0 < 2.0
    assert code == 2 and not out.exists()
    assert err_text.count("\n") == 1 and "finest well-posed level is 9" in err_text


@pytest.mark.parametrize("seed", range(8))
def test_at_the_finest_level_the_fit_stays_near_the_samples(seed):
    # a pen stroke, and samples bunched at the ends (empty spans in the middle: these swung
    # up to 34 times the stroke's size between the samples before the gap penalty)
    for X in (pen_stroke(2000, seed), clustered_stroke(140, seed)):
        j = finest_well_posed_level(len(X))
        fit = fit_stroke(X, level=j)
        assert outside_box(fit.curve, X) < 0.05
        assert np.all(np.isfinite(fit.curve.poles))


def test_collinear_samples_give_collinear_poles_even_across_gaps():
    s = np.r_[np.linspace(0, 0.3, 40), np.linspace(0.8, 1, 30)]  # a gap: regularised
    X = np.c_[3 * s + 1, -2 * s + 4]
    fit = fit_stroke(X, level=finest_well_posed_level(len(X)))
    assert fit.regularised
    d = np.array([3.0, -2.0]) / math.hypot(3, 2)
    off = (fit.curve.poles - X[0]) @ np.array([-d[1], d[0]])
    assert np.abs(off).max() < 1e-12 * np.ptp(X, axis=0).max()


def test_a_fit_beyond_the_memory_budget_is_refused_before_any_work(monkeypatch):
    X = pen_stroke(5000)
    need = fitting.memory_estimate(5000, 10)
    monkeypatch.setattr(fitting, "MEMORY_BUDGET", need // 2)
    with pytest.raises(CurveError, match=r"needs about .* GiB of memory, more than the budget"):
        fit_stroke(X, level=10)
    # raw sample count alone above the budget: refused before the points are even cleaned
    monkeypatch.setattr(fitting, "MEMORY_BUDGET", 1000)
    with pytest.raises(CurveError, match="memory"):
        fit_stroke(X)


# -------------------------------------------------------------- 2. magnitudes
@pytest.mark.parametrize("factor", [1e200, 1e-200, 2.0**900])
def test_fitting_at_any_magnitude_is_the_fit_at_1_scaled(factor):
    X = pen_stroke(500)
    a, b = fit_stroke(X), fit_stroke(X * factor)
    assert b.level == a.level and b.dropped_duplicates == a.dropped_duplicates == 0
    assert np.all(np.isfinite(b.curve.poles))
    if math.log2(factor).is_integer():  # a power of two: the very same numbers
        assert np.array_equal(b.curve.poles, a.curve.poles * factor)
    size = np.ptp(a.curve.poles, axis=0).max()
    assert rel_close(b.curve.poles / factor, a.curve.poles, size)
    assert b.rms / factor == pytest.approx(a.rms, rel=1e-9)


def test_equal_points_are_equal_at_any_magnitude():
    with pytest.raises(CurveError, match="all points are equal"):
        fit_stroke(np.full((10, 2), 1e200))
    # and distinct ones are distinct: the repeat rule is relative to the extent
    X = pen_stroke(100) * 1e-250
    assert fit_stroke(X).points.shape[0] == 100


@pytest.mark.parametrize("factor", [1e300, 1e-300])
def test_smoothing_at_any_magnitude_is_smoothing_at_1_scaled(factor):
    c = nonuniform(40, seed=3)
    big = c.scaled(factor)
    size = np.ptp(c.poles, axis=0).max()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow may pass silently
        a, b = smooth(c, 2.5, "C1"), smooth(big, 2.5, "C1")
        ta, tb = smooth_to_tolerance(c, 0.5), smooth_to_tolerance(big, 0.5 * factor)
    assert rel_close(b.curve.poles / factor, a.curve.poles, size)
    assert b.deviation / factor == pytest.approx(a.deviation, rel=1e-9)
    assert tb.level == ta.level and rel_close(tb.curve.poles / factor, ta.curve.poles, size)
    # exactly so for a power of two
    p2 = smooth(c.scaled(2.0**990), 2.5, "C1")
    assert np.array_equal(p2.curve.poles, a.curve.poles * 2.0**990)


def test_distances_curvature_and_segmentation_at_1e300():
    c = nonuniform(30, seed=5)
    k = 2.0**996  # about 6.7e299
    u = np.linspace(0.1, 0.9, 7)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert np.array_equal(curvature(c.scaled(k), u), curvature(c, u) / k)
        assert np.array_equal(signed_curvature(c.scaled(k), u), signed_curvature(c, u) / k)
        assert np.array_equal(arc_length(c.scaled(k), u), arc_length(c, u) * k)
        other = smooth(c, 2, "C0").curve
        assert estimate_hausdorff_distance(c.scaled(k), other.scaled(k)) == estimate_hausdorff_distance(c, other) * k
        assert estimate_parametric_distance(c.scaled(k), other.scaled(k)) == estimate_parametric_distance(c, other) * k
        seg_big, seg = segment(c.scaled(1e300)), segment(c)
        X = pen_stroke(400)
        strokes = segment_stroke(X * 1e200), segment_stroke(X)
    assert np.array_equal(seg_big.params, seg.params)
    assert np.allclose(strokes[0].params, strokes[1].params, rtol=0, atol=1e-9)


def test_coordinates_at_the_limit_end_in_a_result_or_one_clear_error():
    c = nonuniform(20, seed=1)
    huge = c.scaled(1.5e308 / np.abs(c.poles).max())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for op in (lambda: smooth(huge, 2.5, "C1").curve.poles,
                   lambda: smooth_to_tolerance(huge, 1e306).curve.poles,
                   lambda: comb(huge, 10).tips,
                   lambda: fit_stroke(huge.sample(300)).curve.poles,
                   lambda: segment_stroke(huge.sample(300)).points):
            try:
                assert np.all(np.isfinite(op()))
            except CurveError as err:
                assert "\n" not in str(err) and str(err)


def test_huge_numbers_in_a_curve_are_a_curve_error():
    with pytest.raises(CurveError, match="poles must be numbers"):
        BSplineCurve(1, [0, 0, 1, 1], [[10**400, 0], [0, 0]])
    with pytest.raises(CurveError, match="degree must be an integer"):
        BSplineCurve(float("inf"), [0, 0, 1, 1], [[0, 0], [1, 0]])
    with pytest.raises(CurveError, match="contain NaN or infinite"):
        BSplineCurve(1, [0, 0, 1, 1], [[1e309, 0], [0, 0]])


def test_weights_of_any_size_give_the_same_curve():
    base = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, W, 1])
    big = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1e300, 0], [1e300, 1e300], [0, 1e300]], [1e10, 1e10 * W, 1e10])
    u = np.linspace(0, 1, 11)
    assert np.allclose(big(u) / 1e300, base(u), rtol=0, atol=1e-15)
    assert np.allclose(np.linalg.norm(base(u), axis=1), 1.0, atol=1e-15)


# ---------------------------------------------------------- 3. degenerate curves
POINT_CURVES = [
    BSplineCurve(3, uniform_knots(4), np.full((7, 2), 3.7)),
    BSplineCurve(3, clamped_knots([0, 0.3, 0.5, 1]), np.full((6, 2), 3.7)),
    BSplineCurve(2, clamped_knots([0, 0.3, 0.5, 1], 2), np.full((5, 2), [1e5, 3.0])),
]


@pytest.mark.parametrize("curve", POINT_CURVES)
@pytest.mark.parametrize("method", ["multiscale", "thesis"])
def test_a_point_has_no_feature_points(curve, method):
    seg = segment(curve, method)
    assert seg.params.size == 0 and seg.points.shape == (0, 2)
    assert "single point" in seg.info["degenerate"]
    assert not np.any(seg.graph)


@pytest.mark.parametrize("curve", POINT_CURVES)
def test_smoothing_a_point_returns_it(curve):
    for res in (smooth(curve, 2, "C1"), smooth(curve, -1), smooth_to_tolerance(curve, 1e-3, "C2")):
        assert res.curve is curve and res.deviation == 0.0
    with pytest.raises(CurveError, match="zero speed"):
        curvature(curve, [0.5])


def test_curvature_where_the_speed_vanishes_is_an_error():
    cusp = BSplineCurve(3, uniform_knots(1), [[0, 0], [0, 0], [1, 1], [2, 0]])  # r'(0) = 0
    with pytest.raises(CurveError, match="zero speed"):
        curvature(cusp, [0.0])
    with pytest.raises(CurveError, match="zero (speed|length)"):
        comb(POINT_CURVES[0], 5)


def line_curve(n_poles, degree, seed, dim=2):
    rng = np.random.default_rng(seed)
    a, d = rng.normal(size=dim), rng.normal(size=dim)
    s = np.sort(rng.uniform(-1, 2, n_poles))  # collinear poles, any order along the line
    s[0], s[-1] = -1.0, 2.0
    inner = np.sort(rng.uniform(0, 1, n_poles - degree - 1))
    return BSplineCurve(degree, clamped_knots(np.r_[0.0, inner, 1.0], degree), a + s[:, None] * d), a, d


def line_offset(P, a, d):
    """Largest distance of the points P from the line a + s d, over the larger of the
    line's length 3 |d| and the points' own extent."""
    size = max(3.0 * np.linalg.norm(d), np.linalg.norm(np.ptp(P, axis=0)))
    d = d / np.linalg.norm(d)
    Q = P - a
    return np.linalg.norm(Q - np.outer(Q @ d, d), axis=1).max() / size


@pytest.mark.parametrize("degree, n_poles, dim", [(3, 40, 2), (1, 12, 3), (2, 30, 2)])
def test_a_straight_line_stays_a_line_at_every_level(degree, n_poles, dim):
    c, a, d = line_curve(n_poles, degree, seed=n_poles, dim=dim)
    fin = pole_cap(c)
    for cont, levels in (("none", (0, fin)), ("C0", (0.5, fin - 0.5)), ("C1", (0, 1.75)), ("C2", (2, fin - 0.25))):
        for L in levels:
            res = smooth(c, L, cont)
            assert line_offset(res.curve.poles, a, d) < 1e-12, (cont, L)
    res = smooth(c, pole_cap(c) + 2.25, "C1", allow_more_poles=True)
    assert line_offset(res.curve.poles, a, d) < 1e-12
    # the parametric distance the search bounds counts the change of speed along the line
    assert line_offset(smooth_to_tolerance(c, 100.0).curve.poles, a, d) < 1e-12


def test_a_fitted_line_stays_a_line_under_the_tremor_filter():
    s = np.linspace(0, 1, 300) ** 1.5  # uneven speed along the line
    X = np.c_[2 * s - 1, 0.5 * s + 3]
    fit = fit_stroke(X)
    curve, _ = tremor_filter(fit, 1.25)
    assert line_offset(curve.poles, X[0], (X[-1] - X[0]) / 3) < 1e-12


@pytest.mark.parametrize(
    "curve",
    [
        BSplineCurve(3, [2, 2, 2, 2, 5, 5, 5, 5], [[0, 0], [1, 2], [3, 2], [4, 0]]),  # one cubic, on [2, 5]
        BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[0, 0], [1, 2], [2, 0]]),  # a parabola arc
        BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [3, 4]]),  # a line of 2 poles
    ],
)
def test_a_single_bezier_is_returned_unchanged(curve):
    for res in (smooth(curve, 0, "C1"), smooth(curve, -3, "none"), smooth_to_tolerance(curve, 1e-6, "C1")):
        assert res.curve is curve and res.deviation == 0.0 and res.level == 0.0
    with pytest.raises(CurveError, match="finer than the curve's finest level 0"):
        smooth(curve, 1)


def test_a_cubic_written_on_a_fine_level_is_the_same_curve_at_every_level():
    # one cubic polynomial lies in every level: each level's curve is it
    bez = BSplineCurve(3, uniform_knots(1), [[0, 0], [1, 3], [3, -1], [4, 1]])
    fine, dev = to_uniform_level(bez, level=5)
    assert dev < 1e-13
    size = np.ptp(bez.poles, axis=0).max()
    u = np.linspace(0, 1, 2001)
    for L in (0, 1.5, 3, 4.25, 5):
        for cont in ("none", "C0", "C1"):
            assert rel_close(smooth(fine, L, cont).curve(u), bez(u), size, 1e-12)


# --------------------------------------------------- 4. no more poles than the source
def cap_by_count(n):
    return max([j for j in range(25) if 2**j + 3 <= n], default=0)


@pytest.mark.parametrize("n_poles", [5, 6, 20, 56, 59])
def test_smoothing_never_adds_poles_unless_asked(n_poles):
    c = nonuniform(n_poles, seed=n_poles)
    cap = cap_by_count(n_poles)
    assert pole_cap(c) == cap
    refit = Multiresolution.of_curve(c).multires.finest
    assert refit > cap  # the refit alone would have more poles
    for L in (-1, -0.5, 0, cap):
        res = smooth(c, L, "C0")
        assert res.curve.n_poles <= n_poles and res.finest_level == cap
    assert smooth(c, -1).level == max(0, cap - 1)
    with pytest.raises(CurveError, match=rf"finest level {cap} without more poles.*allow_more_poles=True"):
        smooth(c, cap + 1)
    more = smooth(c, cap + 1, allow_more_poles=True)
    assert more.curve.n_poles == 2 ** (cap + 1) + 3 > n_poles and more.finest_level == refit
    try:
        assert smooth_to_tolerance(c, 0.5).curve.n_poles <= n_poles
    except CurveError as err:  # or refused, naming the way to the finer levels
        assert "--allow-more-poles" in str(err)


def test_a_uniform_level_curve_keeps_all_its_levels():
    c = BSplineCurve(3, uniform_knots(32), np.random.default_rng(3).normal(size=(35, 2)))
    assert pole_cap(c) is None
    res = smooth(c, 5, "C1")
    assert np.array_equal(res.curve.poles, c.poles) and res.finest_level == 5


def test_a_tolerance_only_finer_levels_meet_is_refused_naming_the_flag():
    c = nonuniform(13, seed=2)
    tol = 1e-4 * np.ptp(c.poles, axis=0).max()
    with pytest.raises(CurveError, match=r"even level 3, the finest without more poles.*--allow-more-poles"):
        smooth_to_tolerance(c, tol)
    res = smooth_to_tolerance(c, tol, allow_more_poles=True)
    assert res.deviation <= tol and res.curve.n_poles > 13


def test_command_line_smooth_caps_the_level_and_takes_the_flag(tmp_path, capsys):
    c = nonuniform(56, seed=7)
    src = tmp_path / "c.json"
    src.write_text(json.dumps(c.to_dict()))
    out = tmp_path / "o.json"
    assert main(["smooth", str(src), "--level", "-1", "-o", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["poles_out"] == read_curve(out).n_poles == 19 <= 56 and summary["level"] == 4
    out.unlink()
    assert main(["smooth", str(src), "--level", "6", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--allow-more-poles" in err and "finest level 5" in err and not out.exists()
    assert main(["smooth", str(src), "--level", "6", "--allow-more-poles", "-o", str(out)]) == 0
    assert read_curve(out).n_poles == 67


def circle_pieces(r, centre, n_pieces, tilt=None):
    """A full circle as OpenCASCADE writes one: rational quadratic, 2 * n_pieces + 1 poles."""
    ang = np.linspace(0, 2 * np.pi, n_pieces + 1)
    half = np.pi / n_pieces
    P, w = [], []
    for k in range(n_pieces):
        a = ang[k]
        P += [[np.cos(a), np.sin(a)], [np.cos(a + half) / np.cos(half), np.sin(a + half) / np.cos(half)]]
        w += [1.0, np.cos(half)]
    P.append([1.0, 0.0])
    w.append(1.0)
    P = r * np.array(P)
    if tilt is not None:
        P = P @ tilt
    knots = np.r_[0, 0, 0, np.repeat(ang[1:-1], 2), [2 * np.pi] * 3]
    return BSplineCurve(2, knots, P + centre, w)


def test_exact_conics_are_kept_exact_by_smoothing_to_a_tolerance():
    R = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))[0][:2]  # a tilted plane
    centre3 = np.array([0.0, 1.0, 5.0])
    conics = [  # (curve, its implicit equation, 0 on the curve)
        (BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, W, 1]),
         lambda X: np.linalg.norm(X, axis=1) - 1),
        (circle_pieces(3.0, [1.0, -2.0], 3), lambda X: np.linalg.norm(X - [1.0, -2.0], axis=1) - 3),
        (circle_pieces(2.0, centre3, 4, tilt=R), lambda X: np.linalg.norm(X - centre3, axis=1) - 2),
        (BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[4, 0], [4, 1], [0, 1]], [1, W, 1]),  # a quarter ellipse
         lambda X: (X[:, 0] / 4) ** 2 + X[:, 1] ** 2 - 1),
    ]
    for c, on in conics:
        X = c(np.linspace(*c.domain, 501))
        assert np.abs(on(X)).max() < 1e-13  # the test curves are what they claim to be
        assert is_exact_conic(c)
        res = smooth_to_tolerance(c, 1e-3, "C1")
        assert res.curve is c and res.level == "exact" and res.deviation == 0.0
        with_level = smooth_to_tolerance(c, 1e-3, "C1", level=-1)
        assert with_level.curve is c
        refit = smooth_to_tolerance(c, 1e-3, "C1", allow_more_poles=True)
        assert refit.curve.degree == 3 and refit.deviation <= 1e-3
    w = np.random.default_rng(1).uniform(0.5, 2, 5)
    not_conic = BSplineCurve(2, clamped_knots([0, 0.4, 0.6, 1], 2), [[0, 0], [1, 2], [2, -1], [3, 1], [4, 0]], w)
    parabola = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]])
    assert not is_exact_conic(not_conic) and not is_exact_conic(parabola)
    assert smooth_to_tolerance(not_conic, 2.0).level != "exact"


# ---------------------------------------------------------- 5. option ranges
X50 = pen_stroke(50)


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: fit_stroke(X50, level=-1), "level must be a finite number in"),
        (lambda: fit_stroke(X50, level=2.5), "level must be a whole number"),
        (lambda: fit_stroke(X50, level="fine"), "level must be a number"),
        (lambda: fit_stroke(X50, level=float("nan")), "level must be a finite number"),
        (lambda: fit_stroke(X50, level=True), "level must be a number"),
        (lambda: tremor_filter(fit_stroke(X50), float("nan")), "filter strength must be a finite number"),
        (lambda: tremor_filter(fit_stroke(X50), 99), r"filter strength must be a finite number in \[0, 3\]"),
        (lambda: tremor_filter(X50), "takes a StrokeFit"),
        (lambda: smooth(nonuniform(20), float("inf")), "level must be a finite number"),
        (lambda: smooth(nonuniform(20), 1, "G3"), "continuity must be one of"),
        (lambda: smooth("curve", 1), "smoothing takes a BSplineCurve"),
        (lambda: smooth_to_tolerance(nonuniform(20), float("inf")), "tolerance must be a finite number"),
        (lambda: smooth_to_tolerance(nonuniform(20), 1.0, level=float("nan")), "level must be a finite number"),
        (lambda: segment(nonuniform(20), threshold=-0.1), "threshold must be a finite number >= 0"),
        (lambda: segment_stroke(X50, method="best"), "unknown segmentation method"),
        (lambda: segment_stroke(X50, threshold=float("nan")), "threshold must be a finite number"),
        (lambda: segment_stroke(X50, filter_strength=-1), "filter strength must be a finite number >= 0"),
        (lambda: segment_stroke(X50, level=9), "finest well-posed level is 4"),
        (lambda: LevelSlider(Multiresolution.of_curve(nonuniform(20)).multires, 10**7), "display points"),
        (lambda: comb(nonuniform(20), 10, dense=1), "arc-length table size"),
        (lambda: arc_length(nonuniform(20), [0.5], order=0), "quadrature order"),
        (lambda: extent([nonuniform(20)], samples=1), "number of samples"),
        (lambda: auto_scale([nonuniform(20)], fraction=float("nan")), "fraction must be a finite number"),
        (lambda: close_points(X50, ramp=0), "closing ramp"),
        (lambda: close_points(X50, rel_tol=2), "closing tolerance"),
        (lambda: StrokeModel(X50, close_tol=float("nan")), "close_tol must be a finite number"),
        (lambda: SketchSession().add_stroke(X50, snap_min=-1), "snap_min must be a finite number >= 0"),
        (lambda: estimate_parametric_distance(nonuniform(20), nonuniform(20), n=1), "number of samples"),
        (lambda: estimate_hausdorff_distance(nonuniform(20), nonuniform(20), n=10**9), "number of samples"),
        (lambda: to_uniform_level(nonuniform(20), rel_tol=float("nan")), "refit tolerance"),
        (lambda: analysis_step(np.zeros((10, 2)), 3), "level-3 poles must have 11 rows"),
        (lambda: synthesis_step(np.zeros((7, 2)), np.zeros((3, 2)), 3), "level-2 details must have 4 rows"),
        (lambda: Multiresolution.from_poles(np.full((11, 2), np.nan)), "not finite"),
    ],
)
def test_every_option_out_of_range_is_one_clear_error(call, match):
    with pytest.raises(CurveError, match=match) as err:
        call()
    assert "\n" not in str(err.value)


def test_session_level_steps_are_checked():
    sess = SketchSession()
    sess.add_stroke(pen_stroke(200))
    with pytest.raises(CurveError, match="level step must be a finite number >= 0"):
        sess.coarser(0, None, float("nan"))
    with pytest.raises(CurveError, match="level step"):
        sess.finer(0, None, -1)
