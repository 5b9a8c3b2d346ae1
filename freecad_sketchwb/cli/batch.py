"""``sketchwb batch``: smooth (or remove knots from) every B-spline edge of CAD files.

::

    sketchwb batch IN... --operation smooth|remove-knots [--tol T | --rel-tol R]
                   [--level L] [--continuity C0|C1|C2] [--count K]
                   [--allow-more-poles] [--smooth-conics]
                   -o OUT [--jobs N] [--resume] [--scheduler ADDRESS]
                   [--json] [--report FILE] [--no-progress]

``IN`` are STEP (``.step``, ``.stp``), IGES (``.iges``, ``.igs``) or BREP
(``.brep``) files, or folders (their files of those types).  Every B-spline
edge is processed and the shape rebuilt around the new edges; other edges
(lines, circles ...) are left alone.

One file or many
----------------
With one input file, ``OUT`` is the file to write (or a folder to write it
into) and the command prints one line (or, with ``--json``, the report of
:func:`process_file`).  With several files or a folder, ``OUT`` is a folder
(made if missing); each file is written there under its own name, and a
summary table is printed (file, edges replaced and kept, poles before and
after, largest deviation, status, seconds).  ``--json`` prints the whole
report instead: one entry per file with its own report.  ``--report FILE``
writes that JSON report (of the one file, or of all) to ``FILE`` as well,
through the shared safe writer (:func:`sketchwb_core.atomic_write.write_text`).

Every file is processed in a worker process (:class:`concurrent.futures.ProcessPoolExecutor`,
``--jobs N`` at once; default 1 for one file, else as many as there are
files and cores), so a file that crashes OpenCASCADE becomes an error entry
("crashed (signal 11)") while the other files go on (each file has a pool of
its own, one worker process forked from a fork server that has imported the
bridge once).  A
progress line goes to the terminal (standard error) unless ``--no-progress``
or standard error is not a terminal.  ``--resume`` skips the files whose
output exists and is newer than the input, and says so.  ``--scheduler
ADDRESS`` sends the files to a Dask cluster (``dask.distributed``, the
``dask`` extra) instead of the local pool; the worker is the same plain
function, :func:`run_file`.

What is kept, and why
---------------------
The faces keep their surfaces, so a new edge must still lie on them.  An edge
is replaced only when

1. its new curve is within ``T`` of the old one (Hausdorff distance; for
   ``smooth`` the level search already bounds the parametric distance);
2. it keeps its end points (C0 at least: ``--continuity`` C0, C1 or C2 for
   smoothing, C0 or C1 for knot removal; C1, the default, also keeps the end
   tangents, so smooth joins stay smooth);
3. the new 3-D curve is within ``g + T`` of each face's surface, ``g``
   being the old curve's own distance from it (both measured by projecting
   dense samples onto the surface);
4. every face it bounds that passed ``BRepCheck`` before still passes it;
5. (smoothing) it has no more poles than the old curve, unless
   ``--allow-more-poles``: "smoothing would add poles (a -> b)".

Otherwise the edge is kept and the report says why.  Seam edges (where a
closed surface meets itself) are always kept, and so are edges the operation
leaves unchanged or only rewrites with as many poles or more (knot removal on
a single Bezier span, a straight line "smoothed").  Smoothing keeps exact
conic arcs as they are, "exact conic kept", unless ``--smooth-conics``:
rational quadratics (each span an arc of a circle, ellipse, parabola or
hyperbola) and rational curves on one circle or ellipse
(:func:`sketchwb_core.smoothing.is_exact_conic`).
After the rebuild the whole shape is checked again, face by face; a face that
became invalid gets its edges back.

Smoothing levels
----------------
Without ``--level``, each edge gets the smoothest real level whose curve stays
within ``T`` (:func:`sketchwb_core.smoothing.smooth_to_tolerance`).  An
edge's finest level is that of its refit, capped at the level with no more
poles than the edge (:func:`sketchwb_core.smoothing.pole_cap`) unless
``--allow-more-poles``.  With ``--level L``, a real number in
``[-MAX_LEVEL, MAX_LEVEL]`` (:data:`sketchwb_core.filterbank.MAX_LEVEL`, the
finest level a curve can have): a negative ``L`` counts down from each edge's
finest level (``-1`` = one level coarser; edges differ, so this is the useful
form), ``L >= 0`` is absolute (``2**ceil(L) + 3`` poles); edges that then
deviate more than ``T``, or whose finest level is below ``L``, are kept.

Tolerance
---------
``--tol T`` is a distance in the file's units (millimetres for STEP and IGES
as OpenCASCADE reads them); ``--rel-tol R`` is ``R`` times the diagonal of the
shape's bounding box; the default is ``--rel-tol`` :data:`DEFAULT_REL_TOL`.
Both must be finite and above zero.  Every option is checked before any file
is read.

Output
------
Reading refuses a damaged file (:func:`freecad_sketchwb.occ.read_shape`).
``OUT`` is written to a temporary file in its folder, read back and only then
renamed over ``OUT`` (:func:`freecad_sketchwb.occ.write_shape`): an existing
``OUT`` is never half-written, and no temporary file is left behind, not even
on SIGTERM.  The read-back is compared with the *untouched input* after the
same write and read, so the kernel's own round-trip changes are not blamed on
the operation: same numbers of edges and faces, and no face failing
``BRepCheck`` that passes there.  When that check (or the write) fails, the
report is still printed, the result is kept as BREP next to ``OUT``
(``OUT.step`` -> ``OUT.brep``; ``OUT.kept.brep`` when ``OUT`` is BREP itself),
which round-trips exactly, the error line says so, and the exit status is 2.
The report has one entry per B-spline edge (poles before and after,
deviation, distances from the faces' surfaces and edge tolerances before and
after, status; for a kept edge the reason and the rejected candidate) and
totals.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import concurrent.futures.process
import json
import multiprocessing
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Iterable, Sequence, TextIO

import numpy as np

from sketchwb_core.bspline import BSplineCurve, CurveError
from sketchwb_core.checks import real_number, whole_number

from .common import PROG, check_output_folder, count_arg, make_output_folder, output_file, positive_number, print_error, report

__all__ = [
    "register",
    "run_batch",
    "process_file",
    "run_file",
    "check_options",
    "plan_files",
    "summary_table",
    "DEFAULT_REL_TOL",
    "OPERATIONS",
    "STATUSES",
]

#: Default tolerance, relative to the bounding-box diagonal.
DEFAULT_REL_TOL = 1e-4
#: A result closer than this (relative to the edge's size) is the same curve:
#: it replaces the edge only with fewer poles (a line smoothed is still a line).
SAME_CURVE_REL = 1e-10
OPERATIONS = ("smooth", "remove-knots")
#: The status of a file in a batch: written; skipped by ``--resume``; refused
#: with an error (nothing written); its worker process crashed (nothing
#: written); its result kept as BREP because the requested file did not read
#: back as it must.
STATUSES = ("done", "skipped", "error", "crashed", "kept as BREP")
#: Seconds the workers get to clean up after SIGTERM before they are killed.
TERMINATE_GRACE = 20.0
#: Seconds to wait for a Dask scheduler to answer (``--scheduler``).
SCHEDULER_TIMEOUT = 10.0


def register(subparsers: Any) -> None:
    """Add the ``batch`` sub-command."""
    b = subparsers.add_parser(
        "batch",
        help="smooth or remove knots from every B-spline edge of STEP/IGES/BREP files",
        description="Process every B-spline edge of STEP, IGES or BREP files and rebuild the shapes around them.",
    )
    b.add_argument(
        "inputs", type=Path, nargs="+", metavar="IN",
        help="STEP (.step/.stp), IGES (.iges/.igs) or BREP (.brep) files, or folders of them",
    )
    b.add_argument("--operation", required=True, choices=OPERATIONS)
    tol = b.add_mutually_exclusive_group()
    tol.add_argument("--tol", type=float, default=None, help="largest distance an edge may move (file units, > 0)")
    tol.add_argument(
        "--rel-tol",
        type=float,
        default=None,
        help=f"tolerance relative to the bounding-box diagonal (> 0; default {DEFAULT_REL_TOL:g})",
    )
    b.add_argument(
        "--level",
        type=float,
        default=None,
        help="smooth: real level in [-24, 24]; negative = levels below each edge's finest "
        "(default: smoothest within tolerance)",
    )
    b.add_argument(
        "--continuity", default="C1",
        help="what the edge ends keep: C0, C1 or C2 (C2: smooth only) (default: %(default)s)",
    )
    b.add_argument("--count", type=int, default=None, help="remove-knots: knots to remove from each edge (>= 1)")
    b.add_argument(
        "--allow-more-poles", action="store_true",
        help="smooth: also replace an edge by a curve with more poles than it had",
    )
    b.add_argument(
        "--smooth-conics", action="store_true",
        help="smooth: also smooth exact conic arcs (rational quadratic edges), which then become approximations",
    )
    b.add_argument(
        "-o", "--output", type=Path, required=True,
        help="file to write (.step/.stp/.iges/.igs/.brep), or a folder (several inputs)",
    )
    b.add_argument(
        "--jobs", type=count_arg("--jobs", 1), default=None,
        help="files processed at once, each in its own worker process (default: 1 for one file, "
        "else min(files, cores))",
    )
    b.add_argument("--resume", action="store_true", help="skip files whose output exists and is newer than the input")
    b.add_argument(
        "--scheduler", default=None, metavar="ADDRESS",
        help="send the files to this Dask scheduler (needs dask.distributed) instead of local worker processes",
    )
    b.add_argument("--json", action="store_true", help="print the JSON report")
    b.add_argument(
        "--report", type=output_file("--report"), default=None, metavar="FILE",
        help="also write the JSON report to FILE (replaced whole or not at all)",
    )
    b.add_argument("--no-progress", action="store_true", help="no progress line on the terminal")
    b.set_defaults(func=run_batch)


class _ProgressBar:
    """A one-line progress bar on a terminal stream (``[####....] done/total unit``)."""

    def __init__(self, stream: TextIO, width: int = 30, unit: str = "edges"):
        self.stream, self.width, self.unit, self.last, self.length = stream, width, unit, -1.0, 0

    def __call__(self, done: int, total: int, note: str = "") -> None:
        now = time.monotonic()
        if done < total and now - self.last < 0.1:
            return
        self.last = now
        k = int(self.width * done / max(total, 1))
        line = f"[{'#' * k}{'.' * (self.width - k)}] {done}/{total} {self.unit}" + (f" {note}" if note else "")
        pad = " " * max(0, self.length - len(line))  # wipe the rest of a longer line before
        self.length = len(line)
        self.stream.write(f"\r{line}{pad}")
        if done >= total:
            self.stream.write("\n")
        self.stream.flush()


# ------------------------------------------------------------------ options
@dataclass(frozen=True)
class _Options:
    """The checked options of one batch (:func:`check_options`)."""

    operation: str
    tol_kind: str  # "absolute" or "relative"
    tol_value: float
    level: float | None
    continuity: str
    count: int | None
    allow_more_poles: bool
    smooth_conics: bool

    def kwargs(self) -> dict:
        """The options as keyword arguments of :func:`process_file` (and :func:`run_file`)."""
        tol = {"tol": self.tol_value} if self.tol_kind == "absolute" else {"rel_tol": self.tol_value}
        return {
            "operation": self.operation, **tol, "level": self.level, "continuity": self.continuity,
            "count": self.count, "allow_more_poles": self.allow_more_poles, "smooth_conics": self.smooth_conics,
        }


def check_options(
    operation: str = "smooth",
    tol: float | None = None,
    rel_tol: float | None = None,
    level: float | None = None,
    continuity: str = "C1",
    count: int | None = None,
    allow_more_poles: bool = False,
    smooth_conics: bool = False,
) -> _Options:
    """Check every batch option before any work; return them normalised.

    Raises
    ------
    CurveError
        One line naming the option and the value: an unknown operation, a
        tolerance that is not a finite number above zero (or both given), a
        level that is not a finite number in ``[-MAX_LEVEL, MAX_LEVEL]``, a
        continuity the operation cannot keep (``none`` for either, ``C2`` for
        knot removal), a count below 1, or an option of the other operation.

    Examples
    --------
    >>> check_options("remove-knots", continuity="C2")
    Traceback (most recent call last):
    ...
    sketchwb_core.bspline.CurveError: remove-knots keeps C0 or C1 at the edge ends, not --continuity C2
    """
    from sketchwb_core.filterbank import MAX_LEVEL
    from sketchwb_core.multires import parse_continuity

    if operation not in OPERATIONS:
        raise CurveError(f"unknown operation {operation!r}; use one of {', '.join(OPERATIONS)}")
    kind, tval = _tolerance(tol, rel_tol)
    cont = parse_continuity(continuity)
    if cont == "none":
        keeps = "C0, C1 or C2" if operation == "smooth" else "C0 or C1"
        raise CurveError(f"batch {operation} must keep the edges' end points: --continuity {keeps}")
    if operation == "smooth":
        if count is not None:
            raise CurveError("--count belongs to remove-knots, not smooth")
        if level is not None:
            try:
                level = real_number(level, "--level", -MAX_LEVEL, MAX_LEVEL)
            except CurveError as err:
                raise CurveError(
                    f"{err} (negative: levels below each edge's finest; 0 to {MAX_LEVEL}: an absolute level, "
                    f"{MAX_LEVEL} being the finest level a curve can have)"
                ) from None
    else:
        if level is not None:
            raise CurveError("--level belongs to smooth, not remove-knots")
        if cont == "C2":
            raise CurveError("remove-knots keeps C0 or C1 at the edge ends, not --continuity C2")
        if count is not None:
            if isinstance(count, bool) or not isinstance(count, (int, float)) or count < 1:
                raise CurveError(f"--count must be at least 1, got {count!r}")
            count = whole_number(count, "--count", 1)
        if allow_more_poles:
            raise CurveError("--allow-more-poles belongs to smooth (knot removal never adds poles)")
        if smooth_conics:
            raise CurveError("--smooth-conics belongs to smooth, not remove-knots")
    return _Options(operation, kind, tval, level, cont, count, bool(allow_more_poles), bool(smooth_conics))


def _tolerance(tol: float | None, rel_tol: float | None) -> tuple[str, float]:
    if tol is not None and rel_tol is not None:
        raise CurveError("give --tol or --rel-tol, not both")
    kind, value = ("absolute", tol) if tol is not None else ("relative", DEFAULT_REL_TOL if rel_tol is None else rel_tol)
    return kind, positive_number(value, "--tol" if kind == "absolute" else "--rel-tol")


def _operation(opts: _Options, tol: float) -> Callable[[BSplineCurve], tuple[BSplineCurve, dict]]:
    """``curve -> (new curve, facts)`` for the options' operation at the distance ``tol``.

    Smoothing takes the levels of :func:`~sketchwb_core.smoothing.smooth_to_tolerance`
    capped at the source's number of poles unless ``--allow-more-poles`` (or,
    for an exact conic, ``--smooth-conics``: a conic has too few poles for any
    cubic level under the cap).
    """
    if opts.operation == "smooth":

        def smooth(curve: BSplineCurve) -> tuple[BSplineCurve, dict]:
            from sketchwb_core.smoothing import smooth_to_tolerance

            more = opts.allow_more_poles or (opts.smooth_conics and _is_exact_conic(curve))
            res = smooth_to_tolerance(curve, tol, opts.continuity, opts.level, allow_more_poles=more)
            return res.curve, {
                "deviation": res.deviation,
                "level": res.level,
                "finest_level": res.finest_level,
                "refit_deviation": res.refit_deviation,
            }

        return smooth

    def remove(curve: BSplineCurve) -> tuple[BSplineCurve, dict]:
        from sketchwb_core.distance_estimate import estimate_hausdorff_distance
        from sketchwb_core.knot_removal import remove_knots

        count = opts.count
        new = remove_knots(curve, count=count, tol=None if count is not None else tol, continuity=opts.continuity).curve
        return new, {"deviation": estimate_hausdorff_distance(new, curve)}

    return remove


# ------------------------------------------------------------------ one file
def process_file(
    input: str | Path,
    output: str | Path,
    operation: str = "smooth",
    tol: float | None = None,
    rel_tol: float | None = None,
    level: float | None = None,
    continuity: str = "C1",
    count: int | None = None,
    allow_more_poles: bool = False,
    smooth_conics: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Process every B-spline edge of ``input`` and write ``output``; return the report.

    The headless form of ``sketchwb batch`` on one file, in this process (same
    options, see the module doc).  ``report["status"]`` is ``"written"``, or
    ``"kept as BREP"`` when the requested file could not be written or did not
    read back as it must: then ``report["error"]`` says why, ``output`` is left
    as it was and the result is in ``report["kept_as"]`` (a BREP file beside it).

    Raises
    ------
    CurveError
        For bad options (before anything is read), unreadable, damaged or
        empty files, a refused output path, and a result that could not be
        kept even as BREP; no output is written then.
    """
    from sketchwb_core.atomic_write import check_output_path

    t0 = time.perf_counter()
    opts = check_options(operation, tol, rel_tol, level, continuity, count, allow_more_poles, smooth_conics)
    occ = _occ()
    occ.shape_format(input)
    occ.shape_format(output)
    check_output_path(output)
    shape = occ.read_shape(input)
    counts_in = occ.count_topology(shape)
    diag = occ.bounding_diagonal(shape)
    T = opts.tol_value if opts.tol_kind == "absolute" else opts.tol_value * diag
    bad_in = occ.invalid_faces(shape)
    entries, accepted, other = _process_edges(occ, shape, _operation(opts, T), opts, T, progress, bad_in)
    out_shape, reverted, bad_out = _rebuild_checked(occ, shape, accepted, bad_in)
    for idx in reverted:
        e = entries[idx]
        e.update(status="kept", reason="a face it bounds failed BRepCheck after the rebuild", poles_after=e["poles_before"])
    listed = [entries[i] for i in sorted(entries)]
    result = {
        "input": str(input),
        "output": str(output),
        "status": "written",
        "operation": opts.operation,
        "tolerance": T,
        "tolerance_given": {"kind": opts.tol_kind, "value": opts.tol_value},
        "bounding_box_diagonal": diag,
        "options": {k: v for k, v in opts.kwargs().items() if k not in ("operation", "tol", "rel_tol")},
        "edges": listed,
        "totals": _totals(listed, counts_in, other, bad_in, bad_out),
    }
    _write_result(occ, shape, out_shape, Path(output), Path(input), counts_in, result)
    result["seconds"] = time.perf_counter() - t0
    return result


def _occ() -> Any:
    try:
        from .. import occ
    except ImportError as err:
        raise CurveError(f"sketchwb batch needs OCP (pip install build123d or cadquery): {err}") from None
    return occ


def _totals(listed: list[dict], counts_in: dict, other: dict, bad_in: list[int], bad_out: list[int]) -> dict:
    replaced = [e for e in listed if e["status"] == "replaced"]
    return {
        "edges": counts_in["edges"],
        "faces": counts_in["faces"],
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


def _fallback_path(output: Path, input: Path) -> Path:
    """Where a result that did not read back as requested is kept: ``OUT.brep``,
    or ``OUT.kept.brep`` when ``OUT`` is BREP itself or ``OUT.brep`` is the input."""
    plain = output.with_suffix(".brep")
    if output.suffix.lower() in (".brep", ".brp") or _same_file(plain, input):
        return output.with_name(f"{output.stem}.kept.brep")
    return plain


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve() or (a.exists() and b.exists() and os.path.samefile(a, b))
    except OSError:
        return False


def _write_result(
    occ: Any, shape: Any, out_shape: Any, output: Path, input: Path, counts_in: dict, result: dict
) -> None:
    """Write ``out_shape`` checked against the input's round trip; on failure keep it as BREP (see the module doc)."""
    counts_out = occ.count_topology(out_shape)
    problem, readback = "", None
    if (counts_out["edges"], counts_out["faces"]) != (counts_in["edges"], counts_in["faces"]):
        problem = (
            f"the rebuilt shape has {counts_out['edges']} edges and {counts_out['faces']} faces instead of "
            f"{counts_in['edges']} and {counts_in['faces']}"
        )
    else:
        try:
            readback = occ.write_shape(out_shape, output, reference=shape)
        except occ.ReadBackError as err:
            problem, readback = str(err), {**err.written, "expected": err.expected}
        except CurveError as err:
            problem = str(err)
    if readback is not None:
        result["readback"] = readback
    if not problem:
        result["totals"].update(edges=readback["edges"], faces=readback["faces"])
        return
    kept = _fallback_path(output, input)
    try:
        facts = occ.write_shape(out_shape, kept)
    except CurveError as err:
        raise CurveError(f"{problem}; the result could not be kept as BREP either: {err}") from None
    result.update(status="kept as BREP", error=problem, kept_as=str(kept))
    result["totals"].update(edges=facts["edges"], faces=facts["faces"])


def _process_edges(
    occ: Any, shape: Any, op: Callable, opts: _Options, T: float, progress: Callable | None, bad_in: list[int]
) -> tuple[dict, dict, dict]:
    records = occ.edge_records(shape)
    valid_before = _face_validity(occ, shape, bad_in)
    entries: dict[int, dict] = {}
    accepted: dict[int, tuple] = {}
    other: dict[str, int] = {}
    bsplines = [r for r in records if r.kind == "BSplineCurve"]
    for r in records:
        if r.kind != "BSplineCurve":
            other[r.kind] = other.get(r.kind, 0) + 1
    if progress is not None:
        progress(0, len(bsplines))
    for k, rec in enumerate(bsplines, 1):
        entries[rec.index] = entry = _process_one(occ, shape, rec, op, opts, T, valid_before)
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


def _is_exact_conic(curve: BSplineCurve) -> bool:
    """Exact conic arcs written as rational B-splines.

    A rational quadratic (every span of it is an arc of a conic: circle,
    ellipse, parabola or hyperbola), or a rational curve of higher degree on
    one circle or ellipse (:func:`~sketchwb_core.smoothing.is_exact_conic`).
    """
    from sketchwb_core.smoothing import is_exact_conic

    return curve.is_rational and (curve.degree == 2 or is_exact_conic(curve))


def _process_one(occ: Any, shape: Any, rec: Any, op: Callable, opts: _Options, T: float, valid_before: Callable) -> dict:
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
    smoothing = opts.operation == "smooth"
    cand: dict = {}
    try:
        if rec.is_seam():
            raise CurveError("seam edge (a closed surface meets itself along it): kept as it is")
        if smoothing and not opts.smooth_conics and _is_exact_conic(c):
            raise CurveError("exact conic kept (a rational arc of a conic; --smooth-conics smooths it)")
        new, facts = op(c)
        cand = dict(facts, poles=new.n_poles)
        if _same_curve(new, c):
            raise CurveError("unchanged by the operation: the edge is left as it is")
        dev = facts["deviation"]
        if new.n_poles >= c.n_poles and dev <= SAME_CURVE_REL * float(np.ptp(c.poles, axis=0).max()):
            raise CurveError("no gain: the same curve again, with no fewer poles")
        if dev > T:
            raise CurveError(f"deviation {dev:.3g} exceeds the tolerance {T:.3g}")
        if smoothing and new.n_poles > c.n_poles and not opts.allow_more_poles:
            raise CurveError(f"smoothing would add poles ({c.n_poles} -> {new.n_poles})")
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
    """Rebuild with the accepted edges; faces that fail BRepCheck (and passed
    it in the input) get their new edges taken back.  Returns the shape, the
    edges taken back and the invalid faces of the result."""
    reverted: list[int] = []
    current = dict(accepted)
    for _ in range(4):
        out = occ.replace_edges(shape, current)
        bad = occ.invalid_faces(out)
        worse = sorted(set(bad) - set(bad_in))
        if not worse or not current:
            return out, reverted, bad
        culprits = occ.new_edges_of_faces(out, worse, {i: new for i, (_, new) in current.items()})
        if not culprits:
            break
        for i in culprits:
            current.pop(i)
            reverted.append(i)
    reverted.extend(current)  # give up: the input's edges everywhere
    return shape, reverted, list(bad_in)


# ------------------------------------------------------------------ the worker
#: The progress queue of the pool this process works for (None outside a pool).
_PROGRESS: Any = None


class _Stop(BaseException):
    """SIGTERM reached the main process during a batch: stop the workers, then die of it."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _die_of(signum: int) -> None:
    """End this process by ``signum``'s default action (the exit status says which signal)."""
    signal.signal(signum, signal.SIG_DFL)
    os.kill(os.getpid(), signum)


def _init_worker(queue: Any) -> None:
    """Pool initializer: the progress queue; SIGINT is left to the main process.

    SIGTERM keeps its default action, over which
    :func:`sketchwb_core.atomic_write.atomic_output` puts its own: the
    worker's temporary output file is removed, then the worker dies of the
    signal.
    """
    global _PROGRESS
    _PROGRESS = queue
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def run_file(input: str | Path, output: str | Path, options: dict) -> dict:
    """The per-file worker of ``sketchwb batch``: :func:`process_file`, never raising for a bad file.

    A plain, picklable function of a path and the options, so any executor can
    map it (a process pool, a Dask cluster).

    Parameters
    ----------
    input, output : str or Path
        The file to read and the file to write.
    options : dict
        Keyword arguments of :func:`process_file` (``operation``, ``tol``,
        ``rel_tol``, ``level``, ``continuity``, ``count``,
        ``allow_more_poles``, ``smooth_conics``).

    Returns
    -------
    dict
        ``{"input", "output", "status", "error", "seconds", "report"}``:
        status ``"done"`` or ``"kept as BREP"`` with the file's report, or
        ``"error"`` with the one-line message (and no report).
    """
    t0 = time.perf_counter()
    entry: dict = {"input": str(input), "output": str(output), "status": "error", "error": "", "report": None}
    queue = _PROGRESS
    progress = None
    if queue is not None:
        queue.put(("start", str(input), os.getpid()))
        progress = lambda done, total: queue.put(("edges", str(input), done, total))  # noqa: E731
    try:
        rep = process_file(input, output, progress=progress, **options)
        entry.update(status="done" if rep["status"] == "written" else "kept as BREP", error=rep.get("error", ""), report=rep)
    except CurveError as err:
        entry["error"] = str(err)
    except MemoryError:
        entry["error"] = f"{input}: out of memory"
    except Exception as err:  # a bug must not stop the other files
        entry["error"] = f"{input}: internal error: {type(err).__name__}: {err}"
    entry["seconds"] = time.perf_counter() - t0
    return entry


# ------------------------------------------------------------------ planning
@dataclass(frozen=True)
class _Task:
    input: Path
    output: Path

    @property
    def key(self) -> str:
        return str(self.input)


def plan_files(inputs: Sequence[str | Path], output: str | Path) -> tuple[list[_Task], bool]:
    """The files of a batch and where each goes; checked before any work.

    Returns ``(tasks, single)``: ``single`` for one input file (``output`` is
    then the file to write, or a folder to write it into); otherwise the files
    of the inputs (folders give their STEP, IGES and BREP files) each go to
    ``output / name``.

    Raises
    ------
    CurveError
        A missing input, a file of an unknown type, a folder without such
        files, an output that is not a folder for several files, two inputs
        with one output name, an output that would replace its input, or an
        output path that cannot be written.
    """
    from sketchwb_core.atomic_write import check_output_path

    occ = _occ()
    paths = [Path(p) for p in inputs]
    out = Path(output)
    if not paths:
        raise CurveError("give at least one input file or folder")
    if len(paths) == 1 and not paths[0].is_dir():
        src = paths[0]
        if not src.exists():
            raise CurveError(f"{src}: no such file")
        occ.shape_format(src)
        dest = out / src.name if out.is_dir() else out
        occ.shape_format(dest)
        if _same_file(dest, src):
            raise CurveError(f"-o {out}: {dest} would replace its input; write to another file")
        check_output_path(dest)
        return [_Task(src, dest)], True
    files = _input_files(occ, paths)
    if out.exists() and not out.is_dir():
        raise CurveError(f"-o {out}: with several input files (or a folder), -o must be a folder, not a file")
    try:
        check_output_folder(out)
    except CurveError as err:
        raise CurveError(f"-o {out}: {err}") from None
    tasks, names = [], {}
    for src in files:
        dest = out / src.name
        if dest.name in names:
            raise CurveError(f"{src} and {names[dest.name]} would both be written to {dest}; process them separately")
        names[dest.name] = src
        if _same_file(dest, src):
            raise CurveError(f"-o {out}: {dest} would replace its input; choose another folder")
        if out.is_dir():
            check_output_path(dest)
        tasks.append(_Task(src, dest))
    return tasks, False


def _input_files(occ: Any, paths: Sequence[Path]) -> list[Path]:
    files: list[Path] = []
    for p in paths:
        if p.is_dir():
            found = sorted(c for c in p.iterdir() if c.is_file() and c.suffix.lower() in occ.SHAPE_FORMATS)
            if not found:
                raise CurveError(f"{p}: no STEP, IGES or BREP files in this folder")
            files.extend(found)
        elif not p.exists():
            raise CurveError(f"{p}: no such file or folder")
        else:
            occ.shape_format(p)
            files.append(p)
    unique: dict[Path, Path] = {}
    for f in files:
        unique.setdefault(f.resolve(), f)
    return list(unique.values())


def _up_to_date(task: _Task) -> bool:
    """The output exists and is newer than the input (``--resume`` skips the file)."""
    try:
        return task.output.stat().st_mtime_ns > task.input.stat().st_mtime_ns
    except OSError:
        return False


def _skipped(task: _Task) -> dict:
    return {
        "input": str(task.input),
        "output": str(task.output),
        "status": "skipped",
        "error": "",
        "reason": "the output exists and is newer than the input (--resume)",
        "seconds": 0.0,
        "report": None,
    }


def _crashed(task: _Task, code: int | None) -> dict:
    """The entry of a file whose worker process died (``code``: its exit code, negative for a signal)."""
    if code is not None and code < 0:
        try:
            name = signal.Signals(-code).name
        except ValueError:
            name = "unknown signal"
        status, how = f"crashed (signal {-code})", f"crashed (signal {-code}, {name})"
    elif code:
        status, how = f"crashed (exit {code})", f"ended with exit status {code}"
    else:
        status, how = "crashed", "ended abruptly"
    return {
        "input": str(task.input),
        "output": str(task.output),
        "status": "crashed",
        "status_text": status,
        "error": f"{task.input}: the worker process {how} while working on this file; nothing written",
        "seconds": 0.0,
        "report": None,
    }


# ------------------------------------------------------------------ running
class _Events:
    """What the main process hears of the workers: starts (with the worker's pid),
    edge counts and finished files; it draws the progress line."""

    def __init__(self, bar: _ProgressBar | None, n_files: int, single: bool):
        self.bar, self.n_files, self.single = bar, n_files, single
        self.pids: dict[str, int] = {}
        self.edges: dict[str, tuple[int, int]] = {}
        self.finished = 0

    def message(self, msg: tuple) -> None:
        if msg[0] == "start":
            self.pids[msg[1]] = msg[2]
        elif msg[0] == "edges":
            self.edges[msg[1]] = (msg[2], msg[3])
            self._draw()

    def file_done(self, key: str) -> None:
        self.finished += 1
        self.edges.pop(key, None)
        self._draw()

    def _draw(self) -> None:
        if self.bar is None:
            return
        if self.single:
            for done, total in self.edges.values():
                self.bar(done, total)
            return
        done = sum(d for d, _ in self.edges.values())
        total = sum(t for _, t in self.edges.values())
        note = f"(running: {len(self.edges)} files, edges {done}/{total})" if self.edges else ""
        self.bar(self.finished, self.n_files, note)


#: The worker processes started by this process, by pid (to read a crashed worker's exit code).
_WORKERS: dict[int, Any] = {}


def _tracked(base: type) -> type:
    """A subclass of the process class ``base`` that records its instances in :data:`_WORKERS`."""

    def start(self: Any) -> None:
        base.start(self)
        _WORKERS[self.pid] = self

    return type(f"_Tracked{base.__name__}", (base,), {"start": start, "__module__": __name__})


if hasattr(multiprocessing.context, "ForkServerProcess"):
    _TrackedForkServerProcess = _tracked(multiprocessing.context.ForkServerProcess)
_TrackedSpawnProcess = _tracked(multiprocessing.context.SpawnProcess)


def _tracking_context() -> Any:
    """A multiprocessing context whose processes are recorded in :data:`_WORKERS`.

    ``forkserver`` where there is one (workers fork from a clean server that
    has imported the bridge once; the caller's threads are not copied), else
    ``spawn``.
    """
    if _has_forkserver():
        ctx = type(multiprocessing.get_context("forkserver"))()
        ctx.Process = _TrackedForkServerProcess
    else:
        ctx = type(multiprocessing.get_context("spawn"))()
        ctx.Process = _TrackedSpawnProcess
    return ctx


def _has_forkserver() -> bool:
    return "forkserver" in multiprocessing.get_all_start_methods() and hasattr(multiprocessing.context, "ForkServerProcess")


def _start_forkserver() -> None:
    """Start the fork server now, importing the bridge (OCP) once, while this process checks the files."""
    if not _has_forkserver():
        return
    from multiprocessing import forkserver

    forkserver.set_forkserver_preload([__name__, "freecad_sketchwb.occ"])
    try:
        forkserver.ensure_running()
    except OSError:  # pragma: no cover - the pool starts it again, or reports why not
        pass


def _run_local(tasks: list[_Task], options: dict, jobs: int, events: _Events) -> dict[str, dict]:
    """Every task through local worker processes, ``jobs`` at once.

    Each file gets a pool of its own (one worker process, forked from the
    fork server): a file that crashes its worker breaks only its own pool, and
    is the one reported as crashed, with the worker's signal; the files
    running beside it go on untouched, and the next files get new pools.
    """
    ctx = _tracking_context()
    results: dict[str, dict] = {}
    todo = list(reversed(tasks))
    running: dict[cf.Future, tuple[_Task, Any, Any, float]] = {}
    try:
        while todo or running:
            while todo and len(running) < jobs:
                task = todo.pop()
                queue = ctx.SimpleQueue()
                pool = cf.ProcessPoolExecutor(1, mp_context=ctx, initializer=_init_worker, initargs=(queue,))
                future = pool.submit(run_file, str(task.input), str(task.output), options)
                running[future] = (task, pool, queue, time.perf_counter())
            done, _ = cf.wait(list(running), timeout=0.1, return_when=cf.FIRST_COMPLETED)
            for _, _, queue, _ in running.values():
                _drain(queue, events)
            for future in done:
                task, pool, queue, t0 = running.pop(future)
                results[task.key] = _result_of(future, task, pool, queue, events, time.perf_counter() - t0)
                events.file_done(task.key)
    except BaseException:
        _stop_workers()
        for _, pool, _, _ in running.values():
            pool.shutdown(wait=False, cancel_futures=True)
        raise
    return results


def _result_of(future: cf.Future, task: _Task, pool: Any, queue: Any, events: _Events, seconds: float) -> dict:
    """The entry of a finished file: the worker's own, or "crashed" with its exit code when the pool broke."""
    try:
        entry = future.result()
    except cf.process.BrokenProcessPool:
        pool.shutdown(wait=True)  # the dead worker joined: its exit code is known
        _drain(queue, events)
        proc = _WORKERS.get(events.pids.pop(task.key, -1))
        entry = _crashed(task, None if proc is None else proc.exitcode)
        entry["seconds"] = seconds
    else:
        pool.shutdown(wait=True)
        events.pids.pop(task.key, None)
    for pid in [pid for pid, proc in _WORKERS.items() if proc.exitcode is not None]:
        del _WORKERS[pid]
    return entry


def _drain(queue: Any, events: _Events) -> None:
    try:
        while not queue.empty():
            events.message(queue.get())
    except (OSError, EOFError):  # the pool broke mid-message
        pass


def _stop_workers() -> None:
    """SIGTERM every worker (each removes its temp file and dies of it); kill what is still there after a grace."""
    alive = [p for p in _WORKERS.values() if p.exitcode is None]
    for p in alive:
        p.terminate()
    deadline = time.monotonic() + TERMINATE_GRACE
    for p in alive:
        p.join(max(0.0, deadline - time.monotonic()))
        while _still_running(p.pid) and time.monotonic() < deadline:  # its exit reaches us through
            time.sleep(0.01)  # the fork server; without one, ask the system
        if p.exitcode is None or _still_running(p.pid):
            p.kill()
            p.join(5.0)


def _still_running(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


def _run_dask(address: str, tasks: list[_Task], options: dict, events: _Events) -> dict[str, dict]:
    """Every task on a Dask cluster (``Client(address).map(run_file, ...)``)."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise CurveError(
            "--scheduler needs dask.distributed, which is not installed (pip install 'sketchwb[dask]')"
        ) from None
    try:
        client = Client(address, timeout=SCHEDULER_TIMEOUT, set_as_default=False)
    except Exception as err:  # OSError, TimeoutError, ValueError for a bad address ...
        raise CurveError(f"--scheduler {address}: cannot reach the Dask scheduler: {err}") from None
    results: dict[str, dict] = {}
    try:
        futures = client.map(
            run_file, [str(t.input) for t in tasks], [str(t.output) for t in tasks], [options] * len(tasks), pure=False
        )
        by_key = {f.key: t for f, t in zip(futures, tasks)}
        for fut in as_completed(futures, loop=client.loop):
            task = by_key[fut.key]
            try:
                results[task.key] = fut.result()
            except Exception as err:  # KilledWorker: the worker died on this file, as often as allowed
                entry = _crashed(task, None)
                entry.update(error=f"{task.input}: the Dask worker failed on this file: {type(err).__name__}: {err}")
                results[task.key] = entry
            events.file_done(task.key)
    finally:
        client.close()
    return results


def _cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _run(args: argparse.Namespace, tasks: list[_Task], options: dict, events: _Events) -> dict[str, dict]:
    """The tasks through Dask or the local pool, SIGTERM on the main process stopping the workers cleanly."""
    if args.scheduler:
        return _run_dask(args.scheduler, tasks, options, events)
    jobs = args.jobs or (1 if len(tasks) == 1 else min(len(tasks), _cores()))
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _raise_stop) if main_thread else None
    try:
        return _run_local(tasks, options, jobs, events)
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous if previous is not None else signal.SIG_DFL)


def _raise_stop(signum: int, frame: Any) -> None:
    raise _Stop(signum)


# ------------------------------------------------------------------ the command
def run_batch(args: argparse.Namespace) -> int:
    """The ``batch`` command (see the module doc)."""
    opts = check_options(
        args.operation, args.tol, args.rel_tol, args.level, args.continuity, args.count,
        args.allow_more_poles, args.smooth_conics,
    )
    tasks, single = plan_files(args.inputs, args.output)
    if not single:
        make_output_folder(args.output)
    t0 = time.perf_counter()
    todo = [t for t in tasks if not (args.resume and _up_to_date(t))]
    if todo and not args.scheduler:
        _start_forkserver()
    show = not args.no_progress and sys.stderr.isatty()
    bar = _ProgressBar(sys.stderr, unit="edges" if single else "files") if show else None
    events = _Events(bar, len(todo), single)
    try:
        results = _run(args, todo, opts.kwargs(), events) if todo else {}
    except _Stop as stop:
        _die_of(stop.signum)
        raise  # pragma: no cover - the signal ends the process
    entries = [results.get(t.key) or _skipped(t) for t in tasks]
    if single:
        return _report_single(args, entries[0])
    return _report_many(args, opts, entries, time.perf_counter() - t0)


def _report_single(args: argparse.Namespace, entry: dict) -> int:
    """One file: the one line (or the file's JSON report) as ever; errors as one error line."""
    if entry["status"] == "skipped":
        _write_report(args, entry)
        if args.json:
            print(json.dumps(entry))
        _note(f"{entry['input']}: skipped: {entry['reason']}")
        return 0
    if entry["status"] in ("error", "crashed"):
        raise CurveError(entry["error"])
    rep, t = entry["report"], entry["report"]["totals"]
    _write_report(args, rep)
    dest = rep.get("kept_as", rep["output"])
    report(
        args,
        rep,
        f"{rep['operation']}: {t['replaced']} of {t['bspline_edges']} B-spline edges replaced, {t['kept']} kept "
        f"(tolerance {rep['tolerance']:.3g}); poles {t['poles_before']} -> {t['poles_after']}, "
        f"max deviation {t['max_deviation']:.3g}; {t['edges']} edges, {t['faces']} faces written to "
        f"{dest} in {rep['seconds']:.1f} s",
    )
    if entry["status"] == "kept as BREP":
        print_error(f"{rep['error']}; the result is kept in {dest} (BREP, which round-trips exactly)")
        return 2
    return 0


def _report_many(args: argparse.Namespace, opts: _Options, entries: list[dict], seconds: float) -> int:
    """Several files: the summary table (or the whole JSON report), then one error line per failed file."""
    counts = {s: sum(e["status"] == s for e in entries) for s in STATUSES}
    doc = {
        "operation": opts.operation,
        "options": {k: v for k, v in vars(args).items() if k not in ("func", "inputs")},
        "files": entries,
        "totals": {"files": len(entries), **counts},
        "seconds": seconds,
    }
    _write_report(args, doc)
    if args.json:
        print(json.dumps(doc, default=str))
    else:
        print(summary_table(entries))
        print(
            f"{len(entries)} files in {seconds:.1f} s: "
            + ", ".join(f"{n} {s}" for s, n in counts.items() if n)
        )
    if counts["skipped"]:
        _note(f"{counts['skipped']} files skipped: their output is newer than the input (--resume)")
    failed = [e for e in entries if e["status"] in ("error", "crashed", "kept as BREP")]
    for e in failed:
        kept = e["report"].get("kept_as") if e["report"] else None
        print_error(e["error"] + (f"; the result is kept in {kept} (BREP)" if kept else ""))
    return 2 if failed else 0


def _write_report(args: argparse.Namespace, doc: dict) -> None:
    """``--report FILE``: the JSON report written through the shared safe writer."""
    if getattr(args, "report", None) is not None:
        from sketchwb_core.atomic_write import write_text

        write_text(args.report, json.dumps(doc, default=str) + "\n")


def _note(message: str) -> None:
    """A line on standard error that is not an error: ``sketchwb: <message>``."""
    print(f"{PROG}: {message}", file=sys.stderr)


def summary_table(entries: Iterable[dict]) -> str:
    """The batch's table: file, edges replaced and kept, poles before and after, largest deviation, status, seconds."""
    head = ("file", "replaced", "kept", "poles before", "poles after", "max deviation", "status", "seconds")
    rows = [head]
    for e in entries:
        t = e["report"]["totals"] if e.get("report") else None
        nums = (
            (str(t["replaced"]), str(t["kept"]), str(t["poles_before"]), str(t["poles_after"]), f"{t['max_deviation']:.3g}")
            if t
            else ("-",) * 5
        )
        rows.append((Path(e["input"]).name, *nums, e.get("status_text", e["status"]), f"{e['seconds']:.1f}"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
    left = {0, 6}

    def line(r: Sequence[str]) -> str:
        return "  ".join(c.ljust(w) if i in left else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))).rstrip()

    rule = "  ".join("-" * w for w in widths)
    return "\n".join([line(rows[0]), rule, *(line(r) for r in rows[1:])])
