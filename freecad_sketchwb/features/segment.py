"""Segment: a curve cut at its feature points, one edge per segment (thesis 4.6).

``make_segment(source, accepted=None, method=..., threshold=None)`` creates a
``Part::FeaturePython`` whose ``Shape`` is a wire of ``k + 1`` edges, the
source curve cut exactly at the ``k`` accepted parameters
(:func:`sketchwb_core.splitting.split_curve`: Boehm knot insertion up to multiplicity
``p``, so segment ``i`` *is* the source on :math:`[u_i, u_{i+1}]`).

Properties
----------
Source
    The curve (any source :func:`.sources.resolve_curve` accepts).
Method, CornerAngle, Threshold
    The proposal rule (:func:`sketchwb_core.segmentation.segment`): ``multiscale``
    proposes the points whose turning excess is at least ``CornerAngle``
    (degrees, ``0 .. 180``, default 40); ``thesis`` thresholds the normalised
    distance graph at ``Threshold`` (``tr``; ``Threshold < 0`` is the thesis's
    own value for the curve).  The property the other method uses is hidden.
    Documents that stored the multiscale threshold in ``Threshold`` as a
    fraction of a half turn (0.222) open with it in ``CornerAngle`` (40).
AcceptedParameters
    The split parameters actually applied, in the source curve's domain: the
    user's edited list (points removed from the proposal, or added).  A
    recompute re-applies them to the current source, so the edits survive a
    changed source.  A parameter outside the new source's range fails the
    recompute with a message.
FollowProposal
    When true, every recompute replaces ``AcceptedParameters`` by the current
    proposal (what ``make_segment`` does when no list is given).
ProposedParameters, SplitPoints (results)
    The proposal of the last recompute, and the 3-D points at the accepted
    parameters.

Plane curves in 3-D are segmented in coordinates of their own plane (a rigid
map: parameters, distances and angles are unchanged); curves that leave their
plane are refused.

References
----------
L. Chieppa, thesis (2009), 4.6 and ch. 5.
"""

from __future__ import annotations

from typing import Any, Sequence

from .base import INPUT_GROUP, RESULT_GROUP, FeatureProxy
from .base import add_enum_property, add_property, display_points, link_value, new_feature, normalise_links, set_hidden

__all__ = ["make_segment", "SegmentFeature", "SegmentSession", "plane_curve", "segment_curve", "split_shape",
           "METHODS", "MAX_CORNER_ANGLE", "default_corner_angle", "core_threshold", "shown_threshold"]

METHODS = ("multiscale", "thesis")
#: Largest corner angle threshold, degrees (a half turn: above it nothing is proposed).
MAX_CORNER_ANGLE = 180.0


def default_corner_angle() -> float:
    """The multiscale method's default corner angle threshold, degrees (:data:`sketchwb_core.segmentation.CORNER_TURN`)."""
    from sketchwb_core.segmentation import CORNER_TURN

    return float(CORNER_TURN)


def core_threshold(method: str, value: float | None) -> float | None:
    """The core's threshold for ``value`` in the method's unit: a corner angle in
    degrees (multiscale, as a fraction of a half turn for the core) or ``tr``
    (thesis); ``None`` stays ``None`` (the method's default).

    Raises
    ------
    CurveError
        A value that is not a finite number >= 0, a corner angle above 180 degrees.
    """
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.checks import real_number

    if value is None:
        return None
    x = real_number(value, "threshold", minimum=0)
    if _method(method) == "thesis":
        return x
    if x > MAX_CORNER_ANGLE:
        raise CurveError(f"the corner angle threshold is in degrees, 0 to {MAX_CORNER_ANGLE:g}; got {value!r}")
    return x / 180.0


def shown_threshold(method: str, core_value: float) -> float:
    """The inverse of :func:`core_threshold`: degrees for multiscale, ``tr`` for thesis."""
    return float(core_value) if _method(method) == "thesis" else 180.0 * float(core_value)


