"""Curves between sketchwb's core and FreeCAD's Part: the only module converting them.

* :func:`to_geometry` / :func:`from_geometry` - a core
  :class:`~sketchwb_core.bspline.BSplineCurve` and a ``Part.BSplineCurve`` carry the same
  data (degree, distinct knots with multiplicities, poles, weights); both ways
  are exact, bit for bit.  Core curves in the plane (poles ``(n, 2)``) live in
  the XY plane (``z = 0``); 3-D poles are kept as they are.
* :func:`convert_edge` - any ``Part.Edge``: B-spline and Bezier edges (trimmed
  or not) and straight lines exactly; circles, ellipses, parabolas and
  hyperbolas exactly as rational curves (``Edge.toNurbs``, the standard conic
  NURBS); every other curve type (offset curves, ...) is approximated
  (``toNurbs``, then ``approximateBSpline``) and accepted only within a stated
  tolerance, measured, else refused with a :class:`~sketchwb_core.bspline.CurveError`.
* :func:`convert_edges` - a chain of edges (a wire, or edges picked one by one
  in any order and direction) joined into one curve: pieces brought to a
  common degree (exact degree elevation in OCC), laid end to end on
  chord-length parameter ranges, glued with knots of multiplicity ``degree``
  (C0, exact).

Tolerances: :data:`APPROX_REL_TOL` times the edge length (at least
:data:`ABS_TOL`, FreeCAD's ``Precision::Confusion``) for approximations;
:data:`GAP_REL_TOL` of the chain length for the gaps between edges.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Sequence

import numpy as np

import FreeCAD
import Part

from sketchwb_core.bspline import BSplineCurve, CurveError
from sketchwb_core.distance_estimate import estimate_point_distances

__all__ = [
    "EdgeConversion",
    "to_geometry",
    "to_edge",
    "from_geometry",
    "pole_array",
    "convert_edge",
    "convert_edges",
    "convert_geometry",
    "chain_edges",
    "join_curves",
    "shape_points",
    "vector_list",
    "is_line_edge",
    "chain_vertices",
    "chain_samples",
    "APPROX_REL_TOL",
    "ABS_TOL",
    "GAP_REL_TOL",
    "EXACT_TYPES",
]

#: FreeCAD's Precision::Confusion (mm): the smallest distance told apart.
ABS_TOL = 1e-7
#: Approximated conversions must stay within this fraction of the edge length.
APPROX_REL_TOL = 1e-6
#: Gaps between the edges of a chain: at most this fraction of the chain length.
GAP_REL_TOL = 1e-6
#: Samples used to measure the deviation of an approximated conversion.
DEVIATION_SAMPLES = 257
#: Curve types converted exactly (B-spline data of the same curve).
EXACT_TYPES = (
    "BSplineCurve",
    "BezierCurve",
    "Line",
    "LineSegment",
    "Circle",
    "ArcOfCircle",
    "Ellipse",
    "ArcOfEllipse",
    "Parabola",
    "ArcOfParabola",
    "Hyperbola",
    "ArcOfHyperbola",
)


@dataclass(frozen=True)
class EdgeConversion:
    """A converted edge or chain: the curve and how it was obtained."""

    curve: BSplineCurve
    exact: bool
    deviation: float
    kind: str

    def describe(self) -> str:
        how = "exact" if self.exact else f"approximated, deviation {self.deviation:.3g} mm"
        return f"{self.kind} ({how})"


# ---------------------------------------------------------------- core <-> Part
def _vectors(poles: np.ndarray) -> list:
    P = np.asarray(poles, dtype=float)
    if P.shape[1] == 2:
        return [FreeCAD.Vector(float(x), float(y), 0.0) for x, y in P]
    return [FreeCAD.Vector(float(x), float(y), float(z)) for x, y, z in P]


def to_geometry(curve: BSplineCurve) -> "Part.BSplineCurve":
    """The same curve as a non-periodic ``Part.BSplineCurve`` (exact).

    Weights are passed through when the core curve has them (even if all
    equal), so that :func:`from_geometry` gives back the same data.
    """
    knots, mults = curve.unique_knots()
    weights = None if curve.weights is None else [float(w) for w in curve.weights]
    bs = Part.BSplineCurve()
    try:
        bs.buildFromPolesMultsKnots(
            _vectors(curve.poles),
            [int(m) for m in mults],
            [float(k) for k in knots],
            False,
            int(curve.degree),
            weights,
            False,
        )
    except Part.OCCError as err:
        raise CurveError(f"OpenCASCADE refused the B-spline ({curve!r}): {err}") from err
    return bs


def to_edge(curve: BSplineCurve) -> "Part.Edge":
    """An edge on :func:`to_geometry` over the whole parameter range."""
    return to_geometry(curve).toShape()


def from_geometry(
    bs: "Part.BSplineCurve",
    first: float | None = None,
    last: float | None = None,
    dim: int | None = None,
) -> BSplineCurve:
    """A core curve from a ``Part.BSplineCurve`` (exact).

    Parameters
    ----------
    bs : Part.BSplineCurve
        Not modified (a copy is segmented or made non-periodic when needed).
    first, last : float, optional
        Parameter range of an edge on ``bs``; the curve is cut to it
        (``Part.BSplineCurve.segment``, exact knot insertion).
    dim : {None, 2, 3}
        ``2``: poles in the XY plane, returned ``(n, 2)`` (refused if some
        ``z != 0``); ``3``: ``(n, 3)``; ``None``: 2 when every ``z`` is exactly 0.
    """
    c = bs.copy()
    f0, l0 = c.FirstParameter, c.LastParameter
    a = f0 if first is None else float(first)
    b = l0 if last is None else float(last)
    if b <= a:
        raise CurveError(f"empty parameter range [{a}, {b}]")
    if c.isPeriodic():
        if (a, b) != (f0, l0):
            c.segment(a, b)  # also opens the curve (a range across the seam works too)
        else:
            c.setNotPeriodic()
    elif a > f0 or b < l0:
        if a < f0 - 1e-12 * (l0 - f0) or b > l0 + 1e-12 * (l0 - f0):
            raise CurveError(f"parameter range [{a}, {b}] is outside the curve's [{f0}, {l0}]")
        c.segment(max(a, f0), min(b, l0))
    m = c.getMultiplicities()
    if min(m[0], m[-1]) < c.Degree + 1:  # OCC's opened periodic curves are not clamped
        c.segment(c.FirstParameter, c.LastParameter)
    knots = np.repeat(np.array(c.getKnots(), dtype=float), np.array(c.getMultiplicities(), dtype=int))
    weights = np.array(c.getWeights(), dtype=float) if c.isRational() else None
    return BSplineCurve(int(c.Degree), knots, pole_array(c, dim), weights)


def pole_array(bs: "Part.BSplineCurve", dim: int | None = None) -> np.ndarray:
    """The poles of ``bs`` as ``(n, 2)`` or ``(n, 3)`` numbers (``dim`` as in :func:`from_geometry`)."""
    poles = np.array([[v.x, v.y, v.z] for v in bs.getPoles()], dtype=float)
    flat = bool(np.all(poles[:, 2] == 0.0))
    if dim is None:
        dim = 2 if flat else 3
    if dim == 2:
        if not flat:
            raise CurveError("the curve is not in the XY plane (some poles have z != 0)")
        return poles[:, :2]
    if dim != 3:
        raise CurveError(f"dim must be 2, 3 or None, got {dim!r}")
    return poles


# ------------------------------------------------------------------ edges
def _tolerance(edge: "Part.Edge", tolerance: float | None) -> float:
    if tolerance is not None:
        return float(tolerance)
    return max(ABS_TOL, APPROX_REL_TOL * float(edge.Length))


def _edge_deviation(edge: "Part.Edge", curve: BSplineCurve, n: int = DEVIATION_SAMPLES) -> float:
    """Two-sided distance between an edge and a curve, from ``n`` samples of each:
    curve samples projected onto the edge by OCC, edge samples onto the curve."""
    a, b = curve.domain
    P = curve(np.linspace(a, b, n))
    if P.shape[1] == 2:
        P = np.c_[P, np.zeros(n)]
    d1 = max(edge.distToShape(Part.Vertex(FreeCAD.Vector(*map(float, p))))[0] for p in P)
    Q = np.array([[v.x, v.y, v.z] for v in edge.discretize(Number=n)])
    if curve.dim == 2:
        Q = Q[:, :2]
    d2 = float(estimate_point_distances(Q, curve).max())
    return float(max(d1, d2))


def convert_edge(edge: "Part.Edge", tolerance: float | None = None, dim: int | None = None) -> EdgeConversion:
    """Convert one edge to a core curve, traversed in the edge's direction.

    Parameters
    ----------
    edge : Part.Edge
    tolerance : float, optional
        Largest accepted deviation (mm) of an approximated conversion; default
        :data:`APPROX_REL_TOL` times the edge length, at least :data:`ABS_TOL`.
    dim : {None, 2, 3}
        See :func:`from_geometry`.

    Raises
    ------
    CurveError
        Degenerate edges, and curves that cannot be approximated within the
        tolerance.
    """
    if not isinstance(edge, Part.Edge):
        raise CurveError(f"expected an edge, got a {getattr(edge, 'ShapeType', type(edge).__name__)}")
    if edge.isNull() or edge.Length <= 0.0:
        raise CurveError("the edge is degenerate (zero length)")
    geom = edge.Curve
    kind = type(geom).__name__
    a, b = float(edge.FirstParameter), float(edge.LastParameter)
    if kind in ("Line", "LineSegment"):
        P0, P1 = edge.valueAt(a), edge.valueAt(b)
        poles = np.array([[P0.x, P0.y, P0.z], [P1.x, P1.y, P1.z]])
        if dim == 2 or (dim is None and np.all(poles[:, 2] == 0.0)):
            if np.any(poles[:, 2] != 0.0):
                raise CurveError("the curve is not in the XY plane (some poles have z != 0)")
            poles = poles[:, :2]
        crv = BSplineCurve(1, [a, a, b, b], poles)
        conv = EdgeConversion(crv, True, 0.0, kind)
    elif kind == "BSplineCurve":
        conv = EdgeConversion(from_geometry(geom, a, b, dim), True, 0.0, kind)
    elif kind == "BezierCurve":
        conv = EdgeConversion(from_geometry(geom.toBSpline(a, b), dim=dim), True, 0.0, kind)
    elif kind in EXACT_TYPES:
        conv = EdgeConversion(_from_nurbs_edge(edge, dim), True, 0.0, kind)
    else:
        conv = _approximate(edge, kind, _tolerance(edge, tolerance), dim)
    if edge.Orientation == "Reversed":
        conv = EdgeConversion(conv.curve.reversed(), conv.exact, conv.deviation, conv.kind)
    return conv


def _from_nurbs_edge(edge: "Part.Edge", dim: int | None) -> BSplineCurve:
    try:
        nurbs = edge.toNurbs().Edges
    except Part.OCCError as err:
        raise CurveError(f"OpenCASCADE could not convert the {type(edge.Curve).__name__} edge: {err}") from err
    if len(nurbs) != 1 or type(nurbs[0].Curve).__name__ != "BSplineCurve":
        raise CurveError(f"OpenCASCADE did not give one B-spline for the {type(edge.Curve).__name__} edge")
    e = nurbs[0]
    # toNurbs keeps the edge's orientation; orientation is applied by the caller.
    return from_geometry(e.Curve, e.FirstParameter, e.LastParameter, dim)


def _approximate(edge: "Part.Edge", kind: str, tol: float, dim: int | None) -> EdgeConversion:
    """``toNurbs`` first, then ``approximateBSpline``; the first within ``tol`` wins."""
    tried = []

    def _approx() -> BSplineCurve:
        trimmed = edge.Curve.trim(edge.FirstParameter, edge.LastParameter)
        bs = trimmed.approximateBSpline(tol / 2.0, 1000, 7, "C2")
        return from_geometry(bs, dim=dim)

    candidates = [("toNurbs", lambda: _from_nurbs_edge(edge, dim))]
    candidates.append(("approximateBSpline", _approx))
    for name, make in candidates:
        try:
            crv = make()
        except (CurveError, Part.OCCError, RuntimeError) as err:
            tried.append(f"{name} failed ({err})")
            continue
        dev = _edge_deviation(edge, crv)  # geometric: orientation plays no part
        if dev <= tol:
            return EdgeConversion(crv, False, dev, kind)
        tried.append(f"{name} deviates by {dev:.3g}")
    raise CurveError(
        f"cannot convert the {kind} edge to a B-spline within {tol:.3g} mm ({'; '.join(tried)}); "
        "convert it by hand (Part > Convert to NURBS) or select B-spline, line or conic edges"
    )


def convert_geometry(geometry: "Part.Geometry", tolerance: float | None = None, dim: int | None = None) -> EdgeConversion:
    """Convert a ``Part.Geometry`` (e.g. an element of ``Sketch.Geometry``, in the
    sketch's own coordinates) through its edge."""
    try:
        edge = geometry.toShape()
    except (AttributeError, Part.OCCError) as err:
        raise CurveError(f"a {type(geometry).__name__} geometry has no edge: {err}") from err
    return convert_edge(edge, tolerance, dim)


# ------------------------------------------------------------------ chains
def _ends(edge: "Part.Edge") -> tuple[np.ndarray, np.ndarray]:
    """Start and end vertex of the edge in its own direction (orientation respected);
    the vertices' stored points, so a polygon gives back its exact corners."""
    p, q = edge.firstVertex(True).Point, edge.lastVertex(True).Point
    return np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z])


