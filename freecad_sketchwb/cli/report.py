"""``sketchwb report``: the fairness report of a curve, or of the B-spline edges of a CAD file (thesis ch. 5).

::

    sketchwb report CURVE.json [--source CURVE.json] [--rel-tol R] [--json]
    sketchwb report PART.step [--edge N ...] [--source PART.step] [--rel-tol R] [--json]

A curve JSON gives one report; a STEP, IGES or BREP file one report per
B-spline edge, or per edge given with ``--edge N`` (1-based, in the order of
OpenCASCADE's ``TopExp.MapShapes``, the numbering of ``sketchwb batch``'s
report; such an edge may be of any type with an exact B-spline form: lines,
circles, conics).  The numbers are those of
:func:`sketchwb_core.fairness.fairness_report`: curvature extrema (a count),
inflections (plane curves) or torsion sign changes (space curves), the
curvature and radius extremes and where they are, the largest curvature jump
at an interior knot, the seam of a closed curve (G0 distance, G1 angle in
degrees, G2 relative curvature difference), the comb scale and the curvature
percentile it is based on.  ``--source`` adds the two-sided distance from the
curve it was made from: a curve JSON for a curve, a shape file for a shape
(edges matched by their number, so both files must have the same edges, as
``sketchwb batch`` writes them).

Without ``--json`` a plain table is printed; with it one JSON object,
``{"file", "reports": [{"edge", "kind", "degree", "poles", "rational",
"report": {...}}, ...]}`` (``edge`` and ``kind`` are null for a curve file).
An end where an edge's parametrisation stops (zero speed, as with coincident
end poles) is named in ``singular_ends`` and its curvature maximum is infinite
(``null`` in JSON, ``inf`` in the table).  An edge whose curvature cannot be
analysed (zero speed inside, no 3-D curve) gets
``{"edge", "error"}`` instead of ``report``, the other edges go on, and the
exit status is 2.  A missing file or one that is not a curve: one
``sketchwb: error:`` line, exit status 2.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from sketchwb_core.bspline import CurveError

from .common import count_arg, number_arg, print_error

__all__ = ["register", "report_entries"]

#: Extensions read as shape files through the OpenCASCADE bridge.
SHAPE_EXTENSIONS = (".step", ".stp", ".iges", ".igs", ".brep", ".brp")


def _is_shape_file(path: Path) -> bool:
    return path.suffix.lower() in SHAPE_EXTENSIONS


def _occ() -> Any:
    try:
        from .. import occ
    except ImportError as err:
        raise CurveError(f"sketchwb report needs OCP to read STEP, IGES or BREP files "
                         f"(pip install build123d or cadquery): {err}") from None
    return occ


def _shape_curves(path: Path, edges: list[int] | None) -> tuple[list[dict], int]:
    """``{"edge", "kind", "curve"}`` (or ``"error"``) for the B-spline edges or the selected edges,
    and the number of edges of the file."""
    occ = _occ()
    records = occ.edge_records(occ.read_shape(path))
    if edges:
        bad = [n for n in edges if not 1 <= n <= len(records)]
        if bad:
            raise CurveError(f"{path}: --edge {bad[0]}: the file has edges 1 to {len(records)}")
        chosen = [records[n - 1] for n in dict.fromkeys(edges)]
    else:
        chosen = [r for r in records if r.kind == "BSplineCurve"]
        if not chosen:
            kinds = sorted({r.kind for r in records})
            raise CurveError(f"{path}: no B-spline edges (its edges are {', '.join(kinds)}); "
                             "choose edges with --edge N")
    out = []
    for rec in chosen:
        entry: dict = {"edge": rec.index, "kind": rec.kind}
        try:
            entry["curve"] = occ.convert_edge(rec.edge).curve
        except CurveError as err:
            entry["error"] = str(err)
        out.append(entry)
    return out, len(records)


def report_entries(path: str | Path, source: str | Path | None = None, edges: list[int] | None = None,
                   rel_tol: float | None = None) -> list[dict]:
    """The fairness reports of a curve file or of a shape file's edges, as ``sketchwb report --json`` lists them.

    Parameters
    ----------
    path : str or Path
        A curve JSON, or a STEP, IGES or BREP file.
    source : str or Path, optional
        The curve (or shape) it was made from, for the deviation.
    edges : list of int, optional
        Edge numbers of a shape file (default: every B-spline edge).
    rel_tol : float, optional
        The extremum hysteresis of :func:`~sketchwb_core.fairness.fairness_report`.

    Returns
    -------
    list of dict
        One entry per curve: ``edge``, ``kind``, ``degree``, ``poles``,
        ``rational`` and ``report`` (:meth:`FairnessReport.to_dict`), or
        ``edge`` and ``error``.

    Raises
    ------
    CurveError
        For a missing or unreadable file, one that is not a curve, edges
        that do not exist, a source of another kind or with other edges.
    """
    from sketchwb_core.fairness import EXTREMUM_REL_TOL, fairness_report
    from sketchwb_core.points_io import read_curve

    p = Path(path)
    tol = EXTREMUM_REL_TOL if rel_tol is None else rel_tol
    if _is_shape_file(p):
        items, n_in = _shape_curves(p, edges)
        sources: list = [None] * len(items)
        if source is not None:
            sp = Path(source)
            if not _is_shape_file(sp):
                raise CurveError(f"--source {sp}: a shape file's source must be a shape file too")
            occ = _occ()
            src_records = occ.edge_records(occ.read_shape(sp))
            if len(src_records) != n_in:
                raise CurveError(f"--source {sp}: it has {len(src_records)} edges, {p} has {n_in}; "
                                 "edges are matched by their number")
            for k, item in enumerate(items):
                if "curve" in item:
                    sources[k] = occ.convert_edge(src_records[item["edge"] - 1].edge).curve
    else:
        if edges:
            raise CurveError("--edge selects edges of a STEP, IGES or BREP file, not of a curve file")
        items = [{"edge": None, "kind": None, "curve": read_curve(p)}]
        sources = [None]
        if source is not None:
            sp = Path(source)
            if _is_shape_file(sp):
                raise CurveError(f"--source {sp}: a curve's source must be a curve JSON")
            sources = [read_curve(sp)]
    out = []
    for item, src in zip(items, sources):
        if "error" in item:
            out.append({"edge": item["edge"], "error": item["error"]})
            continue
        c = item["curve"]
        entry = {"edge": item["edge"], "kind": item["kind"], "degree": c.degree, "poles": c.n_poles,
                 "rational": c.is_rational}
        try:
            entry["report"] = fairness_report(c, source=src, rel_tol=tol).to_dict()
        except CurveError as err:
            if item["edge"] is None:
                raise
            entry = {"edge": item["edge"], "error": str(err)}
        out.append(entry)
    return out


def _g(x: Any) -> str:
    if x is None:
        return "inf"
    if isinstance(x, float):
        return f"{x:.6g}" if math.isfinite(x) else "inf"
    return str(x)


def _where(p: dict) -> str:
    return f"{_g(p['curvature'])} at u = {_g(p['u'])} ({', '.join(_g(v) for v in p['point'])})"


def format_entry(name: str, entry: dict) -> str:
    """The plain-text table of one entry of :func:`report_entries`."""
    head = name if entry["edge"] is None else f"{name} edge {entry['edge']}"
    if "error" in entry:
        return f"{head}: error: {entry['error']}"
    r = entry["report"]
    kind = f"{entry['kind']}, " if entry.get("kind") else ""
    shape = "closed" if r["closed"] else "open"
    rational = "rational, " if entry["rational"] else ""
    rows = [(f"{head}", f"{kind}{rational}degree {entry['degree']}, {entry['poles']} poles, {r['dim']}-D, "
                        f"{'plane' if r['planar'] else 'space'} curve, {shape}")]
    rows.append(("length", _g(r["length"])))
    rows.append(("curvature extrema", str(r["curvature_extrema"])))
    if r["curvature_sign_changes"] is not None:
        rows.append(("inflections", str(r["curvature_sign_changes"])))
    else:
        rows.append(("torsion sign changes", str(r["torsion_sign_changes"])))
    rows.append(("curvature max", _where(r["curvature_max"])))
    rows.append(("curvature min", _where(r["curvature_min"])))
    rows.append(("radius min / max", f"{_g(r['radius_min'])} / {_g(r['radius_max'])}"))
    for stop in r["singular_ends"]:
        rows.append(("zero speed", f"at u = {_g(stop['u'])} ({', '.join(_g(v) for v in stop['point'])}): "
                                   "the parametrisation stops, the curvature is unbounded there"))
    j = r["max_knot_jump"]
    if j is None:
        rows.append(("largest knot jump", "no interior knots"))
    else:
        rows.append(("largest knot jump", f"{_g(j['absolute'])} (relative {_g(j['relative'])}) at u = {_g(j['u'])}"
                                          + (f", corner {_g(j['angle_degrees'])} deg" if j["angle_degrees"] > 1e-6
                                             else "")))
    for g in r["joins"]:
        rows.append(("seam" if g["first"] == g["second"] else f"join {g['first']}-{g['second']}",
                     f"G0 {_g(g['g0'])}, G1 {_g(g['g1_degrees'])} deg, G2 {_g(g['g2_relative'])} relative"))
    rows.append(("comb scale", f"{_g(r['comb_scale'])} ({_g(r['comb_percentile'])}th percentile curvature "
                               f"{_g(r['comb_curvature'])})"))
    if r["max_deviation"] is not None:
        rows.append(("deviation from source", _g(r["max_deviation"])))
    width = max(len(k) for k, _ in rows[1:])
    lines = [f"{rows[0][0]}: {rows[0][1]}"] + [f"  {k:<{width}}  {v}" for k, v in rows[1:]]
    return "\n".join(lines)


def _run(args: argparse.Namespace) -> int:
    if args.rel_tol is not None and not 0 < args.rel_tol < 1:
        raise CurveError(f"--rel-tol must lie strictly between 0 and 1, got {args.rel_tol:g}")
    entries = report_entries(args.file, args.source, args.edge, args.rel_tol)
    if args.json:
        print(json.dumps({"file": str(args.file), "reports": entries}, allow_nan=False))
    else:
        print("\n\n".join(format_entry(str(args.file), e) for e in entries))
    failed = [e for e in entries if "error" in e]
    if failed:
        print_error(f"{len(failed)} of {len(entries)} edges could not be analysed "
                    f"(first: edge {failed[0]['edge']}: {failed[0]['error']})")
        return 2
    return 0


def register(subparsers: Any) -> None:
    """Add the ``report`` sub-command."""
    p = subparsers.add_parser(
        "report",
        help="fairness report: curvature extrema, inflections, knot jumps, join gaps, comb scale, deviation",
        description="Fairness report of a curve JSON, or of every B-spline edge of a STEP, IGES or BREP file: "
        "curvature extrema (a count), inflections or torsion sign changes, curvature and radius extremes, the "
        "largest curvature jump at a knot, G0/G1/G2 gaps at the seam, the comb scale, the deviation from a source.",
    )
    p.add_argument("file", type=Path, metavar="CURVE_OR_FILE", help="curve JSON, or a .step/.stp/.iges/.igs/.brep file")
    p.add_argument("--edge", type=count_arg("--edge", 1), action="append", metavar="N",
                   help="report edge N of a shape file (1-based, as sketchwb batch numbers them; repeatable); "
                   "default: every B-spline edge")
    p.add_argument("--source", type=Path, metavar="FILE",
                   help="the curve (or shape file) the input was made from: adds the two-sided deviation")
    p.add_argument("--rel-tol", type=number_arg("--rel-tol"), default=None, metavar="R",
                   help="a curvature turn smaller than R times the largest curvature is no extremum "
                   "(0 < R < 1, default 1e-8)")
    p.add_argument("--json", action="store_true", help="print the reports as one JSON object")
    p.set_defaults(func=_run)
