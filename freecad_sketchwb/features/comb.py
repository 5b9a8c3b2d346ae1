"""Curvature comb: a document object whose shape is the comb of the source edges (thesis ch. 5).

``make_comb(source, scale=None, density=100)`` creates a ``Part::FeaturePython``
whose ``Shape`` is a compound of two compounds: the teeth (one line edge per
tooth, from the curve point :math:`r(u)` to :math:`r(u) - s\\,\\kappa N(u)`, away
from the centre of curvature; :func:`sketchwb_core.curvature.comb`, teeth equally
spaced in arc length, ``Density`` per edge) and the envelope (one polyline
through the tooth tips per edge).  As any Part object it is shown, hidden,
saved and reopened, and it follows its source: a changed source recomputes it.

The scale: ``Scale`` > 0 is taken as it is (tooth length per unit curvature,
mm\\ :sup:`2`); 0 (the default) is the automatic one,
:func:`sketchwb_core.fairness.robust_comb_scale` over all source edges times
``ScaleFactor``, so that corners and curvature spikes do not shrink the teeth.
A tooth longer than ``ToothLimit`` times the selection's size (the diagonal of
its bounding box) is drawn that long, in its direction (0: no limit), so a
near-corner does not reach across the view; ``ClippedTeeth`` counts them.

The result properties are the curvature as numbers
(:func:`sketchwb_core.fairness.fairness_report` of every source edge, taken
together): curvature and radius minimum and maximum and where they are, the
number of curvature extrema and of inflections (sign changes of the plane
edges' curvature), the largest curvature jump at an interior knot, and the
scale used.  The source is never changed.

References
----------
L. Chieppa, thesis (2009), ch. 5 (fairness by eye: the curvature comb).
"""

from __future__ import annotations

import math
from typing import Any

from .base import INPUT_GROUP, RESULT_GROUP, FeatureProxy, add_property, link_value, new_feature, normalise_links

__all__ = ["make_comb", "CombFeature", "comb_data", "CombData", "source_edges", "edge_curves", "comb_shape",
           "DEFAULT_DENSITY", "DEFAULT_TOOTH_LIMIT", "MAX_DENSITY"]

#: Teeth per edge by default, and the most a comb takes.
DEFAULT_DENSITY = 100
MAX_DENSITY = 5000
#: Teeth at most this many times the selection's size long, by default.
DEFAULT_TOOTH_LIMIT = 1.0
#: Teeth shorter than this fraction of the size are left out of the shape (straight pieces).
MIN_TOOTH_REL = 1e-9


class CombData:
    """What a comb consists of, computed headless (no document object).

    Attributes
    ----------
    curves : list of BSplineCurve
        The source edges as core curves (3-D, global coordinates).
    combs : list of Comb
        One per curve (:class:`sketchwb_core.curvature.Comb`), tips as computed (before any limit).
    tips : list of ndarray
        The tips drawn: :attr:`combs` tips with teeth over the limit shortened to it.
    scale, automatic_scale, size : float
        The scale used, :func:`~sketchwb_core.fairness.robust_comb_scale`, the bounding-box diagonal.
    clipped : int
        Teeth shortened to the limit.
    reports : list of FairnessReport
        One per curve.
    """

    def __init__(self, curves, combs, tips, scale, automatic_scale, size, clipped, reports):
        self.curves = curves
        self.combs = combs
        self.tips = tips
        self.scale = scale
        self.automatic_scale = automatic_scale
        self.size = size
        self.clipped = clipped
        self.reports = reports

    def numbers(self) -> dict:
        """The result properties: curvature min / max (and where), radius min / max (infinite
        where straight; a curvature unbounded at an end is infinite, its radius 0), extrema,
        inflections, the largest knot jump (absolute and relative), the scale."""
        import numpy as np

        rs = self.reports
        kmax = max(rs, key=lambda r: r.curvature_max.curvature).curvature_max
        kmin = min(rs, key=lambda r: r.curvature_min.curvature).curvature_min
        jumps = [r.max_knot_jump for r in rs if r.max_knot_jump is not None]
        rel = [r.max_relative_knot_jump for r in rs if r.max_relative_knot_jump is not None]
        planar = [r for r in rs if r.curvature_sign_changes is not None]

        def point(p) -> tuple:
            q = np.asarray(p.point, dtype=float)
            return tuple(float(v) for v in np.r_[q, np.zeros(3 - q.size)])

        return {
            "CurvatureMin": float(kmin.curvature),
            "CurvatureMax": float(kmax.curvature),
            "RadiusMin": 1.0 / float(kmax.curvature) if kmax.curvature > 0 else math.inf,
            "RadiusMax": 1.0 / float(kmin.curvature) if kmin.curvature > 0 else math.inf,
            "CurvatureMinPoint": point(kmin),
            "CurvatureMaxPoint": point(kmax),
            "CurvatureExtrema": int(sum(r.curvature_extrema for r in rs)),
            "Inflections": int(sum(r.curvature_sign_changes for r in planar)) if planar else -1,
            "LargestJump": max((float(j.absolute) for j in jumps), default=0.0),
            "LargestRelativeJump": max((float(j.relative) for j in rel), default=0.0),
            "ScaleUsed": float(self.scale),
            "AutomaticScale": float(self.automatic_scale),
            "TeethCount": int(sum(len(c.params) for c in self.combs)),
            "ClippedTeeth": int(self.clipped),
        }


