"""Knot removal: one knot, a number of knots, or as many as a tolerance allows.

Thesis 2.6 compares two ways of removing a knot from a cubic B-spline: the
*standard* one (Tiller's algorithm, :mod:`core.tiller`), which is local and
keeps the other knots where they are, and the thesis's *optimal* one, which
works on :math:`C''` and re-places the remaining knots optimally
(:mod:`core.optimal_knots`, plugged in through :data:`METHODS`; see *The
optimal method* below).  This
module adds a third step, the *least-squares refit*: the L2-best curve on the
reduced knot vector,

.. math::

    \\tilde C = \\arg\\min_{D \\in S_p(\\tilde U)} \\int_a^b \\lVert C(u) - D(u) \\rVert^2 du
    \\quad\\text{subject to}\\quad D^{(d)}(a) = C^{(d)}(a),\\ D^{(d)}(b) = C^{(d)}(b),
    \\ d = 0..r,

(``r = 0`` for C0, ``1`` for C1), always fitted to the *original* curve, so
that errors of successive removals do not add up.  The integral is exact:
Gauss-Legendre with ``p + 1`` nodes on every span of the original knots,
which contain the reduced ones.  Optionally the interior knots are then moved
(:func:`move_knots`: the same fit, minimised over the knot positions).

Tolerance-driven reduction (:func:`remove_knots` with ``tol``) is greedy.
With the least-squares step available it starts with *batches*: one copy
each of the ``B`` knots with the smallest Tiller bounds goes in a single
refit, ``B`` halving on failure (a cheap way through the knots that are
clearly redundant; every accepted batch is a state the one-by-one process
could reach).  Then one knot copy at a time: the candidates (one copy of
each distinct interior knot) are ranked by Tiller's bound on the current
curve (:func:`core.tiller.removal_bounds`); the best
:data:`CANDIDATES_PER_STEP` are tried with every available method, each
result is measured against the *original* curve (dense samples at equal
parameters and, if that is above the tolerance, the two-sided geometric
distance from local foot points), and the removal with the smallest
deviation within ``tol * (1 - SAFETY)`` is taken.  The optimal step, far
costlier, is tried only where the others all fail (or alone, when asked
for).  When no candidate passes, the knots are moved (:func:`move_knots`)
and the loop goes on.  The result is finally measured with
:func:`core.curve_distance.curve_deviation` (the true two-sided distance,
never below it within its stated accuracy); if that exceeds the tolerance,
the last steps are undone until it does not.

``method`` in the result tells which step made the final curve; ``steps``
lists every removal with its method.

The optimal method
------------------
``METHODS["optimal"]`` takes the knot vector of the thesis's optimal removal,
``core.optimal_knots.optimal_removal(curve, knot)`` (2.6: ``C''`` without the
knot, the other knots re-placed optimally for ``C''`` by 2.4.1), and chooses
the poles on it.  Printed as in the thesis, the poles come from integrating
the optimal ``S''`` twice with the end points kept; the error of ``S''``
then reaches ``S`` magnified by up to ``(b - a)^2 / 8`` (2.5.1), and on
random cubics that curve is farther from ``C`` than Tiller's
(benchmarks/report_knot_removal.py).  So the step also fits the original
curve on the same knots, by least squares (:func:`lsq_refit`) and in the
maximum norm (*minimax refit*, :func:`minimax_refit`, Lawson's iteration), and
on the kept knots where re-placing them does not help; it returns whichever
of these candidates is closest (two-sided sampled distance).  The end
conditions are those of ``continuity`` (double integration only for C0).  It
applies to non-rational cubics with simple interior knots; elsewhere
``method="optimal"`` raises a :class:`~core.bspline.CurveError` saying why,
and ``auto`` uses the other methods.

References
----------
L. Chieppa, thesis (2009), 2.6 and table 3.6.  W. Tiller, CAD 24 (1992)
445-453.  L. Piegl, W. Tiller, *The NURBS Book* (1997), 5.4 and 9.4.
T. Lyche, K. Morken, "Knot removal for parametric B-spline curves and
surfaces", CAGD 4 (1987) 217-230 (removal by least squares, the data-reduction view).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Callable

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.interpolate import BSpline

from .bspline import BSplineCurve, CurveError
from .curve_distance import _Poly, curve_deviation, local_distances
from .tiller import interior_knots, removal_step

__all__ = [
    "KnotRemovalResult",
    "StepInfo",
    "METHODS",
    "available_methods",
    "remove_knot",
    "remove_knots",
    "lsq_refit",
    "minimax_refit",
    "move_knots",
    "parse_method",
    "OPTIMAL_MODULE",
]

#: Where the thesis's optimal removal lives (issue 5); looked up lazily.
OPTIMAL_MODULE = "core.optimal_knots"
#: Candidates (ranked by Tiller's bound) tried per greedy step.
CANDIDATES_PER_STEP = 4
#: Candidates per step for the costly optimal step (alone, or as the fallback).
OPTIMAL_CANDIDATES = 2
#: The in-loop check accepts a step below ``tol * (1 - SAFETY)``: it samples,
#: and the final measurement must not exceed ``tol``.
SAFETY = 0.02
#: Function evaluations (not counting the finite-difference Jacobian) when moving knots.
MOVE_ITERATIONS = 12
#: Samples per original knot span of the in-loop check (times degree + 1).
CHECK_SAMPLES = 4
#: Lawson iterations of the minimax refit, and its samples per knot span.
MINIMAX_ITERATIONS = 60
MINIMAX_SAMPLES = 12
#: The minimax refit stops once its best maximum is within this factor of Lawson's lower bound.
MINIMAX_RTOL = 0.01
#: Up to this many poles the minimax refit works with dense matrices.
MINIMAX_DENSE = 400
_CONTINUITY = {"C0": 0, "C1": 1}


# ------------------------------------------------------------------ results
@dataclass(frozen=True)
class StepInfo:
    """One removal: the knot, the method whose result was taken, its deviation."""

    knot: float
    method: str
    deviation: float
    poles: int


@dataclass(frozen=True)
class KnotRemovalResult:
    """Result of :func:`remove_knot` / :func:`remove_knots`.

    Attributes
    ----------
    curve : BSplineCurve
        The reduced curve.
    max_deviation : float
        Two-sided geometric distance between the input and ``curve``
        (:func:`core.curve_distance.curve_deviation`: not below the true value).
    parametric_deviation : float
        Certified bound of the distance at equal parameters.
    method : str
        How the final curve was made: ``"standard"``, ``"lsq"``, ``"optimal"``,
        with ``"+moved"`` when the knots were moved; ``"none"`` if nothing was removed.
    steps : tuple of StepInfo
        Every removal, in order, with the method used.
    poles_before, poles_after : int
    """

    curve: BSplineCurve
    max_deviation: float
    parametric_deviation: float
    method: str
    steps: tuple[StepInfo, ...] = field(default_factory=tuple)
    poles_before: int = 0
    poles_after: int = 0

    def summary(self) -> dict:
        counts: dict[str, int] = {}
        for s in self.steps:
            counts[s.method] = counts.get(s.method, 0) + 1
        return {
            "poles_before": self.poles_before,
            "poles_after": self.poles_after,
            "max_deviation": self.max_deviation,
            "parametric_deviation": self.parametric_deviation,
            "method": self.method,
            "steps": len(self.steps),
            "steps_by_method": counts,
        }


# ---------------------------------------------------------- least squares
def _end_order(continuity: str) -> int:
    key = str(continuity).strip().upper()
    if key not in _CONTINUITY:
        raise CurveError(f"continuity must be C0 or C1, got {continuity!r}")
    return _CONTINUITY[key]


class _Fitter:
    """L2 refits of one original curve on other knot vectors (module doc)."""

    def __init__(self, original: BSplineCurve, end_order: int):
        self.C = original
        self.p = original.degree
        self.r = end_order
        self.a, self.b = original.domain
        self.breaks = np.unique(original.knots)
        self.x, self.w = _gauss(self.breaks, self.p + 1)
        self.Y = original(self.x)
        self.ends = (
            np.array([original(self.a, d) for d in range(end_order + 1)]),
            np.array([original(self.b, d) for d in range(end_order + 1)]),
        )

    def nodes_for(self, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        br = np.unique(knots)
        if np.all(np.isin(br, self.breaks)):
            return self.x, self.w, self.Y
        merged = np.unique(np.concatenate([br, self.breaks]))
        x, w = _gauss(merged, self.p + 1)
        return x, w, self.C(x)

    def fit(self, knots: np.ndarray, nodes=None) -> BSplineCurve | None:
        """The constrained L2-best curve on ``knots``; ``None`` if the end
        conditions leave no such curve (too few poles).  ``nodes = (x, w, Y)``
        replaces the exact quadrature (used while moving knots)."""
        p, r = self.p, self.r
        t = np.array(knots, dtype=float)
        n = t.size - p - 1
        if n < 2 * (r + 1):
            return None
        x, w, Y = self.nodes_for(t) if nodes is None else nodes
        A = BSpline.design_matrix(np.array(x), t, p).toarray()
        fixed = _end_poles(t, p, r, *self.ends)
        idx_f = np.r_[0 : r + 1, n - r - 1 : n]
        free = np.ones(n, bool)
        free[idx_f] = False
        P = np.zeros((n, Y.shape[1]))
        P[idx_f] = fixed
        if np.any(free):
            Af = A[:, free]
            rhs = Y - A[:, ~free] @ P[~free]
            G = Af.T @ (w[:, None] * Af)
            P[free] = np.linalg.solve(G, Af.T @ (w[:, None] * rhs))
        return BSplineCurve.construct_fast(p, t, P)


    def minimax(self, knots: np.ndarray, iterations: int = MINIMAX_ITERATIONS) -> BSplineCurve | None:
        """The curve on ``knots`` (end conditions kept) that comes closest to the
        original in the largest distance at equal parameters: Lawson's iteration
        (module doc, *minimax refit*); ``None`` if there are too few poles."""
        from scipy.sparse.linalg import spsolve

        p, r = self.p, self.r
        t = np.array(knots, dtype=float)
        n = t.size - p - 1
        if n < 2 * (r + 1):
            return None
        br = np.unique(np.concatenate([np.unique(t), self.breaks]))
        s = np.linspace(0.0, 1.0, MINIMAX_SAMPLES + 1)[:-1]
        x = np.concatenate([(br[:-1, None] + np.diff(br)[:, None] * s[None, :]).ravel(), br[-1:]])
        Y = self.C(x)
        A = BSpline.design_matrix(np.array(x), t, p).tocsc()
        dense = n <= MINIMAX_DENSE  # small systems: dense products beat sparse overheads
        if dense:
            A = A.toarray()
        idx_f = np.r_[0 : r + 1, n - r - 1 : n]
        free = np.ones(n, bool)
        free[idx_f] = False
        P = np.zeros((n, Y.shape[1]))
        P[idx_f] = _end_poles(t, p, r, *self.ends)
        if not np.any(free):
            return BSplineCurve.construct_fast(p, t, P)
        Af = A[:, np.nonzero(free)[0]]
        rhs = Y - A[:, idx_f] @ P[idx_f]
        w = np.full(x.size, 1.0 / x.size)
        best, best_P = np.inf, None
        for _ in range(max(1, int(iterations))):
            B = np.asarray(Af.T @ (w[:, None] * rhs))
            try:
                if dense:
                    Pf = np.linalg.solve(Af.T @ (w[:, None] * Af), B)
                else:
                    Pf = spsolve((Af.T @ Af.multiply(w[:, None])).tocsc(), B).reshape(B.shape)
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(Pf)):
                break
            res = np.linalg.norm(rhs - Af @ Pf, axis=1)
            top = float(res.max())
            if top < best:
                best, best_P = top, Pf
            lower = float(np.sqrt(np.sum(w * res**2)))  # weighted L2 error <= minimax error
            if top == 0.0 or best <= (1.0 + MINIMAX_RTOL) * lower:
                break
            w = w * res
            total = w.sum()
            if not total > 0:
                break
            w /= total
        if best_P is None:
            return None
        P[free] = best_P
        return BSplineCurve.construct_fast(p, t, P)


@lru_cache(maxsize=32)
def _legendre(q: int) -> tuple[np.ndarray, np.ndarray]:
    return leggauss(q)


def _gauss(breaks: np.ndarray, q: int) -> tuple[np.ndarray, np.ndarray]:
    g, gw = _legendre(q)
    a, b = breaks[:-1, None], breaks[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * g[None, :]).ravel()
    w = ((b - a) / 2 * gw[None, :]).ravel()
    return x, w


def _end_poles(t: np.ndarray, p: int, r: int, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """Poles ``0..r`` and ``n-r-1..n-1`` that give the end derivatives ``0..r``.

    ``P_0 = C(a)``, ``P_{n-1} = C(b)``; for ``r = 1`` also (The NURBS Book eq. 3.7)
    :math:`C'(a) = p (P_1 - P_0) / (t_{p+1} - t_1)` and
    :math:`C'(b) = p (P_{n-1} - P_{n-2}) / (t_{n+p-1} - t_{n-1})`.
    """
    n = t.size - p - 1
    if r == 0:
        return np.vstack([left[:1], right[:1]])
    p1 = left[0] + left[1] * (t[p + 1] - t[1]) / p
    q1 = right[0] - right[1] * (t[n + p - 1] - t[n - 1]) / p
    return np.vstack([left[0], p1, q1, right[0]])


def lsq_refit(curve: BSplineCurve, knots, continuity: str = "C0") -> BSplineCurve:
    """L2-best approximation of ``curve`` on another knot vector of the same degree.

    Parameters
    ----------
    curve : BSplineCurve
        A non-rational curve.
    knots : array_like
        Full clamped knot vector on the same domain.
    continuity : {"C0", "C1"}
        Keep the end points, or the end points and end first derivatives.

    Examples
    --------
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> d = lsq_refit(c, [0, 0, 0, 0, 1, 1, 1, 1])
    >>> d.n_poles, bool(abs(d(1.0) - c(1.0)).max() < 1e-12)
    (4, True)
    """
    crv = curve.require_polynomial("the least-squares refit")
    return _refit(crv, knots, continuity, "fit")


def _refit(crv: BSplineCurve, knots, continuity: str, how: str) -> BSplineCurve:
    """:func:`lsq_refit` (``how="fit"``) or :func:`minimax_refit` (``"minimax"``) after checking the knots."""
    r = _end_order(continuity)
    t = np.asarray(knots, dtype=float)
    try:
        BSplineCurve(crv.degree, t, np.zeros((t.size - crv.degree - 1, crv.dim)))
    except (CurveError, ValueError) as err:
        raise CurveError(f"bad knot vector for the refit: {err}") from None
    if (t[0], t[-1]) != crv.domain:
        raise CurveError(f"the knots must span the curve's domain {crv.domain}, got [{t[0]}, {t[-1]}]")
    out = getattr(_Fitter(crv, r), how)(t)
    if out is None:
        raise CurveError(f"{t.size - crv.degree - 1} poles are too few for {continuity} end conditions")
    return out


def minimax_refit(curve: BSplineCurve, knots, continuity: str = "C0") -> BSplineCurve:
    """The curve on another knot vector closest to ``curve`` in the maximum distance.

    Minimises :math:`\\max_k \\lVert C(x_k) - D(x_k) \\rVert_2` over dense
    samples ``x_k`` (:data:`MINIMAX_SAMPLES` per span of both knot vectors),
    the end conditions kept, by Lawson's iteration: weighted least squares
    with weights :math:`w_k \\leftarrow w_k \\lVert r_k \\rVert / \\sum_j w_j
    \\lVert r_j \\rVert`, starting from equal weights.  For any weights
    summing to one, the weighted L2 error of the weighted fit is a lower bound
    of the minimax error; the iteration stops within :data:`MINIMAX_RTOL` of it
    or after :data:`MINIMAX_ITERATIONS`, returning the best iterate.

    Parameters
    ----------
    curve : BSplineCurve
        A non-rational curve.
    knots : array_like
        Full clamped knot vector of the same degree on the same domain.
    continuity : {"C0", "C1"}
        Keep the end points, or also the end first derivatives.

    References
    ----------
    C. L. Lawson, *Contributions to the theory of linear least maximum
    approximation*, thesis, UCLA (1961); J. R. Rice, K. H. Usow, "The Lawson
    algorithm and extensions", Math. Comp. 22 (1968) 118-127.

    Examples
    --------
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> t = [0, 0, 0, 0, 1, 1, 1, 1]
    >>> x = np.linspace(0, 1, 2001)
    >>> e_mm = np.linalg.norm(minimax_refit(c, t)(x) - c(x), axis=1).max()
    >>> e_l2 = np.linalg.norm(lsq_refit(c, t)(x) - c(x), axis=1).max()
    >>> bool(e_mm < e_l2)
    True
    """
    crv = curve.require_polynomial("the minimax refit")
    return _refit(crv, knots, continuity, "minimax")


# ------------------------------------------------------------- knot moving
def move_knots(curve: BSplineCurve, approx: BSplineCurve, continuity: str = "C0", max_nfev: int | None = None):
    """Move the interior knots of ``approx`` to reduce its L2 distance to ``curve``.

    The distinct interior knots are the unknowns (multiplicities kept), written
    as softmax shares of the domain so that they stay ordered and inside; for
    each position the poles are the constrained L2 fit (:func:`lsq_refit`),
    and :func:`scipy.optimize.least_squares` minimises the residual at Gauss
    nodes (variable projection).  Returns the refit on the best knots found.
    """
    from scipy.optimize import least_squares

    crv = curve.require_polynomial("moving knots")
    r = _end_order(continuity)
    fitter = _Fitter(crv, r)
    return _move(fitter, approx.knots, max_nfev, least_squares)


def _move(fitter: _Fitter, knots: np.ndarray, max_nfev, least_squares) -> BSplineCurve | None:
    p = fitter.p
    a, b = fitter.a, fitter.b
    vals, mults = np.unique(knots[p + 1 : -p - 1], return_counts=True)
    if vals.size == 0:
        return fitter.fit(knots)
    gaps = np.diff(np.r_[a, vals, b])
    z0 = np.log(gaps / gaps.sum())
    # residual nodes: Gauss points on a fine fixed partition (original breaks
    # and the starting knots), so the residual vector keeps its length
    br = np.unique(np.concatenate([fitter.breaks, vals]))
    x, w = _gauss(br, p + 2)
    Y = fitter.C(x)
    sw = np.sqrt(w)[:, None]

    def knots_of(z: np.ndarray) -> np.ndarray:
        e = np.exp(z - z.max())
        u = a + (b - a) * np.cumsum(e / e.sum())[:-1]
        return np.concatenate([np.full(p + 1, a), np.repeat(u, mults), np.full(p + 1, b)])

    def residual(z: np.ndarray) -> np.ndarray:
        t = knots_of(z)
        if np.any(np.diff(np.unique(t)) <= 1e-12 * (b - a)):
            return np.full(x.size * Y.shape[1], 1e3 * (np.abs(Y).max() + 1.0))
        d = fitter.fit(t, (x, w, Y))
        return ((d(x) - Y) * sw).ravel()

    try:
        sol = least_squares(residual, z0, method="trf", x_scale=1.0, diff_step=1e-6,
                            max_nfev=max_nfev or MOVE_ITERATIONS)
        z = sol.x if sol.cost <= 0.5 * float(np.sum(residual(z0) ** 2)) else z0
    except (ValueError, np.linalg.LinAlgError):
        z = z0
    return fitter.fit(knots_of(z))


# ------------------------------------------------------- method registry
#: A removal step: ``(context, current curve, knot value) -> new curve or None``.
StepFunction = Callable[["_Context", BSplineCurve, float], "BSplineCurve | None"]


@dataclass
class _Context:
    original: BSplineCurve
    fitter: _Fitter | None
    end_order: int
    checker: "_Checker"


def _standard_step(ctx: _Context, current: BSplineCurve, u: float) -> BSplineCurve | None:
    st = removal_step(current, u)
    k, n = st.changed_pole, current.n_poles
    if k >= 0 and (k <= ctx.end_order or k >= n - 1 - ctx.end_order):
        return None  # would move an end pole the continuity keeps
    return st.curve


def _without(knots: np.ndarray, u: float) -> np.ndarray:
    """``knots`` with one copy (the last) of the interior knot ``u`` removed."""
    t = np.asarray(knots)
    return np.delete(t, int(np.searchsorted(t, u, side="right") - 1))


def _closest(checker: "_Checker", curves: list[BSplineCurve]) -> BSplineCurve | None:
    """The curve with the smallest :meth:`_Checker.deviation` (no tolerance:
    the smaller of the parametric and the geometric estimate)."""
    if not curves:
        return None
    return min(curves, key=lambda c: checker.deviation(c, None))


def _lsq_step(ctx: _Context, current: BSplineCurve, u: float) -> BSplineCurve | None:
    if ctx.fitter is None:
        return None
    return ctx.fitter.fit(_without(current.knots, u))


def _optimal_function():
    try:
        mod = importlib.import_module(OPTIMAL_MODULE)
    except ModuleNotFoundError as err:
        if err.name in (OPTIMAL_MODULE, OPTIMAL_MODULE.split(".")[0]):
            return None
        raise
    return getattr(mod, "optimal_removal", None)


def _optimal_applies(curve: BSplineCurve) -> str | None:
    """Why the thesis's optimal removal does not apply, or ``None``."""
    if curve.degree != 3:
        return f"the optimal method (thesis 2.6) is for cubic curves; this one has degree {curve.degree}"
    if curve.is_rational:
        return "the optimal method works on non-rational curves only"
    _, mults = interior_knots(curve)
    if mults.size and mults.max() > 1:
        return "the optimal method needs simple interior knots (C'' a continuous linear spline)"
    return None


