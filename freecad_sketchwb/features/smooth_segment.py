"""Smooth segment: one segment of a chain smoothed, its joins kept C0 or C1 (thesis 4.7, ch. 5).

``make_smooth_segment((obj, "EdgeK"), level, continuity)`` creates a
``Part::FeaturePython`` whose ``Shape`` is the chain of ``obj`` (a Segment
result, a wire, any shape whose edges meet end to end) with edge ``K``
replaced by :func:`sketchwb_core.splitting.smooth_segment` of it: its refit onto a
uniform cubic, at the real level ``L = j + t``,
:math:`f^{j+t} = (1 - t) P^{j+1} c^j + t c^{j+1}` (thesis 4.5), where the
level poles :math:`c^j` are the L2-nearest ones meeting the *neighbours'*
join conditions (thesis 4.7):

* ``C0`` - the segment starts at the previous edge's end point and ends at
  the next edge's start point (exactly: they are its end poles);
* ``C1`` - also its derivative at each join equals the neighbour's
  derivative there, in the chain's common parametrisation (same tangent
  direction and speed).

At an end of the chain (no neighbour) the segment keeps its own end point
(and derivative).  ``none`` is refused: a smoothed segment must stay joined.

Two modes (``Mode``):

* ``tolerance`` (the default of a new object): the fewest poles, and among
  them the lowest real level, whose two-sided distance from the original
  segment is at most ``Tolerance`` (certified), never more poles than the
  segment has unless ``AllowMorePoles``; when no such level is within the
  tolerance the segment is kept as it is
  (:func:`sketchwb_core.segment_tolerance.smooth_segment_to_tolerance`).
  ``Tolerance`` 0 (or less) means the default,
  :data:`~sketchwb_core.fit_tolerance.DEFAULT_TOLERANCE_FRACTION` of the
  segment's bounding diagonal, which :func:`make_smooth_segment` stores;
* ``level``: the segment at the real ``Level``.  Objects saved before the
  modes existed open in this mode, computing what they did.

The chain: the edges of ``obj``'s shape ordered end to end
(:func:`freecad_sketchwb.fcbridge.curves.chain_edges`); when they do not form one
chain, the selected edge with the edges touching its two ends.  Each edge is
converted exactly (:func:`~freecad_sketchwb.fcbridge.curves.convert_edge`) and
shifted in parameter (not scaled: derivatives unchanged) so that the ranges
follow each other, as :func:`sketchwb_core.splitting.split_curve` leaves them; the
pieces of a Segment result need no shift.  The result's edges carry these
ranges.

References
----------
L. Chieppa, thesis (2009), 4.5, 4.7 and ch. 5 (figures 5.12-5.14).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .base import INPUT_GROUP, RESULT_GROUP, FeatureProxy
from .base import add_enum_property, add_property, display_points, link_value, new_feature, normalise_links

__all__ = ["make_smooth_segment", "SmoothSegmentFeature", "SmoothSegmentSession", "SegmentChain",
           "segment_chain", "smooth_chain_to_tolerance", "CONTINUITIES", "MODES", "SELECT_SEGMENT"]

CONTINUITIES = ("C0", "C1")
#: What ``Mode`` takes: the fewest poles within ``Tolerance``, or the segment at ``Level``.
MODES = ("tolerance", "level")
SELECT_SEGMENT = ("select one edge of a Segment result (or of a wire / a shape whose edges meet end to end): "
                  "the segment to smooth")


@dataclass(frozen=True)
class SegmentChain:
    """The selected segment in its chain: core curves on consecutive ranges."""

    segments: tuple
    index: int
    description: str


def _edge_index(sub: str, n: int) -> int:
    from sketchwb_core.bspline import CurveError

    if not sub.startswith("Edge") or not sub[4:].isdigit():
        raise CurveError(f"{sub} is not an edge; {SELECT_SEGMENT}")
    k = int(sub[4:]) - 1
    if not 0 <= k < n:
        raise CurveError(f"{sub} does not exist (the shape has {n} edges)")
    return k


def _touching(edges: list, k: int) -> list:
    """The selected edge with at most one edge touching each of its ends."""
    import numpy as np

    from ..fcbridge import curves as pb

    e = edges[k]
    tol = max(pb.ABS_TOL, pb.GAP_REL_TOL * float(e.Length))
    ends = [np.array(v.Point) for v in (e.firstVertex(), e.lastVertex())]
    picked = [e]
    for end in ends:
        for j, other in enumerate(edges):
            if j == k or any(other is p for p in picked):
                continue
            pts = [np.array(v.Point) for v in (other.firstVertex(), other.lastVertex())]
            if min(float(np.linalg.norm(p - end)) for p in pts) <= tol:
                picked.append(other)
                break
    return picked


def segment_chain(source: Any) -> SegmentChain:
    """The chain of the selected edge (module doc).

    Raises
    ------
    CurveError
        Not exactly one edge selected, an edge that cannot be converted, a
        chain whose pieces do not meet.
    """
    import numpy as np
    import Part

    from sketchwb_core.bspline import BSplineCurve, CurveError

    from ..fcbridge import curves as pb
    from .base import links_text

    links = normalise_links(source)
    subs = [(o, s) for o, ss in links for s in ss] if links else []
    if len(links) != 1 or len(subs) != 1:
        raise CurveError(f"{len(subs) or len(links)} elements selected; {SELECT_SEGMENT}")
    obj, sub = subs[0]
    try:
        shape = Part.getShape(obj)
    except Exception as err:  # Part raises plain exceptions
        raise CurveError(f"{obj.Label} cannot be read: {err}") from err
    edges = list(shape.Edges)
    k = _edge_index(sub, len(edges))
    try:
        chain = pb.chain_edges(edges)
    except CurveError:
        chain = pb.chain_edges(_touching(edges, k))
    index = next(i for i, (e, _) in enumerate(chain) if e is edges[k])
    curves = []
    for e, flip in chain:
        curves.append(pb.convert_edge(e.reversed() if flip else e).curve)
    dim = max(c.dim for c in curves)
    out = []
    for c in curves:
        poles = c.poles if c.dim == dim else np.c_[c.poles, np.zeros(c.n_poles)]
        t = np.array(c.knots, dtype=float)
        if out:
            shift = out[-1].domain[1] - c.domain[0]
            if shift != 0.0:
                t = t + shift
        out.append(BSplineCurve(c.degree, t, np.array(poles), c.weights))
    return SegmentChain(tuple(out), index, links_text(links))


def _check_continuity(continuity: Any) -> str:
    from sketchwb_core.bspline import CurveError

    key = str(continuity).strip().upper()
    if key not in CONTINUITIES:
        raise CurveError(f"a segment keeps C0 or C1 joins with its neighbours, got {continuity!r}")
    return key


def _check_mode(mode: Any, level: Any) -> str:
    from sketchwb_core.bspline import CurveError

    if mode is None:
        return "tolerance" if level is None else "level"
    key = str(mode).strip().lower()
    if key not in MODES:
        raise CurveError(f"Smooth segment mode is 'tolerance' or 'level', got {mode!r}")
    return key


def make_smooth_segment(source: Any, level: float | None = None, continuity: str = "C1", doc=None,
                        name: str = "SmoothSegment", *, mode: str | None = None, tolerance: float | None = None,
                        allow_more_poles: bool = False):
    """Create a Smooth segment object (not recomputed; call ``doc.recompute()``).

    Parameters
    ----------
    source
        ``(obj, "EdgeK")``: one edge of a Segment result or of a chain.
    level : float, optional
        Level mode: real level in ``[0, n]``, ``n`` the finest level of the
        segment's refit (checked on recompute).
    continuity : {"C0", "C1"}
        Kept at the joins with the neighbours.
    mode : {"tolerance", "level"}, optional
        None: ``"level"`` when ``level`` is given, else ``"tolerance"``.
    tolerance : float, optional
        Tolerance mode: the largest two-sided distance from the segment, > 0;
        None: the default from the segment (stored in ``Tolerance``).
    allow_more_poles : bool
        Tolerance mode: search levels with more poles than the segment too.

    Raises
    ------
    CurveError
        Bad selection, mode, level, tolerance or continuity; nothing is added then.
    """
    from sketchwb_core.checks import real_number
    from sketchwb_core.fit_tolerance import checked_tolerance
    from sketchwb_core.segment_tolerance import default_segment_tolerance

    links = normalise_links(source)
    chain = segment_chain(links)
    md = _check_mode(mode, level)
    L = 0.0 if level is None else real_number(level, "level", minimum=0)
    cont = _check_continuity(continuity)
    if tolerance is not None:
        tol = checked_tolerance(tolerance)
    else:
        tol = default_segment_tolerance(chain.segments[chain.index]) if md == "tolerance" else 0.0
    obj = new_feature(doc, name, SmoothSegmentFeature)
    obj.Source = link_value(links)
    obj.Level = L
    obj.Continuity = cont
    obj.Mode = md
    obj.Tolerance = float(tol)
    obj.AllowMorePoles = bool(allow_more_poles)
    return obj


def smooth_chain_to_tolerance(chain: SegmentChain, tolerance: float | None, continuity: str,
                              allow_more_poles: bool = False):
    """:func:`sketchwb_core.segment_tolerance.smooth_segment_to_tolerance` of the chain's selected segment
    (``tolerance`` None or <= 0: the default from the segment)."""
    from sketchwb_core.segment_tolerance import default_segment_tolerance, smooth_segment_to_tolerance

    seg = chain.segments[chain.index]
    tol = default_segment_tolerance(seg) if tolerance is None or tolerance <= 0 else float(tolerance)
    return smooth_segment_to_tolerance(list(chain.segments), chain.index, tol, _check_continuity(continuity),
                                       allow_more_poles)


def smooth_in_chain(chain: SegmentChain, level: float, continuity: str):
    """:func:`sketchwb_core.splitting.smooth_segment` of the chain's selected segment."""
    from sketchwb_core.splitting import smooth_segment

    return smooth_segment(list(chain.segments), chain.index, level, continuity)


