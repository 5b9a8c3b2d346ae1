"""Optimal knots: the public API (thesis 2.2-2.5).

* :func:`optimal_knots` - functions ``f`` on ``[a, b]``: the Kioustelidis-
  Spyropoulos system by Newton (``"ks"``), Hamideh's iteration
  (``"hamideh"``), or the thesis's inflection rule for functions that are not
  convex (``"nonconvex"``); ``"auto"`` picks ``"ks"`` for strictly convex or
  concave ``f`` and ``"nonconvex"`` otherwise.  See :mod:`sketchwb_core.l1_linear`.
* :func:`curve_knots` - plane (or space) curves ``C(t) = (f(t), g(t)[, h(t)])``
  by nonlinear least squares on the jumps of every coordinate (2.4.1).
* :func:`optimal_cubic` - a cubic B-spline curve: optimal knots for ``C''``
  (a linear spline), then double integration with the end points kept (2.5).

Plane curves (2.4)
------------------
For each coordinate the jumps :math:`\\Phi_i(u, f)` of (2.2.4) are formed with
the same knots; :math:`2(n-1)` equations in :math:`n-1` unknowns have in
general no common root, so the thesis minimises

.. math::

    \\min_u \\sum_{i=1}^{n-1} \\Phi_i(u, f)^2 + \\Phi_i(u, g)^2      \\qquad (2.4.1)

(its :math:`\\varphi_i, \\psi_i`, defined "as in (2.2.5)").  ``Phi`` is linear in
the function, so a rotation ``R`` of the curve rotates every pair
:math:`(\\Phi_i(u,f), \\Phi_i(u,g))`: the objective and hence the knots are
invariant under rotations and translations.  The knots are kept ordered by
writing them as cumulative sums of a softmax of free parameters; the
Jacobian is exact (tridiagonal per coordinate, from ``f'``).  The values at
the knots are the means of the two neighbouring lines (``l_1(a)``,
``l_n(b)`` at the ends), which also commutes with rotations.  The reported
error is :math:`\\int_a^b \\|C(t) - S(t)\\|_2 dt` (rotation invariant).

Cubic B-splines (2.5)
---------------------
``C''`` of a cubic is a continuous linear spline; its optimal approximation
``S''`` on ``N`` new interior knots is integrated twice,
:math:`S(t) = C(a) + K (t - a) + \\int_a^t\\int_a^s S''`, with ``K`` chosen so
that :math:`S(b) = C(b)`.  ``S`` is a C2 cubic spline on the new knots (a
:class:`BSplineCurve`).  With :math:`e = C - S`, :math:`e(a) = e(b) = 0` and
Green's function ``G`` of :math:`e''` on ``[a, b]``,
:math:`\\int_a^b |G(x, t)| dx = (t - a)(b - t)/2 \\le (b - a)^2 / 8`, so

.. math::

    \\|C - S\\|_{L_1} \\le \\frac{(b - a)^2}{8} \\|C'' - S''\\|_{L_1}   \\qquad (2.5.1)

The thesis states (2.5.1) with the constant :math:`(b - a)^2 / 2`; it holds,
but :math:`1/8` is the sharp value (reached in the limit of a point load at
the midpoint).

Sizes and time
--------------
Every computation here has a time budget (``max_seconds``) and a ``progress``
callback (:mod:`sketchwb_core.budget`): no step is started that would end past
the budget, the best knots so far are returned with ``stopped`` saying so.
Memory and work per step are linear in the number of knots (tridiagonal
Jacobians, banded solves; the integrals in blocks), and sizes beyond
:data:`MAX_KNOTS` or an estimated :data:`MEMORY_LIMIT` are refused up front
(:func:`check_size`), as are runs whose final error alone is estimated above
the budget (:func:`check_time`).

References
----------
L. Chieppa, thesis (Bari 2009), sections 2.2-2.5 and chapter 3.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np
from scipy import sparse
from scipy.interpolate import BSpline
from scipy.linalg import solveh_banded
from scipy.optimize import least_squares

from .bspline import BSplineCurve, CurveError, clamped_knots, extreme_scale
from .budget import BudgetExpired, Progress, TimeBudget
from .checks import whole_number
from .l1_error import adaptive_abs_integral, best_values, l1_error, quarter_lines
from .l1_linear import (
    XTOL,
    LinearSplineFit,
    asymptotic_l1_error,
    check_xtol,
    convexity,
    hamideh_knots,
    jump_jacobian,
    ordered_step,
    ks_knots,
    nonconvex_knots,
    start_knots,
)
from .real_function import Function, check_interval
from .refit import DeviationChecker, end_order, lsq_refit, minimax_refit

__all__ = [
    "METHODS",
    "optimal_knots",
    "curve_knots",
    "curve_l1_error",
    "optimal_cubic",
    "CubicFit",
    "integrate_twice",
    "remove_knot_optimal",
    "optimal_removal",
    "OptimalRemoval",
    "POLE_RULES",
    "LinearSplineFit",
    "asymptotic_l1_error",
    "best_values",
    "l1_error",
    "check_size",
    "check_time",
    "MAX_KNOTS",
    "MEMORY_LIMIT",
    "BYTES_PER_KNOT",
    "TIME_SAMPLE_PIECES",
    "DENSE_KNOTS",
]

Func = Callable[[np.ndarray], np.ndarray]
METHODS = ("auto", "ks", "hamideh", "nonconvex")

#: Most interior knots any of the optimal-knot computations accepts.
MAX_KNOTS = 1_000_000
#: Memory a computation may plan for (bytes): larger sizes are refused up front.
MEMORY_LIMIT = 2 * 2**30
#: Estimated memory per interior knot and coordinate (the arrays of one step,
#: the history, the integrals in blocks of :data:`sketchwb_core.l1_error.BLOCK` pieces).
BYTES_PER_KNOT = 1500
#: Pieces on which :func:`check_time` measures the cost of the final L1 error
#: (for runs with more pieces than that; smaller ones are not measured).
TIME_SAMPLE_PIECES = 4096
#: Up to this many interior knots :func:`curve_knots` uses a dense Jacobian (module doc).
DENSE_KNOTS = 300
#: Runs whose least work is estimated below this many seconds are never refused for time.
_TIME_FLOOR = 1.0


def _format_bytes(n: float) -> str:
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.3g} {unit}"
    return f"{n:.0f} bytes"


def check_size(n_interior: int, dim: int = 1, what: str = "a function") -> int:
    """Refuse a knot count whose estimated memory does not fit.

    Parameters
    ----------
    n_interior : int
        Interior knots asked for.
    dim : int
        Coordinates (1 for a function).
    what : str
        What is approximated, for the message.

    Returns
    -------
    int
        ``n_interior``.

    Raises
    ------
    CurveError
        When ``n_interior`` exceeds :data:`MAX_KNOTS`, or the estimate
        ``BYTES_PER_KNOT * n_interior * dim`` (plus the dense Jacobian of
        :func:`curve_knots` up to :data:`DENSE_KNOTS` knots) exceeds
        :data:`MEMORY_LIMIT`; the message gives the estimate and the limits.

    Examples
    --------
    >>> check_size(1000)
    1000
    >>> check_size(10**7)
    Traceback (most recent call last):
    ...
    sketchwb_core.bspline.CurveError: 10000000 interior knots for a function need about 14 GiB of memory (an estimate); the limits are 1000000 knots and 2 GiB
    """
    n = int(n_interior)
    mem = float(BYTES_PER_KNOT) * n * dim
    if dim > 1 and n <= DENSE_KNOTS:
        mem += 8.0 * (2 * dim + 3) * n * n
    if n > MAX_KNOTS or mem > MEMORY_LIMIT:
        raise CurveError(
            f"{n} interior knots for {what} need about {_format_bytes(mem)} of memory (an estimate); "
            f"the limits are {MAX_KNOTS} knots and {_format_bytes(MEMORY_LIMIT)}"
        )
    return n


def check_time(funcs: Sequence[Function], knots: np.ndarray, budget: TimeBudget) -> None:
    """Refuse a run whose final L1 error alone cannot fit into the time budget; else reserve its time.

    The final error (:func:`~sketchwb_core.l1_error.l1_error`, or
    :func:`curve_l1_error` for several coordinates) is computed on the first
    :data:`TIME_SAMPLE_PIECES` pieces of the start knots and timed; its cost
    times the number of pieces is the estimate.  Runs estimated below one
    second are never refused; without a limit, or with no more pieces than
    that sample, nothing is measured.  The
    estimate becomes the budget's :attr:`~sketchwb_core.budget.TimeBudget.reserve`,
    so the iterations stop in time for it.

    Raises
    ------
    CurveError
        With the estimate and the budget, when the estimate exceeds ``max_seconds``.
    """
    if not budget.limited or not funcs:
        return
    u = np.asarray(knots, dtype=float)
    pieces = u.size - 1
    if pieces <= TIME_SAMPLE_PIECES:
        return
    sub = u[: TIME_SAMPLE_PIECES + 1]
    t0 = time.perf_counter()
    if len(funcs) == 1:
        l1_error(funcs[0], sub, quarter_lines(funcs[0], sub).joined_values())
    else:
        values = np.stack([quarter_lines(c, sub).joined_values() for c in funcs], axis=-1)
        curve_l1_error(_VectorFunction(funcs), sub, values)
    est = (time.perf_counter() - t0) * pieces / (sub.size - 1)
    if est > max(float(budget.max_seconds), _TIME_FLOOR):
        raise CurveError(
            f"{pieces - 1} interior knots need about {est:.3g} s for the final L1 error alone (an estimate, "
            f"timed on {sub.size - 1} of the {pieces} pieces), more than the time budget of "
            f"{budget.max_seconds:g} s; use fewer knots or a larger budget"
        )
    budget.reserve = est



def optimal_knots(
    f: Func,
    a: float,
    b: float,
    n_interior: Optional[int] = None,
    method: str = "auto",
    knots: Optional[Sequence[float]] = None,
    df: Optional[Func] = None,
    d2f: Optional[Func] = None,
    xtol: Optional[float] = None,
    max_iter: Optional[int] = None,
    max_seconds: Optional[float] = None,
    progress: Optional[Progress] = None,
) -> LinearSplineFit:
    """The L1-best continuous linear spline of ``f`` on ``[a, b]`` with free knots.

    Parameters
    ----------
    f : callable
        The function (vectorised or not).
    a, b : float
        The interval, ``a < b``.
    n_interior : int
        ``1 <= N <=`` :data:`MAX_KNOTS` interior knots (``n = N + 1``
        pieces); may be omitted when ``knots`` is given.
    method : {"auto", "ks", "hamideh", "nonconvex"}
        ``"ks"``: Newton on the Kioustelidis-Spyropoulos system (2.2.4);
        ``"hamideh"``: Hamideh's constructive iteration (2.2.6); both need a
        strictly convex or concave ``f``.  ``"nonconvex"``: the inflection
        rule (2.3).  ``"auto"``: ``"ks"`` when ``f`` is strictly convex or
        concave, else ``"nonconvex"``.
    knots : sequence of float, optional
        Interior start knots; default uniform.
    df, d2f : callable, optional
        ``f'`` and ``f''`` (default: finite differences).
    xtol : float, optional
        Stop when no knot moves more than ``xtol * (b - a)``; in ``[0, 0.5]``
        (default 1e-12).
    max_iter : int, optional
        Iteration limit, ``>= 1`` (defaults in :data:`sketchwb_core.l1_linear.MAX_ITER`).
    max_seconds : float, optional
        Time budget (seconds, ``>= 0``): no step is started that would end
        past it, and the best knots so far are returned with ``stopped`` set
        (and a ``RuntimeWarning``).  A run whose least work is estimated
        above it is refused up front (:func:`check_time`).
    progress : callable, optional
        ``progress(iteration, None, message)`` after each step.

    Returns
    -------
    LinearSplineFit
        Knots (ends included), values at the knots, the L1 error, the
        iterations, a convergence flag and the history.  A run that does not
        converge warns (``RuntimeWarning``) and returns the best result.

    Raises
    ------
    CurveError
        ``a >= b`` or a non-finite end, ``N`` out of range or too large for
        :data:`MEMORY_LIMIT` (:func:`check_size`) or the time budget
        (:func:`check_time`), bad start knots, ``f`` not finite or unbounded
        on ``[a, b]`` (a pole inside: ``tan(x)`` on ``[0, 3]``), an unknown
        method, a bad ``xtol``, ``max_iter`` or ``max_seconds``, or a
        non-convex ``f`` with ``"ks"`` / ``"hamideh"``.

    Notes
    -----
    Thesis 2.2 (free knots of the L1-best linear spline of a convex
    function: the system (2.2.4) and Hamideh's iteration (2.2.6)) and 2.3
    (functions that are not convex); the algorithms are in
    :mod:`sketchwb_core.l1_linear`.  The values at the knots come from the
    quarter-point lines (2.2.3) of :mod:`sketchwb_core.l1_error`.

    Examples
    --------
    >>> r = optimal_knots(lambda x: x**3 + x**2, 0.0, 1.0, 2)
    >>> r.method, [round(float(k), 6) for k in r.knots]
    ('ks', [0.0, 0.383139, 0.706924, 1.0])
    """
    if method not in METHODS:
        raise CurveError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    budget = TimeBudget(max_seconds, progress)
    xtol = XTOL if xtol is None else check_xtol(xtol)
    a, b = check_interval(a, b)
    u0 = _start(a, b, n_interior, knots, 1, "a function")
    F = Function(f, a, b, df=df, d2f=d2f)
    check_time([F], u0, budget)
    if method == "auto":
        sign, _ = convexity(F, F.a, F.b)
        method = "ks" if sign != 0 else "nonconvex"
    kw: dict[str, Any] = {"xtol": xtol, "max_iter": max_iter, "_budget": budget}
    if method == "ks":
        return ks_knots(F, F.a, F.b, n_interior, knots, df=df, **kw)
    if method == "hamideh":
        return hamideh_knots(F, F.a, F.b, n_interior, knots, **kw)
    return nonconvex_knots(F, F.a, F.b, n_interior, knots, d2f=d2f, df=df, **kw)


def _start(a: float, b: float, n_interior: Any, knots: Any, dim: int, what: str) -> np.ndarray:
    """The start knots (:func:`~sketchwb_core.l1_linear.start_knots`), the size checked
    (:func:`check_size`) before any array of that size is made."""
    if knots is None and n_interior is not None:
        check_size(max(whole_number(n_interior, "the number of interior knots"), 0), dim, what)
    u0 = start_knots(a, b, n_interior, knots)
    check_size(u0.size - 2, dim, what)
    return u0


# ------------------------------------------------------------- plane curves
def _components(funcs: Union[Func, Sequence[Func]], a: float, b: float) -> list[Func]:
    if callable(funcs):
        probe = np.asarray(funcs(np.linspace(a, b, 5)), dtype=float)
        if probe.ndim != 2 or probe.shape[0] != 5:
            raise CurveError(
                "a curve given as one callable must return an array of shape (m, d) for m parameters"
            )
        return [(lambda t, k=k: np.asarray(funcs(t), dtype=float)[..., k]) for k in range(probe.shape[1])]
    comps = list(funcs)
    if not comps or not all(callable(c) for c in comps):
        raise CurveError("a curve needs a list of coordinate functions (callables)")
    return comps


def _curve_components(
    funcs: Union[Func, Sequence[Func]], a: float, b: float, derivs: Optional[Sequence[Func]]
) -> list[Function]:
    comps = _components(funcs, a, b)
    if not 1 <= len(comps) <= 3:
        raise CurveError(f"a curve has 1 to 3 coordinates, got {len(comps)}")
    if derivs is not None and len(derivs) != len(comps):
        raise CurveError(f"need one derivative per coordinate: {len(comps)} coordinates, {len(derivs)} derivatives")
    names = "xyz"
    out = []
    for k, c in enumerate(comps):
        source = getattr(c, "source", None)
        label = f"coordinate {names[k]}(t)" + (f" = {source}" if isinstance(source, str) and source else "")
        out.append(Function(c, a, b, df=None if derivs is None else derivs[k], name=label, variable="t"))
    return out


class _VectorFunction:
    """Stacks coordinate :class:`Function` objects into ``t -> (m, d)``."""

    def __init__(self, comps: Sequence[Function]):
        self.comps = list(comps)

    def __call__(self, t: Any) -> np.ndarray:
        return np.stack([c(t) for c in self.comps], axis=-1)


def curve_l1_error(funcs: Union[Func, Sequence[Func]], knots: Any, values: Any) -> float:
    """:math:`\\int_a^b \\|C(t) - S(t)\\|_2 dt` for the linear spline ``S`` with the given values.

    Adaptive Gauss-Legendre per piece (the integrand is smooth except where
    ``C = S``, which the adaptive rule resolves).
    """
    u = np.asarray(knots, dtype=float)
    v = np.asarray(values, dtype=float)
    comps = funcs.comps if isinstance(funcs, _VectorFunction) else _curve_components(funcs, u[0], u[-1], None)
    C = _VectorFunction(comps)
    if v.shape != (u.size, len(comps)):
        raise CurveError(f"need one point per knot: {u.size} knots, values of shape {v.shape}")
    h = np.diff(u)
    slope = np.diff(v, axis=0) / h[:, None]
    scale = max(c.scale for c in comps)

    def g(x: np.ndarray, k: np.ndarray) -> np.ndarray:
        s = v[k] + slope[k] * (x - u[k])[:, None]
        return np.linalg.norm(C(x) - s, axis=1)

    return float(np.sum(adaptive_abs_integral(g, u[:-1], u[1:], 1e-14 * scale)))


def curve_knots(
    funcs: Union[Func, Sequence[Func]],
    a: float,
    b: float,
    n_interior: Optional[int] = None,
    knots: Optional[Sequence[float]] = None,
    derivs: Optional[Sequence[Func]] = None,
    xtol: float = 1e-15,
    max_nfev: Optional[int] = None,
    max_seconds: Optional[float] = None,
    progress: Optional[Progress] = None,
) -> LinearSplineFit:
    """Optimal knots for a plane or space curve by nonlinear least squares (2.4.1).

    Parameters
    ----------
    funcs : sequence of callables, or one callable returning ``(m, d)``
        The coordinates ``f(t), g(t)[, h(t)]``.
    a, b : float
        Parameter interval.
    n_interior : int
        ``1 <= N <=`` :data:`MAX_KNOTS` interior knots (may be omitted when
        ``knots`` is given).
    knots : sequence of float, optional
        Interior start knots (default uniform).
    derivs : sequence of callables, optional
        The coordinates' derivatives (default: finite differences).
    xtol : float
        Stopping tolerance in ``(0, 1)``: ``ftol``, ``xtol`` and ``gtol`` of
        :func:`scipy.optimize.least_squares` (up to :data:`DENSE_KNOTS`
        knots), the relative knot move of the banded solver (above).
    max_nfev : int, optional
        Limit of residual evaluations, ``>= 1`` (default ``200 * N``, at least 2000).
    max_seconds : float, optional
        Time budget: when it runs out, the best knots so far are returned,
        with ``stopped`` saying so (and a ``RuntimeWarning``).
    progress : callable, optional
        ``progress(evaluations, None, message)`` after each iteration.

    Returns
    -------
    LinearSplineFit
        ``values`` has shape ``(N + 2, d)``; ``resnorm`` is the minimum of
        (2.4.1); ``l1_error`` is :math:`\\int \\|C - S\\|_2`; ``iterations`` is
        the number of residual evaluations.  A run that does not converge
        warns (``RuntimeWarning``) and returns the best knots.

    Raises
    ------
    CurveError
        For a bad interval, ``N`` out of range, bad start knots, coordinates
        that are not callables (1 to 3 of them), not finite or unbounded, a
        derivative count that does not match, a bad ``xtol``, ``max_nfev`` or
        ``max_seconds``, or a size whose estimated memory exceeds
        :data:`MEMORY_LIMIT`.

    Notes
    -----
    Thesis 2.4, eq. (2.4.1): the jumps of every coordinate, with the same
    knots, minimised together (module doc, *Plane curves*); the knots are
    invariant under rotations and translations of the curve.  Up to
    :data:`DENSE_KNOTS` interior knots the unknowns are softmax shares of the
    interval (a dense Jacobian, :func:`scipy.optimize.least_squares`); above,
    a Levenberg-Marquardt iteration on the knots themselves, whose normal
    equations are pentadiagonal (memory and work per step linear in ``N``).

    Examples
    --------
    >>> r = curve_knots([lambda t: t * np.cos(t), lambda t: t * np.sin(t)], 0.0, 2 * np.pi, 8)
    >>> r.values.shape
    (10, 2)
    """
    budget = TimeBudget(max_seconds, progress)
    a, b = check_interval(a, b)
    comps = _curve_components(funcs, a, b, derivs)
    u0 = _start(a, b, n_interior, knots, len(comps), "a curve")
    check_time(comps, u0, budget)
    return _curve_knots(comps, u0, xtol, max_nfev, budget, banded=None, stacklevel=3)


def _curve_knots(
    comps: Sequence[Function], u0: np.ndarray, xtol: Any, max_nfev: Any, budget: TimeBudget,
    banded: Optional[bool], stacklevel: int = 3,
) -> LinearSplineFit:
    """:func:`curve_knots` on checked components and start knots.

    ``banded=None`` chooses the solver by size (:data:`DENSE_KNOTS`); the
    knot removal asks for the banded one (no dense factorisations).
    """
    tol = max(check_xtol(xtol), 2.3e-16)
    n = u0.size - 1
    nfev_limit = max(2000, 200 * (n - 1)) if max_nfev is None else whole_number(max_nfev, "max_nfev", minimum=1)
    use_banded = (n - 1 > DENSE_KNOTS) if banded is None else bool(banded)
    solve = _banded_lm if use_banded else _softmax_trf
    u, nfev, converged, message = solve(comps, u0, tol, nfev_limit, budget)
    stopped = ""
    if message == _STOPPED:
        stopped = budget.stop_message(f"{nfev} residual evaluations")
    else:
        u = _polish_stationary(comps, u)
    values = np.stack([quarter_lines(c, u).joined_values() for c in comps], axis=-1)
    vf = _VectorFunction(comps)
    err = curve_l1_error(vf, u, values)
    resnorm = float(sum(np.sum(quarter_lines(c, u).jumps ** 2) for c in comps))
    r0 = float(sum(np.sum(quarter_lines(c, u0).jumps ** 2) for c in comps))
    if stopped:
        budget.warn(f"curve knots: {stopped}", stacklevel=stacklevel)
    elif not converged:
        warnings.warn(
            f"curve knots: least squares stopped without convergence ({message}); returning the best knots",
            RuntimeWarning,
            stacklevel=stacklevel,
        )
    return LinearSplineFit(
        knots=u, values=values, l1_error=err, iterations=int(nfev), converged=converged and not stopped,
        method="curve-lsq", history_knots=np.array([u0, u]), history_error=np.array([r0, resnorm]),
        history_step=np.array([math.nan, float(np.max(np.abs(u - u0)))]), resnorm=resnorm, stopped=stopped,
    )


#: The message of a solver stopped by the time budget.
_STOPPED = "time budget"


def _softmax_trf(comps, u0, tol, nfev_limit, budget):
    """(2.4.1) by :func:`scipy.optimize.least_squares` on softmax shares of the interval.

    Returns the knots, the residual evaluations, whether it converged and the
    solver's message (:data:`_STOPPED` when the budget ran out: the knots are
    then the best evaluated so far).
    """
    a, b = float(u0[0]), float(u0[-1])
    n = u0.size - 1
    L = b - a
    # z_k = 1 + log(h_k / h_n): the offset keeps z0 away from 0, where the
    # initial trust radius of least_squares (|| z0 ||) would vanish
    z0 = 1.0 + np.log(np.diff(u0)[:-1] / np.diff(u0)[-1])
    best = {"cost": math.inf, "z": z0, "nfev": 0}

    def knots_of(z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = np.concatenate([z - 1.0, [0.0]])
        p = np.exp(w - w.max())
        p /= p.sum()
        P = np.cumsum(p)
        u = np.concatenate([[a], a + L * P[:-1], [b]])
        return u, p

    def residual(z: np.ndarray) -> np.ndarray:
        if best["nfev"] and budget.expired():
            raise BudgetExpired
        u, _ = knots_of(z)
        r = np.concatenate([quarter_lines(c, u).jumps for c in comps])
        cost = float(r @ r)
        best["nfev"] += 1
        if cost < best["cost"]:
            best.update(cost=cost, z=np.array(z))
        budget.report(best["nfev"], None, f"residual {best['cost']:.6g}")
        return r

    def jacobian(z: np.ndarray) -> np.ndarray:
        if budget.expired():
            raise BudgetExpired
        u, p = knots_of(z)
        P = np.cumsum(p)[:-1]  # P_j for interior j = 1..n-1
        # du_j / dz_k = L p_k ([k <= j] - P_j), j, k = 1..n-1
        K = np.arange(n - 1)
        dudz = L * p[None, : n - 1] * ((K[None, :] <= K[:, None]).astype(float) - P[:, None])
        return np.vstack([_banded_times(jump_jacobian(c, quarter_lines(c, u)), dudz) for c in comps])

    try:
        sol = least_squares(
            residual, z0, jac=jacobian, method="trf", xtol=tol, ftol=None, gtol=tol,
            max_nfev=nfev_limit, x_scale="jac",
        )
    except BudgetExpired:
        return knots_of(best["z"])[0], best["nfev"], False, _STOPPED
    return knots_of(sol.x)[0], int(sol.nfev), bool(sol.status > 0), str(sol.message)


def _jump_state(comps: Sequence[Function], u: np.ndarray) -> tuple[np.ndarray, list[np.ndarray]]:
    """The jumps of every coordinate (stacked) and their tridiagonal Jacobians (banded form)."""
    rs, blocks = [], []
    for c in comps:
        lines = quarter_lines(c, u)
        rs.append(lines.jumps)
        blocks.append(jump_jacobian(c, lines))
    return np.concatenate(rs), blocks


def _normal_equations(blocks: list[np.ndarray], r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``J^T J`` in the upper banded form of :func:`scipy.linalg.solveh_banded` (two
    super-diagonals) and ``J^T r``, for ``J`` the stacked tridiagonal blocks."""
    m = blocks[0].shape[1]
    ab = np.zeros((3, m))
    g = np.zeros(m)
    for k, B in enumerate(blocks):
        T = sparse.diags([B[2, :-1], B[1], B[0, 1:]], [-1, 0, 1], format="csr")
        G = (T.T @ T).tocsr()
        for off in range(min(2, m - 1) + 1):
            ab[2 - off, off:] += G.diagonal(off)
        g += T.T @ r[k * m : (k + 1) * m]
    return ab, g


