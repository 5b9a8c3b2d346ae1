"""Smooth: the source curve at a real multiresolution level, as a parametric object.

``make_smooth(source, level, continuity)`` creates a ``Part::FeaturePython``
whose ``execute`` runs :func:`sketchwb_core.smoothing.smooth` on the source edges
(joined into one curve by :mod:`.sources`): the source is refitted onto a
uniform cubic with ``2**n + 3`` poles when it is not one already
(:func:`sketchwb_core.smoothing.to_uniform_level`; ``n`` is ``FinestLevel``), and the
result is :math:`f^{L} = (1 - t) f^{j} + t f^{j+1}` for ``L = j + t`` (thesis
4.5) with the end conditions of thesis 4.7 (``none``, ``C0``: end points kept,
``C1``: also end tangents, ``C2``: also curvature).  ``Level`` runs over
``[0, FinestLevel]``; a level outside fails the recompute with a message.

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

__all__ = ["make_smooth", "SmoothFeature", "SmoothSession", "CONTINUITIES", "DEFAULT_CONTINUITY"]

CONTINUITIES = ("none", "C0", "C1", "C2")
DEFAULT_CONTINUITY = "C0"
#: Display samples of the preview: 8 a span of the finest level, within these bounds.
MIN_DISPLAY_SAMPLES = 513
MAX_DISPLAY_SAMPLES = 16385


def make_smooth(source: Any, level: float, continuity: str = DEFAULT_CONTINUITY, doc=None, name: str = "Smooth"):
    """Create a Smooth object (not recomputed; call ``doc.recompute()``).

    Parameters
    ----------
    source
        A document object, ``(obj, "Edge1")``, ``(obj, ["Edge1", "Edge2"])`` or a
        list of these: edges meeting end to end, or whole wires.
    level : float
        Real level ``L >= 0`` (at most the source's finest level, checked on
        recompute).
    continuity : {"none", "C0", "C1", "C2"}
        End conditions kept from the source (thesis 4.7).

    Raises
    ------
    CurveError
        A selection that is not a curve, a level that is not a number >= 0, an
        unknown continuity.  Nothing is added to the document then.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 and 4.7.
    """
    from sketchwb_core.checks import real_number
    from sketchwb_core.multires import parse_continuity

    from .sources import resolve_curve

    links = normalise_links(source)
    resolve_curve(links, what="Smooth")
    L = real_number(level, "level", minimum=0)
    cont = parse_continuity(continuity)
    obj = new_feature(doc, name, SmoothFeature)
    obj.Source = link_value(links)
    obj.Level = L
    obj.Continuity = cont
    return obj


class SmoothFeature(FeatureProxy):
    """Proxy of a Smooth object (path kept stable: saved documents name it)."""

    TYPE = "Sketchwb::Smooth"
    VIEW_PROVIDER = "freecad_sketchwb.gui.view_providers.ViewProviderSmooth"

    def setup_properties(self, obj) -> None:
        add_property(obj, "App::PropertyLinkSubList", "Source", INPUT_GROUP,
                     "Edges meeting end to end, or whole wires, joined into the curve to smooth")
        add_property(obj, "App::PropertyFloat", "Level", INPUT_GROUP,
                     "Real multiresolution level L: 0 is one cubic Bezier segment, "
                     "FinestLevel is the source itself (refitted); the result has 2**ceil(L) + 3 poles", 0.0)
        add_enum_property(obj, "Continuity", "What the result keeps of the source at both ends: none, C0 end points, "
                          "C1 also tangents, C2 also curvature", CONTINUITIES, DEFAULT_CONTINUITY)
        add_property(obj, "App::PropertyInteger", "FinestLevel", RESULT_GROUP,
                     "Finest level of the source (2**n + 3 poles after the refit)", read_only=True)
        add_property(obj, "App::PropertyInteger", "PoleCount", RESULT_GROUP, "Poles of the result", read_only=True)
        add_property(obj, "App::PropertyInteger", "SourcePoles", RESULT_GROUP, "Poles of the source curve",
                     read_only=True)
        add_property(obj, "App::PropertyLength", "Deviation", RESULT_GROUP,
                     "Largest distance between the result and the source (Hausdorff)", read_only=True)
        add_property(obj, "App::PropertyLength", "RefitDeviation", RESULT_GROUP,
                     "Distance of the uniform refit from the source (0 when none was needed)", read_only=True)
        add_property(obj, "App::PropertyString", "SourceConversion", RESULT_GROUP,
                     "How the source edges became one B-spline", read_only=True)

    def execute(self, obj) -> None:
        from sketchwb_core.smoothing import smooth

        from ..fcbridge import curves as pb
        from .sources import resolve_curve

        src = resolve_curve(obj.Source, what="Smooth")
        res = smooth(src.curve, obj.Level, obj.Continuity)
        self.store(obj, pb.to_edge(res.curve), FinestLevel=int(res.finest_level),
                   PoleCount=int(res.curve.n_poles), SourcePoles=int(src.curve.n_poles),
                   Deviation=float(res.deviation), RefitDeviation=float(res.refit_deviation),
                   SourceConversion=src.conversion.describe())


def display_samples(finest: int) -> int:
    """Preview samples: 8 a span of the finest level, within the module bounds."""
    return int(min(MAX_DISPLAY_SAMPLES, max(MIN_DISPLAY_SAMPLES, 8 * 2**finest + 1)))


class SmoothSession:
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

    @property
    def n_samples(self) -> int:
        return int(self.u.size)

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

    def deviation(self, level: float, continuity: str) -> float:
        """Hausdorff distance of the result from the source, certified (as the object reports)."""
        from sketchwb_core.distance_certified import hausdorff_bound
        from sketchwb_core.smoothing import DEVIATION_RTOL

        return hausdorff_bound(self.curve(level, continuity), self.source, DEVIATION_RTOL).value