def chain_edges(edges: Sequence["Part.Edge"], gap_tol: float | None = None) -> list[tuple["Part.Edge", bool]]:
    """Order edges into one chain: ``[(edge, flip), ...]`` where ``flip`` says the
    edge is traversed against its own direction.

    Edges may come in any order and direction.  Raises a CurveError when they
    do not form a single open or closed chain (a branch, or a gap larger than
    ``gap_tol``, default :data:`GAP_REL_TOL` of the total length).  End points
    are matched through a k-d tree, so a polyline of many segments chains in
    about linear time.
    """
    edges = list(edges)
    if not edges:
        raise CurveError("no edges given")
    if len(edges) == 1:
        return [(edges[0], False)]
    total = sum(float(e.Length) for e in edges)
    tol = max(ABS_TOL, GAP_REL_TOL * total) if gap_tol is None else float(gap_tol)
    from scipy.spatial import cKDTree

    ends = [_ends(e) for e in edges]
    pts = np.array([p for s, e in ends for p in (s, e)], dtype=float)  # row 2 j + side
    tree = cKDTree(pts)
    # (edge, side) of every end point within tol of each end point, in edge order (start first)
    near = [sorted(divmod(int(r), 2) for r in rows) for rows in tree.query_ball_point(pts, tol, p=2.0)]

    # a chain start: an edge end touched by no other edge (else: closed, take edge 0)
    start = None
    for row, hits in enumerate(near):
        i = row // 2
        if not any(j != i for j, _side in hits):
            start = (i, row % 2 == 1)
            break
    if start is None:
        start = (0, False)
    order = [start]
    used = {start[0]}
    cur_row = 2 * start[0] + (0 if start[1] else 1)
    while len(used) < len(edges):
        nxt = next(((j, side == 1) for j, side in near[cur_row] if j not in used), None)
        if nxt is None:
            raise CurveError(
                f"the {len(edges)} edges do not form one chain: after {len(order)} connected edges "
                f"no edge starts within {tol:.3g} mm of the chain's end; select edges that meet end to end"
            )
        order.append(nxt)
        used.add(nxt[0])
        cur_row = 2 * nxt[0] + (0 if nxt[1] else 1)
    return [(edges[i], flip) for i, flip in order]


