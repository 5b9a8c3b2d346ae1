"""Fuzz the Python API: every drawn input ends in a checked result or a true one-line CurveError.

The cases and their checks are in ``fuzzkit.py``; each test draws one class of
input (so that one failure class does not hide another) and bounds every call
in time (``fuzzkit.HARD_SECONDS``) and memory.  ``scripts/fuzz.py`` runs the
same tests with more examples and random seeds.
"""

from __future__ import annotations

import math
import os
import signal
import tempfile
import time
from pathlib import Path

import numpy as np
from hypothesis import example, given, strategies as st

import fuzzkit as fk
from fuzzkit import fuzz_settings

fk.warm_up()


LEVELS = st.one_of(st.none(), st.integers(-2, 12),
                   st.sampled_from([float("nan"), float("inf"), 2.5, 3.0, "3", True, 10**9, -1]))


#: Four samples with a tiny step back and forth: chord-length parameters bunch up at the start,
#: and the interpolating cubic swings about 300 box diagonals away from them.
ZIGZAG = np.array([[1.0, 0.0], [1.001, 0.0], [1.0, 0.0], [-0.989992497, 0.141120008]])


@fuzz_settings(25)
@given(points=fk.point_sets(), level=st.just(None))
@example(points=ZIGZAG, level=None)
def test_fit_default_level(points, level):
    """Any samples at the default level: a bounded curve through the end points, or a true refusal."""
    fk.isolated(fk.case_fit, points, level)


@fuzz_settings(25)
@given(points=fk.point_sets(max_points=60).filter(lambda X: X.ndim == 2 and X.shape[0] < 2000), level=LEVELS)
def test_fit_any_level(points, level):
    """A chosen level: refused where the problem is not well posed, else a bounded curve."""
    fk.isolated(fk.case_fit, points, level)


@fuzz_settings(10)
@given(n=st.integers(20, 200), level=st.integers(13, 24), seed=st.integers(0, 2**16))
def test_fit_levels_beyond_the_samples(n, level, seed):
    """Levels whose ``2**j + 3`` poles outnumber the samples: a quick refusal, not a swing or a long run."""
    t = np.sort(np.random.default_rng(seed).uniform(0, 1, n))
    fk.isolated(fk.case_fit, np.c_[np.cos(4 * t), np.sin(4 * t)] * 100, level)


@fuzz_settings(15)
@given(scale=st.sampled_from(fk.MAGNITUDES), offset=st.sampled_from([0.0, 1.0, -7.0]), n=st.integers(8, 200),
       dim=st.sampled_from([2, 3]))
def test_fit_extreme_magnitudes(scale, offset, n, dim):
    """A plain arc scaled to 1e-300 .. 1e300: fitted like the unit arc, or refused clearly."""
    t = np.linspace(0, 2, n)
    X = (np.c_[np.cos(t), np.sin(t), t][:, :dim] + offset) * scale
    fk.isolated(fk.case_fit, X, None)


@fuzz_settings(10)
@given(spec=fk.valid_curves(), level=fk.real_values(),
       continuity=st.sampled_from(["none", "C0", "C1", "C2", "C3", "c1", "", None]))
def test_smooth(spec, level, continuity):
    fk.isolated(fk.case_smooth, spec, level, continuity)


@fuzz_settings(12)
@given(spec=fk.curve_specs(max_poles=20), level=st.sampled_from([0, 1, 2.5, -1, -0.5, 3]),
       continuity=st.sampled_from(["none", "C0", "C1", "C2"]))
def test_smooth_any_curve_spec(spec, level, continuity):
    """Curves as written by anyone (broken knots, zero weights, NaN poles): refused at construction or smoothed."""
    fk.isolated(fk.case_smooth, spec, level, continuity)


@fuzz_settings(15)
@given(spec=fk.valid_curves(dims=(2,)), method=st.sampled_from(["multiscale", "thesis", "bogus", None]),
       threshold=st.one_of(st.none(), fk.real_values()))
