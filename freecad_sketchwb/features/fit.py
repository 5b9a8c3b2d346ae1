"""Fit: points, a polyline or a wire -> one B-spline, as a parametric object.

``make_fit(points_or_source)`` creates a ``Part::FeaturePython`` whose
``execute`` fits the points by :func:`sketchwb_core.fitting.fit_stroke` (thesis 4.5:
least squares onto the endpoint-interpolating uniform cubic with ``2**j + 3``
poles, chord-length parameters), optionally followed by the tremor filter
(:func:`sketchwb_core.smoothing.tremor_filter`).  The points come from the linked
vertices / polyline / wire (:func:`.sources.resolve_points`: a parametric
link, refitted when the source changes) or, without a link, from the
``Points`` property.  Points with every ``z == 0`` are fitted in the plane.

Residuals are geometric: the distance of each point from the resulting curve.
"""

from __future__ import annotations

from typing import Any

from .base import INPUT_GROUP, RESULT_GROUP, FeatureProxy, add_property, link_value, new_feature, normalise_links

__all__ = ["make_fit", "FitFeature", "fit_points", "FitOutcome", "AUTOMATIC"]

#: ``Level`` and ``FilterStrength`` value meaning "chosen automatically".
AUTOMATIC = -1


def _as_points(data: Any):
    import numpy as np

    from sketchwb_core.bspline import CurveError

    try:
        P = np.array([[float(v.x), float(v.y), float(v.z)] if hasattr(v, "x") else v for v in data], dtype=float)
    except (TypeError, ValueError) as err:
        raise CurveError(f"points must be numbers or FreeCAD vectors: {err}") from None
    if P.ndim != 2 or P.shape[1] not in (2, 3):
        raise CurveError(f"points must have shape (N, 2) or (N, 3), got {P.shape}")
    if P.shape[1] == 2:
        P = np.c_[P, np.zeros(P.shape[0])]
    return P


def make_fit(points_or_source: Any, level: int | None = None, tremor_filter: bool = False,
             strength: float | None = None, doc=None, name: str = "Fit"):
    """Create a Fit object (not recomputed; call ``doc.recompute()``).

    Parameters
    ----------
    points_or_source
        Either a source - a document object, ``(obj, ["Vertex1", ...])``,
        ``(obj, "Edge1")`` or a list of these: vertices in drawing order, a
        polyline, a wire - or the points themselves, ``(N, 2|3)`` numbers or
        ``FreeCAD.Vector`` s, stored in ``Points``.
    level : int, optional
        Level ``j >= 0`` of the fit (``2**j + 3`` poles); ``None`` (or -1, as
        the ``Level`` property stores it): from the point count.
    tremor_filter : bool
        Smooth the fit at a fractional level (thesis 4.5).
    strength : float, optional
        Filter strength in levels, a number >= 0; ``None``: chosen from the residuals.

    Raises
    ------
    CurveError
        Bad selection or points (fewer than 4 distinct, NaN, ...), a level that
        is not a whole number >= 0, a strength that is not a number >= 0.
    """
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.checks import real_number, whole_number
    from sketchwb_core.fitting import fit_stroke

    from ..fcbridge import curves as pb
    from .sources import planar, resolve_points

    links, pts = None, None
    try:
        links = normalise_links(points_or_source)
    except CurveError:
        pts = _as_points(points_or_source)
    if links is not None:
        pts = resolve_points(links).points
    lv = AUTOMATIC if level is None or level == AUTOMATIC else whole_number(level, "level", minimum=0)
    st = float(AUTOMATIC) if strength is None else real_number(strength, "filter strength", minimum=0)
    fit_stroke(planar(pts), None if lv < 0 else lv)  # validates the points before anything is created
    obj = new_feature(doc, name, FitFeature)
    if links is not None:
        obj.Source = link_value(links)
    else:
        obj.Points = pb.vector_list(pts)
    obj.Level = int(lv)
    obj.TremorFilter = bool(tremor_filter)
    obj.FilterStrength = st
    return obj


