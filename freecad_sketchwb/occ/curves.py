"""Curves and edges: core :class:`~sketchwb_core.bspline.BSplineCurve` <-> OpenCASCADE.

:func:`to_geometry` and :func:`from_geometry` convert exactly between the
core :class:`~sketchwb_core.bspline.BSplineCurve` and ``Geom_BSplineCurve``: the flat,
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

Other edges (:func:`convert_edge`): lines, circles, ellipses, hyperbolas,
parabolas and Bezier curves have an exact B-spline form
(``GeomConvert.CurveToBSplineCurve``: polynomial for lines and Bezier curves,
rational for conics); offset curves and anything else have none and are
approximated (``GeomConvert_ApproxCurve``, its error then measured here at
equal parameters, since OpenCASCADE's own estimate can be far too low) only
when the caller states a tolerance ``approx_tol``; otherwise they are refused
with a message naming the curve type.

Edges: :func:`to_edge` makes a ``TopoDS_Edge`` of a core curve,
:func:`split_edge` cuts a B-spline edge exactly, :func:`as_topods_edge` and
:func:`wrap_like` unwrap and rewrap build123d and cadquery edges.

The OCC array builders (:func:`pnt_array`, :func:`real_array`,
:func:`int_array`), :func:`edge_geometry` (the untrimmed 3-D curve of an edge
and its range) and :func:`curve_points` serve the other modules of the bridge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeVertex
from OCP.Geom import (
    Geom_BezierCurve,
    Geom_BSplineCurve,
    Geom_Circle,
    Geom_Curve,
    Geom_Ellipse,
    Geom_Hyperbola,
    Geom_Line,
    Geom_Parabola,
    Geom_TrimmedCurve,
)
from OCP.GeomAbs import GeomAbs_C2
from OCP.GeomConvert import GeomConvert, GeomConvert_ApproxCurve
from OCP.gp import gp_Pnt
from OCP.Precision import Precision
from OCP.TColgp import TColgp_Array1OfPnt
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD, TopAbs_REVERSED
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Shape

from sketchwb_core.bspline import BSplineCurve, CurveError

__all__ = [
    "EdgeConversion",
    "MAX_OCC_DEGREE",
    "APPROX_MAX_SEGMENTS",
    "APPROX_MAX_DEGREE",
    "as_topods_edge",
    "wrap_like",
    "to_geometry",
    "from_geometry",
    "convert_edge",
    "to_edge",
    "split_edge",
    "edge_geometry",
    "curve_points",
    "pnt_array",
    "real_array",
    "int_array",
]

#: Highest degree a ``Geom_BSplineCurve`` accepts (``Geom_BSplineCurve::MaxDegree()``).
MAX_OCC_DEGREE = 25
#: Curve types with an exact B-spline form (``GeomConvert.CurveToBSplineCurve``).
_EXACT_KINDS = (Geom_Line, Geom_Circle, Geom_Ellipse, Geom_Hyperbola, Geom_Parabola, Geom_BezierCurve)
#: Approximation of curves without an exact form: ``GeomConvert_ApproxCurve`` limits.
APPROX_MAX_SEGMENTS = 200
APPROX_MAX_DEGREE = 9


def as_topods_edge(obj: Any) -> TopoDS_Edge:
    """The ``TopoDS_Edge`` of a build123d Edge, a cadquery Edge or a raw edge.

    Raises
    ------
    CurveError
        For anything that is not an edge (a wire, a face, a number ...), and
        for a null edge (``TopoDS_Edge()``, an edge object that wraps nothing):
        OpenCASCADE would crash on it.
    """
    raw = getattr(obj, "wrapped", obj)
    if isinstance(raw, TopoDS_Shape) and raw.IsNull():
        raise CurveError(
            f"expected an edge, got a null {type(raw).__name__} (an empty shape that holds no edge)"
        )
    if isinstance(raw, TopoDS_Shape) and raw.ShapeType() == TopAbs_EDGE:
        return raw if isinstance(raw, TopoDS_Edge) else TopoDS.Edge_s(raw)
    kind = type(obj).__name__
    if isinstance(raw, TopoDS_Shape):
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
    edge = as_topods_edge(edge)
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


def pnt_array(P: np.ndarray) -> TColgp_Array1OfPnt:
    arr = TColgp_Array1OfPnt(1, P.shape[0])
    for i, (x, y, z) in enumerate(P.tolist(), 1):
        arr.SetValue(i, gp_Pnt(x, y, z))
    return arr


def real_array(v: Sequence[float]) -> TColStd_Array1OfReal:
    arr = TColStd_Array1OfReal(1, len(v))
    for i, x in enumerate(v, 1):
        arr.SetValue(i, float(x))
    return arr


def int_array(v: Sequence[int]) -> TColStd_Array1OfInteger:
    arr = TColStd_Array1OfInteger(1, len(v))
    for i, x in enumerate(v, 1):
        arr.SetValue(i, int(x))
    return arr


def curve_points(crv: Geom_Curve, params: np.ndarray) -> np.ndarray:
    return np.array([crv.Value(u).Coord() for u in params.tolist()])


def to_geometry(curve: BSplineCurve) -> Geom_BSplineCurve:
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
                pnt_array(P), real_array(knots), int_array(mults), curve.degree, False
            )
        return Geom_BSplineCurve(
            pnt_array(P), real_array(curve.weights), real_array(knots), int_array(mults), curve.degree, False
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


def from_geometry(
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
class EdgeConversion:
    """The core curve of an edge and how it was obtained (:func:`convert_edge`).

    ``kind`` is the OpenCASCADE curve type (``"BSplineCurve"``, ``"Line"``,
    ``"Circle"``, ...); ``exact`` is False only for an approximation, whose
    largest error (measured at equal parameters on a dense grid) is
    ``deviation``.
    ``range`` is the edge's parameter range on its own curve; for B-spline
    edges the core curve has exactly this domain.
    """

    curve: BSplineCurve
    kind: str
    exact: bool
    deviation: float
    range: tuple[float, float]
    periodic: bool
    trimmed: bool
    reversed: bool


def edge_geometry(edge: TopoDS_Edge) -> tuple[Geom_Curve, float, float]:
    """The untrimmed 3-D curve of an edge (location applied) and the edge's range on it."""
    edge = as_topods_edge(edge)
    if BRep_Tool.Degenerated_s(edge):
        raise CurveError("the edge is degenerated (a point on a surface pole): it has no 3-D curve")
    crv = BRep_Tool.Curve_s(edge, 0.0, 0.0)  # location applied
    if crv is None:
        raise CurveError("the edge has no 3-D curve (only curves on surfaces)")
    u0, u1 = BRep_Tool.Range_s(edge)
    while isinstance(crv, Geom_TrimmedCurve):
        crv = crv.BasisCurve()
    return crv, float(u0), float(u1)


