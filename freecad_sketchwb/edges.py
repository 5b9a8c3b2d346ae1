"""The headless API on CAD edges: smooth, segment, remove knots, fit.

Every function takes a build123d ``Edge``, a cadquery ``Edge`` or a raw
``OCP.TopoDS.TopoDS_Edge`` and returns the caller's own type (and the edge's
orientation).  The edge's curve goes through the exact OpenCASCADE bridge
(:mod:`freecad_sketchwb.occ`), the numerics through :mod:`core`::

    import build123d as bd
    from freecad_sketchwb.edges import smooth_edge

    edge = bd.Edge.make_spline([(0, 0), (1, 2), (3, 1), (4, 3)])
    smoother = smooth_edge(edge, level=-1, continuity="C1")   # a bd.Edge

Levels
------
The smoothing levels are those of the thesis (4.5): a curve is refitted onto
a uniform cubic with ``2**n + 3`` poles (:func:`core.smoothing.to_uniform_level`,
exact when it already is one), ``n`` its *finest* level; a real level ``L`` in
``[0, n]`` gives :math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` on the knots of
level :math:`\\lceil L \\rceil`.  A CAD edge's ``n`` depends on its curve, so a
*negative* level counts down from it: ``level=-1.5`` is ``n - 1.5``.

Edges that are not B-splines
----------------------------
Lines, circles, conics and Bezier curves are converted exactly (conics to
rational B-splines, which the smoothing refits); offset and other curves only
with ``approx_tol`` (the approximation must stay within it), otherwise they
are refused with a :class:`~core.bspline.CurveError` naming the curve type.

Segmentation and knot removal
-----------------------------
:func:`segment_edge` and :func:`remove_knots_edge` call the core modules
``core.segmentation`` and ``core.knot_removal``.  Until those exist they raise
:class:`FeatureNotAvailable` (a :class:`~core.bspline.CurveError` and a
:class:`NotImplementedError`).  The calls they make (the contract for those
modules):

* ``core.segmentation.segment(curve, **options)`` returns the split
  parameters in the curve's domain: a sequence of numbers, or an object with
  a ``params`` attribute;
* ``core.knot_removal.remove_knots(curve, count=None, tol=None[, continuity])``
  returns a :class:`~core.bspline.BSplineCurve` with the same end points, or
  an object with a ``curve`` attribute (``continuity`` is passed when the
  function takes it).

References
----------
L. Chieppa, thesis (2009), 4.5 (levels, fractional levels), 4.6
(segmentation), 4.7 (end constraints), 2.6 (knot removal).
"""

from __future__ import annotations

import importlib
import inspect
import math
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Sequence

import numpy as np

from core.bspline import BSplineCurve, CurveError
from core.deviation import hausdorff_deviation
from core.fitting import fit_stroke
from core.multires import CONTINUITY_ORDER, Multiresolution, parse_continuity
from core.smoothing import SmoothResult, to_uniform_level, tremor_filter

__all__ = [
    "FeatureNotAvailable",
    "SegmentedEdge",
    "EdgeSmoothing",
    "edge_to_curve",
    "curve_to_edge",
    "smooth_edge",
    "smooth_edge_result",
    "smooth_curve",
    "smooth_to_tolerance",
    "resolve_level",
    "fit_edge",
    "split_edge",
    "segment_edge",
    "remove_knots_edge",
    "remove_knots_curve",
    "knot_removal_available",
    "segmentation_available",
    "SEARCH_BISECTIONS",
]

#: Bisection steps on the fractional part in :func:`smooth_to_tolerance`
#: (the level is found to ``2**-6`` of a level).
SEARCH_BISECTIONS = 6


class FeatureNotAvailable(CurveError, NotImplementedError):
    """An operation whose core module does not exist yet in this version."""


def _occ() -> ModuleType:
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
    """
    return _occ().edge_curve(edge, approx_tol).curve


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
    """
    occ = _occ()
    return occ.wrap_like(occ.make_edge(curve), like)


# -------------------------------------------------------------- smoothing
def resolve_level(level: float, finest: int) -> float:
    """The real level meant by ``level`` for a curve whose finest level is ``finest``.

    ``level >= 0`` is absolute and must not exceed ``finest``; ``level < 0``
    counts down from ``finest`` (clipped at 0).
    """
    try:
        L = float(level)
    except (TypeError, ValueError):
        raise CurveError(f"level must be a number, got {level!r}") from None
    if not math.isfinite(L):
        raise CurveError(f"level must be finite, got {level!r}")
    if L < 0:
        return max(0.0, finest + L)
    if L > finest:
        raise CurveError(
            f"level {L:g} is finer than the curve's finest level {finest}; "
            "give a level in [0, finest] or a negative one (levels below the finest)"
        )
    return L


