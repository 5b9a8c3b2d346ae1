"""The OpenCASCADE bridge: the only module of sketchwb that imports OCP.

OCP is the Python binding of OpenCASCADE that build123d and cadquery both use;
their edges wrap an ``OCP.TopoDS.TopoDS_Edge`` in the attribute ``wrapped``.

Curves
------
:func:`curve_to_geom` and :func:`geom_to_curve` convert exactly between the
core :class:`~core.bspline.BSplineCurve` and ``Geom_BSplineCurve``: the flat,
clamped knot vector of the core becomes distinct knots with multiplicities
(``np.unique``, no arithmetic), poles and weights are copied as they are, 2-D
poles get ``z = 0``.  The other way:

* a periodic curve is unperiodized and an edge that uses only part of its
  curve (range ``[u0, u1]`` inside the curve's domain, or across the origin
  of a periodic curve) is converted on that part only: ``Segment`` on a copy,
  i.e. knot insertion up to full multiplicity at ``u0`` and ``u1``, so the
  used part is the same curve to rounding (about 1e-16 relative);
* a rational curve keeps its weights (``weights`` of the core curve), a curve
  whose weights are all equal comes back polynomial (``weights=None``).

Other edges (:func:`edge_curve`): lines, circles, ellipses, hyperbolas,
parabolas and Bezier curves have an exact B-spline form
(``GeomConvert.CurveToBSplineCurve``: polynomial for lines and Bezier curves,
rational for conics); offset curves and anything else have none and are
approximated (``GeomConvert_ApproxCurve``, its error then measured here at
equal parameters, since OpenCASCADE's own estimate can be far too low) only
when the caller states a tolerance ``approx_tol``; otherwise they are refused
with a message naming the curve type.

Shapes
------
:func:`read_shape` / :func:`write_shape` read and write STEP, IGES and BREP
files (chosen by the extension).  Writing is atomic: the file goes to a
temporary name in the target folder, is read back and checked (same number of
edges and faces), and only then renamed over the target.
:func:`rebuild_edge` makes the replacement of one edge of a shape: the new 3-D
curve on the old vertices, a same-parameter pcurve on each face (exact on
planes; elsewhere a least-squares cubic through the foot points of dense
samples, projected starting from the old pcurve so that periodic surfaces stay
on the old branch), the edge's tolerance raised to the measured distance
between the 3-D curve and each pcurve on its surface; it also measures the
geometric distance of the new curve from each surface
(:func:`surface_distances`).  :func:`replace_edges` rebuilds the shape around
a set of new edges (``BRepTools_ReShape``: faces keep their surfaces, located
shapes stay in place).

OpenCASCADE prints its reader and writer messages on the C-level standard
output; every file operation here captures them (they end up in the error
message when a file cannot be read) so that ``--json`` output stays clean.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

import numpy as np

from OCP.Adaptor3d import Adaptor3d_CurveOnSurface
from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeVertex
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepLib import BRepLib_ValidateEdge
from OCP.BRepTools import BRepTools, BRepTools_ReShape
from OCP.Geom import (
    Geom_BezierCurve,
    Geom_BSplineCurve,
    Geom_Circle,
    Geom_Curve,
    Geom_Ellipse,
    Geom_Hyperbola,
    Geom_Line,
    Geom_Parabola,
    Geom_Plane,
    Geom_RectangularTrimmedSurface,
    Geom_TrimmedCurve,
)
from OCP.Geom2dAdaptor import Geom2dAdaptor_Curve
from OCP.Geom2d import Geom2d_BSplineCurve
from OCP.GeomAbs import GeomAbs_C2
from OCP.GeomAdaptor import GeomAdaptor_Curve, GeomAdaptor_Surface
from OCP.GeomConvert import GeomConvert, GeomConvert_ApproxCurve
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec2d
from OCP.IFSelect import IFSelect_RetDone
from OCP.IGESControl import IGESControl_Reader, IGESControl_Writer
from OCP.Precision import Precision
from OCP.ShapeAnalysis import ShapeAnalysis_Surface
from OCP.ShapeFix import ShapeFix_Edge
from OCP.STEPControl import STEPControl_AsIs, STEPControl_Reader, STEPControl_Writer
from OCP.TColgp import TColgp_Array1OfPnt, TColgp_Array1OfPnt2d
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape, TopTools_IndexedMapOfShape

from core.bspline import BSplineCurve, CurveError

__all__ = [
    "EdgeCurve",
    "EdgeRecord",
    "RebuiltEdge",
    "MAX_OCC_DEGREE",
    "SHAPE_FORMATS",
    "as_topods_edge",
    "wrap_like",
    "curve_to_geom",
    "geom_to_curve",
    "edge_curve",
    "make_edge",
    "split_edge",
    "read_shape",
    "write_shape",
    "shape_format",
    "count_topology",
    "bounding_diagonal",
    "edge_records",
    "rebuild_edge",
    "replace_edges",
    "faces_after",
    "edge_gap",
    "edge_surface_distance",
    "surface_distances",
    "face_index_map",
    "new_edges_of_faces",
    "invalid_faces",
    "face_is_valid",
    "write_curves_step",
]

#: Highest degree a ``Geom_BSplineCurve`` accepts (``Geom_BSplineCurve::MaxDegree()``).
MAX_OCC_DEGREE = 25
#: File extensions read and written, and the format of each.
SHAPE_FORMATS = {".step": "STEP", ".stp": "STEP", ".iges": "IGES", ".igs": "IGES", ".brep": "BREP", ".brp": "BREP"}
#: Curve types with an exact B-spline form (``GeomConvert.CurveToBSplineCurve``).
_EXACT_KINDS = (Geom_Line, Geom_Circle, Geom_Ellipse, Geom_Hyperbola, Geom_Parabola, Geom_BezierCurve)
#: Approximation of curves without an exact form: ``GeomConvert_ApproxCurve`` limits.
APPROX_MAX_SEGMENTS = 200
APPROX_MAX_DEGREE = 9


# --------------------------------------------------------------------- output
@contextlib.contextmanager
def _captured_stdout() -> Iterator[list[str]]:
    """Capture what OpenCASCADE prints on file descriptor 1.

    Yields a list that holds the captured text (one string) after the block.
    """
    out: list[str] = []
    try:
        sys.stdout.flush()
    except (AttributeError, ValueError):  # pragma: no cover - closed or odd stdout
        pass
    try:
        saved = os.dup(1)
    except OSError:  # pragma: no cover - no fd 1 (embedded interpreters)
        yield out
        return
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            yield out
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


def _occ_message(captured: list[str]) -> str:
    """The last meaningful line OpenCASCADE printed, without colour codes."""
    import re

    text = re.sub(r"\x1b\[[0-9;]*m", "", "".join(captured))
    lines = [ln.strip(" *\t") for ln in text.splitlines() if ln.strip(" *\t")]
    return lines[-1] if lines else ""


# -------------------------------------------------------------- edge wrappers
def as_topods_edge(obj: Any) -> TopoDS_Edge:
    """The ``TopoDS_Edge`` of a build123d Edge, a cadquery Edge or a raw edge.

    Raises
    ------
    CurveError
        For anything that is not an edge (a wire, a face, a number ...).
    """
    raw = getattr(obj, "wrapped", obj)
    if isinstance(raw, TopoDS_Edge):
        return raw
    if isinstance(raw, TopoDS_Shape) and not raw.IsNull() and raw.ShapeType() == TopAbs_EDGE:
        return TopoDS.Edge_s(raw)
    kind = type(obj).__name__
    if isinstance(raw, TopoDS_Shape) and not raw.IsNull():
        kind = f"{kind} ({raw.ShapeType().name.replace('TopAbs_', '').lower()})"
    raise CurveError(
        f"expected an edge (build123d Edge, cadquery Edge or OCP TopoDS_Edge), got {kind}"
    )


def wrap_like(edge: TopoDS_Edge, like: Any = None) -> Any:
    """Return ``edge`` in the caller's type.

    ``like`` is an edge (its type and orientation are copied), an edge class
    (``build123d.Edge``, ``cadquery.Edge``: called with the ``TopoDS_Edge``),
    or ``None`` / a raw ``TopoDS_Edge`` (the raw edge is returned).
    """
    if like is None:
        return edge
    if isinstance(like, type):
        if issubclass(like, TopoDS_Shape):
            return edge
        return like(edge)
    raw = as_topods_edge(like)
    if raw.Orientation() == TopAbs_REVERSED and edge.Orientation() != TopAbs_REVERSED:
        edge = TopoDS.Edge_s(edge.Reversed())
    if like is raw or isinstance(like, TopoDS_Shape):
        return edge
    return type(like)(edge)


# ------------------------------------------------------------ curve exchange
def _pnt_array(P: np.ndarray) -> TColgp_Array1OfPnt:
    arr = TColgp_Array1OfPnt(1, P.shape[0])
    for i, (x, y, z) in enumerate(P.tolist(), 1):
        arr.SetValue(i, gp_Pnt(x, y, z))
    return arr


def _real_array(v: Sequence[float]) -> TColStd_Array1OfReal:
    arr = TColStd_Array1OfReal(1, len(v))
    for i, x in enumerate(v, 1):
        arr.SetValue(i, float(x))
    return arr


def _int_array(v: Sequence[int]) -> TColStd_Array1OfInteger:
    arr = TColStd_Array1OfInteger(1, len(v))
    for i, x in enumerate(v, 1):
        arr.SetValue(i, int(x))
    return arr


def curve_to_geom(curve: BSplineCurve) -> Geom_BSplineCurve:
    """Exact ``Geom_BSplineCurve`` of a core curve.

    The full knot vector :math:`t_0 \\le \\dots \\le t_{n+p}` becomes the
    distinct values :math:`k_i` with multiplicities :math:`m_i`
    (:math:`\\sum m_i = n + p + 1`, :math:`m_0 = m_{last} = p + 1`: clamped,
    not periodic).  Poles are copied (2-D poles get ``z = 0``), weights too
    when given.

    Raises
    ------
    CurveError
        Degree above :data:`MAX_OCC_DEGREE`, or OpenCASCADE refusing the data.
    """
    if not isinstance(curve, BSplineCurve):
        raise CurveError(f"expected a core BSplineCurve, got {type(curve).__name__}")
    if curve.degree > MAX_OCC_DEGREE:
        raise CurveError(f"OpenCASCADE takes degrees up to {MAX_OCC_DEGREE}; this curve has degree {curve.degree}")
    P = np.asarray(curve.poles, dtype=float)
    if P.shape[1] == 2:
        P = np.column_stack([P, np.zeros(P.shape[0])])
    knots, mults = curve.unique_knots()
    try:
        if curve.weights is None:
            return Geom_BSplineCurve(
                _pnt_array(P), _real_array(knots), _int_array(mults), curve.degree, False
            )
        return Geom_BSplineCurve(
            _pnt_array(P), _real_array(curve.weights), _real_array(knots), _int_array(mults), curve.degree, False
        )
    except Exception as err:  # OCC raises Standard_ConstructionError & co.
        raise CurveError(f"OpenCASCADE refused the curve {curve!r}: {err}") from err


def _is_clamped(g: Geom_BSplineCurve) -> bool:
    p, nk = g.Degree(), g.NbKnots()
    return (
        not g.IsPeriodic()
        and g.FirstUKnotIndex() == 1
        and g.LastUKnotIndex() == nk
        and g.Multiplicity(1) == p + 1
        and g.Multiplicity(nk) == p + 1
    )


def _trimmed_copy(geom: Geom_BSplineCurve, u0: float | None, u1: float | None) -> Geom_BSplineCurve:
    """A clamped, non-periodic copy of ``geom`` restricted to ``[u0, u1]``.

    ``Segment`` (knot insertion to full multiplicity at ``u0`` and ``u1``,
    poles outside dropped) does the cutting, the unperiodizing (a periodic
    curve cut over a whole period or across its origin comes back clamped and
    not periodic) and the clamping of an unclamped end (a non-periodic OCC
    curve may start with a knot of multiplicity below ``degree + 1``).
    ``geom`` itself is returned when it already is clamped on that range.
    """
    a, b = geom.FirstParameter(), geom.LastParameter()
    u0 = a if u0 is None else float(u0)
    u1 = b if u1 is None else float(u1)
    if not u1 > u0:
        raise CurveError(f"empty parameter range [{u0}, {u1}]")
    eps = 1e-13 * max(1.0, abs(a), abs(b), b - a)
    inside = u0 >= a - eps and u1 <= b + eps
    if not geom.IsPeriodic() and not inside:
        raise CurveError(f"the range [{u0}, {u1}] leaves the curve's domain [{a}, {b}]")
    trim = u0 > a + eps or u1 < b - eps or not inside
    if not trim and _is_clamped(geom):
        return geom
    if not trim:
        u0, u1 = a, b
    g = geom.Copy()
    try:
        g.Segment(u0, u1)
    except Exception as err:
        raise CurveError(f"OpenCASCADE could not cut the curve to [{u0}, {u1}]: {err}") from err
    if not _is_clamped(g):  # pragma: no cover - Segment always clamps in OCC 7.8
        raise CurveError("OpenCASCADE did not return a clamped curve for the edge's range")
    return g


def geom_to_curve(
    geom: Geom_BSplineCurve, u0: float | None = None, u1: float | None = None, dim: int = 3
) -> BSplineCurve:
    """Exact core curve of a ``Geom_BSplineCurve`` (on ``[u0, u1]`` if given).

    Periodic curves are unperiodized, a sub-range is cut out by knot insertion
    (see the module doc); the parametrisation is the curve's own.  ``dim=2``
    drops ``z``, which must then be 0 for every pole.
    """
    if not isinstance(geom, Geom_BSplineCurve):
        raise CurveError(f"expected a Geom_BSplineCurve, got {type(geom).__name__}")
    g = _trimmed_copy(geom, u0, u1)
    n, nk = g.NbPoles(), g.NbKnots()
    P = np.array([g.Pole(i).Coord() for i in range(1, n + 1)], dtype=float)
    knots = np.array([g.Knot(i) for i in range(1, nk + 1)], dtype=float)
    mults = np.array([g.Multiplicity(i) for i in range(1, nk + 1)], dtype=int)
    w = np.array([g.Weight(i) for i in range(1, n + 1)], dtype=float) if g.IsRational() else None
    if dim == 2:
        if np.any(P[:, 2] != 0.0):
            raise CurveError("dim=2 needs a curve in the plane z = 0; this one has poles off it")
        P = P[:, :2]
    elif dim != 3:
        raise CurveError(f"dim must be 2 or 3, got {dim!r}")
    return BSplineCurve(g.Degree(), np.repeat(knots, mults), P, w)


@dataclass(frozen=True)
class EdgeCurve:
    """The core curve of an edge and how it was obtained (:func:`edge_curve`).

    ``kind`` is the OpenCASCADE curve type (``"BSplineCurve"``, ``"Line"``,
    ``"Circle"``, ...); ``exact`` is False only for an approximation, whose
    largest error (measured at equal parameters on a dense grid) is
    ``approx_error``.
    ``range`` is the edge's parameter range on its own curve; for B-spline
    edges the core curve has exactly this domain.
    """

    curve: BSplineCurve
    kind: str
    exact: bool
    approx_error: float
    range: tuple[float, float]
    periodic: bool
    trimmed: bool
    reversed: bool


def _edge_geometry(edge: TopoDS_Edge) -> tuple[Geom_Curve, float, float]:
    if BRep_Tool.Degenerated_s(edge):
        raise CurveError("the edge is degenerated (a point on a surface pole): it has no 3-D curve")
    crv = BRep_Tool.Curve_s(edge, 0.0, 0.0)  # location applied
    if crv is None:
        raise CurveError("the edge has no 3-D curve (only curves on surfaces)")
    u0, u1 = BRep_Tool.Range_s(edge)
    while isinstance(crv, Geom_TrimmedCurve):
        crv = crv.BasisCurve()
    return crv, float(u0), float(u1)


def edge_curve(edge: Any, approx_tol: float | None = None) -> EdgeCurve:
    """The core curve of an edge, exact whenever possible.

    Parameters
    ----------
    edge : build123d Edge, cadquery Edge or TopoDS_Edge
    approx_tol : float, optional
        Allowed error for curves without an exact B-spline form (offset
        curves, ...); without it those are refused.

    Returns
    -------
    EdgeCurve
        The curve runs in the direction of the edge's underlying curve (a
        reversed edge says so in ``reversed``).
    """
    e = as_topods_edge(edge)
    crv, u0, u1 = _edge_geometry(e)
    rev = e.Orientation() == TopAbs_REVERSED
    kind = type(crv).__name__.replace("Geom_", "")
    if isinstance(crv, Geom_BSplineCurve):
        a, b = crv.FirstParameter(), crv.LastParameter()
        eps = 1e-13 * max(1.0, abs(a), abs(b))
        trimmed = u0 > a + eps or u1 < b - eps or u0 < a - eps or u1 > b + eps
        return EdgeCurve(geom_to_curve(crv, u0, u1), kind, True, 0.0, (u0, u1), crv.IsPeriodic(), trimmed, rev)
    if Precision.IsInfinite_s(u0) or Precision.IsInfinite_s(u1) or not (math.isfinite(u0) and math.isfinite(u1)):
        raise CurveError(f"the edge's {kind} is infinite ({u0}, {u1}); it has no B-spline form")
    piece = Geom_TrimmedCurve(crv, u0, u1)
    if isinstance(crv, _EXACT_KINDS):
        try:
            bs = GeomConvert.CurveToBSplineCurve_s(piece)
        except Exception as err:
            raise CurveError(f"OpenCASCADE could not convert the {kind} to a B-spline: {err}") from err
        return EdgeCurve(geom_to_curve(bs), kind, True, 0.0, (u0, u1), False, False, rev)
    if approx_tol is None:
        raise CurveError(
            f"the edge's curve is a {kind}, which has no exact B-spline form; "
            "give approx_tol (a distance) to accept an approximation within it"
        )
    tol = float(approx_tol)
    if not (math.isfinite(tol) and tol > 0):
        raise CurveError(f"approx_tol must be a positive distance, got {approx_tol!r}")
    try:
        app = GeomConvert_ApproxCurve(piece, tol, GeomAbs_C2, APPROX_MAX_SEGMENTS, APPROX_MAX_DEGREE)
    except Exception as err:
        raise CurveError(f"OpenCASCADE could not approximate the {kind}: {err}") from err
    if not app.HasResult():
        raise CurveError(f"the {kind} cannot be approximated within {tol:g} (no result)")
    approx = geom_to_curve(app.Curve())
    # GeomConvert's own error estimate can be far too low: measure at equal
    # parameters (the approximation keeps the curve's parametrisation).
    u = np.linspace(u0, u1, int(min(20000, max(2000, 20 * approx.n_poles))))
    err = float(np.max(np.linalg.norm(approx(u) - _curve_points(piece, u), axis=1)))
    if err > tol:
        raise CurveError(f"the {kind} cannot be approximated within {tol:g} (best: {err:.3g})")
    return EdgeCurve(approx, kind, False, err, (u0, u1), False, False, rev)


def make_edge(curve: BSplineCurve) -> TopoDS_Edge:
    """A new ``TopoDS_Edge`` on the exact OCC form of ``curve`` (whole domain)."""
    geom = curve_to_geom(curve)
    mk = BRepBuilderAPI_MakeEdge(geom)
    if not mk.IsDone():
        raise CurveError(f"OpenCASCADE could not make an edge of {curve!r} (error {mk.Error()})")
    return mk.Edge()


def split_edge(edge: Any, params: Sequence[float]) -> list[TopoDS_Edge]:
    """Cut an edge at parameters of its own curve, exactly.

    Each piece is a ``Segment`` of a copy of the edge's curve (knot insertion);
    neighbouring pieces share a new vertex.  Only B-spline edges are taken.
    Returns the pieces in the curve's direction, each oriented like ``edge``.
    """
    e = as_topods_edge(edge)
    crv, u0, u1 = _edge_geometry(e)
    if not isinstance(crv, Geom_BSplineCurve):
        raise CurveError(f"split_edge takes B-spline edges; this one is a {type(crv).__name__[5:]}")
    try:
        cuts = np.sort(np.asarray(params, dtype=float).ravel())
    except (TypeError, ValueError):
        raise CurveError(f"split parameters must be numbers, got {params!r}") from None
    if cuts.size and not (np.all(np.isfinite(cuts)) and cuts[0] > u0 and cuts[-1] < u1):
        raise CurveError(f"split parameters must lie strictly inside the edge's range ({u0}, {u1}); got {cuts.tolist()}")
    if np.any(np.diff(cuts) <= 0):
        raise CurveError(f"split parameters must be distinct, got {cuts.tolist()}")
    fwd = TopoDS.Edge_s(e.Oriented(TopAbs_FORWARD))
    verts = [TopExp.FirstVertex_s(fwd)]
    for c in cuts:
        verts.append(BRepBuilderAPI_MakeVertex(crv.Value(float(c))).Vertex())
    verts.append(TopExp.LastVertex_s(fwd))
    bounds = np.r_[u0, cuts, u1]
    pieces = []
    for k in range(bounds.size - 1):
        g = _trimmed_copy(crv, bounds[k], bounds[k + 1])
        if g is crv:
            g = crv.Copy()
        mk = BRepBuilderAPI_MakeEdge(g, verts[k], verts[k + 1], g.FirstParameter(), g.LastParameter())
        if not mk.IsDone():
            raise CurveError(f"OpenCASCADE could not make piece {k} of the split edge (error {mk.Error()})")
        piece = mk.Edge()
        if e.Orientation() == TopAbs_REVERSED:
            piece = TopoDS.Edge_s(piece.Reversed())
        pieces.append(piece)
    return pieces


# -------------------------------------------------------------------- files
def shape_format(path: str | Path) -> str:
    """``"STEP"``, ``"IGES"`` or ``"BREP"`` from the file extension."""
    ext = Path(path).suffix.lower()
    if ext not in SHAPE_FORMATS:
        raise CurveError(
            f"{Path(path).name}: unknown file type {ext or '(no extension)'!r}; use "
            + ", ".join(SHAPE_FORMATS)
        )
    return SHAPE_FORMATS[ext]


def read_shape(path: str | Path) -> TopoDS_Shape:
    """Read a STEP, IGES or BREP file into one shape.

    Raises
    ------
    CurveError
        Missing, empty or unreadable file, or a file without any shape.
    """
    p = Path(path)
    fmt = shape_format(p)
    if not p.is_file():
        raise CurveError(f"{p}: no such file")
    if p.stat().st_size == 0:
        raise CurveError(f"{p}: the file is empty")
    shape: TopoDS_Shape | None = None
    with _captured_stdout() as log:
        try:
            if fmt == "BREP":
                s = TopoDS_Shape()
                ok = BRepTools.Read_s(s, str(p), BRep_Builder())
                shape = s if ok and not s.IsNull() else None
            else:
                reader = STEPControl_Reader() if fmt == "STEP" else IGESControl_Reader()
                # Never transfer after a failed read: OpenCASCADE may crash.
                if reader.ReadFile(str(p)) == IFSelect_RetDone and reader.TransferRoots() > 0:
                    s = reader.OneShape()
                    shape = None if s.IsNull() else s
        except Exception as err:
            raise CurveError(f"{p}: OpenCASCADE failed to read the {fmt} file: {err}") from err
    if shape is None:
        why = _occ_message(log)
        raise CurveError(f"{p}: cannot read it as a {fmt} file" + (f" ({why})" if why else "") + " or it holds no shape")
    counts = count_topology(shape)
    if counts["edges"] == 0:
        raise CurveError(f"{p}: the {fmt} file holds no edges")
    return shape


def _write_raw(shape: TopoDS_Shape, path: Path, fmt: str) -> None:
    with _captured_stdout() as log:
        try:
            if fmt == "STEP":
                w = STEPControl_Writer()
                ok = w.Transfer(shape, STEPControl_AsIs) == IFSelect_RetDone and w.Write(str(path)) == IFSelect_RetDone
            elif fmt == "IGES":
                w = IGESControl_Writer("MM", 1)  # 1: B-rep entities (faces keep their edges)
                ok = bool(w.AddShape(shape))
                w.ComputeModel()
                ok = ok and bool(w.Write(str(path)))
            else:
                ok = bool(BRepTools.Write_s(shape, str(path)))
        except Exception as err:
            raise CurveError(f"{path}: OpenCASCADE failed to write the {fmt} file: {err}") from err
    if not ok:
        why = _occ_message(log)
        raise CurveError(f"{path}: OpenCASCADE could not write the {fmt} file" + (f" ({why})" if why else ""))


def write_shape(shape: TopoDS_Shape, path: str | Path, verify: bool = True) -> dict:
    """Write ``shape`` to a STEP, IGES or BREP file, atomically.

    The file is written under a temporary name in the target folder, read back
    (``verify``: the same number of edges and faces as ``shape``, else a
    :class:`CurveError`) and renamed over ``path``; an existing ``path`` is
    never half-written, and nothing is left behind on failure.

    Returns
    -------
    dict
        ``{"edges", "faces"}`` of the file as read back (of ``shape`` when
        ``verify`` is False).
    """
    p = Path(path)
    fmt = shape_format(p)
    if shape is None or shape.IsNull():
        raise CurveError("nothing to write: the shape is empty")
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.is_dir():
        raise CurveError(f"{p}: the folder {folder} does not exist")
    fd, tmp_name = tempfile.mkstemp(prefix=f".{p.stem}.", suffix=p.suffix, dir=folder)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        _write_raw(shape, tmp, fmt)
        want = count_topology(shape)
        got = want
        if verify:
            back = read_shape(tmp)
            got = count_topology(back)
            if (got["edges"], got["faces"]) != (want["edges"], want["faces"]):
                raise CurveError(
                    f"{p}: the written {fmt} file reads back with {got['edges']} edges and {got['faces']} faces "
                    f"instead of {want['edges']} and {want['faces']}; not written"
                )
        os.chmod(tmp, _target_mode(p))
        os.replace(tmp, p)
    finally:
        if tmp.exists():
            tmp.unlink()
    return {"edges": got["edges"], "faces": got["faces"]}


def _target_mode(path: Path) -> int:
    """Permissions for the written file: those of the file it replaces, else
    what a plain ``open(path, "w")`` would give (``mkstemp`` makes 0600)."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def count_topology(shape: TopoDS_Shape) -> dict:
    """Numbers of distinct edges and faces of a shape."""
    em, fm = TopTools_IndexedMapOfShape(), TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_EDGE, em)
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    return {"edges": em.Extent(), "faces": fm.Extent()}


