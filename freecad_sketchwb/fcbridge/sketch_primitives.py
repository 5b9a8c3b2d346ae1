"""Recognised strokes into Sketcher: lines, arcs, circles and free curves with the constraints a designer draws.

Headless (FreeCAD, Part and Sketcher; no GUI).  The input is what
:func:`sketchwb_core.stroke_sketch.sketch_stroke` returns (any object with
``primitives`` and ``constraints``), in the sketch plane's coordinates:

* ``Line`` -> ``Part.LineSegment`` (vertex 1 start, 2 end);
* ``Arc`` -> ``Part.ArcOfCircle``.  Sketcher's arcs always run counter-clockwise
  from vertex 1 to vertex 2, so an arc drawn clockwise is stored from its end
  to its start, and its drawing-order ``"start"`` is Sketcher's vertex 2;
  ``"center"`` is vertex 3;
* ``Circle`` -> ``Part.Circle`` (vertex 3, its centre);
* ``BSpline`` -> ``Part.BSplineCurve`` (exact), a closed one from its periodic
  poles as a periodic B-spline (no seam point, no vertices).

Constraints: ``coincident`` and ``tangent`` (Sketcher's endpoint-to-endpoint
tangency, which includes the coincidence), ``horizontal``, ``vertical``,
``parallel``, ``perpendicular``, ``equal`` (radius), ``concentric`` (the two
centres coincident).  Everything is checked before the sketch is touched; the
caller's transaction makes it one undo step.
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

import FreeCAD as App
import Part
import Sketcher

from sketchwb_core.bspline import CurveError
from sketchwb_core.primitive_maps import map_primitives
from sketchwb_core.primitives import Arc, BSpline, Circle, Line

from . import curves as pb
from .sketcher import new_sketch, plane_map

__all__ = ["sketcher_geometry", "sketcher_vertex", "sketcher_constraint", "add_primitives",
           "make_primitive_sketch"]

_V = App.Vector
_Z = _V(0, 0, 1)
_TYPES = {"coincident": "Coincident", "tangent": "Tangent", "horizontal": "Horizontal",
          "vertical": "Vertical", "parallel": "Parallel", "perpendicular": "Perpendicular",
          "equal": "Equal", "concentric": "Coincident"}


def _vec(p) -> "App.Vector":
    return _V(float(p[0]), float(p[1]), 0.0)


def _periodic(p: BSpline):
    P = np.asarray(p.periodic_poles, float)
    m = len(P)
    g = Part.BSplineCurve()
    g.buildFromPolesMultsKnots([_vec(q) for q in P], [1] * (m + 1), [float(k) for k in range(m + 1)], True, 3)
    return g


def sketcher_geometry(p: Any):
    """The Part geometry of one primitive (see the module doc)."""
    if isinstance(p, Line):
        if np.allclose(p.p0, p.p1):
            raise CurveError("a line of zero length cannot go into a sketch")
        return Part.LineSegment(_vec(p.p0), _vec(p.p1))
    if isinstance(p, Arc):
        circle = Part.Circle(_vec(p.center), _Z, float(p.radius))
        a, b = (p.start_angle, p.end_angle) if p.ccw else (p.end_angle, p.start_angle)
        return Part.ArcOfCircle(circle, float(a), float(b))
    if isinstance(p, Circle):
        return Part.Circle(_vec(p.center), _Z, float(p.radius))
    if isinstance(p, BSpline):
        if p.closed and p.periodic_poles is not None:
            return _periodic(p)
        if p.curve.dim != 2:
            raise CurveError("a free curve for a sketch must be a plane curve (poles (n, 2))")
        return pb.to_geometry(p.curve)
    raise CurveError(f"not a sketch primitive: {type(p).__name__}")


def sketcher_vertex(p: Any, name: str | None) -> int:
    """Sketcher's vertex number of the drawing-order vertex ``name`` of ``p`` (module doc)."""
    if name == "center" and isinstance(p, (Arc, Circle)):
        return 3
    if name in ("start", "end"):
        if isinstance(p, Line) or (isinstance(p, BSpline) and not (p.closed and p.periodic_poles is not None)):
            return 1 if name == "start" else 2
        if isinstance(p, Arc):
            first = name == "start"
            return 1 if first == bool(p.ccw) else 2
    raise CurveError(f"a {getattr(p, 'type', type(p).__name__)} has no vertex {name!r} in a sketch")


