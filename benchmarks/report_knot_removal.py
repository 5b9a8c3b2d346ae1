"""Knot removal on real CAD curves, beside OpenCASCADE, and the thesis's one-knot table.

Run from the checkout::

    .venv/bin/python benchmarks/report_knot_removal.py            # every edge of every file
    .venv/bin/python benchmarks/report_knot_removal.py --quick    # under about a minute
    .venv/bin/python benchmarks/report_knot_removal.py --data DIR --json OUT.json

1. For every non-rational B-spline edge of the STEP/IGES files in ``DATA/cad``
   (the soapbox car body, the screw, the two machined parts, the hammer), at a
   tolerance of ``1e-4`` of the file's bounding-box diagonal: the poles kept and
   the true deviation (:func:`sketchwb_core.distance_certified.certified_deviation`, the two-sided
   distance to the original curve) of

   (a) the project's reduction, :func:`sketchwb_core.knot_removal.remove_knots` with ``auto``;
   (b) OpenCASCADE's ``Geom_BSplineCurve.RemoveKnot`` applied greedily with the
       same tolerance (one copy of any interior knot at a time, until no knot
       can be removed; each call checks its own step only, so the deviations
       of successive steps may add up);
   (c) standard (Tiller) removal alone, ``remove_knots(method="standard")``.

   Totals per file, the worst deviation as a fraction of the tolerance, and
   the ratio (a)/(b) of the poles kept on the soapbox car (target: <= 0.6).
   Each curve is the edge's whole underlying B-spline (periodic ones made
   non-periodic and clamped), the same curve for the three methods.
2. Thesis table 3.6 (its numbers are lost in the text): random cubic plane
   curves with 6 and 9 interior knots, one knot removed, the best knot for
   each method; the error is the infinity norm of the distance between the
   curves (two-sided, true), and the parametric one beside it.  Standard vs
   least-squares refit vs the project's optimal method vs the thesis's
   optimal removal exactly as printed (double integration of the optimal
   ``C''``, ``remove_knot_optimal(poles="integrate")``).

The curves are read with OCP directly (STEPControl_Reader / IGESControl_Reader,
TopExp, BRep_Tool.Curve_s) and converted by the small helper below.  Prints
tables; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from sketchwb_core.bspline import BSplineCurve  # noqa: E402
from sketchwb_core.distance_certified import certified_deviation  # noqa: E402
from sketchwb_core.knot_removal import remove_knot, remove_knots  # noqa: E402
from sketchwb_core.optimal_knots import remove_knot_optimal  # noqa: E402

FILES = [
    ("ec_soapbox-A.stp", "soapbox car body"),
    ("screw.step", "screw"),
    ("t4mec.stp", "machined part (t4mec)"),
    ("trj4_k1_geo-tu-214.stp", "machined part (trj4)"),
    ("hammer.iges", "hammer"),
]
REL_TOL = 1e-4
SOAPBOX_TARGET = 0.6


# ------------------------------------------------------------------ OCC side
def read_shape(path: Path):
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.IGESControl import IGESControl_Reader
    from OCP.STEPControl import STEPControl_Reader

    reader = IGESControl_Reader() if path.suffix.lower() in (".igs", ".iges") else STEPControl_Reader()
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise RuntimeError(f"{path}: could not be read")
    reader.TransferRoots()
    return reader.OneShape()


def bspline_edges(shape):
    """The non-rational B-spline curves of the shape's distinct edges, as OCC curves."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_BSplineCurve, Geom_TrimmedCurve
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp
    from OCP.TopoDS import TopoDS
    from OCP.TopTools import TopTools_IndexedMapOfShape

    emap = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_EDGE, emap)
    out, rational = [], 0
    for i in range(1, emap.Extent() + 1):
        crv = BRep_Tool.Curve_s(TopoDS.Edge_s(emap.FindKey(i)), 0.0, 0.0)
        if crv is None:
            continue
        if isinstance(crv, Geom_TrimmedCurve):
            crv = crv.BasisCurve()
        if not isinstance(crv, Geom_BSplineCurve):
            continue
        if crv.IsRational():
            rational += 1
            continue
        c = crv.Copy()
        if c.IsPeriodic():
            c.SetNotPeriodic()
        p = c.Degree()
        if c.Multiplicity(1) != p + 1 or c.Multiplicity(c.NbKnots()) != p + 1:
            c.Segment(c.FirstParameter(), c.LastParameter())  # clamp the ends
        out.append(c)
    return out, rational


