"""Putting a new curve back into a shape in place of one of its edges (FreeCAD's Part API).

:func:`replace_edge` rebuilds a shape (a solid, a shell, a face) with one
edge on a new 3-D curve, as the batch does through OpenCASCADE directly
(:mod:`freecad_sketchwb.occ.rebuild`), with what FreeCAD's ``Part`` module
offers:

* the new edge is ``Part.Edge(curve)`` with its vertices replaced by the old
  edge's (``TopoShape.replaceShape``: the neighbouring edges stay connected);
* its curve on each adjacent face (pcurve) is OpenCASCADE's projection, made
  by ``ShapeFix`` on a scratch face (``TopoShape.fix``) that holds the new
  edge; the pcurve is stored on the edge for the face's surface, so the real
  face finds it;
* the edge tolerance is raised to the measured gap between the 3-D curve and
  each face's surface along its pcurve (what ``BRepCheck`` bounds), the
  vertex tolerances to cover the curve's end points;
* the shape is rebuilt around the new edge (``replaceShape``: faces keep their
  surfaces, everything else is shared) and checked: valid (``isValid`` and
  ``check``), the same numbers of faces and edges, every face on its old
  surface.

The source shape is never modified: the work is done on a copy of its
topology (``copy(False)``: the geometry is shared, it is never changed).
A curve farther from a face than ``max_gap`` is refused with a message naming
the face.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Union

import numpy as np

import FreeCAD as App
import Part

from sketchwb_core.bspline import BSplineCurve, CurveError

from . import curves as pb

__all__ = ["FaceGap", "ReplacedEdge", "DEFAULT_MAX_GAP", "replace_edge", "edge_index", "face_gap",
           "surface_distance", "as_part_curve"]

#: Largest distance (model units, mm) accepted between the new curve and an adjacent face.
DEFAULT_MAX_GAP = 0.1
#: Samples along the curve for the gap and distance measures: at least, at most.
MIN_SAMPLES = 64
MAX_SAMPLES = 2000
#: Rounds of zooming in on the largest gap sample (17 samples between its neighbours each).
GAP_REFINEMENTS = 3
#: Samples for the geometric distance from each face (a projection each: costly on B-spline surfaces).
DISTANCE_SAMPLES = 65
#: Tolerances are set this much above what they must cover.
TOLERANCE_MARGIN = 1.01

CurveLike = Union["Part.BSplineCurve", BSplineCurve, "Part.Edge"]


@dataclass(frozen=True)
class FaceGap:
    """How the new edge sits on one adjacent face.

    ``gap`` is the largest distance between the 3-D curve and the face's
    surface along the edge's pcurve (what the edge tolerance covers);
    ``distance`` the largest geometric distance of the curve from the surface
    (foot points, at :data:`DISTANCE_SAMPLES` samples).
    """

    name: str
    surface: str
    gap: float
    distance: float


@dataclass(frozen=True)
class ReplacedEdge:
    """The result of :func:`replace_edge`.

    ``shape`` is the rebuilt shape, ``edge`` the new edge in it (``edge_name``
    names it: the same index as the old edge), ``faces`` the gaps on the
    adjacent faces, ``tolerance`` the edge tolerance set, ``end_distance`` the
    larger distance of the curve's ends from the old vertices, ``reversed``
    whether the curve was reversed to run along the old edge, ``volume_change``
    the new volume minus the old as OpenCASCADE computes them (0 for a shape
    without volume; a face whose edge is off its surface by the tolerance has
    its area, hence the volume, defined only to about that tolerance times the
    edge length).
    """

    shape: Any
    edge: Any
    edge_name: str
    faces: tuple[FaceGap, ...]
    tolerance: float
    end_distance: float
    reversed: bool
    volume_change: float

    @property
    def gap(self) -> float:
        """The largest gap over the adjacent faces."""
        return max((f.gap for f in self.faces), default=0.0)

    def describe(self) -> str:
        """``Edge104 replaced: Face40 (Cylinder) gap 1.2e-05, ...; tolerance 1.3e-05``."""
        faces = ", ".join(f"{f.name} ({f.surface}) gap {f.gap:.3g}" for f in self.faces) or "no faces"
        return f"{self.edge_name} replaced: {faces}; edge tolerance {self.tolerance:.3g}"


def _vec(p) -> np.ndarray:
    return np.array([p.x, p.y, p.z], dtype=float)


def as_part_curve(curve: CurveLike) -> "Part.BSplineCurve":
    """A new ``Part.BSplineCurve`` from a core curve, a ``Part.BSplineCurve`` (copied) or an
    edge on a B-spline (its curve cut to the edge's range)."""
    if isinstance(curve, BSplineCurve):
        c = curve if curve.dim == 3 else BSplineCurve(curve.degree, curve.knots,
                                                       np.c_[curve.poles, np.zeros(curve.n_poles)], curve.weights)
        return pb.to_geometry(c)
    if isinstance(curve, Part.Edge):
        geom = curve.Curve
        if not isinstance(geom, Part.BSplineCurve):
            raise CurveError(f"the new curve is an edge on a {type(geom).__name__}, not a B-spline")
        geom = geom.copy()
        a, b = curve.FirstParameter, curve.LastParameter
        if abs(a - geom.FirstParameter) > 1e-12 or abs(b - geom.LastParameter) > 1e-12:
            geom.segment(a, b)
        return geom
    if isinstance(curve, Part.BSplineCurve):
        return curve.copy()
    raise CurveError(f"the new curve must be a B-spline (core or Part), not {type(curve).__name__}")


def edge_index(shape, edge: Union[str, int, "Part.Edge"]) -> int:
    """0-based index in ``shape.Edges`` of ``edge``: a name (``"Edge5"``), a 1-based number, or
    the edge itself (found by ``isSame``)."""
    edges = shape.Edges
    if isinstance(edge, str):
        name = edge.strip()
        if not (name.startswith("Edge") and name[4:].isdigit()):
            raise CurveError(f"{edge!r} does not name an edge (names look like Edge5)")
        k = int(name[4:])
    elif isinstance(edge, (int, np.integer)) and not isinstance(edge, bool):
        k = int(edge)
    elif isinstance(edge, Part.Shape):
        for i, e in enumerate(edges):
            if e.isSame(edge):
                return i
        raise CurveError("the given edge is not an edge of the shape")
    else:
        raise CurveError(f"name the edge to replace (Edge5) or give its number, not {type(edge).__name__}")
    if not 1 <= k <= len(edges):
        raise CurveError(f"Edge{k} is not an edge of the shape (it has Edge1..Edge{len(edges)})")
    return k - 1


def _samples(curve: "Part.BSplineCurve") -> np.ndarray:
    a, b = curve.FirstParameter, curve.LastParameter
    n = int(min(MAX_SAMPLES, max(MIN_SAMPLES, 8 * len(curve.getKnots()) * max(curve.Degree, 1))))
    return np.linspace(a, b, n)


def surface_distance(face, curve: "Part.BSplineCurve", params: np.ndarray) -> float:
    """Largest distance of ``curve(params)`` from the face's (untrimmed) surface: each point's
    orthogonal projection (``Surface.parameter``)."""
    surf = face.Surface
    worst = 0.0
    for u in params.tolist():
        p = curve.value(u)
        try:
            su, sv = surf.parameter(p)
        except Exception as err:  # OCC raises plain errors when a projection fails
            raise CurveError(f"a point of the new curve cannot be projected onto the face's surface: {err}") from err
        worst = max(worst, (surf.value(su, sv) - p).Length)
    return worst


def face_gap(edge, face, params: np.ndarray | None = None) -> float:
    """Largest distance between the edge's 3-D curve and the face's surface along the edge's
    curve on the face (``inf`` without one): :math:`\\max_u \\lVert C(u) - S(c(u)) \\rVert`,
    sampled at ``params`` (default 200 samples), then :data:`GAP_REFINEMENTS` times between
    the neighbours of the largest sample."""
    pc = face.curveOnSurface(edge)
    if pc is None:
        return math.inf
    c2, a, b = pc
    surf = face.Surface

    def gaps(us: np.ndarray) -> np.ndarray:
        out = np.empty(us.size)
        for k, u in enumerate(us.tolist()):
            q = c2.value(u)
            out[k] = (edge.valueAt(u) - surf.value(q.x, q.y)).Length
        return out

    us = np.linspace(a, b, 200) if params is None else np.clip(np.asarray(params, dtype=float), a, b)
    g = gaps(us)
    best = float(g.max())
    for _ in range(GAP_REFINEMENTS):  # zoom in on the largest sample's neighbourhood
        j = int(np.argmax(g))
        us = np.linspace(us[max(j - 1, 0)], us[min(j + 1, us.size - 1)], 17)
        g = gaps(us)
        best = max(best, float(g.max()))
    return best


def _adjacent_faces(shape, edge) -> list[tuple[int, Any]]:
    """``(index, face)`` of the faces holding ``edge``, in shape order, each once."""
    return [(i, f) for i, f in enumerate(shape.Faces) if any(e.isSame(edge) for e in f.Edges)]


def _orient(curve: "Part.BSplineCurve", edge, v1, v2) -> bool:
    """Reverse ``curve`` (in place) when it runs against ``edge``'s underlying curve; True if it did."""
    a, b = curve.FirstParameter, curve.LastParameter
    ca, cb = _vec(curve.value(a)), _vec(curve.value(b))
    p1, p2 = _vec(v1.Point), _vec(v2.Point)
    if v1.isSame(v2):
        t_edge = _vec(edge.Curve.tangent(edge.FirstParameter)[0])
        rev = float(np.dot(_vec(curve.tangent(a)[0]), t_edge)) < 0.0
    else:
        rev = np.linalg.norm(ca - p2) + np.linalg.norm(cb - p1) < np.linalg.norm(ca - p1) + np.linalg.norm(cb - p2)
    if rev:
        curve.reverse()
    return rev


def _surface_signature(face, box: tuple[float, float, float, float]) -> tuple[str, np.ndarray]:
    """Type name of the face's surface and its points on a 3 x 3 grid of the range ``box``."""
    s = face.Surface
    u0, u1, v0, v1 = box
    pts = [_vec(s.value(u, v)) for u in np.linspace(u0, u1, 3).tolist() for v in np.linspace(v0, v1, 3).tolist()]
    return type(s).__name__, np.array(pts)


def _check_valid(out, src, index: int) -> None:
    name = f"Edge{index + 1}"
    if not out.isValid():
        raise CurveError(f"the shape rebuilt with the new {name} is not valid (BRepCheck)")
    try:
        out.check(False)
    except Exception as err:  # check() raises a plain ValueError listing the errors
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise CurveError(f"the shape rebuilt with the new {name} fails BRepCheck: {first}") from err
    counts = (len(out.Faces), len(out.Edges))
    want = (len(src.Faces), len(src.Edges))
    if counts != want:
        raise CurveError(f"the rebuilt shape has {counts[0]} faces and {counts[1]} edges, "
                         f"the source {want[0]} and {want[1]}")
    for i, (fo, fs) in enumerate(zip(out.Faces, src.Faces), 1):
        box = fs.ParameterRange
        to, po = _surface_signature(fo, box)
        ts, ps = _surface_signature(fs, box)
        if to != ts or not np.allclose(po, ps, rtol=0.0, atol=1e-9 * max(1.0, float(np.abs(ps).max()))):
            raise CurveError(f"Face{i} is not on its old surface after the rebuild ({ts}, now {to})")


def replace_edge(shape, edge: Union[str, int, "Part.Edge"], curve: CurveLike,
                 max_gap: float = DEFAULT_MAX_GAP) -> ReplacedEdge:
    """A copy of ``shape`` with ``edge`` on the new ``curve``, checked (see the module doc).

    Parameters
    ----------
    shape : Part.Shape
        The shape (global coordinates, as ``Part.getShape`` gives them); not modified.
    edge : str, int or Part.Edge
        The edge to replace: ``"Edge5"``, its 1-based number, or the edge of ``shape``.
    curve : Part.BSplineCurve, BSplineCurve or Part.Edge
        The new 3-D curve (a plane core curve gets z = 0), from one vertex of
        the edge to the other (either direction: it is reversed to run along
        the edge); its ends may be off the vertices by ``max_gap`` at most.
    max_gap : float
        Largest distance accepted between the curve and each adjacent face
        (and between its ends and the old vertices).

    Returns
    -------
    ReplacedEdge
        The new shape, the new edge in it, the gap on each adjacent face, the
        tolerances set and the volume change.

    Raises
    ------
    CurveError
        Bad input (no such edge, a seam or degenerated edge, not a B-spline),
        an end or a face farther than ``max_gap`` (the message names the face
        and its surface), no pcurve on a face, or a rebuilt shape that fails a
        check.

    Examples
    --------
    >>> import Part
    >>> box = Part.makeBox(1, 2, 3)
    >>> line = box.Edges[0].Curve.toBSpline(0.0, 3.0)
    >>> r = replace_edge(box, "Edge1", line)
    >>> r.shape.isValid(), len(r.shape.Faces), r.gap < 1e-9
    (True, 6, True)
    """
    if shape is None or not isinstance(shape, Part.Shape) or shape.isNull():
        raise CurveError("no shape to put the new edge into")
    gap_limit = float(max_gap)
    if not (math.isfinite(gap_limit) and gap_limit > 0.0):
        raise CurveError(f"max_gap must be a positive length, not {max_gap!r}")
    index = edge_index(shape, edge)
    name = f"Edge{index + 1}"
    bs = as_part_curve(curve)
    work = shape.copy(False)
    old = work.Edges[index]
    if old.Degenerated:
        raise CurveError(f"{name} is degenerated (a point); it has no curve to replace")
    faces = _adjacent_faces(work, old)
    for i, f in faces:
        if old.isSeam(f):
            raise CurveError(f"{name} is a seam of Face{i + 1} (where its {type(f.Surface).__name__} meets itself); "
                             "seams are not replaced")
    v1, v2 = old.firstVertex(False), old.lastVertex(False)
    rev = _orient(bs, old, v1, v2)
    a, b = bs.FirstParameter, bs.LastParameter
    ends = [(bs.value(a) - v1.Point).Length, (bs.value(b) - v2.Point).Length]
    for which, d in zip(("first", "last"), ends):
        if d > gap_limit:
            raise CurveError(f"the new curve's {which} point is {d:.3g} from {name}'s vertex, "
                             f"more than the allowed {gap_limit:g} mm")
    params = _samples(bs)
    distances = {}
    for i, f in faces:
        d = distances[i] = surface_distance(f, bs, np.linspace(a, b, DISTANCE_SAMPLES))
        if d > gap_limit:
            raise CurveError(f"the new curve is {d:.3g} from Face{i + 1} ({type(f.Surface).__name__}), "
                             f"more than the allowed {gap_limit:g} mm; it cannot bound that face")

    raw = Part.Edge(bs)
    pairs = [(raw.firstVertex(False), v1)]
    if not raw.firstVertex(False).isSame(raw.lastVertex(False)):
        pairs.append((raw.lastVertex(False), v2))
    new = raw.replaceShape(pairs)
    if not all(any(v.isSame(w) for w in (v1, v2)) for v in new.Vertexes):
        raise CurveError(f"the new {name} could not be put on the old vertices")
    key = work.Edges[index]
    key.Orientation = "Forward"
    old_tol = max(old.Tolerance, 1e-7)
    new.limitTolerance(old_tol, 0, Part.Edge)
    for i, f in faces:
        scratch = f.replaceShape([(key, new)])
        scratch.fix(1e-7, 1e-7, gap_limit)
        if f.curveOnSurface(new) is None:
            raise CurveError(f"OpenCASCADE could not project the new {name} onto Face{i + 1} "
                             f"({type(f.Surface).__name__})")
    gaps = []
    for i, f in faces:
        g = face_gap(new, f, params)
        if g > gap_limit:
            raise CurveError(f"the new {name}'s curve on Face{i + 1} ({type(f.Surface).__name__}) is {g:.3g} "
                             f"off the surface, more than the allowed {gap_limit:g} mm")
        gaps.append(FaceGap(f"Face{i + 1}", type(f.Surface).__name__, g, distances[i]))
    worst = max((g.gap for g in gaps), default=0.0)
    tol = max(old_tol, new.Tolerance, worst * TOLERANCE_MARGIN + 1e-9)
    new.limitTolerance(tol, 0, Part.Edge)
    for v, d in zip((v1, v2), ends):
        v.limitTolerance(max(tol, d * TOLERANCE_MARGIN + 1e-9), 0, Part.Vertex)
    out = work.replaceShape([(key, new)])
    _check_valid(out, shape, index)
    placed = out.Edges[index]
    if not placed.isSame(new):
        placed = next((e for e in out.Edges if e.isSame(new)), None)
        if placed is None:
            raise CurveError(f"the rebuilt shape does not hold the new {name}")
    dv = out.Volume - shape.Volume if shape.Solids else 0.0
    return ReplacedEdge(out, placed, name, tuple(gaps), float(new.Tolerance), float(max(ends)), rev, float(dv))
