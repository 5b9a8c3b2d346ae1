"""Smooth: the source curve within a tolerance, or at a real multiresolution level.

``make_smooth(source, level=None, continuity=..., tolerance=None, match_start=None,
match_end=None)`` creates a ``Part::FeaturePython`` whose ``execute`` smooths
the source edges (joined into one curve by :mod:`.sources`):

* ``Mode`` ``tolerance`` (the default of new objects): the fewest poles, and on
  them the smoothest level, whose certified two-sided distance from the source
  is at most ``Tolerance`` (:func:`sketchwb_core.smoothing.smooth_to_tolerance`;
  by default :func:`sketchwb_core.smoothing.default_tolerance`, a thousandth of
  the source's size);
* ``Mode`` ``level``: the curve at the real level ``Level``,
  :math:`f^{L} = (1 - t) f^{j} + t f^{j+1}` for ``L = j + t`` (thesis 4.5,
  :func:`sketchwb_core.smoothing.smooth`); ``Level`` runs over
  ``[0, FinestLevel]``, a level outside fails the recompute with a message.

The source is refitted onto a uniform cubic with ``2**n + 3`` poles when it
is not one already (``n`` is ``FinestLevel``), and the result never has more
poles than the source.  ``Continuity``: ``none``, ``C0`` (end points kept),
``C1`` (also end tangents), ``C2`` (also curvature; thesis 4.7), ``G1`` (end
points and tangent directions, the tangent lengths free), ``G2`` (also the
curvature vectors; :mod:`sketchwb_core.end_conditions`).  ``MatchStart`` and
``MatchEnd`` (an edge meeting that end) make the end take the neighbour's
point, tangent and curvature instead (:func:`sketchwb_core.end_conditions.match_end`);
:func:`adjacent_edges` finds such edges in the source's own shape.

Closed sources (``Closed``): ``auto`` (a new object's default) smooths a
closed source whose seam is smooth (no corner where its ends meet,
:func:`sketchwb_core.periodic_smoothing.seam_info`) in tolerance mode as a
periodic curve - ``4 * 2**j`` poles, C2 at the seam as everywhere, a periodic
``Part.BSplineCurve`` (:func:`sketchwb_core.periodic_smoothing.smooth_closed_to_tolerance`,
and in level mode :func:`~sketchwb_core.periodic_smoothing.smooth_closed` at
the periodic level ``Level``); ``Continuity`` has no ends to act on there, and
a matched end or an exact conic keeps the open path.  ``open`` smooths every
source with ends.

Documents saved before ``Mode`` existed open in ``level`` mode, and those
saved before ``Closed`` existed with ``Closed`` = ``open`` (their objects
compute what they computed).

:class:`SmoothSession` is the live preview's model: the refit and the
:class:`~sketchwb_core.multires.Multiresolution` are built once per source, display
parameters and collocation matrices once per level, so one slider step costs a
sparse product (see the GUI test for the timing).
"""

from __future__ import annotations

from typing import Any

from .base import (
    INPUT_GROUP,
    RESULT_GROUP,
    FeatureProxy,
    add_enum_property,
    add_property,
    display_points,
    link_value,
    new_feature,
    normalise_links,
)

__all__ = ["make_smooth", "SmoothFeature", "SmoothSession", "PeriodicSmoothSession", "session_for",
           "CONTINUITIES", "DEFAULT_CONTINUITY", "MODES", "adjacent_edges", "match_link_targets"]

CONTINUITIES = ("none", "C0", "C1", "C2", "G1", "G2")
DEFAULT_CONTINUITY = "C0"
#: Smooth within ``Tolerance`` (the default) or at ``Level``.
MODES = ("tolerance", "level")
#: Display samples of the preview: 8 a span of the finest level, within these bounds.
MIN_DISPLAY_SAMPLES = 513
MAX_DISPLAY_SAMPLES = 16385
#: :func:`adjacent_edges`: a vertex within this fraction of the curve's size meets an end.
MEET_REL_TOL = 1e-6


