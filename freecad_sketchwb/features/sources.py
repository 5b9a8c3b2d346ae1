"""From what the user picked to what the core works on.

A source is the value of an ``App::PropertyLinkSubList``: ``[(object,
(sub-element names...)), ...]``.  Sub-elements are named as in the selection
(``Edge3``, ``Vertex1``); an empty name list means the whole object.  Shapes
are taken with ``Part.getShape`` (global coordinates: the object's placement
applied, links followed).

* :func:`resolve_curve` - edges of any Part shape, a sketch's edges (its
  B-splines and other geometry), a Draft BSpline / Wire / BezCurve, or a whole
  wire; several edges must form one chain and are joined into one curve.
* :func:`resolve_points` - vertices (in the order given), a polyline (its
  vertices in order) or a curved wire (sampled along its length), for fitting.

Wrong input (nothing, a face, a solid, an edge that cannot be converted) raises
:class:`~sketchwb_core.bspline.CurveError` saying what to select.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

import Part

from sketchwb_core.bspline import BSplineCurve, CurveError

from ..fcbridge import curves as pb
from .base import links_text

__all__ = ["ResolvedCurve", "ResolvedPoints", "resolve_curve", "resolve_points", "SELECT_EDGES", "SELECT_POINTS"]

#: What to say when the selection does not fit.
SELECT_EDGES = (
    "select one or more edges that meet end to end (an edge of a Part shape, a sketch B-spline, "
    "a Draft BSpline) or a whole wire"
)
SELECT_POINTS = "select vertices (in drawing order), a polyline or a wire"
#: Draft objects whose face (closed with MakeFace) may stand for their outline.
DRAFT_CURVES = ("BSpline", "Wire", "BezCurve")
#: Fit: samples per curved edge, at least (B-spline edges get 4 per pole).
SAMPLES_PER_EDGE = 64
MAX_SAMPLES_PER_EDGE = 100_000


@dataclass(frozen=True)
class ResolvedCurve:
    curve: BSplineCurve
    conversion: pb.EdgeConversion
    description: str


@dataclass(frozen=True)
class ResolvedPoints:
    points: np.ndarray
    description: str
    how: str


def _shape(obj, sub: str | None):
    try:
        if sub:
            sh = Part.getShape(obj, sub, needSubElement=True)
        else:
            sh = Part.getShape(obj)
    except Exception as err:  # Part raises plain exceptions for bad sub-names
        where = f"{obj.Label}.{sub}" if sub else obj.Label
        raise CurveError(f"{where} cannot be read: {err}") from err
    if sh is None or sh.isNull():
        where = f"{obj.Label}.{sub}" if sub else obj.Label
        raise CurveError(f"{where} has no shape; {SELECT_EDGES}")
    return sh


def _is_draft_curve(obj) -> bool:
    proxy = getattr(obj, "Proxy", None)
    return getattr(proxy, "Type", None) in DRAFT_CURVES


def _object_edges(obj) -> list:
    sh = _shape(obj, None)
    if sh.Faces and not _is_draft_curve(obj):
        raise CurveError(
            f"{obj.Label} is a {sh.ShapeType} with faces; pick its edges (not the whole object): {SELECT_EDGES}"
        )
    if not sh.Edges:
        raise CurveError(f"{obj.Label} has no edges; {SELECT_EDGES}")
    if sh.Faces:  # a closed Draft curve with MakeFace: its outline
        return list(sh.Faces[0].OuterWire.Edges)
    return list(sh.Edges)


def _edges(links: Sequence[tuple[Any, Sequence[str]]], what: str) -> list:
    edges = []
    for obj, subs in links:
        subs = [s for s in subs if s]
        if not subs:
            edges.extend(_object_edges(obj))
            continue
        for sub in subs:
            sh = _shape(obj, sub)
            if sh.ShapeType == "Edge":
                edges.append(sh)
            elif sh.ShapeType == "Vertex":
                raise CurveError(f"{obj.Label}.{sub} is a vertex; {what} takes edges: {SELECT_EDGES}")
            else:
                raise CurveError(f"{obj.Label}.{sub} is a {sh.ShapeType.lower()}; {SELECT_EDGES}")
    return edges


def resolve_curve(links: Sequence[tuple[Any, Sequence[str]]], tolerance: float | None = None,
                  what: str = "this command") -> ResolvedCurve:
    """One core curve from the linked edges (see the module doc)."""
    links = list(links or [])
    if not links:
        raise CurveError(f"no source edges given: {SELECT_EDGES}")
    edges = _edges(links, what)
    conv = pb.convert_edges(edges, tolerance)
    return ResolvedCurve(conv.curve, conv, links_text(links))


def _edge_samples(edge) -> int:
    if pb.is_line_edge(edge):
        return 2
    n = SAMPLES_PER_EDGE
    if type(edge.Curve).__name__ == "BSplineCurve":
        n = max(n, 4 * edge.Curve.NbPoles)
    return min(n, MAX_SAMPLES_PER_EDGE)


def resolve_points(links: Sequence[tuple[Any, Sequence[str]]]) -> ResolvedPoints:
    """Points to fit from the linked vertices, polyline or wire (module doc)."""
    links = list(links or [])
    if not links:
        raise CurveError(f"no source points given: {SELECT_POINTS}")
    vertices, edges = [], []
    for obj, subs in links:
        subs = [s for s in subs if s]
        if not subs:
            sh = _shape(obj, None)
            if sh.ShapeType == "Vertex" or (not sh.Edges and sh.Vertexes):
                vertices.extend(pb.shape_points(sh))
                continue
            edges.extend(_object_edges(obj))
            continue
        for sub in subs:
            sh = _shape(obj, sub)
            if sh.ShapeType == "Vertex":
                vertices.append(pb.shape_points(sh)[0])
            elif sh.ShapeType == "Edge":
                edges.append(sh)
            else:
                raise CurveError(f"{obj.Label}.{sub} is a {sh.ShapeType.lower()}; {SELECT_POINTS}")
    if vertices and edges:
        raise CurveError(f"both vertices and edges are selected; {SELECT_POINTS}, not both")
    if vertices:
        return ResolvedPoints(np.array(vertices, dtype=float), links_text(links), f"{len(vertices)} vertices")
    if all(pb.is_line_edge(e) for e in edges):
        P = pb.chain_vertices(edges)
        return ResolvedPoints(P, links_text(links), f"polyline of {len(edges)} segments")
    per_edge = max(_edge_samples(e) for e in edges)
    P = pb.chain_samples(edges, per_edge)
    return ResolvedPoints(P, links_text(links), f"wire of {len(edges)} edges sampled at {P.shape[0]} points")


def planar(points: np.ndarray) -> np.ndarray:
    """``(n, 2)`` when every z is exactly 0 (the XY plane), else the points as given."""
    P = np.asarray(points, dtype=float)
    if P.shape[1] == 3 and np.all(P[:, 2] == 0.0):
        return P[:, :2]
    return P