def _banded_lm(comps, u0, tol, nfev_limit, budget):
    """(2.4.1) by Levenberg-Marquardt on the interior knots, with banded normal equations.

    A step solves :math:`(J^T J + \\lambda\\, \\mathrm{diag}(J^T J))\\, \\delta = -J^T r`
    (pentadiagonal: every jump depends on three knots), is shortened so that
    no gap between knots shrinks by more than half (the knots stay ordered),
    and is kept if it lowers the sum of squares; ``lambda`` falls after a kept
    step and grows after a refused one.  Converged when a kept step moves no
    knot more than ``tol * (b - a)``, when the residual vanishes, or when no
    step can lower it any more.  Returns as :func:`_softmax_trf`.
    """
    L = float(u0[-1] - u0[0])
    u = np.array(u0, dtype=float)
    r, blocks = _jump_state(comps, u)
    cost = float(r @ r)
    nfev = 1
    lam = 1e-3
    tiny = np.finfo(float).tiny
    while True:
        if cost <= 1e-300:
            return u, nfev, True, "the jumps vanish"
        if nfev >= nfev_limit:
            return u, nfev, False, f"{nfev_limit} residual evaluations"
        if budget.expired():
            return u, nfev, False, _STOPPED
        ab, g = _normal_equations(blocks, r)
        diag = np.maximum(ab[2], 1e-12 * max(float(ab[2].max()), tiny))
        while True:
            A = ab.copy()
            A[2] = A[2] + lam * diag
            try:
                step = solveh_banded(A, -g, check_finite=False)
            except (np.linalg.LinAlgError, ValueError):
                step = None
            if step is not None and np.all(np.isfinite(step)):
                du, alpha = ordered_step(u, step, 0.5)
                cand = u + alpha * du
                rc, bc = _jump_state(comps, cand)
                nfev += 1
                cc = float(rc @ rc)
                if cc < cost:
                    move = float(np.max(np.abs(cand - u)))
                    u, r, blocks, cost = cand, rc, bc, cc
                    lam = max(lam / 3.0, 1e-12)
                    budget.report(nfev, None, f"residual {cost:.6g}")
                    if move <= tol * L:
                        return u, nfev, True, "the knots stopped moving"
                    break
            lam *= 4.0
            if lam > 1e16:
                return u, nfev, True, "no step lowers the residual"
            if nfev >= nfev_limit or budget.expired():
                break