def _optimal_step(ctx: _Context, current: BSplineCurve, u: float) -> BSplineCurve | None:
    """The thesis's knots (C'' without ``u``, the rest re-placed optimally) or,
    where re-placing does not help, the rest where they were; poles: its double
    integration (C0 only), the L2 fit or the minimax fit of the original on
    those knots; whichever is closest (module doc)."""
    fn = _optimal_function()
    if fn is None or ctx.fitter is None or _optimal_applies(current) is not None:
        return None
    try:
        with np.errstate(all="ignore"):
            res = fn(current, u)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError):
        return None
    if res is None or res.knots.size != current.knots.size - 1:
        return None
    def finite(make, knots) -> BSplineCurve | None:
        try:
            out = make(knots)
        except (ValueError, np.linalg.LinAlgError):
            return None
        return out if out is not None and np.all(np.isfinite(out.poles)) else None

    def scored(c: BSplineCurve | None) -> list:
        return [] if c is None else [(ctx.checker.deviation(c, None), c)]

    # the L2 fits on both knot vectors; the minimax polish on the better one only
    cands = [sc for k in (res.knots, _without(current.knots, u)) for sc in scored(finite(ctx.fitter.fit, k))]
    if cands:
        cands += scored(finite(ctx.fitter.minimax, min(cands, key=lambda sc: sc[0])[1].knots))
    if ctx.end_order == 0 and np.all(np.isfinite(res.integrated.poles)):
        cands += scored(res.integrated)
    return min(cands, key=lambda sc: sc[0])[1] if cands else None