def diagonal(shape) -> float:
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box)
    x0, y0, z0, x1, y1, z1 = box.Get()
    return float(np.linalg.norm([x1 - x0, y1 - y0, z1 - z0]))


def to_core(c) -> BSplineCurve:
    """Geom_BSplineCurve (1-based, distinct knots + multiplicities) -> BSplineCurve."""
    n, nk = c.NbPoles(), c.NbKnots()
    poles = [(c.Pole(i).X(), c.Pole(i).Y(), c.Pole(i).Z()) for i in range(1, n + 1)]
    knots = np.repeat([c.Knot(i) for i in range(1, nk + 1)], [c.Multiplicity(i) for i in range(1, nk + 1)])
    return BSplineCurve(c.Degree(), knots, poles)


def occ_greedy(c, tol: float):
    """RemoveKnot greedily: one copy of any interior knot at a time, until none goes."""
    from OCP.Standard import Standard_Failure

    g = c.Copy()
    changed = True
    while changed:
        changed = False
        for i in range(2, g.NbKnots()):
            m = g.Multiplicity(i)
            try:
                ok = g.RemoveKnot(i, m - 1, tol)
            except Standard_Failure:
                ok = False
            if ok:
                changed = True
                break
    return g


# ------------------------------------------------------------------ report
def table(title, headers, rows, notes=()):
    cells = [[str(h) for h in headers]] + [[str(x) for x in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(headers))]
    print()
    print(title)
    print("=" * len(title))
    for k, r in enumerate(cells):
        print("  ".join(x.rjust(w) for x, w in zip(r, widths)).rstrip())
        if k == 0:
            print("  ".join("-" * w for w in widths))
    for n in notes:
        print(f"  {n}")


def run_file(path: Path, max_edges: int | None):
    shape = read_shape(path)
    diag = diagonal(shape)
    tol = REL_TOL * diag
    occ_curves, n_rational = bspline_edges(shape)
    if max_edges is not None:
        occ_curves = occ_curves[:max_edges]
    rows = []
    times = {"a": 0.0, "b": 0.0, "c": 0.0}
    for oc in occ_curves:
        c = to_core(oc)
        t0 = time.perf_counter()
        ra = remove_knots(c, tol=tol, method="auto")
        t1 = time.perf_counter()
        g = occ_greedy(oc, tol)
        t2 = time.perf_counter()
        rc = remove_knots(c, tol=tol, method="standard")
        t3 = time.perf_counter()
        cb = to_core(g)
        db = certified_deviation(c, cb).value if cb.n_poles < c.n_poles else 0.0
        times["a"] += t1 - t0
        times["b"] += t2 - t1
        times["c"] += t3 - t2
        rows.append({
            "degree": c.degree, "poles": c.n_poles,
            "a": ra.poles_after, "a_dev": ra.max_deviation, "a_method": ra.method,
            "b": cb.n_poles, "b_dev": db,
            "c": rc.poles_after, "c_dev": rc.max_deviation,
        })
    return {"file": path.name, "diag": diag, "tol": tol, "edges": len(rows), "rational_skipped": n_rational,
            "rows": rows, "times": times}


def file_totals(res):
    rows, tol = res["rows"], res["tol"]
    tot = {k: sum(r[k] for r in rows) for k in ("poles", "a", "b", "c")}
    worst = {k: max([r[k + "_dev"] / tol for r in rows], default=0.0) for k in ("a", "b", "c")}
    over = {k: sum(1 for r in rows if r[k + "_dev"] > tol) for k in ("a", "b", "c")}
    methods: dict[str, int] = {}
    for r in rows:
        methods[r["a_method"]] = methods.get(r["a_method"], 0) + 1
    return tot, worst, over, methods


