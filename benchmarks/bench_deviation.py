"""Benchmark of the deviation readout: prints a table, asserts nothing.

Run from the checkout::

    .venv/bin/python benchmarks/bench_deviation.py            # 35 ... 8195 poles, about a minute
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
against 35.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import fmt_time, median_time, print_table  # noqa: E402

from sketchwb_core.distance_certified import certified_deviation, hausdorff_bound, parametric_bound  # noqa: E402
from sketchwb_core.distance_estimate import estimate_hausdorff_distance  # noqa: E402
from sketchwb_core.fitting import fit_stroke  # noqa: E402
from sketchwb_core.smoothing import smooth  # noqa: E402

READOUT_RTOL = 1e-3


def stroke_pair(level: int, seed: int = 0):
    """A fitted noisy stroke at ``level`` and its smoothing to level 5."""
    rng = np.random.default_rng(seed)
    n = 4 * 2**level + 50
    t = np.linspace(0.0, 1.0, n)
    X = np.c_[100 * t + 20 * np.sin(7 * t), 40 * np.sin(5 * t) + 10 * np.cos(13 * t)]
    curve = fit_stroke(X + rng.normal(0.0, 0.2, X.shape), level=level).curve
    return curve, smooth(curve, 5, allow_more_poles=True).curve


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--quick", action="store_true", help="sizes up to 1027 poles, fewer runs")
    args = p.parse_args(argv)
    levels = (5, 8, 10) if args.quick else (5, 8, 10, 12, 13)
    runs = 3 if args.quick else 5
    rows = []
    for level in levels:
        a, b = stroke_pair(level)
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