def _banded_times(ab: np.ndarray, M: np.ndarray) -> np.ndarray:
    """``J @ M`` for the tridiagonal ``J`` in scipy's banded form ``ab`` (3, m)."""
    out = ab[1][:, None] * M
    out[:-1] += ab[0, 1:][:, None] * M[1:]
    out[1:] += ab[2, :-1][:, None] * M[:-1]
    return out


def _polish_stationary(comps: Sequence[Function], u: np.ndarray, max_steps: int = 20) -> np.ndarray:
    """Gauss-Newton steps on the knots that drive the gradient ``J^T r`` of (2.4.1) to zero.

    Near a minimum with a non-zero residual the sum of squares is flat to
    rounding (a knot error ``d`` changes it by ``~ d^2``), so a trust-region
    solver stops with knots good to ``~ 1e-8`` only.  The gradient is not flat:
    steps are kept while they reduce ``||J^T r||``.  This is what makes the
    knots of a rotated curve agree with the original ones to ``~ 1e-12``.
    The Jacobians are tridiagonal in the knots, so each step is a sparse
    (pentadiagonal) solve.
    """
    from scipy import sparse
    from scipy.sparse.linalg import spsolve

    def state(uu: np.ndarray):
        blocks, rs = [], []
        for c in comps:
            lines = quarter_lines(c, uu)
            ab = jump_jacobian(c, lines)
            blocks.append(sparse.diags([ab[2, :-1], ab[1], ab[0, 1:]], [-1, 0, 1], format="csr"))
            rs.append(lines.jumps)
        J = sparse.vstack(blocks, format="csr")
        r = np.concatenate(rs)
        return r, J, J.T @ r

    r, J, g = state(u)
    gn = float(np.linalg.norm(g))
    for _ in range(max_steps):
        if gn == 0:
            break
        JtJ = (J.T @ J).tocsc()
        # directions the jumps do not see (e.g. knots inside straight pieces of
        # a linear spline) make J^T J singular: a tiny ridge keeps them still
        ridge = 1e-12 * max(float(JtJ.diagonal().max()), 1e-300)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error")
                step = np.atleast_1d(spsolve(JtJ + ridge * sparse.identity(JtJ.shape[0], format="csc"), -g))
        except (RuntimeError, ValueError, Warning):
            break
        if not np.all(np.isfinite(step)):
            break
        du = np.concatenate([[0.0], step, [0.0]])
        h, dh = np.diff(u), np.diff(du)
        if np.any(h + dh <= 0.5 * h):
            break
        cand = u + du
        rc, Jc, gc = state(cand)
        gcn = float(np.linalg.norm(gc))
        if not gcn < gn:
            break
        u, r, J, g, gn = cand, rc, Jc, gc, gcn
        if float(np.max(np.abs(step))) <= 1e-15 * float(np.max(np.abs(u))):
            break
    return u