def test_segment(spec, method, threshold):
    fk.isolated(fk.case_segment, spec, method or "multiscale", threshold)


@fuzz_settings(8)
@given(degree=st.integers(1, 7), n=st.integers(8, 40), scale=st.sampled_from(fk.MAGNITUDES),
       method=st.sampled_from(["multiscale", "thesis"]))
def test_segment_one_point_curve(degree, n, scale, method):
    """A curve whose poles are all one point has no feature points (or is refused)."""
    from sketchwb_core.bspline import uniform_knots

    n = max(n, degree + 1)
    spec = fk.CurveSpec(degree, uniform_knots(n - degree, degree).tolist(), [[scale, -scale]] * n)
    fk.isolated(fk.case_segment, spec, method, None)


@fuzz_settings(20)
@given(spec=fk.valid_curves(),
       fractions=st.lists(st.one_of(st.floats(-0.5, 1.5), st.sampled_from([0.0, 1.0, 0.5, float("nan"),
                                                                         float("inf")])), max_size=6))
def test_split_curve(spec, fractions):
    fk.isolated(fk.case_split, spec, fractions)


COUNT = st.one_of(st.none(), st.integers(-1, 14), st.sampled_from([10**9, 2.5, float("nan"), "1"]))
TOLS = st.sampled_from([0.0, 1e-12, 1e-6, 1e-3, 0.05, 1.0, 10.0, -1.0, float("nan"), float("inf")])
TOL = st.one_of(st.none(), TOLS)


@fuzz_settings(12)
@given(spec=fk.valid_curves(max_poles=12), count=st.integers(-1, 12),
       method=st.sampled_from(["standard", "lsq", "auto", "optimal", "bogus"]),
       continuity=st.sampled_from(["C0", "C1"]))
def test_remove_knots_count(spec, count, method, continuity):
    fk.isolated(fk.case_remove_knots, spec, count, None, method, continuity)


@fuzz_settings(10)
@given(spec=fk.valid_curves(max_poles=12), tol=TOLS,
       method=st.sampled_from(["standard", "lsq", "auto"]), continuity=st.sampled_from(["C0", "C1"]))
def test_remove_knots_tol(spec, tol, method, continuity):
    fk.isolated(fk.case_remove_knots, spec, None, tol, method, continuity)


@fuzz_settings(10)
@given(spec=fk.valid_curves(max_poles=10), count=COUNT, tol=TOL,
       method=st.sampled_from(["standard", "auto", "lsq", "", None]),
       continuity=st.sampled_from(["C0", "C1", "C2", "none", "", None]))
def test_remove_knots_options(spec, count, tol, method, continuity):
    """Any mix of options (both or neither of count and tol, C2, odd methods): a clear result or a refusal."""
    fk.isolated(fk.case_remove_knots, spec, count, tol, method, continuity)


@fuzz_settings(8)
@given(count=st.integers(1, 3),
       inserted=st.lists(st.floats(0.05, 0.95).filter(lambda u: abs(u - 0.5) > 0.01), min_size=2, max_size=5,
                         unique_by=lambda u: round(u, 2)),
       method=st.sampled_from(["standard", "auto"]))
def test_remove_knots_rational(count, inserted, method):
    """A rational arc with knots inserted (exactly removable again): removed, not 'data must be finite'."""
    from sketchwb_core.knot_insertion import insert_knot

    c = fk.rational_curve()
    for u in sorted(inserted):
        c = insert_knot(c, u)
    spec = fk.CurveSpec(c.degree, c.knots.tolist(), c.poles.tolist(), c.weights.tolist())
    fk.isolated(fk.case_remove_knots, spec, min(count, c.n_poles - c.degree - 1), None, method, "C0")


@fuzz_settings(3)
@given(n=st.integers(30, 60), seed=st.integers(0, 2**16))
def test_remove_knots_default_costs_a_small_factor_over_standard(n, seed):
    """``remove_knots(count=1)`` with the default method within 10x (+0.5 s) of ``standard`` on the same curve."""
    fk.isolated(_removal_cost, n, seed)


