"""Least-squares stroke fitting onto a multiresolution level (thesis 4.5).

The ``N`` pen samples :math:`X_k` get chord-length parameters :math:`u_k \\in
[0, 1]`; the fit is the endpoint-interpolating uniform cubic B-spline with
``2**j + 3`` poles (or, with ``degree=p``, the uniform degree-``p`` B-spline
with ``2**j + p`` poles on the same ``2**j`` spans) that minimises

.. math::

    \\sum_k \\lVert C(u_k) - X_k \\rVert^2 \\quad\\text{subject to}\\quad
    C(0) = X_0,\\; C(1) = X_{N-1}.

The normal equations :math:`B^T B\\, c = B^T X` are banded (``2 p + 1`` bands), so
the fit is linear in ``N`` (banded Cholesky).  Only the cubic (the default)
belongs to the filter bank of thesis 4.3-4.5 (smoothing, the tremor filter);
degrees 4 to 7 are plain least-squares fits on the same uniform knots.

Handling of awkward input (documented behaviour)
------------------------------------------------
* NaN or infinite coordinates, fewer than 4 points, all points equal: a
  :class:`~sketchwb_core.bspline.CurveError` naming the problem.
* Consecutive repeated points (a pen resting; closer than
  :data:`DUPLICATE_REL_TOL` of the stroke's extent) are dropped before fitting;
  only distinct points count towards the minimum of 4.
* Any magnitude: the samples are divided by a power of two
  (:func:`~sketchwb_core.bspline.magnitude_scale`) before anything is squared,
  so strokes at ``1e200`` or ``1e-200`` fit as they do at 1 (exactly scaled).
* Levels (well-posedness): level ``j`` is taken only when the ``N`` distinct
  samples leave the least-squares problem well posed,
  ``2**j + p <= N`` and ``2 * 2**j <= N`` (:func:`finest_well_posed_level`).
  A unique solution needs at least as many distinct parameters as poles; with
  as many, the fit interpolates the samples and, between them, is free to
  swing far outside the stroke; two samples a span on average keep the
  problem overdetermined, so the fit averages the samples.  A finer level is
  refused, naming the finest well-posed one.
* Default level: the largest ``j`` with ``2**j <= N / 4`` (about four samples a
  span), between 0 and :data:`DEFAULT_MAX_LEVEL`.
* Memory: a fit that would need more than :data:`MEMORY_BUDGET` bytes
  (:func:`memory_estimate`) is refused before any work, with the estimate.
* Where the samples leave some poles undetermined or nearly so (a span with no
  sample, the Schoenberg-Whitney condition failing, or a solution whose poles
  leave the samples' box by more than :data:`SWING_LIMIT` diagonals), a
  second-difference penalty of relative weight :data:`GAP_PENALTY` fills the
  gap smoothly (straight data stay exactly straight: lines are not
  penalised), made stronger (:data:`SWING_PENALTY_FACTOR`) while the poles
  still swing out, and the result says so (``StrokeFit.regularised``).
  Without it, samples on both sides of an empty span determine its poles only
  through the tails of their basis functions, and the fit swings there (by
  hundreds of times the stroke's size on clustered samples; a pen reversal
  within a thousandth of a 4-sample stroke swung 295 times its size).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import BSpline

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError, magnitude_scale, row_norms, scale_back, uniform_knots
from .checks import whole_number

__all__ = [
    "StrokeFit",
    "fit_stroke",
    "make_stroke_fit",
    "default_level",
    "finest_well_posed_level",
    "memory_estimate",
    "clean_points",
    "distinct_steps",
    "chord_parameters",
    "checked_degree",
    "n_fit_poles",
    "DEFAULT_MAX_LEVEL",
    "DEGREES",
    "GAP_PENALTY",
    "SWING_LIMIT",
    "SWING_PENALTY_FACTOR",
    "PENALTY_STEPS",
    "MEMORY_BUDGET",
]

#: Finest level chosen by default (2**16 + 3 poles).
DEFAULT_MAX_LEVEL = 16
#: Degrees a fit can take (3: the cubic of the filter bank, the default).
DEGREES = (3, 4, 5, 6, 7)
#: Relative weight of the second-difference penalty used only where spans are
#: empty (against the mean diagonal of the normal equations): small enough to
#: leave well-sampled spans alone (straight runs are not penalised at all),
#: large enough to hold poles that only the tail of their basis function
#: touches, which the samples alone would let swing.
GAP_PENALTY = 1e-3
#: A fit whose poles leave the samples' bounding box by more than this many
#: diagonals swings between the samples (clustered parameters make a well-posed
#: problem ill-conditioned): it is solved again with the penalty ...
SWING_LIMIT = 1.0
#: ... made this many times stronger at each of :data:`PENALTY_STEPS` tries,
#: until the poles stay within the limit.
SWING_PENALTY_FACTOR = 100.0
PENALTY_STEPS = 4
#: The largest memory, in bytes, a fit may take (2 GiB); see :func:`memory_estimate`.
MEMORY_BUDGET = 2 * 2**30
#: Bytes a fit takes per sample and per pole (measured peak, numpy 2 / scipy 1.17:
#: about 171 and 220; rounded up).
_BYTES_PER_SAMPLE = 256
_BYTES_PER_POLE = 256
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
        """Distance of each sample from its curve point."""
        return row_norms(self.curve(self.params) - self.points)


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
    keep = np.r_[True, distinct_steps(X)]
    dropped = int(X.shape[0] - keep.sum())
    X = X[keep]
    if X.shape[0] == 1:
        raise CurveError("all points are equal; a stroke needs at least 4 distinct points")
    if X.shape[0] < 4:
        raise CurveError(f"a stroke needs at least 4 distinct points, got {X.shape[0]}")
    return X, dropped


def distinct_steps(X: np.ndarray) -> np.ndarray:
    """``step[k]``: sample ``k + 1`` of ``X`` (shape ``(N, d)``) is farther than :data:`DUPLICATE_REL_TOL`
    of the extent from sample ``k`` (measured after an exact power-of-two
    normalisation, so huge and tiny coordinates are judged alike)."""
    Y = X / magnitude_scale(X)
    extent = float(np.linalg.norm(Y.max(axis=0) - Y.min(axis=0)))
    return np.linalg.norm(np.diff(Y, axis=0), axis=1) > DUPLICATE_REL_TOL * extent


def chord_parameters(X: np.ndarray) -> np.ndarray:
    """Chord-length parameters on ``[0, 1]``, strictly increasing for distinct points."""
    d = row_norms(np.diff(np.asarray(X, dtype=float), axis=0))
    s = magnitude_scale(d)
    u = np.concatenate([[0.0], np.cumsum(d / s)])
    return u / u[-1]


def default_level(n_points: int) -> int:
    """Largest ``j`` with ``2**j <= n_points / 4``, clipped to ``0..DEFAULT_MAX_LEVEL``."""
    if n_points < 8:
        return 0
    return int(min(DEFAULT_MAX_LEVEL, np.floor(np.log2(n_points / 4.0))))


def finest_well_posed_level(n_distinct: int, degree: int = 3) -> int:
    """The finest level ``j`` a fit of ``n_distinct`` distinct samples can take.

    The largest ``j`` with ``2**j + degree <= n_distinct`` (at least as many
    samples as poles: the least-squares solution can be unique) and
    ``2 * 2**j <= n_distinct`` (two samples a span on average: the fit
    averages the samples instead of interpolating them, which lets it swing
    between them), at most :data:`sketchwb_core.filterbank.MAX_LEVEL`;
    -1 below ``degree + 1`` samples.

    Examples
    --------
    >>> finest_well_posed_level(2000), finest_well_posed_level(4), finest_well_posed_level(64)
    (9, 0, 5)
    """
    n, p = int(n_distinct), int(degree)
    if n < p + 1:
        return -1
    j = 0
    while j < fb.MAX_LEVEL and 2 ** (j + 1) + p <= n and 2 * 2 ** (j + 1) <= n:
        j += 1
    return j


def memory_estimate(n_samples: int, level: int) -> int:
    """Bytes a fit of ``n_samples`` samples on level ``level`` takes at its peak (an estimate).

    The design matrix (4 basis values a sample), its transposes and the
    evaluation of the residuals grow with the samples, the banded normal
    equations and their factor with the ``2**level + 3`` poles.
    """
    return int(_BYTES_PER_SAMPLE * int(n_samples) + _BYTES_PER_POLE * fb.n_poles_of_level(int(level)))


def _check_memory(n_samples: int, level: int | None) -> None:
    """Refuse a fit above :data:`MEMORY_BUDGET` (``level`` None: the samples alone)."""
    need = memory_estimate(n_samples, 0 if level is None else level)
    if need > MEMORY_BUDGET:
        what = f"fitting {n_samples} points" + ("" if level is None else f" on level {level}")
        raise CurveError(
            f"{what} needs about {need / 2**30:.3g} GiB of memory, more than the budget of "
            f"{MEMORY_BUDGET / 2**30:.3g} GiB (sketchwb_core.fitting.MEMORY_BUDGET); use fewer points"
        )


def checked_degree(degree) -> int:
    """``degree`` checked: a whole number in :data:`DEGREES`."""
    return whole_number(degree, "degree", DEGREES[0], DEGREES[-1])


def n_fit_poles(level: int, degree: int = 3) -> int:
    """Poles of the level-``level`` fit of degree ``degree``: ``2**level + degree``."""
    return 2 ** int(level) + int(degree)


def _checked_level(level, n_distinct: int, degree: int = 3) -> int:
    """``level`` checked against the well-posed range of ``n_distinct`` samples."""
    j = whole_number(level, "level", 0, fb.MAX_LEVEL)
    top = finest_well_posed_level(n_distinct, degree)
    if j > top:
        raise CurveError(
            f"level {j} needs {n_fit_poles(j, degree)} poles but the stroke has {n_distinct} distinct samples; "
            f"the finest well-posed level is {top} ({n_fit_poles(top, degree)} poles; a well-posed fit has at least "
            f"as many samples as poles and two samples a span)"
        )
    return j


def _empty_span(u: np.ndarray, n_spans: int) -> bool:
    """True when some span of ``n_spans`` equal spans on [0, 1] holds no parameter."""
    k = np.minimum((u * n_spans).astype(np.int64), n_spans - 1)
    return bool(np.bincount(k, minlength=n_spans).min() == 0)


def _schoenberg_whitney(knots: np.ndarray, u: np.ndarray, m: int, p: int = 3) -> bool:
    """Greedy check that each free basis function 1..m-2 (degree ``p``) can be matched to its
    own sample strictly inside its support (then B^T B restricted to them is definite)."""
    lo = knots[1 : m - 1]
    hi = knots[p + 2 : m + p]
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


def fit_stroke(points, level: int | None = None, degree: int = 3) -> StrokeFit:
    """Fit pen samples by the endpoint-interpolating level-``level`` cubic (or degree ``degree``).

    Parameters
    ----------
    points : array_like, shape (N, 2) or (N, 3)
        Pen positions in drawing order (a time column, if any, removed); any
        magnitude.
    level : int, optional
        Level ``j`` of the fit (``2**j + 3`` poles), a whole number from 0 to
        :func:`finest_well_posed_level` of the number of distinct points; by
        default :func:`default_level` of it.
    degree : int
        Degree ``p`` of the fit, 3 (default) to 7 (:data:`DEGREES`): ``2**j + p``
        poles on the ``2**j`` uniform spans of level ``j``.

    Returns
    -------
    StrokeFit
        The curve on ``[0, 1]`` with the parameters, residuals and flags.

    Raises
    ------
    CurveError
        For points that are not finite numbers of shape (N, 2) or (N, 3),
        fewer than 4 distinct points, a level that is not a whole number, a
        degree outside 3..7, a
        level finer than the samples leave well posed (the message names the
        finest one), a fit needing more than :data:`MEMORY_BUDGET`, and a
        result that is not finite.

    Notes
    -----
    With chord-length parameters :math:`u_k` the fit minimises

    .. math::

        \\sum_k \\lVert C(u_k) - X_k \\rVert^2 \\quad\\text{subject to}\\quad
        C(0) = X_0,\\; C(1) = X_{N-1}

    over the cubics with ``2**j`` equal spans (banded normal equations).
    Level ``j`` needs ``2**j + 3 <= N`` and ``2 * 2**j <= N`` distinct samples
    (module doc: uniqueness, and averaging rather than interpolating).  Where a
    span holds no sample, a second-difference penalty (:data:`GAP_PENALTY`)
    fills it and ``regularised`` says so.  The samples are divided by a power
    of two first (:func:`~sketchwb_core.bspline.magnitude_scale`), so the fit
    of ``2**k`` times the samples is exactly ``2**k`` times the fit.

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
    >>> fit_stroke(np.c_[np.cos(t), np.sin(t)], level=9)
    Traceback (most recent call last):
    ...
    sketchwb_core.bspline.CurveError: level 9 needs 515 poles but the stroke has 200 distinct samples; \
