"""Benchmark of the multi-level segmentation: prints tables, asserts nothing.

Run from the checkout::

    .venv/bin/python benchmarks/bench_segmentation.py                 # full run, a few minutes
    .venv/bin/python benchmarks/bench_segmentation.py --quick         # every 6th stroke, under a minute
    .venv/bin/python benchmarks/bench_segmentation.py --data DIR      # the folder holding strokes/

Tables:

1. Real strokes (``DIR/strokes/dollar1-s02-s05.jsonl``, 1,920 strokes by four
   people; default ``DIR`` = ``../shared/data`` beside the checkout): for the
   classes whose name implies the number of interior corners (caret 1, v 1,
   check 1, x 2, brackets 2, triangle 2, rectangle 3, star 4, circle 0), the
   share of strokes whose number of proposed points equals that count (all or
   nothing), per class and overall, for every method side by side:

   * ``multiscale``: the default of :mod:`sketchwb_core.segmentation` (pen speed used);
   * ``multiscale geom``: the same without the pen times (geometry only);
   * ``thesis``: the literal rule of thesis 4.6, tr = (1 - d_m) / max(c, 1)
     (the lower end of the thesis's interval), on the same filtered curve;
   * ``thesis hi``: tr = (1 + d_m) / max(c, 1), the upper end of the interval;
   * ``thesis 1-dm``: tr = 1 - d_m whatever c (the c = 1 formula for all);
   * ``thesis fitdef``: the thesis rule on a stroke fitted at
     :func:`sketchwb_core.fitting.default_level` (about four samples a span) instead
     of :func:`sketchwb_core.segmentation.stroke_level`;
   * ``ShortStraw``: the corner finder of A. Wolin, B. Eoff, T. Hammond,
     "ShortStraw: a simple and effective corner finder for polylines", SBIM
     2008, implemented here from the paper (resampling at 1/40 of the bounding
     box diagonal, straws over +-3 points, threshold 0.95 x median straw,
     line test 0.95, halfway corners and collinear merging) on the raw points.

   One table for subjects s02-s03 (on which the multiscale defaults were
   tuned), one for s04-s05 (held out), one for all four.
2. Time to segment synthetic strokes (test curve A of the tests, scaled to
   screen pixels, with tremor and pen times) of 10^3, 10^4 and 10^5 samples:
   ``segment()`` on the filtered curve, and the whole :func:`segment_stroke`
   (despiking, fit, tremor filter, segmentation), per method; ShortStraw
   beside.  Target: segmentation under 50 ms at 10^4 samples.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
for p in (str(ROOT), str(HERE), str(ROOT / "tests" / "core")):
    if p not in sys.path:
        sys.path.insert(0, p)

from _timing import fmt_time, median_time, print_table  # noqa: E402

from sketchwb_core.fitting import default_level, fit_stroke  # noqa: E402
from sketchwb_core.segmentation import segment, segment_stroke, thesis_threshold  # noqa: E402
from sketchwb_core.segmentation import local_maxima  # noqa: E402
from sketchwb_core.smoothing import tremor_filter  # noqa: E402
from sketchwb_core.segmentation import stroke_level  # noqa: E402

#: Implied interior corner counts (../shared/data/README.md).
CORNERS = {
    "caret": 1, "v": 1, "check": 1, "x": 2, "left_sq_bracket": 2, "right_sq_bracket": 2,
    "triangle": 2, "rectangle": 3, "star": 4, "circle": 0,
}
STROKES = Path("strokes") / "dollar1-s02-s05.jsonl"
SPLITS = {
    "s02-s03 (defaults tuned here)": ("s02", "s03"),
    "s04-s05 (held out)": ("s04", "s05"),
    "all four subjects": ("s02", "s03", "s04", "s05"),
}


# ------------------------------------------------------------- ShortStraw
SS_DIAGONAL_INTERVAL = 40.0  # resample spacing = bounding-box diagonal / 40
SS_WINDOW = 3  # straw over points i - W .. i + W
SS_MEDIAN_FACTOR = 0.95  # corner when straw < 0.95 x median straw
SS_LINE_THRESHOLD = 0.95  # IS-LINE: chord / path length > 0.95


def _ss_resample(P: np.ndarray, S: float) -> np.ndarray:
    """Points every ``S`` along the polyline (the paper's RESAMPLE-POINTS)."""
    out = [P[0]]
    D = 0.0
    prev = P[0]
    i = 1
    while i < len(P):
        d = float(np.linalg.norm(P[i] - prev))
        if D + d >= S and d > 0:
            q = prev + ((S - D) / d) * (P[i] - prev)
            out.append(q)
            prev = q  # continue from the new point
            D = 0.0
        else:
            D += d
            prev = P[i]
            i += 1
    if np.linalg.norm(out[-1] - P[-1]) > 0:
        out.append(P[-1])
    return np.array(out)


def _ss_path(P: np.ndarray, a: int, b: int) -> float:
    return float(np.sum(np.linalg.norm(np.diff(P[a : b + 1], axis=0), axis=1)))


def _ss_is_line(P: np.ndarray, a: int, b: int) -> bool:
    path = _ss_path(P, a, b)
    return path <= 0 or float(np.linalg.norm(P[b] - P[a])) / path > SS_LINE_THRESHOLD


def _ss_halfway(straws: np.ndarray, a: int, b: int) -> int:
    q = (b - a) // 4
    lo, hi = a + q, b - q
    if hi <= lo:
        return a
    return lo + int(np.argmin(straws[lo:hi]))


def shortstraw(points: np.ndarray) -> list[int]:
    """Corner indices (into the resampled points, ends included) by ShortStraw."""
    P = np.asarray(points, dtype=float)
    diag = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))
    if diag <= 0:
        return [0]
    R = _ss_resample(P, diag / SS_DIAGONAL_INTERVAL)
    n, W = len(R), SS_WINDOW
    corners = [0]
    straws = np.full(n, np.inf)
    if n > 2 * W:
        straws[W : n - W] = np.linalg.norm(R[2 * W :] - R[: n - 2 * W], axis=1)
        t = float(np.median(straws[W : n - W])) * SS_MEDIAN_FACTOR
        i = W
        while i < n - W:
            if straws[i] < t:
                best, best_i = math.inf, i
                while i < n - W and straws[i] < t:
                    if straws[i] < best:
                        best, best_i = straws[i], i
                    i += 1
                corners.append(best_i)
            i += 1
    corners.append(n - 1)
    # post-processing: split non-lines at their halfway corner, then merge collinear corners
    changed = True
    while changed:
        changed = False
        for k in range(1, len(corners)):
            a, b = corners[k - 1], corners[k]
            if not _ss_is_line(R, a, b):
                c = _ss_halfway(straws, a, b)
                if a < c < b:
                    corners.insert(k, c)
                    changed = True
                    break
    k = 1
    while k < len(corners) - 1:
        if _ss_is_line(R, corners[k - 1], corners[k + 1]):
            del corners[k]
        else:
            k += 1
    return corners