class FitOutcome:
    """Result of :func:`fit_points`: the curve, its level and the residuals."""

    def __init__(self, curve, level: float, fit, residuals):
        self.curve = curve
        self.level = level
        self.fit = fit
        self.residuals = residuals


def fit_points(points, level: int | None = None, tremor_filter: bool = False, strength: float | None = None):
    """Fit (and filter) points; what :class:`FitFeature` computes.

    Returns a :class:`FitOutcome`; residuals are point-to-curve distances.
    """
    from sketchwb_core.distance_estimate import estimate_point_distances
    from sketchwb_core.fitting import fit_stroke
    from sketchwb_core.smoothing import tremor_filter as _filter

    from .sources import planar

    fit = fit_stroke(planar(points), level)
    curve, L = fit.curve, float(fit.level)
    if tremor_filter:
        curve, L = _filter(fit, strength)
    res = estimate_point_distances(fit.points, curve)
    return FitOutcome(curve, L, fit, res)


class FitFeature(FeatureProxy):
    """Proxy of a Fit object (path kept stable: saved documents name it)."""

    TYPE = "Sketchwb::Fit"
    VIEW_PROVIDER = "freecad_sketchwb.gui.view_providers.ViewProviderFit"

    def setup_properties(self, obj) -> None:
        add_property(obj, "App::PropertyLinkSubList", "Source", INPUT_GROUP,
                     "Vertices in drawing order, a polyline or a wire; empty: use Points")
        add_property(obj, "App::PropertyVectorList", "Points", INPUT_GROUP, "Points to fit when Source is empty")
        add_property(obj, "App::PropertyInteger", "Level", INPUT_GROUP,
                     "Level j of the fit (2**j + 3 poles); -1: from the number of points", -1)
        add_property(obj, "App::PropertyBool", "TremorFilter", INPUT_GROUP,
                     "Smooth the fit at a fractional level to take out hand tremor", False)
        add_property(obj, "App::PropertyFloat", "FilterStrength", INPUT_GROUP,
                     "Tremor filter strength in levels below the fit; -1: chosen from the residuals", -1.0)
        add_property(obj, "App::PropertyInteger", "PointCount", RESULT_GROUP, "Distinct points fitted",
                     read_only=True)
        add_property(obj, "App::PropertyInteger", "PoleCount", RESULT_GROUP, "Poles of the result", read_only=True)
        add_property(obj, "App::PropertyFloat", "FitLevel", RESULT_GROUP,
                     "Level of the result (fractional after the tremor filter)", read_only=True)
        add_property(obj, "App::PropertyLength", "RmsResidual", RESULT_GROUP,
                     "Root mean square distance of the points from the curve", read_only=True)
        add_property(obj, "App::PropertyLength", "MaxResidual", RESULT_GROUP,
                     "Largest distance of a point from the curve", read_only=True)
        add_property(obj, "App::PropertyBool", "Regularised", RESULT_GROUP,
                     "Spans without points were filled by a small smoothness penalty", read_only=True)

    def points(self, obj):
        from sketchwb_core.bspline import CurveError

        from .sources import resolve_points

        if obj.Source:
            return resolve_points(obj.Source).points
        if not obj.Points:
            raise CurveError("Fit has neither a Source nor Points")
        return _as_points(obj.Points)

    def execute(self, obj) -> None:
        import numpy as np

        from ..fcbridge import curves as pb

        out = fit_points(
            self.points(obj),
            None if obj.Level < 0 else int(obj.Level),
            bool(obj.TremorFilter),
            None if obj.FilterStrength < 0 else float(obj.FilterStrength),
        )
        obj.Shape = pb.to_edge(out.curve)
        obj.PointCount = int(out.fit.points.shape[0])
        obj.PoleCount = int(out.curve.n_poles)
        obj.FitLevel = float(out.level)
        obj.RmsResidual = float(np.sqrt(np.mean(out.residuals**2)))
        obj.MaxResidual = float(out.residuals.max())
        obj.Regularised = bool(out.fit.regularised)
        self.stamp(obj)