def edge_curves(edges) -> list:
    """Core curves (3-D poles, global coordinates) of Part edges, converted exactly
    where OCC's data allows (:func:`freecad_sketchwb.fcbridge.curves.convert_edge`)."""
    from ..fcbridge import curves as pb

    return [pb.convert_edge(e, dim=3).curve for e in edges]


def source_edges(links) -> list:
    """The Part edges of a source (global coordinates), every edge of whole objects."""
    from .sources import _edges

    return _edges(normalise_links(links), "Curvature comb")


def _check_settings(scale: float, factor: float, density: int, limit: float) -> tuple[float, float, int, float]:
    from sketchwb_core.bspline import CurveError
    from sketchwb_core.checks import real_number, whole_number

    density = whole_number(density, "the comb density (teeth per edge)", 2, MAX_DENSITY)
    scale = real_number(scale, "the comb scale")
    factor = real_number(factor, "the comb scale factor")
    limit = real_number(limit, "the tooth limit")
    if scale < 0:
        raise CurveError(f"the comb scale must be > 0 (or 0: automatic), got {scale!r}")
    if not factor > 0:
        raise CurveError(f"the comb scale factor must be > 0, got {factor!r}")
    if limit < 0:
        raise CurveError(f"the tooth limit must be >= 0 (0: none), got {limit!r}")
    return float(scale), float(factor), int(density), float(limit)


def comb_data(curves, scale: float = 0.0, factor: float = 1.0, density: int = DEFAULT_DENSITY,
              limit: float = DEFAULT_TOOTH_LIMIT, reports: bool = True, automatic: float | None = None,
              size: float | None = None) -> CombData:
    """The comb of core ``curves`` with the object's settings (see the module doc).

    Parameters
    ----------
    curves : list of BSplineCurve
    scale : float
        > 0: the scale; 0: :func:`~sketchwb_core.fairness.robust_comb_scale` times ``factor``.
    factor : float
        > 0, multiplies the automatic scale.
    density : int
        Teeth per curve, 2 .. :data:`MAX_DENSITY`.
    limit : float
        Longest tooth drawn, as a fraction of the size; 0: no limit.
    reports : bool
        Also the fairness reports (False: the comb only, for a live preview).
    automatic, size : float, optional
        The curves' robust scale and bounding-box diagonal, when already known (a panel's preview).

    Raises
    ------
    CurveError
        Bad settings, or a curve whose curvature is undefined (zero length, zero speed).
    """
    import numpy as np

    from sketchwb_core.curvature import comb, extent
    from sketchwb_core.fairness import fairness_report, robust_comb_scale

    scale, factor, density, limit = _check_settings(scale, factor, density, limit)
    auto = robust_comb_scale(curves) if automatic is None else float(automatic)
    s = scale if scale > 0 else auto * factor
    size = extent(curves) if size is None else float(size)
    combs = [comb(c, density, s) for c in curves]
    tips, clipped = [], 0
    for cb in combs:
        t = cb.tips
        if limit > 0:
            d = t - cb.base
            n = np.linalg.norm(d, axis=1)
            over = n > limit * size
            if over.any():
                t = t.copy()
                t[over] = cb.base[over] + d[over] * (limit * size / n[over])[:, None]
                clipped += int(over.sum())
        tips.append(t)
    reps = [fairness_report(c) for c in curves] if reports else []
    return CombData(curves, combs, tips, s, auto, size, clipped, reps)


def comb_shape(data: CombData):
    """``Part.Compound([teeth, envelopes])``: a line per tooth (curve point to tip), a polyline per comb."""
    import numpy as np

    import Part
    from FreeCAD import Vector

    tiny = MIN_TOOTH_REL * max(data.size, 1e-300)
    teeth, envelopes = [], []
    for cb, tips in zip(data.combs, data.tips):
        for b, t in zip(cb.base, tips):
            if float(np.linalg.norm(t - b)) > tiny:
                teeth.append(Part.LineSegment(Vector(*map(float, b)), Vector(*map(float, t))).toShape())
        keep = np.r_[True, np.linalg.norm(np.diff(tips, axis=0), axis=1) > tiny]
        pts = [Vector(*map(float, p)) for p in tips[keep]]
        if len(pts) >= 2:
            envelopes.append(Part.makePolygon(pts))
    return Part.Compound([Part.Compound(teeth), Part.Compound(envelopes)])


