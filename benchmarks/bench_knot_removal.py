"""Benchmark of tolerance-driven knot removal: time against size, poles against OpenCASCADE.

Run from the checkout::

    .venv/bin/python benchmarks/bench_knot_removal.py            # 50 ... 10^4 poles, a few minutes
    .venv/bin/python benchmarks/bench_knot_removal.py --quick    # 50 ... 2000 poles, the soapbox car only

1. Time of ``remove_knots(curve, tol=...)`` (the default ``auto`` method, and
   ``standard``) against the number of poles, on two kinds of curve:

   * *stroke*: noisy samples of a pen-like plane curve (``sigma = 0.05`` on a
     drawing about 140 units wide), least-squares fitted by a cubic with ``n``
     poles on equal spans, reduced at ``tol = 0.2`` (four sigma);
   * *smooth*: a smooth cubic of 12 poles with knots inserted up to ``n``
     poles and the poles moved by ``1e-5`` of its size (every knot nearly
     redundant), reduced at ``tol = 1e-3`` of its size.

   Each line gives the median time of a few runs (the runs are listed), the
   poles kept, the certified deviation over the tolerance, and at the bottom
   the least-squares slope of ``log(time)`` against ``log(poles)`` over the
   sizes (1 is linear work).
2. The poles kept by the project (``auto``) against
   ``Geom_BSplineCurve::RemoveKnot`` applied greedily at the same tolerance on
   the shared STEP files (``../shared/data/cad``), with the helpers of
   ``report_knot_removal.py``: totals per file and the ratio (target: at
   most 0.6 on the soapbox car).  Skipped, with a message, without the data
   or without OCP.

Prints tables; asserts nothing.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.interpolate import make_lsq_spline

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))
from _timing import fmt_time, print_table, time_once  # noqa: E402

from sketchwb_core.bspline import BSplineCurve  # noqa: E402
from sketchwb_core.knot_insertion import insert_knot  # noqa: E402
from sketchwb_core.knot_removal import remove_knots  # noqa: E402

SIZES = (50, 100, 200, 500, 1000, 2000, 5000, 10000)
QUICK_SIZES = (50, 100, 200, 500, 1000, 2000)


def stroke_curve(n: int, seed: int = 0) -> tuple[BSplineCurve, float]:
    """A noisy pen-like stroke fitted with ``n`` poles, and its tolerance."""
    rng = np.random.default_rng(seed)
    m = 6 * n + 50
    s = np.linspace(0.0, 1.0, m)
    X = np.c_[100 * s + 20 * np.sin(7 * s), 40 * np.sin(5 * s) + 10 * np.cos(13 * s)]
    X = X + rng.normal(0.0, 0.05, X.shape)
    p = 3
    t = np.r_[[0.0] * p, np.linspace(0.0, 1.0, n - p + 1), [1.0] * p]
    spl = make_lsq_spline(s, X, t, k=p)
    return BSplineCurve(p, t, spl.c), 0.2


def smooth_curve(n: int, seed: int = 0) -> tuple[BSplineCurve, float]:
    """A smooth 12-pole cubic refined to ``n`` poles, slightly perturbed, and its tolerance."""
    rng = np.random.default_rng(seed)
    base = BSplineCurve(3, np.r_[[0.0] * 4, np.linspace(0, 1, 10)[1:-1], [1.0] * 4],
                        np.c_[np.linspace(0, 10, 12), 3 * np.sin(np.linspace(0, 6, 12)), np.cos(np.linspace(0, 4, 12))])
    new = np.sort(rng.uniform(0.0, 1.0, n - base.n_poles))
    t = np.sort(np.r_[base.knots, new])
    # refine in one go: the L2 projection of base on the finer knots is exact (base lies in that space)
    from sketchwb_core.refit import lsq_refit

    fine = lsq_refit(base, t)
    size = float(np.linalg.norm(np.ptp(fine.poles, axis=0)))
    P = fine.poles + 1e-5 * size * rng.normal(size=fine.poles.shape)
    return BSplineCurve(3, t, P), 1e-3 * size


KINDS = {"stroke": stroke_curve, "smooth": smooth_curve}


def runs_for(n: int, quick: bool) -> int:
    if n <= 200:
        return 5
    if n <= 2000:
        return 3
    return 1 if quick else 2


def time_removal(curve: BSplineCurve, tol: float, method: str, runs: int):
    times, res = [], None
    for _ in range(runs):
        dt, res = time_once(lambda: remove_knots(curve, tol=tol, method=method))
        times.append(dt)
    return float(np.median(times)), res


def slope(ns, ts) -> float:
    x, y = np.log(np.asarray(ns, float)), np.log(np.asarray(ts, float))
    return float(np.polyfit(x, y, 1)[0])


def scaling(quick: bool, methods: tuple[str, ...]) -> None:
    sizes = QUICK_SIZES if quick else SIZES
    for kind, make in KINDS.items():
        rows, per_method = [], {m: ([], []) for m in methods}
        for n in sizes:
            c, tol = make(n)
            row = [n]
            for m in methods:
                if m == "standard" and n > (2000 if quick else 10000):
                    row += ["-", "-", "-"]
                    continue
                runs = runs_for(n, quick)
                t, res = time_removal(c, tol, m, runs)
                per_method[m][0].append(n)
                per_method[m][1].append(t)
                row += [f"{fmt_time(t)} x{runs}", res.poles_after, f"{res.max_deviation / tol:.3f}"]
            rows.append(row)
            print(f"  ({kind} {n} poles done)", file=sys.stderr, flush=True)
        headers = ["poles"]
        for m in methods:
            headers += [f"{m} time", f"{m} kept", "dev/tol"]
        notes = [f"log-log slope of the time, {m}: {slope(*per_method[m]):.2f} "
                 f"({per_method[m][0][0]} ... {per_method[m][0][-1]} poles)" for m in methods if per_method[m][0]]
        notes.append("time: median of the runs (xN); kept: poles after; dev/tol: certified two-sided deviation / tol")
        print_table(f"Tolerance removal, {kind} curves ({make.__doc__.strip().splitlines()[0]})", headers, rows, notes)


def occ_comparison(data: Path, quick: bool) -> None:
    try:
        import OCP  # noqa: F401
    except ImportError:
        print("\nOpenCASCADE comparison skipped: OCP (cadquery-ocp) is not installed")
        return
    cad = data / "cad"
    if not cad.is_dir():
        print(f"\nOpenCASCADE comparison skipped: {cad} is absent (give --data DIR, the folder holding cad/)")
        return
    import report_knot_removal as report

    rows = []
    files = report.FILES[:1] if quick else report.FILES
    for name, label in files:
        path = cad / name
        if not path.exists():
            print(f"  ({name} missing, skipped)")
            continue
        shape = report.read_shape(path)
        tol = report.REL_TOL * report.diagonal(shape)
        occ, _ = report.bspline_edges(shape)
        tot = {"poles": 0, "ours": 0, "occ": 0, "t_ours": 0.0, "t_occ": 0.0, "worst": 0.0}
        for oc in occ:
            c = report.to_core(oc)
            t0 = time.perf_counter()
            res = remove_knots(c, tol=tol, method="auto")
            t1 = time.perf_counter()
            g = report.occ_greedy(oc, tol)
            t2 = time.perf_counter()
            tot["poles"] += c.n_poles
            tot["ours"] += res.poles_after
            tot["occ"] += g.NbPoles()
            tot["t_ours"] += t1 - t0
            tot["t_occ"] += t2 - t1
            tot["worst"] = max(tot["worst"], res.max_deviation / tol)
        ratio = tot["ours"] / tot["occ"] if tot["occ"] else float("nan")
        rows.append([label, len(occ), f"{tol:.3g}", tot["poles"], tot["ours"], tot["occ"], f"{ratio:.3f}",
                     f"{tot['worst']:.3f}", fmt_time(tot["t_ours"]), fmt_time(tot["t_occ"])])
    print_table("Poles kept against OpenCASCADE's greedy RemoveKnot (tol = 1e-4 x bounding-box diagonal)",
                ["file", "edges", "tol", "poles", "auto", "OCC", "auto/OCC", "worst dev/tol", "time auto",
                 "time OCC"], rows,
                [f"target on the soapbox car: auto/OCC <= {report.SOAPBOX_TARGET}",
                 "non-rational B-spline edges; deviation certified (two-sided, against the original edge)"])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="sizes up to 2000 poles, the soapbox car only (~1 min)")
    ap.add_argument("--data", type=Path, default=HERE.parent.parent / "shared" / "data",
                    help="the shared data folder (default: ../shared/data beside the checkout)")
    ap.add_argument("--no-occ", action="store_true", help="skip the OpenCASCADE comparison")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", RuntimeWarning)
    scaling(args.quick, ("auto", "standard"))
    if not args.no_occ:
        occ_comparison(args.data, args.quick)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