def bounding_diagonal(shape: TopoDS_Shape) -> float:
    """Length of the diagonal of the shape's (geometric) bounding box."""
    box = Bnd_Box()
    BRepBndLib.AddOptimal_s(shape, box, False, False)
    if box.IsVoid():
        raise CurveError("the shape has an empty bounding box")
    x0, y0, z0, x1, y1, z1 = box.Get()
    return float(math.sqrt((x1 - x0) ** 2 + (y1 - y0) ** 2 + (z1 - z0) ** 2))


# ------------------------------------------------------------ edges of shapes
@dataclass
class EdgeRecord:
    """One distinct edge of a shape, with the faces it bounds."""

    index: int  # 1-based, as in TopExp.MapShapes
    edge: TopoDS_Edge
    faces: list[TopoDS_Face] = field(default_factory=list)

    @property
    def kind(self) -> str:
        """OpenCASCADE curve type of the edge (``"BSplineCurve"``, ``"Line"``, ...)."""
        if BRep_Tool.Degenerated_s(self.edge):
            return "Degenerated"
        crv = BRep_Tool.Curve_s(self.edge, 0.0, 0.0)
        if crv is None:
            return "NoCurve"
        while isinstance(crv, Geom_TrimmedCurve):
            crv = crv.BasisCurve()
        return type(crv).__name__.replace("Geom_", "")

    @property
    def tolerance(self) -> float:
        return float(BRep_Tool.Tolerance_s(self.edge))

    def is_seam(self) -> bool:
        """True when the edge is a seam (used twice) of one of its faces."""
        return any(BRep_Tool.IsClosed_s(self.edge, f) for f in self.faces)


