"""Poles at a given tolerance: the project beside OpenCASCADE and FITPACK, on real edges and strokes.

Run from the checkout::

    .venv/bin/python benchmarks/bench_tolerance.py                 # 52 edges, 76 strokes: about 4 minutes
    .venv/bin/python benchmarks/bench_tolerance.py --quick         # 6 edges, 5 strokes: under a minute
    .venv/bin/python benchmarks/bench_tolerance.py --verbose --plot poles.png

Cases (read from ``DATA`` = ``--data``, ``$SKETCHWB_SHARED_DATA`` or
``../shared/data`` beside the checkout):

* **STEP edges**: every distinct edge of the STEP files of ``DATA/cad`` whose
  curve is a non-rational B-spline (``--rational`` adds the rational ones,
  which the certified measures make slow: about 20 s for each tolerance of the
  project's knot removal on a 56-pole soapbox edge) of degree >= 2 with at least
  one interior knot (lines and single Bezier segments have nothing to reduce;
  every B-spline edge of t4mec.stp is one), an edge whose curve repeats an
  earlier one's (same degree, knots and poles to 1e-9 of its size) counted
  once, converted exactly on the edge's range
  (:func:`freecad_sketchwb.occ.curves.convert_edge`); ``--quick`` takes the
  first two of each file.  Tolerances: ``1e-3`` and ``1e-2`` of the edge's
  own bounding-box diagonal, and 0.01 mm.
* **Strokes**: of ``DATA/strokes/dollar1-s02-s05.jsonl``, the first medium-speed
  stroke of every class and subject (64), and every stroke of
  ``DATA/sketches/*.scap`` with at least :data:`SCAP_MIN_SAMPLES` samples;
  ``--quick`` takes one stroke per subject (of :data:`QUICK_CLASSES`) and one
  scap stroke.  Tolerances: ``5e-3``, ``1e-2`` and ``3e-2`` (the library's default tolerance) of the
  stroke's bounding-box diagonal (the samples are whole pixels: a stroke of
  200 px has a rounding noise of about ``2e-3`` of its size).

Methods, each given the tolerance ``tol``:

* ``sketchwb knots`` (edges): :func:`sketchwb_core.knot_removal.remove_knots` with ``tol``;
* ``sketchwb smooth`` (edges): :func:`sketchwb_core.smoothing.smooth_to_tolerance`, C0 ends
  (it refuses curves whose refit or finest level is already farther than ``tol``);
* ``sketchwb best`` (edges): the fewer poles of the two within ``tol``, the ratios' reference;
* ``sketchwb rebuild``: :func:`sketchwb_core.rebuild.rebuild_to_tolerance` (degree 3, C0 ends, more
  poles than the source allowed): for an edge of the edge itself, for a stroke of the fit to the
  tolerance below with the tolerance left over (as ``fit+knots``);
* ``sketchwb fit+knots`` (strokes, the ratios' reference): the fit to the tolerance
  (:func:`sketchwb_core.fit_tolerance.fit_to_tolerance` where the library has it; else the
  coarsest level of :func:`~sketchwb_core.fitting.fit_stroke` within ``tol`` of the
  samples' polyline, searched here), then ``remove_knots`` with the tolerance left over
  (``tol`` minus the fit's certified deviation, or its distance measured here: the two
  add up to at most ``tol``); *failed* where no fit level is within ``tol``;
* ``OCC PointsToBSpline``: ``GeomAPI_PointsToBSpline(points, 3, 8, GeomAbs_C2, tol)``
  (what build123d's ``Edge.make_spline_approx`` and FreeCAD's ``approximate`` call), on
  the stroke's samples, or on :func:`edge_samples` of the edge;
* ``OCC ApproxCurve`` (edges): ``GeomConvert_ApproxCurve(curve, tol, GeomAbs_C2, 200, 8)``;
* ``OCC RemoveKnot`` (edges): ``Geom_BSplineCurve.RemoveKnot(i, m - 1, tol)`` greedily,
  one knot copy at a time until none goes (each call checks its own step only);
* ``FITPACK splprep``: ``scipy.interpolate.splprep`` (cubic) on the same samples as
  OpenCASCADE, its smoothing factor ``s`` the largest found by bisection whose samples
  lie within ``tol`` of the spline (two-sided, :class:`SampleCheck`);
* ``level default``: what the panels opened with, whatever the tolerance: for an edge
  the Smooth panel's level (one below the source's resolution,
  ``min(finest, ceil(log2(poles - 3)) - 1)``, C0 ends), for a stroke the Fit panel's
  automatic level (:func:`sketchwb_core.fitting.default_level`).

Every result is measured by one routine, :func:`_sampled_distance.hausdorff`
(two-sided, 20,000 samples a side, Newton / exact-segment projections and a
golden-section refinement of the maxima; the edge against the curve, the stroke
against the polyline of its samples), and a result farther than ``tol`` (by
more than :data:`SLACK` relative) is counted as *over*: it is not within the
tolerance, and it is left out of the ratios.  The searches inside the
benchmark (the fit level, FITPACK's ``s``) use the same routine with
:data:`CHECK_SAMPLES` samples a side, against the polyline of the data samples
(for an edge, its dense samples), a cheaper test of the same thing.

Prints, per kind and tolerance, for each method: cases run, cases within
``tol``, the median poles of those within, the median ratio of poles to the
reference's (cases where both are within), the median and largest
deviation / ``tol``, failures (no result), the median degree of the results
within; ``--verbose`` adds a row per case;
``--plot FILE`` saves the median poles against the tolerance (matplotlib).
Medians and ratios only; nothing is asserted, times are not compared.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from _sampled_distance import CurveSide, PolylineSide, hausdorff  # noqa: E402
from _timing import print_table  # noqa: E402

from sketchwb_core.bspline import BSplineCurve, CurveError  # noqa: E402

#: STEP files of the shared data.
STEP_FILES = ("ec_soapbox-A.stp", "screw.step", "t4mec.stp", "trj4_k1_geo-tu-214.stp")
STROKES = Path("strokes") / "dollar1-s02-s05.jsonl"
#: The ``--quick`` run's $1 classes: the first stroke of one of them for each subject.
QUICK_CLASSES = ("circle", "check", "arrow", "v")
#: scap strokes shorter than this are left out (most are resampled to 30 points).
SCAP_MIN_SAMPLES = 40
#: Edge tolerances: fractions of the edge's diagonal, and absolute (mm).
EDGE_REL_TOLS = (1e-3, 1e-2)
EDGE_ABS_TOLS = (0.01,)
#: Stroke tolerances: fractions of the stroke's diagonal.
STROKE_REL_TOLS = (5e-3, 1e-2, 3e-2)
#: A measured deviation up to ``tol * (1 + SLACK)`` counts as within ``tol``.
SLACK = 1e-6
#: OpenCASCADE's approximation settings (FreeCAD's ``approximate`` defaults).
OCC_DEGMIN, OCC_DEGMAX = 3, 8
APPROX_SEGMENTS, APPROX_DEGREE = 200, 8
#: Samples of an edge given to the point approximations: 20 a pole, within these bounds.
EDGE_SAMPLES_PER_POLE, EDGE_SAMPLES_MIN, EDGE_SAMPLES_MAX = 20, 200, 2000
#: Samples a side of the searches' distance test (:class:`SampleCheck`).
CHECK_SAMPLES = 1000
#: Bisection steps on ``log s`` for FITPACK, between ``S_LOW`` and ``S_HIGH`` times
#: ``m tol**2`` (``s`` bounds the sum of the ``m`` squared residuals: each about ``tol``).
S_BISECTIONS = 11
S_LOW, S_HIGH = 1e-4, 10.0
#: The searches (FITPACK's ``s``, the fallback fit level) aim this fraction below ``tol``,
#: so that the finer measure of the table does not find them over it by its sampling.
SEARCH_MARGIN = 2e-3

EDGE_METHODS = ("sketchwb knots", "sketchwb smooth", "sketchwb best", "sketchwb rebuild", "OCC PointsToBSpline", "OCC ApproxCurve",
                "OCC RemoveKnot", "FITPACK splprep", "level default")
STROKE_METHODS = ("sketchwb fit+knots", "sketchwb rebuild", "OCC PointsToBSpline", "FITPACK splprep", "level default")
REFERENCE = {"edge": "sketchwb best", "stroke": "sketchwb fit+knots"}


@dataclass
class Case:
    """One edge or stroke: ``curve`` (edges) or ``points`` (strokes), its size and tolerances."""

    kind: str
    name: str
    diagonal: float
    tols: list[tuple[str, float]]
    curve: BSplineCurve | None = None
    points: np.ndarray | None = None


@dataclass
class Result:
    case: str
    kind: str
    tol_name: str
    tol: float
    method: str
    poles: int | None
    deviation: float | None
    seconds: float
    error: str = ""
    degree: int | None = None

    @property
    def within(self) -> bool:
        return self.deviation is not None and self.deviation <= self.tol * (1.0 + SLACK)


# ------------------------------------------------------------------ data
def shared_data(arg: Path | None) -> Path | None:
    env = os.environ.get("SKETCHWB_SHARED_DATA")
    for base in ([arg] if arg else []) + ([Path(env)] if env else []) + [ROOT.parent / "shared" / "data"]:
        if base is not None and base.is_dir():
            return base
    return None


def _diag(P: np.ndarray) -> float:
    return float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))


def edge_cases(data: Path, per_file: int | None, rational: bool = False) -> list[Case]:
    """The selected B-spline edges of the shared STEP files (module doc)."""
    from freecad_sketchwb.occ.curves import convert_edge
    from freecad_sketchwb.occ.shapes import read_shape
    from freecad_sketchwb.occ.topology import edge_records

    out = []
    seen: set = set()
    for fname in STEP_FILES:
        path = data / "cad" / fname
        if not path.is_file():
            continue
        taken = 0
        for rec in edge_records(read_shape(path)):
            if rec.kind != "BSplineCurve":
                continue
            c = convert_edge(rec.edge).curve
            if c.degree < 2 or c.n_poles <= c.degree + 1 or (c.is_rational and not rational):
                continue
            d = _diag(c(np.linspace(*c.domain, 2001)))
            key = (c.degree, c.n_poles, c.is_rational, tuple(np.round(np.r_[c.knots, c.poles.ravel() / d], 9)))
            if key in seen:
                continue
            seen.add(key)
            tols = [(f"{r:g} diag", r * d) for r in EDGE_REL_TOLS] + [(f"{a:g} mm", a) for a in EDGE_ABS_TOLS]
            out.append(Case("edge", f"{path.stem}#{rec.index}", d, tols, curve=c))
            taken += 1
            if per_file is not None and taken >= per_file:
                break
    return out


def stroke_cases(data: Path, quick: bool) -> list[Case]:
    """The selected real strokes (module doc), 2-D, consecutive repeats dropped."""
    from sketchwb_core.fitting import clean_points
    from sketchwb_core.points_io import read_strokes
    from sketchwb_core.sketch_io import read_scap

    raw: list[tuple[str, np.ndarray]] = []
    path = data / STROKES
    if path.is_file():
        seen = set()
        for s in read_strokes(path):
            m = s.meta
            key = (m.get("subject"), m.get("class"))
            if m.get("speed") != "medium" or key in seen:
                continue
            if quick and (any(k[0] == key[0] for k in seen) or m.get("class") not in QUICK_CLASSES):
                continue
            seen.add(key)
            raw.append((f"{m['subject']}-{m['class']}-{m['rep']}", s.xy))
    scap = []
    for f in sorted((data / "sketches").glob("*.scap")):
        for s in read_scap(f).strokes:
            if s.xy.shape[0] >= SCAP_MIN_SAMPLES:
                scap.append((f"{f.stem}#{s.stroke_id}", s.xy))
    raw += scap[:1] if quick else scap
    out = []
    for name, xy in raw:
        X, _ = clean_points(np.asarray(xy, float))
        d = _diag(X)
        out.append(Case("stroke", name, d, [(f"{r:g} diag", r * d) for r in STROKE_REL_TOLS], points=X))
    return out


# ------------------------------------------------------------------ OpenCASCADE
def _occ_points(P: np.ndarray):
    from OCP.gp import gp_Pnt
    from OCP.TColgp import TColgp_Array1OfPnt

    arr = TColgp_Array1OfPnt(1, P.shape[0])
    for i, p in enumerate(P, 1):
        arr.SetValue(i, gp_Pnt(float(p[0]), float(p[1]), float(p[2]) if p.size > 2 else 0.0))
    return arr


def _from_occ(g, dim: int) -> BSplineCurve:
    from freecad_sketchwb.occ.curves import from_geometry

    c = from_geometry(g)
    return BSplineCurve(c.degree, c.knots, c.poles[:, :dim], c.weights) if dim == 2 else c


def occ_points_to_bspline(P: np.ndarray, tol: float) -> BSplineCurve:
    from OCP.GeomAbs import GeomAbs_C2
    from OCP.GeomAPI import GeomAPI_PointsToBSpline

    app = GeomAPI_PointsToBSpline(_occ_points(P), OCC_DEGMIN, OCC_DEGMAX, GeomAbs_C2, tol)
    if not app.IsDone():
        raise CurveError("GeomAPI_PointsToBSpline: not done")
    return _from_occ(app.Curve(), P.shape[1])


def occ_approx_curve(c: BSplineCurve, tol: float) -> BSplineCurve:
    from OCP.GeomAbs import GeomAbs_C2
    from OCP.GeomConvert import GeomConvert_ApproxCurve

    from freecad_sketchwb.occ.curves import to_geometry

    app = GeomConvert_ApproxCurve(to_geometry(c), tol, GeomAbs_C2, APPROX_SEGMENTS, APPROX_DEGREE)
    if not app.HasResult():
        raise CurveError("GeomConvert_ApproxCurve: no result")
    return _from_occ(app.Curve(), c.dim)


def occ_remove_knots(c: BSplineCurve, tol: float) -> BSplineCurve:
    """``RemoveKnot(i, m - 1, tol)`` on any interior knot, one copy at a time, until none goes."""
    from OCP.Standard import Standard_Failure

    from freecad_sketchwb.occ.curves import to_geometry

    g = to_geometry(c)
    changed = True
    while changed:
        changed = False
        for i in range(2, g.NbKnots()):
            try:
                ok = g.RemoveKnot(i, g.Multiplicity(i) - 1, tol)
            except Standard_Failure:
                ok = False
            if ok:
                changed = True
                break
    return _from_occ(g, c.dim)


# ------------------------------------------------------------------ FITPACK and searches
class SampleCheck:
    """Two-sided distance of a candidate curve from the polyline of the data samples ``P``,
    from :data:`CHECK_SAMPLES` samples a side: the searches' test (the table measures
    every result with ``--samples`` a side)."""

    def __init__(self, P: np.ndarray):
        self.poly = PolylineSide(P)

    def __call__(self, curve: BSplineCurve) -> float:
        return hausdorff(curve, self.poly, CHECK_SAMPLES, refine=False)


def fitpack(P: np.ndarray, u: np.ndarray | None, tol: float, diag: float) -> BSplineCurve:
    """Cubic ``splprep`` on ``P``, the largest ``s`` (bisection on ``log s``) whose samples
    stay within ``tol`` (:class:`SampleCheck`)."""
    from scipy.interpolate import splprep

    check = SampleCheck(P)
    m = P.shape[0]

    def fit(s: float):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tck, uu = splprep(list(P.T), u=u, k=3, s=s, quiet=1)
        t, c, k = tck
        n = len(t) - k - 1
        curve = BSplineCurve(k, t, np.stack([np.asarray(ci)[:n] for ci in c], axis=1))
        return curve, check(curve)

    target = tol * (1.0 - SEARCH_MARGIN)
    best, dev = fit(0.0)
    if dev > target:
        return best
    lo, hi = math.log(S_LOW * m * tol**2), math.log(S_HIGH * m * tol**2)
    c_hi, d_hi = fit(math.exp(hi))
    if d_hi <= target:
        return c_hi
    for _ in range(S_BISECTIONS):
        mid = 0.5 * (lo + hi)
        c_mid, d_mid = fit(math.exp(mid))
        if d_mid <= target:
            lo, best = mid, c_mid
        else:
            hi = mid
    return best


def edge_samples(c: BSplineCurve) -> tuple[np.ndarray, np.ndarray]:
    """``(u, points)``: equal parameter steps, 20 a pole (200 to 2000), the ends included."""
    m = int(np.clip(EDGE_SAMPLES_PER_POLE * c.n_poles, EDGE_SAMPLES_MIN, EDGE_SAMPLES_MAX))
    u = np.linspace(*c.domain, m)
    return u, c(u)


def _fit_to_tol(X: np.ndarray, tol: float) -> tuple[BSplineCurve, float | None]:
    """The stroke fit to ``tol`` and its deviation bound: the library's tolerance mode
    (:func:`sketchwb_core.fit_tolerance.fit_to_tolerance`, certified) if it has one, else
    the coarsest level within ``tol`` by :class:`SampleCheck` (``None``: measure it)."""
    try:
        from sketchwb_core.fit_tolerance import fit_to_tolerance
    except ImportError:
        fit_to_tolerance = None
    if fit_to_tolerance is not None:
        res = fit_to_tolerance(X, tol)
        return res.curve, float(res.deviation)
    from sketchwb_core import fitting

    check = SampleCheck(X)
    curve = None
    for j in range(0, fitting.finest_well_posed_level(X.shape[0]) + 1):
        curve = fitting.fit_stroke(X, level=j).curve
        if check(curve) <= tol * (1.0 - SEARCH_MARGIN):
            break
    return curve, None


# ------------------------------------------------------------------ runs
def _timed(fn):
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return fn(), time.perf_counter() - t0, ""
    except Exception as err:  # every failure is one table entry, the run goes on
        first = str(err).splitlines()[0][:80] if str(err) else ""
        return None, time.perf_counter() - t0, f"{type(err).__name__}: {first}"


def smooth_panel_default(c: BSplineCurve) -> BSplineCurve:
    """The Smooth panel's opening level: one below the source's resolution, C0 ends."""
    from sketchwb_core.multires import Multiresolution
    from sketchwb_core.smoothing import pole_cap, smooth

    mr = Multiresolution.of_curve(c).multires
    cap = pole_cap(c)
    finest = int(mr.finest if cap is None else min(cap, mr.finest))
    own = math.ceil(math.log2(max(c.n_poles - 3, 1)))
    return smooth(c, float(min(finest, max(0, own - 1))), "C0").curve


def run_edge(case: Case, samples: int) -> list[Result]:
    from sketchwb_core.knot_removal import remove_knots
    from sketchwb_core.rebuild import rebuild_to_tolerance
    from sketchwb_core.smoothing import smooth_to_tolerance

    c = case.curve
    ref = CurveSide(c)
    u, P = edge_samples(c)
    out: list[Result] = []
    measured: dict[int, tuple[BSplineCurve, float]] = {}  # the curve kept: its id stays unique

    def add(tn, tol, method, curve, dt, err):
        if curve is not None and id(curve) not in measured:
            measured[id(curve)] = (curve, hausdorff(ref, curve, samples))
        dev = None if curve is None else measured[id(curve)][1]
        out.append(Result(case.name, "edge", tn, tol, method, None if curve is None else curve.n_poles, dev, dt, err,
                          None if curve is None else curve.degree))

    default = _timed(lambda: smooth_panel_default(c))
    for tn, tol in case.tols:
        add(tn, tol, "sketchwb knots", *_timed(lambda: remove_knots(c, tol=tol).curve))
        add(tn, tol, "sketchwb smooth", *_timed(lambda: smooth_to_tolerance(c, tol, "C0").curve))
        ours = [r for r in out[-2:] if r.within]
        best = min(ours, key=lambda r: r.poles) if ours else None
        out.append(Result(case.name, "edge", tn, tol, "sketchwb best", best and best.poles, best and best.deviation,
                          sum(r.seconds for r in out[-2:]), "" if best else "neither within", best and best.degree))
        add(tn, tol, "sketchwb rebuild", *_timed(lambda: rebuild_to_tolerance(c, tol, allow_more_poles=True).curve))
        add(tn, tol, "OCC PointsToBSpline", *_timed(lambda: occ_points_to_bspline(P, tol)))
        add(tn, tol, "OCC ApproxCurve", *_timed(lambda: occ_approx_curve(c, tol)))
        add(tn, tol, "OCC RemoveKnot", *_timed(lambda: occ_remove_knots(c, tol)))
        add(tn, tol, "FITPACK splprep", *_timed(lambda: fitpack(P, u, tol, case.diagonal)))
        add(tn, tol, "level default", *default)
    return out


def run_stroke(case: Case, samples: int) -> list[Result]:
    from sketchwb_core.fitting import fit_stroke
    from sketchwb_core.knot_removal import remove_knots
    from sketchwb_core.rebuild import rebuild_to_tolerance

    X = case.points
    poly = PolylineSide(X)
    out: list[Result] = []

    measured: dict[int, tuple[BSplineCurve, float]] = {}  # the curve kept: its id stays unique

    def add(tn, tol, method, curve, dt, err):
        if curve is not None and id(curve) not in measured:
            measured[id(curve)] = (curve, hausdorff(curve, poly, samples))
        dev = None if curve is None else measured[id(curve)][1]
        out.append(Result(case.name, "stroke", tn, tol, method, None if curve is None else curve.n_poles, dev, dt, err,
                          None if curve is None else curve.degree))

    default = _timed(lambda: fit_stroke(X).curve)
    for tn, tol in case.tols:
        def ours(reduce):
            fit, dev = _fit_to_tol(X, tol)
            left = tol - (hausdorff(fit, poly, samples) if dev is None else dev)
            return reduce(fit, left) if left > 0 else fit

        add(tn, tol, "sketchwb fit+knots", *_timed(lambda: ours(lambda f, left: remove_knots(f, tol=left).curve)))
        add(tn, tol, "sketchwb rebuild",
            *_timed(lambda: ours(lambda f, left: rebuild_to_tolerance(f, left, allow_more_poles=True).curve)))
        add(tn, tol, "OCC PointsToBSpline", *_timed(lambda: occ_points_to_bspline(X, tol)))
        add(tn, tol, "FITPACK splprep", *_timed(lambda: fitpack(X, None, tol, case.diagonal)))
        add(tn, tol, "level default", *default)
    return out


def run_case(args: tuple[Case, int]) -> list[Result]:
    case, samples = args
    return run_edge(case, samples) if case.kind == "edge" else run_stroke(case, samples)


# ------------------------------------------------------------------ report
def _median(v: Sequence[float]) -> float | None:
    return float(np.median(v)) if len(v) else None


def _f(x: float | None, fmt: str = ".3g") -> str:
    return "-" if x is None else format(x, fmt)


def summary(results: list[Result], kind: str, methods: Sequence[str]) -> list[dict]:
    """Per tolerance and method: counts, median poles, median ratio to the reference."""
    rows = []
    ref = REFERENCE[kind]
    tol_names = list(dict.fromkeys(r.tol_name for r in results if r.kind == kind))
    for tn in tol_names:
        rs = [r for r in results if r.kind == kind and r.tol_name == tn]
        refs = {r.case: r for r in rs if r.method == ref}
        for m in methods:
            mine = [r for r in rs if r.method == m]
            ok = [r for r in mine if r.within]
            ratios = [r.poles / refs[r.case].poles for r in ok if refs[r.case].within]
            devs = [r.deviation / r.tol for r in mine if r.deviation is not None]
            rows.append({"tol": tn, "method": m, "cases": len(mine), "within": len(ok),
                         "over": sum(1 for r in mine if r.deviation is not None and not r.within),
                         "failed": sum(1 for r in mine if r.deviation is None and m != "sketchwb best"),
                         "median_poles_within": _median([r.poles for r in ok]),
                         "median_poles_all": _median([r.poles for r in mine if r.poles is not None]),
                         "median_degree_within": _median([r.degree for r in ok]),
                         "median_ratio": _median(ratios), "n_ratio": len(ratios),
                         "median_dev_over_tol": _median(devs), "max_dev_over_tol": max(devs) if devs else None,
                         "median_seconds": _median([r.seconds for r in mine])})
    return rows


def print_summary(rows: list[dict], kind: str, n_cases: int) -> None:
    title = f"{'STEP edges' if kind == 'edge' else 'Strokes'} ({n_cases}): poles at the tolerance"
    table = []
    for r in rows:
        table.append([r["method"], r["tol"], f"{r['within']}/{r['cases']}", r["over"], r["failed"],
                      _f(r["median_poles_within"], "g"), _f(r["median_poles_all"], "g"),
                      _f(r["median_degree_within"], "g"),
                      f"{_f(r['median_ratio'])} ({r['n_ratio']})", _f(r["median_dev_over_tol"]),
                      _f(r["max_dev_over_tol"]), _f(r["median_seconds"] and r["median_seconds"] * 1e3, ".3g")])
    print_table(title, ["method", "tolerance", "within", "over", "failed", "poles (within)", "poles (all)", "degree",
                        f"ratio to {REFERENCE[kind]}", "dev/tol med", "dev/tol max", "ms med"], table,
                [f"within: cases whose measured two-sided distance is at most the tolerance; over: farther "
                 f"(not counted in the ratios); failed: no result",
                 "poles (within), degree: medians over the cases within; ratio: median of poles / the reference's "
                 "poles over the cases where both are within (how many in brackets); below 1: fewer poles",
                 "deviation: two-sided sampled distance, 20k samples a side, refined (_sampled_distance.py)"])


def print_cases(results: list[Result], kind: str) -> None:
    rows = []
    for r in results:
        if r.kind != kind:
            continue
        flag = "" if r.within else (" OVER" if r.deviation is not None else "")
        rows.append([r.case, r.tol_name, f"{r.tol:.3g}", r.method, _f(r.poles, "g"), _f(r.degree, "g"),
                     f"{_f(r.deviation)}{flag}", f"{r.seconds * 1e3:.3g}", r.error])
    print_table(f"Per {kind}", [kind, "tolerance", "tol", "method", "poles", "degree", "deviation", "ms", "error"],
                rows)


def plot(rows_by_kind: dict[str, list[dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    kinds = [k for k, v in rows_by_kind.items() if v]
    fig, axes = plt.subplots(1, len(kinds), figsize=(6.5 * len(kinds), 4.8), squeeze=False)
    for ax, kind in zip(axes[0], kinds):
        rows = rows_by_kind[kind]
        tols = list(dict.fromkeys(r["tol"] for r in rows))
        for m in dict.fromkeys(r["method"] for r in rows):
            mine = [next((r for r in rows if r["tol"] == t and r["method"] == m), None) for t in tols]
            xs = [i for i, r in enumerate(mine) if r is not None and r["median_poles_within"] is not None]
            ys = [mine[i]["median_poles_within"] for i in xs]
            line, = ax.plot(xs, ys, marker="o", label=m)
            for i, y in zip(xs, ys):
                ax.annotate(f"{mine[i]['within']}/{mine[i]['cases']}", (i, y), textcoords="offset points",
                            xytext=(4, 3), fontsize=6, color=line.get_color())
        ax.set_xticks(range(len(tols)), tols)
        ax.set_yscale("log")
        ax.set_xlabel("tolerance")
        ax.set_ylabel("median poles, results within tol (count beside)")
        ax.set_title({"edge": "STEP edges", "stroke": "strokes"}[kind])
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"\nfigure saved: {path}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="two edges a file, one stroke a subject, one scap stroke")
    ap.add_argument("--data", type=Path, default=None, help="the shared data folder (cad/, strokes/, sketches/)")
    ap.add_argument("--verbose", action="store_true", help="also a row per case, method and tolerance")
    ap.add_argument("--plot", type=Path, default=None, help="save the median poles against the tolerance here (PNG)")
    ap.add_argument("--json", type=Path, default=None, help="write every result here")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    ap.add_argument("--samples", type=int, default=20_000, help="samples a side of the distance (default 20000)")
    ap.add_argument("--only", choices=("edges", "strokes"), default=None)
    ap.add_argument("--rational", action="store_true",
                    help="also the rational edges (the certified removal takes about 20 s a tolerance on each)")
    args = ap.parse_args(argv)
    if args.data is not None and not args.data.is_dir():
        print(f"--data {args.data}: not a folder", file=sys.stderr)
        return 2
    data = shared_data(args.data)
    if data is None:
        print("shared data not found: ../shared/data is absent (give --data or set SKETCHWB_SHARED_DATA); nothing run")
        return 0
    cases: list[Case] = []
    if args.only != "strokes":
        try:
            cases += edge_cases(data, 2 if args.quick else None, args.rational)
        except ImportError as err:
            print(f"STEP edges skipped: OCP does not import here ({err})")
    if args.only != "edges":
        cases += stroke_cases(data, args.quick)
    if not cases:
        print(f"no edges or strokes found in {data}")
        return 0
    t0 = time.perf_counter()
    work = [(c, args.samples) for c in cases]
    if args.jobs > 1:
        from multiprocessing import get_context

        with get_context("spawn").Pool(args.jobs) as pool:
            parts = pool.map(run_case, work, chunksize=1)
    else:
        parts = [run_case(w) for w in work]
    results = [r for p in parts for r in p]
    wall = time.perf_counter() - t0
    by_kind = {}
    for kind, methods in (("edge", EDGE_METHODS), ("stroke", STROKE_METHODS)):
        n = sum(1 for c in cases if c.kind == kind)
        if not n:
            continue
        by_kind[kind] = summary(results, kind, methods)
        print_summary(by_kind[kind], kind, n)
        if args.verbose:
            print_cases(results, kind)
    print(f"\n{len(cases)} cases, {len(results)} results, {wall:.1f} s wall time with {args.jobs} worker(s)")
    if args.json:
        args.json.write_text(json.dumps({"summary": by_kind, "results": [r.__dict__ for r in results]}, indent=1))
    if args.plot:
        plot(by_kind, args.plot)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