def _link_pair(link: Any, what: str):
    """``(obj, "EdgeN")`` from ``obj``, ``(obj, "EdgeN")`` or ``(obj, ["EdgeN"])``."""
    from sketchwb_core.bspline import CurveError

    links = normalise_links(link)
    if len(links) != 1 or len(links[0][1]) > 1:
        raise CurveError(f"{what} is one edge: (object, 'EdgeN') or an object of one edge, got {link!r}")
    obj, subs = links[0]
    return obj, (subs[0] if subs else "")


def _link_curve(obj, sub: str, what: str):
    from sketchwb_core.bspline import CurveError

    from .sources import resolve_curve

    try:
        return resolve_curve([(obj, (sub,) if sub else ())], what=what).curve
    except CurveError as err:
        raise CurveError(f"{what}: {err}") from None


def match_link_targets(curve, match_start: Any = None, match_end: Any = None):
    """``(start target or None, end target or None)`` for ``curve`` from the neighbour links
    (each an ``(obj, sub)`` pair or None): a neighbour must meet its end
    (:func:`sketchwb_core.end_conditions.match_end`)."""
    from sketchwb_core.end_conditions import match_end as meet

    out = []
    for link, side, what in ((match_start, "start", "MatchStart"), (match_end, "end", "MatchEnd")):
        if link is None or not link[0]:
            out.append(None)
            continue
        nb = _link_curve(link[0], link[1], what)
        out.append(meet(curve, nb, end=side)[1])
    return out[0], out[1]


def _link_prop(link):
    """What to assign to an ``App::PropertyLinkSub``."""
    if link is None:
        return None
    obj, sub = link
    return (obj, [sub]) if sub else (obj, [])


def _prop_link(value):
    """``(obj, sub)`` or None from an ``App::PropertyLinkSub`` value."""
    if not value:
        return None
    obj, subs = value[0], list(value[1] or [])
    if obj is None:
        return None
    return obj, (subs[0] if subs else "")


def adjacent_edges(links: Any, curve=None) -> tuple:
    """``((obj, "EdgeK") or None, same for the end)``: an edge of the source object's own shape
    (not one of the source edges) that meets the start / the end of the joined curve.

    Where several meet an end (a corner of a solid), the one continuing the
    curve most smoothly is taken (the smallest angle between its tangent and
    the curve's at that end).
    """
    import numpy as np

    import Part

    from ..fcbridge import curves as pb
    from .sources import resolve_curve

    links = normalise_links(links)
    if curve is None:
        curve = resolve_curve(links, what="Smooth").curve
    a, b = curve.domain
    ends = [np.asarray(curve(a), dtype=float), np.asarray(curve(b), dtype=float)]
    tangents = [np.asarray(curve(a, 1), dtype=float), np.asarray(curve(b, 1), dtype=float)]
    size = float(np.linalg.norm(np.ptp(curve(np.linspace(a, b, 65)), axis=0))) or 1.0
    tol = MEET_REL_TOL * size
    used = {(o.Name, s) for o, subs in links for s in subs}
    out: list = [None, None]
    for obj in dict.fromkeys(o for o, _ in links):
        try:
            shape = Part.getShape(obj)
        except Exception:
            continue
        best: list = [None, None]
        for k, edge in enumerate(shape.Edges, start=1):
            name = f"Edge{k}"
            if (obj.Name, name) in used or (obj.Name, "") in used:
                continue
            for v in edge.Vertexes:
                P = np.array([v.Point.x, v.Point.y, v.Point.z])[: ends[0].size]
                for i in (0, 1):
                    if np.linalg.norm(P - ends[i]) > tol:
                        continue
                    try:
                        nb = pb.convert_edge(edge).curve
                    except Exception:
                        continue
                    u0, u1 = nb.domain
                    here = u0 if np.linalg.norm(nb(u0) - ends[i]) <= np.linalg.norm(nb(u1) - ends[i]) else u1
                    t = np.asarray(nb(here, 1), dtype=float)
                    n0, n1 = np.linalg.norm(t), np.linalg.norm(tangents[i])
                    cosang = abs(float(t @ tangents[i]) / (n0 * n1)) if n0 > 0 and n1 > 0 else 0.0
                    if best[i] is None or cosang > best[i][0]:
                        best[i] = (cosang, (obj, name))
        for i in (0, 1):
            if out[i] is None and best[i] is not None:
                out[i] = best[i][1]
    return out[0], out[1]