def edge_records(shape: TopoDS_Shape) -> list[EdgeRecord]:
    """Every distinct edge of ``shape`` with its faces, in ``MapShapes`` order."""
    m = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shape, TopAbs_EDGE, TopAbs_FACE, m)
    out = []
    for i in range(1, m.Extent() + 1):
        faces: list[TopoDS_Face] = []
        for f in m.FindFromIndex(i):
            face = TopoDS.Face_s(f)
            if not any(face.IsSame(g) for g in faces):
                faces.append(face)
        out.append(EdgeRecord(i, TopoDS.Edge_s(m.FindKey(i)), faces))
    return out


def edge_gap(edge: TopoDS_Edge, faces: Sequence[TopoDS_Face]) -> float:
    """Largest distance between an edge's 3-D curve and its faces' surfaces
    along its pcurves (0 for an edge without faces); see :func:`rebuild_edge`."""
    if not faces:
        return 0.0
    crv, _, _ = _edge_geometry(edge)
    if isinstance(crv, Geom_BSplineCurve):
        params = _samples(crv)
    else:
        params = np.array([])
    a, b = BRep_Tool.Range_s(edge)
    params = params[(params >= a) & (params <= b)]
    params = np.r_[np.linspace(a, b, 64), params]
    return max(_pcurve_gap(edge, f, params) for f in faces)


