"""Smoothing of any curve: at a level, to a tolerance, and the preliminary tremor filter.

:func:`smooth` takes any B-spline curve: one that is already cubic on uniform
knots with ``2**n + 3`` poles goes straight into the filter bank; any other is
first fitted onto such a curve by :func:`~sketchwb_core.multires.to_uniform_level`
(an L2 projection that keeps the end points and end tangents exactly), and the
deviation of that refit is reported with the result.

Levels
------
``n`` is the *finest* level of the (refitted) curve.  A real level ``L`` in
``[0, n]`` gives :math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` on the knots of
level :math:`\\lceil L \\rceil` (thesis 4.5).  Since ``n`` depends on the
curve, a *negative* level counts down from it: ``-1.5`` is ``n - 1.5``
(:func:`resolve_level`, clipped at 0).  :func:`smooth_to_tolerance` finds the
smoothest level whose curve stays within a distance of the input.

Tremor filter
-------------
The tremor filter (thesis 4.5) smooths a fitted stroke at a fractional level.
Its default strength follows a discrepancy principle: the fit at ``m`` poles
through ``N`` samples still carries noise of RMS about
:math:`\\hat\\sigma \\sqrt{m / N}`, where :math:`\\hat\\sigma^2 = \\mathrm{RSS}/(N - m)`
is the residual variance of the fit; the filter takes the finest real level
whose L2 distance from the fit equals that amount (never more than
:data:`MAX_DEFAULT_STRENGTH` levels below the fit).  The distance is exact: the
details of different levels are L2-orthogonal, so
:math:`\\lVert f^n - f^{j+t}\\rVert^2 = \\sum_{i > j} e_i + (1 - t)^2 e_j` with
:math:`e_i = \\lVert f^{i+1} - f^i\\rVert^2`.

References
----------
L. Chieppa, thesis (2009), 4.5 (levels, fractional levels, tremor filter) and
4.7 (end constraints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError
from .checks import real_number
from .distance_estimate import GridDistanceEstimate, estimate_hausdorff_distance
from .fitting import StrokeFit
from .multires import (
    CONTINUITY_ORDER,
    Multiresolution,
    RefitDecomposition,
    parse_continuity,
    to_uniform_level,
)

__all__ = [
    "SmoothResult",
    "smooth",
    "smooth_to_tolerance",
    "resolve_level",
    "to_uniform_level",
    "tremor_filter",
    "default_tremor_strength",
    "level_energies",
    "MAX_DEFAULT_STRENGTH",
    "SEARCH_BISECTIONS",
]

#: The default tremor filter never goes more than this many levels below the fit.
MAX_DEFAULT_STRENGTH = 1.5
#: Bisection steps on the fractional part in :func:`smooth_to_tolerance`
#: (the level is found to ``2**-6`` of a level).
SEARCH_BISECTIONS = 6


@dataclass(frozen=True)
class SmoothResult:
    """Result of :func:`smooth` and :func:`smooth_to_tolerance`.

    Attributes
    ----------
    curve : BSplineCurve
        The smoothed curve, a uniform cubic on the input's domain.
    level : float
        The real level taken (negative levels resolved, see :func:`resolve_level`).
    continuity : str
        The end conditions kept (``"none"``, ``"C0"``, ``"C1"``, ``"C2"``).
    finest_level : int
        The finest level ``n`` of the input (of its refit).
    refit_deviation : float
        Parametric deviation of the refit onto a uniform level (0 when none was needed).
    deviation : float
        Two-sided geometric (Hausdorff) distance between ``curve`` and the input,
        a dense-sample estimate
        (:func:`~sketchwb_core.distance_estimate.estimate_hausdorff_distance`).
    """

    curve: BSplineCurve
    level: float
    continuity: str
    finest_level: int
    refit_deviation: float
    deviation: float

    def summary(self, source: BSplineCurve) -> dict:
        return {
            "poles_in": source.n_poles,
            "poles_out": self.curve.n_poles,
            "level": self.level,
            "finest_level": self.finest_level,
            "continuity": self.continuity,
            "refit_deviation": self.refit_deviation,
            "max_deviation": self.deviation,
        }


def resolve_level(level: float, finest: int) -> float:
    """The real level meant by ``level`` for a curve whose finest level is ``finest``.

    Parameters
    ----------
    level : float
        ``level >= 0`` is absolute and must not exceed ``finest``; ``level < 0``
        counts down from ``finest`` (clipped at 0).
    finest : int
        The curve's finest level ``n``.

    Returns
    -------
    float
        A level in ``[0, finest]``.

    Raises
    ------
    CurveError
        For what is not a finite number, and for a level finer than ``finest``.

    Notes
    -----
    The thesis's levels (4.5) run from 0 (one cubic Bezier) to the curve's
    finest level ``n``; which ``n`` a CAD edge has depends on its knots, so
    counting down from it is how "a little smoother" is said for any curve.

    Examples
    --------
    >>> resolve_level(-1.5, 6), resolve_level(2, 6), resolve_level(-10, 6)
    (4.5, 2.0, 0.0)
    """
    L = real_number(level, "level")
    if L < 0:
        return max(0.0, finest + L)
    if L > finest:
        raise CurveError(
            f"level must be a finite number in [0, {finest}] or negative (counted down from the finest level), "
            f"got {level!r}: it is finer than the curve's finest level {finest}"
        )
    return L


def _result(dec: RefitDecomposition, source: BSplineCurve, L: float, cont: str) -> SmoothResult:
    mr = dec.multires
    out = mr.curve(L, cont)
    return SmoothResult(
        curve=out,
        level=float(L),
        continuity=cont,
        finest_level=mr.finest,
        refit_deviation=dec.refit_deviation,
        deviation=estimate_hausdorff_distance(out, source),
    )


def smooth(curve: BSplineCurve, level: float, continuity: str = "none") -> SmoothResult:
    """Smooth ``curve`` at the real ``level`` with the given end continuity.

    Parameters
    ----------
    curve : BSplineCurve
        Any curve; non-uniform or non-cubic ones are refitted first
        (:func:`~sketchwb_core.multires.to_uniform_level`).
    level : float
        Real level ``L`` in ``[0, n]`` (``n`` the finest level); the result lies
        on the knots of level ``ceil(L)``.  A negative level counts down from
        ``n`` (:func:`resolve_level`).
    continuity : {"none", "C0", "C1", "C2"}
        What the result keeps of the input at both ends (thesis 4.7): nothing,
        the end points, also the end first derivatives, also the second ones.

    Returns
    -------
    SmoothResult
        The curve, the level taken, the refit's deviation and the Hausdorff
        distance of the result from the input.

    Raises
    ------
    CurveError
        For a level that is not a number or finer than ``n``, an unknown
        continuity, or a continuity the level has too few poles for (C2 needs
        level 2).

    Notes
    -----
    .. math::

        f^{j+t} = (1 - t)\\, P^{j+1} c^j + t\\, c^{j+1}, \\qquad L = j + t,

    with :math:`c^j` the L2-best level-:math:`j` poles meeting the end
    conditions (:class:`~sketchwb_core.multires.Multiresolution`).

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (fractional levels) and 4.7 (constraints).

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve, uniform_knots
    >>> x = np.linspace(0.0, 6.0, 35)
    >>> wavy = BSplineCurve(3, uniform_knots(32), np.c_[x, np.sin(x) + 0.05 * np.cos(40 * x)])
    >>> res = smooth(wavy, -1.5, "C1")     # 1.5 levels below the finest, 5
    >>> res.level, res.curve.n_poles, res.refit_deviation
    (3.5, 19, 0.0)
    >>> bool(np.allclose(res.curve(0.0), wavy(0.0)) and res.deviation < 0.1)
    True
    """
    cont = parse_continuity(continuity)
    dec = Multiresolution.of_curve(curve)
    return _result(dec, curve, resolve_level(level, dec.multires.finest), cont)


def _lowest_level(continuity: str) -> int:
    """Coarsest level on which the end conditions fit (C2 fixes 3 poles an end: level 2)."""
    return 2 if CONTINUITY_ORDER[continuity] >= 2 else 0


def smooth_to_tolerance(
    curve: BSplineCurve, tol: float, continuity: str = "C1", level: float | None = None
) -> SmoothResult:
    """The smoothest level whose curve stays within ``tol`` of ``curve``.

    Parameters
    ----------
    curve : BSplineCurve
        Any curve (refitted first, as in :func:`smooth`).
    tol : float
        The largest distance, > 0, each point of the curve may move.
    continuity : {"C0", "C1", "C2"}
        What the ends keep (thesis 4.7); the end points are always kept.
    level : float, optional
        Take this level (see :func:`resolve_level`) instead of searching; the
        caller checks the deviation.

    Returns
    -------
    SmoothResult
        As :func:`smooth`; ``deviation`` is the Hausdorff distance from ``curve``.

    Raises
    ------
    CurveError
        For a tolerance that is not a number > 0, continuity ``"none"``, and
        when even the refit (the finest level) is farther than ``tol``.

    Notes
    -----
    The integer levels are walked down from the finest, with
    :math:`d(L) = \\max_u \\lVert f^L(u) - C(u)\\rVert` (the parametric
    distance on a dense grid, :class:`~sketchwb_core.distance_estimate.GridDistanceEstimate`:
    an upper bound of the Hausdorff distance, and how far each point of the
    curve moves), to the first ``j`` with :math:`d(j) > tol`; between ``j``
    and ``j + 1`` the fractional level is found by :data:`SEARCH_BISECTIONS`
    bisection steps (:math:`d` is continuous in the level; the walk stops at
    the first failure, so a non-monotone :math:`d` can only make the result
    less smooth, never take it outside ``tol``).

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (fractional levels) and 4.7 (constraints).

    Examples
    --------
    A quarter circle (rational, so refitted first) within 0.001:

    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> w = np.sqrt(0.5)
    >>> arc = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, w, 1])
    >>> res = smooth_to_tolerance(arc, 1e-3, "C1")
    >>> res.finest_level, bool(res.level < res.finest_level and res.deviation <= 1e-3)
    (4, True)
    """
    t = real_number(tol, "tolerance")
    if t <= 0:
        raise CurveError(f"tolerance must be a finite number > 0, got {tol!r}")
    cont = parse_continuity(continuity)
    if cont == "none":
        raise CurveError("smoothing to a tolerance keeps the end points: use continuity C0, C1 or C2")
    dec = Multiresolution.of_curve(curve)
    mr = dec.multires
    if level is not None:
        return _result(dec, curve, resolve_level(level, mr.finest), cont)
    if dec.refit_deviation > t:
        raise CurveError(
            f"the curve cannot be refitted onto a uniform level within the tolerance "
            f"(refit deviation {dec.refit_deviation:.3g} > {t:.3g})"
        )
    dist = GridDistanceEstimate(curve, max(2**mr.finest, np.unique(curve.knots).size - 1))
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
    return _result(dec, curve, best, cont)


def level_energies(mr: Multiresolution) -> np.ndarray:
    """``e[j] = ||f^{j+1} - f^j||^2`` (L2 on [0, 1]) for ``j = lowest .. finest-1``."""
    e = []
    for j in range(mr.lowest, mr.finest):
        Q = fb.wavelet_matrix(j + 1)
        d = Q @ mr.details[j]
        e.append(float(np.sum(d * (fb.gram_matrix(j + 1) @ d))))
    return np.array(e)


def default_tremor_strength(fit: StrokeFit, mr: Multiresolution | None = None) -> float:
    """Default filter strength (levels below the fit) from the discrepancy principle."""
    mr = mr or Multiresolution.from_curve(fit.curve)
    N, m = fit.points.shape[0], fit.curve.n_poles
    if N <= m:
        return 0.0
    rss = float(np.sum(fit.residuals**2))
    target2 = rss / (N - m) * (m / N)
    e = level_energies(mr)  # e[i] for level lowest + i
    n = mr.finest
    tail = 0.0  # ||f^n - f^{j+1}||^2
    for j in range(n - 1, mr.lowest - 1, -1):
        ej = e[j - mr.lowest]
        if tail + ej >= target2:
            t = 1.0 - math.sqrt(max(target2 - tail, 0.0) / ej) if ej > 0 else 1.0
            return float(min(MAX_DEFAULT_STRENGTH, n - (j + t)))
        tail += ej
    return float(min(MAX_DEFAULT_STRENGTH, n - mr.lowest))


def tremor_filter(
    fit: StrokeFit, strength: float | None = None, continuity: str = "C0"
) -> tuple[BSplineCurve, float]:
    """Preliminary filter of a fitted stroke: the stroke a little below its fit level.

    Parameters
    ----------
    fit : StrokeFit
        A stroke fitted by :func:`sketchwb_core.fitting.fit_stroke`, on level ``n``.
    strength : float, optional
        Levels below the fit, in ``[0, n]``; by default
        :func:`default_tremor_strength` (the discrepancy principle of the
        module doc, at most :data:`MAX_DEFAULT_STRENGTH`).
    continuity : {"none", "C0", "C1", "C2"}
        End conditions (thesis 4.7); C1 and C2 fall back to C0 below level 2.

    Returns
    -------
    (BSplineCurve, float)
        The stroke at the fractional level ``L = n - strength`` and ``L``.

    Raises
    ------
    CurveError
        For a strength that is not a finite number in ``[0, n]``.

    Notes
    -----
    The fit's poles through the pen samples still carry the hand's tremor; the
    thesis removes it before segmenting by taking the stroke at a fractional
    level just below the fit's, :math:`f^{n - s}` with the end points kept.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (the preliminary filter at a fractional level).

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.fitting import fit_stroke
    >>> s = np.linspace(0.0, 1.0, 400)
    >>> pen = np.c_[3 * s, np.sin(2 * np.pi * s)] + np.random.default_rng(0).normal(0, 0.01, (400, 2))
    >>> fit = fit_stroke(pen)
    >>> curve, level = tremor_filter(fit)
    >>> fit.level, bool(fit.level - 1.5 <= level < fit.level), bool(np.allclose(curve(0.0), fit.curve(0.0)))
    (6, True, True)
    """
    mr = Multiresolution.from_curve(fit.curve)
    if strength is None:
        s = default_tremor_strength(fit, mr)
    else:
        s = real_number(strength, "filter strength", 0.0, mr.finest)
    L = mr.finest - s
    cont = parse_continuity(continuity)
    # C1/C2 need enough poles on the coarse level; fall back to C0 near level 0.
    if CONTINUITY_ORDER[cont] >= 1 and L < 2:
        cont = "C0"
    return mr.curve(L, cont), L