#: The removal steps by name.  ``"optimal"`` calls
#: ``core.optimal_knots.optimal_removal(curve, knot)`` when that exists.
METHODS: dict[str, StepFunction] = {
    "standard": _standard_step,
    "lsq": _lsq_step,
    "optimal": _optimal_step,
}


def available_methods(curve: BSplineCurve | None = None) -> list[str]:
    """The step methods that can run (on ``curve``, if given)."""
    out = ["standard"]
    if curve is None or not curve.is_rational:
        out.append("lsq")
    if _optimal_function() is not None and (curve is None or _optimal_applies(curve) is None):
        out.append("optimal")
    return out


def parse_method(method: str, curve: BSplineCurve) -> list[str]:
    """The list of step methods for ``method`` (``auto``, ``standard``, ``lsq``, ``optimal``)."""
    key = str(method).strip().lower()
    if key == "auto":
        return available_methods(curve)
    if key not in METHODS:
        raise CurveError(f"method must be one of auto, standard, lsq, optimal; got {method!r}")
    if key == "optimal":
        if _optimal_function() is None:
            raise CurveError(
                f"the optimal method needs {OPTIMAL_MODULE} (optimal_removal), which is not available yet; "
                "use --method standard or auto"
            )
        why = _optimal_applies(curve)
        if why:
            raise CurveError(why)
    if key == "lsq" and curve.is_rational:
        raise CurveError("the least-squares refit works on non-rational curves only; use the standard method")
    return [key]


