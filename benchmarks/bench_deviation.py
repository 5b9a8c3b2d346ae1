"""Benchmark of the deviation readout: prints a table, asserts nothing.

Run from the checkout::

    .venv/bin/python benchmarks/bench_deviation.py            # 35 ... 10^4 poles, a few minutes
    .venv/bin/python benchmarks/bench_deviation.py --quick    # up to 1027 poles

A noisy pen-like stroke of ``4 * 2**j + 50`` samples is fitted at level ``j``
(``2**j + 3`` poles) and smoothed to level 5 (35 poles); the two-sided
distance between the two is what the Smooth panel and the batch show.  For
each size the table gives the median time of

* ``estimate`` - :func:`sketchwb_core.distance_estimate.estimate_hausdorff_distance`
  (dense samples: a value from below, no certificate);
* ``parametric`` - :func:`sketchwb_core.distance_certified.parametric_bound`
  (certified, but of the parametric deviation, which can be far larger);
* ``hull bound`` - :func:`sketchwb_core.distance_certified.hausdorff_bound` at
  the readout accuracy (1e-3): the certified two-sided distance;
* ``certified`` - :func:`sketchwb_core.distance_certified.certified_deviation`
  (both measures to 1e-9; what knot removal reports);

with the values, and the time per pole of the hull bound (linear cost: about
constant down the column).  The goal for a live readout: 20 ms at 1027 poles
against 35.  The last row (10^4 poles) is a least-squares cubic on 9997
uniform spans, not a dyadic level: its smoothing includes the refit.

A second table gives the Smooth panel's readouts against the pole count
(35 ... 10^4), at a coarse level (3.5) and a fine one (finest - 0.5), C1 ends:

* ``open`` - what the panel builds in its worker when it opens
  (:class:`freecad_sketchwb.features.smooth.SmoothSession`: refit,
  multiresolution, display matrices, and the certified refit distance);
* ``step`` - one slider step in the GUI thread: the fractional poles, the
  display points and :meth:`SmoothSession.deviation_bound` (certified, linear
  in the poles), with the bound's own share;
* ``Hausdorff`` - :meth:`SmoothSession.deviation`, what the worker computes
  once the slider rests (the value the object reports);

with the bound over the Hausdorff distance.  That table needs FreeCAD's
modules (``features/`` imports ``FreeCAD``): it looks for them in
``/usr/lib/freecad-python3/lib`` and ``/usr/lib/freecad/lib`` and is skipped
with a message where they are absent.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import fmt_time, median_time, print_table, time_once  # noqa: E402

from sketchwb_core.distance_certified import certified_deviation, hausdorff_bound, parametric_bound  # noqa: E402
from sketchwb_core.distance_estimate import estimate_hausdorff_distance  # noqa: E402
from sketchwb_core.fitting import fit_stroke  # noqa: E402
from sketchwb_core.smoothing import smooth  # noqa: E402

READOUT_RTOL = 1e-3
#: Where Debian puts FreeCAD's Python modules (tried when ``import FreeCAD`` fails).
FREECAD_LIBS = ("/usr/lib/freecad-python3/lib", "/usr/lib/freecad/lib")
#: The largest curve: not a dyadic level, refitted by the smoothing.
BIG_POLES = 10_000


def stroke_pair(level: int, seed: int = 0):
    """A fitted noisy stroke at ``level`` and its smoothing to level 5."""
    rng = np.random.default_rng(seed)
    n = 4 * 2**level + 50
    t = np.linspace(0.0, 1.0, n)
    X = np.c_[100 * t + 20 * np.sin(7 * t), 40 * np.sin(5 * t) + 10 * np.cos(13 * t)]
    curve = fit_stroke(X + rng.normal(0.0, 0.2, X.shape), level=level).curve
    return curve, smooth(curve, 5, allow_more_poles=True).curve


def lsq_pair(n_poles: int = BIG_POLES, seed: int = 0):
    """A least-squares cubic with ``n_poles`` poles on uniform knots through 4 noisy samples a
    pole of the same stroke, and its smoothing to level 5."""
    from scipy.interpolate import make_lsq_spline

    from sketchwb_core.bspline import BSplineCurve

    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, 4 * n_poles)
    X = np.c_[100 * t + 20 * np.sin(7 * t), 40 * np.sin(5 * t) + 10 * np.cos(13 * t)]
    k = np.r_[[0.0] * 4, np.linspace(0.0, 1.0, n_poles - 2)[1:-1], [1.0] * 4]
    curve = BSplineCurve(3, k, make_lsq_spline(t, X + rng.normal(0.0, 0.2, X.shape), k, 3).c)
    return curve, smooth(curve, 5, allow_more_poles=True).curve


def smooth_session_class():
    """:class:`SmoothSession`, or None (with the reason printed) where FreeCAD's modules are absent."""
    try:
        import FreeCAD  # noqa: F401
    except ImportError:
        sys.path.extend(p for p in FREECAD_LIBS if Path(p).is_dir())
    try:
        sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
        from freecad_sketchwb.features.smooth import SmoothSession
    except ImportError as err:
        print(f"\nSmooth panel readouts: skipped, FreeCAD's modules do not import here ({err}); "
              f"looked in {', '.join(FREECAD_LIBS)}")
        return None
    return SmoothSession