def sketcher_constraint(c: Any, prims: Sequence[Any], geo: Sequence[int]):
    """The ``Sketcher.Constraint`` of one core constraint (refs index ``prims``; ``geo`` their geometry ids)."""
    kind = _TYPES.get(getattr(c, "type", None))
    refs = tuple(getattr(c, "refs", ()))
    if kind is None:
        raise CurveError(f"unknown constraint type {getattr(c, 'type', c)!r}")
    for i, _v in refs:
        if not (isinstance(i, (int, np.integer)) and 0 <= i < len(prims)):
            raise CurveError(f"a {c.type} constraint refers to primitive {i!r}; there are {len(prims)}")
    if c.type in ("coincident", "tangent", "concentric"):
        if len(refs) != 2:
            raise CurveError(f"a {c.type} constraint needs two (primitive, vertex) references")
        (i, a), (j, b) = refs
        if c.type == "concentric":
            a = b = "center"
        return Sketcher.Constraint(kind, geo[i], sketcher_vertex(prims[i], a), geo[j], sketcher_vertex(prims[j], b))
    if c.type in ("horizontal", "vertical"):
        if len(refs) != 1 or not isinstance(prims[refs[0][0]], Line):
            raise CurveError(f"a {c.type} constraint needs one line")
        return Sketcher.Constraint(kind, geo[refs[0][0]])
    if len(refs) != 2:
        raise CurveError(f"a {c.type} constraint needs two primitives")
    (i, _a), (j, _b) = refs
    want = Line if c.type in ("parallel", "perpendicular") else (Arc, Circle)
    if not (isinstance(prims[i], want) and isinstance(prims[j], want)):
        raise CurveError(f"a {c.type} constraint joins two {'lines' if want is Line else 'arcs or circles'}")
    return Sketcher.Constraint(kind, geo[i], geo[j])


def _items(sketches: Sequence[Any]) -> list:
    out = []
    for s in sketches:
        if not (hasattr(s, "primitives") and hasattr(s, "constraints")):
            raise CurveError(f"a recognised stroke has primitives and constraints, got {type(s).__name__}")
        if not s.primitives:
            raise CurveError("a recognised stroke has no primitives")
        out.append(s)
    if not out:
        raise CurveError("no strokes to add")
    return out


def add_primitives(sketch, sketches: Sequence[Any]) -> list[list[int]]:
    """Add every stroke's primitives and constraints to ``sketch``; returns each stroke's geometry ids.

    All geometry and constraints are built (and refused with a CurveError) before
    the sketch changes.
    """
    items = _items(sketches)
    base = len(sketch.Geometry)
    built, ids = [], []
    for s in items:
        geos = [sketcher_geometry(p) for p in s.primitives]
        geo = list(range(base, base + len(geos)))
        cons = [sketcher_constraint(c, s.primitives, geo) for c in s.constraints]
        built.append((geos, cons))
        ids.append(geo)
        base += len(geos)
    for geos, cons in built:
        sketch.addGeometry(geos, False)
        if cons:
            sketch.addConstraint(cons)
    return ids


def make_primitive_sketch(doc, placement, sketches: Sequence[Any], name: str = "SketchStroke", sketch=None,
                          body=None, support=None):
    """A new sketch (or ``sketch``) holding the recognised strokes; solved and recomputed.

    ``placement``, ``body`` and ``support`` as in
    :func:`freecad_sketchwb.fcbridge.sketcher.make_sketch`: the strokes are in the
    coordinates of ``placement`` and are moved rigidly into the sketch's own.
    """
    items = _items(sketches)
    for s in items:  # refuse bad input before creating anything
        for c in s.constraints:
            sketcher_constraint(c, s.primitives, list(range(len(s.primitives))))
        for p in s.primitives:
            sketcher_geometry(p)
    sketch, rel = new_sketch(doc, placement, name, sketch=sketch, body=body, support=support)
    if rel is not None:
        A, o = plane_map(rel)
        items = [_Moved(map_primitives(s.primitives, A, o), s.constraints) for s in items]
    add_primitives(sketch, items)
    sketch.solve()
    doc.recompute()
    return sketch


class _Moved:
    def __init__(self, primitives, constraints):
        self.primitives = primitives
        self.constraints = constraints