# --------------------------------------------------------------- checking
class _Checker:
    """Fast in-loop deviation of a candidate from the original (module doc).

    The parametric distance at dense samples; when that is above the limit
    (or with no limit, when ranking), the two-sided geometric distance of the
    same samples, each projected by two Newton steps from its own parameter
    and from the nearest of denser samples of the other curve
    (:func:`local_distances`, every value an attained distance).  Both are
    estimates from samples: the final result is measured by
    :func:`core.curve_distance.curve_deviation`.
    """

    def __init__(self, original: BSplineCurve):
        self.C = original
        br = np.unique(original.knots)
        per = CHECK_SAMPLES * (original.degree + 1)
        s = np.linspace(0.0, 1.0, per + 1)[:-1]
        self.u = np.concatenate([(br[:-1, None] + np.diff(br)[:, None] * s[None, :]).ravel(), br[-1:]])
        self.X = original(self.u)
        self.ev = None if original.is_rational else _Poly(original)
        s2 = np.linspace(0.0, 1.0, 4 * per + 1)[:-1]
        self.u_dense = np.concatenate([(br[:-1, None] + np.diff(br)[:, None] * s2[None, :]).ravel(), br[-1:]])
        self._tree = None

    def parametric(self, d: BSplineCurve) -> float:
        return float(np.max(np.linalg.norm(d(self.u) - self.X, axis=1)))

    def geometric(self, d: BSplineCurve) -> float:
        """Two-sided distance estimated from the samples' local foot points.

        Newton steps start both from the sample's own parameter and from the
        nearest of dense samples of the other curve (a k-d tree), and the
        smaller distance is kept: each is attained, so neither is below the
        true one, and the second start finds the foot point where the
        parametrisation has shifted (an L2 fit's often has).
        """
        from scipy.spatial import cKDTree

        if self._tree is None:
            self._tree = cKDTree(self.C(self.u_dense))
        ed = None if d.is_rational else _Poly(d)
        _, near = cKDTree(d(self.u_dense)).query(self.X)
        d1 = np.minimum(local_distances(self.X, d, self.u, evaluator=ed),
                        local_distances(self.X, d, self.u_dense[near], evaluator=ed))
        Y = d(self.u)
        _, near = self._tree.query(Y)
        d2 = np.minimum(local_distances(Y, self.C, self.u, evaluator=self.ev),
                        local_distances(Y, self.C, self.u_dense[near], evaluator=self.ev))
        return float(max(d1.max(), d2.max()))

    def deviation(self, d: BSplineCurve, tol: float | None) -> float:
        """With ``tol``: the parametric distance where it is within ``tol``, else
        the smaller of it and the geometric one; without: the smaller of the two."""
        par = self.parametric(d)
        if tol is not None and par <= tol:
            return par
        return min(par, self.geometric(d))


