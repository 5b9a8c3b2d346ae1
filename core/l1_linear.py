"""L1-best continuous linear splines with free knots for functions (thesis 2.2-2.3).

Notation (ours; the thesis's PDF text lost its signs and fraction bars, so every
formula here is re-derived).  The knots are ``a = u_0 < u_1 < ... < u_n = b``:
``n`` pieces, ``N = n - 1`` interior knots.  On piece ``i`` (``1 <= i <= n``,
length ``h_i = u_i - u_(i-1)``) put

.. math::

    \\beta_{i1} = \\tfrac{3u_{i-1} + u_i}{4}, \\qquad
    \\beta_{i2} = \\tfrac{u_{i-1} + 3u_i}{4}                    \\qquad (2.2.3)

and let :math:`l_i` be the line through :math:`(\\beta_{i1}, f(\\beta_{i1}))`
and :math:`(\\beta_{i2}, f(\\beta_{i2}))`, of slope
:math:`m_i = 2 (f(\\beta_{i2}) - f(\\beta_{i1})) / h_i`.

Facts used (each checked numerically in the tests)
--------------------------------------------------
* Lemma (2.2.1, Rice): for strictly convex (or concave) ``f`` the L1-best line
  on an interval interpolates ``f`` at its quarter points, so :math:`l_i` is
  the best line on piece ``i``.  Its values at the piece's ends are
  :math:`l_i(u_{i-1}) = (3f(\\beta_{i1}) - f(\\beta_{i2}))/2` and
  :math:`l_i(u_i) = (3f(\\beta_{i2}) - f(\\beta_{i1}))/2`.
* Kioustelidis-Spyropoulos (2.2.2)/(2.2.4): let
  :math:`E(u) = \\sum_i \\int_{u_{i-1}}^{u_i} |f - l_i|` be the error of the
  piecewise best lines (a *discontinuous* spline).  Since each :math:`l_i` is
  optimal on its piece, the derivative of ``E`` with respect to a knot only
  sees the end values (envelope theorem):
  :math:`\\partial E/\\partial u_i = |f(u_i) - l_i(u_i)| - |f(u_i) - l_{i+1}(u_i)|`,
  and for convex ``f`` both lines lie below ``f`` at ``u_i``, so
  :math:`\\partial E / \\partial u_i = -\\Phi_i` with the *jump*

  .. math::

      \\Phi_i(u) = l_i(u_i) - l_{i+1}(u_i)
      = -\\tfrac12\\bigl(f(\\beta_{i1}) - 3f(\\beta_{i2})
        + 3f(\\beta_{i+1,1}) - f(\\beta_{i+1,2})\\bigr),
      \\quad i = 1, \\dots, n - 1.                                \\qquad (2.2.4)

  The free-knot optimum of the *discontinuous* problem therefore has lines
  that meet at the knots (:math:`\\Phi = 0`): it is continuous, hence it is
  also the L1-best *continuous* linear spline with free knots, and its values
  are the meeting points.  ``Phi`` is the negated gradient of ``E``, so the
  Jacobian of (2.2.4) is symmetric and tridiagonal; :func:`ks_knots` solves it
  by Newton's method.  The thesis writes (2.2.5) as ``+1/2(...)``: a sign is lost;
  it is ``l_(i+1)(u_i) - l_i(u_i)``, the opposite of our ``Phi``, which does not
  change the roots.  The thesis's end coefficients ``alpha_0 = f(u_0)`` and
  ``alpha_(n-1) = f(u_(n+1))`` are not optimal for the free-end L1 problem:
  the optimum takes ``l_1(a)`` and ``l_n(b)`` (checked by brute force).
* Hamideh (2.2.6): move every knot to the intersection of its two lines,
  :math:`u_i^{k+1} = u_i^k + \\Phi_i(u^k) / (m_{i+1} - m_i)`, all at once from the
  lines of step ``k``.  As :math:`\\Phi_i` is the difference of two lines, its
  slope in :math:`u_i` *with the lines frozen* is :math:`m_i - m_{i+1}`, which
  is what the thesis's difference quotient (2.2.9) computes: the iteration is
  a Jacobi-Newton step for (2.2.4) with that frozen-line slope on the diagonal.
  For convex ``f`` the intersection lies in :math:`[\\beta_{i2}, \\beta_{i+1,1}]`,
  where ``f`` is above both lines, so switching lines there is pointwise best:
  the continuous spline made of the old lines on the new knots has error at
  most ``E(u^k)``, and ``E(u^(k+1))`` is at most that (best lines on the new
  pieces).  Both errors decrease monotonically.
* Asymptotics: on a piece of length ``h`` with :math:`f'' \\approx c`, the best
  line's error is :math:`|c| h^3 / 32` (:math:`\\int_0^1 |(t-1/4)(t-3/4)| dt = 1/16`),
  so with the optimal density :math:`\\propto |f''|^{1/3}` the error tends to
  :math:`\\frac{1}{32 n^2} \\bigl(\\int_a^b |f''|^{1/3}\\bigr)^3`.
* Not convex ``f`` (2.3): see :func:`nonconvex_knots`.

References
----------
J. B. Kioustelidis, K. J. Spyropoulos, "L1 approximation of strictly convex
functions by means of first degree splines", Computing 20 (1978) 35-45.
S. Hamideh, "A constructive method for optimal knots", 2002 (thesis ref. [14]).
L. Chieppa, thesis (Bari 2009), sections 2.2-2.3, chapter 3.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Any, Callable, Optional, Sequence

import numpy as np
from scipy.linalg import solve_banded

from .bspline import BSplineCurve, CurveError
from .budget import Progress, TimeBudget, as_budget
from .checks import real_number, whole_number
from .l1_error import QuarterLines, adaptive_abs_integral, best_values, l1_error, lines_error, quarter_lines
from .real_function import Function, check_interval

__all__ = [
    "LinearSplineFit",
    "convexity",
    "ks_knots",
    "hamideh_knots",
    "nonconvex_knots",
    "asymptotic_l1_error",
    "start_knots",
    "jump_jacobian",
    "check_xtol",
    "ordered_step",
    "XTOL",
    "MAX_ITER",
    "HISTORY_VALUES",
    "HISTORY_ERROR_KNOTS",
    # re-exported for convenience
    "Function",
    "best_values",
    "check_interval",
    "l1_error",
    "quarter_lines",
]

Func = Callable[[np.ndarray], np.ndarray]

#: Default stopping rule: the largest knot move below ``XTOL * (b - a)``.
XTOL = 1e-12
#: Default iteration limits (Newton, Hamideh / inflection rule).
MAX_ITER = {"ks": 100, "hamideh": 20000, "nonconvex": 2000}
#: Most numbers kept in ``history_knots`` (the start and the latest steps beyond).
HISTORY_VALUES = 2_000_000
#: Above this many interior knots the per-step error ``E(u^k)`` is not recorded.
HISTORY_ERROR_KNOTS = 20_000


# ------------------------------------------------------------------ results
@dataclass(frozen=True, eq=False)
class LinearSplineFit:
    """A continuous linear spline with its knots, and how it was found.

    Attributes
    ----------
    knots : ndarray, shape (n + 1,)
        All knots, ends included.
    values : ndarray, shape (n + 1,) or (n + 1, d)
        The spline's values at the knots (points for curves).
    l1_error : float
        :math:`\\int_a^b |f - s|` (functions) or :math:`\\int_a^b \\|C - S\\|_2`
        (curves), by adaptive quadrature split at the crossings.
    iterations : int
        Newton steps, Hamideh sweeps, or least-squares function evaluations.
    converged : bool
        Whether the stopping rule was met (otherwise the best result so far).
    method : str
        ``"ks"``, ``"hamideh"``, ``"nonconvex"`` or ``"curve-lsq"``.
    history_knots : ndarray, shape (iterations + 1, n + 1)
        The knots after each step (row 0: the start).
    history_error : ndarray
        ``E(u^k)``, the error of the piecewise best (quarter-point) lines on
        the knots of step ``k`` (functions); the least-squares residual norm
        for curves.
    history_step : ndarray
        Largest knot move of each step (``nan`` for the start).
    resnorm : float
        Sum of squared jumps ``sum Phi_i^2`` at the result (2.4.1).
    note : str
        Anything the caller should know (fallbacks taken).
    stopped : str
        Empty, or why the run ended before its stopping rule was met
        (``"time budget of 30 s reached after 41 iterations"``): the result is
        then the best one so far, and ``converged`` is false.

    Notes
    -----
    The history holds every step while it has at most :data:`HISTORY_VALUES`
    numbers; beyond that ``history_knots`` keeps the start and the latest
    steps only, and with more than :data:`HISTORY_ERROR_KNOTS` interior knots
    ``history_error`` holds ``nan`` (computing ``E`` would cost more than the
    step).
    """

    knots: np.ndarray
    values: np.ndarray
    l1_error: float
    iterations: int
    converged: bool
    method: str
    history_knots: np.ndarray = field(repr=False)
    history_error: np.ndarray = field(repr=False)
    history_step: np.ndarray = field(repr=False)
    resnorm: float = 0.0
    note: str = ""
    stopped: str = ""

    @property
    def n_interior(self) -> int:
        return int(self.knots.size - 2)

    @property
    def interior_knots(self) -> np.ndarray:
        return self.knots[1:-1].copy()

    def __call__(self, x: Any) -> np.ndarray:
        """The spline's value(s) at ``x`` (clipped to the interval)."""
        xx = np.clip(np.asarray(x, dtype=float), self.knots[0], self.knots[-1])
        if self.values.ndim == 1:
            return np.interp(xx, self.knots, self.values)
        return np.stack([np.interp(xx, self.knots, v) for v in self.values.T], axis=-1)

    @property
    def curve(self) -> BSplineCurve:
        """The spline as a degree-1 :class:`BSplineCurve`.

        For a function the curve is its graph ``(x, s(x))`` (for degree 1 the
        Greville abscissae are the knots, so the parameter is ``x``); for a
        plane or space curve the poles are the values.
        """
        t = np.concatenate([[self.knots[0]], self.knots, [self.knots[-1]]])
        if self.values.ndim == 1:
            poles = np.column_stack([self.knots, self.values])
        else:
            poles = self.values
        return BSplineCurve(1, t, poles)

    def to_dict(self) -> dict:
        return {
            "knots": self.knots.tolist(),
            "values": self.values.tolist(),
            "l1_error": float(self.l1_error),
            "iterations": int(self.iterations),
            "converged": bool(self.converged),
            "method": self.method,
            "resnorm": float(self.resnorm),
            "stopped": self.stopped or None,
            **({"note": self.note} if self.note else {}),
        }