def convert_edge(edge: Any, approx_tol: float | None = None) -> EdgeConversion:
    """The core curve of an edge, exact whenever possible.

    B-spline edges are converted exactly on the edge's range (a trimmed edge
    gives the used part only, a periodic curve is unperiodized); lines,
    conics and Bezier curves exactly through their B-spline form; other
    curves (offset curves, ...) only approximated within ``approx_tol``, the
    error measured at equal parameters.

    Parameters
    ----------
    edge : build123d Edge, cadquery Edge or TopoDS_Edge
        The edge; its orientation is reported, not applied.
    approx_tol : float, optional
        Allowed error for curves without an exact B-spline form (offset
        curves, ...); without it those are refused.

    Returns
    -------
    EdgeConversion
        The curve runs in the direction of the edge's underlying curve (a
        reversed edge says so in ``reversed``); ``kind`` names the
        OpenCASCADE curve type, ``exact`` and ``deviation`` say whether and by
        how much it was approximated.

    Raises
    ------
    CurveError
        When ``edge`` is not an edge, is degenerated, has no 3-D curve or an
        infinite one; when its curve has no exact form and ``approx_tol`` is
        not given (or not a positive distance), or cannot be approximated
        within it; when OpenCASCADE fails to convert it.

    Examples
    --------
    >>> import build123d as bd
    >>> from freecad_sketchwb import occ
    >>> conv = occ.convert_edge(bd.Edge.make_line((0, 0, 0), (3, 4, 0)))
    >>> conv.kind, conv.exact, conv.curve.degree
    ('Line', True, 1)
    """
    e = as_topods_edge(edge)
    crv, u0, u1 = edge_geometry(e)
    rev = e.Orientation() == TopAbs_REVERSED
    kind = type(crv).__name__.replace("Geom_", "")
    if isinstance(crv, Geom_BSplineCurve):
        a, b = crv.FirstParameter(), crv.LastParameter()
        eps = 1e-13 * max(1.0, abs(a), abs(b))
        trimmed = u0 > a + eps or u1 < b - eps or u0 < a - eps or u1 > b + eps
        return EdgeConversion(from_geometry(crv, u0, u1), kind, True, 0.0, (u0, u1), crv.IsPeriodic(), trimmed, rev)
    if Precision.IsInfinite_s(u0) or Precision.IsInfinite_s(u1) or not (math.isfinite(u0) and math.isfinite(u1)):
        raise CurveError(f"the edge's {kind} is infinite ({u0}, {u1}); it has no B-spline form")
    piece = Geom_TrimmedCurve(crv, u0, u1)
    if isinstance(crv, _EXACT_KINDS):
        try:
            bs = GeomConvert.CurveToBSplineCurve_s(piece)
        except Exception as err:
            raise CurveError(f"OpenCASCADE could not convert the {kind} to a B-spline: {err}") from err
        return EdgeConversion(from_geometry(bs), kind, True, 0.0, (u0, u1), False, False, rev)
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
    approx = from_geometry(app.Curve())
    # GeomConvert's own error estimate can be far too low: measure at equal
    # parameters (the approximation keeps the curve's parametrisation).
    u = np.linspace(u0, u1, int(min(20000, max(2000, 20 * approx.n_poles))))
    err = float(np.max(np.linalg.norm(approx(u) - curve_points(piece, u), axis=1)))
    if err > tol:
        raise CurveError(f"the {kind} cannot be approximated within {tol:g} (best: {err:.3g})")
    return EdgeConversion(approx, kind, False, err, (u0, u1), False, False, rev)


