"""Replace edge: a shape with one edge put on a new curve, as a parametric Part feature.

``make_replace_edge(shape_obj, "Edge5", curve_obj)`` creates a
``Part::FeaturePython`` whose ``execute`` rebuilds the shape of ``shape_obj``
with ``Edge5`` on the curve of ``curve_obj`` (a one-edge object: a Smooth or
Remove knots result, any B-spline edge) through
:func:`freecad_sketchwb.fcbridge.replace_edge.replace_edge`: the faces keep
their surfaces, the edge tolerance is raised to the measured gap on each
adjacent face, the result is checked (valid, the same faces and edges).  The
object recomputes when the curve object or the shape changes; ``shape_obj`` is
never modified.  A curve that cannot bound a face fails with a message naming
the face (checked once when the object is made: nothing is added then).

:func:`edge_source` reads which shape and edge a curve object was made from
(its ``Source`` link), for the GUI command.
"""

from __future__ import annotations

from typing import Any

import FreeCAD

from ..fcbridge.replace_edge import DEFAULT_MAX_GAP
from .base import INPUT_GROUP, RESULT_GROUP, FeatureProxy, add_property, new_feature

__all__ = ["make_replace_edge", "ReplaceEdgeFeature", "edge_source", "curve_edge", "rebuild"]


def _is_object(x: Any) -> bool:
    return hasattr(x, "TypeId") and hasattr(x, "Document")


def _label(obj) -> str:
    return getattr(obj, "Label", None) or getattr(obj, "Name", "?")


def curve_edge(curve_obj):
    """The one edge of ``curve_obj``'s shape (global coordinates)."""
    import Part

    from sketchwb_core.bspline import CurveError

    if not _is_object(curve_obj):
        raise CurveError("give the curve as a document object (a Smooth or Remove knots result)")
    try:
        sh = Part.getShape(curve_obj)
    except Exception as err:  # Part raises plain exceptions for objects without a shape
        raise CurveError(f"{_label(curve_obj)} has no shape: {err}") from err
    if sh is None or sh.isNull() or len(sh.Edges) != 1:
        n = 0 if sh is None or sh.isNull() else len(sh.Edges)
        raise CurveError(f"{_label(curve_obj)} has {n} edges; the new curve must be one edge")
    return sh.Edges[0]


def _base_shape(shape_obj):
    import Part

    from sketchwb_core.bspline import CurveError

    if not _is_object(shape_obj):
        raise CurveError("give the shape as a document object (a Part feature, a Body)")
    try:
        sh = Part.getShape(shape_obj)
    except Exception as err:  # Part raises plain exceptions for objects without a shape
        raise CurveError(f"{_label(shape_obj)} has no shape: {err}") from err
    if sh is None or sh.isNull() or not sh.Faces:
        raise CurveError(f"{_label(shape_obj)} has no faces to put an edge back into")
    return sh


#: The last rebuild, ``(key, result)``: the command's check, ``make_replace_edge``'s and the first
#: recompute ask for the same one.
_LAST: list = []


def _rebuild_key(shape_obj, edge_name: str, curve_obj, max_gap: float) -> tuple:
    """What a rebuild depends on: the objects, the edge, the limit and their shapes' identities
    (``hashCode``: the shape data and its placement; a new shape after any change)."""
    def ident(o) -> tuple:
        sh = getattr(o, "Shape", None)
        return (o.Document.Name, o.Name, None if sh is None or sh.isNull() else sh.hashCode())

    return ident(shape_obj), ident(curve_obj), str(edge_name), float(max_gap)


def rebuild(shape_obj, edge_name: str, curve_obj, max_gap: float = DEFAULT_MAX_GAP):
    """:func:`~freecad_sketchwb.fcbridge.replace_edge.replace_edge` on the objects' shapes
    (the last result is reused while the inputs are the same)."""
    from ..fcbridge.replace_edge import replace_edge

    base, curve = _base_shape(shape_obj), curve_edge(curve_obj)
    key = _rebuild_key(shape_obj, edge_name, curve_obj, max_gap)
    if _LAST and _LAST[0][0] == key:
        return _LAST[0][1]
    res = replace_edge(base, edge_name, curve, max_gap)
    _LAST[:] = [(key, res)]
    return res