# --------------------------------------------------------------- public API
def _prepare(curve: BSplineCurve, method: str, continuity: str):
    if not isinstance(curve, BSplineCurve):
        raise CurveError("knot removal takes a BSplineCurve")
    r = _end_order(continuity)
    methods = parse_method(method, curve)
    fitter = None if curve.is_rational else _Fitter(curve.require_polynomial("knot removal"), r)
    return methods, _Context(curve, fitter, r, _Checker(curve))


def _knot_value(curve: BSplineCurve, index_or_value) -> float:
    vals, _ = interior_knots(curve)
    if vals.size == 0:
        raise CurveError("the curve has no interior knot to remove")
    if isinstance(index_or_value, (int, np.integer)) and not isinstance(index_or_value, bool):
        i = int(index_or_value)
        t = curve.knots
        if not 0 <= i < t.size:
            raise CurveError(f"knot index {i} is out of range 0..{t.size - 1}")
        u = float(t[i])
        if u not in vals:
            raise CurveError(f"knot index {i} is an end knot ({u:g}); only interior knots can be removed")
        return u
    try:
        u = float(index_or_value)
    except (TypeError, ValueError):
        raise CurveError(f"give a knot index (int) or a knot value (float), got {index_or_value!r}") from None
    if u not in vals:
        near = vals[np.argmin(np.abs(vals - u))]
        raise CurveError(f"{u!r} is not an interior knot of the curve (nearest: {near:.17g})")
    return u