def _removal_cost(n, seed):
    from sketchwb_core.bspline import BSplineCurve, uniform_knots
    from sketchwb_core.knot_removal import remove_knots

    c = BSplineCurve(3, uniform_knots(n - 3), np.random.default_rng(seed).normal(size=(n, 2)))
    t0 = time.perf_counter()
    fk.attempt(remove_knots, c, count=1, method="standard")
    standard = time.perf_counter() - t0
    t0 = time.perf_counter()
    fk.attempt(remove_knots, c, count=1)
    default = time.perf_counter() - t0
    if default > 10 * standard + 0.5:
        raise fk.CaseFailure(f"remove_knots(count=1) on {n} poles: default {default:.2f} s, standard {standard:.2f} s")


@fuzz_settings(30)
@given(content=fk.file_contents(), suffix=st.sampled_from(fk.SUFFIXES))
def test_readers(content, suffix):
    with tempfile.TemporaryDirectory() as d:
        fk.isolated(fk.case_readers, content, suffix, Path(d))
        assert sorted(p.name for p in Path(d).iterdir()) == sorted({f"input{suffix}"})


def test_reader_paths(tmp_path):
    for kind in ("folder", "missing", "devnull", "dotdir"):
        fk.isolated(fk.case_reader_paths, kind, tmp_path)


def test_the_checks_catch_what_they_should(monkeypatch):
    """The checks themselves: a swinging fit, an untrue refusal, a slow call, a crash are failures."""
    import pytest
    from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots

    monkeypatch.delenv(fk.CENSUS_ENV, raising=False)

    X = np.c_[np.linspace(0, 1, 10), np.zeros(10)]
    wild = BSplineCurve(3, uniform_knots(4), [[0, 0], [0.3, 50], [0.5, -50], [0.7, 50], [0.9, 0], [1, 0], [1, 0]])
    with pytest.raises(fk.CaseFailure, match="swings"):
        fk.check_bounded(wild, X, "fit")
    with pytest.raises(fk.CaseFailure, match="says 1 distinct points, there are 6"):
        fk.check_points_refusal(CurveError("all points are equal"), np.c_[np.arange(6) * 1e200, np.zeros(6)])
    with pytest.raises(fk.CaseFailure, match="says 3 distinct points, there are 5"):
        fk.check_points_refusal(CurveError("a stroke needs at least 4 distinct points, got 3"),
                                np.c_[np.arange(5) * 1e-300, np.zeros(5)])
    fk.check_points_refusal(CurveError("all points are equal"), np.ones((6, 2)) * 1e200)
    fk.check_points_refusal(CurveError("level 4 needs 19 poles but the stroke has 9 distinct samples"),
                            np.c_[np.arange(9.0), np.zeros(9)])
    with pytest.raises(fk.CaseFailure, match="not finite"):
        fk.check_points_refusal(CurveError("point 1 is not finite"), X)
    with pytest.raises(fk.TooSlow):
        with fk.time_limit(0.2, "sleep"):
            time.sleep(2)
    with pytest.raises(fk.CaseFailure, match="crashed the process with signal 11"):
        fk.isolated(lambda: os.kill(os.getpid(), signal.SIGSEGV))
    with pytest.raises(fk.CaseFailure, match="ZeroDivisionError"):
        fk.isolated(lambda: 1 / 0)
    with pytest.raises(fk.TooSlow):
        fk.isolated(time.sleep, 3, seconds=0.5)
    fk.isolated(lambda: None)
    with pytest.raises(fk.CaseFailure, match="one line"):
        fk.attempt(lambda: (_ for _ in ()).throw(CurveError("two\nlines")), what="x")
    assert fk.distinct_run_count(np.c_[np.arange(5) * 1e300, np.zeros(5)], 1e-12) == 5
    assert fk.is_collinear(np.c_[np.arange(5.0), 2 * np.arange(5.0)]) and not fk.is_collinear(np.eye(3)[:, :2])
    assert math.isclose(fk.extent(np.array([[0, 1], [3, -1]])), 3.0)