def _elevated(curve: BSplineCurve, degree: int) -> BSplineCurve:
    if curve.degree == degree:
        return curve
    bs = to_geometry(curve)
    bs.increaseDegree(int(degree))
    return from_geometry(bs, dim=curve.dim)


def _as_dim(curve: BSplineCurve, dim: int) -> BSplineCurve:
    if curve.dim == dim:
        return curve
    P = np.c_[curve.poles, np.zeros(curve.n_poles)]
    return BSplineCurve(curve.degree, curve.knots, P, curve.weights)


def _length(c: BSplineCurve) -> float:
    P = c.sample(max(64, 8 * c.n_poles))
    return float(np.sum(np.linalg.norm(np.diff(P, axis=0), axis=1)))


def join_curves(curves: Sequence[BSplineCurve], gap_tol: float | None = None) -> BSplineCurve:
    """Join curves laid end to end into one curve, exactly.

    Every piece is raised to the highest degree ``p`` (exact), mapped to the
    parameter range ``[s_i, s_{i+1}]`` with ``s`` the cumulative chord length,
    and glued with a knot of multiplicity ``p`` (C0): the pieces' poles are
    concatenated, the shared pole is the mean of the two touching end poles
    (they differ by at most ``gap_tol``).  Rational pieces keep their shape as
    the weights of each piece are scaled by one constant so the shared weights
    agree.
    """
    curves = list(curves)
    if not curves:
        raise CurveError("no curves to join")
    if len(curves) == 1:
        return curves[0]
    p = max(c.degree for c in curves)
    dim = max(c.dim for c in curves)
    pieces = [_as_dim(_elevated(c, p), dim) for c in curves]
    lengths = np.array([_length(c) for c in pieces])
    total = float(lengths.sum())
    tol = max(ABS_TOL, GAP_REL_TOL * total) if gap_tol is None else float(gap_tol)
    rational = any(c.weights is not None for c in pieces)
    s = np.concatenate([[0.0], np.cumsum(np.maximum(lengths, 1e-300))])
    knots = [np.full(p + 1, s[0])]
    poles = [np.array(pieces[0].poles)]
    w_prev = np.ones(pieces[0].n_poles) if pieces[0].weights is None else np.array(pieces[0].weights)
    weights = [w_prev]
    for i, c in enumerate(pieces):
        a, b = c.domain
        inner = c.knots[p + 1 : -p - 1]
        knots.append(s[i] + (inner - a) * ((s[i + 1] - s[i]) / (b - a)))
        if i + 1 < len(pieces):
            knots.append(np.full(p, s[i + 1]))
            nxt = pieces[i + 1]
            gap = float(np.linalg.norm(poles[-1][-1] - nxt.poles[0]))
            if gap > tol:
                raise CurveError(f"curves {i} and {i + 1} do not meet: gap {gap:.3g} > {tol:.3g}")
            poles[-1][-1] = 0.5 * (poles[-1][-1] + nxt.poles[0])
            poles.append(np.array(nxt.poles[1:]))
            w = np.ones(nxt.n_poles) if nxt.weights is None else np.array(nxt.weights)
            w = w * (weights[-1][-1] / w[0])
            weights.append(w[1:])
    knots.append(np.full(p + 1, s[-1]))
    W = np.concatenate(weights) if rational else None
    return BSplineCurve(p, np.concatenate(knots), np.vstack(poles), W)


