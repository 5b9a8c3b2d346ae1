"""Sketched strokes into FreeCAD: Sketcher B-spline geometry with constraints, or Part wires.

Headless (FreeCAD, Part and Sketcher; no GUI): the Sketch stroke command
commits through these functions, and scripts can call them.

A stroke is a chain of plane curves (core :class:`~core.bspline.BSplineCurve`,
poles ``(n, 2)`` in the sketch's own coordinates) with, per interior join, a
flag "tangent" and a flag "closed" (last end = first start).  Into a sketch:

* one B-spline geometry per segment (``Part.BSplineCurve``, exact: the same
  degree, knots and poles; :func:`freecad_sketchwb.part_bridge.to_part_curve`);
* at every join a ``Coincident`` constraint (end of segment ``i``, vertex 2, on
  start of segment ``i + 1``, vertex 1), or, where the join is tangent, an
  endpoint-to-endpoint ``Tangent`` constraint instead: in Sketcher that
  constraint already makes the two end points coincide, and adding both is
  reported as redundant (``solve() == -2``, checked on FreeCAD 0.20);
* for a closed stroke a ``Coincident`` from the last end to the first start,
  so that the sketch's wire is closed and Part Design can pad or pocket it.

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

from core.bspline import BSplineCurve, CurveError

from . import part_bridge as pb

__all__ = [
    "StrokeCurves",
    "plane_placement",
    "add_to_sketch",
    "make_sketch",
    "make_part_wires",
    "strokes_from_session",
]


@dataclass
class StrokeCurves:
    """One stroke for output: its segments, tangent flags per join, closed flag."""

    curves: list
    tangent: list = field(default_factory=list)
    closed: bool = False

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
            sc = StrokeCurves(curves, list(s.get("tangent", [])), bool(s.get("closed", False)))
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


def add_to_sketch(sketch, strokes: Sequence[Any]) -> list[list[int]]:
    """Add the strokes' segments and constraints to ``sketch`` (see the module doc).

    Returns the geometry indices of each stroke.  Raises CurveError before
    changing anything when the input is not a list of valid strokes.
    """
    items = _as_strokes(strokes)
    out = []
    for sc in items:
        geo = [sketch.addGeometry(pb.to_part_curve(c), False) for c in sc.curves]
        cons = []
        tangent = sc.tangent or [False] * (len(geo) - 1)
        for k, tan in enumerate(tangent):
            kind = "Tangent" if tan else "Coincident"
            cons.append(Sketcher.Constraint(kind, geo[k], 2, geo[k + 1], 1))
        if sc.closed:
            cons.append(Sketcher.Constraint("Coincident", geo[-1], 2, geo[0], 1))
        if cons:
            sketch.addConstraint(cons)
        out.append(geo)
    return out


def make_sketch(doc, placement, strokes: Sequence[Any], name: str = "SketchStroke", sketch=None):
    """A new sketch at ``placement`` (or the given ``sketch``) holding the strokes; recomputed.

    In a document with an active Part Design body the caller may pass a sketch
    made in that body; this function creates a plain document-level sketch.
    """
    items = _as_strokes(strokes)  # refuse bad input before creating anything
    if sketch is None:
        sketch = doc.addObject("Sketcher::SketchObject", name)
        sketch.Placement = placement
    add_to_sketch(sketch, items)
    sketch.solve()
    doc.recompute()
    return sketch


def make_part_wires(doc, placement, strokes: Sequence[Any], name: str = "SketchStroke") -> list:
    """One ``Part::Feature`` per stroke: a wire of its B-spline edges, placed at ``placement``."""
    items = _as_strokes(strokes)
    objs = []
    for sc in items:
        edges = [pb.to_part_edge(c) for c in sc.curves]
        shape = Part.Wire(edges) if len(edges) > 1 else edges[0]
        obj = doc.addObject("Part::Feature", name)
        obj.Shape = shape
        obj.Placement = placement
        objs.append(obj)
    doc.recompute()
    return objs


def strokes_from_session(session) -> list[StrokeCurves]:
    """The strokes of a :class:`core.stroke_session.SketchSession` as output items."""
    return [StrokeCurves(session.curves(k), session.tangent_joins(k), session.closed(k))
            for k in range(session.n_strokes)]
