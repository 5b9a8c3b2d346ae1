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
3. Corner placement on the real strokes with corners, per subject group: for the
   multiscale rule (at its split point on the samples, and the returned curve's
   point there) and ShortStraw, the median and 95th percentile distance, as a
   fraction of the bounding-box diagonal, from a reference corner defined the same
   way for every method and by neither: the despiked sample with the largest chord
   angle (arms of :data:`REF_ARM` of the diagonal along the samples' polyline)
   within :data:`REF_REACH` of the neighbouring segments around each proposed
   corner; over the strokes where the method finds the implied number of corners.
   Goal: median <= 0.007, 95th percentile <= 0.02.
4. End hooks: every stroke analysed as the sketching tool does
   (:class:`sketchwb_core.stroke_session.StrokeModel`), split at the proposed
   points, every segment C1, at the levels 2, 2.5, ..., 6; a stroke end hooks when,
   in the last :data:`HOOK_TAIL` of the end segment's arc length, the tangent
   turns more than :data:`HOOK_ANGLE` degrees from the chord of its last
   :data:`HOOK_CHORD`, or when its last :data:`LOOP_TAIL` crosses itself.  Goal: 0.

``--quick`` takes every 6th stroke for tables 1 and 3 and every 12th for table 4.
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
from sketchwb_core.stroke_session import StrokeModel  # noqa: E402
from sketchwb_core.segmentation import clean_samples, stroke_level  # noqa: E402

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


# ------------------------------------------------------- corner placement
#: Reference corner: the chord angle of the raw (despiked) samples with arms of this
#: fraction of the bounding-box diagonal ...
REF_ARM = 0.03
#: ... at its maximum within this fraction of the neighbouring segments' lengths.
REF_REACH = 0.5


def _polyline_at(X: np.ndarray, s: np.ndarray, q: np.ndarray) -> np.ndarray:
    return np.c_[np.interp(q, s, X[:, 0]), np.interp(q, s, X[:, 1])]


def reference_turn(X: np.ndarray, arm: float) -> np.ndarray:
    """Absolute chord angle at every sample, arms ``arm`` in arc length (clipped at the ends)."""
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    a = _polyline_at(X, s, np.maximum(s - arm, 0.0))
    b = _polyline_at(X, s, np.minimum(s + arm, s[-1]))
    v1, v2 = X - a, b - X
    ang = np.abs(np.arctan2(v1[:, 0] * v2[:, 1] - v1[:, 1] * v2[:, 0], np.einsum("ij,ij->i", v1, v2)))
    ang[0] = ang[-1] = 0.0
    return ang


def _arc_position(X: np.ndarray, s: np.ndarray, q: np.ndarray) -> float:
    """Arc length of the point of the polyline nearest to ``q``."""
    A, B = X[:-1], X[1:]
    d = B - A
    L2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
    t = np.clip(np.einsum("ij,ij->i", q - A, d) / L2, 0.0, 1.0)
    dist = np.linalg.norm(A + t[:, None] * d - q, axis=1)
    k = int(np.argmin(dist))
    return float(s[k] + t[k] * np.sqrt(L2[k]))


def placement_errors(X: np.ndarray, corner_s: np.ndarray, corner_xy: np.ndarray) -> np.ndarray:
    """Distance of each proposed corner from the reference corner of its neighbourhood,
    as a fraction of the diagonal of the samples ``X`` (cleaned: no repeats, no spikes).

    ``corner_s`` are the corners' arc-length positions along ``X`` (increasing), which
    set the neighbourhoods: the reference of corner ``i`` is the sample with the largest
    :func:`reference_turn` within ``REF_REACH`` of the segments before and after it.
    """
    if corner_s.size == 0:
        return np.zeros(0)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    diag = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0)))
    turn = reference_turn(X, REF_ARM * diag)
    b = np.r_[0.0, corner_s, s[-1]]
    out = []
    for i in range(corner_s.size):
        lo = b[i + 1] - REF_REACH * (b[i + 1] - b[i])
        hi = b[i + 1] + REF_REACH * (b[i + 2] - b[i + 1])
        idx = np.nonzero((s >= lo) & (s <= hi))[0]
        if idx.size == 0:
            idx = np.array([int(np.argmin(np.abs(s - b[i + 1])))])
        r = int(idx[np.argmax(turn[idx])])
        out.append(float(np.linalg.norm(corner_xy[i] - X[r])) / diag)
    return np.array(out)


