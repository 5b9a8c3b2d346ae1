"""Sampled estimates of the distance between curves (fast; may fall short of the true value).

* :func:`estimate_parametric_distance` - :math:`\\max_u \\lVert a(u) - b(u)\\rVert` at equal
  (normalised) parameters: the true value is an upper bound of the geometric distance.
* :class:`GridDistanceEstimate` - the same maximum against one fixed reference
  curve on a fixed grid, the reference sampled once: for comparing many
  candidate curves with one curve (a level search).
* :func:`estimate_hausdorff_distance` - the two-sided geometric (Hausdorff) distance,
  :math:`\\max(\\sup_{p \\in a} d(p, b), \\sup_{q \\in b} d(q, a))`, from dense
  samples: every sample of one curve is projected onto the polyline of the
  other's samples.  With ``s`` samples a span the polyline is within
  ``O(h^2 \\kappa)`` of the curve; the defaults keep that far below any
  tolerance a user sets (see :func:`_sample_count`).

Any magnitude: distances are taken of samples divided by one power of two
(:func:`~sketchwb_core.bspline.magnitude_scale`, exact), so curves near
``1e300`` give their true distances, not overflows.  An explicit sample count
``n`` is a whole number in ``[2,`` :data:`MAX_EXPLICIT_SAMPLES` ``]``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .bspline import BSplineCurve, magnitude_scale, row_norms
from .checks import whole_number

__all__ = [
    "estimate_parametric_distance",
    "estimate_hausdorff_distance",
    "estimate_point_distances",
    "GridDistanceEstimate",
    "SAMPLES_PER_SPAN",
    "MAX_SAMPLES",
    "MAX_EXPLICIT_SAMPLES",
]

#: Samples per non-empty knot span, and the overall cap.
SAMPLES_PER_SPAN = 64
MAX_SAMPLES = 400_000
#: The most samples a caller may ask for explicitly (``n=``): 4 million points.
MAX_EXPLICIT_SAMPLES = 4_000_000


def _sample_count(*curves: BSplineCurve) -> int:
    spans = max(np.unique(c.knots).size - 1 for c in curves)
    return _samples_for(spans)


def _samples_for(spans: int) -> int:
    return int(min(MAX_SAMPLES, max(8192, SAMPLES_PER_SPAN * spans)))


def _normalised(c: BSplineCurve, n: int) -> np.ndarray:
    a, b = c.domain
    return c(np.linspace(a, b, n))


def _count(n: int | None, *curves: BSplineCurve) -> int:
    """The sample count: ``n`` checked, or the default for ``curves``."""
    if n is None or (not isinstance(n, bool) and n == 0):
        return _sample_count(*curves)
    return whole_number(n, "the number of samples", 2, MAX_EXPLICIT_SAMPLES)


def estimate_parametric_distance(a: BSplineCurve, b: BSplineCurve, n: int | None = None) -> float:
    """Largest distance between ``a`` and ``b`` at equal normalised parameters."""
    n = _count(n, a, b)
    return float(np.max(row_norms(_normalised(a, n) - _normalised(b, n))))


def estimate_point_distances(points: np.ndarray, curve: BSplineCurve, n: int | None = None) -> np.ndarray:
    """Distance of each point to the curve (dense polyline projection)."""
    n = _count(n, curve)
    return _to_polyline(np.asarray(points, dtype=float), _normalised(curve, n))


def _to_polyline(P: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """Distance of each point of ``P`` to the polyline ``Y``, in units of one
    power of two (exact), so that no square overflows."""
    s = magnitude_scale(np.r_[np.abs(P).max(initial=0.0), np.abs(Y).max(initial=0.0)])
    return _to_polyline_unit(P / s, Y / s) * s


def _to_polyline_unit(P: np.ndarray, Y: np.ndarray) -> np.ndarray:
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


def estimate_hausdorff_distance(a: BSplineCurve, b: BSplineCurve, n: int | None = None) -> float:
    """Two-sided geometric distance between two curves (see module doc)."""
    n = _count(n, a, b)
    A, B = _normalised(a, n), _normalised(b, n)
    return float(max(_to_polyline(A, B).max(), _to_polyline(B, A).max()))


class GridDistanceEstimate:
    """Sampled parametric distance from one reference curve, on a fixed grid.

    Called on a curve ``c`` it gives :math:`\\max_k \\lVert c(u_k) - C(u_k) \\rVert` over
    equally spaced parameters :math:`u_k` of the reference :math:`C`'s domain,
    with :math:`C(u_k)` computed once; ``c`` must be defined on that domain.

    Parameters
    ----------
    reference : BSplineCurve
        The curve :math:`C` every candidate is compared with.
    spans : int, optional
        Number of knot spans to resolve (:data:`SAMPLES_PER_SPAN` samples each,
        between 8192 and :data:`MAX_SAMPLES` in all); default the reference's
        own non-empty spans.  Pass the finer of the reference's and the
        candidates' span counts.

    Notes
    -----
    An estimate: the maximum between two grid points can exceed the sampled one
    (by :math:`O(h^2 \\lVert (c - C)'' \\rVert)`, with :math:`h` the grid step).
    The true parametric distance is an upper bound of the Hausdorff distance
    (each point :math:`c(u)` has :math:`C(u)` that close) and is how far each
    point of the curve moves.  For a certified bound see
    :mod:`sketchwb_core.distance_certified`.

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> line = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [4, 0]])
    >>> lifted = BSplineCurve(1, [0, 0, 1, 1], [[0, 0.5], [4, 0.5]])
    >>> GridDistanceEstimate(line)(lifted)
    0.5
    """

    def __init__(self, reference: BSplineCurve, spans: int | None = None):
        if spans is None:
            spans = np.unique(reference.knots).size - 1
        self.params = np.linspace(*reference.domain, _samples_for(int(spans)))
        self.samples = reference(self.params)

    def __call__(self, curve: BSplineCurve) -> float:
        """The estimate for ``curve`` (see the class doc)."""
        return float(np.max(row_norms(curve(self.params) - self.samples)))