def start_knots(a: float, b: float, n_interior: Any, knots: Optional[Sequence[float]] = None) -> np.ndarray:
    """All knots of the start: uniform, or ``a``, the given interior knots, ``b``.

    Parameters
    ----------
    a, b : float
        The interval.
    n_interior : int or None
        ``N >= 1`` interior knots; may be ``None`` when ``knots`` is given.
    knots : sequence of float, optional
        Interior start knots (strictly increasing, inside ``(a, b)``); the
        ends may be included.
    """
    if knots is None:
        n = _check_count(n_interior)
        return np.linspace(a, b, n + 2)
    k = np.asarray(knots, dtype=float).ravel()
    if k.size >= 2 and k[0] == a and k[-1] == b:
        k = k[1:-1]
    if not np.all(np.isfinite(k)):
        raise CurveError("the start knots must be finite numbers")
    if n_interior is not None and _check_count(n_interior) != k.size:
        raise CurveError(f"{k.size} start knots given but {n_interior} interior knots asked for")
    _check_count(k.size)
    if np.any(k <= a) or np.any(k >= b):
        raise CurveError(f"the start knots must lie strictly inside ({a:g}, {b:g}), got {k.tolist()}")
    if np.any(np.diff(k) <= 0):
        raise CurveError(f"the start knots must be strictly increasing, got {k.tolist()}")
    return np.concatenate([[a], k, [b]])


