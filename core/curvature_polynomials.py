"""Exact polynomial forms of a B-spline curve's curvature derivative, zeros and speed on each span.

A fairness measure counts where the curvature turns and where it changes sign
(thesis ch. 5).  Sampling would count noise; here every question is put as
"where does this polynomial change sign on this span", and answered with its
real roots.

The polynomials
---------------
With the homogeneous form :math:`X(u), W(u)` of a (rational) curve on one span
(:math:`W = 1` for a polynomial curve), :math:`r = X / W` and

.. math::

    A = X'W - XW', \\quad B = A'W - 2AW', \\quad C = B'W - 3BW'

are polynomials with :math:`r' = A / W^2`, :math:`r'' = B / W^3`,
:math:`r''' = C / W^4`.  Then the signed curvature of a plane curve is
:math:`k = W (A \\times B) / |A|^3`, and

.. math::

    \\operatorname{sign} k' = \\operatorname{sign}\\big((A \\times C)|A|^2 - 3 (A \\times B)(A \\cdot B)\\big),

in space :math:`\\operatorname{sign} (\\kappa^2)' = \\operatorname{sign}\\big(((A \\times B) \\cdot (A \\times C))|A|^2
- 3 |A \\times B|^2 (A \\cdot B)\\big)` and :math:`\\operatorname{sign} \\tau = \\operatorname{sign} \\det(A, B, C)`.
Every quantity is computed on the span's local parameter :math:`t \\in [-1, 1]`
(curvature does not depend on the parametrisation); callers divide the curve by
a power of two first (:func:`~sketchwb_core.bspline.magnitude_scale`, exact) so
that no product overflows.

Roots: the power coefficients on :math:`t \\in [-1, 1]` are turned into
Chebyshev coefficients (one matrix per degree), trimmed of rounding-level
leading terms, and the eigenvalues of the colleague matrix
(:func:`numpy.polynomial.chebyshev.chebroots`) give the roots (and, for a
complex pair close to the real axis, a seed on each side of it: a close pair of
real roots can come out that way), polished by short Newton steps on the exact
polynomial.  A polynomial whose coefficients
are below :data:`ZERO_POLY` of the size of its terms (a circle's curvature
derivative, computed in floating point) is treated as zero: no roots.

References
----------
L. Chieppa, thesis (2009), ch. 5; M. P. do Carmo, *Differential Geometry of
Curves and Surfaces*, 1976, 1-5; L. N. Trefethen, *Approximation Theory and
Approximation Practice*, 2013, ch. 18 (roots by the colleague matrix).
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.polynomial import chebyshev as _cheb

from .bspline import BSplineCurve, CurveError

__all__ = ["SpanPolynomials", "real_roots", "ZERO_POLY", "IMAG_TOL"]

#: A span polynomial whose coefficients are below this fraction of its terms' size is zero.
ZERO_POLY = 1e-11
#: Complex roots with a larger imaginary part (relative) are not real.
IMAG_TOL = 1e-4
#: ... but up to this one they seed Newton's method on both sides (a close pair of real roots).
NEAR_REAL = 0.05
#: Newton steps polishing every root, each at most this long (in t).
NEWTON_STEPS = 6
MAX_POLISH = 1e-3


def _mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Product of polynomials stored as ``(degree + 1, spans)`` coefficient columns."""
    out = np.zeros((a.shape[0] + b.shape[0] - 1, a.shape[1]))
    for i in range(a.shape[0]):
        out[i : i + b.shape[0]] += a[i] * b
    return out


def _der(a: np.ndarray) -> np.ndarray:
    if a.shape[0] == 1:
        return np.zeros_like(a)
    return a[1:] * np.arange(1, a.shape[0])[:, None]


def _add(a: np.ndarray, b: np.ndarray, sb: float = 1.0) -> np.ndarray:
    n = max(a.shape[0], b.shape[0])
    out = np.zeros((n, a.shape[1]))
    out[: a.shape[0]] += a
    out[: b.shape[0]] += sb * b
    return out


def _dot(u: list, v: list) -> np.ndarray:
    out = _mul(u[0], v[0])
    for a, b in zip(u[1:], v[1:]):
        out = _add(out, _mul(a, b))
    return out