class SmoothSegmentFeature(FeatureProxy):
    """Proxy of a Smooth segment object (path kept stable: saved documents name it)."""

    TYPE = "Sketchwb::SmoothSegment"
    VIEW_PROVIDER = "freecad_sketchwb.gui.view_providers_more.ViewProviderSmoothSegment"

    def setup_properties(self, obj) -> None:
        add_property(obj, "App::PropertyLinkSubList", "Source", INPUT_GROUP,
                     "The segment to smooth: one edge of a Segment result or of a chain of edges")
        add_property(obj, "App::PropertyFloat", "Level", INPUT_GROUP,
                     "Real multiresolution level of the smoothed segment (0: one cubic Bezier; "
                     "FinestLevel: its refit)", 0.0)
        add_enum_property(obj, "Continuity", "Kept at the joins with the neighbours: C0 points, C1 also derivatives",
                          CONTINUITIES, "C1")
        # objects saved before the modes existed open in level mode, computing what they did
        add_enum_property(obj, "Mode", "tolerance: the fewest poles within Tolerance of the segment; level: the "
                          "segment at Level", MODES, "level")
        add_property(obj, "App::PropertyLength", "Tolerance", INPUT_GROUP,
                     "Tolerance mode: largest distance from the original segment (both ways); "
                     "0: 3 % of the segment's bounding diagonal", 0.0)
        add_property(obj, "App::PropertyBool", "AllowMorePoles", INPUT_GROUP,
                     "Tolerance mode: also search levels with more poles than the segment", False)
        add_property(obj, "App::PropertyInteger", "FinestLevel", RESULT_GROUP,
                     "Finest level of the segment's refit", read_only=True)
        add_property(obj, "App::PropertyInteger", "SegmentIndex", RESULT_GROUP,
                     "Position of the smoothed segment in the chain (0 = first)", read_only=True)
        add_property(obj, "App::PropertyInteger", "SegmentCount", RESULT_GROUP, "Edges of the chain",
                     read_only=True)
        add_property(obj, "App::PropertyInteger", "PoleCount", RESULT_GROUP, "Poles of the smoothed segment",
                     read_only=True)
        add_property(obj, "App::PropertyLength", "Deviation", RESULT_GROUP,
                     "Largest distance of the smoothed segment from the original (level mode: at equal "
                     "parameters; tolerance mode: two-sided, a certified upper bound)", read_only=True)
        add_property(obj, "App::PropertyLength", "RefitDeviation", RESULT_GROUP,
                     "Distance of the segment's uniform refit from it (0 when none was needed)", read_only=True)
        add_property(obj, "App::PropertyFloat", "ResultLevel", RESULT_GROUP,
                     "Level taken (tolerance mode: the one found; -1: the segment was kept as it is)",
                     read_only=True)
        add_property(obj, "App::PropertyInteger", "SourcePoleCount", RESULT_GROUP, "Poles of the original segment",
                     read_only=True)

    def execute(self, obj) -> None:
        import Part

        from ..fcbridge import curves as pb

        chain = segment_chain(obj.Source)
        seg = chain.segments[chain.index]
        if obj.Mode == "tolerance":
            tr = smooth_chain_to_tolerance(chain, float(getattr(obj.Tolerance, "Value", obj.Tolerance)),
                                           obj.Continuity, bool(obj.AllowMorePoles))
            edges = [pb.to_edge(s) for s in tr.segments]
            refit = tr.smoothing.refit_deviation if tr.smoothing is not None else 0.0
            self.store(obj, Part.Wire(edges) if len(edges) > 1 else edges[0], FinestLevel=int(tr.finest_level),
                       SegmentIndex=int(tr.index), SegmentCount=len(tr.segments), PoleCount=int(tr.n_poles),
                       Deviation=float(tr.deviation), RefitDeviation=float(refit),
                       ResultLevel=-1.0 if tr.kept else float(tr.level), SourcePoleCount=int(seg.n_poles))
            return
        res = smooth_in_chain(chain, obj.Level, obj.Continuity)
        edges = [pb.to_edge(s) for s in res.segments]
        self.store(obj, Part.Wire(edges) if len(edges) > 1 else edges[0], FinestLevel=int(res.finest_level),
                   SegmentIndex=int(res.index), SegmentCount=len(res.segments),
                   PoleCount=int(res.segments[res.index].n_poles), Deviation=float(res.deviation),
                   RefitDeviation=float(res.refit_deviation), ResultLevel=float(res.level),
                   SourcePoleCount=int(seg.n_poles))