def placements(xy: np.ndarray, t: np.ndarray) -> dict[str, tuple[int, np.ndarray]]:
    """Per method: (number of corners, placement errors); the errors of the
    multiscale rule at the split point on the samples and on the curve."""
    X = clean_samples(xy, t)[0]
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    seg = segment_stroke(xy, t)
    cs = seg.params * s[-1]
    on_samples = placement_errors(X, cs, _polyline_at(X, s, cs))
    on_curve = placement_errors(X, cs, seg.points)
    P = np.asarray(xy, dtype=float)
    diag = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))
    R = _ss_resample(P, diag / SS_DIAGONAL_INTERVAL) if diag > 0 else P[:1]
    idx = shortstraw(P)[1:-1]
    q = R[idx] if idx else np.zeros((0, 2))
    ss_s = np.array([_arc_position(X, s, x) for x in q])
    order = np.argsort(ss_s)
    ss = placement_errors(X, ss_s[order], q[order])
    return {
        "multiscale (split point)": (int(seg.params.size), on_samples),
        "multiscale (curve point)": (int(seg.params.size), on_curve),
        "ShortStraw": (len(idx), ss),
    }


PLACEMENT_NAMES = ["multiscale (split point)", "multiscale (curve point)", "ShortStraw"]


def placement_table(data: Path, step: int) -> None:
    rows = []
    with open(data / STROKES) as fh:
        for line in fh:
            r = json.loads(line)
            if r["class"] in CORNERS and CORNERS[r["class"]] > 0:
                rows.append(r)
    rows = rows[::step]
    res = []
    for r in rows:
        P = np.array(r["points"], dtype=float)
        res.append((r["subject"], CORNERS[r["class"]], placements(P[:, :2], P[:, 2])))
    table = []
    for title, subjects in SPLITS.items():
        sel = [x for x in res if x[0] in subjects]
        if not sel:
            continue
        row = [title, str(len(sel))]
        for m in PLACEMENT_NAMES:
            good = [x[2][m][1] for x in sel if x[2][m][0] == x[1]]
            e = np.concatenate(good) if good else np.zeros(0)
            if e.size:
                row += [f"{len(good) / len(sel):.2f}", f"{np.median(e):.4f}", f"{np.percentile(e, 95):.4f}"]
            else:
                row += [f"{len(good) / len(sel):.2f}", "-", "-"]
        table.append(row)
    head = []
    for m in PLACEMENT_NAMES:
        head += [f"{m}: right count", "median", "p95"]
    print_table(
        f"3. Corner placement on the real strokes ({len(rows)} strokes with corners"
        f"{'' if step == 1 else f', every {step}th'}), distance / bounding-box diagonal",
        ["subjects", "strokes"] + head,
        table,
        notes=[
            "Reference: the raw (despiked) sample with the largest chord angle (arms "
            f"{REF_ARM:g} x diagonal) within {REF_REACH:g} x the neighbouring segments around each proposed corner;",
            "the same reference for every method; over the strokes where the method finds the implied corner count.",
            "split point: the samples' polyline at the split parameter; curve point: the filtered curve there.",
            "Goal: median <= 0.007, 95th percentile <= 0.02.",
        ],
    )


# -------------------------------------------------------------- end hooks
#: A hook: within the last HOOK_TAIL of a smoothed end segment's arc length the tangent
#: leaves the direction of the chord over its last HOOK_CHORD by more than HOOK_ANGLE ...
HOOK_TAIL = 0.05
HOOK_CHORD = 0.10
HOOK_ANGLE = 45.0
#: ... or the last LOOP_TAIL of it crosses itself (a loop).
LOOP_TAIL = 0.25
HOOK_SAMPLES = 600
HOOK_LEVELS = tuple(np.arange(2.0, 6.01, 0.5))