def _best_step(ctx, methods, current, u, checker, tol):
    """Every method's result for removing one copy of ``u``: the best (dev, name, curve)."""
    best = None
    for name in methods:
        try:
            out = METHODS[name](ctx, current, u)
        except CurveError:
            out = None
        if out is None:
            continue
        dev = checker.deviation(out, tol)
        if best is None or dev < best[0]:
            best = (dev, name, out)
    return best


def remove_knot(curve: BSplineCurve, index_or_value, method: str = "auto", continuity: str = "C0") -> KnotRemovalResult:
    """Remove one copy of one interior knot.

    Parameters
    ----------
    curve : BSplineCurve
        Any degree; any (non-uniform, multiple) knots.  Rational curves take
        the standard method only.
    index_or_value : int or float
        An ``int`` is an index into ``curve.knots`` (the full vector, from 0,
        as The NURBS Book's ``r``); a ``float`` is the knot value.
    method : {"auto", "standard", "lsq", "optimal"}
        ``auto`` tries every available method and keeps the closest result.
    continuity : {"C0", "C1"}
        End conditions kept (the end points always are).
    """
    methods, ctx = _prepare(curve, method, continuity)
    u = _knot_value(curve, index_or_value)
    checker = ctx.checker
    best = _best_step(ctx, methods, curve, u, checker, None)
    if best is None:
        raise CurveError(f"no method ({', '.join(methods)}) can remove {u:g} with {continuity} ends kept")
    dev, name, out = best
    return _finish(curve, out, [StepInfo(u, name, dev, out.n_poles)], name)


