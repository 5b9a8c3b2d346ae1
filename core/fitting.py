"""Least-squares stroke fitting onto a multiresolution level (thesis 4.5).

The ``N`` pen samples :math:`X_k` get chord-length parameters :math:`u_k \\in
[0, 1]`; the fit is the endpoint-interpolating uniform cubic B-spline with
``2**j + 3`` poles that minimises

.. math::

    \\sum_k \\lVert C(u_k) - X_k \\rVert^2 \\quad\\text{subject to}\\quad
    C(0) = X_0,\\; C(1) = X_{N-1}.

The normal equations :math:`B^T B\\, c = B^T X` are banded (7 bands), so the fit
is linear in ``N`` (banded Cholesky).

Handling of awkward input (documented behaviour)
------------------------------------------------
* NaN or infinite coordinates, fewer than 4 points, all points equal: a
  :class:`~sketchwb_core.bspline.CurveError` naming the problem.
* Consecutive repeated points (a pen resting; closer than
  :data:`DUPLICATE_REL_TOL` of the stroke's extent) are dropped before fitting;
  only distinct points count towards the minimum of 4.
* Default level: the largest ``j`` with ``2**j <= N / 4`` (about four samples a
  span), between 0 and :data:`DEFAULT_MAX_LEVEL`.
* Where the samples leave some poles undetermined (a span with no sample: the
  Schoenberg-Whitney condition fails), a small second-difference penalty of
  relative weight :data:`GAP_PENALTY` fills the gap smoothly, and the result
  says so (``StrokeFit.regularised``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import BSpline

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError, uniform_knots
from .checks import whole_number

__all__ = [
    "StrokeFit",
    "fit_stroke",
    "make_stroke_fit",
    "default_level",
    "clean_points",
    "chord_parameters",
    "DEFAULT_MAX_LEVEL",
    "GAP_PENALTY",
]

#: Finest level chosen by default (2**16 + 3 poles).
DEFAULT_MAX_LEVEL = 16
#: Relative weight of the second-difference penalty used only where spans are empty.
GAP_PENALTY = 1e-6
#: Consecutive points closer than this fraction of the stroke's extent count as repeats.
DUPLICATE_REL_TOL = 1e-12


@dataclass(frozen=True)
class StrokeFit:
    """Result of :func:`fit_stroke`."""

    curve: BSplineCurve
    level: int
    params: np.ndarray
    points: np.ndarray
    rms: float
    max_residual: float
    regularised: bool
    dropped_duplicates: int

    @property
    def residuals(self) -> np.ndarray:
        return np.linalg.norm(self.curve(self.params) - self.points, axis=1)


def clean_points(points) -> tuple[np.ndarray, int]:
    """Validate pen samples and drop consecutive repeats.

    Returns the cleaned ``(N, d)`` array and how many points were dropped.
    """
    try:
        X = np.array(points, dtype=float)
    except (TypeError, ValueError) as err:
        raise CurveError(f"points must be numbers: {err}") from None
    if X.ndim != 2 or X.shape[1] not in (2, 3):
        raise CurveError(f"points must have shape (N, 2) or (N, 3), got {X.shape}")
    if not np.all(np.isfinite(X)):
        bad = int(np.argmax(~np.all(np.isfinite(X), axis=1)))
        raise CurveError(f"point {bad} is not finite (NaN or infinity): {X[bad].tolist()}")
    if X.shape[0] == 0:
        raise CurveError("no points given")
    extent = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0))) if X.shape[0] else 0.0
    step = np.linalg.norm(np.diff(X, axis=0), axis=1)
    keep = np.r_[True, step > DUPLICATE_REL_TOL * extent]
    dropped = int(X.shape[0] - keep.sum())
    X = X[keep]
    if X.shape[0] == 1:
        raise CurveError("all points are equal; a stroke needs at least 4 distinct points")
    if X.shape[0] < 4:
        raise CurveError(f"a stroke needs at least 4 distinct points, got {X.shape[0]}")
    return X, dropped


def chord_parameters(X: np.ndarray) -> np.ndarray:
    """Chord-length parameters on ``[0, 1]``, strictly increasing for distinct points."""
    d = np.linalg.norm(np.diff(X, axis=0), axis=1)
    u = np.concatenate([[0.0], np.cumsum(d)])
    return u / u[-1]


def default_level(n_points: int) -> int:
    """Largest ``j`` with ``2**j <= n_points / 4``, clipped to ``0..DEFAULT_MAX_LEVEL``."""
    if n_points < 8:
        return 0
    return int(min(DEFAULT_MAX_LEVEL, np.floor(np.log2(n_points / 4.0))))


def _schoenberg_whitney(knots: np.ndarray, u: np.ndarray, m: int) -> bool:
    """Greedy check that each free basis function 1..m-2 can be matched to its own
    sample strictly inside its support (then B^T B restricted to them is definite)."""
    lo = knots[1 : m - 1]
    hi = knots[5 : m + 3]
    n = u.size
    # samples 0 and n-1 are the interpolated end points.  Greedy matching:
    # k_i = max(s_i, k_{i-1} + 1) with s_i the first usable sample after lo_i,
    # i.e. k_i - i = running maximum of s_i - i.
    s = np.maximum(np.searchsorted(u, lo, side="right"), 1)
    i = np.arange(m - 2)
    k = np.maximum.accumulate(s - i) + i
    if k[-1] >= n - 1:
        return False
    return bool(np.all(u[k] < hi))


def fit_stroke(points, level: int | None = None) -> StrokeFit:
    """Fit pen samples by the endpoint-interpolating level-``level`` cubic.

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        Pen positions in drawing order (a time column, if any, removed).
    level : int, optional
        Level ``j`` of the fit (``2**j + 3`` poles); by default
        :func:`default_level` of the number of distinct points.

    Returns
    -------
    StrokeFit
        The curve on ``[0, 1]`` with the parameters, residuals and flags.

    Raises
    ------
    CurveError
        For points that are not finite numbers of shape (N, 2) or (N, 3),
        fewer than 4 distinct points, a level that is not a whole number in
        ``0 ..`` :data:`sketchwb_core.filterbank.MAX_LEVEL`.

    Notes
    -----
    With chord-length parameters :math:`u_k` the fit minimises

    .. math::

        \\sum_k \\lVert C(u_k) - X_k \\rVert^2 \\quad\\text{subject to}\\quad
        C(0) = X_0,\\; C(1) = X_{N-1}

    over the cubics with ``2**j`` equal spans (banded normal equations).
    Where a span holds no sample, a small second-difference penalty
    (:data:`GAP_PENALTY`) fills it and ``regularised`` says so.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, np.pi, 200)
    >>> fit = fit_stroke(np.c_[np.cos(t), np.sin(t)])
    >>> fit.level, fit.curve.n_poles, bool(fit.max_residual < 1e-4)
    (5, 35, True)
    >>> fit.curve(0.0).tolist(), fit.regularised     # the end points are interpolated
    ([1.0, 0.0], False)
    """
    X, dropped = clean_points(points)
    N = X.shape[0]
    j = default_level(N) if level is None else whole_number(level, "level", 0, fb.MAX_LEVEL)
    m = fb.n_poles_of_level(j)
    u = chord_parameters(X)
    t = uniform_knots(2**j)
    B = BSpline.design_matrix(u, t, 3).tocsc()
    c = np.zeros((m, X.shape[1]))
    c[0], c[-1] = X[0], X[-1]
    if m > 2:
        Bf = B[:, 1 : m - 1]
        rhs = Bf.T @ (X - B[:, [0]] @ c[[0]] - B[:, [m - 1]] @ c[[m - 1]])
        A = (Bf.T @ Bf).tocsc()
        regularised = not _schoenberg_whitney(t, u, m)
        solved = None
        if not regularised:
            try:
                solved = fb.BandedSPD(A).solve(np.asarray(rhs))
            except np.linalg.LinAlgError:  # numerically singular after all
                regularised = True
        if regularised:
            D2 = sp.diags([1.0, -2.0, 1.0], [0, 1, 2], shape=(m - 2, m)).tocsc()
            scale = GAP_PENALTY * max(A.diagonal().mean(), 1e-300)
            R = (D2.T @ D2).tocsc()
            A = A + scale * R[1 : m - 1][:, 1 : m - 1]
            rhs = rhs - scale * (R[1 : m - 1][:, [0, m - 1]] @ c[[0, m - 1]])
            solved = fb.BandedSPD(A).solve(np.asarray(rhs))
        c[1 : m - 1] = solved
    else:  # pragma: no cover - m >= 4 always
        regularised = False
    curve = BSplineCurve.construct_fast(3, t, c)
    res = np.linalg.norm(curve(u) - X, axis=1)
    return StrokeFit(
        curve=curve,
        level=j,
        params=u,
        points=X,
        rms=float(np.sqrt(np.mean(res**2))),
        max_residual=float(res.max()),
        regularised=bool(regularised),
        dropped_duplicates=dropped,
    )


def make_stroke_fit(points, level: int | None = None) -> BSplineCurve:
    """The curve of :func:`fit_stroke`."""
    return fit_stroke(points, level).curve
