"""The headless API on CAD edges: smooth, segment, remove knots, fit.

Every function takes a build123d ``Edge``, a cadquery ``Edge`` or a raw
``OCP.TopoDS.TopoDS_Edge`` and returns the caller's own type (and the edge's
orientation).  Each one converts the edge's curve through the exact
OpenCASCADE bridge (:func:`freecad_sketchwb.occ.convert_edge`), calls the
numerics of :mod:`sketchwb_core`, and converts the result back
(:func:`freecad_sketchwb.occ.to_edge`, :func:`freecad_sketchwb.occ.wrap_like`)::

    import build123d as bd
    from freecad_sketchwb.edges import smooth_edge

    edge = bd.Edge.make_spline([(0, 0), (1, 2), (3, 1), (4, 3)])
    smoother = smooth_edge(edge, level=-1, continuity="C1")   # a bd.Edge

Levels
------
The smoothing levels are those of the thesis (4.5): a curve is refitted onto
a uniform cubic with ``2**n + 3`` poles (:meth:`sketchwb_core.multires.Multiresolution.of_curve`,
exact when it already is one), ``n`` its *finest* level; a real level ``L`` in
``[0, n]`` gives :math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` on the knots of
level :math:`\\lceil L \\rceil`.  A CAD edge's ``n`` depends on its curve, so a
*negative* level counts down from it: ``level=-1.5`` is ``n - 1.5``
(:func:`sketchwb_core.smoothing.resolve_level`).

Edges that are not B-splines
----------------------------
Lines, circles, conics and Bezier curves are converted exactly (conics to
rational B-splines, which the smoothing refits); offset and other curves only
with ``approx_tol`` (the approximation must stay within it), otherwise they
are refused with a :class:`~sketchwb_core.bspline.CurveError` naming the curve type.

Segmentation and knot removal
-----------------------------
:func:`segment_edge` calls :func:`sketchwb_core.segmentation.segment` on the edge's
curve in the coordinates of its plane; :func:`remove_knots_edge` calls
:func:`sketchwb_core.knot_removal.remove_knots`.

References
----------
L. Chieppa, thesis (2009), 4.5 (levels, fractional levels), 4.6
(segmentation), 4.7 (end constraints), 2.6 (knot removal).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from sketchwb_core.bspline import BSplineCurve, CurveError
from sketchwb_core.checks import real_number
from sketchwb_core.fitting import fit_stroke
from sketchwb_core.knot_removal import remove_knots
from sketchwb_core.segmentation import plane_coordinates, segment
from sketchwb_core.smoothing import SmoothResult, smooth, tremor_filter

__all__ = [
    "SegmentedEdge",
    "EdgeSmoothing",
    "edge_to_curve",
    "curve_to_edge",
    "smooth_edge",
    "smooth_edge_result",
    "fit_edge",
    "split_edge",
    "segment_edge",
    "remove_knots_edge",
]


def _occ() -> Any:
    try:
        from . import occ
    except ImportError as err:
        raise CurveError(
            "the CAD bridge needs OCP (OpenCASCADE for Python), which comes with build123d or cadquery: "
            f"pip install build123d  ({err})"
        ) from None
    return occ


# ------------------------------------------------------------- conversions
def edge_to_curve(edge: Any, approx_tol: float | None = None) -> BSplineCurve:
    """The core curve of an edge (exact for B-splines, lines, conics, Bezier).

    Parameters
    ----------
    edge : build123d Edge, cadquery Edge or TopoDS_Edge
    approx_tol : float, optional
        Accept an approximation within this distance for curves without an
        exact B-spline form (offset curves ...).

    Returns
    -------
    BSplineCurve
        3-D poles; on the edge's parameter range for B-spline edges (a trimmed
        edge gives the used part only, a periodic curve is unperiodized); in
        the direction of the edge's underlying curve.

    Raises
    ------
    CurveError
        For what is not an edge, and for a curve without an exact B-spline
        form when ``approx_tol`` is not given (or not met).

    Examples
    --------
    >>> import build123d as bd
    >>> c = edge_to_curve(bd.Edge.make_line((0, 0, 0), (4, 3, 0)))
    >>> c.degree, c.poles.tolist(), c.domain
    (1, [[0.0, 0.0, 0.0], [4.0, 3.0, 0.0]], (0.0, 5.0))
    """
    return _occ().convert_edge(edge, approx_tol).curve


def curve_to_edge(curve: BSplineCurve, like: Any = None) -> Any:
    """An edge on the exact OpenCASCADE form of ``curve``.

    Parameters
    ----------
    curve : BSplineCurve
        2-D poles lie in ``z = 0``.
    like : edge or edge class, optional
        The result's type: an edge (its type and orientation are copied), a
        class (``build123d.Edge``, ``cadquery.Edge``), or ``None`` for a raw
        ``TopoDS_Edge``.

    Returns
    -------
    edge
        On the same poles, knots (as unique knots and multiplicities) and
        weights: ``edge_to_curve`` of it gives ``curve`` back.

    Raises
    ------
    CurveError
        For a degree OpenCASCADE does not take.

    Examples
    --------
    >>> import build123d as bd
    >>> from sketchwb_core.bspline import BSplineCurve, uniform_knots
    >>> bezier = BSplineCurve(3, uniform_knots(1), [[0, 0], [1, 2], [3, 2], [4, 0]])
    >>> e = curve_to_edge(bezier, like=bd.Edge)
    >>> type(e).__name__, tuple(e.end_point())
    ('Edge', (4.0, 0.0, 0.0))
    """
    occ = _occ()
    return occ.wrap_like(occ.to_edge(curve), like)


# -------------------------------------------------------------- smoothing
@dataclass(frozen=True)
class EdgeSmoothing:
    """Result of :func:`smooth_edge_result`: the edge and the numbers behind it."""

    edge: Any
    source: BSplineCurve
    result: SmoothResult
    conversion: str  # the input's curve type and whether it was converted exactly


def smooth_edge_result(
    edge: Any, level: float, continuity: str = "C0", approx_tol: float | None = None
) -> EdgeSmoothing:
    """:func:`smooth_edge` with the source curve, level and deviation.

    Parameters
    ----------
    edge, level, continuity, approx_tol
        As :func:`smooth_edge`.

    Returns
    -------
    EdgeSmoothing
        ``edge`` (the caller's type), ``source`` (the edge's curve),
        ``result`` (:class:`sketchwb_core.smoothing.SmoothResult`: the level
        taken, the finest level, the refit's deviation and the Hausdorff
        distance from ``source``) and ``conversion`` (the input's curve type).

    Raises
    ------
    CurveError
        As :func:`smooth_edge`.

    Examples
    --------
    >>> import build123d as bd
    >>> wavy = bd.Edge.make_spline([(x, (x * 7) % 5, 0) for x in range(0, 30, 3)])
    >>> info = smooth_edge_result(wavy, -2.5, "C1")
    >>> info.result.level == info.result.finest_level - 2.5, info.conversion
    (True, 'BSplineCurve')
    """
    occ = _occ()
    ec = occ.convert_edge(edge, approx_tol)
    res = smooth(ec.curve, level, continuity)
    kind = ec.kind + ("" if ec.exact else f" (approximated within {ec.deviation:.3g})")
    return EdgeSmoothing(occ.wrap_like(occ.to_edge(res.curve), edge), ec.curve, res, kind)


def smooth_edge(edge: Any, level: float, continuity: str = "C0", approx_tol: float | None = None) -> Any:
    """Smooth an edge at a real level; same type (and orientation) as the input.

    Parameters
    ----------
    edge : build123d Edge, cadquery Edge or TopoDS_Edge
    level : float
        Real level ``L`` (thesis 4.5); negative: levels below the edge's
        finest level (see the module doc).
    continuity : {"none", "C0", "C1", "C2"}
        What the result keeps of the input at both ends (thesis 4.7): end
        points (C0), also end first derivatives (C1), also second ones (C2).
    approx_tol : float, optional
        See :func:`edge_to_curve`.

    Returns
    -------
    edge
        A new edge on a uniform cubic B-spline with the input's domain.

    Raises
    ------
    CurveError
        For what is not an edge, a curve that cannot be converted, a level
        that is not a number or is finer than the edge's finest level, an
        unknown continuity.

    Notes
    -----
    :func:`sketchwb_core.smoothing.smooth` on :func:`edge_to_curve` of the edge.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (fractional levels) and 4.7 (end constraints).

    Examples
    --------
    >>> import cadquery as cq
    >>> e = cq.Edge.makeSpline([cq.Vector(x, (x * 7) % 5, 0) for x in range(0, 30, 3)])
    >>> out = smooth_edge(e, -1, "C1")
    >>> type(out) is cq.Edge, (out.startPoint() - e.startPoint()).Length < 1e-9
    (True, True)
    """
    return smooth_edge_result(edge, level, continuity, approx_tol).edge


# ---------------------------------------------------------------- fitting
def _points_array(points: Any) -> np.ndarray:
    seq = list(points) if not isinstance(points, np.ndarray) else points
    if len(seq) and not isinstance(seq, np.ndarray):
        first = seq[0]
        for names in (("X", "Y", "Z"), ("x", "y", "z")):
            if all(hasattr(first, n) for n in names):
                return np.array([[getattr(p, n) for n in names] for p in seq], dtype=float)
    try:
        return np.array(seq, dtype=float)
    except (TypeError, ValueError):
        raise CurveError("points must be (x, y[, z]) number triples or vectors with x, y, z") from None


def fit_edge(
    points: Any, level: int | None = None, tremor: float | str | None = None, like: Any = None
) -> Any:
    """Fit a B-spline edge to points in drawing order (thesis 4.5).

    Parameters
    ----------
    points : array_like (N, 2|3), or a sequence of build123d / cadquery vectors
    level : int, optional
        Level ``j`` of the least-squares fit (``2**j + 3`` poles, end points
        interpolated, chord-length parameters); default from ``N``.
    tremor : float or "auto", optional
        Apply the tremor filter (:func:`sketchwb_core.smoothing.tremor_filter`): a
        strength in levels, or ``"auto"`` for the discrepancy-principle default.
    like : edge or edge class, optional
        Result type (see :func:`curve_to_edge`); default a raw ``TopoDS_Edge``.

    Returns
    -------
    edge
        On the fitted cubic (``2**j + 3`` poles on ``[0, 1]``), through the
        first and the last point.

    Raises
    ------
    CurveError
        For points that are not numbers, fewer than 4 distinct points, a bad
        level or tremor strength.

    Notes
    -----
    :func:`sketchwb_core.fitting.fit_stroke`, then optionally
    :func:`sketchwb_core.smoothing.tremor_filter`, then :func:`curve_to_edge`.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (fitting and the preliminary filter).

    Examples
    --------
    >>> import numpy as np
    >>> import build123d as bd
    >>> t = np.linspace(0.0, np.pi, 200)
    >>> arc = fit_edge(np.c_[10 * np.cos(t), 10 * np.sin(t), 0 * t], like=bd.Edge)
    >>> round(arc.length, 3), edge_to_curve(arc).n_poles      # half circle: 10 pi
    (31.416, 35)
    """
    fit = fit_stroke(_points_array(points), level=level)
    curve = fit.curve
    if tremor is not None:
        strength = None if tremor == "auto" else real_number(tremor, "tremor")
        curve, _ = tremor_filter(fit, strength)
    return curve_to_edge(curve, like)


# ------------------------------------------------------------- splitting
def split_edge(edge: Any, params: Sequence[float]) -> list:
    """Cut a B-spline edge exactly at parameters of its curve; pieces in the caller's type.

    Parameters
    ----------
    edge : build123d Edge, cadquery Edge or TopoDS_Edge
        A B-spline edge.
    params : sequence of float
        Parameters of the edge's curve (:func:`edge_to_curve`'s domain),
        strictly inside its range.

    Returns
    -------
    list of edges
        The pieces in the curve's direction, each oriented like ``edge``;
        neighbours share a vertex.

    Raises
    ------
    CurveError
        For an edge that is not a B-spline, and parameters outside its range.

    Notes
    -----
    Each piece is a segment of a copy of the edge's curve (knot insertion):
    the pieces lie on the curve exactly (thesis 4.6, splitting at the
    feature points).

    Examples
    --------
    >>> import build123d as bd
    >>> wavy = bd.Edge.make_spline([(x, (x * 7) % 5, 0) for x in range(0, 30, 3)])
    >>> a, b = edge_to_curve(wavy).domain
    >>> halves = split_edge(wavy, [(a + b) / 2])
    >>> len(halves), abs(sum(h.length for h in halves) - wavy.length) < 1e-9
    (2, True)
    """
    occ = _occ()
    return [occ.wrap_like(p, edge) for p in occ.split_edge(edge, params)]


@dataclass(frozen=True)
class SegmentedEdge:
    """Result of :func:`segment_edge`: feature parameters, their 3-D points, the pieces."""

    params: np.ndarray
    points: np.ndarray
    edges: list


def segment_edge(edge: Any, approx_tol: float | None = None, **options: Any) -> SegmentedEdge:
    """Find the feature points of a plane edge (thesis 4.6) and split it there.

    The edge's curve is written in coordinates of its own plane (a rigid map,
    so the parameters do not change; a curve that is not plane is refused),
    the split parameters come from ``sketchwb_core.segmentation.segment(curve,
    **options)`` (see the module doc), and the edge is cut there exactly
    (:func:`split_edge`).

    Parameters
    ----------
    edge : build123d Edge, cadquery Edge or TopoDS_Edge
        A plane edge (any plane).
    approx_tol : float, optional
        See :func:`edge_to_curve`.
    **options
        ``method``, ``threshold``: see :func:`sketchwb_core.segmentation.segment`.

    Returns
    -------
    SegmentedEdge
        ``params`` (in the edge's curve's domain), their 3-D ``points`` and
        the pieces, in the caller's type.

    Raises
    ------
    CurveError
        For an edge whose curve is not plane, is rational, or cannot be
        converted, and for bad options.

    References
    ----------
    L. Chieppa, thesis (2009), 4.6 (segmentation).

    Examples
    --------
    >>> import numpy as np
    >>> import build123d as bd
    >>> vee = bd.Edge.make_spline([(x, abs(x - 10.0), 0) for x in np.linspace(0, 20, 41)])
    >>> seg = segment_edge(vee)
    >>> len(seg.edges), np.round(seg.points, 1).tolist()      # the corner at (10, 0)
    (2, [[10.0, 0.0, 0.0]])
    """
    curve = edge_to_curve(edge, approx_tol)
    found = segment(plane_coordinates(curve), **options)
    a, b = curve.domain
    u = np.sort(found.params)
    u = u[(u > a) & (u < b)]
    pieces = split_edge(edge, u) if u.size else [edge]
    return SegmentedEdge(u, curve(u) if u.size else np.zeros((0, curve.dim)), pieces)


# ------------------------------------------------------------ knot removal
def remove_knots_edge(
    edge: Any,
    count: int | None = None,
    tol: float | None = None,
    continuity: str = "C0",
    approx_tol: float | None = None,
) -> Any:
    """Remove knots from an edge: ``count`` of them, or as many as ``tol`` allows.

    Parameters
    ----------
    edge : build123d Edge, cadquery Edge or TopoDS_Edge
    count : int, optional
        Knot copies to remove (one pole each).
    tol : float, optional
        Largest distance the curve may move (exactly one of ``count``, ``tol``).
    continuity : {"C0", "C1"}
        The ends keep their points (C0) and also their tangents (C1).
    approx_tol : float, optional
        See :func:`edge_to_curve`.

    Returns
    -------
    edge
        Same type and orientation as ``edge``.

    Raises
    ------
    CurveError
        When neither ``count`` nor ``tol`` is given, for bad values of them, and
        for edges that cannot be converted.

    Notes
    -----
    :func:`sketchwb_core.knot_removal.remove_knots` on :func:`edge_to_curve`
    of the edge (``method="auto"``): at each step the candidate knot whose
    removal moves the curve least, until ``count`` are gone or the next one
    would take the curve farther than ``tol`` (a two-sided distance).

    References
    ----------
    L. Chieppa, thesis (2009), 2.6; W. Tiller, CAD 24 (1992) 445-453.

    Examples
    --------
    >>> import build123d as bd
    >>> wavy = bd.Edge.make_spline([(x, (x * 7) % 5, 0) for x in range(0, 30, 3)])
    >>> fewer = remove_knots_edge(wavy, count=2)
    >>> edge_to_curve(wavy).n_poles, edge_to_curve(fewer).n_poles
    (12, 10)
    """
    occ = _occ()
    ec = occ.convert_edge(edge, approx_tol)
    return occ.wrap_like(occ.to_edge(remove_knots(ec.curve, count=count, tol=tol, continuity=continuity).curve), edge)
