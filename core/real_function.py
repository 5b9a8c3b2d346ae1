"""A real function of one variable, checked on its interval, with derivatives.

:class:`Function` is what the optimal-knot code (:mod:`sketchwb_core.l1_error`,
:mod:`sketchwb_core.l1_linear`, :mod:`sketchwb_core.optimal_knots`) evaluates: any Python
callable (vectorised or not) is checked once to be finite on a fine grid of
``[a, b]``, and every later evaluation raises a clear
:class:`~sketchwb_core.bspline.CurveError` instead of returning ``nan``.  Derivatives
are the given ones or second-order finite differences that never leave
``[a, b]`` (one-sided stencils at the ends), so a function such as
``sqrt(x)`` on ``[0, 1]`` is never evaluated outside its domain.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Optional

import numpy as np

from .bspline import CurveError

__all__ = ["Function", "check_interval", "CHECK_SAMPLES"]

Func = Callable[[np.ndarray], np.ndarray]

#: Grid used to check finiteness (and, in :mod:`sketchwb_core.l1_linear`, convexity).
CHECK_SAMPLES = 2049


class Function:
    """A real function on ``[a, b]`` with its first two derivatives.

    Parameters
    ----------
    f : callable
        ``f(x)``; vectorised callables are used as they are, scalar ones are
        wrapped with :func:`numpy.vectorize`.
    a, b : float
        The interval (``a < b``).
    df, d2f : callable, optional
        ``f'`` and ``f''``; when missing they are replaced by second-order
        finite differences that stay inside ``[a, b]`` (one-sided at the ends).
    name : str
        How error messages call the function.

    Raises
    ------
    CurveError
        When ``f`` fails or is not finite somewhere on a fine grid of ``[a, b]``.
    """

    def __init__(
        self,
        f: Func,
        a: float,
        b: float,
        df: Optional[Func] = None,
        d2f: Optional[Func] = None,
        name: str = "f",
    ):
        if isinstance(f, Function):
            f, df, d2f = f._f, df or f._df, d2f or f._d2f
        if not callable(f):
            raise CurveError(f"{name} must be callable, got {type(f).__name__}")
        self.a, self.b = check_interval(a, b)
        self.name = name
        self._f = _vectorised(f, name, self.a, self.b)
        self._df = None if df is None else _vectorised(df, f"{name}'", self.a, self.b)
        self._d2f = None if d2f is None else _vectorised(d2f, f"{name}''", self.a, self.b)
        self._h1 = (self.b - self.a) * 6e-6  # ~ eps**(1/3): central first difference
        self._h2 = (self.b - self.a) * 1.2e-4  # ~ eps**(1/4): second difference
        grid = np.linspace(self.a, self.b, CHECK_SAMPLES)
        vals = self._f(grid)
        bad = ~np.isfinite(vals)
        if bad.any():
            i = int(np.argmax(bad))
            raise CurveError(
                f"{name} is not finite on [{self.a:g}, {self.b:g}]: {name}({grid[i]:.6g}) = {vals[i]}"
            )
        self.grid, self.grid_values = grid, vals
        #: How well an inflection point can be located: finite-difference f''
        #: carries relative noise ~ 1e-8, exact f'' none.
        self.inflection_noise = 0.0 if d2f is not None else 1e-8 * (self.b - self.a)
        self.scale = float(max(np.max(np.abs(vals)), np.ptp(vals), 1e-300))

    def __call__(self, x: Any) -> np.ndarray:
        v = self._f(np.asarray(x, dtype=float))
        if not np.all(np.isfinite(v)):
            xx = np.broadcast_to(np.asarray(x, dtype=float), np.shape(v)).ravel()
            i = int(np.argmax(~np.isfinite(np.ravel(v))))
            raise CurveError(f"{self.name} is not finite at x = {xx[i]:.6g} (value {np.ravel(v)[i]})")
        return v

    def d1(self, x: Any) -> np.ndarray:
        """``f'(x)`` (given, or by finite differences inside ``[a, b]``)."""
        x = np.asarray(x, dtype=float)
        if self._df is not None:
            return self._df(x)
        h, a, b = self._h1, self.a, self.b
        lo, hi = x - h < a, x + h > b
        c = x.copy()
        c[lo] = x[lo] + h
        c[hi] = x[hi] - h
        fm, f0, fp = self(c - h), self(c), self(c + h)
        d = (fp - fm) / (2 * h)
        off = (x - c) / h  # first-order correction towards the true point, exact for quadratics
        return d + off * (fp - 2 * f0 + fm) / h

    def d2(self, x: Any) -> np.ndarray:
        """``f''(x)`` (given, or by central second differences inside ``[a, b]``)."""
        x = np.asarray(x, dtype=float)
        if self._d2f is not None:
            return self._d2f(x)
        h, a, b = self._h2, self.a, self.b
        c = np.clip(x, a + 1.5 * h, b - 1.5 * h)
        # four-point stencil around c (exact for cubics), evaluated at x
        p = np.stack([self(c + (k - 1.5) * h) for k in range(4)])
        s = (x - c) / h
        d_mid = (p[0] - p[1] - p[2] + p[3]) / (2 * h * h)  # f'' at c
        d3 = (-p[0] + 3 * p[1] - 3 * p[2] + p[3]) / h**3  # f''' at c
        return d_mid + s * h * d3


def _vectorised(f: Func, name: str, a: float, b: float) -> Func:
    probe = np.linspace(a, b, 5)

    def call(g: Func, x: np.ndarray) -> np.ndarray:
        try:
            v = np.asarray(g(x), dtype=float)
        except CurveError:
            raise
        except Exception as err:
            raise CurveError(f"evaluating {name} failed: {type(err).__name__}: {err}") from None
        if v.shape != np.shape(x):
            try:
                v = np.broadcast_to(v, np.shape(x)).copy()
            except ValueError:
                raise CurveError(
                    f"{name} must return one number per x; got shape {v.shape} for input {np.shape(x)}"
                ) from None
        return v

    try:
        with np.errstate(all="ignore"):
            raw = f(probe)
    except Exception:
        ok = False  # perhaps a scalar function (math.cosh): vectorise it below
    else:
        try:
            shape = np.shape(np.asarray(raw, dtype=float))
        except (TypeError, ValueError):
            shape = None
        if shape not in (probe.shape, ()):
            raise CurveError(
                f"{name} must return one number per x; got shape {shape} for {probe.size} points"
            )
        ok = True
    if ok:
        def fast(x: np.ndarray) -> np.ndarray:
            with np.errstate(all="ignore"):
                return call(f, x)

        return fast
    vec = np.vectorize(f, otypes=[float])

    def slow(x: np.ndarray) -> np.ndarray:
        with np.errstate(all="ignore"):
            return call(vec, x)

    return slow


def check_interval(a: Any, b: Any) -> tuple[float, float]:
    """``(a, b)`` as floats, or a :class:`CurveError` naming the problem."""
    try:
        a, b = float(a), float(b)
    except (TypeError, ValueError):
        raise CurveError(f"the interval must be two numbers, got {a!r} and {b!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)):
        raise CurveError(f"the interval must be finite, got [{a}, {b}]")
    if a == b:
        raise CurveError(f"the interval is empty: a == b == {a:g}")
    if a > b:
        raise CurveError(f"the interval is reversed: a = {a:g} > b = {b:g}; give it as {b:g} {a:g}")
    return a, b