def make_smooth(source: Any, level: float | None = None, continuity: str = DEFAULT_CONTINUITY, doc=None,
                name: str = "Smooth", tolerance: float | None = None, match_start: Any = None,
                match_end: Any = None):
    """Create a Smooth object (not recomputed; call ``doc.recompute()``).

    Parameters
    ----------
    source
        A document object, ``(obj, "Edge1")``, ``(obj, ["Edge1", "Edge2"])`` or a
        list of these: edges meeting end to end, or whole wires.
    level : float, optional
        Level mode: the real level ``L >= 0`` (at most the source's finest
        level, checked on recompute).
    continuity : {"none", "C0", "C1", "C2", "G1", "G2"}
        End conditions kept from the source (thesis 4.7; G1, G2 geometric).
    tolerance : float, optional
        Tolerance mode: the largest two-sided distance (mm, > 0) from the
        source.  With neither ``level`` nor ``tolerance``: tolerance mode at
        :func:`sketchwb_core.smoothing.default_tolerance` of the source.
    match_start, match_end : optional
        An edge meeting the start / the end of the source (``(obj, "EdgeN")``
        or an object of one edge): that end takes its point, tangent and
        curvature (:func:`adjacent_edges` finds the edges of the source's own
        shape that meet its ends).

    Returns
    -------
    The new object: ``Mode`` ``"tolerance"`` or ``"level"``.

    Raises
    ------
    CurveError
        A selection that is not a curve, both ``level`` and ``tolerance``, a
        level that is not a number >= 0, a tolerance that is not > 0, an
        unknown continuity, ``none`` with a tolerance or a match, a match edge
        that does not meet its end.  Nothing is added to the document then.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 and 4.7.

    Examples
    --------
    >>> obj = make_smooth((part, "Edge3"), tolerance=0.05, continuity="G2")  # doctest: +SKIP
    >>> obj = make_smooth((part, "Edge3"), level=3.5, continuity="C1")  # doctest: +SKIP
    """
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.checks import real_number
    from sketchwb_core.multires import parse_continuity
    from sketchwb_core.smoothing import default_tolerance

    from .sources import resolve_curve

    links = normalise_links(source)
    curve = resolve_curve(links, what="Smooth").curve
    cont = parse_continuity(continuity)
    if level is not None and tolerance is not None:
        raise CurveError("give a level or a tolerance, not both")
    if level is not None:
        L = real_number(level, "level", minimum=0)
        mode, tol = "level", None
    else:
        mode, L = "tolerance", None
        tol = default_tolerance(curve) if tolerance is None else real_number(tolerance, "tolerance")
        if not tol > 0:
            raise CurveError(f"the tolerance must be a distance > 0, got {tolerance!r}")
        if cont == "none":
            raise CurveError("smoothing to a tolerance keeps the end points: use continuity C0, C1, C2, G1 or G2")
    starts = None if match_start is None else _link_pair(match_start, "MatchStart")
    ends = None if match_end is None else _link_pair(match_end, "MatchEnd")
    if (starts or ends) and cont == "none":
        raise CurveError("matching an end to a neighbour needs end conditions: use continuity C0, C1, C2, G1 or G2")
    match_link_targets(curve, starts, ends)  # the neighbours meet their ends: checked before the object exists
    obj = new_feature(doc, name, SmoothFeature)
    obj.Source = link_value(links)
    obj.Mode = mode
    if L is not None:
        obj.Level = L
    if tol is not None:
        obj.Tolerance = float(tol)
    obj.Continuity = cont
    if starts is not None:
        obj.MatchStart = _link_prop(starts)
    if ends is not None:
        obj.MatchEnd = _link_prop(ends)
    return obj


