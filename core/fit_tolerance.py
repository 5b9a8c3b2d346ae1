"""Stroke fitting to a tolerance: the fewest poles whose fit stays within a distance (thesis 4.5).

:func:`fit_to_tolerance` walks the levels ``j = 0, 1, ...`` of
:func:`sketchwb_core.fitting.fit_stroke` (``2**j + p`` poles, degree ``p``) up
to the finest well-posed one and returns the first fit whose *two-sided*
deviation from the samples is at most the tolerance:

.. math::

    d_H(C, \\Pi) = \\max\\Big(\\sup_u \\min_{x \\in \\Pi} \\lVert C(u) - x \\rVert,\\;
    \\sup_{x \\in \\Pi} \\min_u \\lVert C(u) - x \\rVert\\Big),

with :math:`\\Pi` the polyline through the samples in drawing order (so every
sample lies within the tolerance of the curve, and every point of the curve
within it of the stroke: a fit that swings out between samples is refused).
The value is certified from above by
:func:`sketchwb_core.distance_certified.hausdorff_bound` (Bezier hulls of the
polyline, a degree-1 B-spline on the chord parameters, and of the fit).  The
walk goes up from the coarsest level, so the level before the one returned
was tried and deviates more: within this family (uniform knots, this degree,
least squares) no fit with fewer poles is within the tolerance.  The
deviation is not always monotone in the level (one more span can move the
fit away from a corner), which is why the walk tests every level from 0
instead of bisecting.

Default tolerance
-----------------
:func:`default_tolerance` is :data:`DEFAULT_TOLERANCE_FRACTION` (3 %) of the
samples' bounding diagonal.  Measured on 150 strokes of the $1 gesture set
(pixel coordinates, 30 to 150 samples, sharp corners that a smooth fit
rounds): the default level of :func:`~sketchwb_core.fitting.default_level`
(about four samples a span) deviates 1.1 to 3.2 % of the diagonal (10th to
90th percentile, median 1.9 %); at 3 % every stroke has a level within the
tolerance, and the fit has no more poles than the default level on 86 % of
them (fewer on 29 %).  At 2 % one stroke in 25 has no level within it; at
5 % the corners visibly round off.

References
----------
L. Chieppa, thesis (2009), 4.5 (fitting a stroke onto a level).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bspline import BSplineCurve, CurveError, bounding_diagonal, magnitude_scale
from .checks import real_number
from .distance_certified import hausdorff_bound, project_points
from .fitting import StrokeFit, checked_degree, clean_points, finest_well_posed_level, fit_stroke, n_fit_poles

__all__ = [
    "ToleranceFit",
    "fit_to_tolerance",
    "fit_deviation",
    "default_tolerance",
    "checked_tolerance",
    "sample_polyline",
    "DEFAULT_TOLERANCE_FRACTION",
]

#: Default tolerance of the tolerance modes: this fraction of the bounding diagonal.
DEFAULT_TOLERANCE_FRACTION = 0.03


@dataclass(frozen=True)
class ToleranceFit:
    """Result of :func:`fit_to_tolerance`.

    Attributes
    ----------
    fit : StrokeFit
        The fit taken (its ``level``, ``curve``, residuals).
    tolerance : float
        The tolerance asked for.
    deviation : float
        Certified upper bound of the two-sided distance of the fit from the
        samples' polyline (module doc), at most ``tolerance``.
    point_deviation : float
        Largest distance of a sample from the curve (foot points by Newton's
        method from dense seeds: each distance is attained, so an upper bound).
    coarser_deviation : float or None
        The same bound as ``deviation`` for the level below (more than
        ``tolerance``); None when the fit is on level 0.
    deviations : tuple of float
        ``deviation`` of every level tried, from level 0.
    """

    fit: StrokeFit
    tolerance: float
    deviation: float
    point_deviation: float
    coarser_deviation: float | None
    deviations: tuple

    @property
    def curve(self) -> BSplineCurve:
        return self.fit.curve

    @property
    def level(self) -> int:
        return self.fit.level

    @property
    def n_poles(self) -> int:
        return self.fit.curve.n_poles

    @property
    def degree(self) -> int:
        return self.fit.curve.degree


def default_tolerance(points) -> float:
    """:data:`DEFAULT_TOLERANCE_FRACTION` of the bounding diagonal of ``points`` (an ``(N, d)`` array).

    Examples
    --------
    >>> default_tolerance([[0, 0], [30, 40]])
    1.5
    """
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[0] == 0 or not np.all(np.isfinite(P)):
        raise CurveError("a default tolerance needs finite points of shape (N, d)")
    d = float(bounding_diagonal(P))
    if not d > 0.0:
        raise CurveError("all points are equal: no default tolerance")
    return DEFAULT_TOLERANCE_FRACTION * d


def checked_tolerance(tol) -> float:
    """``tol`` as a finite float > 0 (else a :class:`~sketchwb_core.bspline.CurveError`)."""
    t = real_number(tol, "tolerance")
    if not t > 0.0:
        raise CurveError(f"tolerance must be a finite number > 0, got {tol!r}")
    return t


def sample_polyline(points: np.ndarray, params: np.ndarray) -> BSplineCurve:
    """The polyline through ``points`` as a degree-1 B-spline with break points ``params``."""
    u = np.asarray(params, dtype=float)
    return BSplineCurve(1, np.r_[u[0], u, u[-1]], np.asarray(points, dtype=float))


def fit_deviation(fit: StrokeFit, curve: BSplineCurve | None = None) -> tuple[float, float]:
    """``(two-sided bound, point bound)`` of ``curve`` (default: the fit's own) from the fit's samples.

    The two-sided bound is the certified Hausdorff distance from the samples'
    polyline (module doc), the point bound the largest distance of a sample
    from the curve (attained foot points; :class:`ToleranceFit`).
    """
    c = fit.curve if curve is None else curve
    scale = magnitude_scale(fit.points)
    P = fit.points / scale
    unit = c.scaled(1.0 / scale)
    two_sided = hausdorff_bound(sample_polyline(P, fit.params), unit).value
    _v, d = project_points(P, unit, seeds=fit.params)
    point = float(np.max(d))
    if curve is None:
        point = min(point, fit.max_residual / scale)
    return float(two_sided) * scale, point * scale


def fit_to_tolerance(points, tol: float, degree: int = 3, max_level: int | None = None) -> ToleranceFit:
    """The fit with the fewest poles whose two-sided deviation from the samples is at most ``tol``.

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        Pen positions in drawing order, as :func:`~sketchwb_core.fitting.fit_stroke` takes them.
    tol : float
        The largest distance, > 0, between the fit and the samples' polyline
        (both ways), in the points' units.
    degree : int
        Degree of the fit, 3 (default) to 7.
    max_level : int, optional
        Search no finer than this level (default: the finest well-posed one).

    Returns
    -------
    ToleranceFit
        The fit, its certified deviation and that of the level below.

    Raises
    ------
    CurveError
        For bad points or degree (as :func:`~sketchwb_core.fitting.fit_stroke`),
        a tolerance that is not a number > 0, and when no level up to the
        finest searched is within ``tol`` (the message names the best level
        and its deviation).

    Notes
    -----
    Levels ``0, 1, ...`` are fitted in turn, each certified by
    :func:`fit_deviation`; the first within ``tol`` is returned (module doc).

    References
    ----------
    L. Chieppa, thesis (2009), 4.5.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, np.pi, 200)
    >>> res = fit_to_tolerance(np.c_[np.cos(t), np.sin(t)], 1e-3)
    >>> res.level, res.n_poles, bool(res.deviation <= 1e-3 < res.coarser_deviation)
    (2, 7, True)
    >>> fit_to_tolerance(np.c_[np.cos(t), np.sin(t)], 1e-3, degree=5).n_poles
    6
    """
    t = checked_tolerance(tol)
    p = checked_degree(degree)
    X, _dropped = clean_points(points)
    top = finest_well_posed_level(X.shape[0], p)
    if max_level is not None:
        top = min(top, int(max_level))
    if top < 0:
        raise CurveError(f"a degree-{p} fit needs at least {p + 1} distinct points, got {X.shape[0]}")
    devs: list[float] = []
    best = None
    for j in range(top + 1):
        fit = fit_stroke(points, j, p)
        dev, point = fit_deviation(fit)
        devs.append(dev)
        if best is None or dev < best[1]:
            best = (j, dev)
        if dev <= t:
            return ToleranceFit(fit, t, dev, point, devs[-2] if j > 0 else None, tuple(devs))
    j, dev = best
    raise CurveError(
        f"no fit of degree {p} up to level {top} ({n_fit_poles(top, p)} poles, the finest well-posed for "
        f"{X.shape[0]} distinct points) is within {t:.4g}; the best is level {j} ({n_fit_poles(j, p)} poles) "
        f"at {dev:.4g}"
    )