def _crosses_itself(Y: np.ndarray) -> bool:
    """Whether the polyline ``Y`` has two non-adjacent edges that cross."""
    A, B = Y[:-1], Y[1:]
    n = A.shape[0]
    if n < 3:
        return False

    def orient(p, q, r):
        return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (r[..., 0] - p[..., 0])

    i, j = np.triu_indices(n, 2)
    a, b, c, d = A[i], B[i], A[j], B[j]
    o1, o2 = orient(a, b, c), orient(a, b, d)
    o3, o4 = orient(c, d, a), orient(c, d, b)
    return bool(np.any((o1 * o2 < 0) & (o3 * o4 < 0)))


def end_hook(curve, end: str) -> bool:
    """Whether the smoothed segment ``curve`` hooks or loops at ``end`` (see HOOK_*)."""
    a, b = curve.domain
    u = np.linspace(a, b, HOOK_SAMPLES)
    if end == "start":
        u = u[::-1]
    X = curve(u)
    D = curve(u, 1) * (1.0 if end == "end" else -1.0)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(X, axis=0), axis=1))]
    ell = float(s[-1])
    if ell <= 0:
        return False
    c = X[-1] - _polyline_at(X, s, np.array([(1.0 - HOOK_CHORD) * ell]))[0]
    tail = s >= (1.0 - HOOK_TAIL) * ell
    T = D[tail]
    nT = np.linalg.norm(T, axis=1)
    ok = nT > 0
    cosang = (T[ok] @ c) / (nT[ok] * max(float(np.linalg.norm(c)), 1e-300))
    if np.any(cosang < math.cos(math.radians(HOOK_ANGLE))) or np.any(~ok):
        return True
    return _crosses_itself(X[s >= (1.0 - LOOP_TAIL) * ell])


def stroke_hooks(xy: np.ndarray, t: np.ndarray) -> int:
    """Hooks at the two stroke ends over HOOK_LEVELS, every segment C1, split at the
    proposed points (:class:`StrokeModel`, as the sketching tool starts)."""
    m = StrokeModel(xy, t)
    params = m.proposed
    fin = m.finest_levels(params)
    k = len(fin)
    n = 0
    for L in HOOK_LEVELS:
        first = m.smoothed_segment(params, 0, min(L, fin[0]), "C1")
        last = first if k == 1 else m.smoothed_segment(params, k - 1, min(L, fin[-1]), "C1")
        n += int(end_hook(first, "start")) + int(end_hook(last, "end"))
    return n


def hook_table(data: Path, step: int) -> None:
    with open(data / STROKES) as fh:
        rows = [json.loads(line) for line in fh][::step]
    res = []
    for r in rows:
        P = np.array(r["points"], dtype=float)
        res.append((r["subject"], stroke_hooks(P[:, :2], P[:, 2])))
    table = []
    for title, subjects in SPLITS.items():
        sel = [x[1] for x in res if x[0] in subjects]
        if sel:
            table.append([title, str(len(sel)), str(2 * len(HOOK_LEVELS) * len(sel)), str(sum(sel)),
                          str(sum(x > 0 for x in sel))])
    print_table(
        f"4. End hooks with C1 at levels {HOOK_LEVELS[0]:g}-{HOOK_LEVELS[-1]:g} (every 0.5) on the real strokes "
        f"({len(rows)} strokes of all classes{'' if step == 1 else f', every {step}th'})",
        ["subjects", "strokes", "ends x levels", "hooks", "strokes with a hook"],
        table,
        notes=[
            f"hook: in the last {HOOK_TAIL:g} of the end segment's arc length the tangent turns more than "
            f"{HOOK_ANGLE:g} degrees from the chord of its last {HOOK_CHORD:g},",
            f"or its last {LOOP_TAIL:g} crosses itself; both stroke ends, every level; the stroke split at the "
            "proposed points (StrokeModel), every segment C1.",
            "Goal: 0.",
        ],
    )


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
    placement_table(args.data, 6 if args.quick else 1)
    hook_table(args.data, 12 if args.quick else 1)
    timing_table(args.quick)
    return 0


if __name__ == "__main__":
    sys.exit(main())
