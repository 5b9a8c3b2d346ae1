"""``sketchwb batch``: smooth (or remove knots from) every B-spline edge of a CAD file.

::

    sketchwb batch IN --operation smooth|remove-knots [--tol T | --rel-tol R]
                   [--level L] [--continuity C0|C1|C2] [--count K]
                   -o OUT [--json] [--no-progress]

``IN`` and ``OUT`` are STEP (``.step``, ``.stp``), IGES (``.iges``, ``.igs``)
or BREP (``.brep``) files.  Every B-spline edge is processed and the shape
rebuilt around the new edges; other edges (lines, circles ...) are left alone.

What is kept, and why
---------------------
The faces keep their surfaces, so a new edge must still lie on them.  An edge
is replaced only when

1. its new curve is within ``T`` of the old one (Hausdorff distance; for
   ``smooth`` the level search already bounds the parametric distance);
2. it keeps its end points (C0 at least: ``--continuity`` C0, C1 or C2; C1,
   the default, also keeps the end tangents, so smooth joins stay smooth);
3. the new 3-D curve is within ``g + T`` of each face's surface, ``g``
   being the old curve's own distance from it (both measured by projecting
   dense samples onto the surface);
4. every face it bounds that passed ``BRepCheck`` before still passes it.

Otherwise the edge is kept and the report says why.  Seam edges (where a
closed surface meets itself) are always kept, and so are edges the operation
leaves unchanged or only rewrites with as many poles or more (knot removal on
a single Bezier span, a straight line "smoothed").  After the rebuild the
whole shape is checked again; a face that became invalid gets its edges back.

Smoothing levels
----------------
Without ``--level``, each edge gets the smoothest real level whose curve stays
within ``T`` (:func:`sketchwb_core.smoothing.smooth_to_tolerance`).  With
``--level L``: a negative ``L`` counts down from each edge's finest level
(``-1`` = one level coarser than the refit of that edge; edges differ, so
this is the useful form), ``L >= 0`` is absolute (``2**ceil(L) + 3`` poles);
edges that then deviate more than ``T`` are kept.

Tolerance
---------
``--tol T`` is a distance in the file's units (millimetres for STEP and IGES
as OpenCASCADE reads them); ``--rel-tol R`` is ``R`` times the diagonal of the
shape's bounding box; the default is ``--rel-tol`` :data:`DEFAULT_REL_TOL`.

Output
------
``OUT`` is written to a temporary file, read back (same numbers of edges and
faces) and only then renamed over ``OUT``: an existing ``OUT`` is never
half-written.  ``--json`` prints the report: one entry per B-spline edge
(poles before and after, deviation, distances from the faces' surfaces and
edge tolerances before and after, status; for a kept edge the reason and the
rejected candidate) and totals.  A progress bar goes to the terminal
(standard error) unless ``--no-progress`` or standard error is not a terminal.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any, Callable, TextIO

import numpy as np

from sketchwb_core.bspline import BSplineCurve, CurveError

from .common import positive_number, report

__all__ = ["register", "run_batch", "process_file", "DEFAULT_REL_TOL", "OPERATIONS"]

#: Default tolerance, relative to the bounding-box diagonal.
DEFAULT_REL_TOL = 1e-4
#: A result closer than this (relative to the edge's size) is the same curve:
#: it replaces the edge only with fewer poles (a line smoothed is still a line).
SAME_CURVE_REL = 1e-10
OPERATIONS = ("smooth", "remove-knots")


def register(subparsers: Any) -> None:
    """Add the ``batch`` sub-command."""
    b = subparsers.add_parser(
        "batch",
        help="smooth or remove knots from every B-spline edge of a STEP/IGES/BREP file",
        description="Process every B-spline edge of a STEP, IGES or BREP file and rebuild the shape around it.",
    )
    b.add_argument("input", type=Path, help="STEP (.step/.stp), IGES (.iges/.igs) or BREP (.brep) file")
    b.add_argument("--operation", required=True, choices=OPERATIONS)
    tol = b.add_mutually_exclusive_group()
    tol.add_argument("--tol", type=float, default=None, help="largest distance an edge may move (file units)")
    tol.add_argument(
        "--rel-tol",
        type=float,
        default=None,
        help=f"tolerance relative to the bounding-box diagonal (default {DEFAULT_REL_TOL:g})",
    )
    b.add_argument(
        "--level",
        type=float,
        default=None,
        help="smooth: real level; negative = levels below each edge's finest (default: smoothest within tolerance)",
    )
    b.add_argument(
        "--continuity", default="C1", help="what the edge ends keep: C0, C1 or C2 (smooth only) (default: %(default)s)"
    )
    b.add_argument("--count", type=int, default=None, help="remove-knots: knots to remove from each edge")
    b.add_argument("-o", "--output", type=Path, required=True, help="file to write (.step/.stp/.iges/.igs/.brep)")
    b.add_argument("--json", action="store_true", help="print the JSON report")
    b.add_argument("--no-progress", action="store_true", help="no progress bar on the terminal")
    b.set_defaults(func=run_batch)


def run_batch(args: argparse.Namespace) -> int:
    """The ``batch`` command (see the module doc)."""
    show = not args.no_progress and sys.stderr.isatty()
    result = process_file(
        args.input,
        args.output,
        operation=args.operation,
        tol=args.tol,
        rel_tol=args.rel_tol,
        level=args.level,
        continuity=args.continuity,
        count=args.count,
        progress=_ProgressBar(sys.stderr) if show else None,
    )
    t = result["totals"]
    report(
        args,
        result,
        f"{args.operation}: {t['replaced']} of {t['bspline_edges']} B-spline edges replaced, {t['kept']} kept "
        f"(tolerance {result['tolerance']:.3g}); poles {t['poles_before']} -> {t['poles_after']}, "
        f"max deviation {t['max_deviation']:.3g}; {t['edges']} edges, {t['faces']} faces written to "
        f"{args.output} in {result['seconds']:.1f} s",
    )
    return 0


class _ProgressBar:
    """A one-line progress bar on a terminal stream."""

    def __init__(self, stream: TextIO, width: int = 30):
        self.stream, self.width, self.last = stream, width, -1.0

    def __call__(self, done: int, total: int) -> None:
        now = time.monotonic()
        if done < total and now - self.last < 0.1:
            return
        self.last = now
        k = int(self.width * done / max(total, 1))
        self.stream.write(f"\r[{'#' * k}{'.' * (self.width - k)}] {done}/{total} edges")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


# ------------------------------------------------------------------ engine
def _tolerance(tol: float | None, rel_tol: float | None) -> tuple[str, float]:
    if tol is not None and rel_tol is not None:
        raise CurveError("give --tol or --rel-tol, not both")
    kind, value = ("absolute", tol) if tol is not None else ("relative", DEFAULT_REL_TOL if rel_tol is None else rel_tol)
    return kind, positive_number(value, "--tol" if kind == "absolute" else "--rel-tol")


def _operation(
    name: str, tol: float, level: float | None, continuity: str, count: int | None
) -> Callable[[BSplineCurve], tuple[BSplineCurve, dict]]:
    """``curve -> (new curve, facts)`` for the named operation; checks options first."""
    from sketchwb_core.multires import parse_continuity

    if name == "smooth":
        cont = parse_continuity(continuity)
        if cont == "none":
            raise CurveError("batch smoothing must keep the edges' end points: --continuity C0, C1 or C2")
        if count is not None:
            raise CurveError("--count belongs to remove-knots, not smooth")

        def smooth(curve: BSplineCurve) -> tuple[BSplineCurve, dict]:
            from sketchwb_core.smoothing import smooth_to_tolerance

            res = smooth_to_tolerance(curve, tol, cont, level)
            return res.curve, {
                "deviation": res.deviation,
                "level": res.level,
                "finest_level": res.finest_level,
                "refit_deviation": res.refit_deviation,
            }

        return smooth
    if name == "remove-knots":
        cont = parse_continuity(continuity)
        if cont == "none":
            raise CurveError("batch knot removal must keep the edges' end points: --continuity C0 or C1")
        if level is not None:
            raise CurveError("--level belongs to smooth, not remove-knots")
        if count is not None and count < 1:
            raise CurveError(f"--count must be at least 1, got {count}")

        def remove(curve: BSplineCurve) -> tuple[BSplineCurve, dict]:
            from sketchwb_core.distance_estimate import estimate_hausdorff_distance
            from sketchwb_core.knot_removal import remove_knots

            new = remove_knots(curve, count=count, tol=None if count is not None else tol, continuity=cont).curve
            return new, {"deviation": estimate_hausdorff_distance(new, curve)}

        return remove
    raise CurveError(f"unknown operation {name!r}; use one of {', '.join(OPERATIONS)}")


def process_file(
    input: str | Path,
    output: str | Path,
    operation: str = "smooth",
    tol: float | None = None,
    rel_tol: float | None = None,
    level: float | None = None,
    continuity: str = "C1",
    count: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Process every B-spline edge of ``input`` and write ``output``; return the report.

    The headless form of ``sketchwb batch`` (same options, see the module doc).
    Raises :class:`~sketchwb_core.bspline.CurveError` for bad options, unreadable or
    empty files; no output is written then.
    """
    t0 = time.perf_counter()
    kind, tval = _tolerance(tol, rel_tol)
    _operation(operation, 1.0, level, continuity, count)  # checks the options before any file is read
    try:
        from .. import occ
    except ImportError as err:
        raise CurveError(f"sketchwb batch needs OCP (pip install build123d or cadquery): {err}") from None
    occ.shape_format(input)
    occ.shape_format(output)
    shape = occ.read_shape(input)
    counts_in = occ.count_topology(shape)
    diag = occ.bounding_diagonal(shape)
    T = tval if kind == "absolute" else tval * diag
    op = _operation(operation, T, level, continuity, count)
    bad_in = occ.invalid_faces(shape)
    entries, accepted, other = _process_edges(occ, shape, op, T, progress, bad_in)
    out_shape, reverted, bad_out = _rebuild_checked(occ, shape, accepted, bad_in)
    for idx in reverted:
        e = entries[idx]
        e.update(status="kept", reason="a face it bounds failed BRepCheck after the rebuild", poles_after=e["poles_before"])
    counts_out = occ.count_topology(out_shape)
    if (counts_out["edges"], counts_out["faces"]) != (counts_in["edges"], counts_in["faces"]):
        raise CurveError(
            f"the rebuilt shape has {counts_out['edges']} edges and {counts_out['faces']} faces instead of "
            f"{counts_in['edges']} and {counts_in['faces']}; nothing written"
        )
    written = occ.write_shape(out_shape, output)
    listed = [entries[i] for i in sorted(entries)]
    replaced = [e for e in listed if e["status"] == "replaced"]
    totals = {
        "edges": written["edges"],
        "faces": written["faces"],
        "edges_in": counts_in["edges"],
        "faces_in": counts_in["faces"],
        "bspline_edges": len(listed),
        "replaced": len(replaced),
        "kept": len(listed) - len(replaced),
        "other_edges": other,
        "poles_before": sum(e["poles_before"] for e in listed),
        "poles_after": sum(e["poles_after"] for e in listed),
        "max_deviation": max((e["deviation"] for e in replaced), default=0.0),
        "max_surface_distance_after": max((e.get("surface_distance_after", 0.0) for e in replaced), default=0.0),
        "max_edge_tolerance_after": max((e.get("edge_tolerance_after", 0.0) for e in replaced), default=0.0),
        "invalid_faces_in": len(bad_in),
        "invalid_faces_out": len(bad_out),
    }
    return {
        "input": str(input),
        "output": str(output),
        "operation": operation,
        "tolerance": T,
        "tolerance_given": {"kind": kind, "value": tval},
        "bounding_box_diagonal": diag,
        "options": {"level": level, "continuity": continuity, "count": count},
        "edges": listed,
        "totals": totals,
        "seconds": time.perf_counter() - t0,
    }