class SmoothSegmentSession:
    """The panel's model: the chain, the segment's refit and finest level, built once.

    :meth:`preview` smooths the segment's uniform refit (computed once) instead
    of the segment: :func:`sketchwb_core.splitting.smooth_segment` would refit it on
    every call, which is most of its cost.  The join conditions come from the
    neighbours, and at a free end the refit keeps the segment's end point and
    derivative, so the preview is the created segment up to rounding (tested);
    :meth:`smooth` is the exact computation the object makes (and its deviation).
    """

    def __init__(self, links: Any, samples: int = 513):
        import numpy as np

        from sketchwb_core.multires import Multiresolution

        self.chain = segment_chain(links)
        self.segment = self.chain.segments[self.chain.index]
        refit = Multiresolution.of_curve(self.segment.require_polynomial("segment smoothing"))
        fine, self.refit_deviation = refit.refit, refit.refit_deviation
        self.finest = int(refit.multires.finest)
        segs = list(self.chain.segments)
        segs[self.chain.index] = fine
        self._fast = SegmentChain(tuple(segs), self.chain.index, self.chain.description)
        self.u = np.linspace(*self.segment.domain, int(samples))

    @property
    def description(self) -> str:
        return self.chain.description

    def preview(self, level: float, continuity: str):
        """The smoothed segment (a BSplineCurve), from the cached refit."""
        res = smooth_in_chain(self._fast, level, _check_continuity(continuity))
        return res.segments[res.index]

    def smooth(self, level: float, continuity: str):
        """Exactly what the object computes: the :class:`~sketchwb_core.splitting.SegmentSmoothing`."""
        return smooth_in_chain(self.chain, level, _check_continuity(continuity))

    @property
    def default_tolerance(self) -> float:
        """The tolerance mode's default for this segment."""
        from sketchwb_core.segment_tolerance import default_segment_tolerance

        return default_segment_tolerance(self.segment)

    def to_tolerance(self, tolerance: float | None, continuity: str, allow_more_poles: bool = False):
        """Exactly what the object computes in tolerance mode: the
        :class:`~sketchwb_core.segment_tolerance.SegmentTolerance` (the search's refit is built once)."""
        from sketchwb_core.segment_tolerance import SegmentToleranceSearch

        if getattr(self, "_search", None) is None:
            self._search = SegmentToleranceSearch(list(self.chain.segments), self.chain.index)
        tol = self.default_tolerance if tolerance is None or tolerance <= 0 else float(tolerance)
        return self._search.search(tol, _check_continuity(continuity), allow_more_poles)

    def points_of(self, curve, u=None):
        """Display points ``(n, 3)`` of ``curve`` at ``u`` (default: the preview's samples)."""
        return display_points(curve(self.u if u is None else u))