# ----------------------------------------------------------- cubic B-splines
@dataclass(frozen=True, eq=False)
class CubicFit:
    """Result of :func:`optimal_cubic`.

    Attributes
    ----------
    curve : BSplineCurve
        The cubic approximation ``S`` (C2, simple interior knots), with
        ``S(a) = C(a)`` and ``S(b) = C(b)``.
    second_derivative : LinearSplineFit
        The optimal linear spline ``S''`` of ``C''``.
    l1_error : float
        :math:`\\int_a^b \\|C - S\\|_2`.
    bound : float
        :math:`(b - a)^2 / 8 \\cdot \\|C'' - S''\\|_{L_1}` (2.5.1, sharp constant).
    """

    curve: BSplineCurve
    second_derivative: LinearSplineFit
    l1_error: float
    bound: float

    @property
    def knots(self) -> np.ndarray:
        return self.second_derivative.knots

    @property
    def stopped(self) -> str:
        """Empty, or why the knot placement ended early (the time budget)."""
        return self.second_derivative.stopped

    def to_dict(self) -> dict:
        return {
            "knots": self.knots.tolist(),
            "l1_error": float(self.l1_error),
            "bound": float(self.bound),
            "second_derivative_l1_error": float(self.second_derivative.l1_error),
            "iterations": int(self.second_derivative.iterations),
            "converged": bool(self.second_derivative.converged),
            "stopped": self.stopped or None,
            "curve": self.curve.to_dict(),
        }