def face_index_map(shape: TopoDS_Shape) -> Callable[[TopoDS_Shape], int]:
    """``face -> its 1-based index`` in ``MapShapes`` order (0 when not in ``shape``)."""
    fm = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    return lambda face: int(fm.FindIndex(face))


def new_edges_of_faces(shape: TopoDS_Shape, face_indices: Sequence[int], new_edges: dict[int, TopoDS_Edge]) -> list[int]:
    """Keys of ``new_edges`` whose edge bounds one of the given faces of ``shape``."""
    fm = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    found = []
    for i in face_indices:
        em = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(fm.FindKey(i), TopAbs_EDGE, em)
        for key, e in new_edges.items():
            if key not in found and em.Contains(e):
                found.append(key)
    return found


def face_is_valid(face: TopoDS_Shape) -> bool:
    """``BRepCheck_Analyzer`` verdict on one face (its wires, edges, vertices)."""
    return bool(BRepCheck_Analyzer(face).IsValid())


def invalid_faces(shape: TopoDS_Shape) -> list[int]:
    """1-based indices (``MapShapes`` order) of the faces that fail ``BRepCheck``."""
    fm = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, fm)
    return [i for i in range(1, fm.Extent() + 1) if not face_is_valid(fm.FindKey(i))]


@dataclass(frozen=True)
class RebuiltEdge:
    """A replacement edge made by :func:`rebuild_edge`.

    ``gap`` is the largest distance, over samples and faces, between the 3-D
    curve and the face's surface along the pcurve (what OpenCASCADE's edge
    tolerance bounds); ``tolerance`` the edge tolerance set;
    ``surface_distance`` the largest geometric distance of the 3-D curve from
    the faces' surfaces (at the samples).
    """

    edge: TopoDS_Edge
    gap: float
    tolerance: float
    surface_distance: float = 0.0


