"""Refits: the best curve of a given degree on another knot vector (thesis 2.6).

Knot removal chooses a knot vector and then the poles on it.  This module
chooses the poles, always fitting the *original* curve ``C`` (so that the
errors of successive removals do not add up), with its end conditions kept.

* The *least-squares refit* (:func:`lsq_refit`): the L2-best curve on the
  knot vector :math:`\\tilde U`,

  .. math::

      \\tilde C = \\arg\\min_{D \\in S_p(\\tilde U)} \\int_a^b \\lVert C(u) - D(u) \\rVert^2 du
      \\quad\\text{subject to}\\quad D^{(d)}(a) = C^{(d)}(a),\\ D^{(d)}(b) = C^{(d)}(b),
      \\ d = 0..r,

  (``r = 0`` for C0, ``1`` for C1).  The integral is exact: Gauss-Legendre
  with ``p + 1`` nodes on every span of the original knots merged with
  :math:`\\tilde U`.
* The *minimax refit* (:func:`minimax_refit`): the curve on :math:`\\tilde U`
  closest to ``C`` in the largest distance at equal parameters, by Lawson's
  iteration (reweighted least squares).
* *Knot moving* (:func:`move_knots`): the least-squares refit, minimised
  over the positions of the interior knots (variable projection).

:class:`Refitter` holds the quadrature of one original curve and does all
three for many knot vectors (the normal equations of a B-spline fit are a band
matrix: assembled row by row and solved by a banded Cholesky factorisation,
linear in the number of poles); :class:`DeviationChecker` is the fast sampled
distance knot removal ranks its candidates by (the final result is measured
by :func:`sketchwb_core.distance_certified.certified_deviation`).

References
----------
L. Chieppa, thesis (2009), 2.6 and table 3.6.  T. Lyche, K. Morken, "Knot
removal for parametric B-spline curves and surfaces", CAGD 4 (1987) 217-230
(removal by least squares).  C. L. Lawson, *Contributions to the theory of
linear least maximum approximation*, thesis, UCLA (1961).  L. Piegl,
W. Tiller, *The NURBS Book* (1997), 9.4.
"""

from __future__ import annotations

import math
import warnings
from functools import lru_cache

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy import sparse
from scipy.interpolate import BSpline
from scipy.linalg import solveh_banded
from scipy.optimize import least_squares
from scipy.sparse.linalg import spsolve
from scipy.spatial import cKDTree

from .bspline import BSplineCurve, CurveError
from .distance_certified import PiecewisePolynomial, local_distances

__all__ = [
    "lsq_refit",
    "minimax_refit",
    "move_knots",
    "Refitter",
    "DeviationChecker",
    "end_order",
    "END_ORDERS",
    "MOVE_ITERATIONS",
    "CHECK_SAMPLES",
    "MINIMAX_ITERATIONS",
    "MINIMAX_SAMPLES",
    "MINIMAX_RTOL",
]

#: Function evaluations (not counting the finite-difference Jacobian) when moving knots.
MOVE_ITERATIONS = 12
#: Samples per original knot span of the in-loop check (times degree + 1).
CHECK_SAMPLES = 4
#: Lawson iterations of the minimax refit, and its samples per knot span.
MINIMAX_ITERATIONS = 60
MINIMAX_SAMPLES = 12
#: The minimax refit stops once its best maximum is within this factor of Lawson's lower bound.
MINIMAX_RTOL = 0.01
#: End conditions by name: the highest end derivative kept.
END_ORDERS = {"C0": 0, "C1": 1}


def end_order(continuity: str) -> int:
    """The highest end derivative that ``continuity`` keeps: 0 for ``"C0"``, 1 for ``"C1"``.

    Raises
    ------
    CurveError
        For any other value.
    """
    key = str(continuity).strip().upper()
    if key not in END_ORDERS:
        raise CurveError(f"continuity must be C0 or C1, got {continuity!r}")
    return END_ORDERS[key]