def _cross3(u: list, v: list) -> list:
    return [_add(_mul(u[1], v[2]), _mul(u[2], v[1]), -1.0),
            _add(_mul(u[2], v[0]), _mul(u[0], v[2]), -1.0),
            _add(_mul(u[0], v[1]), _mul(u[1], v[0]), -1.0)]


class SpanPolynomials:
    """The polynomials of the module documentation for every span of one curve.

    Parameters
    ----------
    curve : BSplineCurve
        Polynomial or rational, 2-D (``planar``) or 3-D (not ``planar``).
    planar : bool
        Plane curve: signed curvature; else unsigned curvature and torsion.

    Attributes
    ----------
    breaks, mid, half : ndarray
        Distinct knots, span midpoints and half widths (:math:`u = mid + half\\,t`).
    dk, dk_size : ndarray (degree + 1, spans), (spans,)
        Power coefficients in :math:`t` of the polynomial with the sign of the
        curvature's derivative, and the size of its terms (for :func:`real_roots`).
    zero, zero_size
        The same for :math:`A \\times B` (plane: the sign of the curvature) or
        :math:`\\det(A, B, C)` (space: the sign of the torsion).
    slow, slow_size
        The same for :math:`A \\cdot A' = \\tfrac12 (|A|^2)'`: the speed's stationary points.
    """

    def __init__(self, curve: BSplineCurve, planar: bool):
        self.curve = curve
        x = np.unique(curve.knots)
        self.breaks = x
        self.mid = 0.5 * (x[:-1] + x[1:])
        self.half = 0.5 * (x[1:] - x[:-1])
        p = curve.degree
        rational = curve.weights is not None
        spl = curve._spline(rational)
        cols = []
        fact = 1.0
        for j in range(p + 1):
            cols.append(np.asarray(spl(self.mid, j), dtype=float) * (self.half[:, None] ** j / fact))
            fact *= j + 1
        H = np.stack(cols)  # (p + 1, spans, dim [+ 1])
        dim = curve.dim
        X = [H[:, :, i] for i in range(dim)]
        if rational:
            W = H[:, :, dim]
            dW = _der(W)
            A = [_add(_mul(_der(c), W), _mul(c, dW), -1.0) for c in X]
            B = [_add(_mul(_der(c), W), _mul(c, dW), -2.0) for c in A]
            C = [_add(_mul(_der(c), W), _mul(c, dW), -3.0) for c in B]
        else:
            W = np.ones((1, self.mid.size))
            A = [_der(c) for c in X]
            B = [_der(c) for c in A]
            C = [_der(c) for c in B]
        self.X, self.W, self.A, self.B = X, W, A, B
        AA = _dot(A, A)
        AB = _dot(A, B)
        l1 = lambda a: np.abs(a).sum(axis=0)  # noqa: E731  (bounds |a(t)| on [-1, 1])
        if planar:
            AxB = [_mul(A[0], B[1]), _mul(A[1], B[0])]
            AxC = [_mul(A[0], C[1]), _mul(A[1], C[0])]
            K = _add(AxB[0], AxB[1], -1.0)
            T1, T2 = _mul(_add(AxC[0], AxC[1], -1.0), AA), _mul(K, AB)
            self.zero = K  # A x B: the sign of the curvature
            self.zero_size = l1(AxB[0]) + l1(AxB[1])
        else:
            AxB = _cross3(A, B)
            AxC = _cross3(A, C)
            T1, T2 = _mul(_dot(AxB, AxC), AA), _mul(_dot(AxB, AxB), AB)
            self.zero = _dot(AxB, C)  # det(A, B, C): the sign of the torsion
            self.zero_size = sum(l1(a) * l1(c) for a, c in zip(AxB, C))
        dA = [_der(a) for a in A]
        self.slow = _dot(A, dA)  # d|A|^2 / 2: where the speed (times W^2) is least
        self.slow_size = sum(l1(a) * l1(d) for a, d in zip(A, dA))
        self.dk = _add(T1, T2, -3.0)  # the sign of the curvature's derivative
        self.dk_size = l1(T1) + 3.0 * l1(T2)
        self.planar = planar

    @property
    def n(self) -> int:
        return int(self.mid.size)

    def u(self, j: int, t: np.ndarray) -> np.ndarray:
        return self.mid[j] + self.half[j] * t

    def values(self, j: int, t: np.ndarray) -> dict:
        """Curvature, speed and the root-size scales at local parameters ``t`` of span ``j``."""
        V = np.vander(t, max(a.shape[0] for a in self.A + self.B + [self.W]), increasing=True)
        ev = lambda a: V[:, : a.shape[0]] @ a[:, j]  # noqa: E731
        A = np.stack([ev(a) for a in self.A], axis=1)
        B = np.stack([ev(b) for b in self.B], axis=1)
        W = ev(self.W)
        sA = np.linalg.norm(A, axis=1)
        if self.planar:
            cr = A[:, 0] * B[:, 1] - A[:, 1] * B[:, 0]
        else:
            cr = np.linalg.norm(np.cross(A, B), axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            k = W * cr / sA**3
        return {"k": k, "speed": sA / W**2, "tangent": A}


@functools.lru_cache(maxsize=None)
def _to_chebyshev(n: int) -> np.ndarray:
    """The matrix taking ``n`` power-basis coefficients to Chebyshev coefficients (``numpy``'s ``poly2cheb``)."""
    M = np.zeros((n, n))
    for i in range(n):
        col = _cheb.poly2cheb(np.eye(n)[i])
        M[: col.size, i] = col
    return M


def real_roots(c: np.ndarray, size: float) -> np.ndarray:
    """Real roots in ``(-1, 1)`` of the power-basis polynomial ``c``.

    Parameters
    ----------
    c : ndarray
        Coefficients, lowest degree first.
    size : float
        The size of the terms ``c`` was computed from: if its coefficients sum
        to less than :data:`ZERO_POLY` times that, it is zero (no roots).

    Returns
    -------
    ndarray
        Sorted distinct roots (double roots may come once or twice as close values).

    Raises
    ------
    CurveError
        For coefficients that are not finite (derivatives that overflowed).

    Examples
    --------
    >>> real_roots(np.array([-0.25, 0.0, 1.0]), 1.0).round(12).tolist()   # t**2 - 1/4
    [-0.5, 0.5]
    """
    if not np.all(np.isfinite(c)):
        raise CurveError("the curve's derivatives overflow; its curvature cannot be analysed")
    total = float(np.abs(c).sum())
    if total <= ZERO_POLY * size or total == 0.0:
        return np.empty(0)
    ch = _to_chebyshev(c.size) @ c
    ch = _cheb.chebtrim(ch, 1e-14 * float(np.abs(ch).max()))
    if ch.size <= 1:
        return np.empty(0)
    r = _cheb.chebroots(ch)
    size_im = np.abs(r.imag) / (1.0 + np.abs(r.real))
    real = r[size_im <= IMAG_TOL].real
    pairs = r[(size_im > IMAG_TOL) & (size_im <= NEAR_REAL)]
    # a close pair of real roots can come out as a complex pair: seeds on both sides of it
    paired = (pairs.real[:, None] + np.abs(pairs.imag)[:, None] * np.array([-1.0, 1.0])).ravel()
    real, paired = real[np.abs(real) < 1.0], paired[np.abs(paired) < 1.0]
    t = np.r_[real, paired]
    if t.size == 0:
        return t
    dch = _cheb.chebder(ch)
    step = np.zeros_like(t)
    for _ in range(NEWTON_STEPS):  # Newton on the exact polynomial (Chebyshev form), small steps only
        f, g = _cheb.chebval(t, ch), _cheb.chebval(t, dch)
        step = np.divide(f, g, out=np.zeros_like(f), where=np.abs(g) > 0)
        step[np.abs(step) > MAX_POLISH] = 0.0  # a long step means rounding noise: keep the eigenvalue
        t = np.clip(t - step, -1.0, 1.0)
    f = np.abs(_cheb.chebval(t, ch))
    converged = (np.abs(step) <= 1e-10) & (f <= 1e-8 * float(np.abs(ch).sum()))
    keep = np.r_[np.ones(real.size, bool), converged[real.size:]]  # a seed of a pair counts once converged
    t = t[keep & (np.abs(t) < 1.0)]
    return np.unique(t)
