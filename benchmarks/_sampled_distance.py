"""Two-sided distance between curves and polylines from dense samples, refined locally.

One measure for every result of ``bench_tolerance.py``, whatever made it (the
project, OpenCASCADE, FITPACK): the Hausdorff distance

.. math::

    d(A, B) = \\max\\Big(\\max_{a \\in A} \\min_{b \\in B} \\lVert a - b\\rVert,\\;
                        \\max_{b \\in B} \\min_{a \\in A} \\lVert a - b\\rVert\\Big)

between two curves or a curve and a polyline (a pen stroke: its samples joined
by segments).  Each side is sampled densely (``n`` points: equal parameter
steps plus every knot of a B-spline; equal arc-length steps plus every vertex
of a polyline); each sample is projected onto the other side, from its nearest
sample there (``scipy.spatial.cKDTree``), by Newton steps on the foot-point
equation of a curve or exactly onto the nearest segments of a polyline; the
largest of these distances is then refined by a golden-section search of the
parameter between the neighbouring samples.  The value is an estimate from
below (a sampled maximum), within a small fraction of the sample spacing of the
true distance.  It uses no code of the project beyond evaluating a
:class:`~sketchwb_core.bspline.BSplineCurve` at parameters.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["CurveSide", "PolylineSide", "hausdorff", "DEFAULT_SAMPLES"]

#: Samples on each side (at least; a B-spline's knots are added).
DEFAULT_SAMPLES = 20_000
#: Newton steps of a foot-point projection onto a curve.
NEWTON_STEPS = 3
#: Largest samples of one side refined by the golden-section search.
REFINED_MAXIMA = 4
GOLDEN_STEPS = 12


class _Side:
    """One side of the distance; its grid of ``n`` samples and their k-d tree are kept."""

    def grid(self, n: int) -> tuple[np.ndarray, np.ndarray, cKDTree]:
        cache = self.__dict__.setdefault("_grids", {})
        if n not in cache:
            s = self.params(n)
            P = self.at(s)
            cache[n] = (s, P, cKDTree(P))
        return cache[n]


class CurveSide(_Side):
    """A parametric curve ``f(u, nu)`` (``nu``-th derivative, vectorised) on ``[a, b]``."""

    def __init__(self, curve, knots=None):
        self.f = curve
        self.a, self.b = (float(x) for x in curve.domain)
        self.knots = np.unique(curve.knots) if knots is None else np.asarray(knots, float)

    def params(self, n: int) -> np.ndarray:
        u = np.linspace(self.a, self.b, n)
        k = self.knots[(self.knots > self.a) & (self.knots < self.b)]
        return np.unique(np.r_[u, k])

    def at(self, s: np.ndarray) -> np.ndarray:
        return np.asarray(self.f(s), float)

    def distances(self, Q: np.ndarray, s_grid: np.ndarray, P_grid: np.ndarray, tree: cKDTree) -> np.ndarray:
        """Distances of the points ``Q`` to the curve (Newton from the nearest grid sample)."""
        d0, i = tree.query(Q)
        lo = s_grid[np.maximum(i - 1, 0)]
        hi = s_grid[np.minimum(i + 1, s_grid.size - 1)]
        u = s_grid[i].copy()
        best = d0
        for _ in range(NEWTON_STEPS):
            r = self.at(u) - Q
            d1 = np.asarray(self.f(u, 1), float)
            d2 = np.asarray(self.f(u, 2), float)
            g = np.einsum("ij,ij->i", r, d1)
            h = np.einsum("ij,ij->i", d1, d1) + np.einsum("ij,ij->i", r, d2)
            step = np.where(h > 0, g / np.where(h > 0, h, 1.0), 0.0)
            u = np.clip(u - step, lo, hi)
            best = np.minimum(best, np.linalg.norm(self.at(u) - Q, axis=1))
        return best


class PolylineSide(_Side):
    """The polyline through ``V`` (a pen stroke), parametrised by arc length."""

    def __init__(self, V):
        V = np.asarray(V, float)
        keep = np.r_[True, np.linalg.norm(np.diff(V, axis=0), axis=1) > 0]
        self.V = V[keep]
        self.s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(self.V, axis=0), axis=1))]
        self.a, self.b = 0.0, float(self.s[-1])

    def params(self, n: int) -> np.ndarray:
        return np.unique(np.r_[np.linspace(self.a, self.b, n), self.s])

    def at(self, s: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(s, self.s, self.V[:, k]) for k in range(self.V.shape[1])], axis=1)

    def distances(self, Q: np.ndarray, s_grid: np.ndarray, P_grid: np.ndarray, tree: cKDTree) -> np.ndarray:
        """Exact distances of ``Q`` to the segments around its nearest grid samples."""
        _, idx = tree.query(Q, k=min(4, s_grid.size))
        idx = np.atleast_2d(idx).reshape(Q.shape[0], -1)
        seg = np.clip(np.searchsorted(self.s, s_grid[idx], side="right") - 1, 0, self.V.shape[0] - 2)
        best = np.full(Q.shape[0], np.inf)
        for off in (-1, 0, 1):
            j = np.clip(seg + off, 0, self.V.shape[0] - 2)
            A, B = self.V[j], self.V[j + 1]
            AB = B - A
            t = np.einsum("ijk,ijk->ij", Q[:, None, :] - A, AB) / np.maximum(np.einsum("ijk,ijk->ij", AB, AB), 1e-300)
            F = A + np.clip(t, 0.0, 1.0)[..., None] * AB
            best = np.minimum(best, np.linalg.norm(Q[:, None, :] - F, axis=2).min(axis=1))
        return best


def _side(x):
    return x if isinstance(x, _Side) else CurveSide(x)


def _one_way(A, B, n: int, refine: bool = True) -> float:
    """``max_{a in A} dist(a, B)``, sampled and refined (module doc)."""
    sa, PA, _ = A.grid(n)
    sb, PB, tree = B.grid(n)
    d = B.distances(PA, sb, PB, tree)
    if not refine:
        return float(d.max())
    i = np.argsort(d)[-REFINED_MAXIMA:]
    lo, hi = sa[np.maximum(i - 1, 0)], sa[np.minimum(i + 1, sa.size - 1)]

    def f(s: np.ndarray) -> np.ndarray:
        return B.distances(A.at(s), sb, PB, tree)

    g = (np.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = f(x1), f(x2)
    best = max(float(d.max()), float(f1.max()), float(f2.max()))
    for _ in range(GOLDEN_STEPS):
        left = f1 > f2
        lo, hi = np.where(left, lo, x1), np.where(left, x2, hi)
        x1n = np.where(left, hi - g * (hi - lo), x2)
        x2n = np.where(left, x1, lo + g * (hi - lo))
        fn = f(np.where(left, x1n, x2n))
        f1, f2 = np.where(left, fn, f2), np.where(left, f1, fn)
        x1, x2 = x1n, x2n
        best = max(best, float(fn.max()))
    return best


def hausdorff(a, b, n: int = DEFAULT_SAMPLES, refine: bool = True) -> float:
    """Two-sided distance between ``a`` and ``b`` (curves with ``domain``, ``knots`` and
    ``__call__(u, nu)`` such as :class:`~sketchwb_core.bspline.BSplineCurve`, or
    :class:`PolylineSide`), from ``n`` samples a side (module doc).  A side passed as a
    :class:`CurveSide` or :class:`PolylineSide` keeps its samples for the next call;
    ``refine=False`` leaves out the golden-section search of the maxima."""
    A, B = _side(a), _side(b)
    return max(_one_way(A, B, n, refine), _one_way(B, A, n, refine))