def make_comb(source: Any, scale: float | None = None, density: int = DEFAULT_DENSITY, factor: float = 1.0,
              limit: float = DEFAULT_TOOTH_LIMIT, doc=None, name: str = "CurvatureComb"):
    """Create a Curvature comb object (not recomputed; call ``doc.recompute()``).

    Parameters
    ----------
    source
        A document object, ``(obj, "Edge1")``, ``(obj, [...])`` or a list of
        these: the edges to comb (they need not meet).
    scale : float, optional
        Tooth length per unit curvature (mm\\ :sup:`2`); None: automatic
        (:func:`~sketchwb_core.fairness.robust_comb_scale` times ``factor``).
    density : int
        Teeth per edge, 2 .. :data:`MAX_DENSITY`.
    factor : float
        > 0, multiplies the automatic scale (ignored with ``scale``).
    limit : float
        Longest tooth drawn, times the selection's size (0: no limit).
    doc : App.Document, optional
        Default: the active document.
    name : str

    Raises
    ------
    CurveError
        Bad source or settings (checked by computing the comb once); nothing is added then.
    """
    links = normalise_links(source)
    if not links:
        from sketchwb_core.bspline import CurveError

        raise CurveError("no source edges given: select edges, a sketch or a wire")
    s = 0.0 if scale is None else scale
    check = _check_settings(s, factor, density, limit)
    comb_data(edge_curves(source_edges(links)), *check, reports=False)
    obj = new_feature(doc, name, CombFeature)
    obj.Source = link_value(links)
    obj.Scale, obj.ScaleFactor, obj.Density, obj.ToothLimit = check
    return obj


class CombFeature(FeatureProxy):
    """Proxy of a Curvature comb object (path kept stable: saved documents name it)."""

    TYPE = "Sketchwb::Comb"
    VIEW_PROVIDER = "freecad_sketchwb.gui.view_providers_more.ViewProviderComb"

    def setup_properties(self, obj) -> None:
        add_property(obj, "App::PropertyLinkSubList", "Source", INPUT_GROUP, "The edges the comb is drawn on")
        add_property(obj, "App::PropertyFloat", "Scale", INPUT_GROUP,
                     "Tooth length per unit curvature (mm^2); 0: automatic (robust) times ScaleFactor", 0.0)
        add_property(obj, "App::PropertyFloat", "ScaleFactor", INPUT_GROUP,
                     "Factor on the automatic scale (Scale 0)", 1.0)
        add_property(obj, "App::PropertyInteger", "Density", INPUT_GROUP, "Teeth per edge", DEFAULT_DENSITY)
        add_property(obj, "App::PropertyFloat", "ToothLimit", INPUT_GROUP,
                     "Longest tooth drawn, times the size of the source (0: no limit)", DEFAULT_TOOTH_LIMIT)
        results = [
            ("App::PropertyFloat", "CurvatureMin", "Smallest curvature (1/mm)"),
            ("App::PropertyFloat", "CurvatureMax", "Largest curvature (1/mm; inf: unbounded at an end where the "
             "parametrisation stops)"),
            ("App::PropertyFloat", "RadiusMin", "Smallest radius of curvature, 1/CurvatureMax (mm; inf: straight)"),
            ("App::PropertyFloat", "RadiusMax", "Largest radius of curvature, 1/CurvatureMin (mm; inf: a straight "
             "piece)"),
            ("App::PropertyVector", "CurvatureMinPoint", "Where the curvature is smallest"),
            ("App::PropertyVector", "CurvatureMaxPoint", "Where the curvature is largest"),
            ("App::PropertyInteger", "CurvatureExtrema", "Curvature extrema of all edges (monotone pieces - 1)"),
            ("App::PropertyInteger", "Inflections", "Curvature sign changes of the plane edges (-1: space edges)"),
            ("App::PropertyFloat", "LargestJump", "Largest curvature jump at an interior knot (1/mm)"),
            ("App::PropertyFloat", "LargestRelativeJump", "Largest curvature jump at a knot over the larger "
             "curvature there (0..2)"),
            ("App::PropertyFloat", "ScaleUsed", "The scale the teeth are drawn with (mm^2)"),
            ("App::PropertyFloat", "AutomaticScale", "The robust automatic scale of the source (mm^2)"),
            ("App::PropertyInteger", "TeethCount", "Teeth computed"),
            ("App::PropertyInteger", "ClippedTeeth", "Teeth drawn shortened to ToothLimit"),
        ]
        for kind, name, doc in results:
            add_property(obj, kind, name, RESULT_GROUP, doc, read_only=True)

    def data(self, obj) -> CombData:
        """The comb of the object's current source and settings."""
        curves = edge_curves(source_edges(obj.Source))
        return comb_data(curves, obj.Scale, obj.ScaleFactor, obj.Density, obj.ToothLimit)

    def execute(self, obj) -> None:
        from FreeCAD import Vector

        data = self.data(obj)
        nums = data.numbers()
        for key in ("CurvatureMinPoint", "CurvatureMaxPoint"):
            nums[key] = Vector(*nums[key])
        self.store(obj, comb_shape(data), **nums)