def _process_edges(occ: Any, shape: Any, op: Callable, T: float, progress: Callable | None, bad_in: list[int]):
    records = occ.edge_records(shape)
    valid_before = _face_validity(occ, shape, bad_in)
    entries: dict[int, dict] = {}
    accepted: dict[int, tuple] = {}
    other: dict[str, int] = {}
    bsplines = [r for r in records if r.kind == "BSplineCurve"]
    for r in records:
        if r.kind != "BSplineCurve":
            other[r.kind] = other.get(r.kind, 0) + 1
    for k, rec in enumerate(bsplines, 1):
        entries[rec.index] = entry = _process_one(occ, shape, rec, op, T, valid_before)
        if entry.pop("_new", None) is not None:
            accepted[rec.index] = (rec.edge, entry.pop("_edge"))
        if progress is not None:
            progress(k, len(bsplines))
    return entries, accepted, other


def _face_validity(occ: Any, shape: Any, bad_in: list[int]) -> Callable[[Any], bool]:
    """``face -> passed BRepCheck in the input``."""
    bad = set(bad_in)
    fmap = occ.face_index_map(shape)
    return lambda face: fmap(face) not in bad


def _process_one(occ: Any, shape: Any, rec: Any, op: Callable, T: float, valid_before: Callable) -> dict:
    entry: dict = {"edge": rec.index, "faces": len(rec.faces), "status": "kept", "reason": ""}
    try:
        ec = occ.convert_edge(rec.edge)
    except CurveError as err:
        entry.update(reason=str(err), poles_before=0, poles_after=0, deviation=0.0)
        return entry
    c = ec.curve
    entry.update(
        degree=c.degree,
        poles_before=c.n_poles,
        poles_after=c.n_poles,
        rational=c.is_rational,
        periodic=ec.periodic,
        trimmed=ec.trimmed,
        deviation=0.0,
    )
    cand: dict = {}
    try:
        if rec.is_seam():
            raise CurveError("seam edge (a closed surface meets itself along it): kept as it is")
        new, facts = op(c)
        cand = dict(facts, poles=new.n_poles)
        if _same_curve(new, c):
            raise CurveError("unchanged by the operation: the edge is left as it is")
        dev = facts["deviation"]
        if new.n_poles >= c.n_poles and dev <= SAME_CURVE_REL * float(np.ptp(c.poles, axis=0).max()):
            raise CurveError("no gain: the same curve again, with no fewer poles")
        if dev > T:
            raise CurveError(f"deviation {dev:.3g} exceeds the tolerance {T:.3g}")
        before = occ.edge_surface_distance(rec.edge, rec.faces)
        rebuilt = occ.rebuild_edge(rec.edge, rec.faces, new)
        cand.update(
            surface_distance_before=before,
            surface_distance_after=rebuilt.surface_distance,
            edge_tolerance_before=rec.tolerance,
            edge_tolerance_after=rebuilt.tolerance,
        )
        if rebuilt.surface_distance > before + T:
            raise CurveError(
                f"the new curve is {rebuilt.surface_distance:.3g} from a face's surface (the old one {before:.3g}): "
                f"more than the tolerance {T:.3g} farther"
            )
        faces_new = occ.faces_after(shape, {rec.index: (rec.edge, rebuilt.edge)}, rec.faces)
        for old_face, new_face in zip(rec.faces, faces_new):
            if valid_before(old_face) and not occ.face_is_valid(new_face):
                raise CurveError("a face it bounds would fail BRepCheck with the new edge")
    except CurveError as err:
        return _kept(entry, str(err), cand)
    except Exception as err:  # OpenCASCADE's own exceptions: this edge only
        if not type(err).__module__.startswith("OCP"):
            raise
        return _kept(entry, f"OpenCASCADE failed on this edge: {type(err).__name__}: {err}", cand)
    cand.pop("poles")
    entry.update(cand)
    entry.update(status="replaced", poles_after=new.n_poles, _new=new, _edge=rebuilt.edge)
    return entry