def plane_curve(curve):
    """``curve`` in coordinates of its own plane: :func:`sketchwb_core.segmentation.plane_coordinates`."""
    from sketchwb_core.segmentation import plane_coordinates

    return plane_coordinates(curve)


def _method(method: str) -> str:
    from sketchwb_core.bspline import CurveError

    key = str(method).strip().lower()
    if key not in METHODS:
        raise CurveError(f"unknown segmentation method {method!r}; choose one of {', '.join(METHODS)}")
    return key


def segment_curve(curve, method: str = "multiscale", threshold: float | None = None):
    """:func:`sketchwb_core.segmentation.segment` on the curve's own plane; the
    :class:`~sketchwb_core.segmentation.Segmentation` (its ``params`` in ``curve``'s domain).
    ``threshold`` in the method's unit (:func:`core_threshold`: degrees for multiscale)."""
    from sketchwb_core.segmentation import segment

    return segment(plane_curve(curve), _method(method), core_threshold(method, threshold))


def _check_accepted(curve, params: Sequence[float]):
    import numpy as np

    from sketchwb_core.bspline import CurveError
    from sketchwb_core.checks import real_number

    try:
        items = list(params)
    except TypeError:
        raise CurveError(f"accepted parameters must be a list of numbers, got {params!r}") from None
    u = np.array([real_number(x, "accepted parameter") for x in items], dtype=float)
    a, b = curve.domain
    bad = u[(u <= a) | (u >= b)]
    if bad.size:
        raise CurveError(
            f"accepted parameter {bad[0]:g} is not inside the source curve's range ({a:g}, {b:g}); "
            "edit AcceptedParameters (or set FollowProposal)"
        )
    return np.unique(u)


def split_shape(curve, params: Sequence[float]):
    """``(wire, segments)``: the exact pieces of ``curve`` at ``params`` and
    their Part edges in one wire (edges in curve order)."""
    import Part

    from sketchwb_core.splitting import split_curve

    from ..fcbridge import curves as pb

    segs = split_curve(curve, list(params)) if len(params) else [curve]
    edges = [pb.to_edge(s) for s in segs]
    return (Part.Wire(edges) if len(edges) > 1 else edges[0]), segs


def make_segment(source: Any, accepted: Sequence[float] | None = None, method: str = "multiscale",
                 threshold: float | None = None, doc=None, name: str = "Segment"):
    """Create a Segment object (not recomputed; call ``doc.recompute()``).

    Parameters
    ----------
    source
        A document object, ``(obj, "Edge1")``, ``(obj, [...])`` or a list of these.
    accepted : sequence of float, optional
        Split parameters (in the source curve's domain); default: the
        proposal, followed on every recompute (``FollowProposal``).
    method : {"multiscale", "thesis"}
    threshold : float, optional
        The method's threshold in its unit: multiscale, the corner angle in
        degrees (``CornerAngle``, default 40); thesis, ``tr`` (``Threshold``,
        default the thesis's value for the curve).

    Raises
    ------
    CurveError
        A source that is not one plane curve, an unknown method, a bad
        threshold or parameters outside the curve.  Nothing is added then.
    """
    from .sources import resolve_curve

    links = normalise_links(source)
    curve = resolve_curve(links, what="Segment").curve
    m = _method(method)
    core_threshold(m, threshold)
    seg = segment_curve(curve, m, threshold)
    follow = accepted is None
    params = seg.params if follow else _check_accepted(curve, accepted)
    obj = new_feature(doc, name, SegmentFeature)
    obj.Source = link_value(links)
    obj.Method = m
    if m == "multiscale":
        obj.CornerAngle = default_corner_angle() if threshold is None else float(threshold)
    else:
        obj.Threshold = -1.0 if threshold is None else float(threshold)
    obj.AcceptedParameters = [float(x) for x in params]
    obj.FollowProposal = bool(follow)
    return obj