def _samples(geom: Geom_BSplineCurve, n_min: int = 64) -> np.ndarray:
    a, b = geom.FirstParameter(), geom.LastParameter()
    n = int(min(4000, max(n_min, 8 * geom.NbKnots() * max(geom.Degree(), 1))))
    return np.linspace(a, b, n)


def _gap_on_surface(c3: Geom_Curve, pc: Any, surf: Any, a: float, b: float, params: np.ndarray) -> float:
    """:math:`\\max_u \\lVert C(u) - S(c(u)) \\rVert` on ``[a, b]``: the larger of the
    samples at ``params`` and OpenCASCADE's own checker (``BRepLib_ValidateEdge``,
    exact method, the one ``BRepCheck`` relies on)."""
    gap = 0.0
    for u in params.tolist():
        uv = pc.Value(u)
        gap = max(gap, c3.Value(u).Distance(surf.Value(uv.X(), uv.Y())))
    try:
        cos = Adaptor3d_CurveOnSurface(Geom2dAdaptor_Curve(pc, a, b), GeomAdaptor_Surface(surf))
        check = BRepLib_ValidateEdge(GeomAdaptor_Curve(c3, a, b), cos, True)
        check.SetExactMethod(True)
        check.Process()
        if check.IsDone():
            gap = max(gap, float(check.GetMaxDistance()))
    except Exception:  # the checker is a second opinion; the samples stand
        pass
    return gap


