"""Curvature, arc length and curvature combs of B-spline curves (fairness by eye, thesis ch. 5).

For a regular curve :math:`r(u)` in the plane or in space the curvature vector is

.. math::

    \\kappa\\,N = \\frac{r'' \\lVert r' \\rVert^2 - r' (r' \\cdot r'')}{\\lVert r' \\rVert^4},
    \\qquad \\kappa = \\lVert \\kappa N \\rVert
    = \\frac{\\lVert r' \\times r'' \\rVert}{\\lVert r' \\rVert^3},

pointing to the centre of curvature; in the plane the *signed* curvature is
:math:`k = (x'y'' - y'x'') / \\lVert r' \\rVert^3` (positive where the curve turns left).
Rational curves are evaluated through the curve type's own rational derivatives.

A *curvature comb* draws at sample points :math:`r(u_i)` a tooth from the curve
to :math:`r(u_i) - s\\,\\kappa N(u_i)`: its length is the curvature times the scale
:math:`s` and it points away from the centre of curvature (the convention of CAD
systems), so that the envelope of the tooth tips shows curvature changes,
inflections (teeth change side) and curvature jumps at joins.  The thesis judges
its sketched curves by eye (figures 5.2-5.14); the comb makes that judgement
repeatable.

Any magnitude: the curve is divided by a power of two before its derivatives
are squared (exact: the curvature of :math:`r / s` is :math:`s\\kappa`), so curves
near ``1e300`` have their true (tiny) curvature, not an overflow.

References
----------
L. Chieppa, thesis (2009), ch. 5; M. P. do Carmo, *Differential Geometry of
Curves and Surfaces*, 1976, 1-5 (curvature of a parametrised curve).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from .bspline import BSplineCurve, CurveError, bounding_diagonal, magnitude_scale, row_norms, scale_back
from .checks import real_number, whole_number

__all__ = [
    "curvature_vector",
    "curvature",
    "signed_curvature",
    "arc_length",
    "Comb",
    "comb",
    "auto_scale",
    "AUTO_TOOTH_FRACTION",
    "AUTO_PERCENTILE",
    "extent",
    "MAX_TEETH",
    "MAX_SAMPLES",
    "MAX_ORDER",
]

#: :func:`auto_scale` makes the longest teeth this fraction of the selection's bounding-box diagonal.
AUTO_TOOTH_FRACTION = 0.2
#: ... "longest" meaning this percentile of the curvature over arc length (a spike does not count).
AUTO_PERCENTILE = 95.0
#: More teeth than this are refused (a comb is looked at, not integrated).
MAX_TEETH = 100_000
#: Newton steps refining the arc-length spacing of the teeth.
NEWTON_STEPS = 2
#: Below this speed (relative to the curve's extent per unit parameter) the curve is singular.
SPEED_REL_TOL = 1e-12
#: The most samples of the arc-length table (``dense``) and of :func:`extent` / :func:`auto_scale`.
MAX_SAMPLES = 1_000_000
#: The most Gauss-Legendre nodes an interval of :func:`arc_length` takes.
MAX_ORDER = 64


def _check_curve(curve: BSplineCurve) -> None:
    if not isinstance(curve, BSplineCurve):
        raise CurveError(f"curvature takes a BSplineCurve, got {type(curve).__name__}")
    if curve.degree < 2:
        # a polyline has zero curvature inside its spans and none defined at its corners
        return


def _params(curve: BSplineCurve, u) -> np.ndarray:
    try:
        x = np.atleast_1d(np.array(u, dtype=float))
    except (TypeError, ValueError):
        raise CurveError(f"parameters must be numbers, got {u!r}") from None
    if x.ndim != 1 or not np.all(np.isfinite(x)):
        raise CurveError("parameters must be a flat list of finite numbers")
    a, b = curve.domain
    tol = 1e-12 * max(1.0, abs(b - a))
    if x.size and (x.min() < a - tol or x.max() > b + tol):
        raise CurveError(f"parameters must lie in the curve's range [{a:g}, {b:g}]")
    return np.clip(x, a, b)


def _extent(curve: BSplineCurve) -> float:
    return bounding_diagonal(curve.poles)


def _unit(curve: BSplineCurve) -> tuple[BSplineCurve, float]:
    """``(curve / s, s)`` with ``s`` a power of two (exact)."""
    s = magnitude_scale(curve.poles)
    return curve.scaled(1.0 / s), s


def _derivatives(curve: BSplineCurve, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    d1 = np.asarray(curve(u, 1), dtype=float)
    if curve.degree >= 2:
        d2 = np.asarray(curve(u, 2), dtype=float)
    else:
        d2 = np.zeros_like(d1)
    speed = np.linalg.norm(d1, axis=1)
    a, b = curve.domain
    floor = SPEED_REL_TOL * max(_extent(curve), 1e-300) / max(b - a, 1e-300)
    bad = np.nonzero(speed <= floor)[0]
    if bad.size:
        raise CurveError(
            f"the curve is singular (zero speed) at u = {u[bad[0]]:g}; curvature is undefined there"
        )
    return d1, d2


def curvature_vector(curve: BSplineCurve, u) -> np.ndarray:
    """The curvature vector :math:`\\kappa N` at the parameters ``u`` (see the module doc).

    Parameters
    ----------
    curve : BSplineCurve
        Plane or space curve, polynomial or rational.
    u : float or array_like
        Parameters in the curve's range.

    Returns
    -------
    ndarray, shape (len(u), dim)
        :math:`\\kappa N`, pointing to the centre of curvature (0 on straight parts).

    Raises
    ------
    CurveError
        For parameters that are not finite or outside the range, and where the
        curve has zero speed (a cusp of the parametrisation).

    Notes
    -----
    :math:`\\kappa N = (r'' \\lVert r' \\rVert^2 - r' (r' \\cdot r'')) / \\lVert r' \\rVert^4`;
    the curvature comb of thesis ch. 5 draws it.

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> w = np.sqrt(0.5)
    >>> arc = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[2, 0], [2, 2], [0, 2]], [1, w, 1])   # radius 2
    >>> np.round(curvature_vector(arc, [0.5]), 12).tolist()   # at (sqrt 2, sqrt 2), towards the origin
    [[-0.353553390593, -0.353553390593]]
    """
    _check_curve(curve)
    x = _params(curve, u)
    unit, scale = _unit(curve)
    d1, d2 = _derivatives(unit, x)
    s2 = np.einsum("ij,ij->i", d1, d1)
    dot = np.einsum("ij,ij->i", d1, d2)
    return (d2 * s2[:, None] - d1 * dot[:, None]) / (s2**2)[:, None] / scale


def curvature(curve: BSplineCurve, u) -> np.ndarray:
    """Unsigned curvature :math:`\\kappa(u) \\ge 0` (plane or space curves).

    Parameters
    ----------
    curve : BSplineCurve
    u : float or array_like
        Parameters in the curve's range.

    Returns
    -------
    ndarray, shape (len(u),)
        :math:`\\kappa = \\lVert r' \\times r'' \\rVert / \\lVert r' \\rVert^3`.

    Raises
    ------
    CurveError
        As :func:`curvature_vector`.

    Notes
    -----
    The thesis (ch. 5) judges the sketched curves' fairness by their curvature.

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> parabola = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[-1, 1], [0, -1], [1, 1]])   # y = x**2
    >>> curvature(parabola, [0.5]).tolist()                                      # at the vertex
    [2.0]
    """
    return row_norms(curvature_vector(curve, u))


def signed_curvature(curve: BSplineCurve, u) -> np.ndarray:
    """Signed curvature of a plane curve: :math:`(x'y'' - y'x'') / \\lVert r' \\rVert^3`.

    A space curve whose poles all have the same ``z`` counts as a plane curve.

    Parameters
    ----------
    curve : BSplineCurve
        A curve in the XY plane.
    u : float or array_like
        Parameters in the curve's range.

    Returns
    -------
    ndarray, shape (len(u),)
        Positive where the curve turns left; a sign change is an inflection.

    Raises
    ------
    CurveError
        For a curve that leaves the XY plane, and as :func:`curvature_vector`.

    Notes
    -----
    The segmentation counts its sign changes (thesis 4.6); the comb shows them
    (thesis ch. 5).

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve, uniform_knots
    >>> s_curve = BSplineCurve(3, uniform_knots(1), [[0, 0], [1, 1], [2, -1], [3, 0]])
    >>> np.sign(signed_curvature(s_curve, [0.1, 0.9])).tolist()   # right, then left: one inflection
    [-1.0, 1.0]
    """
    _check_curve(curve)
    if curve.dim == 3:
        z = curve.poles[:, 2]
        if np.ptp(z) > 1e-12 * max(_extent(curve), 1e-300):
            raise CurveError("signed curvature needs a plane curve (in the XY plane); use curvature()")
    x = _params(curve, u)
    unit, scale = _unit(curve)
    d1, d2 = _derivatives(unit, x)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    return cross / np.linalg.norm(d1[:, :2], axis=1) ** 3 / scale


def arc_length(curve: BSplineCurve, u, order: int = 8) -> np.ndarray:
    """Arc length from the curve's start to each parameter of ``u`` (increasing).

    Parameters
    ----------
    curve : BSplineCurve
    u : array_like
        Increasing parameters in the curve's range.
    order : int
        Gauss-Legendre nodes per interval, 1 .. :data:`MAX_ORDER`.

    Returns
    -------
    ndarray, shape (len(u),)
        :math:`s(u) = \\int_a^u \\lVert r'(v) \\rVert dv`.

    Raises
    ------
    CurveError
        For parameters that are not finite, outside the range or decreasing,
        and an order out of range.

    Notes
    -----
    Gauss-Legendre quadrature of :math:`\\lVert r' \\rVert` with ``order`` nodes on
    each interval between consecutive values of ``u`` and the knots (exact to
    rounding for polynomial speed of degree below ``2 * order``; the speed of a
    B-spline is smooth inside its spans).  The comb's teeth are spaced by it
    (thesis ch. 5).

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> line = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [3, 4]])
    >>> [float(round(s, 12)) for s in arc_length(line, [0.5, 1.0])]
    [2.5, 5.0]
    """
    order = whole_number(order, "the quadrature order", 1, MAX_ORDER)
    x = _params(curve, u)
    if x.size and np.any(np.diff(x) < 0):
        raise CurveError("arc_length takes increasing parameters")
    a, b = curve.domain
    br = np.union1d(np.union1d(x, np.unique(curve.knots)), [a])
    br = br[(br >= a) & (br <= b)]
    g, w = np.polynomial.legendre.leggauss(order)
    lo, hi = br[:-1, None], br[1:, None]
    nodes = ((lo + hi) / 2 + (hi - lo) / 2 * g).ravel()
    weights = ((hi - lo) / 2 * w).ravel()
    if nodes.size == 0:
        return np.zeros(x.size)
    unit, scale = _unit(curve)  # lengths of the unit curve, scaled at the end (no speed overflows)
    speed = np.linalg.norm(np.asarray(unit(nodes, 1), dtype=float), axis=1)
    pieces = (speed * weights).reshape(-1, order).sum(axis=1)
    cum = np.r_[0.0, np.cumsum(pieces)]
    return scale_back(cum[np.searchsorted(br, x)], scale, "the arc length")


@dataclass(frozen=True, eq=False)
class Comb:
    """A curvature comb: teeth from ``base[i]`` to ``tips[i]``.

    Attributes
    ----------
    params : ndarray (n,)
        Curve parameters of the teeth (equally spaced in arc length).
    base, tips : ndarray (n, dim)
        Curve points and tooth ends :math:`r - s\\,\\kappa N`.
    curvature : ndarray (n,)
        :math:`\\kappa` (unsigned) at the teeth.
    arc_length : ndarray (n,)
        Arc length of each tooth's base from the curve's start.
    scale : float
        The scale :math:`s` used (length per unit curvature).
    """

    params: np.ndarray
    base: np.ndarray
    tips: np.ndarray
    curvature: np.ndarray
    arc_length: np.ndarray
    scale: float


def _arc_params(curve: BSplineCurve, n: int, dense: int) -> tuple[np.ndarray, np.ndarray]:
    """``n`` parameters equally spaced in arc length (inverse of a dense table)."""
    a, b = curve.domain
    grid = np.linspace(a, b, max(dense, n))
    s = arc_length(curve, grid)
    if s[-1] <= 0:
        raise CurveError("the curve has zero length")
    target = np.linspace(0.0, s[-1], n)
    u = np.interp(target, s, grid)
    for _ in range(NEWTON_STEPS):  # ds/du = |r'(u)|
        speed = row_norms(np.asarray(curve(u, 1), dtype=float))
        step = np.divide(arc_length(curve, u) - target, speed, out=np.zeros_like(u), where=speed > 0)
        u = np.maximum.accumulate(np.clip(u - step, a, b))
    return u, target


def comb(curve: BSplineCurve, n_teeth: int = 200, scale: float = 1.0, dense: int = 2049) -> Comb:
    """Curvature comb of ``curve`` with ``n_teeth`` teeth equally spaced in arc length.

    Parameters
    ----------
    curve : BSplineCurve
        Plane or space curve, polynomial or rational.
    n_teeth : int
        Number of teeth (2 .. :data:`MAX_TEETH`), both ends included.
    scale : float
        Tooth length per unit curvature (model units squared); see :func:`auto_scale`.
    dense : int
        Samples of the arc-length table the teeth are placed by, 2 .. :data:`MAX_SAMPLES`.

    Returns
    -------
    Comb
        Parameters, base points, tips, curvature and arc length of the teeth.

    Raises
    ------
    CurveError
        For a tooth count that is not a whole number in 2 .. :data:`MAX_TEETH`,
        a table size out of range, a scale that is not a finite number, a
        curve of zero length or with zero speed.

    Notes
    -----
    Tooth :math:`i` runs from :math:`r(u_i)` to :math:`r(u_i) - s\\,\\kappa N(u_i)`:
    away from the centre of curvature, as CAD systems draw it.  The thesis
    judges its curves by eye (ch. 5, figures 5.2-5.14); the comb makes that
    repeatable.

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> w = np.sqrt(0.5)
    >>> arc = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[2, 0], [2, 2], [0, 2]], [1, w, 1])
    >>> c = comb(arc, 5, scale=1.0)
    >>> np.allclose(c.curvature, 0.5), np.allclose(np.linalg.norm(c.tips, axis=1), 2.5)
    (True, True)
    """
    _check_curve(curve)
    n = whole_number(n_teeth, "the number of teeth", 2, MAX_TEETH)
    s = real_number(scale, "the comb scale")
    dense = whole_number(dense, "the arc-length table size", 2, MAX_SAMPLES)
    u, length = _arc_params(curve, n, dense)
    kN = curvature_vector(curve, u)
    base = np.asarray(curve(u), dtype=float)
    return Comb(
        params=u,
        base=base,
        tips=base - s * kN,
        curvature=row_norms(kN),
        arc_length=length,
        scale=s,
    )


def _bbox(curves: Sequence[BSplineCurve], samples: int) -> tuple[np.ndarray, np.ndarray]:
    lo = hi = None
    for c in curves:
        P = np.asarray(c(np.linspace(*c.domain, samples)), dtype=float)
        lo = P.min(axis=0) if lo is None else np.minimum(lo, P.min(axis=0))
        hi = P.max(axis=0) if hi is None else np.maximum(hi, P.max(axis=0))
    return lo, hi


def extent(curves: Sequence[BSplineCurve], samples: int = 513) -> float:
    """Diagonal of the curves' bounding box (sampled, so it is the curves' box, not the poles').

    Parameters
    ----------
    curves : sequence of BSplineCurve
    samples : int
        Equally spaced parameters sampled on each curve, 2 .. :data:`MAX_SAMPLES`.

    Returns
    -------
    float
        The diagonal :math:`D` that :func:`auto_scale` scales the teeth to.

    Raises
    ------
    CurveError
        For an empty sequence or a sample count out of range.

    Notes
    -----
    The size the comb of the thesis's fairness check (ch. 5) is scaled to.

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> up = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [3, 4]])
    >>> down = BSplineCurve(1, [0, 0, 1, 1], [[3, 4], [6, 0]])
    >>> round(extent([up, down]), 6)   # the box (0, 0)-(6, 4)
    7.211103
    """
    if not curves:
        raise CurveError("extent needs at least one curve")
    samples = whole_number(samples, "the number of samples", 2, MAX_SAMPLES)
    lo, hi = _bbox(curves, samples)
    return bounding_diagonal(np.vstack([lo, hi]))


def auto_scale(curves: Sequence[BSplineCurve], samples: int = 513, fraction: float = AUTO_TOOTH_FRACTION,
               percentile: float = AUTO_PERCENTILE) -> float:
    r"""Default comb scale: the longest teeth are ``fraction`` of the selection's size.

    With :math:`D` the diagonal of the curves' bounding box and :math:`\kappa_q`
    the ``percentile`` of the curvature over the curves' total arc length
    (``samples`` teeth per curve, equally spaced in arc length, all curves
    pooled), the scale is

    .. math::

        s = f\,D / \kappa_q ,

    so that a tooth (length :math:`s\kappa`) at curvature :math:`\kappa_q` is
    :math:`f D` long.  A percentile instead of the maximum keeps a short
    curvature spike (a tight hook, under :math:`100 - q` % of the length) from
    shrinking the whole comb; its own teeth are then longer than :math:`f D`.
    Curves straight but for such a short bend take the largest curvature.
    A circle of radius :math:`r`: :math:`\kappa = 1/r`, :math:`D = 2\sqrt2\,r`,
    every tooth :math:`f D = 0.2 \cdot 2\sqrt2\,r \approx 0.57\,r`.

    Straight curves (no curvature anywhere) get scale 1.

    Parameters
    ----------
    curves : sequence of BSplineCurve
        The selection the comb is drawn on.
    samples : int
        Teeth per curve the curvature is sampled at, 2 .. :data:`MAX_TEETH`.
    fraction : float
        :math:`f`, a finite number > 0.
    percentile : float
        :math:`q`, in (0, 100].

    Returns
    -------
    float
        The scale :math:`s` for :func:`comb`.

    Raises
    ------
    CurveError
        For an empty selection or bad ``fraction`` / ``percentile``.

    Notes
    -----
    The comb is the thesis's fairness check by eye (ch. 5) made repeatable.

    Examples
    --------
    A quarter circle of radius 5: :math:`D = 5\sqrt2`, :math:`\kappa = 0.2`,
    so :math:`s = 0.2 D / 0.2 = D`:

    >>> from sketchwb_core.bspline import BSplineCurve
    >>> quarter = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[5, 0], [5, 5], [0, 5]], [1, 0.5 ** 0.5, 1])
    >>> round(auto_scale([quarter]), 6), round(5 * 2 ** 0.5, 6)
    (7.071068, 7.071068)
    >>> auto_scale([BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [3, 4]])])   # straight: scale 1
    1.0
    """
    if not curves:
        raise CurveError("auto_scale needs at least one curve")
    samples = whole_number(samples, "the number of samples", 2, MAX_TEETH)
    fraction = real_number(fraction, "auto_scale: fraction", 0.0)
    percentile = real_number(percentile, "auto_scale: percentile", 0.0, 100.0)
    if not (0 < fraction and 0 < percentile <= 100):
        raise CurveError(f"auto_scale: fraction must be > 0 and percentile in (0, 100], got {fraction!r}, {percentile!r}")
    ks = []
    for c in curves:
        _check_curve(c)
        u, _ = _arc_params(c, samples, 2 * samples + 1)
        ks.append(curvature(c, u))
    k = np.concatenate(ks)  # equal arc-length steps per curve: weight each sample by its curve's step
    w = np.concatenate([np.full(kk.size, arc_length(c, [c.domain[1]])[0] / kk.size) for kk, c in zip(ks, curves)])
    order = np.argsort(k)
    cw = np.cumsum(w[order])
    kq = float(k[order][min(np.searchsorted(cw, percentile / 100 * cw[-1]), k.size - 1)])
    D = extent(curves, samples)
    tiny = 1e-9 / max(D, 1e-300)  # curvature radius a billion times the size: straight
    if kq <= tiny:  # straight but for a short bend (under 100 - q % of the length): the bend sets it
        kq = float(k.max())
    if kq <= tiny or D <= 0:
        return 1.0
    return fraction * D / kq