def _kept(entry: dict, reason: str, candidate: dict) -> dict:
    """The entry of a kept edge: the reason, and what the rejected candidate was."""
    entry["reason"] = reason
    if candidate:
        entry["candidate"] = candidate
    return entry


def _same_curve(a: BSplineCurve, b: BSplineCurve) -> bool:
    """True when the two curves have the same degree, knots, poles and weights."""
    if a.degree != b.degree or a.knots.shape != b.knots.shape or a.poles.shape != b.poles.shape:
        return False
    if (a.weights is None) != (b.weights is None):
        return False
    same_w = a.weights is None or bool(np.array_equal(a.weights, b.weights))
    return bool(np.array_equal(a.knots, b.knots) and np.array_equal(a.poles, b.poles) and same_w)


def _rebuild_checked(occ: Any, shape: Any, accepted: dict, bad_in: list[int]) -> tuple[Any, list[int], list[int]]:
    """Rebuild with the accepted edges; faces that fail BRepCheck (more of them
    than in the input) get their new edges taken back.  Returns the shape, the
    edges taken back and the invalid faces of the result."""
    reverted: list[int] = []
    current = dict(accepted)
    for _ in range(4):
        out = occ.replace_edges(shape, current)
        bad = occ.invalid_faces(out)
        if len(bad) <= len(bad_in) or not current:
            return out, reverted, bad
        culprits = occ.new_edges_of_faces(out, bad, {i: new for i, (_, new) in current.items()})
        if not culprits:
            break
        for i in culprits:
            current.pop(i)
            reverted.append(i)
    reverted.extend(current)  # give up: the input's edges everywhere
    return shape, reverted, list(bad_in)