class SmoothFeature(FeatureProxy):
    """Proxy of a Smooth object (path kept stable: saved documents name it)."""

    TYPE = "Sketchwb::Smooth"
    VIEW_PROVIDER = "freecad_sketchwb.gui.view_providers.ViewProviderSmooth"

    def setup_properties(self, obj) -> None:
        saved_before_modes = "Level" in obj.PropertiesList and "Mode" not in obj.PropertiesList
        saved_before_closed = "Level" in obj.PropertiesList and "Closed" not in obj.PropertiesList
        add_property(obj, "App::PropertyLinkSubList", "Source", INPUT_GROUP,
                     "Edges meeting end to end, or whole wires, joined into the curve to smooth")
        add_enum_property(obj, "Mode", "tolerance: the fewest poles within Tolerance; level: the curve at Level",
                          MODES, "level" if saved_before_modes else "tolerance")
        add_property(obj, "App::PropertyLength", "Tolerance", INPUT_GROUP,
                     "Mode tolerance: largest two-sided distance from the source", 0.1)
        add_property(obj, "App::PropertyFloat", "Level", INPUT_GROUP,
                     "Mode level: real multiresolution level L: 0 is one cubic Bezier segment, "
                     "FinestLevel is the source itself (refitted); the result has 2**ceil(L) + 3 poles", 0.0)
        add_enum_property(obj, "Continuity", "What the result keeps of the source at both ends: none, C0 end points, "
                          "C1 also tangents, C2 also curvature; G1 tangent directions, G2 also curvature "
                          "(tangent lengths free)", CONTINUITIES, DEFAULT_CONTINUITY)
        if tuple(obj.getEnumerationsOfProperty("Continuity")) != CONTINUITIES:  # saved before G1, G2
            kept = obj.Continuity
            obj.Continuity = list(CONTINUITIES)
            obj.Continuity = kept
        add_enum_property(obj, "Closed", "auto: a closed source with a smooth seam becomes a periodic curve, C2 at "
                          "the seam (Level: the periodic level, 4 * 2**ceil(L) poles); open: smoothed with ends",
                          ("auto", "open"), "open" if saved_before_closed else "auto")
        add_property(obj, "App::PropertyLinkSub", "MatchStart", INPUT_GROUP,
                     "An edge meeting the start: the start takes its point, tangent and curvature")
        add_property(obj, "App::PropertyLinkSub", "MatchEnd", INPUT_GROUP,
                     "An edge meeting the end: the end takes its point, tangent and curvature")
        add_property(obj, "App::PropertyInteger", "FinestLevel", RESULT_GROUP,
                     "Finest level of the source (2**n + 3 poles after the refit)", read_only=True)
        add_property(obj, "App::PropertyFloat", "ResultLevel", RESULT_GROUP,
                     "The level taken (Mode tolerance: the one found; -1: an exact conic kept as it is)",
                     read_only=True)
        add_property(obj, "App::PropertyInteger", "PoleCount", RESULT_GROUP, "Poles of the result", read_only=True)
        add_property(obj, "App::PropertyInteger", "SourcePoles", RESULT_GROUP, "Poles of the source curve",
                     read_only=True)
        add_property(obj, "App::PropertyLength", "Deviation", RESULT_GROUP,
                     "Largest distance between the result and the source (Hausdorff, certified)", read_only=True)
        add_property(obj, "App::PropertyLength", "RefitDeviation", RESULT_GROUP,
                     "Distance of the uniform refit from the source (0 when none was needed)", read_only=True)
        add_property(obj, "App::PropertyString", "SourceConversion", RESULT_GROUP,
                     "How the source edges became one B-spline", read_only=True)

    def execute(self, obj) -> None:
        from sketchwb_core.bspline import CurveError
        from sketchwb_core.periodic_smoothing import smooth_within
        from sketchwb_core.smoothing import smooth

        from ..fcbridge import curves as pb
        from .sources import resolve_curve

        src = resolve_curve(obj.Source, what="Smooth")
        match = match_link_targets(src.curve, _prop_link(obj.MatchStart), _prop_link(obj.MatchEnd))
        if obj.Mode == "tolerance":
            tol = float(obj.Tolerance)
            if not tol > 0:
                raise CurveError(f"Tolerance must be a distance > 0, got {tol:g}")
            res = smooth_within(src.curve, tol, obj.Continuity, match=match, closed=str(getattr(obj, "Closed", "open")))
        else:
            from sketchwb_core.periodic_smoothing import periodic_wanted, smooth_closed

            if periodic_wanted(src.curve, str(getattr(obj, "Closed", "open")), match):
                res = smooth_closed(src.curve, obj.Level)
            else:
                res = smooth(src.curve, obj.Level, obj.Continuity, match=match)
        level = -1.0 if isinstance(res.level, str) else float(res.level)
        if res.continuity == "periodic":
            from ..fcbridge.periodic import to_periodic_edge

            shape = to_periodic_edge(res.curve)
        else:
            shape = pb.to_edge(res.curve)
        self.store(obj, shape, FinestLevel=int(res.finest_level), ResultLevel=level,
                   PoleCount=int(res.curve.n_poles), SourcePoles=int(src.curve.n_poles),
                   Deviation=float(res.deviation), RefitDeviation=float(res.refit_deviation),
                   SourceConversion=src.conversion.describe())


