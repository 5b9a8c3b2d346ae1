"""The one curve value type of sketchwb: a clamped B-spline curve.

Every operation of the project takes a :class:`BSplineCurve` and returns a new
one; nothing mutates a curve in place.  Evaluation goes through
:class:`scipy.interpolate.BSpline` (one spline per curve, all coordinates at
once), rational curves through the homogeneous form.

The JSON form, read and written by the command line::

    {"degree": 3, "knots": [full knot vector], "poles": [[x, y], ...]}

with an optional ``"weights"`` list for rational curves.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from scipy.interpolate import BSpline

__all__ = ["BSplineCurve", "CurveError", "uniform_knots", "clamped_knots"]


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
        except (TypeError, ValueError):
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
                w = self.weights[:, None]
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
    except (TypeError, ValueError) as err:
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