def integrate_twice(
    knots: np.ndarray, second: np.ndarray, start: np.ndarray, end: np.ndarray
) -> BSplineCurve:
    """The cubic ``S`` with ``S'' =`` the linear spline (``knots``, ``second``), ``S(a) = start``, ``S(b) = end``.

    ``S(t) = start + K (t - a) + int_a^t int_a^s S''`` with ``K`` from the end
    condition; poles of the linear part are the Greville abscissae.
    """
    u = np.asarray(knots, dtype=float)
    a, b = u[0], u[-1]
    t1 = clamped_knots(u, 1)
    spl = BSpline(np.array(t1), np.array(second, dtype=float), 1, extrapolate=False)
    s0 = spl.antiderivative(2)  # zero value and slope at a; knots clamped, degree 3
    t3 = np.array(s0.t)
    c3 = np.array(s0.c)[: t3.size - 4]  # scipy pads c with zeros to len(t)
    end0 = np.asarray(s0(b), dtype=float)
    K = (np.asarray(end) - np.asarray(start) - end0) / (b - a)
    grev = (t3[1:-3] + t3[2:-2] + t3[3:-1]) / 3.0
    poles = c3 + np.asarray(start)[None, :] + (grev - a)[:, None] * K[None, :]
    return BSplineCurve(3, clamped_knots(u, 3), poles)