def session_for(resolved, closed: str = "auto"):
    """The preview model of a resolved source: :class:`PeriodicSmoothSession` where a Smooth object with
    ``Closed`` = ``closed`` smooths it periodically (:func:`sketchwb_core.periodic_smoothing.periodic_wanted`),
    else :class:`SmoothSession`."""
    from sketchwb_core.periodic_smoothing import periodic_wanted

    if periodic_wanted(resolved.curve, closed):
        return PeriodicSmoothSession(resolved=resolved)
    return SmoothSession(resolved=resolved)


def display_samples(finest: int) -> int:
    """Preview samples: 8 a span of the finest level, within the module bounds."""
    return int(min(MAX_DISPLAY_SAMPLES, max(MIN_DISPLAY_SAMPLES, 8 * 2**finest + 1)))


class _PreviewModel:
    """What the two preview models share: the source (resolved here unless given), the display
    samples ``u`` (set by the subclass), the certified deviation of a result."""

    def _take_source(self, links: Any, curve, resolved):
        """Resolve the source (a worker may pass ``resolved``: no document object is touched then)."""
        from .sources import resolve_curve

        self.description = ""
        self.conversion = None
        if resolved is None and curve is None:
            resolved = resolve_curve(normalise_links(links), what="Smooth")
        if resolved is not None:
            curve = resolved.curve
            self.description = resolved.description
            self.conversion = resolved.conversion
        self.source = curve
        return curve

    def points_of_curve(self, curve):
        """Display points of any curve on its parameter range (the samples of the preview)."""
        a, b = curve.domain
        return display_points(curve(a + self.u * (b - a)))

    @property
    def n_samples(self) -> int:
        return int(self.u.size)

    def deviation(self, level: float, continuity: str = "none") -> float:
        """Hausdorff distance of the result (:meth:`curve`) from the source, certified (as the object reports)."""
        from sketchwb_core.distance_certified import hausdorff_bound
        from sketchwb_core.smoothing import DEVIATION_RTOL

        return hausdorff_bound(self.curve(level, continuity), self.source, DEVIATION_RTOL).value