def _check_count(n: Any) -> int:
    ni = whole_number(n, "the number of interior knots")
    if ni < 1:
        raise CurveError(f"at least one interior knot is needed (N >= 1), got N = {ni}")
    return ni


# ----------------------------------------------------------------- convexity
def convexity(f: Func | Function, a: float, b: float) -> tuple[int, np.ndarray]:
    """Sign of the convexity of ``f`` on ``[a, b]`` from second differences.

    Returns
    -------
    sign : int
        ``+1`` (convex), ``-1`` (concave), ``0`` (neither, or linear).
    changes : ndarray
        Approximate places where the second differences change sign.
    """
    F = f if isinstance(f, Function) else Function(f, a, b)
    y = F.grid_values
    d2 = y[:-2] - 2 * y[1:-1] + y[2:]
    tol = 16 * np.finfo(float).eps * F.scale
    pos, neg = d2 > tol, d2 < -tol
    x = F.grid[1:-1]
    if pos.any() and not neg.any():
        return 1, np.empty(0)
    if neg.any() and not pos.any():
        return -1, np.empty(0)
    if not pos.any() and not neg.any():
        return 0, np.empty(0)
    s = np.where(pos, 1, np.where(neg, -1, 0))
    nz = np.nonzero(s)[0]
    ch = nz[:-1][s[nz[:-1]] != s[nz[1:]]]
    nxt = nz[1:][s[nz[:-1]] != s[nz[1:]]]
    return 0, 0.5 * (x[ch] + x[nxt])


def _require_convex(F: Function, method: str) -> int:
    sign, changes = convexity(F, F.a, F.b)
    if sign == 0:
        where = (
            "f'' changes sign near x = " + ", ".join(f"{c:.4g}" for c in changes[:5])
            if changes.size
            else "f is linear there"
        )
        raise CurveError(
            f"method {method!r} needs a strictly convex or concave function on [{F.a:g}, {F.b:g}], "
            f"but {where}; use method 'auto' or 'nonconvex'"
        )
    return sign


# ------------------------------------------------------------------- Newton (K-S)
def jump_jacobian(F: Function, lines: QuarterLines) -> np.ndarray:
    """Jacobian of the jumps :math:`\\Phi_i` (2.2.4) in the interior knots, exact from ``f'``.

    Tridiagonal and symmetric, in the banded form of
    :func:`scipy.linalg.solve_banded` (shape ``(3, N)``): used by Newton's
    method here and by the plane-curve least squares of
    :func:`sketchwb_core.optimal_knots.curve_knots` (2.4.1).
    """
    D1, D2 = F.d1(lines.beta1), F.d1(lines.beta2)
    n = D1.size
    ab = np.zeros((3, n - 1))
    ab[1] = (9 * D2[:-1] - D1[:-1]) / 8 - (9 * D1[1:] - D2[1:]) / 8
    off = 3.0 / 8.0 * (D2[1:-1] - D1[1:-1])  # d Phi_j / d u_(j+1) = d Phi_(j+1) / d u_j
    ab[0, 1:] = off
    ab[2, :-1] = off
    return ab