def optimal_cubic(
    curve: BSplineCurve,
    n_interior: Optional[int] = None,
    knots: Optional[Sequence[float]] = None,
    xtol: float = 1e-15,
    max_nfev: Optional[int] = None,
    max_seconds: Optional[float] = None,
    progress: Optional[Progress] = None,
) -> CubicFit:
    """A cubic B-spline approximation of ``curve`` with ``N`` optimal interior knots (2.5).

    Parameters
    ----------
    curve : BSplineCurve
        A non-rational cubic (plane or space).
    n_interior : int
        ``1 <= N <=`` :data:`MAX_KNOTS` new interior knots (may be omitted
        when ``knots`` is given).
    knots : sequence of float, optional
        Interior start knots for ``C''`` (default uniform on the curve's domain).
    xtol : float
        Tolerance of the knot placement (:func:`curve_knots`).
    max_nfev : int, optional
        Residual evaluations of the knot placement (:func:`curve_knots`).
    max_seconds : float, optional
        Time budget of the knot placement; when it runs out the best knots
        so far are used, and ``stopped`` says so.
    progress : callable, optional
        As :func:`curve_knots`.

    Returns
    -------
    CubicFit
        The cubic ``S`` (C2, simple interior knots, ``S(a) = C(a)``,
        ``S(b) = C(b)``), the optimal ``S''``, the L1 error
        :math:`\\int_a^b \\|C - S\\|_2` and the bound (2.5.1).

    Raises
    ------
    CurveError
        For a rational or non-cubic curve, or bad knot counts.

    Notes
    -----
    Thesis 2.5: ``C''`` of a cubic is a continuous linear spline; its optimal
    knots (2.4.1) give ``S''``, integrated twice with the end points kept
    (module doc, *Cubic B-splines*).  When the least-squares knots are worse
    than the start knots, the start is kept (with a note on
    ``second_derivative``).

    Examples
    --------
    >>> from sketchwb_core.bspline import uniform_knots
    >>> P = [[0, 0], [1, 2], [2, -1], [3, 3], [4, 0], [5, 1], [6, 0]]
    >>> fit = optimal_cubic(BSplineCurve(3, uniform_knots(4), P), 2)
    >>> fit.curve.degree, fit.l1_error <= fit.bound
    (3, True)
    """
    budget = TimeBudget(max_seconds, progress)
    return _optimal_cubic(curve, n_interior, knots, xtol, max_nfev, budget, banded=None, timed=True)


