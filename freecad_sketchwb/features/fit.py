"""Fit: points, a polyline or a wire -> one B-spline, as a parametric object.

``make_fit(points_or_source)`` creates a ``Part::FeaturePython`` whose
``execute`` fits the points by :func:`sketchwb_core.fitting.fit_stroke` (thesis 4.5:
least squares onto the endpoint-interpolating uniform cubic with ``2**j + 3``
poles, chord-length parameters), optionally followed by the tremor filter
(:func:`sketchwb_core.smoothing.tremor_filter`).  The points come from the linked
vertices / polyline / wire (:func:`.sources.resolve_points`: a parametric
link, refitted when the source changes) or, without a link, from the
``Points`` property.  Points with every ``z == 0`` are fitted in the plane.

Two modes (``Mode``):

* ``tolerance`` (the default of a new object): the coarsest level whose fit
  lies within ``Tolerance`` of the points, both ways (certified; no level
  with fewer poles is within it:
  :func:`sketchwb_core.fit_tolerance.fit_to_tolerance`); ``Tolerance`` 0 (or
  less) means the default, :data:`~sketchwb_core.fit_tolerance.DEFAULT_TOLERANCE_FRACTION`
  of the points' bounding diagonal, which :func:`make_fit` stores;
* ``level``: the fit at ``Level`` (``2**j + Degree`` poles), optionally
  followed by the tremor filter.  Objects saved before the modes existed
  open in this mode, computing what they did.

Closed points (``Closed``): ``auto`` (a new object's default) fits points
whose last repeats the first - a closed wire or polyline - as a closed
stroke, a periodic cubic with ``4 * 2**j`` poles that is C2 at the seam too
(:func:`sketchwb_core.periodic_fitting.fit_closed`; in tolerance mode the
coarsest such level on which every point lies within ``Tolerance``), and
other points as an open curve; ``closed`` always fits a periodic curve,
``open`` never (objects saved before the setting existed).  The Shape of a
closed fit is a periodic ``Part.BSplineCurve``.

``Degree`` (3 to 7, default 3) is the degree of the fit; the tremor filter
smooths the cubic only.  Residuals are geometric: the distance of each point
from the resulting curve; ``Deviation`` is the certified two-sided distance
between the curve and the points' polyline.
"""

from __future__ import annotations

from typing import Any

from .base import (INPUT_GROUP, RESULT_GROUP, FeatureProxy, add_enum_property, add_property, link_value, new_feature,
                   normalise_links)

__all__ = ["make_fit", "FitFeature", "fit_points", "FitOutcome", "AUTOMATIC", "MODES", "CLOSED", "fit_mode",
           "closed_fit_wanted"]

#: ``Level`` and ``FilterStrength`` value meaning "chosen automatically".
AUTOMATIC = -1
#: What ``Mode`` takes: the fewest poles within ``Tolerance``, or the fit at ``Level``.
MODES = ("tolerance", "level")
#: What ``Closed`` takes: periodic when the points close on themselves, always, never.
CLOSED = ("auto", "closed", "open")


def closed_fit_wanted(closed: str, points) -> bool:
    """Whether ``Closed`` = ``closed`` fits ``points`` as a periodic curve (module doc)."""
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.periodic_fitting import points_are_closed

    key = str(closed).strip().lower()
    if key not in CLOSED:
        raise CurveError(f"Fit's Closed setting is 'auto', 'closed' or 'open', got {closed!r}")
    return key == "closed" or (key == "auto" and points_are_closed(points))


