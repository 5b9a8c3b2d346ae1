"""Distances between curves.

* :func:`parametric_deviation` - :math:`\\max_u \\lVert a(u) - b(u)\\rVert` at equal
  (normalised) parameters: an upper bound of the geometric distance.
* :func:`hausdorff_deviation` - the two-sided geometric (Hausdorff) distance,
  :math:`\\max(\\sup_{p \\in a} d(p, b), \\sup_{q \\in b} d(q, a))`, from dense
  samples: every sample of one curve is projected onto the polyline of the
  other's samples.  With ``s`` samples a span the polyline is within
  ``O(h^2 \\kappa)`` of the curve; the defaults keep that far below any
  tolerance a user sets (see :func:`_sample_count`).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .bspline import BSplineCurve

__all__ = ["parametric_deviation", "hausdorff_deviation", "point_to_curve_distances"]

#: Samples per non-empty knot span, and the overall cap.
SAMPLES_PER_SPAN = 64
MAX_SAMPLES = 400_000


def _sample_count(*curves: BSplineCurve) -> int:
    spans = max(np.unique(c.knots).size - 1 for c in curves)
    return int(min(MAX_SAMPLES, max(8192, SAMPLES_PER_SPAN * spans)))


def _normalised(c: BSplineCurve, n: int) -> np.ndarray:
    a, b = c.domain
    return c(np.linspace(a, b, n))


def parametric_deviation(a: BSplineCurve, b: BSplineCurve, n: int | None = None) -> float:
    """Largest distance between ``a`` and ``b`` at equal normalised parameters."""
    n = n or _sample_count(a, b)
    return float(np.max(np.linalg.norm(_normalised(a, n) - _normalised(b, n), axis=1)))


def point_to_curve_distances(points: np.ndarray, curve: BSplineCurve, n: int | None = None) -> np.ndarray:
    """Distance of each point to the curve (dense polyline projection)."""
    n = n or _sample_count(curve)
    return _to_polyline(np.asarray(points, dtype=float), _normalised(curve, n))


def _to_polyline(P: np.ndarray, Y: np.ndarray) -> np.ndarray:
    tree = cKDTree(Y)
    _, idx = tree.query(P)
    best = np.linalg.norm(P - Y[idx], axis=1)
    for lo in (idx - 1, idx):
        ok = (lo >= 0) & (lo + 1 < Y.shape[0])
        a = Y[np.clip(lo, 0, Y.shape[0] - 2)]
        d = Y[np.clip(lo + 1, 0, Y.shape[0] - 1)] - a
        dd = np.einsum("ij,ij->i", d, d)
        s = np.clip(np.einsum("ij,ij->i", P - a, d) / np.where(dd > 0, dd, 1.0), 0.0, 1.0)
        dist = np.linalg.norm(P - (a + s[:, None] * d), axis=1)
        best = np.where(ok, np.minimum(best, dist), best)
    return best


def hausdorff_deviation(a: BSplineCurve, b: BSplineCurve, n: int | None = None) -> float:
    """Two-sided geometric distance between two curves (see module doc)."""
    n = n or _sample_count(a, b)
    A, B = _normalised(a, n), _normalised(b, n)
    return float(max(_to_polyline(A, B).max(), _to_polyline(B, A).max()))