class SegmentFeature(FeatureProxy):
    """Proxy of a Segment object (path kept stable: saved documents name it)."""

    TYPE = "Sketchwb::Segment"
    VIEW_PROVIDER = "freecad_sketchwb.gui.view_providers_more.ViewProviderSegment"

    def setup_properties(self, obj) -> None:
        add_property(obj, "App::PropertyLinkSubList", "Source", INPUT_GROUP,
                     "The plane curve to cut at its feature points")
        add_enum_property(obj, "Method", "Proposal rule: multiscale turning excess, or the thesis's distance graph (4.6)",
                          METHODS, METHODS[0])
        add_property(obj, "App::PropertyAngle", "CornerAngle", INPUT_GROUP,
                     "Method multiscale: a corner turns at least this much more than its surroundings "
                     f"(degrees, 0 to {MAX_CORNER_ANGLE:g})", default_corner_angle())
        add_property(obj, "App::PropertyFloat", "Threshold", INPUT_GROUP,
                     "Method thesis: tr on the normalised distance graph (0 to 1); -1: the thesis's value "
                     "for the curve", -1.0)
        add_property(obj, "App::PropertyFloatList", "AcceptedParameters", INPUT_GROUP,
                     "Split parameters applied (source curve parameters): the user's edited list")
        add_property(obj, "App::PropertyBool", "FollowProposal", INPUT_GROUP,
                     "Replace AcceptedParameters by the proposal on every recompute", False)
        add_property(obj, "App::PropertyFloatList", "ProposedParameters", RESULT_GROUP,
                     "Feature points the method proposes on the current source", read_only=True)
        add_property(obj, "App::PropertyVectorList", "SplitPoints", RESULT_GROUP,
                     "The points where the curve is cut", read_only=True)
        add_property(obj, "App::PropertyInteger", "SegmentCount", RESULT_GROUP, "Edges of the result",
                     read_only=True)
        add_property(obj, "App::PropertyString", "SourceConversion", RESULT_GROUP,
                     "How the source edges became one B-spline", read_only=True)
        self.show_method_threshold(obj)

    @staticmethod
    def threshold_of(obj) -> float | None:
        """The object's threshold in its method's unit (degrees for multiscale); None: the default."""
        if obj.Method == "thesis":
            return None if obj.Threshold < 0 else float(obj.Threshold)
        return float(obj.CornerAngle.getValueAs("deg"))

    def show_method_threshold(self, obj) -> None:
        """Show the threshold property of the current method, hide the other one."""
        if "Method" in obj.PropertiesList:
            set_hidden(obj, "CornerAngle", obj.Method != "multiscale")
            set_hidden(obj, "Threshold", obj.Method != "thesis")

    def property_changed(self, obj, prop: str) -> None:
        if prop == "Method":
            self.show_method_threshold(obj)

    def onDocumentRestored(self, obj) -> None:
        self._legacy_threshold = "CornerAngle" not in obj.PropertiesList
        super().onDocumentRestored(obj)

    def restored(self, obj) -> None:
        """A document without ``CornerAngle`` kept the multiscale threshold in
        ``Threshold`` as a fraction of a half turn: it moves to ``CornerAngle`` in degrees."""
        if getattr(self, "_legacy_threshold", False):
            self._legacy_threshold = False
            if obj.Method == "multiscale" and obj.Threshold >= 0:
                obj.CornerAngle = 180.0 * float(obj.Threshold)
                obj.Threshold = -1.0
        self.show_method_threshold(obj)

    def execute(self, obj) -> None:
        from ..fcbridge import curves as pb
        from .sources import resolve_curve

        src = resolve_curve(obj.Source, what="Segment")
        seg = segment_curve(src.curve, obj.Method, self.threshold_of(obj))
        proposed = [float(x) for x in seg.params]
        if obj.FollowProposal:
            if list(obj.AcceptedParameters) != proposed:
                obj.AcceptedParameters = proposed
        params = _check_accepted(src.curve, obj.AcceptedParameters)
        shape, segs = split_shape(src.curve, params)
        self.store(obj, shape, ProposedParameters=proposed,
                   SplitPoints=pb.vector_list(src.curve(params)) if len(params) else [], SegmentCount=len(segs),
                   SourceConversion=src.conversion.describe())