def edge_source(curve_obj) -> tuple[Any, str]:
    """``(shape object, "EdgeN")`` that ``curve_obj`` (a Smooth / Remove knots result) was made
    from: its ``Source`` must link one edge of a shape with faces."""
    from sketchwb_core.bspline import CurveError

    what = "select a Smooth or Remove knots result made from one edge of a solid or shell"
    links = list(getattr(curve_obj, "Source", None) or []) if _is_object(curve_obj) else []
    if not links:
        raise CurveError(f"{_label(curve_obj)} has no Source edge; {what}")
    if len(links) != 1:
        raise CurveError(f"{_label(curve_obj)} was made from {len(links)} objects; {what}")
    obj, subs = links[0]
    subs = [s for s in ((subs,) if isinstance(subs, str) else tuple(subs)) if s]
    if len(subs) != 1 or not subs[0].startswith("Edge"):
        shown = ", ".join(subs) if subs else "the whole object"
        raise CurveError(f"{_label(curve_obj)} was made from {_label(obj)}: {shown}, not one edge; {what}")
    _base_shape(obj)
    return obj, subs[0]


def make_replace_edge(shape_obj, edge_name: str, curve_obj, doc=None, name: str = "ReplaceEdge",
                      max_gap: float = DEFAULT_MAX_GAP):
    """Create a Replace edge object (not recomputed; call ``doc.recompute()``).

    Parameters
    ----------
    shape_obj
        The object whose shape holds the edge (not modified).
    edge_name : str
        The edge to replace (``"Edge5"``).
    curve_obj
        A one-edge object on a B-spline: the new curve.
    doc : optional
        The document (default: the shape object's).
    name : str
    max_gap : float
        Largest distance accepted between the curve and an adjacent face (mm).

    Raises
    ------
    CurveError
        Bad objects, or a curve that cannot replace the edge (checked by
        running the rebuild once; the message names the face): nothing is
        added then.
    """
    from sketchwb_core.checks import real_number

    gap = real_number(max_gap, "the largest gap (max_gap)", minimum=0)
    rebuild(shape_obj, edge_name, curve_obj, gap)
    obj = new_feature(doc or shape_obj.Document, name, ReplaceEdgeFeature)
    obj.Edge = (shape_obj, [edge_name])
    obj.Curve = curve_obj
    obj.MaxGap = gap
    if FreeCAD.GuiUp and getattr(shape_obj, "ViewObject", None) is not None:
        shape_obj.ViewObject.Visibility = False
    return obj


class ReplaceEdgeFeature(FeatureProxy):
    """Proxy of a Replace edge object (path kept stable: saved documents name it)."""

    TYPE = "Sketchwb::ReplaceEdge"
    VIEW_PROVIDER = "freecad_sketchwb.gui.replace_edge_command.ViewProviderReplaceEdge"

    def setup_properties(self, obj) -> None:
        add_property(obj, "App::PropertyLinkSub", "Edge", INPUT_GROUP,
                     "The shape and its edge to replace (the shape itself is not modified)")
        add_property(obj, "App::PropertyLink", "Curve", INPUT_GROUP, "One-edge object: the new curve of the edge")
        add_property(obj, "App::PropertyLength", "MaxGap", INPUT_GROUP,
                     "Largest distance accepted between the new curve and each face it bounds", DEFAULT_MAX_GAP)
        add_property(obj, "App::PropertyStringList", "FaceGaps", RESULT_GROUP,
                     "Each adjacent face: its surface, the gap along the edge's curve on it, the distance",
                     read_only=True)
        add_property(obj, "App::PropertyLength", "Gap", RESULT_GROUP,
                     "Largest gap between the new curve and the adjacent faces' surfaces", read_only=True)
        add_property(obj, "App::PropertyLength", "EdgeTolerance", RESULT_GROUP,
                     "Tolerance of the new edge (covers the gap)", read_only=True)
        add_property(obj, "App::PropertyFloat", "VolumeChange", RESULT_GROUP,
                     "Volume of the result minus the source's", read_only=True)
        add_property(obj, "App::PropertyBool", "CurveReversed", RESULT_GROUP,
                     "The curve ran against the edge and was reversed", read_only=True)

    def execute(self, obj) -> None:
        from sketchwb_core.bspline import CurveError

        link = obj.Edge
        if not link or not link[1]:
            raise CurveError("no edge to replace: set Edge to (shape, 'EdgeN')")
        shape_obj, subs = link[0], [s for s in link[1] if s]
        if len(subs) != 1:
            raise CurveError(f"Edge must name one edge of {_label(shape_obj)}, not {len(subs)}")
        res = rebuild(shape_obj, subs[0], obj.Curve, float(obj.MaxGap))
        rows = [f"{f.name} ({f.surface}): gap {f.gap:.3g}, distance {f.distance:.3g}" for f in res.faces]
        self.store(obj, res.shape, FaceGaps=rows, Gap=float(res.gap), EdgeTolerance=float(res.tolerance),
                   VolumeChange=float(res.volume_change), CurveReversed=bool(res.reversed))