def _cubic_input(curve: Any) -> BSplineCurve:
    if not isinstance(curve, BSplineCurve):
        raise CurveError(f"optimal_cubic needs a BSplineCurve, got {type(curve).__name__}")
    crv = curve.require_polynomial("optimal knots")
    if crv.degree != 3:
        raise CurveError(f"optimal knots for B-splines work on cubic curves (2.5); this one has degree {crv.degree}")
    return crv


def _optimal_cubic(curve, n_interior, knots, xtol, max_nfev, budget: TimeBudget, banded: Optional[bool],
                   timed: bool = False) -> CubicFit:
    """:func:`optimal_cubic` with a shared budget and a choice of solver (:func:`_curve_knots`)."""
    crv = _cubic_input(curve)
    sc = extreme_scale(crv)
    if sc != 1.0:
        fit = _optimal_cubic(crv.scaled(1.0 / sc), n_interior, knots, xtol, max_nfev, budget, banded, timed)
        sd = fit.second_derivative
        sd = dataclasses.replace(sd, values=sd.values * sc, l1_error=sd.l1_error * sc, resnorm=sd.resnorm * sc * sc)
        return CubicFit(fit.curve.scaled(sc), sd, fit.l1_error * sc, fit.bound * sc)
    a, b = crv.domain
    D2 = crv.derivative(2)
    D3 = _linear_slopes(D2)
    d = crv.dim
    comps = [(lambda t, k=k: D2(t)[..., k]) for k in range(d)]
    ders = [(lambda t, k=k: D3(t)[..., k]) for k in range(d)]
    cc = _curve_components(comps, a, b, ders)
    u0 = _start(a, b, n_interior, knots, d, "a B-spline")
    if timed:
        check_time(cc, u0, budget)
    fit = _curve_knots(cc, u0, xtol, max_nfev, budget, banded=banded, stacklevel=4)
    # (2.4.1) minimises the jumps, not the error; C'' of a wild curve can send
    # it to a worse configuration than the start.  Keep the better of the two.
    v0 = np.stack([quarter_lines(c, u0).joined_values() for c in cc], axis=-1)
    e0 = curve_l1_error(_VectorFunction(cc), u0, v0)
    if e0 < fit.l1_error:
        fit = dataclasses.replace(
            fit, knots=u0, values=v0, l1_error=e0,
            note="the least-squares knots were worse than the start knots; the start is kept",
        )
    S = integrate_twice(fit.knots, fit.values, crv(a), crv(b))
    err = _curve_distance_l1(crv, S)
    bound = (b - a) ** 2 / 8.0 * fit.l1_error
    return CubicFit(curve=S, second_derivative=fit, l1_error=err, bound=bound)


def _linear_slopes(lin: BSplineCurve) -> Callable[[np.ndarray], np.ndarray]:
    """The (piecewise constant) derivative of a degree-1 curve, right-continuous."""
    t, P = lin.knots, lin.poles
    breaks = t[1:-1]  # Greville abscissae of degree 1: pole i sits at t[i + 1]
    dt = np.diff(breaks)
    slopes = np.divide(np.diff(P, axis=0), dt[:, None], out=np.zeros((dt.size, P.shape[1])), where=dt[:, None] > 0)

    def d(x: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(breaks, np.asarray(x, dtype=float), side="right") - 1, 0, dt.size - 1)
        return slopes[i]

    return d


def _curve_distance_l1(c1: BSplineCurve, c2: BSplineCurve) -> float:
    """:math:`\\int \\|C_1(t) - C_2(t)\\|_2 dt` over the common domain, split at all knots."""
    br = np.unique(np.concatenate([c1.knots, c2.knots]))
    scale = float(np.max(np.abs(c1.poles))) or 1.0

    def g(x: np.ndarray, k: np.ndarray) -> np.ndarray:
        return np.linalg.norm(c1(x) - c2(x), axis=1)

    return float(np.sum(adaptive_abs_integral(g, br[:-1], br[1:], 1e-14 * scale)))


@dataclass(frozen=True, eq=False)
class OptimalRemoval:
    """The thesis's optimal removal of one knot (2.6), before the poles are chosen.

    Attributes
    ----------
    knots : numpy.ndarray
        Full clamped cubic knot vector with one interior knot less, the
        remaining interior knots re-placed optimally for ``C''`` (2.4.1).
    integrated : BSplineCurve
        The thesis's curve on ``knots``: ``S''`` integrated twice with
        ``S(a) = C(a)`` and ``S(b) = C(b)`` (2.6 step 4).
    """

    knots: np.ndarray
    integrated: BSplineCurve


#: How :func:`remove_knot_optimal` chooses the poles on the optimal knots.
POLE_RULES = ("best", "integrate", "lsq", "minimax")