def random_cubic(n_inner: int, rng) -> BSplineCurve:
    t = np.r_[[0.0] * 4, np.sort(rng.uniform(0, 1, n_inner)), [1.0] * 4]
    return BSplineCurve(3, t, rng.uniform(0, 1, (n_inner + 4, 2)))


def thesis_removal(c: BSplineCurve, u: float):
    """The thesis's optimal removal as printed (2.6): its knots, double integration."""
    d = remove_knot_optimal(c, u, poles="integrate")
    if d is None:
        raise ValueError("not applicable")
    dv = certified_deviation(c, d)
    return dv.hausdorff.value, dv.parametric.value


def one_knot_table(n_curves: int, seed: int = 2009):
    methods = ["standard", "lsq", "optimal", "thesis"]
    rng = np.random.default_rng(seed)
    out = {}
    for n_inner in (6, 9):
        errs = {m: [] for m in methods}
        pars = {m: [] for m in methods}
        tm = {m: 0.0 for m in methods}
        for _ in range(n_curves):
            c = random_cubic(n_inner, rng)
            for m in methods:
                best, bpar = np.inf, np.inf
                t0 = time.perf_counter()
                for u in np.unique(c.knots[4:-4]):
                    try:
                        with warnings.catch_warnings():
                            warnings.simplefilter("ignore")
                            if m == "thesis":
                                dev, par = thesis_removal(c, float(u))
                            else:
                                r = remove_knot(c, float(u), method=m)
                                dev, par = r.max_deviation, r.parametric_deviation
                    except ValueError:
                        continue
                    if dev < best:
                        best, bpar = dev, par
                tm[m] += time.perf_counter() - t0
                errs[m].append(best)
                pars[m].append(bpar)
        out[n_inner] = {"errors": errs, "parametric": pars, "times": tm}
    return methods, out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=ROOT.parent / "shared" / "data",
                    help="the shared data folder (default: ../shared/data beside the checkout)")
    ap.add_argument("--quick", action="store_true", help="the soapbox car in full, 15 edges of each other file, "
                    "4 curves a row in the one-knot table (under about a minute)")
    ap.add_argument("--json", type=Path, help="also write every figure to this JSON file")
    args = ap.parse_args(argv)
    try:
        import OCP  # noqa: F401
    except ImportError:
        print("OCP (cadquery-ocp) is not installed: the OpenCASCADE comparison cannot run", file=sys.stderr)
        return 1
    cad = args.data / "cad"
    if not cad.is_dir():
        print(f"real data not found: {cad} is absent (give --data DIR, the folder holding cad/)", file=sys.stderr)
        return 1
    T0 = time.perf_counter()
    results = []
    for name, label in FILES:
        path = cad / name
        if not path.exists():
            print(f"  ({name} missing, skipped)")
            continue
        limit = None if (not args.quick or name.startswith("ec_soapbox")) else 15
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = run_file(path, limit)
        res["label"] = label
        results.append(res)

    rows, summary = [], {}
    for res in results:
        tot, worst, over, methods = file_totals(res)
        summary[res["file"]] = {"edges": res["edges"], "tol": res["tol"], "poles": tot, "worst_over_tol": worst,
                                "over_tol": over, "times": res["times"], "a_methods": methods,
                                "rational_skipped": res["rational_skipped"]}
        rows.append([
            res["label"], res["edges"], f"{res['tol']:.3g}", tot["poles"],
            tot["a"], tot["b"], tot["c"],
            f"{tot['a'] / tot['b']:.3f}" if tot["b"] else "-",
            f"{worst['a']:.3f}", f"{worst['b']:.3f} ({over['b']})", f"{worst['c']:.3f}",
            f"{res['times']['a']:.1f}/{res['times']['b']:.2f}/{res['times']['c']:.1f}",
        ])
    notes = [
        "edges: non-rational B-spline edges (rational ones are left out); tol = 1e-4 x bounding-box diagonal",
        "poles kept by (a) this project's reduction (auto), (b) greedy Geom_BSplineCurve::RemoveKnot, (c) Tiller alone",
        "dev/tol: the largest true two-sided deviation of an edge, as a fraction of tol (in brackets: edges over tol)",
        "time: seconds for (a)/(b)/(c) over the file's edges",
    ]
    if args.quick:
        notes.append("--quick: 15 edges of each file but the soapbox car")
    table("Knot removal on real CAD edges (a) project (b) OpenCASCADE greedy (c) standard",
          ["file", "edges", "tol", "poles", "(a)", "(b)", "(c)", "(a)/(b)", "dev/tol (a)", "dev/tol (b)",
           "dev/tol (c)", "time a/b/c s"], rows, notes)
    soap = summary.get("ec_soapbox-A.stp")
    if soap and soap["poles"]["b"]:
        ratio = soap["poles"]["a"] / soap["poles"]["b"]
        summary["soapbox_ratio"] = ratio
        print(f"\nsoapbox car: the project keeps {soap['poles']['a']} poles, greedy RemoveKnot {soap['poles']['b']}: "
              f"ratio {ratio:.3f} (target <= {SOAPBOX_TARGET}) -> {'met' if ratio <= SOAPBOX_TARGET else 'NOT met'}")
        print(f"how (a) made its curves on the soapbox: {soap['a_methods']}")

    n_curves = 4 if args.quick else 20
    methods, ok = one_knot_table(n_curves)
    trows = []
    for n_inner, d in ok.items():
        med = {m: float(np.median(d["errors"][m])) for m in methods}
        pmed = {m: float(np.median(d["parametric"][m])) for m in methods}
        ratio_l = float(np.median(np.array(d["errors"]["lsq"]) / np.array(d["errors"]["standard"])))
        opt = f"{med['optimal']:.4g} / {pmed['optimal']:.4g}"
        ratio_o = f"{float(np.median(np.array(d['errors']['optimal']) / np.array(d['errors']['standard']))):.3f}"
        thesis = f"{med['thesis']:.4g} / {pmed['thesis']:.4g}"
        ratio_t = f"{float(np.median(np.array(d['errors']['thesis']) / np.array(d['errors']['standard']))):.3f}"
        trows.append([n_inner, n_curves, f"{med['standard']:.4g} / {pmed['standard']:.4g}",
                      f"{med['lsq']:.4g} / {pmed['lsq']:.4g}", opt, thesis, f"{ratio_l:.3f}", ratio_o, ratio_t,
                      " ".join(f"{m[:3]} {d['times'][m] / n_curves:.2f}" for m in methods)])
        summary[f"one_knot_{n_inner}"] = {"median_error": med, "median_parametric": pmed,
                                          "median_lsq_over_standard": ratio_l,
                                          "errors": d["errors"], "times": d["times"]}
    table("One knot removed, best knot for each method (thesis table 3.6 kind)",
          ["interior knots", "curves", "standard", "lsq refit", "optimal", "thesis 2.6", "lsq/std", "opt/std",
           "thesis/std", "s per curve"],
          trows, ["random cubic plane curves on [0, 1], poles uniform in the unit square, knots uniform",
                  "optimal: the thesis's knots for C'' (or the kept ones where re-placing does not help), poles "
                  "fitted to C (L2 or minimax) or integrated twice, the closest; thesis 2.6: double integration only",
                  "error: median over the curves of the two-sided (infinity norm) distance / the parametric one",
                  "ratios: medians of the per-curve ratios of the two-sided errors"])
    summary["total_seconds"] = time.perf_counter() - T0
    summary["quick"] = bool(args.quick)
    print(f"\ntotal {summary['total_seconds']:.1f} s")
    if args.json:
        args.json.write_text(json.dumps(summary, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