class SmoothSession(_PreviewModel):
    """The preview's model of one source: refit, levels, display matrices.

    Parameters
    ----------
    links : optional
        A source as for :func:`make_smooth`; or give ``curve`` or ``resolved``.
    curve : BSplineCurve, optional
    samples : int, optional
        Display samples (default :func:`display_samples`).
    resolved : ResolvedCurve, optional
        A source already resolved (:func:`.sources.resolve_curve`): the session
        then touches no document object, so it can be built in a worker thread
        while the selection was read in the GUI thread.

    ``points(L, c)`` gives the display polyline ``(samples, 3)`` of exactly the
    curve ``make_smooth`` would create with level ``L`` and continuity ``c``;
    ``deviation_bound(L, c)`` a certified upper bound of its distance from the
    source in linear time (for a readout at every slider step), ``deviation(L, c)``
    the distance the object reports.
    """

    def __init__(self, links: Any = None, curve=None, samples: int | None = None, resolved=None):
        import numpy as np
        from scipy.interpolate import BSpline

        from sketchwb_core.multires import Multiresolution, level_knots

        curve = self._take_source(links, curve, resolved)
        refit = Multiresolution.of_curve(curve)
        self.fine, self.refit_deviation, self.mr = refit.refit, refit.refit_deviation, refit.multires
        from sketchwb_core.smoothing import pole_cap

        cap = pole_cap(curve)  # as make_smooth: no level with more poles than the source
        self.finest = int(self.mr.finest if cap is None else min(cap, self.mr.finest))
        n = display_samples(self.finest) if samples is None else int(samples)
        self.u = np.linspace(0.0, 1.0, n)
        self._design = {
            k: BSpline.design_matrix(self.u, level_knots(k), 3).tocsr() for k in range(self.mr.lowest, self.finest + 1)
        }
        self._refit_bound: float | None = None
        self._mr_own = self.mr
        self.match: tuple = (None, None)

    def set_match(self, start=None, end=None) -> None:
        """Ends taking neighbour targets (:class:`~sketchwb_core.end_conditions.EndTarget`, or None:
        the source's own), for every later call."""
        self.match = (start, end)
        self.mr = self._mr_own.matched(start, end) if (start is not None or end is not None) else self._mr_own

    def to_tolerance(self, tol: float, continuity: str, closed: str = "auto"):
        """:func:`sketchwb_core.periodic_smoothing.smooth_within` of the source with this session's
        match: exactly what a Smooth object in tolerance mode computes."""
        from sketchwb_core.periodic_smoothing import smooth_within

        return smooth_within(self.source, tol, continuity, match=self.match, closed=closed)


    def poles(self, level: float, continuity: str):
        """``(k, poles)``: the result's poles on the knots of level ``k = ceil(level)``."""
        return self.mr.fractional_poles(level, continuity)

    def points(self, level: float, continuity: str):
        """Display points ``(samples, 3)`` of the result (z = 0 for a plane curve)."""
        return self.points_of(*self.poles(level, continuity))

    def points_of(self, k: int, poles):
        """Display points of the level-``k`` curve with these poles."""
        return display_points(self._design[k] @ poles)

    def curve(self, level: float, continuity: str):
        return self.mr.curve(level, continuity)

    @property
    def refit_bound_known(self) -> bool:
        """:meth:`refit_bound` is computed (so :meth:`deviation_bound` costs linear time only)."""
        return self._refit_bound is not None

    def refit_bound(self) -> float:
        """Certified upper bound of the Hausdorff distance between the uniform refit and the
        source (0 when the source is on a uniform level already); computed once."""
        if self._refit_bound is None:
            from sketchwb_core.distance_certified import hausdorff_bound
            from sketchwb_core.smoothing import DEVIATION_RTOL

            self._refit_bound = 0.0 if self.fine is self.source else float(
                hausdorff_bound(self.fine, self.source, DEVIATION_RTOL).value)
        return self._refit_bound

    def deviation_bound(self, level: float, continuity: str, poles=None) -> float:
        """A certified upper bound of :meth:`deviation`, in time linear in the poles.

        The result's poles (``poles``: ``(k, P)`` from :meth:`poles`, to save
        computing them again) are refined exactly to the refit's finest level
        (the refinement matrices :math:`P^j`, thesis 4.2); the difference from
        the refit is then one B-spline on the finest knots, so the largest
        pole difference bounds the parametric distance (convex hull property),
        which bounds the Hausdorff distance; the triangle inequality adds
        :meth:`refit_bound`.
        """
        import numpy as np
        from sketchwb_core.filterbank import refinement_matrix

        k, P = self.poles(level, continuity) if poles is None else poles
        for j in range(k + 1, self.mr.finest + 1):
            P = refinement_matrix(j) @ P
        D = P - self.mr.levels[self.mr.finest]
        return float(np.sqrt(np.max(np.einsum("ij,ij->i", D, D)))) + self.refit_bound()