def panel_table(curves, runs: int) -> None:
    """The Smooth panel's readouts (module doc) for each curve."""
    Session = smooth_session_class()
    if Session is None:
        return
    rows = []
    _opened(Session, curves[0])  # the first one imports and builds the filter-bank matrices
    for a in curves:
        t_open, s = time_once(lambda: _opened(Session, a))
        for L in (3.5, s.finest - 0.5):
            t_step = median_time(lambda: s.deviation_bound(L, "C1", _points(s, L)), min_runs=runs, budget=0.1)
            t_bound = median_time(lambda: s.deviation_bound(L, "C1"), min_runs=runs, budget=0.1)
            t_haus = median_time(lambda: s.deviation(L, "C1"), min_runs=max(1, runs // 2), budget=0.1, warmup=0)
            bound, d = s.deviation_bound(L, "C1"), s.deviation(L, "C1")
            rows.append([f"{a.n_poles}", f"{L:g}", fmt_time(t_open), fmt_time(t_step.median),
                         fmt_time(t_bound.median), f"{fmt_time(t_haus.median)} ({d:.5g})",
                         f"{bound / d:.3f}" if d > 0 else "-"])
    print_table("Smooth panel readouts against pole count (C1 ends; medians, the opening once)",
                ["poles", "level", "open (worker)", "step (GUI)", "of it bound", "Hausdorff (worker)",
                 "bound/Hausdorff"], rows,
                ["step: fractional poles + display points + certified bound, what one slider move costs the "
                 "GUI thread (the Coin update and redraw come on top: tests/gui/steps_live.py)"])


def _opened(Session, curve):
    s = Session(curve=curve)
    s.refit_bound()
    return s


def _points(s, L):
    k, P = s.poles(L, "C1")
    s.points_of(k, P)
    return k, P


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="sizes up to 1027 poles, fewer runs")
    args = p.parse_args(argv)
    levels = (5, 8, 10) if args.quick else (5, 8, 10, 12, 13)
    runs = 3 if args.quick else 5
    rows = []
    pairs = [stroke_pair(level) for level in levels] + ([] if args.quick else [lsq_pair()])
    for a, b in pairs:
        t_est = median_time(lambda: estimate_hausdorff_distance(b, a), min_runs=runs, budget=0.1)
        t_par = median_time(lambda: parametric_bound(a, b), min_runs=runs, budget=0.1)
        t_hull = median_time(lambda: hausdorff_bound(a, b, READOUT_RTOL), min_runs=runs, budget=0.1)
        t_cert = median_time(lambda: certified_deviation(a, b), min_runs=max(1, runs // 2), budget=0.1, warmup=0)
        est = estimate_hausdorff_distance(b, a)
        hull = hausdorff_bound(a, b, READOUT_RTOL)
        cert = certified_deviation(a, b)
        rows.append([
            f"{a.n_poles} vs {b.n_poles}",
            f"{fmt_time(t_est.median)} ({est:.5g})",
            f"{fmt_time(t_par.median)} ({cert.parametric.value:.5g})",
            f"{fmt_time(t_hull.median)} ({hull.value:.5g})",
            f"{fmt_time(t_cert.median)} ({cert.value:.6g})",
            f"{t_hull.median / a.n_poles * 1e6:.1f} us",
            f"{t_cert.median / t_hull.median:.1f}",
        ])
    print_table(f"Deviation readout: a fitted stroke against its level-5 smoothing (medians, at least {runs} runs)",
                ["poles", "estimate", "parametric", "hull bound", "certified", "hull/pole", "cert/hull"], rows)
    panel_table([a for a, _b in pairs], runs)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