def shortstraw_count(points: np.ndarray) -> int:
    return max(0, len(shortstraw(points)) - 2)


# --------------------------------------------------------------- methods
def _thesis_variant(seg, rule: str) -> int:
    peaks = local_maxima(seg.graph)
    if peaks.size == 0:
        return 0
    d_m = float(seg.graph[peaks].min())
    c = max(seg.curvature_changes, 1)
    tr = {"hi": (1 + d_m) / c, "1-dm": 1 - d_m}[rule]
    return int(segment(seg.curve, "thesis", threshold=tr).params.size)


def count_all(xy: np.ndarray, t: np.ndarray) -> dict[str, int]:
    ms = segment_stroke(xy, t)
    th = segment_stroke(xy, t, method="thesis")
    return {
        "multiscale": ms.params.size,
        "multiscale geom": segment_stroke(xy, None).params.size,
        "thesis": th.params.size,
        "thesis hi": _thesis_variant(th, "hi"),
        "thesis 1-dm": _thesis_variant(th, "1-dm"),
        "thesis fitdef": segment_stroke(xy, t, method="thesis", level=default_level(len(xy))).params.size,
        "ShortStraw": shortstraw_count(xy),
    }


METHOD_NAMES = ["multiscale", "multiscale geom", "thesis", "thesis hi", "thesis 1-dm", "thesis fitdef", "ShortStraw"]


