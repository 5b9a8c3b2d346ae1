"""Benchmark of the multiresolution engine: prints tables, asserts nothing.

Run from the checkout::

    .venv/bin/python benchmarks/bench_multires.py            # full run, a few minutes
    .venv/bin/python benchmarks/bench_multires.py --quick    # smoke run, well under 30 s

Four tables:

1. Decomposition (analysis of every level, :meth:`Multiresolution.from_curve`)
   and reconstruction (:meth:`Multiresolution.reconstruct`) of curves with
   ``2**j + 3`` poles, ``j = 8 .. 18``: the first call in a fresh process
   (level matrices built, the one-off reference level excepted, which is
   reported on its own) and warm medians; time per pole, and the ratio of the
   time per pole of the largest to the smallest curve (linear time: near 1).
2. One slider step on a ``2**10 + 3``-pole curve: a new real level ``L`` with
   C1 ends and the curve evaluated at 1000 display points, by the API
   (``mr.curve(L, "C1")(u)``), by a precomputed design matrix times the
   fractional poles, and by :class:`sketchwb_core.slider.LevelSlider` where present.
   Target: under 1 ms (the thesis's MATLAB system promised over 10 Hz).
3. Fitting 10**3, 10**4, 10**5 noisy points (:func:`sketchwb_core.fitting.fit_stroke`)
   beside OpenCASCADE's ``GeomAPI_PointsToBSpline`` (what build123d's
   ``Edge.make_spline_approx`` and FreeCAD's ``BSplineCurve.approximate`` call)
   given our fit's maximum point-to-curve distance as ``Tol3D``.  OCC runs in a
   subprocess with a time limit.
4. Smoothing a ``2**10 + 3``-pole curve to level ``L`` with C0 ends, beside
   what a user would do without this project: dense samples of the curve and
   :func:`scipy.interpolate.make_lsq_spline` on the coarse knots.

All test data are made here with fixed seeds.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import scipy
from scipy.interpolate import BSpline, make_lsq_spline

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
for p in (str(ROOT), str(HERE)):
    if p not in sys.path:
        sys.path.insert(0, p)

from _timing import fmt_ratio, fmt_time, median_time, print_table, time_once  # noqa: E402

from sketchwb_core import filterbank as fb  # noqa: E402
from sketchwb_core.bspline import BSplineCurve, uniform_knots  # noqa: E402
from sketchwb_core.distance_estimate import estimate_parametric_distance, estimate_point_distances  # noqa: E402
from sketchwb_core.fitting import fit_stroke  # noqa: E402
from sketchwb_core.multires import Multiresolution  # noqa: E402

#: Section titles; tests/test_benchmarks_run.py checks that each is printed.
TITLES = {
    "decomp": "1. Decomposition + reconstruction (all levels)",
    "slider": "2. Slider step: 2^10 + 3 poles, C1 ends, 1000 display points",
    "fit": "3. Fitting noisy points: fit_stroke vs OCC GeomAPI_PointsToBSpline",
    "smooth": "4. Smoothing 2^10 + 3 poles to level L, C0 ends: multires vs scipy make_lsq_spline",
}

SEED = 2009
#: Standard deviation of the pen noise (mm) on a plane curve about 130 mm long.
NOISE_SIGMA = 0.1
SLIDER_LEVEL = 10
DISPLAY_POINTS = 1000
#: Dense samples per span of the fine curve for the "user way" of smoothing.
USER_SAMPLES_PER_SPAN = 20
#: make_lsq_spline weight of the two end samples (it minimises sum (w_i r_i)^2).
USER_END_WEIGHT = 1e4


# ------------------------------------------------------------------ test data
def random_walk_curve(j: int, seed: int = SEED) -> BSplineCurve:
    """A level-``j`` cubic (``2**j + 3`` poles) with random-walk poles."""
    rng = np.random.default_rng(seed + j)
    P = np.cumsum(rng.normal(size=(fb.n_poles_of_level(j), 2)), axis=0)
    return BSplineCurve.construct_fast(3, uniform_knots(2**j), P)


def noisy_points(n: int, seed: int = SEED, sigma: float = NOISE_SIGMA) -> np.ndarray:
    """``n`` samples of a smooth plane curve (mm) plus Gaussian noise of std ``sigma``."""
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 1.0, n)
    X = np.column_stack(
        [100 * s + 8 * np.sin(6 * np.pi * s), 30 * np.sin(2 * np.pi * s) + 10 * np.cos(5 * np.pi * s)]
    )
    return X + rng.normal(scale=sigma, size=X.shape)


def noisy_level_curve(j: int) -> BSplineCurve:
    """A realistic level-``j`` curve: the fit of ``8 * 2**j`` noisy pen samples."""
    return fit_stroke(noisy_points(8 * 2**j, seed=SEED + 1), level=j).curve


# -------------------------------------------------------------- cache control
def _fb_caches():
    return [f for f in vars(fb).values() if callable(getattr(f, "cache_clear", None))]


def clear_filterbank_caches(keep_reference: bool = True) -> None:
    """Empty the per-level matrix caches of sketchwb_core.filterbank (lru_cache'd functions).

    With ``keep_reference`` the one-off reference-level computation stays cached.
    """
    for f in _fb_caches():
        if keep_reference and getattr(f, "__name__", "") == "_reference":
            continue
        f.cache_clear()


# ---------------------------------------------------------- 1. decomposition
def _cold_runs(crv: BSplineCurve) -> tuple[float, float, np.ndarray]:
    """First analysis + synthesis: every level matrix new, then only the assembled ones new."""
    clear_filterbank_caches(keep_reference=True)
    t_a, mr = time_once(lambda: Multiresolution.from_curve(crv))
    t_s, rec = time_once(mr.reconstruct)
    clear_filterbank_caches(keep_reference=True)
    Multiresolution.from_curve(random_walk_curve(fb.REFERENCE_LEVEL)).reconstruct()
    t_a1, mr1 = time_once(lambda: Multiresolution.from_curve(crv))
    t_s1, _ = time_once(mr1.reconstruct)
    return t_a + t_s, t_a1 + t_s1, rec


def bench_decomposition(levels: list[int], budget: float, min_runs: int) -> None:
    clear_filterbank_caches(keep_reference=False)
    t_ref, _ = time_once(lambda: fb.gram_matrix(fb.REFERENCE_LEVEL + 1))
    rows = []
    per_pole: dict[int, float] = {}
    best_per_pole: dict[int, float] = {}
    for j in levels:
        crv = random_walk_curve(j)
        m = crv.n_poles
        cold_all, cold_assembled, rec = _cold_runs(crv)
        err = float(np.abs(rec - crv.poles).max() / np.abs(crv.poles).max())
        mr = Multiresolution.from_curve(crv)
        ta = median_time(lambda: Multiresolution.from_curve(crv), budget=budget, min_runs=min_runs)
        ts = median_time(mr.reconstruct, budget=budget, min_runs=min_runs)
        warm = ta.median + ts.median
        per_pole[j] = warm / m
        best_per_pole[j] = (ta.minimum + ts.minimum) / m
        rows.append(
            [
                f"2^{j}+3",
                m,
                fmt_time(cold_all),
                fmt_time(cold_assembled),
                fmt_time(ta.median),
                fmt_time(ts.median),
                fmt_time(warm),
                fmt_time(ta.minimum + ts.minimum),
                f"{per_pole[j] * 1e9:.0f}",
                ta.runs,
                f"{err:.1e}",
            ]
        )
    lo, hi = min(levels), max(levels)
    ref = fb.REFERENCE_LEVEL
    notes = [
        f"cold = first analysis + synthesis with no level matrix built yet; cold >L{ref} = the same with "
        f"the directly computed levels 1..{ref} cached (only the assembled ones new).",
        f"The one-off set-up of the reference level {ref} ({fmt_time(t_ref)}) is excluded from both.",
        "warm = medians over 'runs' repeats with the matrices cached; best = sum of the minima; "
        "ns/pole from the medians.",
        "rel. error = max|reconstructed - input| / max|input| (the round trip is exact up to rounding).",
        f"time per pole, 2^{hi}+3 / 2^{lo}+3 poles: {fmt_ratio(per_pole[hi] / per_pole[lo])} "
        f"(best: {fmt_ratio(best_per_pole[hi] / best_per_pole[lo])}); linear time means near 1, "
        "below 1 = a fixed cost per level dominates the small curves.",
    ]
    mid = min((j for j in levels if j >= 14), default=None)
    if mid is not None and mid != hi:
        notes.append(
            f"time per pole, 2^{hi}+3 / 2^{mid}+3 poles: {fmt_ratio(per_pole[hi] / per_pole[mid])} "
            f"(best: {fmt_ratio(best_per_pole[hi] / best_per_pole[mid])})"
        )
    headers = ["poles", "m", "cold", f"cold >L{ref}", "analysis", "synthesis", "warm total", "best",
               "ns/pole", "runs", "rel. error"]
    print_table(TITLES["decomp"], headers, rows, notes)


# ----------------------------------------------------------------- 2. slider
def _sweep_median(fn, levels: np.ndarray, passes: int) -> tuple[float, int]:
    """Median time of ``fn(L)`` over every ``L`` of ``levels``, ``passes`` times."""
    ts = []
    for _ in range(passes):
        for L in levels:
            dt, _ = time_once(lambda: fn(L))
            ts.append(dt)
    return float(np.median(ts)), len(ts)


def _vs_target(t: float, target: float = 1e-3) -> str:
    """How many times faster than ``target`` (below 1: slower)."""
    x = target / t
    return f"{x:.0f}x" if x >= 10 else f"{x:.2g}x"


def _fresh(mr: Multiresolution) -> Multiresolution:
    """The same decomposition with an empty cache of constrained poles."""
    return Multiresolution(mr.finest, mr.lowest, mr.levels, mr.details, mr.domain)


def bench_slider(sweep: int, passes: int) -> None:
    crv = noisy_level_curve(SLIDER_LEVEL)
    mr = Multiresolution.from_curve(crv)
    cont = "C1"
    u = np.linspace(0.0, 1.0, DISPLAY_POINTS)
    # a slider drag from level 1 to the finest, in small steps
    Ls = 1.0 + (mr.finest - 1.0) * (np.arange(sweep) + 0.5) / sweep
    rows = []

    def row(label, fn, n_passes, ref=None):
        t, n = _sweep_median(fn, Ls, n_passes)
        diff = "-" if ref is None else f"{max(float(np.abs(fn(L) - ref(L)).max()) for L in Ls):.1e}"
        rows.append([label, fmt_time(t), n, _vs_target(t), diff])
        return t

    def api(L):
        return mr.curve(L, cont)(u)

    for L in Ls:  # visit every level once (constrained poles cached)
        api(L)
    t_api = row("API mr.curve(L, 'C1')(u), levels visited", api, passes)
    row("API, first visit (C1 poles of 2 levels solved)", lambda L: _fresh(mr).curve(L, cont)(u), 1)

    def all_design_matrices():
        return {
            k: BSpline.design_matrix(u, uniform_knots(2**k), 3).tocsr()
            for k in range(mr.lowest, mr.finest + 1)
        }

    t_design, design = time_once(all_design_matrices)

    def fast(L):
        k, P = mr.fractional_poles(L, cont)
        return design[k] @ P

    row("fractional_poles + precomputed design @ poles", fast, passes, api)

    # breakdown of the API path
    t_frac, _ = _sweep_median(lambda L: mr.fractional_poles(L, cont), Ls, passes)
    t_curve, _ = _sweep_median(lambda L: mr.curve(L, cont), Ls, passes)

    extra = "sketchwb_core.slider.LevelSlider: not present"
    if importlib.util.find_spec("sketchwb_core.slider") is not None:
        from sketchwb_core.slider import LevelSlider

        sl = LevelSlider(mr, DISPLAY_POINTS, cont)
        for L in Ls:
            sl.points(L)
        row("sketchwb_core.slider.LevelSlider.points(L), levels visited", sl.points, passes, api)
        row(
            "LevelSlider, first visit (C1 poles of 2 levels solved)",
            lambda L: LevelSlider(_fresh(mr), DISPLAY_POINTS, cont).points(L),
            1,
        )
        extra = "LevelSlider evaluates both integer levels on a first visit, then blends display points."
    notes = [
        f"levels L: {Ls.size} values from {Ls[0]:.3f} to {Ls[-1]:.3f}; medians over all steps; "
        "'vs 1 ms' = how many times faster than the 1 ms target.",
        f"API breakdown: fractional_poles {fmt_time(t_frac)}, + knots and curve object "
        f"{fmt_time(t_curve - t_frac)}, + evaluation at {DISPLAY_POINTS} points {fmt_time(t_api - t_curve)}.",
        f"precomputing the {len(design)} design matrices ({DISPLAY_POINTS} x m_k, sparse): "
        f"{fmt_time(t_design)}, once.",
        "first visit: each step on a fresh Multiresolution sharing the decomposition (empty cache of "
        "constrained poles), as when the slider first reaches a level.",
        "max diff = largest coordinate difference from the API's points over all steps.",
        extra,
    ]
    print_table(TITLES["slider"], ["path", "median", "steps", "vs 1 ms", "max diff"], rows, notes)


# ---------------------------------------------------------------- 3. fitting
def _occ_worker(argv: list[str]) -> int:
    """Subprocess side: fit points from a .npy file with GeomAPI_PointsToBSpline."""
    src, dst, tol, deg_min, deg_max = argv[0], argv[1], float(argv[2]), int(argv[3]), int(argv[4])
    from OCP.GeomAbs import GeomAbs_C2
    from OCP.GeomAPI import GeomAPI_PointsToBSpline
    from OCP.gp import gp_Pnt
    from OCP.TColgp import TColgp_Array1OfPnt

    X = np.load(src)
    arr = TColgp_Array1OfPnt(1, X.shape[0])
    for i, p in enumerate(X, 1):
        arr.SetValue(i, gp_Pnt(float(p[0]), float(p[1]), float(p[2]) if p.size > 2 else 0.0))
    dt, fit = time_once(lambda: GeomAPI_PointsToBSpline(arr, deg_min, deg_max, GeomAbs_C2, tol))
    out: dict = {"seconds": dt, "done": bool(fit.IsDone())}
    if out["done"]:
        c = fit.Curve()
        out.update(
            degree=c.Degree(),
            poles=[[c.Pole(i).X(), c.Pole(i).Y(), c.Pole(i).Z()] for i in range(1, c.NbPoles() + 1)],
            knots=[c.Knot(i) for i in range(1, c.NbKnots() + 1)],
            mults=[c.Multiplicity(i) for i in range(1, c.NbKnots() + 1)],
        )
    Path(dst).write_text(json.dumps(out))
    return 0


def run_occ(X: np.ndarray, tol: float, timeout: float, deg_min: int, deg_max: int) -> dict:
    """GeomAPI_PointsToBSpline in a subprocess killed after ``timeout`` seconds.

    Returns ``{"status": "ok" | "timeout" | "not done" | "error: ..."}``, with
    ``seconds``, ``degree`` and ``curve`` (a :class:`BSplineCurve`) when ok.
    """
    with tempfile.TemporaryDirectory() as td:
        src, dst = os.path.join(td, "pts.npy"), os.path.join(td, "out.json")
        np.save(src, X)
        script = str(Path(__file__).resolve())
        cmd = [sys.executable, script, "--occ-worker", src, dst, repr(tol), str(deg_min), str(deg_max)]
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:  # subprocess.run has killed the child
            return {"status": "timeout"}
        if proc.returncode != 0 or not os.path.exists(dst):
            tail = (proc.stderr or proc.stdout).strip().splitlines()[-1:] or ["no output"]
            return {"status": f"error: {tail[0][:60]}"}
        out = json.loads(Path(dst).read_text())
    if not out["done"]:
        out["status"] = "not done"
        return out
    out["status"] = "ok"
    full = np.repeat(np.array(out["knots"]), np.array(out["mults"]))
    out["curve"] = BSplineCurve(out["degree"], full, np.array(out["poles"])[:, : X.shape[1]])
    return out


def _occ_columns(X: np.ndarray, tol: float, t_ours: float, timeout: float, deg: tuple[int, int]):
    """The OCC cells of one row, and whether it timed out."""
    occ = run_occ(X, tol, timeout, *deg)
    if occ["status"] == "ok":
        d_occ = float(estimate_point_distances(X, occ["curve"]).max())
        cells = [
            fmt_time(occ["seconds"]),
            f"{occ['curve'].n_poles} (deg {occ['degree']})",
            f"{d_occ:.3f}",
            f"{occ['seconds'] / t_ours:.0f}",
        ]
        return cells, False
    if occ["status"] == "timeout":
        return [f">{timeout:.0f} s", "-", "-", f">{timeout / t_ours:.0f}"], True
    return [occ["status"], "-", "-", "-"], False


def bench_fitting(
    sizes: list[int], timeout: float, occ_all: bool, deg: tuple[int, int], budget: float
) -> None:
    have_occ = importlib.util.find_spec("OCP") is not None
    rows = []
    timed_out_at: int | None = None
    for N in sizes:
        X = noisy_points(N)
        t = median_time(lambda: fit_stroke(X), min_runs=3, budget=budget)
        fit = fit_stroke(X)
        d_ours = float(estimate_point_distances(X, fit.curve).max())
        row = [
            N,
            f"{fit.curve.n_poles} (L{fit.level})",
            fmt_time(t.median),
            f"{d_ours:.3f}",
            f"{fit.max_residual:.3f}",
        ]
        if not have_occ:
            row += ["OCP missing", "-", "-", "-"]
        elif timed_out_at is not None:
            row += [f"not run (>{timeout:.0f} s at N={timed_out_at})", "-", "-", "-"]
        else:
            cells, timed_out = _occ_columns(X, d_ours, t.median, timeout, deg)
            row += cells
            if timed_out and not occ_all:
                timed_out_at = N
        rows.append(row)
    notes = [
        f"points: a plane curve about 130 mm long plus Gaussian noise, sigma = {NOISE_SIGMA} mm, "
        f"seed {SEED}.",
        "ours: fit_stroke(points) at its default level (2^j <= N/4), median of repeats; max dist = largest "
        "point-to-curve distance (dense polyline projection, sketchwb_core.distance_estimate).",
        "max resid = our largest residual at the fit's own (chord-length) parameters.",
        f"OCC: GeomAPI_PointsToBSpline(points, DegMin={deg[0]}, DegMax={deg[1]}, GeomAbs_C2, "
        "Tol3D = our max dist), one run in a subprocess (time of that call only); its max dist measured "
        "here the same way.",
        "ratio = OCC time / our time.",
    ]
    headers = ["N", "our poles", "our time", "max dist", "max resid", "OCC time", "OCC poles",
               "OCC max dist", "ratio"]
    print_table(TITLES["fit"], headers, rows, notes)


# -------------------------------------------------------------- 4. smoothing
def user_way(curve: BSplineCurve, level: int) -> BSplineCurve:
    """Smoothing without this project: dense samples + make_lsq_spline on the coarse knots.

    The end samples get weight :data:`USER_END_WEIGHT` so that the ends are
    (nearly) kept, as the C0 condition asks.
    """
    spans = np.unique(curve.knots).size - 1
    x = np.linspace(0.0, 1.0, USER_SAMPLES_PER_SPAN * spans + 1)
    y = curve(x)
    w = np.ones_like(x)
    w[0] = w[-1] = USER_END_WEIGHT
    t = uniform_knots(2**level)
    spl = make_lsq_spline(x, y, t, k=3, w=w)
    return BSplineCurve.construct_fast(3, t, spl.c)


def bench_smoothing(levels: list[int], budget: float) -> None:
    crv = noisy_level_curve(SLIDER_LEVEL)
    diag = float(np.linalg.norm(np.ptp(crv.poles, axis=0)))
    mr = Multiresolution.from_curve(crv)
    rows = []
    for L in levels:
        t_ours = median_time(lambda: Multiresolution.from_curve(crv).poles(L, "C0"), budget=budget)
        t_lvl = median_time(lambda: _fresh(mr).poles(L, "C0"), budget=budget)
        t_user = median_time(lambda: user_way(crv, L), budget=budget)
        ours = BSplineCurve.construct_fast(3, uniform_knots(2**L), mr.poles(L, "C0"))
        theirs = user_way(crv, L)
        diff = estimate_parametric_distance(ours, theirs)
        end_err = float(np.abs(theirs.poles[[0, -1]] - crv.poles[[0, -1]]).max())
        rows.append(
            [
                L,
                fb.n_poles_of_level(L),
                fmt_time(t_ours.median),
                fmt_time(t_lvl.median),
                fmt_time(t_user.median),
                f"{t_user.median / t_ours.median:.1f}",
                f"{diff:.2e}",
                f"{diff / diag:.1e}",
                f"{end_err:.1e}",
            ]
        )
    notes = [
        f"curve: fit of {8 * 2**SLIDER_LEVEL} noisy points at level {SLIDER_LEVEL}; "
        f"bbox diagonal {diag:.1f} mm.",
        "multires = Multiresolution.from_curve(c).poles(L, 'C0') (decompose + constrained L2 "
        "projection); level only = the same with the decomposition already done (the slider case).",
        f"scipy user = {USER_SAMPLES_PER_SPAN} samples per fine span + make_lsq_spline on the level-L "
        f"knots, end samples weighted {USER_END_WEIGHT:g}; ratio = scipy time / multires time.",
        "max diff = largest distance between the two results at equal parameters (continuous vs "
        "discrete least squares); end err = scipy result's end-point error.",
    ]
    headers = ["L", "poles", "multires", "level only", "scipy user", "ratio", "max diff (mm)",
               "rel. diff", "end err"]
    print_table(TITLES["smooth"], headers, rows, notes)


# -------------------------------------------------------------------- main
def _ocp_label() -> str:
    if importlib.util.find_spec("OCP") is None:
        return "missing"
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("cadquery-ocp")
    except PackageNotFoundError:
        return "present"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--occ-worker":
        return _occ_worker(argv[1:])
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small sizes only: a smoke run well under 30 s")
    ap.add_argument("--occ-timeout", type=float, default=None,
                    help="seconds per OCC fit (default 120; 20 with --quick)")
    ap.add_argument("--occ-all", action="store_true", help="run OCC at every size even after a timeout")
    ap.add_argument("--occ-degmin", type=int, default=3, help="DegMin of GeomAPI_PointsToBSpline (3)")
    ap.add_argument("--occ-degmax", type=int, default=8, help="DegMax (8, as FreeCAD's approximate)")
    args = ap.parse_args(argv)
    quick = args.quick
    timeout = args.occ_timeout if args.occ_timeout is not None else (20.0 if quick else 120.0)
    print(
        f"sketchwb multiresolution benchmark ({'quick' if quick else 'full'}): "
        f"python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
        f"OCP {_ocp_label()}, {os.cpu_count()} CPUs"
    )
    bench_decomposition(
        list(range(8, 13)) if quick else list(range(8, 19)),
        budget=0.1 if quick else 0.5,
        min_runs=5 if quick else 11,
    )
    bench_slider(sweep=60 if quick else 400, passes=1 if quick else 3)
    bench_fitting(
        [300] if quick else [1000, 10_000, 100_000],
        timeout,
        args.occ_all,
        (args.occ_degmin, args.occ_degmax),
        budget=0.1 if quick else 1.0,
    )
    bench_smoothing([5] if quick else [3, 5, 7, 9], budget=0.1 if quick else 0.5)
    return 0


if __name__ == "__main__":
    sys.exit(main())