def fit_mode(mode, level=None, tremor_filter: bool = False) -> str:
    """``mode`` checked; None: ``level`` when a level or the tremor filter is asked for, else ``tolerance``."""
    from sketchwb_core.bspline import CurveError

    if mode is None:
        return "level" if (level is not None and level != AUTOMATIC) or tremor_filter else "tolerance"
    key = str(mode).strip().lower()
    if key not in MODES:
        raise CurveError(f"Fit mode is 'tolerance' or 'level', got {mode!r}")
    if key == "tolerance" and tremor_filter:
        raise CurveError("the tremor filter applies to a fit at a level: use mode 'level' with it")
    return key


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
             strength: float | None = None, doc=None, name: str = "Fit", *, mode: str | None = None,
             tolerance: float | None = None, degree: int = 3, closed: str = "auto"):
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
    mode : {"tolerance", "level"}, optional
        None: ``"level"`` when ``level`` or ``tremor_filter`` is given, else
        ``"tolerance"`` (:func:`fit_mode`).
    tolerance : float, optional
        Tolerance mode: the largest two-sided distance, > 0; ``None``: the
        default from the points (stored in ``Tolerance``).
    degree : int
        Degree of the fit, 3 to 7.
    closed : {"auto", "closed", "open"}
        Periodic fit of closed points (module doc).

    Raises
    ------
    CurveError
        Bad selection or points (fewer than 4 distinct, NaN, ...), a level that
        is not a whole number >= 0, a strength that is not a number >= 0, a
        bad mode, tolerance or degree, the tremor filter in tolerance mode or
        with a degree other than 3, a tolerance no level reaches.
    """
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.checks import real_number, whole_number
    from sketchwb_core.fit_tolerance import checked_tolerance, default_tolerance, fit_to_tolerance
    from sketchwb_core.fitting import checked_degree, clean_points, fit_stroke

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
    md = fit_mode(mode, level, tremor_filter)
    deg = checked_degree(degree)
    if tremor_filter and deg != 3:
        raise CurveError(f"the tremor filter smooths the cubic fit, not one of degree {deg}")
    P = planar(pts)
    if closed_fit_wanted(closed, P):
        fit_points(P, None if lv < 0 else lv, tremor_filter, None, md, tolerance, deg, "closed")
        tol = default_tolerance(P) if tolerance is None else checked_tolerance(tolerance)
    elif md == "tolerance":
        clean_points(P)
        tol = default_tolerance(P) if tolerance is None else checked_tolerance(tolerance)
        fit_to_tolerance(P, tol, deg)  # validates points and tolerance before anything is created
    else:
        tol = 0.0 if tolerance is None else checked_tolerance(tolerance)
        fit_stroke(P, None if lv < 0 else lv, deg)  # validates the points before anything is created
    obj = new_feature(doc, name, FitFeature)
    if links is not None:
        obj.Source = link_value(links)
    else:
        obj.Points = pb.vector_list(pts)
    obj.Level = int(lv)
    obj.TremorFilter = bool(tremor_filter)
    obj.FilterStrength = st
    obj.Mode = md
    obj.Tolerance = float(tol)
    obj.Degree = int(deg)
    obj.Closed = str(closed).strip().lower()
    return obj


class FitOutcome:
    """Result of :func:`fit_points`: the curve, its level, the residuals and the deviation.

    ``deviation`` is the certified two-sided distance between the curve and
    the points' polyline; ``tolerance`` the tolerance of tolerance mode (None
    in level mode); ``coarser_deviation`` that of the level below in
    tolerance mode (None on level 0 and in level mode).
    """

    def __init__(self, curve, level: float, fit, residuals, deviation: float = float("nan"),
                 tolerance: float | None = None, coarser_deviation: float | None = None):
        self.curve = curve
        self.level = level
        self.fit = fit
        self.residuals = residuals
        self.deviation = deviation
        self.tolerance = tolerance
        self.coarser_deviation = coarser_deviation
        self.periodic = None


def fit_points(points, level: int | None = None, tremor_filter: bool = False, strength: float | None = None,
               mode: str = "level", tolerance: float | None = None, degree: int = 3, closed: str = "open"):
    """Fit (and filter) points; what :class:`FitFeature` computes.

    ``mode="tolerance"``: :func:`sketchwb_core.fit_tolerance.fit_to_tolerance`
    with ``tolerance`` (None or <= 0: the default from the points); else the
    fit at ``level``.  Returns a :class:`FitOutcome`; residuals are
    point-to-curve distances.  ``closed`` (:func:`closed_fit_wanted`): a
    periodic fit; its ``curve`` is then the exact clamped form and
    ``periodic`` the :class:`~sketchwb_core.periodic.PeriodicCurve`.
    """
    from sketchwb_core.distance_estimate import estimate_point_distances
    from sketchwb_core.fit_tolerance import default_tolerance, fit_deviation, fit_to_tolerance
    from sketchwb_core.fitting import fit_stroke
    from sketchwb_core.smoothing import tremor_filter as _filter

    from .sources import planar

    P = planar(points)
    md = fit_mode(mode, level, tremor_filter)
    if closed_fit_wanted(closed, P):
        return _closed_fit(P, level, tremor_filter, md, tolerance, degree)
    if md == "tolerance":
        tol = default_tolerance(P) if tolerance is None or tolerance <= 0 else float(tolerance)
        res = fit_to_tolerance(P, tol, degree)
        fit = res.fit
        dists = estimate_point_distances(fit.points, fit.curve)
        return FitOutcome(fit.curve, float(fit.level), fit, dists, res.deviation, res.tolerance,
                          res.coarser_deviation)
    if tremor_filter and int(degree) != 3:
        from sketchwb_core.bspline import CurveError

        raise CurveError(f"the tremor filter smooths the cubic fit, not one of degree {degree}")
    fit = fit_stroke(P, level, degree)
    curve, L = fit.curve, float(fit.level)
    if tremor_filter:
        curve, L = _filter(fit, strength)
    dists = estimate_point_distances(fit.points, curve)
    return FitOutcome(curve, L, fit, dists, fit_deviation(fit, curve)[0])


def _closed_fit(P, level, tremor_filter: bool, mode: str, tolerance, degree: int) -> FitOutcome:
    """:func:`fit_points` of closed points: the periodic fit."""
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.distance_estimate import estimate_point_distances
    from sketchwb_core.fit_tolerance import default_tolerance
    from sketchwb_core.periodic_fitting import closed_fit_deviation, fit_closed

    if tremor_filter:
        raise CurveError("the tremor filter smooths open fits; set Closed to 'open' to use it")
    if int(degree) != 3:
        raise CurveError(f"a closed fit is a periodic cubic, not of degree {degree}; set Degree to 3")
    tol = None
    if mode == "tolerance":
        tol = default_tolerance(P) if tolerance is None or tolerance <= 0 else float(tolerance)
    fit = fit_closed(P, level=None if mode == "tolerance" or level is None or level < 0 else int(level), tol=tol)
    curve = fit.curve.to_clamped()
    out = FitOutcome(curve, float(fit.level), fit, estimate_point_distances(fit.points, curve),
                     closed_fit_deviation(fit), tol)
    out.periodic = fit.curve
    return out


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
        # objects saved before the modes existed open in level mode, computing what they did
        add_enum_property(obj, "Mode", "tolerance: the fewest poles within Tolerance of the points; level: the "
                          "fit at Level", MODES, "level")
        add_property(obj, "App::PropertyLength", "Tolerance", INPUT_GROUP,
                     "Tolerance mode: largest distance between the curve and the points (both ways); "
                     "0: 3 % of the points' bounding diagonal", 0.0)
        add_property(obj, "App::PropertyInteger", "Degree", INPUT_GROUP, "Degree of the fit, 3 to 7", 3)
        # objects saved before the setting existed fit open curves, as they did
        add_enum_property(obj, "Closed", "auto: points that close on themselves (a closed wire) get a periodic "
                          "fit, C2 at the seam; closed: always; open: never", CLOSED, "open")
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
        add_property(obj, "App::PropertyLength", "Deviation", RESULT_GROUP,
                     "Two-sided distance between the curve and the points' polyline (certified upper bound)",
                     read_only=True)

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
            mode=str(obj.Mode),
            tolerance=float(getattr(obj.Tolerance, "Value", obj.Tolerance)),
            degree=int(obj.Degree),
            closed=str(getattr(obj, "Closed", "open")),
        )
        if out.periodic is not None:
            from ..fcbridge.periodic import to_periodic_edge

            obj.Shape = to_periodic_edge(out.periodic)
        else:
            obj.Shape = pb.to_edge(out.curve)
        obj.PointCount = int(out.fit.points.shape[0])
        obj.PoleCount = int((out.periodic if out.periodic is not None else out.curve).n_poles)
        obj.FitLevel = float(out.level)
        obj.RmsResidual = float(np.sqrt(np.mean(out.residuals**2)))
        obj.MaxResidual = float(out.residuals.max())
        obj.Regularised = bool(out.fit.regularised)
        obj.Deviation = float(out.deviation)
        self.stamp(obj)