def to_edge(curve: BSplineCurve) -> TopoDS_Edge:
    """A new ``TopoDS_Edge`` on the exact OCC form of ``curve`` (whole domain).

    Parameters
    ----------
    curve : BSplineCurve
        A core curve of degree at most :data:`MAX_OCC_DEGREE`; 2-D poles lie
        in the plane ``z = 0``.

    Returns
    -------
    TopoDS_Edge
        An edge on :func:`to_geometry` of ``curve``, from ``curve(a)`` to
        ``curve(b)`` on its domain ``[a, b]``; :func:`wrap_like` turns it into
        a build123d or cadquery edge.

    Raises
    ------
    CurveError
        When ``curve`` is not a core curve, its degree is too high, or
        OpenCASCADE refuses the curve or the edge.

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> from freecad_sketchwb import occ
    >>> curve = BSplineCurve(1, np.array([0.0, 0.0, 1.0, 1.0]), np.array([[0.0, 0.0], [3.0, 4.0]]))
    >>> occ.convert_edge(occ.to_edge(curve)).curve.poles.tolist()
    [[0.0, 0.0, 0.0], [3.0, 4.0, 0.0]]
    """
    geom = to_geometry(curve)
    mk = BRepBuilderAPI_MakeEdge(geom)
    if not mk.IsDone() or mk.Edge().IsNull():
        raise CurveError(f"OpenCASCADE could not make an edge of {curve!r} (error {mk.Error()})")
    return mk.Edge()


def split_edge(edge: Any, params: Sequence[float]) -> list[TopoDS_Edge]:
    """Cut an edge at parameters of its own curve, exactly.

    Each piece is a ``Segment`` of a copy of the edge's curve (knot insertion);
    neighbouring pieces share a new vertex.  Only B-spline edges are taken.
    Returns the pieces in the curve's direction, each oriented like ``edge``.
    """
    e = as_topods_edge(edge)
    crv, u0, u1 = edge_geometry(e)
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
    ends = TopExp.FirstVertex_s(fwd), TopExp.LastVertex_s(fwd)
    if any(v.IsNull() for v in ends):
        raise CurveError("split_edge needs an edge with both end vertices; this one lacks one")
    verts = [ends[0]]
    for c in cuts:
        verts.append(BRepBuilderAPI_MakeVertex(crv.Value(float(c))).Vertex())
    verts.append(ends[1])
    bounds = np.r_[u0, cuts, u1]
    pieces = []
    for k in range(bounds.size - 1):
        g = _trimmed_copy(crv, bounds[k], bounds[k + 1])
        if g is crv:
            g = crv.Copy()
        mk = BRepBuilderAPI_MakeEdge(g, verts[k], verts[k + 1], g.FirstParameter(), g.LastParameter())
        if not mk.IsDone() or mk.Edge().IsNull():
            raise CurveError(f"OpenCASCADE could not make piece {k} of the split edge (error {mk.Error()})")
        piece = mk.Edge()
        if e.Orientation() == TopAbs_REVERSED:
            piece = TopoDS.Edge_s(piece.Reversed())
        pieces.append(piece)
    return pieces