def _pcurve_gap(edge: TopoDS_Edge, face: TopoDS_Face, params: np.ndarray) -> float:
    """Largest distance between the 3-D curve of ``edge`` and its curve(s) on ``face``
    (both pcurves of a seam; ``inf`` when one is missing)."""
    c3 = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    surf = BRep_Tool.Surface_s(face)
    a, b = BRep_Tool.Range_s(edge)
    orientations = [edge]
    if BRep_Tool.IsClosed_s(edge, face):
        orientations.append(TopoDS.Edge_s(edge.Reversed()))
    gap = 0.0
    for e in orientations:
        pc = BRep_Tool.CurveOnSurface_s(e, face, 0.0, 0.0)
        if pc is None:
            return math.inf
        gap = max(gap, _gap_on_surface(c3, pc, surf, a, b, params))
    return gap


def _basis_surface(surf: Any) -> Any:
    while isinstance(surf, Geom_RectangularTrimmedSurface):
        surf = surf.BasisSurface()
    return surf


def _face_periods(face: TopoDS_Face) -> tuple[float, float]:
    """Periods of the face's surface in u and v (0: not periodic); a trimmed
    surface has those of its basis (projections may land a period away)."""
    surf = _basis_surface(BRep_Tool.Surface_s(face))
    pu = surf.UPeriod() if surf.IsUPeriodic() else 0.0
    pv = surf.VPeriod() if surf.IsVPeriodic() else 0.0
    return pu, pv


def _shift_to(pc: Any, ref: Any, face: TopoDS_Face, u: float) -> Any:
    """``pc`` moved by whole periods so that ``pc(u)`` is nearest to ``ref(u)`` (a copy)."""
    pu, pv = _face_periods(face)
    if (pu == 0.0 and pv == 0.0) or ref is None:
        return pc
    (rx, ry), q = ref(u)[0], pc.Value(u)
    du = round((rx - q.X()) / pu) * pu if pu else 0.0
    dv = round((ry - q.Y()) / pv) * pv if pv else 0.0
    if not (du or dv):
        return pc
    moved = pc.Copy()
    moved.Translate(gp_Vec2d(du, dv))
    return moved


#: Pcurves of rebuilt edges: each knot span of the new curve is cut into
#: :data:`PCURVE_SUBDIVISIONS` spans of the pcurve, with
#: :data:`PCURVE_SAMPLES_PER_SPAN` foot points inside each.
PCURVE_SUBDIVISIONS = 4
PCURVE_SAMPLES_PER_SPAN = 6
PCURVE_MAX_SPANS = 4000


def _old_pcurve_guess(old: TopoDS_Edge, face: TopoDS_Face, a: float, b: float):
    """``params -> (K, 2)`` start values from ``old``'s pcurve, its range mapped onto ``[a, b]``."""
    pc = BRep_Tool.CurveOnSurface_s(old, face, 0.0, 0.0)
    if pc is None:
        return None
    r0, r1 = BRep_Tool.Range_s(old, face)
    scale = (r1 - r0) / (b - a)
    return lambda u: np.array([pc.Value(r0 + (x - a) * scale).Coord() for x in np.atleast_1d(u).tolist()])


def _curve_points(crv: Geom_Curve, params: np.ndarray) -> np.ndarray:
    return np.array([crv.Value(u).Coord() for u in params.tolist()])