def _lowest_level(continuity: str) -> int:
    """Coarsest level on which the end conditions fit (C2 fixes 3 poles an end: level 2)."""
    return 2 if CONTINUITY_ORDER[continuity] >= 2 else 0


def _result(mr: Multiresolution, source: BSplineCurve, L: float, cont: str, refit_dev: float) -> SmoothResult:
    out = mr.curve(L, cont)
    return SmoothResult(
        curve=out,
        level=float(L),
        continuity=cont,
        finest_level=mr.finest,
        refit_deviation=refit_dev,
        deviation=hausdorff_deviation(out, source),
    )


def smooth_curve(curve: BSplineCurve, level: float, continuity: str = "C0") -> SmoothResult:
    """:func:`core.smoothing.smooth` with negative levels counted down from the finest.

    The result's ``deviation`` is the Hausdorff distance from ``curve``.
    """
    cont = parse_continuity(continuity)
    fine, refit_dev = to_uniform_level(curve)
    mr = Multiresolution.from_curve(fine)
    return _result(mr, curve, resolve_level(level, mr.finest), cont, refit_dev)


class _ParametricDistance:
    """:math:`\\max_k \\lVert c(u_k) - C(u_k) \\rVert` on a fixed dense grid, with
    the samples of ``C`` computed once.  An upper bound of the Hausdorff
    distance (every point of one curve has a point of the other that close)."""

    def __init__(self, source: BSplineCurve, spans: int):
        n = int(min(400_000, max(8192, 64 * spans)))
        self.u = np.linspace(*source.domain, n)
        self.ref = source(self.u)

    def __call__(self, c: BSplineCurve) -> float:
        return float(np.max(np.linalg.norm(c(self.u) - self.ref, axis=1)))


def smooth_to_tolerance(
    curve: BSplineCurve, tol: float, continuity: str = "C1", level: float | None = None
) -> SmoothResult:
    """The smoothest level whose curve stays within ``tol`` of ``curve``.

    With ``level`` given, that level (see :func:`resolve_level`) is taken and
    the caller checks the deviation.  Otherwise the integer levels are walked
    down from the finest, with :math:`d(L) = \\max_u \\lVert f^L(u) - C(u)\\rVert`
    (the parametric distance on a dense grid: an upper bound of the Hausdorff
    distance, and how far each point of the curve moves), to the first ``j``
    with :math:`d(j) > tol`; between ``j`` and ``j + 1`` the fractional level
    is found by :data:`SEARCH_BISECTIONS` bisection steps (:math:`d` is
    continuous in the level; the walk stops at the first failure, so a
    non-monotone :math:`d` can only make the result less smooth, never take it
    outside ``tol``).  The result's ``deviation`` is the Hausdorff distance.

    Raises
    ------
    CurveError
        When even the refit (the finest level) is farther than ``tol``.
    """
    t = float(tol)
    if not (math.isfinite(t) and t > 0):
        raise CurveError(f"the tolerance must be a positive distance, got {tol!r}")
    cont = parse_continuity(continuity)
    if cont == "none":
        raise CurveError("an edge must keep its end points: use continuity C0, C1 or C2")
    fine, refit_dev = to_uniform_level(curve)
    mr = Multiresolution.from_curve(fine)
    if level is not None:
        return _result(mr, curve, resolve_level(level, mr.finest), cont, refit_dev)
    if refit_dev > t:
        raise CurveError(
            f"the curve cannot be refitted onto a uniform level within the tolerance "
            f"(refit deviation {refit_dev:.3g} > {t:.3g})"
        )
    dist = _ParametricDistance(curve, max(2**mr.finest, np.unique(curve.knots).size - 1))
    best = float(mr.finest)
    if dist(mr.curve(best, cont)) > t:  # C2 at the finest level still only keeps C1 of the refit
        raise CurveError(f"the finest level already deviates more than {t:.3g}")
    failed = None
    for j in range(mr.finest - 1, _lowest_level(cont) - 1, -1):
        if dist(mr.curve(j, cont)) > t:
            failed = j
            break
        best = float(j)
    if failed is not None:
        lo, hi = float(failed), best
        for _ in range(SEARCH_BISECTIONS):
            mid = 0.5 * (lo + hi)
            if dist(mr.curve(mid, cont)) <= t:
                best = hi = mid
            else:
                lo = mid
    return _result(mr, curve, best, cont, refit_dev)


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
    """:func:`smooth_edge` with the source curve, level and deviation."""
    occ = _occ()
    ec = occ.edge_curve(edge, approx_tol)
    res = smooth_curve(ec.curve, level, continuity)
    kind = ec.kind + ("" if ec.exact else f" (approximated within {ec.approx_error:.3g})")
    return EdgeSmoothing(occ.wrap_like(occ.make_edge(res.curve), edge), ec.curve, res, kind)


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

    Examples
    --------
    >>> import cadquery as cq                                  # doctest: +SKIP
    >>> e = cq.Edge.makeSpline([cq.Vector(x, x * x % 3, 0) for x in range(6)])
    >>> smooth_edge(e, -1, "C1")                               # a cq.Edge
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
        Apply the tremor filter (:func:`core.smoothing.tremor_filter`): a
        strength in levels, or ``"auto"`` for the discrepancy-principle default.
    like : edge or edge class, optional
        Result type (see :func:`curve_to_edge`); default a raw ``TopoDS_Edge``.
    """
    fit = fit_stroke(_points_array(points), level=level)
    curve = fit.curve
    if tremor is not None:
        strength = None if tremor == "auto" else float(tremor)
        curve, _ = tremor_filter(fit, strength)
    return curve_to_edge(curve, like)


# ------------------------------------------------------------- splitting
def split_edge(edge: Any, params: Sequence[float]) -> list:
    """Cut a B-spline edge exactly at parameters of its curve; pieces in the caller's type."""
    occ = _occ()
    return [occ.wrap_like(p, edge) for p in occ.split_edge(edge, params)]