def _hamideh_update(lines: QuarterLines, u: np.ndarray, scale: float) -> np.ndarray:
    """Knots at the intersections of neighbouring lines (2.2.6), kept in [beta_i2, beta_(i+1,1)]."""
    phi = lines.jumps
    dm = lines.slope[1:] - lines.slope[:-1]
    lo, hi = lines.beta2[:-1], lines.beta1[1:]
    flat = np.abs(dm) * (hi - lo) <= 1e-14 * scale
    safe = np.where(flat, 1.0, dm)
    new = np.where(flat, u[1:-1], u[1:-1] + phi / safe)
    new = np.clip(new, lo, hi)
    return np.concatenate([u[:1], new, u[-1:]])


@dataclass
class _History:
    knots: list = field(default_factory=list)
    error: list = field(default_factory=list)
    step: list = field(default_factory=list)

    def add(self, u: np.ndarray, e: float, s: float) -> None:
        self.knots.append(u.copy())
        if len(self.knots) > 2 and len(self.knots) * u.size > HISTORY_VALUES:
            del self.knots[1]  # the oldest step after the start
        self.error.append(e)
        self.step.append(s)

    def records_error(self, u: np.ndarray) -> bool:
        """Whether ``E(u^k)`` is recorded for knots like ``u`` (:data:`HISTORY_ERROR_KNOTS`)."""
        return u.size - 2 <= HISTORY_ERROR_KNOTS

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return np.array(self.knots), np.array(self.error), np.array(self.step)


def _finish(
    F: Function, u: np.ndarray, hist: _History, it: int, converged: bool, method: str,
    values: Optional[np.ndarray] = None, note: str = "", stopped: str = "",
) -> LinearSplineFit:
    lines = quarter_lines(F, u)
    v = lines.joined_values() if values is None else values
    err = l1_error(F, u, v)
    hk, he, hs = hist.arrays()
    if stopped:
        warnings.warn(f"{method}: {stopped}; returning the best knots found", RuntimeWarning, stacklevel=3)
    elif not converged:
        warnings.warn(
            f"{method}: no convergence after {it} iterations (last knot move {hs[-1]:.3g}); "
            "returning the best knots found",
            RuntimeWarning,
            stacklevel=3,
        )
    return LinearSplineFit(
        knots=u.copy(), values=np.asarray(v, dtype=float), l1_error=err, iterations=it,
        converged=converged and not stopped, method=method, history_knots=hk, history_error=he,
        history_step=hs, resnorm=float(np.sum(lines.jumps**2)), note=note, stopped=stopped,
    )


def _setup(f, a, b, n_interior, knots, df, d2f) -> tuple[Function, np.ndarray]:
    F = Function(f, a, b, df=df, d2f=d2f)
    return F, start_knots(F.a, F.b, n_interior, knots)


def _iteration_cap(max_iter: Any, method: str) -> int:
    """``max_iter`` checked (a whole number >= 1), or the default of ``method``."""
    return MAX_ITER[method] if max_iter is None else whole_number(max_iter, "max_iter", minimum=1)


def ordered_step(u: np.ndarray, step: np.ndarray, fraction: float) -> tuple[np.ndarray, float]:
    """A knot step that keeps the knots ordered: ``(du, alpha)``.

    ``du`` is ``step`` (the interior knots' moves) padded with the fixed ends;
    ``alpha <= 1`` is the largest step length with which no gap
    :math:`h_i = u_{i+1} - u_i` shrinks by more than ``fraction`` of itself:
    :math:`\\alpha = \\min(1, \\min_{\\Delta h_i < 0} f\\, h_i / (-\\Delta h_i))`.
    """
    du = np.concatenate([[0.0], step, [0.0]])
    h, dh = np.diff(u), np.diff(du)
    shrink = dh < 0
    alpha = min(1.0, float(np.min(fraction * h[shrink] / -dh[shrink]))) if shrink.any() else 1.0
    return du, alpha


def check_xtol(xtol: Any) -> float:
    """``xtol``, a relative knot move, checked: a finite number in ``[0, 0.5]``."""
    return real_number(xtol, "xtol", minimum=0.0, maximum=0.5)


class _Clock:
    """The time budget of an iteration, with the duration of its last step as the reserve.

    A step whose expected duration (twice the last one: the step, then the
    final error) does not fit into what is left is not started.
    """

    def __init__(self, max_seconds: Any, progress: Any, what: str, budget: Optional[TimeBudget] = None):
        self.budget = as_budget(max_seconds, progress, budget)
        self.what = what
        self.last = time.monotonic()
        self.step = 0.0
        self.reserve = 0.0  # seconds kept for the work after the loop

    def stop(self, done: int) -> str:
        """The ``stopped`` message if the next step does not fit, else ``""``."""
        if self.budget.expired(reserve=2.0 * self.step + self.reserve):
            return self.budget.stop_message(f"{done} {self.what}")
        return ""

    def tick(self, done: int, message: str) -> None:
        """Report a finished step; its duration (the report included) is the next reserve."""
        self.budget.report(done, None, message)
        now = time.monotonic()
        self.step, self.last = now - self.last, now


