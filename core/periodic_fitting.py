"""Least-squares fitting of closed point sequences (closed strokes) onto a periodic level.

The ``N`` samples :math:`X_0, \\dots, X_{N-1}` of a closed stroke (a last
sample repeating the first is dropped) get chord-length parameters on the
closed polygon, the wrap segment :math:`X_{N-1} \\to X_0` included,
normalised to :math:`[0, 1)`: :math:`u_0 = 0` and :math:`u_N \\equiv 1` would be
:math:`X_0` again.  The fit is the uniform periodic cubic with
``4 * 2**j`` poles (:class:`~sketchwb_core.periodic.PeriodicCurve`, level ``j``)
minimising :math:`\\sum_k \\lVert f(u_k) - X_k \\rVert^2`; it has no ends, so
no sample is interpolated and nothing marks the seam: the curve is C2 there
as everywhere.  The normal equations are cyclically banded (7 bands plus the
wrapped corners) and solved sparsely: linear in ``N``.

Levels (as :mod:`sketchwb_core.fitting` does for open strokes): level ``j``
needs two samples a pole, ``4 * 2**j <= N / 2``; the default is the largest
``j`` with ``4 * 2**j <= N / 4``.  With a tolerance the coarsest level whose
every sample lies within it (at its parameter) is taken.  Where a span holds
no sample a cyclic second-difference penalty of relative weight
:data:`GAP_PENALTY` fills it smoothly, and the result says so.

References
----------
L. Chieppa, thesis (2009), 4.5 (least-squares fitting onto a level).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from .bspline import CurveError, bounding_diagonal, magnitude_scale, row_norms, scale_back
from .checks import real_number, whole_number
from .fitting import DUPLICATE_REL_TOL, clean_points
from .periodic import BASE_POLES, MAX_PERIODIC_LEVEL, PeriodicCurve, n_poles_of_periodic_level, periodic_design_matrix

__all__ = [
    "ClosedFit",
    "fit_closed",
    "closed_chord_parameters",
    "finest_closed_level",
    "default_closed_level",
    "closed_fit_deviation",
    "points_are_closed",
    "MIN_CLOSED_POINTS",
    "GAP_PENALTY",
    "CLOSED_POINTS_REL_TOL",
]

#: A closed stroke needs this many distinct samples (two a pole of level 0).
MIN_CLOSED_POINTS = 2 * BASE_POLES
#: Relative weight of the cyclic second-difference penalty over empty spans.
GAP_PENALTY = 1e-3
#: :func:`points_are_closed`: the last point is the first within this fraction of the bounding diagonal.
CLOSED_POINTS_REL_TOL = 1e-9


@dataclass(frozen=True)
class ClosedFit:
    """A closed stroke fitted onto a periodic level (:func:`fit_closed`).

    Attributes
    ----------
    curve : PeriodicCurve
        The fit, ``4 * 2**level`` poles, C2 everywhere.
    level : int
        The periodic level.
    params : ndarray
        The samples' parameters in ``[0, 1)``.
    points : ndarray
        The samples fitted (repeats and a closing repeat of the first dropped).
    max_residual : float
        :math:`\\max_k \\lVert f(u_k) - X_k \\rVert` (an upper bound of each sample's distance from the curve).
    rms : float
        Root mean square of the residuals.
    regularised : bool
        Some span held no sample and the gap penalty was applied.
    """

    curve: PeriodicCurve
    level: int
    params: np.ndarray
    points: np.ndarray
    max_residual: float
    rms: float
    regularised: bool


def _drop_closing_repeats(X: np.ndarray) -> np.ndarray:
    s = magnitude_scale(X)
    ext = bounding_diagonal(X / s)
    while X.shape[0] > 1 and np.linalg.norm((X[-1] - X[0]) / s) <= DUPLICATE_REL_TOL * ext:
        X = X[:-1]
    return X


def closed_chord_parameters(X: np.ndarray) -> np.ndarray:
    """Chord-length parameters in ``[0, 1)`` of the closed polygon ``X_0, ..., X_{N-1}, X_0``."""
    X = np.asarray(X, dtype=float)
    d = row_norms(np.diff(np.vstack([X, X[:1]]), axis=0))
    d = d / magnitude_scale(d)
    s = np.concatenate([[0.0], np.cumsum(d)])
    return s[:-1] / s[-1]


def finest_closed_level(n_points: int) -> int:
    """The finest level ``j`` with ``4 * 2**j <= n_points / 2`` (-1 below :data:`MIN_CLOSED_POINTS`)."""
    n = int(n_points)
    if n < MIN_CLOSED_POINTS:
        return -1
    j = 0
    while j < MAX_PERIODIC_LEVEL and 2 * n_poles_of_periodic_level(j + 1) <= n:
        j += 1
    return j


def default_closed_level(n_points: int) -> int:
    """The largest ``j`` with ``4 * 2**j <= n_points / 4`` (about four samples a span), at least 0."""
    j = 0
    while j < MAX_PERIODIC_LEVEL and 4 * n_poles_of_periodic_level(j + 1) <= int(n_points):
        j += 1
    return j


def _cyclic_second_differences(m: int) -> sp.csr_matrix:
    i = np.arange(m)
    rows = np.r_[i, i, i]
    cols = np.r_[i, (i + 1) % m, (i + 2) % m]
    vals = np.r_[np.ones(m), -2.0 * np.ones(m), np.ones(m)]
    return sp.csr_matrix((vals, (rows, cols)), shape=(m, m))


def _solve(X: np.ndarray, u: np.ndarray, j: int) -> tuple[np.ndarray, bool]:
    m = n_poles_of_periodic_level(j)
    B = periodic_design_matrix(u, m).tocsc()
    A = (B.T @ B).tocsc()
    counts = np.bincount(np.minimum((u * m).astype(int), m - 1), minlength=m)
    gap = bool(np.any(counts == 0))
    if gap:
        Dd = _cyclic_second_differences(m)
        lam = GAP_PENALTY * float(A.diagonal().mean()) / 16.0
        A = (A + lam * (Dd.T @ Dd)).tocsc()
    rhs = np.asarray(B.T @ X)
    try:
        Q = splu(A).solve(rhs)
    except RuntimeError as err:
        raise CurveError(f"the closed fit on level {j} is singular ({err}); use a coarser level") from None
    return np.asarray(Q), gap


def fit_closed(points, level: int | None = None, tol: float | None = None) -> ClosedFit:
    """Fit a closed stroke with a periodic cubic (module doc).

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        The samples in drawing order; the closing segment back to the first
        is part of the curve.  Consecutive repeats are dropped, and a last
        sample equal to the first.
    level : int, optional
        The periodic level (``4 * 2**level`` poles), at most
        :func:`finest_closed_level` of the samples.
    tol : float, optional
        Take the coarsest level on which every sample lies within ``tol`` of
        its point of the curve (``max_residual <= tol``).  Give ``level`` or
        ``tol``, not both; with neither, :func:`default_closed_level`.

    Returns
    -------
    ClosedFit

    Raises
    ------
    CurveError
        For invalid points, fewer than :data:`MIN_CLOSED_POINTS` distinct
        samples, a level finer than the samples allow, both ``level`` and
        ``tol``, a tolerance not > 0, and when even the finest level misses it.

    Examples
    --------
    >>> import numpy as np
    >>> a = 2 * np.pi * np.arange(200) / 200
    >>> fit = fit_closed(np.c_[3 * np.cos(a), 2 * np.sin(a)], tol=1e-3)
    >>> fit.level, fit.curve.n_poles, bool(fit.max_residual <= 1e-3)
    (3, 32, True)
    """
    X, _ = clean_points(points)
    X = _drop_closing_repeats(X)
    N = X.shape[0]
    if N < MIN_CLOSED_POINTS:
        raise CurveError(f"a closed stroke needs at least {MIN_CLOSED_POINTS} distinct points, got {N}")
    if level is not None and tol is not None:
        raise CurveError("give a level or a tolerance for the closed fit, not both")
    top = finest_closed_level(N)
    if level is not None:
        lv = whole_number(level, "level", 0)
        if lv > top:
            raise CurveError(
                f"level {lv} ({n_poles_of_periodic_level(min(lv, MAX_PERIODIC_LEVEL))} poles) needs at least "
                f"{2 * n_poles_of_periodic_level(min(lv, MAX_PERIODIC_LEVEL))} samples; these {N} allow level {top} at most"
            )
        levels = [lv]
    elif tol is not None:
        t = real_number(tol, "tolerance")
        if t <= 0:
            raise CurveError(f"tolerance must be a finite number > 0, got {tol!r}")
        levels = list(range(0, top + 1))
    else:
        levels = [min(default_closed_level(N), top)]
    scale = magnitude_scale(X)
    origin = X[0]
    Y = (X - origin) / scale
    u = closed_chord_parameters(X)
    best = None
    for j in levels:
        Q, gap = _solve(Y, u, j)
        res = row_norms(periodic_design_matrix(u, Q.shape[0]) @ Q - Y)
        best = (j, Q, gap, res)
        if tol is None or float(res.max()) * scale <= tol:
            break
    assert best is not None
    j, Q, gap, res = best
    if tol is not None and float(res.max()) * scale > tol:
        raise CurveError(
            f"even the finest closed level {j} these {N} samples allow misses the tolerance "
            f"(largest residual {float(res.max()) * scale:.3g} > {tol:.3g})"
        )
    poles = scale_back(Q, scale, "the closed fit") + origin
    return ClosedFit(
        PeriodicCurve(poles),
        int(j),
        u,
        X,
        float(res.max()) * scale,
        float(np.sqrt(np.mean(res**2))) * scale,
        gap,
    )


def points_are_closed(points, rel_tol: float = CLOSED_POINTS_REL_TOL) -> bool:
    """True when the last of ``points`` repeats the first (within ``rel_tol`` of their bounding diagonal).

    A closed wire's or closed polyline's samples end where they start; pen
    strokes that only come near their start are left to the caller (the
    sketch session has its own closing rule).
    """
    X = np.asarray(points, dtype=float)
    if X.ndim != 2 or X.shape[0] < MIN_CLOSED_POINTS or not np.all(np.isfinite(X)):
        return False
    return bool(np.linalg.norm(X[-1] - X[0]) <= rel_tol * bounding_diagonal(X))


def closed_fit_deviation(fit: ClosedFit) -> float:
    """Certified two-sided distance between ``fit.curve`` and the closed polygon of its samples.

    The polygon (the wrap segment back to the first sample included) is a
    degree-1 B-spline on the samples' parameters; the bound is
    :func:`~sketchwb_core.distance_certified.hausdorff_bound` of it and the
    curve's clamped form (exact, :meth:`~sketchwb_core.periodic.PeriodicCurve.to_clamped`).
    """
    from .bspline import BSplineCurve
    from .distance_certified import hausdorff_bound

    scale = magnitude_scale(fit.points)
    P = np.vstack([fit.points, fit.points[:1]]) / scale
    u = np.r_[fit.params, 1.0]
    polygon = BSplineCurve(1, np.r_[u[0], u, u[-1]], P)
    return float(hausdorff_bound(polygon, fit.curve.to_clamped().scaled(1.0 / scale)).value) * scale
