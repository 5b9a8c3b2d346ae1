"""A real function of one variable, checked on its interval, with derivatives.

:class:`Function` is what the optimal-knot code (:mod:`sketchwb_core.l1_error`,
:mod:`sketchwb_core.l1_linear`, :mod:`sketchwb_core.optimal_knots`) evaluates: any Python
callable (vectorised or not) is checked once to be finite on a fine grid of
``[a, b]`` and bounded (:func:`unbounded_near`: a pole such as ``tan`` at
``pi/2`` is found between the grid points), and every later evaluation raises
a clear :class:`~sketchwb_core.bspline.CurveError` instead of returning ``nan``.  Derivatives
are the given ones or second-order finite differences that never leave
``[a, b]`` (one-sided stencils at the ends), so a function such as
``sqrt(x)`` on ``[0, 1]`` is never evaluated outside its domain.
"""

from __future__ import annotations

import math
from typing import Any, Callable, Optional

import numpy as np

from .bspline import CurveError

__all__ = ["Function", "check_interval", "unbounded_near", "CHECK_SAMPLES", "POLE_GROWTH"]

Func = Callable[[np.ndarray], np.ndarray]

#: Grid used to check finiteness (and, in :mod:`sketchwb_core.l1_linear`, convexity).
CHECK_SAMPLES = 2049
#: A function is unbounded where ``|f|``, followed from a grid point towards a
#: point, grows by more than this factor (or becomes infinite).
POLE_GROWTH = 1e6
#: Largest local maxima of ``|f|`` on the grid that :func:`unbounded_near` follows.
POLE_CANDIDATES = 8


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
    name : str, optional
        How error messages call the function (default: its ``source`` text,
        as for a parsed :class:`~sketchwb_core.expr.Expression`, else ``"f"``).
    variable : str
        The variable's name in messages.

    Raises
    ------
    CurveError
        When ``f`` fails or is not finite somewhere on a fine grid of ``[a, b]``,
        or is unbounded (:func:`unbounded_near`).
    """

    def __init__(
        self,
        f: Func,
        a: float,
        b: float,
        df: Optional[Func] = None,
        d2f: Optional[Func] = None,
        name: Optional[str] = None,
        variable: str = "x",
    ):
        checked = None
        if isinstance(f, Function):
            name = name or f.name
            variable = f.variable
            checked = f  # already checked: on the same interval, its grid is reused
            f, df, d2f = f._f, df or f._df, d2f or f._d2f
        if name is None:
            source = getattr(f, "source", None)
            name = source if isinstance(source, str) and source else "f"
        if not callable(f):
            raise CurveError(f"{name} must be callable, got {type(f).__name__}")
        self.a, self.b = check_interval(a, b)
        self.name = name
        self.variable = variable
        self._f = f if checked is not None else _vectorised(f, name, self.a, self.b)
        self._df = None if df is None else _vectorised(df, f"{name}'", self.a, self.b)
        self._d2f = None if d2f is None else _vectorised(d2f, f"{name}''", self.a, self.b)
        self._h1 = (self.b - self.a) * 6e-6  # ~ eps**(1/3): central first difference
        self._h2 = (self.b - self.a) * 1.2e-4  # ~ eps**(1/4): second difference
        if checked is not None and (checked.a, checked.b) == (self.a, self.b):
            self.grid, self.grid_values = checked.grid, checked.grid_values
            self.inflection_noise = 0.0 if d2f is not None else 1e-8 * (self.b - self.a)
            self.scale = checked.scale
            return
        grid = np.linspace(self.a, self.b, CHECK_SAMPLES)
        vals = self._f(grid)
        bad = ~np.isfinite(vals)
        if bad.any():
            i = int(np.argmax(bad))
            raise CurveError(
                f"{name} is not finite on [{self.a:g}, {self.b:g}]: at {variable} = {grid[i]:.6g} it is {vals[i]}"
            )
        pole = unbounded_near(self._f, grid, vals)
        if pole is not None:
            x, top = pole
            raise CurveError(
                f"{name} is unbounded near {variable} = {x:.6g} in [{self.a:g}, {self.b:g}] "
                f"(its absolute value reaches {top:.3g} there); "
                "the approximation needs a function bounded on the interval"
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
            raise CurveError(f"{self.name} is not finite at {self.variable} = {xx[i]:.6g} (value {np.ravel(v)[i]})")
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


def unbounded_near(f: Func, grid: np.ndarray, values: np.ndarray) -> Optional[tuple[float, float]]:
    """Where ``|f|`` grows without bound between the points of ``grid``, or ``None``.

    Parameters
    ----------
    f : callable
        Vectorised; may return non-finite values (they count as unbounded).
    grid : numpy.ndarray
        Increasing sample points (the ends of the interval included).
    values : numpy.ndarray
        ``f(grid)``, finite.

    Returns
    -------
    (x, value) or None
        A point near which ``|f|`` grows by more than :data:`POLE_GROWTH` over
        its value at the nearest grid point, or is infinite, and the largest
        ``|f|`` found there.

    Notes
    -----
    A pole between two grid points shows as a local maximum of ``|f|`` on the
    grid.  The :data:`POLE_CANDIDATES` largest maxima are followed: 33 points
    between the neighbours of the maximum, then between the neighbours of the
    largest of those, each round narrowing the bracket sixteen-fold down to
    rounding.  Near a pole ``|f|`` keeps growing (as ``1/d`` for ``tan`` at
    ``pi/2``: from about ``1e3`` on a 2049-point grid to ``1e16``); a bounded
    function's maximum stops growing once the bracket is narrower than its
    peak.  Only a peak more than :data:`POLE_GROWTH` times higher than the
    neighbouring grid values, hence far narrower than the grid spacing, is
    taken for a pole (a pole on a grid point is such a peak too).

    Examples
    --------
    >>> x = np.linspace(0.0, 3.0, 2049)
    >>> x0, top = unbounded_near(np.tan, x, np.tan(x))
    >>> round(x0, 4), top > 1e12
    (1.5708, True)
    >>> unbounded_near(np.sin, x, np.sin(x)) is None
    True
    """
    g = np.asarray(grid, dtype=float)
    v = np.abs(np.asarray(values, dtype=float))
    n = v.size
    if n < 2:
        return None
    left = np.r_[-np.inf, v[:-1]]
    right = np.r_[v[1:], -np.inf]
    peaks = np.flatnonzero((v >= left) & (v >= right))
    peaks = peaks[np.argsort(-v[peaks], kind="stable")][:POLE_CANDIDATES]
    for i in peaks:
        lo, hi = g[max(i - 1, 0)], g[min(i + 1, n - 1)]
        # measured from the neighbours, so that a pole on a grid point counts too
        start = float(max(v[max(i - 1, 0)], v[min(i + 1, n - 1)]))
        top, where = float(v[i]), float(g[i])
        for _ in range(64):
            xs = np.linspace(lo, hi, 33)
            with np.errstate(all="ignore"):
                fx = np.abs(np.asarray(f(xs), dtype=float))
            if not np.all(np.isfinite(fx)):
                k = int(np.argmax(~np.isfinite(fx)))
                return float(xs[k]), math.inf
            k = int(np.argmax(fx))
            if fx[k] > top:
                top, where = float(fx[k]), float(xs[k])
            lo, hi = xs[max(k - 1, 0)], xs[min(k + 1, 32)]
            if hi - lo <= 8 * np.finfo(float).eps * max(abs(lo), abs(hi), 1e-300):
                break
        if top > POLE_GROWTH * max(start, 1e-300):
            return where, top
    return None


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