class PeriodicSmoothSession(_PreviewModel):
    """The preview's model of a closed source with a smooth seam: its periodic levels.

    The same interface as :class:`SmoothSession` (the Smooth panel takes
    either), on :class:`~sketchwb_core.periodic.PeriodicMultiresolution`: level
    ``j`` has ``4 * 2**j`` poles, C2 at the seam as everywhere; ``points(L, c)``
    is exactly the curve :func:`sketchwb_core.periodic_smoothing.smooth_closed`
    gives (what a Smooth object with ``Closed`` ``auto`` makes of this source;
    ``c`` is ignored: there are no ends).
    """

    periodic = True

    def __init__(self, links: Any = None, curve=None, samples: int | None = None, resolved=None):
        import numpy as np

        from sketchwb_core.bspline import magnitude_scale
        from sketchwb_core.periodic import PeriodicMultiresolution, periodic_design_matrix
        from sketchwb_core.periodic_smoothing import closed_pole_cap, refit_closed

        curve = self._take_source(links, curve, resolved)
        self.scale = magnitude_scale(curve.poles)
        fit, dev = refit_closed(curve.scaled(1.0 / self.scale))  # as smooth_closed: on the unit-scaled curve
        self._mr = PeriodicMultiresolution.from_curve(fit)
        self.refit_deviation = float(dev) * self.scale
        self.fine = fit.scaled(self.scale).to_clamped()
        cap = closed_pole_cap(curve)
        self.finest = int(self._mr.finest if cap is None else min(cap, self._mr.finest))
        n = display_samples(self.finest + 2) if samples is None else int(samples)
        self.u = np.linspace(0.0, 1.0, n)
        self._design = {k: periodic_design_matrix(self.u, 4 * 2**k).tocsr() for k in range(0, self.finest + 1)}
        self.match: tuple = (None, None)

    def set_match(self, start=None, end=None) -> None:
        """A closed curve has no ends to match: only ``(None, None)`` is taken."""
        from sketchwb_core.bspline import CurveError

        if start is not None or end is not None:
            raise CurveError("a closed curve with a smooth seam has no ends to match; set Closed to 'open'")

    def to_tolerance(self, tol: float, continuity: str, closed: str = "auto"):
        """:func:`sketchwb_core.periodic_smoothing.smooth_within` of the source (periodic here)."""
        from sketchwb_core.periodic_smoothing import smooth_within

        return smooth_within(self.source, tol, continuity, closed=closed)


    def pole_count(self, level: int) -> int:
        """Poles of level ``level``."""
        return 4 * 2 ** int(level)

    def poles(self, level: float, continuity: str = "none"):
        """``(k, poles)``: the result's periodic poles on level ``k = ceil(level)`` (in the source's units)."""
        from sketchwb_core.smoothing import resolve_level

        k, P = self._mr.fractional_poles(resolve_level(float(level), self.finest))
        return k, P * self.scale

    def points(self, level: float, continuity: str = "none"):
        return self.points_of(*self.poles(level, continuity))

    def points_of(self, k: int, poles):
        """Display points of the level-``k`` periodic curve with these poles."""
        return display_points(self._design[k] @ poles)

    def periodic_curve(self, level: float):
        from sketchwb_core.periodic import PeriodicCurve

        return PeriodicCurve(self.poles(level)[1])

    def curve(self, level: float, continuity: str = "none"):
        """The result in clamped form (exact; the seam as its end knots), for distances."""
        return self.periodic_curve(level).to_clamped()

    @property
    def refit_bound_known(self) -> bool:
        return True

    def refit_bound(self) -> float:
        """The refit's certified distance from the source (a parametric bound: it bounds the Hausdorff one)."""
        return self.refit_deviation

    def deviation_bound(self, level: float, continuity: str = "none", poles=None) -> float:
        """A certified upper bound of :meth:`deviation` in linear time: the poles refined exactly to
        the refit's level, their largest difference (convex hull), plus :meth:`refit_bound`."""
        import numpy as np
        from sketchwb_core.periodic import refine

        k, P = self.poles(level, continuity) if poles is None else poles
        for _ in range(k, self._mr.finest):
            P = refine(P)
        D = P - self._mr.levels[self._mr.finest] * self.scale
        return float(np.sqrt(np.max(np.einsum("ij,ij->i", D, D)))) + self.refit_bound()