def _convex_start(f, a, b, n_interior, knots, df, method: str, max_iter: Optional[int]):
    """The common start of the convex iterations: the function, start knots,
    iteration cap, the quarter-point lines and a history holding the start."""
    F, u = _setup(f, a, b, n_interior, knots, df, None)
    _require_convex(F, method)
    cap = _iteration_cap(max_iter, method)
    hist = _History()
    lines = quarter_lines(F, u)
    hist.add(u, lines_error(F, u, lines, True) if hist.records_error(u) else math.nan, math.nan)
    return F, u, cap, hist, lines


def ks_knots(
    f: Func,
    a: float,
    b: float,
    n_interior: Optional[int] = None,
    knots: Optional[Sequence[float]] = None,
    df: Optional[Func] = None,
    xtol: float = XTOL,
    max_iter: Optional[int] = None,
    max_seconds: Optional[float] = None,
    progress: Optional[Progress] = None,
    _budget: Optional[TimeBudget] = None,
) -> LinearSplineFit:
    """Optimal knots for strictly convex (or concave) ``f`` by Newton on (2.2.4).

    Solves :math:`\\Phi_i(u) = 0`, ``i = 1..N``, with the symmetric tridiagonal
    Jacobian (``f'`` at the quarter points; ``df`` or finite differences):

    .. math::

        \\frac{\\partial \\Phi_i}{\\partial u_{i-1}} = \\tfrac38 (f'(\\beta_{i2}) - f'(\\beta_{i1})),\\quad
        \\frac{\\partial \\Phi_i}{\\partial u_i} = \\tfrac{9 f'(\\beta_{i2}) - f'(\\beta_{i1})}{8}
            - \\tfrac{9 f'(\\beta_{i+1,1}) - f'(\\beta_{i+1,2})}{8},\\quad
        \\frac{\\partial \\Phi_i}{\\partial u_{i+1}} = \\tfrac38 (f'(\\beta_{i+1,2}) - f'(\\beta_{i+1,1})).

    Steps are shortened to keep the knots ordered and to decrease
    :math:`\\|\\Phi\\|`; when that fails a Hamideh step (always a descent step
    for ``E``) is taken instead.  The thesis's alternative, marching
    ``u_(i+1)`` from ``u_(i-1), u_i`` and shooting on ``u_1``, is not used: it
    is unstable for more than a few knots.

    Parameters
    ----------
    f : callable
        Strictly convex or strictly concave on ``[a, b]``.
    a, b : float
        The interval.
    n_interior : int
        ``N >= 1`` interior knots (may be omitted when ``knots`` is given).
    knots : sequence of float, optional
        Interior start knots (default uniform).
    df : callable, optional
        ``f'`` (default: finite differences).
    xtol : float
        Stop when the largest knot move is below ``xtol * (b - a)``; in ``[0, 0.5]``.
    max_iter : int, optional
        Newton steps, ``>= 1`` (default 100).
    max_seconds : float, optional
        Time budget: no step is started that would end past it; the best
        knots so far are returned with ``stopped`` set (and a ``RuntimeWarning``).
    progress : callable, optional
        ``progress(iteration, None, message)`` after each step.

    Returns
    -------
    LinearSplineFit
        ``values`` are the meeting points of the lines (``l_1(a)``,
        ``l_n(b)`` at the ends).

    Raises
    ------
    CurveError
        For bad input, or an ``f`` that is not strictly convex or concave.

    Examples
    --------
    >>> r = ks_knots(lambda x: x**3 + x**2, 0.0, 1.0, 2)
    >>> [round(float(k), 6) for k in r.knots]
    [0.0, 0.383139, 0.706924, 1.0]
    """
    xtol = check_xtol(xtol)
    clock = _Clock(max_seconds, progress, "Newton steps", _budget)
    F, u, max_iter, hist, lines = _convex_start(f, a, b, n_interior, knots, df, "ks", max_iter)
    L = F.b - F.a
    converged = False
    it = 0
    note = stopped = ""
    for it in range(1, max_iter + 1):
        stopped = clock.stop(it - 1)
        if stopped:
            it -= 1
            break
        phi = lines.jumps
        nphi = float(np.linalg.norm(phi))
        step = None
        if nphi > 0:
            try:
                step = solve_banded((1, 1), jump_jacobian(F, lines), -phi)
            except (np.linalg.LinAlgError, ValueError):
                step = None
        new = None
        if step is not None and np.all(np.isfinite(step)):
            du, alpha = ordered_step(u, step, 0.9)
            for _ in range(40):
                cand = u + alpha * du
                cl = quarter_lines(F, cand)
                if np.linalg.norm(cl.jumps) <= (1 - 1e-4 * alpha) * nphi or np.max(np.abs(alpha * du)) <= xtol * L:
                    new, lines_new = cand, cl
                    break
                alpha *= 0.5
        if new is None:
            if nphi == 0:
                converged = True
                break
            new = _hamideh_update(lines, u, F.scale)
            lines_new = quarter_lines(F, new)
            note = "Newton steps failed at times; Hamideh steps were taken"
        move = float(np.max(np.abs(new - u)))
        u, lines = new, lines_new
        hist.add(u, lines_error(F, u, lines, True) if hist.records_error(u) else math.nan, move)
        clock.tick(it, f"largest knot move {move:.3g}")
        if move <= xtol * L:
            converged = True
            break
    return _finish(F, u, hist, it, converged, "ks", note=note, stopped=stopped)