def convert_edges(
    edges: Iterable["Part.Edge"], tolerance: float | None = None, dim: int | None = None
) -> EdgeConversion:
    """Chain the edges (:func:`chain_edges`), convert each (:func:`convert_edge`)
    and join them (:func:`join_curves`) into one curve."""
    chain = chain_edges(list(edges))
    convs = []
    for edge, flip in chain:
        c = convert_edge(edge, tolerance, dim=3)
        convs.append(EdgeConversion(c.curve.reversed() if flip else c.curve, c.exact, c.deviation, c.kind))
    curve = join_curves([c.curve for c in convs])
    if dim is None or dim == 2:
        flat = bool(np.all(curve.poles[:, 2] == 0.0))
        if dim == 2 and not flat:
            raise CurveError("the curve is not in the XY plane (some poles have z != 0)")
        if flat:
            curve = BSplineCurve(curve.degree, curve.knots, curve.poles[:, :2], curve.weights)
    kinds = sorted({c.kind for c in convs})
    kind = kinds[0] if len(convs) == 1 else f"chain of {len(convs)} edges ({', '.join(kinds)})"
    return EdgeConversion(curve, all(c.exact for c in convs), max(c.deviation for c in convs), kind)


def shape_points(shape: "Part.Shape") -> np.ndarray:
    """Coordinates ``(n, 3)`` of a shape's vertices, in the shape's order."""
    return np.array([[v.Point.x, v.Point.y, v.Point.z] for v in shape.Vertexes], dtype=float)