class SegmentSession:
    """The Segment panel's model: the source curve, proposals per (method, threshold).

    ``propose(method, threshold)`` runs the segmentation (cached; ``threshold``
    in the method's unit, :func:`core_threshold`); the returned parameters are
    in the source curve's domain and ``points(u)`` gives their 3-D positions.
    """

    def __init__(self, links: Any):
        from .sources import resolve_curve

        resolved = resolve_curve(normalise_links(links), what="Segment")
        self.curve = resolved.curve
        self.description = resolved.description
        self.conversion = resolved.conversion
        self.plane = plane_curve(self.curve)  # refuses curves that are not plane, before the panel opens
        self._cache: dict = {}

    def propose(self, method: str, threshold: float | None):
        key = (_method(method), None if threshold is None else round(float(threshold), 9))
        if key not in self._cache:
            from sketchwb_core.segmentation import segment

            if len(self._cache) > 256:
                self._cache.clear()
            self._cache[key] = segment(self.plane, key[0], core_threshold(key[0], key[1]))
        return self._cache[key]

    def points(self, params):
        import numpy as np

        return display_points(self.curve(np.asarray(params, dtype=float)) if len(params)
                              else np.zeros((0, self.curve.dim)))

    def ring_radius(self, fraction: float) -> float:
        """``fraction`` of the diagonal of the curve's bounding box (marker rings)."""
        import numpy as np

        P = self.display(257)
        return float(fraction * np.linalg.norm(np.ptp(P, axis=0)))

    def basis(self):
        """``(2, 3)`` orthonormal basis of the curve's plane (XY for a plane curve in z = 0)."""
        import numpy as np

        if self.curve.dim == 2:
            return np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        P = np.asarray(self.curve.poles, dtype=float)
        _, _, vt = np.linalg.svd(P - P.mean(axis=0))
        return vt[:2]

    def nearest_parameter(self, origin, direction, samples: int = 4097) -> tuple[float, float]:
        """``(u, d)``: the parameter of the curve point nearest to the line
        ``origin + s * direction`` (a pick ray through the 3D view) and that distance.

        The distance of :math:`C(u)` to the line is
        :math:`\\lVert (C(u) - o) - ((C(u) - o) \\cdot \\hat d)\\,\\hat d \\rVert`; its minimum over
        ``samples`` uniform parameters is refined by a bounded scalar search
        between the neighbouring samples.
        """
        import numpy as np
        from scipy.optimize import minimize_scalar

        from sketchwb_core.bspline import CurveError

        o = np.asarray(origin, dtype=float).reshape(3)
        d = np.asarray(direction, dtype=float).reshape(3)
        norm = float(np.linalg.norm(d))
        if not (np.all(np.isfinite(o)) and np.isfinite(norm) and norm > 0):
            raise CurveError("a pick ray needs a finite origin and a non-zero direction")
        d = d / norm

        def dist(P):
            Q = P - o
            return np.linalg.norm(Q - np.outer(Q @ d, d), axis=1)

        a, b = self.curve.domain
        u = np.linspace(a, b, int(samples))
        i = int(np.argmin(dist(self.points(u))))
        lo, hi = u[max(i - 1, 0)], u[min(i + 1, u.size - 1)]
        best = minimize_scalar(lambda x: float(dist(self.points([x]))[0]), bounds=(lo, hi), method="bounded",
                               options={"xatol": 1e-12 * max(1.0, b - a)})
        x = float(best.x)
        return x, float(dist(self.points([x]))[0])

    def display(self, n: int = 1025):
        import numpy as np

        return self.points(np.linspace(*self.curve.domain, n))