def hamideh_knots(
    f: Func,
    a: float,
    b: float,
    n_interior: Optional[int] = None,
    knots: Optional[Sequence[float]] = None,
    xtol: float = XTOL,
    max_iter: Optional[int] = None,
    record_error: bool = True,
    max_seconds: Optional[float] = None,
    progress: Optional[Progress] = None,
    _budget: Optional[TimeBudget] = None,
) -> LinearSplineFit:
    """Optimal knots for strictly convex (or concave) ``f`` by Hamideh's iteration (2.2.6).

    .. math::

        u_i^{k+1} = u_i^k + \\frac{\\Phi_i(u^k)}{m^k_{i+1} - m^k_i},

    the intersection of :math:`l_i^k` and :math:`l_{i+1}^k`, for all ``i`` at
    once (Jacobi form, 2.2.9).  No derivatives are needed.  ``history_error``
    holds ``E(u^k)``, which decreases monotonically (see the module notes).
    The result is the spline of the last lines joined at their intersections
    (the new knots): its error is at most ``E`` of the previous knots, so
    even a run stopped early is never worse than the best continuous spline
    on the start knots.

    Parameters are those of :func:`ks_knots` (``max_iter`` default 20000);
    ``record_error=False`` skips computing ``E(u^k)`` at every step.
    """
    xtol = check_xtol(xtol)
    clock = _Clock(max_seconds, progress, "sweeps", _budget)
    F, u, max_iter, hist, lines = _convex_start(f, a, b, n_interior, knots, None, "hamideh", max_iter)
    L = F.b - F.a
    converged = False
    it = 0
    values = None
    stopped = ""
    for it in range(1, max_iter + 1):
        stopped = clock.stop(it - 1)
        if stopped:
            it -= 1
            break
        new = _hamideh_update(lines, u, F.scale)
        move = float(np.max(np.abs(new - u)))
        values = _lines_at(lines, new)
        u = new
        lines = quarter_lines(F, u)
        hist.add(u, lines_error(F, u, lines, True) if record_error and hist.records_error(u) else math.nan, move)
        clock.tick(it, f"largest knot move {move:.3g}")
        if move <= xtol * L:
            converged = True
            break
    return _finish(F, u, hist, it, converged, "hamideh", values=values, stopped=stopped)


def _lines_at(lines: QuarterLines, u: np.ndarray) -> np.ndarray:
    """The spline made of the given lines switched at the knots ``u``: its values there.

    Line ``i`` is used on ``[u_(i-1), u_i]``; at an interior knot the value of
    the left line is taken (both agree when ``u`` are their intersections,
    as after a Hamideh step).  This spline's error is at most ``E`` of the
    knots the lines were made on (module notes), which is at most the error
    of any continuous spline on those knots.
    """
    right = lines.f2 + lines.slope * (u[1:] - lines.beta2)
    left0 = lines.f1[0] + lines.slope[0] * (u[0] - lines.beta1[0])
    return np.concatenate([[left0], right])


# ------------------------------------------------------- not convex (thesis 2.3)
def _inflection(F: Function, lo: float, hi: float, tol: float) -> Optional[float]:
    """A zero of ``f''`` in ``[lo, hi]`` by regula falsi (Illinois), nearest to the midpoint.

    The thesis (2.3.3) takes one secant step of ``f''`` from the midpoint
    :math:`\\beta` with the slope between the ends,
    :math:`\\beta_f = \\beta - f''(\\beta)(\\beta_{i+1,1} - \\beta_{i2})/(f''(\\beta_{i+1,1}) - f''(\\beta_{i2}))`;
    we iterate false position on the bracketing half to convergence.
    """
    mid = 0.5 * (lo + hi)
    x = np.array([lo, mid, hi])
    d = F.d2(x)
    roots = []
    for (p, q), (fp, fq) in zip(((lo, mid), (mid, hi)), ((d[0], d[1]), (d[1], d[2]))):
        if fp == 0 or fq == 0:
            roots.append(p if fp == 0 else q)
        elif fp * fq < 0:
            roots.append(_false_position(lambda t: float(F.d2(np.array([t]))[0]), p, q, fp, fq, tol))
    if not roots:
        return None
    return min(roots, key=lambda r: abs(r - mid))


def _false_position(g: Callable[[float], float], p: float, q: float, gp: float, gq: float, tol: float) -> float:
    """Root of ``g`` in the bracket ``[p, q]`` (``gp * gq < 0``) by the Illinois false position."""
    side = 0
    r = p
    for _ in range(200):
        r = (p * gq - q * gp) / (gq - gp)
        gr = g(r)
        if gr == 0 or q - p <= tol:
            break
        if gr * gq > 0:  # r replaces q
            q, gq = r, gr
            if side == -1:
                gp *= 0.5
            side = -1
        else:  # r replaces p
            p, gp = r, gr
            if side == 1:
                gq *= 0.5
            side = 1
    return r