def accuracy_tables(data: Path, step: int) -> None:
    rows = []
    with open(data / STROKES) as fh:
        for line in fh:
            r = json.loads(line)
            if r["class"] in CORNERS:
                rows.append(r)
    rows = rows[::step]
    t0 = time.perf_counter()
    results = []
    for r in rows:
        P = np.array(r["points"], dtype=float)
        counts = count_all(P[:, :2], P[:, 2])
        results.append((r["subject"], r["class"], {m: counts[m] == CORNERS[r["class"]] for m in METHOD_NAMES}))
    spent = time.perf_counter() - t0
    head = (f"1. Real strokes: share with exactly the implied number of interior corners "
            f"({len(rows)} strokes{'' if step == 1 else f', every {step}th'})")
    for title, subjects in SPLITS.items():
        sel = [x for x in results if x[0] in subjects]
        if not sel:
            continue
        table = []
        for cls in CORNERS:
            hits = [x[2] for x in sel if x[1] == cls]
            if hits:
                table.append([f"{cls} ({CORNERS[cls]})", str(len(hits))] +
                             [f"{np.mean([h[m] for h in hits]):.2f}" for m in METHOD_NAMES])
        table.append(["overall", str(len(sel))] + [f"{np.mean([x[2][m] for x in sel]):.3f}" for m in METHOD_NAMES])
        print_table(f"{head}: {title}", ["class (corners)", "n"] + METHOD_NAMES, table)
    print(f"  ({spent:.1f} s for all methods on all strokes; the multiscale defaults were tuned on s02-s03 only)")


# ---------------------------------------------------------------- timing
def timing_stroke(n: int, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """Test curve A with ``n`` samples in screen pixels (about 900 px long), pen
    times slowed at the corners, a slow hand wobble (1 px, 40 waves) and white
    jitter of a third of the sample step (so the polyline stays a drawing,
    whatever ``n``)."""
    from synthetic_curves import curve_a

    c = curve_a(n=n, seed=seed, slow_corners=True)
    X = c.points * 100.0
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    rng = np.random.default_rng(seed)
    w = 2 * np.pi * 40 * s / s[-1]
    X = X + np.c_[np.sin(w + 1.0), np.cos(1.3 * w)] + (s[-1] / n / 3) * rng.normal(size=X.shape)
    return X, c.times


def timing_table(quick: bool) -> None:
    sizes = (1_000, 10_000, 100_000)
    runs = dict(min_runs=3, max_runs=15, budget=0.5) if quick else dict(min_runs=7, max_runs=50, budget=2.0)
    table = []
    for n in sizes:
        X, T = timing_stroke(n)
        fit = fit_stroke(X, level=stroke_level(X))
        filtered, _ = tremor_filter(fit)
        row = [f"{n:,}", str(filtered.n_poles)]
        for method in ("multiscale", "thesis"):
            seg_only = median_time(lambda: segment(filtered, method), **runs)
            whole = median_time(lambda: segment_stroke(X, T, method), **runs)
            row += [fmt_time(seg_only.median), fmt_time(whole.median)]
        ss = median_time(lambda: shortstraw_count(X), **runs)
        row += [fmt_time(ss.median), str(len(segment_stroke(X, T).params))]
        table.append(row)
    print_table(
        "2. Segmentation time (medians), synthetic test curve A with tremor and pen times",
        ["samples", "poles", "multiscale segment()", "multiscale whole", "thesis segment()", "thesis whole",
         "ShortStraw", "points (8 true)"],
        table,
        notes=[
            "segment(): on the filtered curve; whole: segment_stroke (despike, fit, tremor filter, segment).",
            "Target: under 50 ms at 10^4 samples.",
        ],
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data",
                    help="folder holding strokes/dollar1-s02-s05.jsonl (default: ../shared/data beside the checkout)")
    ap.add_argument("--quick", action="store_true", help="every 6th stroke and short timings (under a minute)")
    args = ap.parse_args(argv)
    path = args.data / STROKES
    if not path.is_file():
        print(f"bench_segmentation: the real strokes are not there: {path} is absent "
              "(pass --data DIR, the folder that holds strokes/)", file=sys.stderr)
        return 2
    accuracy_tables(args.data, 6 if args.quick else 1)
    timing_table(args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