# ---------------------------------------------------------------- refitter
class Refitter:
    """L2, minimax and knot-moving refits of one original curve on other knot vectors.

    Parameters
    ----------
    original : BSplineCurve
        A non-rational curve (the one every refit approximates).
    end_order : int
        The end derivatives ``0..end_order`` of ``original`` are kept.

    Notes
    -----
    The Gauss nodes on the original's spans, the curve's values there and its
    end derivatives are computed once; :meth:`fit` re-uses them for every knot
    vector whose break points are among the original's (module doc).
    """

    def __init__(self, original: BSplineCurve, end_order: int):
        self.C = original
        self.p = original.degree
        self.r = end_order
        self.a, self.b = original.domain
        self.breaks = np.unique(original.knots)
        self.x, self.w = _gauss(self.breaks, self.p + 1)
        self.Y = original(self.x)
        self.ends = (
            np.array([original(self.a, d) for d in range(end_order + 1)]),
            np.array([original(self.b, d) for d in range(end_order + 1)]),
        )

    def nodes_for(self, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Gauss nodes, weights and original values that integrate exactly on ``knots``."""
        br = np.unique(knots)
        if np.all(np.isin(br, self.breaks)):
            return self.x, self.w, self.Y
        merged = np.unique(np.concatenate([br, self.breaks]))
        x, w = _gauss(merged, self.p + 1)
        return x, w, self.C(x)

    def fit(self, knots: np.ndarray, nodes=None) -> BSplineCurve | None:
        """The constrained L2-best curve on ``knots``; ``None`` if the end
        conditions leave no such curve (too few poles).  ``nodes = (x, w, Y)``
        replaces the exact quadrature (used while moving knots)."""
        p, r = self.p, self.r
        t = np.array(knots, dtype=float)
        n = t.size - p - 1
        if n < 2 * (r + 1):
            return None
        x, w, Y = self.nodes_for(t) if nodes is None else nodes
        A = _Design(np.array(x), t, p)
        P = np.zeros((n, Y.shape[1]))
        P[_fixed_index(n, r)] = _end_poles(t, p, r, *self.ends)
        if n > 2 * (r + 1):
            P[r + 1 : n - r - 1] = A.solve(w, Y - A @ P, r + 1, n - r - 1)
        return BSplineCurve.construct_fast(p, t, P)

    def minimax(self, knots: np.ndarray, iterations: int = MINIMAX_ITERATIONS) -> BSplineCurve | None:
        """The curve on ``knots`` (end conditions kept) that comes closest to the
        original in the largest distance at equal parameters: Lawson's iteration
        (:func:`minimax_refit`); ``None`` if there are too few poles."""
        p, r = self.p, self.r
        t = np.array(knots, dtype=float)
        n = t.size - p - 1
        if n < 2 * (r + 1):
            return None
        br = np.unique(np.concatenate([np.unique(t), self.breaks]))
        s = np.linspace(0.0, 1.0, MINIMAX_SAMPLES + 1)[:-1]
        x = np.concatenate([(br[:-1, None] + np.diff(br)[:, None] * s[None, :]).ravel(), br[-1:]])
        Y = self.C(x)
        A = _Design(np.array(x), t, p)
        P = np.zeros((n, Y.shape[1]))
        P[_fixed_index(n, r)] = _end_poles(t, p, r, *self.ends)
        if n == 2 * (r + 1):
            return BSplineCurve.construct_fast(p, t, P)
        lo, hi = r + 1, n - r - 1
        rhs = Y - A @ P
        w = np.full(x.size, 1.0 / x.size)
        best, best_P = np.inf, None
        Q = np.zeros_like(P)
        for _ in range(max(1, int(iterations))):
            try:
                Pf = A.solve(w, rhs, lo, hi)
            except (np.linalg.LinAlgError, CurveError):
                break
            if not np.all(np.isfinite(Pf)):
                break
            Q[lo:hi] = Pf
            res = np.linalg.norm(rhs - A @ Q, axis=1)
            top = float(res.max())
            if top < best:
                best, best_P = top, Pf
            lower = float(np.sqrt(np.sum(w * res**2)))  # weighted L2 error <= minimax error
            if top == 0.0 or best <= (1.0 + MINIMAX_RTOL) * lower:
                break
            w = w * res
            total = w.sum()
            if not total > 0:
                break
            w /= total
        if best_P is None:
            return None
        P[r + 1 : n - r - 1] = best_P
        return BSplineCurve.construct_fast(p, t, P)

    def move(self, knots: np.ndarray, max_nfev: int | None = None) -> BSplineCurve | None:
        """The L2 refit on the interior knots of ``knots`` moved to reduce the
        residual (:func:`move_knots`); multiplicities kept."""
        p = self.p
        a, b = self.a, self.b
        if np.size(knots) - p - 1 < 2 * (self.r + 1):
            return None  # too few poles for the end conditions (as :meth:`fit`)
        vals, mults = np.unique(knots[p + 1 : -p - 1], return_counts=True)
        if vals.size == 0:
            return self.fit(knots)
        gaps = np.diff(np.r_[a, vals, b])
        z0 = np.log(gaps / gaps.sum())
        # residual nodes: Gauss points on a fine fixed partition (original breaks
        # and the starting knots), so the residual vector keeps its length
        br = np.unique(np.concatenate([self.breaks, vals]))
        x, w = _gauss(br, p + 2)
        Y = self.C(x)
        sw = np.sqrt(w)[:, None]

        def knots_of(z: np.ndarray) -> np.ndarray:
            e = np.exp(z - z.max())
            u = a + (b - a) * np.cumsum(e / e.sum())[:-1]
            return np.concatenate([np.full(p + 1, a), np.repeat(u, mults), np.full(p + 1, b)])

        def residual(z: np.ndarray) -> np.ndarray:
            t = knots_of(z)
            if np.any(np.diff(np.unique(t)) <= 1e-12 * (b - a)):
                return np.full(x.size * Y.shape[1], 1e3 * (np.abs(Y).max() + 1.0))
            try:
                d = self.fit(t, (x, w, Y))
            except CurveError:
                d = None
            if d is None:
                return np.full(x.size * Y.shape[1], 1e3 * (np.abs(Y).max() + 1.0))
            return ((d(x) - Y) * sw).ravel()

        try:
            sol = least_squares(residual, z0, method="trf", x_scale=1.0, diff_step=1e-6,
                                max_nfev=max_nfev or MOVE_ITERATIONS)
            z = sol.x if sol.cost <= 0.5 * float(np.sum(residual(z0) ** 2)) else z0
        except (ValueError, np.linalg.LinAlgError):
            z = z0
        return self.fit(knots_of(z))


@lru_cache(maxsize=32)
def _legendre(q: int) -> tuple[np.ndarray, np.ndarray]:
    return leggauss(q)


def _gauss(breaks: np.ndarray, q: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights, ``q`` per span of ``breaks``."""
    g, gw = _legendre(q)
    a, b = breaks[:-1, None], breaks[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * g[None, :]).ravel()
    w = ((b - a) / 2 * gw[None, :]).ravel()
    return x, w


def _fixed_index(n: int, r: int) -> np.ndarray:
    """Indices of the end poles fixed by the end derivatives ``0..r``."""
    return np.r_[0 : r + 1, n - r - 1 : n]


class _Design:
    """A B-spline design matrix ``A[k, j] = N_{j,p}(x_k)``: its ``p + 1`` values per row.

    Row ``k`` is non-zero in the columns ``j0[k] .. j0[k] + p`` only, so
    ``A^T W A`` is a band matrix with ``p`` diagonals on each side; it is
    assembled by sums over the rows (:func:`numpy.bincount`) and solved by a
    banded Cholesky factorisation: ``O(m p^2)`` work for ``m`` rows, whatever
    the number of poles.
    """

    def __init__(self, x: np.ndarray, t: np.ndarray, p: int):
        A = BSpline.design_matrix(x, t, p).tocsr()
        self.p, self.m, self.n = p, A.shape[0], A.shape[1]
        k = np.arange(p + 1)
        counts = np.diff(A.indptr)
        idx = A.indices.reshape(-1, p + 1) if np.all(counts == p + 1) else None
        if idx is None or np.any(idx != idx[:, :1] + k[None, :]):
            # not the usual layout: spread the rows out (each has at most p + 1 entries in a run)
            D = A.toarray() if self.n * self.m <= 4_000_000 else None
            if D is None:
                raise CurveError("the refit's B-spline design matrix has an unexpected layout")
            j0 = np.clip(np.argmax(D != 0, axis=1), 0, self.n - p - 1)
            self.j0 = j0
            self.V = D[np.arange(self.m)[:, None], j0[:, None] + k[None, :]]
        else:
            self.j0 = idx[:, 0].astype(np.intp)
            self.V = A.data.reshape(-1, p + 1).astype(float)

    def __matmul__(self, P: np.ndarray) -> np.ndarray:
        out = np.zeros((self.m, P.shape[1]))
        for k in range(self.p + 1):
            out += self.V[:, k, None] * P[self.j0 + k]
        return out

    def solve(self, w: np.ndarray, rhs: np.ndarray, lo: int, hi: int) -> np.ndarray:
        """The weighted least-squares poles ``lo..hi-1`` (the others zero) for ``rhs``.

        Raises
        ------
        CurveError
            When the normal equations are singular (no finite solution).
        """
        p, n, j0, V = self.p, self.n, self.j0, self.V
        band = np.zeros((p + 1, n))  # band[off, j] = G[j, j + off]
        for off in range(p + 1):
            for k in range(p + 1 - off):
                band[off] += np.bincount(j0 + k, weights=w * V[:, k] * V[:, k + off], minlength=n)[:n]
        B = np.zeros((n, rhs.shape[1]))
        for k in range(p + 1):
            wv = w * V[:, k]
            for d in range(rhs.shape[1]):
                B[:, d] += np.bincount(j0 + k, weights=wv * rhs[:, d], minlength=n)[:n]
        size = hi - lo
        bw = min(p, size - 1)
        ab = np.zeros((bw + 1, size))
        for off in range(bw + 1):
            ab[bw - off, off:] = band[off, lo : hi - off]
        B = B[lo:hi]
        try:
            X = solveh_banded(ab, B, check_finite=False)
            if np.all(np.isfinite(X)):
                return X
        except (np.linalg.LinAlgError, ValueError):
            pass
        # not positive definite (poles without samples): a sparse solve with a tiny ridge
        diags = [ab[bw - off, off:] for off in range(bw + 1)]
        G = sparse.diags(diags + diags[1:], list(range(bw + 1)) + [-o for o in range(1, bw + 1)], format="csc")
        ridge = 1e-12 * max(float(np.max(np.abs(ab[bw]))), 1e-300)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            X = spsolve((G + ridge * sparse.identity(size, format="csc")).tocsc(), B)
        X = np.asarray(X, dtype=float).reshape(B.shape)
        if not np.all(np.isfinite(X)):
            raise CurveError("the normal equations of the refit are singular (knot spans too uneven "
                             "or too few samples on some spans for a least-squares refit)")
        return X


def _end_poles(t: np.ndarray, p: int, r: int, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Poles ``0..r`` and ``n-r-1..n-1`` that give the end derivatives ``0..r``.

    ``P_0 = C(a)``, ``P_{n-1} = C(b)``; for ``r = 1`` also (The NURBS Book eq. 3.7)
    :math:`C'(a) = p (P_1 - P_0) / (t_{p+1} - t_1)` and
    :math:`C'(b) = p (P_{n-1} - P_{n-2}) / (t_{n+p-1} - t_{n-1})`.
    """
    n = t.size - p - 1
    if r == 0:
        return np.vstack([left[:1], right[:1]])
    p1 = left[0] + left[1] * (t[p + 1] - t[1]) / p
    q1 = right[0] - right[1] * (t[n + p - 1] - t[n - 1]) / p
    return np.vstack([left[0], p1, q1, right[0]])


# ------------------------------------------------------------- public refits
def lsq_refit(curve: BSplineCurve, knots, continuity: str = "C0") -> BSplineCurve:
    """L2-best approximation of ``curve`` on another knot vector of the same degree.

    Minimises :math:`\\int_a^b \\lVert C(u) - D(u) \\rVert^2 du` over the
    curves ``D`` of degree ``p`` on ``knots`` whose end derivatives up to the
    order of ``continuity`` are those of ``C`` (module doc).

    Parameters
    ----------
    curve : BSplineCurve
        A non-rational curve ``C``.
    knots : array_like
        Full clamped knot vector of the same degree on the same domain.
    continuity : {"C0", "C1"}
        Keep the end points, or the end points and end first derivatives.

    Returns
    -------
    BSplineCurve
        The refit, of degree ``curve.degree``, on ``knots``.

    Raises
    ------
    CurveError
        For a rational curve, a knot vector that is not valid for the degree
        or does not span the curve's domain, too few poles for the end
        conditions, or an unknown ``continuity``.

    Notes
    -----
    Thesis 2.6: the least-squares step of knot removal, and one of the pole
    rules of the optimal removal (:func:`sketchwb_core.optimal_knots.remove_knot_optimal`).
    The integral is exact (Gauss-Legendre, ``p + 1`` nodes per span of the
    merged knots); the poles solve the normal equations with the end poles
    fixed.

    Examples
    --------
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> d = lsq_refit(c, [0, 0, 0, 0, 1, 1, 1, 1])
    >>> d.n_poles, bool(abs(d(1.0) - c(1.0)).max() < 1e-12)
    (4, True)
    """
    crv = curve.require_polynomial("the least-squares refit")
    return _refit(crv, knots, continuity, "fit")


def minimax_refit(curve: BSplineCurve, knots, continuity: str = "C0") -> BSplineCurve:
    """The curve on another knot vector closest to ``curve`` in the maximum distance.

    Minimises :math:`\\max_k \\lVert C(x_k) - D(x_k) \\rVert_2` over dense
    samples ``x_k`` (:data:`MINIMAX_SAMPLES` per span of both knot vectors),
    the end conditions kept.

    Parameters
    ----------
    curve : BSplineCurve
        A non-rational curve ``C``.
    knots : array_like
        Full clamped knot vector of the same degree on the same domain.
    continuity : {"C0", "C1"}
        Keep the end points, or also the end first derivatives.

    Returns
    -------
    BSplineCurve
        The refit, of degree ``curve.degree``, on ``knots``.

    Raises
    ------
    CurveError
        As :func:`lsq_refit`.

    Notes
    -----
    Thesis 2.6 and table 3.6 measure a removal by the maximum distance; this
    refit aims at that norm.  Lawson's iteration: weighted least squares with
    weights :math:`w_k \\leftarrow w_k \\lVert r_k \\rVert / \\sum_j w_j
    \\lVert r_j \\rVert`, starting from equal weights.  For any weights
    summing to one, the weighted L2 error of the weighted fit is a lower bound
    of the minimax error; the iteration stops within :data:`MINIMAX_RTOL` of it
    or after :data:`MINIMAX_ITERATIONS`, returning the best iterate.

    References
    ----------
    C. L. Lawson, *Contributions to the theory of linear least maximum
    approximation*, thesis, UCLA (1961); J. R. Rice, K. H. Usow, "The Lawson
    algorithm and extensions", Math. Comp. 22 (1968) 118-127.

    Examples
    --------
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> t = [0, 0, 0, 0, 1, 1, 1, 1]
    >>> x = np.linspace(0, 1, 2001)
    >>> e_mm = np.linalg.norm(minimax_refit(c, t)(x) - c(x), axis=1).max()
    >>> e_l2 = np.linalg.norm(lsq_refit(c, t)(x) - c(x), axis=1).max()
    >>> bool(e_mm < e_l2)
    True
    """
    crv = curve.require_polynomial("the minimax refit")
    return _refit(crv, knots, continuity, "minimax")


def _refit(crv: BSplineCurve, knots, continuity: str, how: str) -> BSplineCurve:
    """:func:`lsq_refit` (``how="fit"``) or :func:`minimax_refit` (``"minimax"``) after checking the knots."""
    r = end_order(continuity)
    t = np.asarray(knots, dtype=float)
    try:
        BSplineCurve(crv.degree, t, np.zeros((t.size - crv.degree - 1, crv.dim)))
    except (CurveError, ValueError) as err:
        raise CurveError(f"bad knot vector for the refit: {err}") from None
    if (t[0], t[-1]) != crv.domain:
        raise CurveError(f"the knots must span the curve's domain {crv.domain}, got [{t[0]}, {t[-1]}]")
    out = getattr(Refitter(crv, r), how)(t)
    if out is None:
        raise CurveError(f"{t.size - crv.degree - 1} poles are too few for {continuity} end conditions")
    return out


def move_knots(
    curve: BSplineCurve, approx: BSplineCurve, continuity: str = "C0", max_nfev: int | None = None
) -> BSplineCurve:
    """Move the interior knots of ``approx`` to reduce its L2 distance to ``curve``.

    Parameters
    ----------
    curve : BSplineCurve
        The non-rational original ``C``.
    approx : BSplineCurve
        A curve of the same degree on the same domain; only its knots are used.
    continuity : {"C0", "C1"}
        End conditions of the refits.
    max_nfev : int, optional
        Residual evaluations of the optimiser (default :data:`MOVE_ITERATIONS`).

    Returns
    -------
    BSplineCurve
        The least-squares refit of ``curve`` on the best knots found (on the
        knots of ``approx`` if moving them does not reduce the residual).

    Raises
    ------
    CurveError
        For a rational ``curve`` or an unknown ``continuity``.

    Notes
    -----
    Thesis 2.6 re-places the remaining knots of a removal optimally for
    ``C''``; this is the same idea for ``C`` itself, in the L2 norm.  The
    distinct interior knots are the unknowns (multiplicities kept), written as
    softmax shares of the domain so that they stay ordered and inside; for each
    position the poles are the constrained L2 fit (:func:`lsq_refit`), and
    :func:`scipy.optimize.least_squares` minimises the residual at Gauss
    nodes (variable projection).

    Examples
    --------
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.2, 0.5, 1, 1, 1, 1],
    ...                  [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0], [5, 1]])
    >>> start = lsq_refit(c, [0, 0, 0, 0, 0.5, 1, 1, 1, 1])
    >>> moved = move_knots(c, start)
    >>> x = np.linspace(0, 1, 2001)
    >>> def l2(d):
    ...     return float(np.sqrt(np.mean(np.sum((d(x) - c(x)) ** 2, axis=1))))
    >>> moved.n_poles, bool(l2(moved) < l2(start))
    (5, True)
    """
    crv = curve.require_polynomial("moving knots")
    return Refitter(crv, end_order(continuity)).move(approx.knots, max_nfev)


# ----------------------------------------------------------------- checking
class DeviationChecker:
    """Fast sampled deviation of candidate curves from one original curve.

    The parametric distance at dense samples; when that is above the limit
    (or with no limit, when ranking), the two-sided geometric distance of the
    same samples, each projected by two Newton steps from its own parameter
    and from the nearest of denser samples of the other curve
    (:func:`sketchwb_core.distance_certified.local_distances`, every value an
    attained distance).  Both are estimates from samples: knot removal
    measures its final result by
    :func:`sketchwb_core.distance_certified.certified_deviation`.

    Parameters
    ----------
    original : BSplineCurve
        The curve candidates are measured against; sampled
        ``CHECK_SAMPLES * (degree + 1)`` times per knot span.
    """

    def __init__(self, original: BSplineCurve):
        self.C = original
        br = np.unique(original.knots)
        per = CHECK_SAMPLES * (original.degree + 1)
        s = np.linspace(0.0, 1.0, per + 1)[:-1]
        self.u = np.concatenate([(br[:-1, None] + np.diff(br)[:, None] * s[None, :]).ravel(), br[-1:]])
        self.X = original(self.u)
        self.ev = None if original.is_rational else PiecewisePolynomial(original)
        s2 = np.linspace(0.0, 1.0, 4 * per + 1)[:-1]
        self.u_dense = np.concatenate([(br[:-1, None] + np.diff(br)[:, None] * s2[None, :]).ravel(), br[-1:]])
        self._tree = None
        self._seen: dict[int, tuple[BSplineCurve, float, float]] = {}

    def parametric(self, d: BSplineCurve) -> float:
        """The largest distance at equal parameters over the samples."""
        return float(np.max(np.linalg.norm(d(self.u) - self.X, axis=1)))

    def geometric(self, d: BSplineCurve) -> float:
        """Two-sided distance estimated from the samples' local foot points.

        Newton steps start both from the sample's own parameter and from the
        nearest of dense samples of the other curve (a k-d tree), and the
        smaller distance is kept: each is attained, so neither is below the
        true one, and the second start finds the foot point where the
        parametrisation has shifted (an L2 fit's often has).
        """
        if self._tree is None:
            self._tree = cKDTree(self.C(self.u_dense))
        ed = None if d.is_rational else PiecewisePolynomial(d)
        _, near = cKDTree(d(self.u_dense)).query(self.X)
        d1 = np.minimum(local_distances(self.X, d, self.u, evaluator=ed),
                        local_distances(self.X, d, self.u_dense[near], evaluator=ed))
        Y = d(self.u)
        _, near = self._tree.query(Y)
        d2 = np.minimum(local_distances(Y, self.C, self.u, evaluator=self.ev),
                        local_distances(Y, self.C, self.u_dense[near], evaluator=self.ev))
        return float(max(d1.max(), d2.max()))

    def deviation(self, d: BSplineCurve, tol: float | None) -> float:
        """With ``tol``: the parametric distance where it is within ``tol``, else
        the smaller of it and the geometric one; without: the smaller of the two.

        The values of the last few curves are kept (curves are immutable), so
        asking again about the same curve costs nothing.
        """
        seen = self._seen.get(id(d))
        if seen is not None and seen[0] is d:
            par, geo = seen[1], seen[2]
        else:
            par, geo = self.parametric(d), math.nan
        if math.isnan(geo) and not (tol is not None and par <= tol):
            geo = self.geometric(d)
        if len(self._seen) >= 16:
            self._seen.clear()
        self._seen[id(d)] = (d, par, geo)
        if tol is not None and par <= tol:
            return par
        return min(par, geo)

    def closest(self, curves: list[BSplineCurve]) -> BSplineCurve | None:
        """The curve with the smallest :meth:`deviation` (no tolerance: the
        smaller of the parametric and the geometric estimate); ``None`` if
        ``curves`` is empty."""
        if not curves:
            return None
        return min(curves, key=lambda c: self.deviation(c, None))
