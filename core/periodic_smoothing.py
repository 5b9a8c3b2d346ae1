"""Smoothing of closed curves as periodic curves: no corner at the seam, C2 across it.

A closed curve (a clamped :class:`~sketchwb_core.bspline.BSplineCurve` whose
end meets its start, or a :class:`~sketchwb_core.periodic.PeriodicCurve`) is

1. checked (:func:`seam_info`): do the ends meet, and how far does the tangent
   turn across the seam;
2. refitted onto the finest periodic level it needs (:func:`refit_closed`): the
   L2 projection onto the uniform periodic cubics with ``4 * 2**n`` poles, on
   the first level whose parametric deviation is below
   :data:`REFIT_REL_TOL` of the curve's size (reported, certified from above
   by :func:`~sketchwb_core.distance_certified.parametric_bound`);
3. decomposed (:class:`~sketchwb_core.periodic.PeriodicMultiresolution`) and
   taken at a real level (:func:`smooth_closed`) or at the smoothest level
   within a distance (:func:`smooth_closed_to_tolerance`).

Every result is a periodic cubic: C2 everywhere, the seam included.

Seams with a corner
-------------------
A closed wire whose seam is a real corner (a teardrop, a closed polygon
drawn from a vertex) would have that corner rounded by a periodic smoothing.
:func:`seam_info` reports the turn of the tangent across the seam;
``SeamInfo.smooth`` is true when it is at most :data:`SEAM_TANGENT_DEG`
(15 degrees), the angle below which the project already calls two pieces
tangent (:data:`sketchwb_core.sketch_constraints.TANGENT_DEG`, the same test
by which a recognised closed stroke becomes one periodic curve).  Callers
smooth a closed curve periodically when ``smooth`` is true and as an open
curve (the seam kept as two ends) otherwise; the functions here smooth any
closed curve they are given.

No more poles than the source (by default)
------------------------------------------
As in :mod:`sketchwb_core.smoothing`: the finest level used is the largest
``j`` with ``4 * 2**j`` poles no more than the source's (:func:`closed_pole_cap`;
the periodic result has that many poles in FreeCAD), unless
``allow_more_poles``.  A negative level counts down from that level.

References
----------
L. Chieppa, thesis (2009), 4.5 (levels, fractional levels); the periodic
levels are described in :mod:`sketchwb_core.periodic`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Union

import numpy as np
from numpy.polynomial.legendre import leggauss

from .bspline import BSplineCurve, CurveError, bounding_diagonal, magnitude_scale, row_norms, scale_back
from .checks import real_number, whole_number
from .distance_certified import hausdorff_bound, parametric_bound
from .distance_estimate import GridDistanceEstimate, estimate_parametric_distance
from .periodic import (
    BASE_POLES,
    MAX_PERIODIC_LEVEL,
    PeriodicCurve,
    PeriodicMultiresolution,
    gram_solve,
    n_poles_of_periodic_level,
    periodic_design_matrix,
    periodic_level_of_pole_count,
)
from .sketch_constraints import TANGENT_DEG
from .smoothing import DEVIATION_RTOL, resolve_level, smoothest_fraction

__all__ = [
    "SeamInfo",
    "ClosedSmoothResult",
    "ClosedCurve",
    "seam_info",
    "is_closed",
    "refit_closed",
    "closed_pole_cap",
    "smooth_closed",
    "smooth_closed_to_tolerance",
    "periodic_wanted",
    "smooth_within",
    "CLOSED_MODES",
    "CLOSED_REL_TOL",
    "SEAM_TANGENT_DEG",
    "REFIT_REL_TOL",
    "REFIT_EXTRA_LEVELS",
]

#: The ends of a closed curve lie within this fraction of its size of each other.
CLOSED_REL_TOL = 1e-6
#: A seam whose tangent turns by at most this many degrees is smooth (module doc).
SEAM_TANGENT_DEG = TANGENT_DEG
#: The periodic refit stops at the first level within this fraction of the curve's size.
REFIT_REL_TOL = 1e-6
#: At most this many levels above the first one are tried by the refit.
REFIT_EXTRA_LEVELS = 9

ClosedCurve = Union[BSplineCurve, PeriodicCurve]
#: How callers treat closed input (:func:`periodic_wanted`): periodic where the seam is smooth, or always open.
CLOSED_MODES = ("auto", "open")


@dataclass(frozen=True)
class SeamInfo:
    """Where a curve's ends meet (:func:`seam_info`).

    Attributes
    ----------
    closed : bool
        The end point lies within ``tolerance`` of the start point.
    gap : float
        Distance between the end point and the start point.
    tolerance : float
        The gap allowed (``rel_tol`` times the poles' bounding-box diagonal).
    angle_deg : float
        Angle between the end tangent and the start tangent, in degrees
        (0: the seam is tangent; 180: the curve turns back).
    smooth : bool
        ``closed`` and ``angle_deg <= max_angle_deg``: smooth it as a periodic curve.
    """

    closed: bool
    gap: float
    tolerance: float
    angle_deg: float
    smooth: bool

    @property
    def periodic(self) -> bool:
        """Same as ``smooth``: the curve should be made periodic."""
        return self.smooth


def _end_directions(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit tangent directions at the start and the end of a clamped curve from its poles
    (the first pole differing from the end pole gives the tangent's direction)."""
    s = magnitude_scale(P)
    Q = P / s
    tiny = 1e-14 * max(bounding_diagonal(Q), 1e-300)

    def first(rows: np.ndarray) -> np.ndarray:
        d = rows[1:] - rows[0]
        n = np.linalg.norm(d, axis=1)
        k = np.flatnonzero(n > tiny)
        return d[k[0]] / n[k[0]] if k.size else np.zeros(P.shape[1])

    return first(Q), -first(Q[::-1])


def seam_info(curve: ClosedCurve, rel_tol: float = CLOSED_REL_TOL, max_angle_deg: float = SEAM_TANGENT_DEG) -> SeamInfo:
    """Whether ``curve`` is closed, and how smooth its seam is.

    Parameters
    ----------
    curve : BSplineCurve or PeriodicCurve
        A periodic curve is closed and smooth (gap and angle 0).
    rel_tol : float
        Largest gap between the ends, as a fraction of the poles' bounding-box diagonal.
    max_angle_deg : float
        Largest turn of the tangent across the seam for ``smooth``.

    Returns
    -------
    SeamInfo

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> drop = BSplineCurve(2, [0, 0, 0, 0.5, 1, 1, 1], [[0, 0], [2, 1], [2, -1], [0, 0]])
    >>> info = seam_info(drop)
    >>> info.closed, round(info.angle_deg, 3), info.smooth
    (True, 126.87, False)
    """
    rel = real_number(rel_tol, "closed tolerance", 0.0)
    ang = real_number(max_angle_deg, "seam angle", 0.0, 180.0)
    if isinstance(curve, PeriodicCurve):
        return SeamInfo(True, 0.0, rel * curve.extent, 0.0, True)
    if not isinstance(curve, BSplineCurve):
        raise CurveError(f"a closed curve must be a BSplineCurve or a PeriodicCurve, got {type(curve).__name__}")
    P = np.asarray(curve.poles, dtype=float)
    gap = float(row_norms((P[-1] - P[0])[None, :])[0])
    tol = rel * bounding_diagonal(P)
    closed = bool(gap <= tol) and not curve.is_point()
    t0, t1 = _end_directions(P)
    cos = float(np.clip(np.dot(t0, t1), -1.0, 1.0))
    angle = math.degrees(math.acos(cos)) if np.any(t0) and np.any(t1) else 180.0
    return SeamInfo(closed, gap, tol, angle, closed and angle <= ang)


def is_closed(curve: ClosedCurve, rel_tol: float = CLOSED_REL_TOL) -> bool:
    """True when the end point of ``curve`` meets its start point (:func:`seam_info`)."""
    return seam_info(curve, rel_tol).closed


def _require_closed(curve: ClosedCurve) -> SeamInfo:
    info = seam_info(curve)
    if not info.closed:
        raise CurveError(
            f"the curve is not closed: its end is {info.gap:.3g} from its start (more than {info.tolerance:.3g}, "
            f"{CLOSED_REL_TOL:g} of its size); smooth it as an open curve"
        )
    return info


def _as_clamped(curve: ClosedCurve) -> BSplineCurve:
    return curve.to_clamped() if isinstance(curve, PeriodicCurve) else curve


def _project(src: BSplineCurve, n: int) -> np.ndarray:
    """L2 projection of ``src`` (on [0, 1]) onto the periodic level ``n`` (Gauss-Legendre on both knot sets)."""
    m = n_poles_of_periodic_level(n)
    br = np.union1d(np.unique(src.knots), np.linspace(0.0, 1.0, m + 1))
    order = (src.degree + 3) // 2 + 1 if not src.is_rational else 8
    g, w = leggauss(order)
    a, b = br[:-1, None], br[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * g).ravel()
    wx = ((b - a) / 2 * w).ravel()
    B = periodic_design_matrix(x, m).tocsc()
    rhs = np.asarray(B.T @ (wx[:, None] * src(x)))
    return gram_solve(rhs)


def closed_pole_cap(curve: ClosedCurve) -> int | None:
    """The finest periodic level a smoothing of ``curve`` takes without adding poles.

    ``None`` for a :class:`PeriodicCurve` already on a level (each coarser level
    has fewer poles); else the largest ``j`` with ``4 * 2**j`` no more than the
    curve's poles, and 0 below 8 poles.
    """
    if isinstance(curve, PeriodicCurve) and curve.level is not None:
        return None
    n = curve.n_poles
    return max(0, (n // BASE_POLES).bit_length() - 1) if n >= BASE_POLES else 0


def refit_closed(
    curve: ClosedCurve, level: int | None = None, rel_tol: float = REFIT_REL_TOL
) -> tuple[PeriodicCurve, float]:
    """Fit a closed curve onto a periodic level (the L2 projection).

    Parameters
    ----------
    curve : BSplineCurve or PeriodicCurve
        A closed curve (:func:`seam_info`), any degree, knots and magnitude,
        rational or not.  A :class:`PeriodicCurve` on a level is returned as
        it is (deviation 0) unless ``level`` asks for another.
    level : int, optional
        The level ``n`` (``4 * 2**n`` poles); by default the first from
        ``floor(log2(poles / 4))`` up whose parametric deviation is at most
        ``rel_tol`` times the bounding-box diagonal (at most
        :data:`REFIT_EXTRA_LEVELS` more).
    rel_tol : float
        Refit tolerance as a fraction of the poles' bounding-box diagonal.

    Returns
    -------
    (PeriodicCurve, float)
        The periodic curve on ``[0, 1)`` (the source's parameter mapped
        affinely onto it) and its parametric deviation
        :math:`\\max_u \\lVert f(u) - C(u) \\rVert`, certified from above
        (:func:`~sketchwb_core.distance_certified.parametric_bound`; an
        estimate for rational sources).

    Notes
    -----
    Minimises :math:`\\int_0^1 \\lVert f(u) - C(u) \\rVert^2 du` over the
    periodic level-``n`` curves :math:`f`: the right-hand side by
    Gauss-Legendre quadrature, exact on every piece of the union of both knot
    vectors, the circulant Gram system by FFT.  With no end conditions the
    projection has no seam: where the source has a corner at its seam (or
    elsewhere) the refit converges slowly, and the deviation says how far it got.
    """
    _require_closed(curve)
    if isinstance(curve, PeriodicCurve) and curve.level is not None and (level is None or level == curve.level):
        return curve, 0.0
    src = _as_clamped(curve).reparametrized(0.0, 1.0)
    if level is not None:
        levels = [whole_number(level, "level", 0, MAX_PERIODIC_LEVEL)]
    else:
        first = max(0, int(math.floor(math.log2(max(src.n_poles, BASE_POLES) / BASE_POLES))))
        levels = list(range(first, min(MAX_PERIODIC_LEVEL, first + REFIT_EXTRA_LEVELS) + 1))
    rel = real_number(rel_tol, "refit tolerance", 0.0)
    scale = magnitude_scale(src.poles)
    unit = src.scaled(1.0 / scale)
    start = np.array(unit(0.0))
    moved = BSplineCurve.construct_fast(unit.degree, unit.knots, unit.poles - start, unit.weights)
    tol = rel * max(bounding_diagonal(unit.poles), 1e-300)
    best = None
    for n in levels:
        fit = PeriodicCurve(_project(moved, n) + start)
        best = fit
        if estimate_parametric_distance(fit.to_clamped(), unit) <= tol:
            break
    assert best is not None
    dev = parametric_bound(best.to_clamped(), unit).value
    return PeriodicCurve(scale_back(best.poles, scale, "the refitted curve")), dev * scale


@dataclass(frozen=True)
class ClosedSmoothResult:
    """A closed curve smoothed periodically (:func:`smooth_closed`, :func:`smooth_closed_to_tolerance`).

    Attributes
    ----------
    curve : PeriodicCurve
        The smoothed curve (C2 everywhere, the seam included).
    level : float
        The real level taken.
    finest_level : int
        The finest level that was available (after the pole cap).
    refit_deviation : float
        Parametric deviation of the periodic refit from the source (0 when none was needed).
    deviation : float
        Two-sided (Hausdorff) distance of ``curve`` from the source, certified
        from above (:func:`~sketchwb_core.distance_certified.hausdorff_bound`).
    """

    curve: PeriodicCurve
    level: float
    finest_level: int
    refit_deviation: float
    deviation: float

    @property
    def clamped(self) -> BSplineCurve:
        """The result as a clamped curve on ``[0, 1]`` (the seam as its end knots)."""
        return self.curve.to_clamped()

    def scaled(self, factor: float) -> "ClosedSmoothResult":
        return ClosedSmoothResult(
            PeriodicCurve(scale_back(self.curve.poles, factor, "the smoothed curve")),
            self.level,
            self.finest_level,
            self.refit_deviation * factor,
            self.deviation * factor,
        )

    @property
    def continuity(self) -> str:
        """What holds where an open result has ends: C2 at the seam, as everywhere."""
        return "periodic"

    def summary(self, source: ClosedCurve) -> dict:
        return {
            "poles_in": source.n_poles,
            "poles_out": self.curve.n_poles,
            "periodic": True,
            "level": self.level,
            "finest_level": self.finest_level,
            "continuity": "periodic C2",
            "refit_deviation": self.refit_deviation,
            "max_deviation": self.deviation,
        }


@dataclass(frozen=True)
class _Decomposition:
    multires: PeriodicMultiresolution
    source: BSplineCurve  # on [0, 1], divided by the scale
    refit_deviation: float
    finest: int  # usable, after the cap


def _decompose(curve: ClosedCurve, scale: float, allow_more_poles: bool) -> _Decomposition:
    unit = curve.scaled(1.0 / scale)
    fit, dev = refit_closed(unit)
    mr = PeriodicMultiresolution.from_curve(fit)
    cap = None if allow_more_poles else closed_pole_cap(curve)
    finest = mr.finest if cap is None else min(cap, mr.finest)
    return _Decomposition(mr, _as_clamped(unit).reparametrized(0.0, 1.0), dev, finest)


def _resolve(level: float, dec: _Decomposition, curve: ClosedCurve) -> float:
    L = real_number(level, "level")
    if L > dec.finest and dec.finest < dec.multires.finest:
        raise CurveError(
            f"level {level!r} is finer than the curve's finest periodic level {dec.finest} without more poles "
            f"({n_poles_of_periodic_level(dec.finest)} poles; the curve has {curve.n_poles}); pass "
            f"allow_more_poles=True for levels up to {dec.multires.finest}"
        )
    return resolve_level(L, dec.finest)


def _result(dec: _Decomposition, L: float) -> ClosedSmoothResult:
    out = dec.multires.curve(L)
    dev = hausdorff_bound(out.to_clamped(), dec.source, DEVIATION_RTOL).value
    return ClosedSmoothResult(out, float(L), int(dec.finest), dec.refit_deviation, dev)


def _point_result(curve: ClosedCurve) -> ClosedSmoothResult | None:
    if not isinstance(curve, (BSplineCurve, PeriodicCurve)):
        raise CurveError(f"closed smoothing takes a BSplineCurve or a PeriodicCurve, got {type(curve).__name__}")
    P = np.asarray(curve.poles, dtype=float)
    if bounding_diagonal(P) <= 1e-12 * magnitude_scale(P):
        return ClosedSmoothResult(PeriodicCurve(np.repeat(P[:1], BASE_POLES, axis=0)), 0.0, 0, 0.0, 0.0)
    return None


def smooth_closed(curve: ClosedCurve, level: float, allow_more_poles: bool = False) -> ClosedSmoothResult:
    """Smooth a closed curve at the real periodic ``level``.

    Parameters
    ----------
    curve : BSplineCurve or PeriodicCurve
        A closed curve (its end within :data:`CLOSED_REL_TOL` of its size of
        its start), any magnitude; refitted onto a periodic level first
        (:func:`refit_closed`).
    level : float
        Real level ``L`` in ``[0, n]`` (``n`` the finest usable level); the
        result has ``4 * 2**ceil(L)`` poles.  A negative level counts down
        from ``n`` (:func:`~sketchwb_core.smoothing.resolve_level`).
    allow_more_poles : bool
        False (default): ``n`` is capped so the result has no more poles than
        ``curve`` (:func:`closed_pole_cap`); True: every level of the refit.

    Returns
    -------
    ClosedSmoothResult

    Raises
    ------
    CurveError
        For a curve that is not closed, a level that is not a number or finer
        than ``n`` (naming the cap when it is what refuses it).

    Notes
    -----
    :math:`f^{j+t} = (1 - t)\\, P^{j+1} C^j + t\\, C^{j+1}` with :math:`C^j` the
    L2-best periodic level-``j`` poles (thesis 4.5, periodic levels as in
    :mod:`sketchwb_core.periodic`).

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> from sketchwb_core.periodic import PeriodicCurve
    >>> a = 2 * np.pi * np.arange(64) / 64
    >>> wavy = PeriodicCurve(np.c_[np.cos(a), np.sin(a)] * (1 + 0.02 * np.cos(17 * a))[:, None]).to_clamped()
    >>> res = smooth_closed(wavy, -1.5)
    >>> res.finest_level, res.level, res.curve.n_poles, bool(res.deviation < 0.03)
    (4, 2.5, 32, True)
    """
    real_number(level, "level")
    pt = _point_result(curve)
    if pt is not None:
        return pt
    _require_closed(curve)
    scale = magnitude_scale(curve.poles)
    dec = _decompose(curve, scale, allow_more_poles)
    return _result(dec, _resolve(level, dec, curve)).scaled(scale)


def smooth_closed_to_tolerance(
    curve: ClosedCurve, tol: float, level: float | None = None, allow_more_poles: bool = False
) -> ClosedSmoothResult:
    """The closed curve with the fewest poles, then the smoothest, within ``tol`` of ``curve``.

    Parameters
    ----------
    curve : BSplineCurve or PeriodicCurve
        A closed curve, any magnitude (refitted first, as in :func:`smooth_closed`).
    tol : float
        The largest distance, > 0, each point of the curve may move (in the curve's units).
    level : float, optional
        Take this level instead of searching; the caller checks the deviation.
    allow_more_poles : bool
        As in :func:`smooth_closed`.

    Returns
    -------
    ClosedSmoothResult
        ``deviation`` is the certified Hausdorff distance from ``curve``.

    Raises
    ------
    CurveError
        For a tolerance that is not a number > 0, a curve that is not closed,
        when the refit already deviates more than ``tol``, and when the finest
        usable level does (the message names ``allow_more_poles`` when the cap
        is why).

    Notes
    -----
    With :math:`d(L) = \\max_u \\lVert f^L(u) - C(u) \\rVert` (the parametric
    distance on a dense grid, :class:`~sketchwb_core.distance_estimate.GridDistanceEstimate`;
    the true value bounds the Hausdorff distance from above) the integer
    levels are walked down from the finest usable one to the first ``j`` with
    :math:`d(j) > tol`: level ``j + 1`` is the coarsest within ``tol`` (the
    fewest poles).  Between ``j`` and ``j + 1`` the smallest real level within
    ``tol`` is found by :data:`~sketchwb_core.smoothing.SEARCH_BISECTIONS`
    bisections; it has the poles of level ``j + 1`` and is smoother (thesis 4.5).
    """
    t = real_number(tol, "tolerance")
    if t <= 0:
        raise CurveError(f"tolerance must be a finite number > 0, got {tol!r}")
    if level is not None:
        real_number(level, "level")
    pt = _point_result(curve)
    if pt is not None:
        return pt
    _require_closed(curve)
    scale = magnitude_scale(curve.poles)
    dec = _decompose(curve, scale, allow_more_poles)
    if level is not None:
        return _result(dec, _resolve(level, dec, curve)).scaled(scale)
    tu = t / scale
    if dec.refit_deviation > tu:
        raise CurveError(
            f"the curve cannot be refitted onto a periodic level within the tolerance "
            f"(refit deviation {dec.refit_deviation * scale:.3g} > {tol:.3g})"
        )
    mr = dec.multires
    spans = max(n_poles_of_periodic_level(mr.finest), np.unique(dec.source.knots).size - 1)
    dist = GridDistanceEstimate(dec.source, spans)

    def d(L: float) -> float:
        return dist(mr.curve(L).to_clamped())

    best = float(dec.finest)
    top = d(best)
    if top > tu:
        if dec.finest < mr.finest:
            raise CurveError(
                f"even periodic level {dec.finest}, the finest without more poles than the curve's {curve.n_poles} "
                f"({n_poles_of_periodic_level(dec.finest)} poles), deviates {top * scale:.3g} > {tol:.3g}; "
                f"pass allow_more_poles=True to search the finer levels"
            )
        raise CurveError(f"the finest periodic level already deviates {top * scale:.3g} > {tol:.3g}")
    failed = None
    for j in range(dec.finest - 1, -1, -1):
        if d(float(j)) > tu:
            failed = j
            break
        best = float(j)
    if failed is not None:
        best = smoothest_fraction(float(failed), best, lambda L: d(L) <= tu)
    return _result(dec, best).scaled(scale)


def periodic_wanted(curve: BSplineCurve, closed: str = "auto", match=None) -> bool:
    """Whether a smoothing of ``curve`` should be periodic.

    ``closed="auto"``: yes for a closed curve whose seam is smooth
    (:func:`seam_info`), unless an end is matched to a neighbour (``match``
    holds a target: the curve then has ends) or the curve is an exact conic
    (kept exactly as it is; :func:`~sketchwb_core.smoothing.is_exact_conic`);
    ``"open"``: never (the curve is smoothed with ends at its seam).

    Raises
    ------
    CurveError
        For a ``closed`` setting other than those of :data:`CLOSED_MODES`.
    """
    from .smoothing import is_exact_conic

    key = str(closed).strip().lower()
    if key not in CLOSED_MODES:
        raise CurveError(f"closed curves are smoothed 'auto' (periodic where the seam is smooth) or 'open', got {closed!r}")
    if key == "open" or (match is not None and any(t is not None for t in match)):
        return False
    if not isinstance(curve, BSplineCurve) or not seam_info(curve).smooth:
        return False
    return not is_exact_conic(curve)


def smooth_within(
    curve: BSplineCurve,
    tol: float,
    continuity: str = "C0",
    match=None,
    allow_more_poles: bool = False,
    closed: str = "auto",
):
    """The fewest poles within ``tol``: periodic where :func:`periodic_wanted`, else with ends.

    :func:`smooth_closed_to_tolerance` (a :class:`ClosedSmoothResult`, its
    ``continuity`` ``"periodic"``) for a closed curve with a smooth seam,
    otherwise :func:`~sketchwb_core.smoothing.smooth_to_tolerance` with
    ``continuity`` and ``match`` (a :class:`~sketchwb_core.smoothing.SmoothResult`).
    """
    from .smoothing import smooth_to_tolerance

    if periodic_wanted(curve, closed, match):
        return smooth_closed_to_tolerance(curve, tol, allow_more_poles=allow_more_poles)
    return smooth_to_tolerance(curve, tol, continuity, allow_more_poles=allow_more_poles, match=match)