def vector_list(points: np.ndarray) -> list:
    """``FreeCAD.Vector`` list from ``(n, 2|3)`` coordinates (z = 0 for 2-D)."""
    return _vectors(np.asarray(points, dtype=float))


def is_line_edge(edge: "Part.Edge") -> bool:
    """True for straight edges (line segments, or degree-1 B-splines with 2 poles)."""
    kind = type(edge.Curve).__name__
    if kind in ("Line", "LineSegment"):
        return True
    return kind == "BSplineCurve" and edge.Curve.Degree == 1 and edge.Curve.NbPoles == 2


def chain_vertices(edges: Sequence["Part.Edge"]) -> np.ndarray:
    """The vertices of a chain of edges in traversal order ``(n, 3)``."""
    chain = chain_edges(list(edges))
    pts = []
    for edge, flip in chain:
        s, e = _ends(edge)
        if flip:
            s, e = e, s
        if not pts:
            pts.append(s)
        pts.append(e)
    return np.array(pts)


def chain_samples(edges: Sequence["Part.Edge"], per_edge: int) -> np.ndarray:
    """Points along a chain of edges in traversal order, ``per_edge`` per edge at
    equal arc length, shared end points once."""
    chain = chain_edges(list(edges))
    out = []
    for edge, flip in chain:
        pts = edge.discretize(Number=max(2, int(per_edge)))
        P = np.array([[v.x, v.y, v.z] for v in pts])
        if edge.Orientation == "Reversed":
            P = P[::-1]
        if flip:
            P = P[::-1]
        out.append(P if not out else P[1:])
    return np.vstack(out)