def _finish(curve, out, steps, method) -> KnotRemovalResult:
    dv = curve_deviation(curve, out)
    return KnotRemovalResult(
        out, dv.hausdorff.value, dv.parametric.value, method if steps else "none",
        tuple(steps), curve.n_poles, out.n_poles,
    )


def _candidates(current: BSplineCurve, k: int) -> list[float]:
    vals, _ = _ranked(current)
    return [float(v) for v in vals[:k]]


def _ranked(current: BSplineCurve) -> tuple[np.ndarray, np.ndarray]:
    vals, _ = interior_knots(current)
    if vals.size == 0:
        return vals, vals
    b = np.array([removal_step(current, v).bound for v in vals])
    order = np.argsort(b, kind="stable")
    return vals[order], b[order]


def remove_knots(
    curve: BSplineCurve,
    count: int | None = None,
    tol: float | None = None,
    method: str = "auto",
    continuity: str = "C0",
    move: bool = True,
    candidates: int = CANDIDATES_PER_STEP,
) -> KnotRemovalResult:
    """Remove ``count`` knots, or as many as keep the curve within ``tol``.

    Parameters
    ----------
    curve : BSplineCurve
        Any degree and knots (non-uniform, interior multiple knots); rational
        curves take the standard method only (homogeneous Tiller steps).
    count : int, optional
        Number of knot copies to remove (each removal takes one pole away);
        every step takes the candidate with the smallest deviation.
    tol : float, optional
        Distance tolerance: the two-sided distance between the input and the
        result stays at most ``tol``.  Exactly one of ``count`` and ``tol``.
    method : {"auto", "standard", "lsq", "optimal"}
        Which steps may be used; ``auto`` uses every available one and keeps
        the best at each step.
    continuity : {"C0", "C1"}
        Keep the end points, or also the end tangents.
    move : bool
        Move the knots (:func:`move_knots`) when no more can be removed, then
        go on (only with the least-squares method).
    candidates : int
        Knots tried per step, best Tiller bound first (at most
        :data:`OPTIMAL_CANDIDATES` for the costly optimal step: with
        ``method="optimal"`` a step costs a nonlinear knot placement on ``C''``,
        so long curves take seconds; ``auto`` is the fast default).

    Returns
    -------
    KnotRemovalResult
    """
    if (count is None) == (tol is None):
        raise CurveError("give exactly one of count (a number of knots) and tol (a distance)")
    methods, ctx = _prepare(curve, method, continuity)
    n_inner = int(curve.knots.size - 2 * (curve.degree + 1))
    if count is not None:
        if isinstance(count, bool) or int(count) != count or count < 0:
            raise CurveError(f"count must be an integer >= 0, got {count!r}")
        count = int(count)
        if count > n_inner:
            raise CurveError(f"the curve has {n_inner} interior knot copies; cannot remove {count}")
    else:
        try:
            tol = float(tol)
        except (TypeError, ValueError):
            raise CurveError(f"tol must be a number, got {tol!r}") from None
        if not (np.isfinite(tol) and tol >= 0):
            raise CurveError(f"tol must be a finite number >= 0, got {tol!r}")
    checker = ctx.checker
    if count is not None:
        return _remove_count(curve, count, methods, ctx, checker, candidates)
    return _remove_tol(curve, tol, methods, ctx, checker, candidates, move)


