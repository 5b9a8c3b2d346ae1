"""The one curve value type of sketchwb: a clamped B-spline curve.

Every operation of the project takes a :class:`BSplineCurve` and returns a new
one; nothing mutates a curve in place.  Evaluation goes through
:class:`scipy.interpolate.BSpline` (one spline per curve, all coordinates at
once), rational curves through the homogeneous form.

The JSON form, read and written by the command line::

    {"degree": 3, "knots": [full knot vector], "poles": [[x, y], ...]}

with an optional ``"weights"`` list for rational curves.

Magnitudes
----------
Coordinates anywhere in the floating-point range are accepted.  Operations
that square distances first divide by :func:`magnitude_scale` (a power of two,
so the division is exact and a result at ``2**k`` times the size is exactly
``2**k`` times the result), and measure sizes with :func:`bounding_diagonal`
and :func:`row_norms`, which do not overflow for coordinates near ``1e308``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.interpolate import BSpline

__all__ = [
    "BSplineCurve",
    "CurveError",
    "uniform_knots",
    "clamped_knots",
    "magnitude_scale",
    "extreme_scale",
    "row_norms",
    "bounding_diagonal",
    "require_finite",
    "scale_back",
    "POINT_REL_TOL",
    "KNOT_LIMIT",
    "homogeneous_scale",
]

#: A curve whose poles all lie within this fraction of their magnitude of each
#: other is a single point (:meth:`BSplineCurve.is_point`): closer than that,
#: their differences are rounding.
POINT_REL_TOL = 1e-12
#: The smallest normal float: knot spans below it cannot be divided by.
_TINY = float(np.finfo(float).tiny)
#: The largest knot magnitude a curve may have, and one over the shortest
#: parameter range.  Integrals over the parameter (refits, L1 errors, certified
#: distances) multiply spans by coordinates and their squares, derivatives divide
#: by the spans; with knots near 1e300 or a range of 1e-300 those overflow.  No
#: CAD system uses such parameters: a curve with them is refused up front
#: (reparametrise it first, :meth:`BSplineCurve.reparametrized`), not failed half-way.
KNOT_LIMIT = 1e30
#: Poles times weights (the homogeneous form) must stay below ``2**_HOMOGENEOUS_EXP``
#: with weights scaled into ``2**±_HOMOGENEOUS_EXP`` (:func:`_weight_scale`).
_HOMOGENEOUS_EXP = 1000


class CurveError(ValueError):
    """Raised for invalid curves and for input an operation cannot take."""


def uniform_knots(n_spans: int, degree: int = 3, a: float = 0.0, b: float = 1.0) -> np.ndarray:
    """Full clamped knot vector with ``n_spans`` equal spans on ``[a, b]``.

    For the multiresolution levels ``n_spans = 2**j`` (``2**j + 3`` cubic poles).
    """
    if n_spans < 1:
        raise CurveError(f"a knot vector needs at least one span, got {n_spans}")
    inner = np.linspace(a, b, n_spans + 1)
    return np.concatenate([np.full(degree, a), inner, np.full(degree, b)])


def clamped_knots(breaks: Sequence[float], degree: int = 3) -> np.ndarray:
    """Full clamped knot vector from strictly increasing break points."""
    br = np.asarray(breaks, dtype=float)
    return np.concatenate([np.full(degree, br[0]), br, np.full(degree, br[-1])])


def magnitude_scale(values: Any) -> float:
    """A power of two ``s`` with ``max |values| / s`` in ``[1, 2)`` (1.0 for zeros or no values;
    ``2**-1022`` for subnormal ones, so that ``1 / s`` stays finite).

    Dividing by ``s`` is exact (it only changes exponents), so a computation
    done on ``values / s`` and multiplied back by ``s`` gives the same numbers
    as one on ``values``, without overflow when they are squared.  Non-finite
    entries are ignored.

    Examples
    --------
    >>> magnitude_scale([3.0, -5.0]), magnitude_scale([0.0]), magnitude_scale([1e300]) == 2.0**996
    (4.0, 1.0, True)
    """
    a = np.abs(np.asarray(values, dtype=float))
    a = a[np.isfinite(a)]
    m = float(a.max()) if a.size else 0.0
    if m == 0.0:
        return 1.0
    # at least 2**-1022: below it (subnormal values) 1 / s would overflow
    return math.ldexp(1.0, max(math.frexp(m)[1] - 1, -1022))


#: :func:`extreme_scale`: magnitudes within ``2**±200`` are worked on as they are.
EXTREME_MAGNITUDE = 2.0**200


def extreme_scale(*curves: "BSplineCurve") -> float:
    """:func:`magnitude_scale` of the curves' poles when it lies beyond ``2**±200``, else 1.

    For computations that square distances (``1e300**2`` overflows,
    ``1e-300**2`` underflows): dividing the curves by this power of two is
    exact, and lengths computed on the quotients times it are those of the
    curves; ordinary curves (the factor 1) are not touched at all.
    """
    s = magnitude_scale(np.concatenate([np.ravel(c.poles) for c in curves]))
    return s if not 1.0 / EXTREME_MAGNITUDE <= s <= EXTREME_MAGNITUDE else 1.0


def row_norms(vectors: Any) -> np.ndarray:
    """Euclidean norms of the rows of ``vectors`` (shape ``(n, d)``), without overflow.

    Examples
    --------
    >>> (row_norms([[3.0, 4.0], [0.0, 0.0]]) * 2.0**900).tolist() == row_norms([[3 * 2.0**900, 4 * 2.0**900], [0, 0]]).tolist()
    True
    """
    v = np.asarray(vectors, dtype=float)
    if v.size == 0:
        return np.zeros(v.shape[:-1])
    s = magnitude_scale(v)
    return np.linalg.norm(v / s, axis=-1) * s


def bounding_diagonal(points: Any) -> float:
    """Diagonal of the axis-aligned bounding box of ``points`` (shape ``(n, d)``), without overflow.

    ``inf`` only when the diagonal itself exceeds the floating-point range.
    """
    P = np.asarray(points, dtype=float)
    if P.size == 0:
        return 0.0
    s = magnitude_scale(P)
    Q = P / s
    return float(np.linalg.norm(Q.max(axis=0) - Q.min(axis=0))) * s


def scale_back(values: Any, scale: float, what: str) -> np.ndarray:
    """``values * scale`` for a result computed on data divided by ``scale``;
    a :class:`CurveError` (not a numpy overflow warning) when it leaves the
    floating-point range."""
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.asarray(values, dtype=float) * float(scale)
    return require_finite(out, what)


def require_finite(values: Any, what: str) -> np.ndarray:
    """``values`` as an array, or a :class:`CurveError` when any is NaN or infinite.

    The last check of a computation: an overflow inside numpy is only a
    warning, and its result must not be passed on as a number.
    """
    a = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(a)):
        raise CurveError(
            f"{what} is not finite (the computation overflowed: coordinates near the "
            f"floating-point limit, about 1e308, cannot be processed)"
        )
    return a


@dataclass(frozen=True, eq=False)
class BSplineCurve:
    """A clamped B-spline curve in the plane or in space.

    Parameters
    ----------
    degree : int
        Polynomial degree ``p >= 1``.
    knots : array_like, shape (n + p + 1,)
        Full, non-decreasing knot vector, clamped: the first and the last knot
        each repeated ``p + 1`` times.  Any parameter range ``[a, b]``.
    poles : array_like, shape (n, 2) or (n, 3)
        Control points.
    weights : array_like, shape (n,), optional
        Positive weights of a rational curve; ``None`` for a polynomial one.

    Notes
    -----
    Validation happens here, once; :meth:`construct_fast` skips it for
    internal, trusted paths (as scipy's ``BSpline.construct_fast``).
    """

    degree: int
    knots: np.ndarray
    poles: np.ndarray
    weights: np.ndarray | None = None

    def __init__(self, degree: int, knots: Any, poles: Any, weights: Any = None):
        try:
            p = int(degree)
        except (TypeError, ValueError, OverflowError):
            raise CurveError(f"degree must be an integer, got {degree!r}") from None
        if p != degree or p < 1:
            raise CurveError(f"degree must be an integer >= 1, got {degree!r}")
        t = _as_float_array(knots, "knots")
        c = _as_float_array(poles, "poles")
        if t.ndim != 1:
            raise CurveError(f"knots must be a flat list, got an array of shape {t.shape}")
        if c.ndim != 2 or c.shape[1] not in (2, 3):
            raise CurveError(f"poles must have shape (n, 2) or (n, 3), got {c.shape}")
        n = c.shape[0]
        if n < p + 1:
            raise CurveError(f"a degree-{p} curve needs at least {p + 1} poles, got {n}")
        if t.size != n + p + 1:
            raise CurveError(
                f"need len(knots) == len(poles) + degree + 1 = {n + p + 1}, got {t.size} knots"
            )
        if np.any(np.diff(t) < 0):
            i = int(np.argmax(np.diff(t) < 0))
            raise CurveError(f"knots must be non-decreasing; knot {i + 1} ({t[i + 1]}) < knot {i} ({t[i]})")
        if not (np.all(t[: p + 1] == t[0]) and np.all(t[-p - 1 :] == t[-1])):
            raise CurveError(
                f"knots must be clamped: the first and last knot each repeated degree + 1 = {p + 1} times"
            )
        if t[-1] <= t[0]:
            raise CurveError(f"the parameter range is empty: [{t[0]}, {t[-1]}]")
        if max(abs(float(t[0])), abs(float(t[-1]))) > KNOT_LIMIT:
            raise CurveError(
                f"knots must lie within +-{KNOT_LIMIT:g}, got the parameter range [{t[0]:g}, {t[-1]:g}] "
                f"(integrals over such a range overflow): reparametrise the curve, e.g. to [0, 1]"
            )
        spans = np.diff(t)
        if np.any((spans > 0) & (spans < _TINY)):
            raise CurveError(
                f"knot spans must be 0 or at least {_TINY:.3g} (the smallest normal float); a curve "
                f"cannot be evaluated on a span of {spans[(spans > 0) & (spans < _TINY)].min():.3g}"
            )
        if t[-1] - t[0] < 1.0 / KNOT_LIMIT:
            raise CurveError(
                f"the parameter range [{t[0]:g}, {t[-1]:g}] is shorter than {1.0 / KNOT_LIMIT:g} (derivatives "
                f"over such a range overflow): reparametrise the curve, e.g. to [0, 1]"
            )
        mult = _max_interior_multiplicity(t, p)
        if mult > p:
            raise CurveError(f"an interior knot has multiplicity {mult} > degree {p}")
        w = None
        if weights is not None:
            w = _as_float_array(weights, "weights")
            if w.shape != (n,):
                raise CurveError(f"weights must have one value per pole ({n}), got shape {w.shape}")
            if np.any(w <= 0):
                raise CurveError("weights must be positive")
            _check_homogeneous_range(w, c)
        object.__setattr__(self, "degree", p)
        object.__setattr__(self, "knots", _frozen(t))
        object.__setattr__(self, "poles", _frozen(c))
        object.__setattr__(self, "weights", None if w is None else _frozen(w))

    @classmethod
    def construct_fast(
        cls, degree: int, knots: np.ndarray, poles: np.ndarray, weights: np.ndarray | None = None
    ) -> "BSplineCurve":
        """Build without validation; for trusted internal paths only."""
        self = object.__new__(cls)
        object.__setattr__(self, "degree", int(degree))
        object.__setattr__(self, "knots", _frozen(np.asarray(knots, dtype=float)))
        object.__setattr__(self, "poles", _frozen(np.asarray(poles, dtype=float)))
        object.__setattr__(
            self, "weights", None if weights is None else _frozen(np.asarray(weights, dtype=float))
        )
        return self

    # ------------------------------------------------------------------ facts
    @property
    def n_poles(self) -> int:
        return int(self.poles.shape[0])

    @property
    def dim(self) -> int:
        return int(self.poles.shape[1])

    @property
    def domain(self) -> tuple[float, float]:
        return float(self.knots[0]), float(self.knots[-1])

    @property
    def is_rational(self) -> bool:
        """True when the weights are given and not all equal."""
        return self.weights is not None and bool(np.ptp(self.weights) > 0)

    @property
    def extent(self) -> float:
        """Diagonal of the poles' bounding box (the curve lies in their convex hull)."""
        return bounding_diagonal(self.poles)

    def is_point(self, rel_tol: float = POINT_REL_TOL) -> bool:
        """True when every pole lies within ``rel_tol`` of the poles' magnitude of
        the others: the whole curve is one point (up to rounding)."""
        return bool(self.extent <= rel_tol * magnitude_scale(self.poles))

    def unique_knots(self) -> tuple[np.ndarray, np.ndarray]:
        """Distinct knot values and their multiplicities (the OCC / FreeCAD form)."""
        vals, mults = np.unique(self.knots, return_counts=True)
        return vals, mults

    def require_polynomial(self, operation: str) -> "BSplineCurve":
        """Return the curve without weights, or refuse a rational one clearly."""
        if self.is_rational:
            raise CurveError(
                f"{operation} works on non-rational B-splines only; this curve is rational "
                "(its weights differ). Approximate it by a non-rational curve first."
            )
        if self.weights is not None:
            return BSplineCurve.construct_fast(self.degree, self.knots, self.poles)
        return self

    # ------------------------------------------------------------- evaluation
    def _spline(self, homogeneous: bool) -> BSpline:
        # Built once per curve (the curve is immutable), from writable copies:
        # older scipy (1.10, Debian 12) cannot evaluate from read-only buffers.
        key = "_spl_h" if homogeneous else "_spl"
        spl = self.__dict__.get(key)
        if spl is None:
            c = np.array(self.poles)
            if homogeneous:
                w = self.weights[:, None] / _weight_scale(self.weights, c)
                c = np.hstack([c * w, w])
            spl = BSpline.construct_fast(np.array(self.knots), c, self.degree, extrapolate=False)
            object.__setattr__(self, key, spl)
        return spl

    def __call__(self, u: Any, nu: int = 0) -> np.ndarray:
        """Points (``nu = 0``) or ``nu``-th derivatives at parameters ``u``.

        Parameters outside the domain are clipped to it.
        """
        uu = np.clip(np.asarray(u, dtype=float), *self.domain)
        if not self.is_rational:
            return self._spline(False)(uu, nu)
        return _rational_derivatives(self._spline(True), uu, nu)

    def derivative(self, nu: int = 1) -> "BSplineCurve":
        """The ``nu``-th derivative as a new curve (non-rational curves only)."""
        crv = self.require_polynomial("derivative")
        if nu < 0 or nu > crv.degree - 1:
            raise CurveError(f"derivative order must be in 0..{crv.degree - 1}, got {nu}")
        t, c, p = crv.knots, crv.poles, crv.degree
        for _ in range(nu):
            # NURBS Book eq. 3.8: Q_i = p (P_{i+1} - P_i) / (t_{i+p+1} - t_{i+1})
            den = t[p + 1 : -1] - t[1 : -p - 1]
            dc = np.diff(c, axis=0)
            c = p * np.divide(dc, den[:, None], out=np.zeros_like(dc), where=den[:, None] > 0)
            t, p = t[1:-1], p - 1
        return BSplineCurve.construct_fast(p, t, c)

    def sample(self, n: int = 200) -> np.ndarray:
        """``n`` points at equally spaced parameters, ends included."""
        return self(np.linspace(*self.domain, n))

    def reparametrized(self, a: float = 0.0, b: float = 1.0) -> "BSplineCurve":
        """The same curve on the parameter range ``[a, b]`` (affine map of the knots)."""
        t0, t1 = self.domain
        t = a + (self.knots - t0) * ((b - a) / (t1 - t0))
        t[: self.degree + 1] = a
        t[-self.degree - 1 :] = b
        return BSplineCurve.construct_fast(self.degree, t, self.poles, self.weights)

    def reversed(self) -> "BSplineCurve":
        """The same point set traversed the other way: ``r(u) = c(a + b - u)`` on the same range."""
        a, b = self.domain
        t = (a + b) - self.knots[::-1]
        t[: self.degree + 1] = a
        t[-self.degree - 1 :] = b
        w = None if self.weights is None else self.weights[::-1]
        return BSplineCurve.construct_fast(self.degree, t, self.poles[::-1], w)

    def scaled(self, factor: float) -> "BSplineCurve":
        """The curve with its poles multiplied by ``factor`` (about the origin; weights kept)."""
        return BSplineCurve.construct_fast(self.degree, self.knots, self.poles * float(factor), self.weights)

    def with_poles(self, poles: Any) -> "BSplineCurve":
        """A curve on the same knots with other poles."""
        return BSplineCurve(self.degree, self.knots, poles, self.weights)

    # -------------------------------------------------------------------- io
    def to_dict(self) -> dict:
        d: dict = {
            "degree": self.degree,
            "knots": self.knots.tolist(),
            "poles": self.poles.tolist(),
        }
        if self.weights is not None:
            d["weights"] = self.weights.tolist()
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "BSplineCurve":
        if not isinstance(d, Mapping):
            raise CurveError("a curve must be a JSON object with degree, knots and poles")
        missing = [k for k in ("degree", "knots", "poles") if k not in d]
        if missing:
            raise CurveError(f"the curve is missing {', '.join(missing)}")
        return cls(d["degree"], d["knots"], d["poles"], d.get("weights"))

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    def __repr__(self) -> str:
        a, b = self.domain
        kind = "rational " if self.is_rational else ""
        return (
            f"BSplineCurve({kind}degree={self.degree}, poles={self.n_poles}x{self.dim}, "
            f"domain=[{a:g}, {b:g}])"
        )


def _as_float_array(x: Any, name: str) -> np.ndarray:
    try:
        a = np.array(x, dtype=float)
    except (TypeError, ValueError, OverflowError) as err:
        raise CurveError(f"{name} must be numbers: {err}") from None
    if not np.all(np.isfinite(a)):
        raise CurveError(f"{name} contain NaN or infinite values")
    return a


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _max_interior_multiplicity(t: np.ndarray, p: int) -> int:
    inner = t[p + 1 : -p - 1]
    if inner.size == 0:
        return 0
    _, counts = np.unique(inner, return_counts=True)
    return int(counts.max())


def _weight_scale(w: np.ndarray, poles: np.ndarray) -> float:
    """A power of two to divide the weights by: the same curve, exactly, with the
    weights centred on 1 (in exponent) and poles times weights finite.

    1.0 for weights near 1, so ordinary curves evaluate as they always did."""
    lo, hi = math.log2(float(w.min())), math.log2(float(w.max()))
    k = round((lo + hi) / 2)
    top = float(np.abs(poles).max()) if poles.size else 0.0
    if top > 0.0:
        k = max(k, math.ceil(math.log2(top) + hi - 1000))  # poles * weights below 2**1000
    return math.ldexp(1.0, min(k, math.floor(lo) + 1000))  # and no weight below 2**-1000


#: Largest spread of a rational curve's weights, as a power of two (about 1e150).
MAX_WEIGHT_SPREAD_EXP = 500


def _check_homogeneous_range(w: np.ndarray, poles: np.ndarray) -> None:
    """Refuse weights whose spread, times the poles' magnitude, leaves no exponent
    range for the homogeneous form ``(w P, w)`` (it would overflow or underflow
    whatever common factor the weights are given)."""
    top = float(np.abs(poles).max()) if poles.size else 0.0
    spread = math.log2(float(w.max())) - math.log2(float(w.min()))
    if spread > MAX_WEIGHT_SPREAD_EXP:
        # derivatives divide by w**2: beyond this spread their terms leave the exponent range
        raise CurveError(
            f"the weights span a factor 2**{spread:.0f} (about {2.0 ** min(spread, 1023):.1e}), more than "
            f"2**{MAX_WEIGHT_SPREAD_EXP} (about 1e150): such a rational curve cannot be evaluated in "
            f"floating point; scale its weights into a narrower range"
        )
    if top > 0.0 and math.log2(top) + spread > 2 * _HOMOGENEOUS_EXP - 8:
        raise CurveError(
            f"the weights span a factor 2**{spread:.0f} and the poles reach {top:.3g}: the rational "
            f"curve cannot be evaluated in floating point (weights ratio times pole size must stay "
            f"below about 2**{2 * _HOMOGENEOUS_EXP - 8})"
        )


def homogeneous_scale(weights: np.ndarray, poles: np.ndarray) -> float:
    """A power of two to divide ``weights`` by before forming ``(w P, w)``: 1.0 unless the
    products or the weights would leave the floating-point range (then
    :func:`_weight_scale`).  Dividing all weights by one factor leaves a rational
    curve unchanged; ordinary curves keep their weights bit for bit."""
    w = np.asarray(weights, dtype=float)
    top = float(np.abs(poles).max()) if np.size(poles) else 0.0
    lo, hi = float(w.min()), float(w.max())
    if 2.0**-400 <= lo and hi <= 2.0**400 and top * hi < 2.0**900:
        return 1.0
    return _weight_scale(w, np.asarray(poles, dtype=float))


def _rational_derivatives(hom: BSpline, u: np.ndarray, nu: int) -> np.ndarray:
    """Derivatives of a rational curve by the quotient rule (NURBS Book eq. 4.8)."""
    ders = [hom(u, k) for k in range(nu + 1)]
    A = [d[..., :-1] for d in ders]
    w = [d[..., -1:] for d in ders]
    C = []
    for k in range(nu + 1):
        v = A[k].copy()
        for i in range(1, k + 1):
            v -= math.comb(k, i) * w[i] * C[k - i]
        C.append(v / w[0])
    return C[nu]