the finest well-posed level is 6 (67 poles; a well-posed fit has at least as many samples as poles and two \
samples a span)
    """
    try:
        n_given = len(points)
    except TypeError:
        n_given = 0
    _check_memory(n_given, None)  # before the points are even copied
    p = checked_degree(degree)
    X, dropped = clean_points(points)
    N = X.shape[0]
    if N < p + 1:
        raise CurveError(f"a degree-{p} fit needs at least {p + 1} distinct points, got {N}")
    if level is None:
        j = min(default_level(N), finest_well_posed_level(N, p))
    else:
        j = _checked_level(level, N, p)
    _check_memory(N, j)
    scale = magnitude_scale(X)
    Xn = X / scale
    u = chord_parameters(Xn)
    t = uniform_knots(2**j, p)
    # solved from the first sample: constants are reproduced only up to the
    # normal equations' rounding, which would otherwise scale with the distance
    # of the stroke from the origin
    c, regularised = _solve(Xn - Xn[0], u, t, n_fit_poles(j, p), p)
    c += Xn[0]
    c[0], c[-1] = Xn[0], Xn[-1]
    unit = BSplineCurve.construct_fast(p, t, c)
    res = row_norms(unit(u) - Xn)
    curve = BSplineCurve.construct_fast(p, t, scale_back(c, scale, "the fitted curve"))
    return StrokeFit(
        curve=curve,
        level=j,
        params=u,
        points=X,
        rms=float(np.sqrt(np.mean(res**2))) * scale,
        max_residual=float(res.max()) * scale,
        regularised=bool(regularised),
        dropped_duplicates=dropped,
    )


def _second_differences(t: np.ndarray, m: int, p: int = 3) -> sp.csc_matrix:
    """Second divided differences of the poles over their Greville abscissae,
    scaled to ``[1, -2, 1]`` inside: zero exactly on straight lines (whose poles
    are not equally spaced near the clamped ends)."""
    g = sum(t[k : m + k] for k in range(1, p + 1)) / float(p)
    h = 1.0 / (m - p)
    a = h / np.diff(g)  # (m - 1,)
    rows = np.repeat(np.arange(m - 2), 3)
    cols = (np.arange(m - 2)[:, None] + np.arange(3)[None, :]).ravel()
    vals = np.c_[a[:-1], -(a[:-1] + a[1:]), a[1:]].ravel()
    return sp.csc_matrix((vals, (rows, cols)), shape=(m - 2, m))


def _solve(X: np.ndarray, u: np.ndarray, t: np.ndarray, m: int, p: int = 3) -> tuple[np.ndarray, bool]:
    """Poles of the constrained least-squares fit (module doc) and whether it was regularised."""
    B = BSpline.design_matrix(u, t, p).tocsc()
    c = np.zeros((m, X.shape[1]))
    c[0], c[-1] = X[0], X[-1]
    Bf = B[:, 1 : m - 1]
    rhs = Bf.T @ (X - B[:, [0]] @ c[[0]] - B[:, [m - 1]] @ c[[m - 1]])
    A = (Bf.T @ Bf).tocsc()
    regularised = _empty_span(u, m - p) or not _schoenberg_whitney(t, u, m, p)
    if not regularised:
        try:
            c[1 : m - 1] = fb.BandedSPD(A).solve(np.asarray(rhs))
            regularised = _swings(c, X)  # well posed, but ill-conditioned for these samples
        except np.linalg.LinAlgError:  # numerically singular after all
            regularised = True
    if regularised:
        D2 = _second_differences(t, m, p)
        R = (D2.T @ D2).tocsc()
        Rff, Rfe = R[1 : m - 1][:, 1 : m - 1], R[1 : m - 1][:, [0, m - 1]] @ c[[0, m - 1]]
        base = max(A.diagonal().mean(), 1e-300)
        for k in range(PENALTY_STEPS):
            weight = GAP_PENALTY * SWING_PENALTY_FACTOR**k * base
            c[1 : m - 1] = fb.BandedSPD(A + weight * Rff).solve(np.asarray(rhs - weight * Rfe))
            if not _swings(c, X):
                break
    return c, regularised


def _swings(c: np.ndarray, X: np.ndarray) -> bool:
    """True when a pole lies more than :data:`SWING_LIMIT` diagonals outside the
    samples' bounding box (the curve lies in the poles' convex hull)."""
    lo, hi = X.min(axis=0), X.max(axis=0)
    diag = float(np.linalg.norm(hi - lo))
    out = max(float(np.max(lo - c)), float(np.max(c - hi)), 0.0)
    return out > SWING_LIMIT * diag


def make_stroke_fit(points, level: int | None = None, degree: int = 3) -> BSplineCurve:
    """The curve of :func:`fit_stroke`."""
    return fit_stroke(points, level, degree).curve