def _remove_count(curve, count, methods, ctx, checker, candidates) -> KnotRemovalResult:
    current, steps, last = curve, [], "none"
    per_step = max(candidates, 1) if methods != ["optimal"] else min(max(candidates, 1), OPTIMAL_CANDIDATES)
    for _ in range(count):
        best = None
        for u in _candidates(current, per_step):
            res = _best_step(ctx, methods, current, u, checker, None)
            if res is not None and (best is None or res[0] < best[0]):
                best = res + (u,)
        if best is None:
            raise CurveError(
                f"could not remove more than {len(steps)} knots with {', '.join(methods)} and the end conditions"
            )
        dev, name, current, u = best
        steps.append(StepInfo(u, name, dev, current.n_poles))
        last = name
    return _finish(curve, current, steps, last)


def _remove_tol(curve, tol, methods, ctx, checker, candidates, move) -> KnotRemovalResult:
    limit = tol * (1.0 - SAFETY)
    current, steps = curve, []
    history: list[tuple[BSplineCurve, int, str]] = []
    can_move = move and "lsq" in methods and ctx.fitter is not None
    moved, moved_at, last = False, -1, "none"
    if "lsq" in methods and ctx.fitter is not None:
        current, batch_steps = _batches(current, ctx, checker, limit)
        for st in batch_steps:
            steps.append(st)
        if batch_steps:
            last = "lsq"
            history.append((current, len(steps), last))
    # The optimal step (a nonlinear fit of C'') costs far more than the others:
    # with other methods at hand it is tried only where they all fail.
    main = [m for m in methods if m != "optimal"] or methods
    fallback = [m for m in methods if m not in main]
    per_step = max(candidates, 1) if main != ["optimal"] else min(max(candidates, 1), OPTIMAL_CANDIDATES)
    while True:
        best = None
        for u in _candidates(current, per_step):
            res = _best_step(ctx, main, current, u, checker, limit)
            if res is not None and res[0] <= limit and (best is None or res[0] < best[0]):
                best = res + (u,)
        if best is None and fallback:
            for u in _candidates(current, OPTIMAL_CANDIDATES):
                res = _best_step(ctx, fallback, current, u, checker, limit)
                if res is not None and res[0] <= limit and (best is None or res[0] < best[0]):
                    best = res + (u,)
        if best is None and can_move and moved_at != len(steps) and interior_knots(current)[0].size:
            moved_at = len(steps)
            from scipy.optimize import least_squares

            mv = _move(ctx.fitter, current.knots, None, least_squares)
            if mv is not None and checker.deviation(mv, None) < checker.deviation(current, None):
                current, moved = mv, True
                history.append((current, len(steps), _label(last, moved)))
                continue
        if best is None:
            break
        dev, last, current, u = best
        steps.append(StepInfo(u, last, dev, current.n_poles))
        history.append((current, len(steps), _label(last, moved)))
    # final measurement; undo steps while the true distance exceeds tol
    for cand, n, label in reversed(history):
        dv = curve_deviation(curve, cand)
        if dv.hausdorff.value <= tol:
            return KnotRemovalResult(cand, dv.hausdorff.value, dv.parametric.value, label,
                                     tuple(steps[:n]), curve.n_poles, cand.n_poles)
    return _finish(curve, curve, [], "none")


def _batches(current: BSplineCurve, ctx: _Context, checker: _Checker, limit: float):
    """Remove many knots per refit while that stays within ``limit``.

    One copy each of the ``B`` best-ranked distinct knots goes at once; ``B``
    starts at half the candidates, halves on failure and grows again on
    success, down to 2 (single removals are left to the greedy loop).  This
    only saves refits: every accepted batch is a valid state of the greedy
    process (the refit of the original on a sub-knot-vector).
    """
    steps: list[StepInfo] = []
    vals, _ = _ranked(current)
    B = vals.size // 2
    while B >= 2:
        vals, _ = _ranked(current)
        if vals.size < 2:
            break
        B = min(B, vals.size)
        take = vals[:B]
        t = current.knots
        for u in take:
            t = _without(t, u)
        out = ctx.fitter.fit(t)
        dev = np.inf if out is None else checker.deviation(out, limit)
        if dev <= limit:
            current = out
            steps.extend(StepInfo(float(u), "lsq", dev, out.n_poles) for u in take)
            B = max(2, (3 * B) // 2)
        else:
            B //= 2
    return current, steps


def _label(last: str, moved: bool) -> str:
    return last + "+moved" if moved and last != "none" else ("lsq+moved" if moved else last)