def optimal_removal(
    curve: BSplineCurve, knot: float, max_nfev: Optional[int] = None, max_seconds: Optional[float] = None
) -> Optional[OptimalRemoval]:
    """Steps 1-4 of the thesis's optimal knot removal (2.6) for one knot.

    1. ``C''`` of the cubic (2.6.1), a continuous linear spline; 2. the knot
    ``knot`` leaves it; 3. the remaining interior knots are the start of the
    plane-curve optimisation (2.4.1) for ``C''``; 4. the optimal ``S''`` is
    integrated twice with the end points of ``curve`` kept (2.5).  With no
    interior knot left, ``S''`` is the quarter-point line of every coordinate.

    The local rule of 2.6.2 (``Q1 = P1 + gamma e``, ``Q3 = P3 + gamma e`` with
    ``e = P2 - alpha P1 - beta P3``) is not needed: step 3 recomputes the best
    lines from ``C''`` itself for the new knots, so the removed linear
    spline's poles never enter the result.  (For the record: the vertex errors
    are ``|gamma1| |e|``, ``|gamma3| |e|`` and ``|1 - alpha gamma1 - beta gamma3| |e|``,
    whose largest value is smallest, ``|e|/2``, at ``gamma1 = gamma3 = 1/2``.)

    Parameters
    ----------
    curve : BSplineCurve
        A non-rational cubic with simple interior knots.
    knot : float
        One of its interior knots (matched to ``1e-12`` of the domain length).
    max_nfev : int, optional
        Residual evaluations of the knot placement (step 3; default as
        :func:`curve_knots`).  Started from the knots of ``C''``, it needs few.
    max_seconds : float, optional
        Time budget of step 3: the best knots so far are used when it runs out.

    Returns
    -------
    OptimalRemoval or None
        ``None`` when ``knot`` is not an interior knot of ``curve`` or the
        curve is not a non-rational cubic with simple interior knots.

    Notes
    -----
    Thesis 2.6, "optimal knot removal", with 2.4.1 for the knots and 2.5 for
    the double integration.  Step 3 uses the banded Levenberg-Marquardt
    solver of :func:`curve_knots` at any size (no dense factorisation).
    :func:`remove_knot_optimal` chooses the poles on these knots;
    :func:`sketchwb_core.knot_removal.remove_knots` uses it as its
    ``"optimal"`` step.

    Examples
    --------
    >>> from sketchwb_core.bspline import uniform_knots
    >>> P = [[0, 0], [1, 2], [2, -1], [3, 3], [4, 0], [5, 1], [6, 0]]
    >>> c = BSplineCurve(3, uniform_knots(4), P)
    >>> res = optimal_removal(c, float(c.knots[5]))
    >>> res.knots.size, res.integrated.n_poles
    (10, 6)
    >>> optimal_removal(c, 0.123) is None
    True
    """
    if not isinstance(curve, BSplineCurve) or curve.degree != 3 or curve.is_rational:
        return None
    crv = curve.require_polynomial("optimal knot removal")
    a, b = crv.domain
    inner, counts = np.unique(crv.knots[4:-4], return_counts=True)
    if inner.size and counts.max() > 1:
        return None
    hit = np.nonzero(np.isclose(inner, float(knot), rtol=0.0, atol=1e-12 * (b - a)))[0]
    if hit.size != 1:
        return None
    rest = np.delete(inner, hit[0])
    if rest.size == 0:
        D2 = crv.derivative(2)
        u = np.array([a, b])
        comps = _curve_components([(lambda t, k=k: D2(t)[..., k]) for k in range(crv.dim)], a, b, None)
        values = np.stack([quarter_lines(c, u).joined_values() for c in comps], axis=-1)
        S = integrate_twice(u, values, crv(a), crv(b))
    else:
        budget = TimeBudget(max_seconds)
        S = _optimal_cubic(crv, None, rest, 1e-15, max_nfev, budget, banded=True).curve
    return OptimalRemoval(knots=np.array(S.knots), integrated=S)


def remove_knot_optimal(
    curve: BSplineCurve, knot: float, poles: str = "best", continuity: str = "C0"
) -> Optional[BSplineCurve]:
    """Remove one interior knot of a cubic the thesis's way (2.6): optimal knots for ``C''``.

    The knot vector is that of :func:`optimal_removal` (``C''`` without the
    knot, the other knots re-placed optimally).  The poles on it:

    * ``"integrate"`` - the thesis's double integration with the end points
      kept (C0 only);
    * ``"lsq"`` - the L2-best curve on the optimal knots
      (:func:`sketchwb_core.refit.lsq_refit`, end conditions kept);
    * ``"minimax"`` - the curve on the optimal knots closest to ``curve`` in
      the maximum distance at equal parameters (Lawson's iteration,
      :func:`sketchwb_core.refit.minimax_refit`);
    * ``"best"`` (default) - the closest of the three (of the last two for C1),
      by the distance the knot removal ranks with (the smaller of the
      parametric and the two-sided distance, estimated from dense samples).

    Double integration fixes ``S`` from ``S''`` and two end points, so the
    L1 error of ``S''`` reaches ``S`` magnified by up to ``(b - a)^2 / 8``
    (2.5.1); the poles fitted to ``C`` itself are usually several times closer
    (benchmarks/report_knot_removal.py).

    Parameters
    ----------
    curve : BSplineCurve
        A non-rational cubic with simple interior knots.
    knot : float
        The interior knot to remove.
    poles : {"best", "integrate", "lsq", "minimax"}
        How the poles are chosen (above).
    continuity : {"C0", "C1"}
        Keep the end points, or also the end first derivatives.

    Returns
    -------
    BSplineCurve or None
        ``None`` when ``knot`` is not an interior knot of ``curve`` or the
        curve is not a non-rational cubic with simple interior knots.

    Raises
    ------
    CurveError
        For an unknown ``poles`` rule or continuity, or ``"integrate"`` with C1 ends.

    Examples
    --------
    >>> from sketchwb_core.bspline import uniform_knots
    >>> P = [[0, 0], [1, 2], [2, -1], [3, 3], [4, 0], [5, 1], [6, 0]]
    >>> c = BSplineCurve(3, uniform_knots(4), P)
    >>> d = remove_knot_optimal(c, 0.5)
    >>> d.n_poles, bool(np.allclose(d(0.0), c(0.0)) and np.allclose(d(1.0), c(1.0)))
    (6, True)
    """
    rule = str(poles).strip().lower()
    if rule not in POLE_RULES:
        raise CurveError(f"poles must be one of {', '.join(POLE_RULES)}; got {poles!r}")
    r = end_order(continuity)
    if rule == "integrate" and r > 0:
        raise CurveError("the thesis's double integration keeps the end points only (C0); use poles='lsq' or 'minimax'")
    res = optimal_removal(curve, knot)
    if res is None:
        return None
    if rule == "integrate":
        return res.integrated
    cands = [] if r > 0 or rule != "best" else [res.integrated]
    try:
        if rule in ("best", "lsq"):
            cands.append(lsq_refit(curve, res.knots, continuity))
        if rule in ("best", "minimax"):
            cands.append(minimax_refit(curve, res.knots, continuity))
    except CurveError:
        if not cands:
            return None
    return cands[0] if len(cands) == 1 else DeviationChecker(curve).closest(cands)