def nonconvex_knots(
    f: Func,
    a: float,
    b: float,
    n_interior: Optional[int] = None,
    knots: Optional[Sequence[float]] = None,
    d2f: Optional[Func] = None,
    df: Optional[Func] = None,
    xtol: float = XTOL,
    max_iter: Optional[int] = None,
    accelerate: bool = True,
    max_seconds: Optional[float] = None,
    progress: Optional[Progress] = None,
    _budget: Optional[TimeBudget] = None,
) -> LinearSplineFit:
    """Knots for any continuous ``f`` by the thesis's inflection rule (2.3).

    For each interior knot ``u_i`` (all at once, from the lines of the current
    knots) with :math:`m_i, m_{i+1}` the slopes of its two lines and
    :math:`m_{i+1/2}` that of the chord from :math:`\\beta_{i2}` to
    :math:`\\beta_{i+1,1}`:

    * the intersection of the lines is at
      :math:`x = c + d\\,(m_i + m_{i+1} - 2 m_{i+1/2})/(m_{i+1} - m_i)` with ``c``
      and ``d`` the midpoint and half-length of
      :math:`[\\beta_{i2}, \\beta_{i+1,1}]` (the thesis's formula with its lost
      bars and signs restored).  It falls inside that interval iff
      :math:`|m_i + m_{i+1} - 2m_{i+1/2}| < |m_{i+1} - m_i|`, i.e. iff
      :math:`m_{i+1/2}` lies strictly between :math:`m_i` and :math:`m_{i+1}`:
      the four points are locally convex or concave.  Then the new knot is the
      intersection (Hamideh's rule);
    * otherwise the new knot is an inflection point of ``f`` in
      :math:`[\\beta_{i2}, \\beta_{i+1,1}]` (false position on ``f''``,
      2.3.3, started at the midpoint);
    * if :math:`m_i = m_{i+1}`, or no inflection is found there, the new knot
      is the midpoint :math:`(\\beta_{i2} + \\beta_{i+1,1})/2`.

    The "working interval" is read as :math:`[\\beta_{i2}, \\beta_{i+1,1}]`
    (the thesis's regula falsi uses ``f''`` at its ends): every new knot then
    lies in it, so the knots stay ordered.  At inflection knots the two lines
    do not meet, so the values are not the lines' meeting points: the result's
    values are the L1-best values on the final knots (:func:`best_values`).
    If the start knots (with their best values) are better, they are returned
    (with a note).

    Like Hamideh's, these sweeps converge linearly, slowly for many knots.
    With ``accelerate`` (default), once the rule chosen for every knot has
    stayed the same for two sweeps, Newton's method solves the sweep's
    fixed-point equations with those rules (lines meeting, :math:`\\Phi_i = 0`,
    at intersection knots; :math:`u_i = (u_{i-1} + u_{i+1})/2` at midpoint
    knots; inflection knots held); the following sweeps then confirm the
    fixed point (or carry on if a rule changes).  The fixed point is the
    thesis's; only the way to it is shorter.

    Parameters are those of :func:`ks_knots`; ``d2f`` is ``f''`` (default:
    finite differences), ``df`` is ``f'`` (Newton and :func:`best_values`).
    """
    xtol = check_xtol(xtol)
    clock = _Clock(max_seconds, progress, "sweeps", _budget)
    F, u0 = _setup(f, a, b, n_interior, knots, df, d2f)
    max_iter = _iteration_cap(max_iter, "nonconvex")
    L = F.b - F.a
    u = u0.copy()
    hist = _History()
    lines = quarter_lines(F, u)
    hist.add(u, lines_error(F, u, lines, False) if hist.records_error(u) else math.nan, math.nan)
    # the best values on the start knots, first: their time is kept in reserve
    # for the best values on the final knots
    t0 = time.monotonic()
    left = clock.budget.remaining() - clock.budget.reserve
    share = None if not clock.budget.limited else TimeBudget(max(left, 0.0) / 4)
    v0, e0 = best_values(F, u0, budget=share)
    clock.reserve = time.monotonic() - t0
    clock.last = time.monotonic()
    converged = False
    it = 0
    stopped = ""
    labels_prev, stable = None, 0
    for it in range(1, max_iter + 1):
        stopped = clock.stop(it - 1)
        if stopped:
            it -= 1
            break
        new, labels = _nonconvex_update(F, lines, u, xtol * L)
        stable = stable + 1 if labels_prev is not None and np.array_equal(labels, labels_prev) else 0
        labels_prev = labels
        if accelerate and stable >= 2 and np.any(labels != 1):
            new = _fixed_point_newton(F, new, labels, xtol * L)
        move = float(np.max(np.abs(new - u)))
        u = new
        lines = quarter_lines(F, u)
        hist.add(u, lines_error(F, u, lines, False) if hist.records_error(u) else math.nan, move)
        clock.tick(it, f"largest knot move {move:.3g}")
        if move <= xtol * L:
            converged = True
            break
    v, e = (v0, e0) if it == 0 else best_values(F, u, budget=clock.budget)
    note = ""
    if e0 < e:
        u, v = u0, v0
        note = "the inflection rule did not improve on the start knots; the start is returned"
    return _finish(F, u, hist, it, converged, "nonconvex", values=v, note=note, stopped=stopped)