def _core_module(name: str, feature: str) -> ModuleType:
    try:
        return importlib.import_module(f"core.{name}")
    except ModuleNotFoundError as err:
        if err.name == f"core.{name}":
            raise FeatureNotAvailable(
                f"{feature} is not available yet: this version of sketchwb has no core.{name} module"
            ) from None
        raise


def _core_function(name: str, func: str, feature: str):
    mod = _core_module(name, feature)
    fn = getattr(mod, func, None)
    if not callable(fn):
        raise FeatureNotAvailable(f"{feature} is not available: core.{name} has no function {func}()")
    return fn


def segmentation_available() -> bool:
    """True when ``core.segmentation.segment`` exists."""
    try:
        _core_function("segmentation", "segment", "segmentation")
    except FeatureNotAvailable:
        return False
    return True


def knot_removal_available() -> bool:
    """True when ``core.knot_removal.remove_knots`` exists."""
    try:
        _core_function("knot_removal", "remove_knots", "knot removal")
    except FeatureNotAvailable:
        return False
    return True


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
    the split parameters come from ``core.segmentation.segment(curve,
    **options)`` (see the module doc), and the edge is cut there exactly
    (:func:`split_edge`).  Raises :class:`FeatureNotAvailable` until the
    segmentation module exists.

    Returns
    -------
    SegmentedEdge
        ``params`` (in the edge's curve's domain), their 3-D ``points`` and
        the pieces, in the caller's type.
    """
    segment = _core_function("segmentation", "segment", "segmentation")
    plane_coordinates = _core_function("segmentation", "plane_coordinates", "segmentation")
    curve = edge_to_curve(edge, approx_tol)
    out = segment(plane_coordinates(curve), **options)
    params = getattr(out, "params", out)
    try:
        u = np.sort(np.asarray(params, dtype=float).ravel())
    except (TypeError, ValueError):
        raise CurveError(f"core.segmentation.segment returned {type(out).__name__}, not split parameters") from None
    a, b = curve.domain
    u = u[(u > a) & (u < b)]
    pieces = split_edge(edge, u) if u.size else [edge]
    return SegmentedEdge(u, curve(u) if u.size else np.zeros((0, curve.dim)), pieces)


# ------------------------------------------------------------ knot removal
def remove_knots_curve(
    curve: BSplineCurve, count: int | None = None, tol: float | None = None, continuity: str = "C0"
) -> BSplineCurve:
    """Knot removal through ``core.knot_removal.remove_knots`` (see the module doc).

    ``continuity`` (what the ends keep) is passed on when that function takes it.
    """
    if count is None and tol is None:
        raise CurveError("knot removal needs a count of knots to remove or a tolerance")
    fn = _core_function("knot_removal", "remove_knots", "knot removal")
    kwargs: dict[str, Any] = {"count": count, "tol": tol}
    try:
        if "continuity" in inspect.signature(fn).parameters:
            kwargs["continuity"] = continuity
    except (TypeError, ValueError):  # pragma: no cover - builtins without a signature
        pass
    out = fn(curve, **kwargs)
    new = getattr(out, "curve", out)
    if not isinstance(new, BSplineCurve):
        raise CurveError(f"core.knot_removal.remove_knots returned {type(out).__name__}, not a curve")
    return new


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
        Same type and orientation as ``edge``.  Raises
        :class:`FeatureNotAvailable` until ``core.knot_removal`` exists.

    References
    ----------
    L. Chieppa, thesis (2009), 2.6; W. Tiller, CAD 24 (1992) 445-453.
    """
    _core_function("knot_removal", "remove_knots", "knot removal")  # fail before any work
    occ = _occ()
    ec = occ.edge_curve(edge, approx_tol)
    return occ.wrap_like(occ.make_edge(remove_knots_curve(ec.curve, count, tol, continuity)), edge)
