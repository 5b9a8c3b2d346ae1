"""Smoothing operations on any curve, and the preliminary tremor filter.

:func:`smooth` takes any B-spline curve: one that is already cubic on uniform
knots with ``2**n + 3`` poles goes straight into the filter bank; any other is
first fitted onto such a curve by :func:`to_uniform_level` (an L2 projection
that keeps the end points and end tangents exactly), and the deviation of that
refit is reported with the result.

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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.interpolate import BSpline

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError, uniform_knots
from .deviation import hausdorff_deviation, parametric_deviation
from .fitting import StrokeFit
from .multires import (
    CONTINUITY_ORDER,
    Multiresolution,
    check_uniform_level,
    constrain_ends,
    parse_continuity,
)

__all__ = [
    "SmoothResult",
    "smooth",
    "to_uniform_level",
    "tremor_filter",
    "default_tremor_strength",
    "MAX_DEFAULT_STRENGTH",
    "REFIT_REL_TOL",
]

#: The default tremor filter never goes more than this many levels below the fit.
MAX_DEFAULT_STRENGTH = 1.5
#: Refit of a non-uniform curve: finer levels are tried until the parametric
#: deviation is below this fraction of the bounding-box diagonal.
REFIT_REL_TOL = 1e-6
#: At most this many levels above the first guess are tried by the refit.
REFIT_EXTRA_LEVELS = 9


@dataclass(frozen=True)
class SmoothResult:
    """Result of :func:`smooth`."""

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


def _diag(c: BSplineCurve) -> float:
    P = c.poles
    return float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))


def _project(curve: BSplineCurve, n: int) -> np.ndarray:
    """L2 projection of ``curve`` (normalised to [0, 1]) on level ``n``, keeping
    the end points and end first derivatives (C1)."""
    crv = curve.reparametrized(0.0, 1.0)
    br = np.union1d(np.unique(crv.knots), np.linspace(0.0, 1.0, 2**n + 1))
    order = (crv.degree + 3) // 2 + 1 if not crv.is_rational else 8
    g, w = leggauss(order)
    a, b = br[:-1, None], br[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * g).ravel()
    wx = ((b - a) / 2 * w).ravel()
    B = BSpline.design_matrix(x, uniform_knots(2**n), 3).tocsc()
    rhs = B.T @ (wx[:, None] * crv(x))
    C = fb.coarse_gram_factor(n).solve(np.asarray(rhs))
    left = np.array([crv(0.0), crv(0.0, 1)])
    right = np.array([crv(1.0), crv(1.0, 1)])
    return constrain_ends(C, n, 1, left, right)


def to_uniform_level(
    curve: BSplineCurve, level: int | None = None, rel_tol: float = REFIT_REL_TOL
) -> tuple[BSplineCurve, float]:
    """Fit ``curve`` onto a uniform cubic with ``2**n + 3`` poles.

    A curve that already is one is returned unchanged with deviation 0.
    Otherwise the L2 projection keeping end points and tangents is taken on
    level ``level``, or, by default, on the first level from
    ``ceil(log2(poles))`` up whose parametric deviation is at most ``rel_tol``
    times the bounding-box diagonal (at most :data:`REFIT_EXTRA_LEVELS` more).

    Returns
    -------
    (curve, deviation)
        The level curve on the original domain and its parametric deviation.
    """
    if curve.degree == 3 and not curve.is_rational:
        try:
            n = check_uniform_level(curve)
            if level is None or level == n:
                return curve.require_polynomial("smoothing"), 0.0
        except CurveError:
            pass
    dom = curve.domain
    if level is not None:
        levels = [int(level)]
    else:
        first = max(2, math.ceil(math.log2(max(curve.n_poles, 4))))
        levels = list(range(first, min(fb.MAX_LEVEL, first + REFIT_EXTRA_LEVELS) + 1))
    tol = rel_tol * max(_diag(curve), 1e-300)
    best = None
    for n in levels:
        poles = _project(curve, n)
        fit = BSplineCurve.construct_fast(3, uniform_knots(2**n, 3, *dom), poles)
        dev = parametric_deviation(fit, curve)
        best = (fit, dev)
        if dev <= tol:
            break
    assert best is not None
    return best


def smooth(curve: BSplineCurve, level: float, continuity: str = "none") -> SmoothResult:
    """Smooth ``curve`` at the real ``level`` with the given end continuity.

    Parameters
    ----------
    curve : BSplineCurve
        Any curve; non-uniform or non-cubic ones are refitted first
        (:func:`to_uniform_level`).
    level : float
        Real level ``L`` in ``[0, n]`` (``n`` the finest level); the result lies
        on the knots of level ``ceil(L)``.
    continuity : {"none", "C0", "C1", "C2"}
        What the result keeps of the input at both ends (thesis 4.7).

    Returns
    -------
    SmoothResult
        The curve, and its Hausdorff deviation from the input.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (fractional levels) and 4.7 (constraints).
    """
    cont = parse_continuity(continuity)
    fine, refit_dev = to_uniform_level(curve)
    mr = Multiresolution.from_curve(fine)
    try:
        L = float(level)
    except (TypeError, ValueError):
        raise CurveError(f"level must be a number, got {level!r}") from None
    out = mr.curve(L, cont)
    return SmoothResult(
        curve=out,
        level=L,
        continuity=cont,
        finest_level=mr.finest,
        refit_deviation=refit_dev,
        deviation=hausdorff_deviation(out, curve),
    )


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
    """Preliminary filter of a fitted stroke (thesis 4.5).

    Returns ``(curve, level)``: the stroke at the fractional level
    ``n - strength`` (``n`` the fit's level), ends kept (``C0``) by default.
    ``strength`` defaults to :func:`default_tremor_strength`.
    """
    mr = Multiresolution.from_curve(fit.curve)
    s = default_tremor_strength(fit, mr) if strength is None else float(strength)
    if not (math.isfinite(s) and 0.0 <= s <= mr.finest):
        raise CurveError(f"filter strength must be between 0 and {mr.finest} levels, got {strength!r}")
    L = mr.finest - s
    cont = parse_continuity(continuity)
    # C1/C2 need enough poles on the coarse level; fall back to C0 near level 0.
    if CONTINUITY_ORDER[cont] >= 1 and L < 2:
        cont = "C0"
    return mr.curve(L, cont), L