#: Rules of the inflection method, as labels per interior knot.
RULE_INTERSECTION, RULE_INFLECTION, RULE_MIDPOINT = 0, 1, 2


def _fixed_point_residual(F: Function, u: np.ndarray, labels: np.ndarray) -> tuple[np.ndarray, QuarterLines]:
    lines = quarter_lines(F, u)
    R = np.where(labels == RULE_INTERSECTION, lines.jumps, 0.0)
    R = np.where(labels == RULE_MIDPOINT, u[1:-1] - 0.5 * (u[:-2] + u[2:]), R)
    return R, lines


def _fixed_point_newton(F: Function, u: np.ndarray, labels: np.ndarray, tol: float, max_steps: int = 30) -> np.ndarray:
    """Newton's method on the fixed-point equations of the inflection rule with frozen rules."""
    R, lines = _fixed_point_residual(F, u, labels)
    nr = float(np.linalg.norm(R))
    for _ in range(max_steps):
        if nr == 0:
            break
        ab = jump_jacobian(F, lines)
        other = labels != RULE_INTERSECTION
        mid = labels == RULE_MIDPOINT
        ab[1, other] = 1.0
        # row i lives in ab[0, i + 1] (super-diagonal) and ab[2, i - 1] (sub-diagonal)
        ab[0, 1:] = np.where(other[:-1], np.where(mid[:-1], -0.5, 0.0), ab[0, 1:])
        ab[2, :-1] = np.where(other[1:], np.where(mid[1:], -0.5, 0.0), ab[2, :-1])
        try:
            step = solve_banded((1, 1), ab, -R)
        except (np.linalg.LinAlgError, ValueError):
            break
        if not np.all(np.isfinite(step)):
            break
        du, alpha = ordered_step(u, step, 0.5)
        accepted = False
        for _try in range(30):
            cand = u + alpha * du
            Rc, lc = _fixed_point_residual(F, cand, labels)
            nc = float(np.linalg.norm(Rc))
            if nc < nr:
                u, R, lines, nr, accepted = cand, Rc, lc, nc, True
                break
            alpha *= 0.5
        if not accepted or float(np.max(np.abs(alpha * du))) <= tol:
            break
    return u


def _nonconvex_update(
    F: Function, lines: QuarterLines, u: np.ndarray, tol: float
) -> tuple[np.ndarray, np.ndarray]:
    """One sweep of the inflection rule: the new knots and the rule used for each."""
    m = lines.slope
    mi, mj = m[:-1], m[1:]
    lo, hi = lines.beta2[:-1], lines.beta1[1:]
    mhalf = (lines.f1[1:] - lines.f2[:-1]) / (hi - lo)
    c, d = 0.5 * (lo + hi), 0.5 * (hi - lo)
    new = u.copy()
    flat = np.abs(mj - mi) * (hi - lo) <= 1e-14 * F.scale
    convex4 = (mi - mhalf) * (mj - mhalf) < 0
    snap = max(tol, F.inflection_noise)
    labels = np.full(mi.size, RULE_MIDPOINT)
    for j in range(mi.size):
        if flat[j]:
            x = c[j]
        elif convex4[j]:
            x = c[j] + d[j] * (mi[j] + mj[j] - 2 * mhalf[j]) / (mj[j] - mi[j])
            labels[j] = RULE_INTERSECTION
        else:
            r = _inflection(F, lo[j], hi[j], tol)
            x = c[j] if r is None else r
            if r is not None:
                labels[j] = RULE_INFLECTION
                if abs(r - u[j + 1]) <= snap:
                    x = u[j + 1]  # already at this inflection (to the accuracy of f'')
        new[j + 1] = min(max(x, lo[j]), hi[j])
    return new, labels


# -------------------------------------------------------------- asymptotics
def asymptotic_l1_error(f: Func, a: float, b: float, n_pieces: int, d2f: Optional[Func] = None) -> float:
    """:math:`\\frac{1}{32 n^2}\\bigl(\\int_a^b |f''|^{1/3} dx\\bigr)^3`, the limit error for ``n`` pieces."""
    F = Function(f, a, b, d2f=d2f)
    if n_pieces < 1:
        raise CurveError(f"need at least one piece, got {n_pieces}")
    # adaptive Gauss-Legendre on the check grid's pieces (vectorised; |f''|^(1/3)
    # is not smooth where f'' vanishes, which the adaptive rule resolves)
    br = F.grid

    def g(x: np.ndarray, k: np.ndarray) -> np.ndarray:
        return np.abs(F.d2(x)) ** (1.0 / 3.0)

    scale = float(np.max(np.abs(F.d2(br)))) ** (1.0 / 3.0)
    val = float(np.sum(adaptive_abs_integral(g, br[:-1], br[1:], 1e-13 * max(scale, 1e-300))))
    return val**3 / (32.0 * n_pieces**2)