def surface_distances(
    points: np.ndarray, face: TopoDS_Face, guess: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Foot points ``(K, 2)`` on the face's surface of ``points (K, 3)`` and their distances ``(K,)``.

    On a plane the orthogonal projection, in closed form.  On other surfaces
    each point is projected by Newton steps from a start value
    (``ShapeAnalysis_Surface.NextValueOfUV``): ``guess[k]`` when given (the
    old pcurve), else the previous foot point; the foot point is then moved
    by whole periods next to the start value, so that the foot points of a
    periodic surface follow one branch.  The distances are the geometric
    distances of the points from the surface.
    """
    P = np.asarray(points, dtype=float)
    surf = BRep_Tool.Surface_s(face)
    basis = _basis_surface(surf)
    if isinstance(basis, Geom_Plane):
        ax = basis.Position()
        o, x, y, z = (np.array(v.Coord()) for v in (ax.Location(), ax.XDirection(), ax.YDirection(), ax.Direction()))
        d = P - o
        return np.column_stack([d @ x, d @ y]), np.abs(d @ z)
    sas = ShapeAnalysis_Surface(surf)
    periods = np.array(_face_periods(face))
    safe = np.where(periods > 0, periods, 1.0)
    uv = np.empty((P.shape[0], 2))
    dist = np.empty(P.shape[0])
    prev = None
    for k, (px, py, pz) in enumerate(P.tolist()):
        q3 = gp_Pnt(px, py, pz)
        start = gp_Pnt2d(*guess[k]) if guess is not None else prev
        q = sas.ValueOfUV(q3, 1e-10) if start is None else sas.NextValueOfUV(start, q3, 1e-10, -1.0)
        dist[k] = sas.Gap()
        uv[k] = q.X(), q.Y()
        if start is not None:
            ref = np.array([start.X(), start.Y()])
            uv[k] += np.where(periods > 0, np.round((ref - uv[k]) / safe), 0.0) * periods
        prev = gp_Pnt2d(uv[k, 0], uv[k, 1])
    return uv, dist


def _pcurve_params(knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Breaks of the pcurve (the curve's knots, each span cut in
    :data:`PCURVE_SUBDIVISIONS`) and the sample parameters (breaks and
    :data:`PCURVE_SAMPLES_PER_SPAN` points inside each span)."""
    br = np.unique(knots)
    sub = max(1, min(PCURVE_SUBDIVISIONS, PCURVE_MAX_SPANS // max(br.size - 1, 1)))
    f = np.linspace(0.0, 1.0, sub + 1)[:-1]
    breaks = np.r_[(br[:-1, None] + np.outer(np.diff(br), f)).ravel(), br[-1]]
    g = np.linspace(0.0, 1.0, PCURVE_SAMPLES_PER_SPAN + 2)[:-1]
    params = np.r_[(breaks[:-1, None] + np.outer(np.diff(breaks), g)).ravel(), breaks[-1]]
    return breaks, params


def _bspline2d(degree: int, t: np.ndarray, c: np.ndarray, w: np.ndarray | None = None) -> Any:
    knots, mults = np.unique(t, return_counts=True)
    poles = TColgp_Array1OfPnt2d(1, c.shape[0])
    for i, (x, y) in enumerate(c.tolist(), 1):
        poles.SetValue(i, gp_Pnt2d(x, y))
    if w is None:
        return Geom2d_BSplineCurve(poles, _real_array(knots), _int_array(mults), degree, False)
    return Geom2d_BSplineCurve(poles, _real_array(w), _real_array(knots), _int_array(mults), degree, False)


def _plane_pcurve(curve: BSplineCurve, face: TopoDS_Face) -> Any:
    """Exact pcurve on a plane: the orthogonal projection is affine, so the
    foot-point curve has the projected poles (and the same knots and weights)."""
    surf = _basis_surface(BRep_Tool.Surface_s(face))
    if not isinstance(surf, Geom_Plane):
        return None
    ax = surf.Position()
    o, x, y = (np.array(v.Coord()) for v in (ax.Location(), ax.XDirection(), ax.YDirection()))
    P = np.asarray(curve.poles, dtype=float)
    if P.shape[1] == 2:
        P = np.column_stack([P, np.zeros(P.shape[0])])
    uv = np.column_stack([(P - o) @ x, (P - o) @ y])
    try:
        return _bspline2d(curve.degree, np.asarray(curve.knots), uv, curve.weights)
    except Exception:
        return None


def _fit_pcurve(breaks: np.ndarray, params: np.ndarray, uv: np.ndarray, ends: np.ndarray) -> Any:
    """Least-squares cubic through the foot points, its end points fixed (same parameter).

    On the clamped knot vector of ``breaks`` (which holds the curve's knots,
    where the foot-point curve may lose smoothness) the first and last poles
    are ``ends`` (the old pcurve's end points, so that the wire stays closed
    in the parameter plane exactly as before) and the others minimise
    :math:`\\sum_k \\lVert c(u_k) - q_k \\rVert^2` (normal equations, banded).
    Written exactly as a ``Geom2d_BSplineCurve``.
    """
    import scipy.sparse.linalg as spla
    from scipy.interpolate import BSpline

    t = np.r_[np.full(3, breaks[0]), breaks, np.full(3, breaks[-1])]
    m = t.size - 4
    try:
        B = BSpline.design_matrix(np.array(params), t, 3).tocsc()
        c = np.zeros((m, 2))
        c[0], c[-1] = ends[0], ends[1]
        rhs = np.array(uv) - B[:, [0]] @ c[[0]] - B[:, [m - 1]] @ c[[m - 1]]
        Bf = B[:, 1 : m - 1]
        c[1 : m - 1] = spla.spsolve((Bf.T @ Bf).tocsc(), Bf.T @ rhs).reshape(m - 2, 2)
        if not np.all(np.isfinite(c)):
            return None
        return _bspline2d(3, t, c)
    except Exception:
        return None


def _occ_pcurve(geom: Geom_BSplineCurve, face: TopoDS_Face, tol: float) -> Any:
    """OpenCASCADE's own projection (``ShapeFix_Edge.FixAddPCurve``) on a scratch edge."""
    mk = BRepBuilderAPI_MakeEdge(geom)
    if not mk.IsDone():
        return None
    scratch = mk.Edge()
    BRep_Builder().UpdateEdge(scratch, tol)
    try:
        ShapeFix_Edge().FixAddPCurve(scratch, face, False, 0.0)
    except Exception:
        return None
    return BRep_Tool.CurveOnSurface_s(scratch, face, 0.0, 0.0)


def edge_surface_distance(edge: TopoDS_Edge, faces: Sequence[TopoDS_Face], n: int = 200) -> float:
    """Largest geometric distance of an edge's 3-D curve from its faces' surfaces (samples)."""
    if not faces:
        return 0.0
    crv, a, b = _edge_geometry(edge)
    params = np.linspace(a, b, n)
    pts = _curve_points(crv, params)
    fwd = TopoDS.Edge_s(edge.Oriented(TopAbs_FORWARD))
    out = 0.0
    for f in faces:
        guess = _old_pcurve_guess(fwd, f, a, b)
        out = max(out, float(surface_distances(pts, f, None if guess is None else guess(params))[1].max()))
    return out


def rebuild_edge(old: TopoDS_Edge, faces: Sequence[TopoDS_Face], curve: BSplineCurve) -> RebuiltEdge:
    """A replacement for edge ``old`` of a shape, on the new 3-D ``curve``.

    ``curve`` must run in the direction of ``old``'s underlying curve, from
    its first to its last vertex (its ends within the vertex tolerances).
    The new edge reuses ``old``'s vertices and gets, on each face, a pcurve
    with the same parameter as the 3-D curve:

    * on a plane, the exact one (projected poles);
    * else a least-squares cubic through foot points: samples :math:`C(u_k)`
      projected onto the surface starting from the old pcurve (which keeps the
      branch of a periodic surface), on the curve's knots subdivided, with the
      old pcurve's end points;
    * OpenCASCADE's projection (``ShapeFix_Edge.FixAddPCurve``, moved by whole
      periods onto the old pcurve) when that one is closer.

    The edge tolerance is raised to cover the measured gap between the 3-D
    curve and its pcurves.  Seam edges are refused.  The shared vertices are
    not touched (the curve keeps its end points).  Faces keep their surfaces.
    Everything is in global coordinates (``old`` and ``faces`` as ``TopExp``
    gives them, locations applied); :func:`replace_edges` puts the new edge
    in place.

    Raises
    ------
    CurveError
        When OpenCASCADE cannot make the edge or a pcurve.
    """
    geom = curve_to_geom(curve)
    fwd = TopoDS.Edge_s(old.Oriented(TopAbs_FORWARD))
    if any(BRep_Tool.IsClosed_s(fwd, f) for f in faces):
        raise CurveError("seam edges (where a closed surface meets itself) are not rebuilt")
    v1, v2 = TopExp.FirstVertex_s(fwd), TopExp.LastVertex_s(fwd)
    a, b = geom.FirstParameter(), geom.LastParameter()
    for v, u, name in ((v1, a, "first"), (v2, b, "last")):
        d = BRep_Tool.Pnt_s(v).Distance(geom.Value(u))
        tv = BRep_Tool.Tolerance_s(v)
        if d > tv:
            raise CurveError(f"the new curve's {name} point is {d:.3g} from the edge's vertex (tolerance {tv:.3g})")
    mk = BRepBuilderAPI_MakeEdge(geom, v1, v2, a, b)
    if not mk.IsDone():
        raise CurveError(f"OpenCASCADE could not make the new edge on the old vertices (error {mk.Error()})")
    new = mk.Edge()
    builder = BRep_Builder()
    old_tol = max(BRep_Tool.Tolerance_s(fwd), 1e-7)
    builder.UpdateEdge(new, old_tol)
    breaks, params = _pcurve_params(np.asarray(curve.knots))
    pts = np.asarray(curve(params), dtype=float)
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(pts.shape[0])])
    check = _samples(geom)
    surf_dist, gap = 0.0, 0.0
    for face in faces:
        surf = BRep_Tool.Surface_s(face)
        guess = _old_pcurve_guess(fwd, face, a, b)
        uv, dist = surface_distances(pts, face, None if guess is None else guess(params))
        d = float(dist.max())
        surf_dist = max(surf_dist, d)
        candidates = [_plane_pcurve(curve, face)]
        if candidates[0] is None:
            ends = uv[[0, -1]] if guess is None else guess(np.array([a, b]))
            candidates = [_fit_pcurve(breaks, params, uv, ends)]
        best, best_gap = None, math.inf
        for pc in candidates:
            if pc is not None:
                g = _gap_on_surface(geom, pc, surf, a, b, check)
                if g < best_gap:
                    best, best_gap = pc, g
        if best_gap > 1.5 * d + 1e-7:  # not as close as the foot points: try OpenCASCADE's projection
            pc = _occ_pcurve(geom, face, old_tol)
            if pc is not None:
                pc = _shift_to(pc, guess, face, a)
                g = _gap_on_surface(geom, pc, surf, a, b, check)
                if g < best_gap:
                    best, best_gap = pc, g
        if best is None:
            raise CurveError("OpenCASCADE could not project the new curve onto a face")
        builder.UpdateEdge(new, best, face, old_tol)
        gap = max(gap, best_gap)
    tol = max(old_tol, gap * 1.01 + 1e-9) if faces else old_tol
    builder.UpdateEdge(new, tol)
    return RebuiltEdge(new, float(gap), float(tol), surf_dist)


def replace_edges(shape: TopoDS_Shape, replacements: dict[int, tuple[TopoDS_Edge, TopoDS_Edge]]) -> TopoDS_Shape:
    """Rebuild ``shape`` with edges replaced (``{index: (old, new)}``, both forward).

    Faces, wires and shells that hold a replaced edge are rebuilt on the same
    surfaces; everything else is shared with ``shape``.
    """
    if not replacements:
        return shape
    rs = BRepTools_ReShape()
    for old, new in replacements.values():
        rs.Replace(old.Oriented(TopAbs_FORWARD), new.Oriented(TopAbs_FORWARD))
    try:
        return rs.Apply(shape)
    except Exception as err:
        raise CurveError(f"OpenCASCADE could not rebuild the shape: {err}") from err


def faces_after(shape: TopoDS_Shape, replacements: dict[int, tuple[TopoDS_Edge, TopoDS_Edge]],
                faces: Sequence[TopoDS_Face]) -> list[TopoDS_Shape]:
    """The given faces rebuilt with the replacements (to check them one by one)."""
    rs = BRepTools_ReShape()
    for old, new in replacements.values():
        rs.Replace(old.Oriented(TopAbs_FORWARD), new.Oriented(TopAbs_FORWARD))
    return [rs.Apply(f) for f in faces]


# --------------------------------------------------------------- demo output
def write_curves_step(curves: Sequence[BSplineCurve], path: str | Path) -> None:
    """Write curves as edges of one compound to a STEP file (atomically).

    2-D curves lie in the plane ``z = 0``.  Used by ``sketchwb demo``.
    """
    if len(curves) == 0:
        raise CurveError("no curves to write")
    comp = TopoDS_Compound()
    builder = BRep_Builder()
    builder.MakeCompound(comp)
    for c in curves:
        builder.Add(comp, make_edge(c))
    fmt = shape_format(path)
    if fmt != "STEP":
        raise CurveError(f"write_curves_step writes STEP files (.step, .stp); got {Path(path).name}")
    write_shape(comp, path)
