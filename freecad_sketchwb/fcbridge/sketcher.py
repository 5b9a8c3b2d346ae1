"""Sketched strokes into FreeCAD: Sketcher B-spline geometry with constraints, or Part wires.

Headless (FreeCAD, Part and Sketcher; no GUI): the Sketch stroke command
commits through these functions, and scripts can call them.

A stroke is a chain of plane curves (core :class:`~sketchwb_core.bspline.BSplineCurve`,
poles ``(n, 2)`` in the sketch's own coordinates) with, per interior join, a
flag "tangent" and a flag "closed" (last end = first start).  Into a sketch:

* one B-spline geometry per segment (``Part.BSplineCurve``, exact: the same
  degree, knots and poles; :func:`freecad_sketchwb.fcbridge.curves.to_geometry`);
* at every join a ``Coincident`` constraint (end of segment ``i``, vertex 2, on
  start of segment ``i + 1``, vertex 1), or, where the join is tangent, an
  endpoint-to-endpoint ``Tangent`` constraint instead: in Sketcher that
  constraint already makes the two end points coincide, and adding both is
  reported as redundant (``solve() == -2``, checked on FreeCAD 0.20);
* for a closed stroke a ``Coincident`` from the last end to the first start,
  so that the sketch's wire is closed and Part Design can pad or pocket it
  (an endpoint-to-endpoint ``Tangent`` instead where the closing join is
  tangent, ``closing_tangent``: a closed stroke without a corner where the
  pen met itself).

* for every snapped join between two strokes (:meth:`sketchwb_core.stroke_session.SketchSession.joins`,
  ``(stroke, "start"|"end", other stroke, "start"|"end")``) a ``Coincident``
  between the first segment's vertex 1 (start) or the last segment's vertex 2 (end);
  strokes drawn end to end around a shape thus give one closed wire.

Part Design: :func:`make_sketch` puts a new sketch into ``body`` when one is
given (the active Body, so that Pad / Pocket take it at once) and, with
``support=(obj, "FaceN")``, attaches it to that planar face (``FlatFace``): it
then follows the face when the model changes.  The strokes, given in the
coordinates of ``placement`` (global), are mapped into the attached sketch's
own coordinates (a rigid map of the plane, exact for B-splines).

The geometry already meets every constraint (the joins are the same numbers,
tangent joins have equal derivatives), so solving moves nothing measurable.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

import FreeCAD as App
import Part
import Sketcher

from sketchwb_core.bspline import BSplineCurve, CurveError

from . import curves as pb

__all__ = [
    "StrokeCurves",
    "plane_placement",
    "add_to_sketch",
    "make_sketch",
    "make_part_wires",
    "strokes_from_session",
    "joins_from_session",
    "attach_to_face",
    "transform_strokes",
    "global_face",
    "new_sketch",
    "plane_map",
]


@dataclass
class StrokeCurves:
    """One stroke for output: its segments, tangent flags per join, closed flag, tangent closing join."""

    curves: list
    tangent: list = field(default_factory=list)
    closed: bool = False
    closing_tangent: bool = False

    def check(self) -> None:
        if not self.curves:
            raise CurveError("a stroke needs at least one segment")
        for c in self.curves:
            if not isinstance(c, BSplineCurve):
                raise CurveError(f"stroke segments must be BSplineCurves, got {type(c).__name__}")
            if c.dim != 2:
                raise CurveError("stroke segments must be plane curves (poles (n, 2)) in the sketch's coordinates")
        if len(self.tangent) not in (0, len(self.curves) - 1):
            raise CurveError(f"{len(self.curves)} segments have {len(self.curves) - 1} joins; got {len(self.tangent)} tangent flags")


def _as_strokes(strokes: Sequence[Any]) -> list[StrokeCurves]:
    out = []
    for s in strokes:
        if isinstance(s, StrokeCurves):
            sc = s
        elif isinstance(s, dict):
            curves = [c if isinstance(c, BSplineCurve) else BSplineCurve.from_dict(c) for c in s["curves"]]
            sc = StrokeCurves(curves, list(s.get("tangent", [])), bool(s.get("closed", False)),
                              bool(s.get("closing_tangent", False)))
        else:
            raise CurveError(f"a stroke is a StrokeCurves or a dict, got {type(s).__name__}")
        sc.check()
        out.append(sc)
    if not out:
        raise CurveError("no strokes to add")
    return out


def plane_placement(origin: Sequence[float], normal: Sequence[float], xdir: Sequence[float]) -> "App.Placement":
    """Placement of a plane: its origin, ``z`` along ``normal``, ``x`` along ``xdir``
    (made orthogonal to the normal)."""
    n = np.array(normal, dtype=float)
    x = np.array(xdir, dtype=float)
    if np.linalg.norm(n) == 0:
        raise CurveError("the plane normal must not be zero")
    n /= np.linalg.norm(n)
    x = x - np.dot(x, n) * n
    if np.linalg.norm(x) < 1e-12:
        raise CurveError("the plane's x direction must not be parallel to its normal")
    x /= np.linalg.norm(x)
    y = np.cross(n, x)
    V = App.Vector
    rot = App.Rotation(V(*x), V(*y), V(*n), "ZXY")
    return App.Placement(V(*map(float, origin)), rot)


def _vertex(geo: list[int], end: str) -> tuple[int, int]:
    return (geo[0], 1) if end == "start" else (geo[-1], 2)


def add_to_sketch(sketch, strokes: Sequence[Any], joins: Sequence[tuple] = ()) -> list[list[int]]:
    """Add the strokes' segments and constraints to ``sketch`` (see the module doc).

    Returns the geometry indices of each stroke.  Raises CurveError before
    changing anything when the input is not a list of valid strokes.
    """
    items = _as_strokes(strokes)
    joins = _check_joins(joins, len(items))
    out = []
    for sc in items:
        geo = [sketch.addGeometry(pb.to_geometry(c), False) for c in sc.curves]
        cons = []
        tangent = sc.tangent or [False] * (len(geo) - 1)
        for k, tan in enumerate(tangent):
            kind = "Tangent" if tan else "Coincident"
            cons.append(Sketcher.Constraint(kind, geo[k], 2, geo[k + 1], 1))
        if sc.closed:
            kind = "Tangent" if sc.closing_tangent and len(geo) > 1 else "Coincident"
            cons.append(Sketcher.Constraint(kind, geo[-1], 2, geo[0], 1))
        if cons:
            sketch.addConstraint(cons)
        out.append(geo)
    cons = [Sketcher.Constraint("Coincident", *_vertex(out[ka], ea), *_vertex(out[kb], eb)) for ka, ea, kb, eb in joins]
    if cons:
        sketch.addConstraint(cons)
    return out


def _check_joins(joins: Sequence[tuple], n: int) -> list[tuple]:
    out = []
    for j in joins:
        if (len(j) != 4 or j[1] not in ("start", "end") or j[3] not in ("start", "end")
                or not all(isinstance(k, (int, np.integer)) and 0 <= k < n for k in (j[0], j[2]))):
            raise CurveError(f"a join is (stroke, 'start'|'end', stroke, 'start'|'end') with strokes in 0..{n - 1}, got {j!r}")
        out.append((int(j[0]), j[1], int(j[2]), j[3]))
    return out


def plane_map(placement) -> tuple[np.ndarray, np.ndarray]:
    """``(A, o)`` of the plane map ``x -> A x + o`` that ``placement`` makes of the plane z = 0
    (refused where it does not keep that plane: a rigid map of the plane)."""
    V = App.Vector
    o = np.array(list(placement.multVec(V(0, 0, 0))))
    ex = np.array(list(placement.multVec(V(1, 0, 0)))) - o
    ey = np.array(list(placement.multVec(V(0, 1, 0)))) - o
    if max(abs(o[2]), abs(ex[2]), abs(ey[2])) > 1e-9 * max(1.0, float(np.linalg.norm(o))):
        raise CurveError("the strokes' plane is not the sketch's plane (the face moved or is not planar)")
    return np.c_[ex[:2], ey[:2]], o[:2]


def transform_strokes(strokes: Sequence[Any], placement) -> list[StrokeCurves]:
    """The strokes mapped by ``placement`` (must keep the plane z = 0: a rigid map of the plane)."""
    items = _as_strokes(strokes)
    A, o = plane_map(placement)
    out = []
    for sc in items:
        curves = [BSplineCurve(c.degree, np.array(c.knots), np.array(c.poles) @ A.T + o,
                               None if c.weights is None else np.array(c.weights)) for c in sc.curves]
        out.append(StrokeCurves(curves, list(sc.tangent), sc.closed, sc.closing_tangent))
    return out


def global_face(obj, sub: str):
    """The face ``obj.sub`` in global coordinates (an object's shape is in its container's,
    e.g. a Part Design feature's in its Body's)."""
    face = obj.Shape.getElement(sub).copy()
    parent = obj.getParentGeoFeatureGroup() if hasattr(obj, "getParentGeoFeatureGroup") else None
    if parent is not None:
        face.Placement = parent.getGlobalPlacement().multiply(face.Placement)
    return face


def attach_to_face(sketch, obj, sub: str) -> None:
    """Attach ``sketch`` to the planar face ``obj.sub`` (MapMode ``FlatFace``) and place it there."""
    prop = "AttachmentSupport" if hasattr(sketch, "AttachmentSupport") else "Support"  # FreeCAD 1.x / 0.x
    setattr(sketch, prop, [(obj, sub)])
    sketch.MapMode = "FlatFace"
    if hasattr(sketch, "positionBySupport"):
        sketch.positionBySupport()
    else:  # pragma: no cover - other API: the recompute places it
        sketch.recompute()


def new_sketch(doc, placement, name: str = "SketchStroke", sketch=None, body=None, support=None):
    """``(sketch, rel)``: a new sketch at ``placement`` (in ``body``, attached to ``support``) or the
    given ``sketch``, and the placement taking stroke coordinates into the sketch's own
    (``None`` where they are the same: a given sketch, or one placed at ``placement``)."""
    if sketch is not None:
        return sketch, None
    if body is not None:
        sketch = body.newObject("Sketcher::SketchObject", name)
    else:
        sketch = doc.addObject("Sketcher::SketchObject", name)
    container = sketch.getParentGeoFeatureGroup() if hasattr(sketch, "getParentGeoFeatureGroup") else body
    outer = container.getGlobalPlacement() if container is not None else App.Placement()
    if support is not None:
        attach_to_face(sketch, *support)
        frame = outer.multiply(sketch.Placement)
        return sketch, frame.inverse().multiply(placement)
    sketch.Placement = outer.inverse().multiply(placement)
    return sketch, None


def make_sketch(doc, placement, strokes: Sequence[Any], name: str = "SketchStroke", sketch=None,
                joins: Sequence[tuple] = (), body=None, support=None):
    """A new sketch at ``placement`` (or the given ``sketch``) holding the strokes; recomputed.

    ``body``: a PartDesign Body the new sketch goes into; ``support``: ``(obj, "FaceN")``,
    a planar face the new sketch is attached to (module doc).  ``placement`` is the
    strokes' plane in global coordinates (ignored with ``sketch``: the strokes are
    then in that sketch's coordinates).
    """
    items = _as_strokes(strokes)  # refuse bad input before creating anything
    _check_joins(joins, len(items))
    sketch, rel = new_sketch(doc, placement, name, sketch=sketch, body=body, support=support)
    if rel is not None:
        items = transform_strokes(items, rel)
    add_to_sketch(sketch, items, joins)
    sketch.solve()
    doc.recompute()
    return sketch


def make_part_wires(doc, placement, strokes: Sequence[Any], name: str = "SketchStroke",
                    joins: Sequence[tuple] = ()) -> list:
    """One ``Part::Feature`` per stroke, or per chain of joined strokes: a wire of its
    B-spline edges, placed at ``placement``."""
    items = _as_strokes(strokes)
    joins = _check_joins(joins, len(items))
    group = list(range(len(items)))  # union-find over the joins

    def root(k):
        while group[k] != k:
            k = group[k]
        return k

    for ka, _ea, kb, _eb in joins:
        group[root(ka)] = root(kb)
    chains: dict[int, list] = {}
    for k, sc in enumerate(items):
        chains.setdefault(root(k), []).extend(pb.to_edge(c) for c in sc.curves)
    objs = []
    for edges in chains.values():
        if len(edges) > 1:
            ordered = Part.__sortEdges__(edges) if hasattr(Part, "__sortEdges__") else edges
            shape = Part.Wire(ordered)
        else:
            shape = edges[0]
        obj = doc.addObject("Part::Feature", name)
        obj.Shape = shape
        obj.Placement = placement
        objs.append(obj)
    doc.recompute()
    return objs


def strokes_from_session(session) -> list[StrokeCurves]:
    """The strokes of a :class:`sketchwb_core.stroke_session.SketchSession` as output items."""
    return [StrokeCurves(session.curves(k), session.tangent_joins(k), session.closed(k), session.closing_tangent(k))
            for k in range(session.n_strokes)]


def joins_from_session(session) -> list[tuple]:
    """The session's snapped joins between strokes, for ``joins=``."""
    return list(session.joins())
