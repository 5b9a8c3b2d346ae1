"""Knot removal: one knot, a number of knots, or as many as a tolerance allows.

Thesis 2.6 compares two ways of removing a knot from a cubic B-spline: the
*standard* one (Tiller's algorithm, :mod:`sketchwb_core.tiller`), which is local and
keeps the other knots where they are, and the thesis's *optimal* one, which
works on :math:`C''` and re-places the remaining knots optimally
(:mod:`sketchwb_core.optimal_knots`; see *The optimal method* below).  This
module adds a third step, the *least-squares refit*: the L2-best curve on the
reduced knot vector, always fitted to the *original* curve, so that errors of
successive removals do not add up (:func:`sketchwb_core.refit.lsq_refit`).
Optionally the interior knots are then moved
(:func:`sketchwb_core.refit.move_knots`: the same fit, minimised over the knot
positions).  The steps are registered by name in :data:`METHODS`.

Tolerance-driven reduction (:func:`remove_knots` with ``tol``) of a
non-rational curve with the least-squares or the standard step (``auto``,
``lsq``, ``standard``) runs in *rounds* (:mod:`sketchwb_core.knot_removal_local`):
every knot's removal is evaluated at once by a local refit of the few poles
it touches (or Tiller's step), measured against the *original* curve on the
spans it changes; first batches of clearly redundant knots go in one global
least-squares refit each, then rounds of non-overlapping removals, a global
refit where they stall; the result is certified once.  The work grows about
linearly with the poles (``benchmarks/bench_knot_removal.py``).  Rational
curves and ``method="optimal"`` take the greedy one-knot-at-a-time process
below.

That greedy process starts, with the least-squares step, with *batches*:
one copy each of the ``B`` knots with the smallest Tiller bounds goes in a
single refit, ``B`` halving on failure.  Then one knot copy at a time: the
candidates (one copy of each distinct interior knot) are ranked by Tiller's
bound on the current curve (:func:`sketchwb_core.tiller.removal_bounds`); the
best :data:`CANDIDATES_PER_STEP` are tried with every available method, each
result is measured against the *original* curve
(:class:`sketchwb_core.refit.DeviationChecker`: dense samples at equal
parameters and, if that is above the tolerance, the two-sided geometric
distance from local foot points), and the removal with the smallest
deviation within ``tol * (1 - SAFETY)`` is taken.  The optimal step, far
costlier, is tried only where the others all fail (or alone, when asked
for).  When no candidate passes, the knots are moved (:func:`~sketchwb_core.refit.move_knots`,
up to :data:`MOVE_KNOTS` distinct interior knots) and the loop goes on.  The result is finally measured with
:func:`sketchwb_core.distance_certified.certified_deviation` (the true two-sided distance,
never below it within its stated accuracy); if that exceeds the tolerance,
the last steps are undone until it does not.

Count-driven removal (``count``) takes, at every step, the candidate with
the smallest deviation; with ``auto`` the optimal step is tried only on the
:data:`AUTO_OPTIMAL_CANDIDATES` candidate(s) the cheap steps did best on, its
knot placement limited to :data:`OPTIMAL_NFEV` evaluations.  Every part of a
step is linear in the number of poles (banded normal equations, a banded
knot placement), so ``auto`` costs a small factor over ``standard``
(``tests/core/test_bounded_work.py`` checks 5x).

``method`` in the result tells which step made the final curve; ``steps``
lists every removal with its method.  ``max_seconds`` bounds the time and
``progress`` reports each removal (:mod:`sketchwb_core.budget`): when the
budget runs out the best curve so far is measured and returned with
``stopped`` saying so.

The optimal method
------------------
``METHODS["optimal"]`` takes the knot vector of the thesis's optimal removal,
``sketchwb_core.optimal_knots.optimal_removal(curve, knot)`` (2.6: ``C''`` without the
knot, the other knots re-placed optimally for ``C''`` by 2.4.1), and chooses
the poles on it.  Printed as in the thesis, the poles come from integrating
the optimal ``S''`` twice with the end points kept; the error of ``S''``
then reaches ``S`` magnified by up to ``(b - a)^2 / 8`` (2.5.1), and on
random cubics that curve is farther from ``C`` than Tiller's
(benchmarks/report_knot_removal.py).  So the step also fits the original
curve on the same knots, by least squares (:func:`~sketchwb_core.refit.lsq_refit`) and in the
maximum norm (*minimax refit*, :func:`~sketchwb_core.refit.minimax_refit`, Lawson's iteration), and
on the kept knots where re-placing them does not help; it returns whichever
of these candidates is closest (two-sided sampled distance).  The end
conditions are those of ``continuity`` (double integration only for C0).  It
applies to non-rational cubics with simple interior knots; elsewhere
``method="optimal"`` raises a :class:`~sketchwb_core.bspline.CurveError` saying why,
and ``auto`` uses the other methods.

References
----------
L. Chieppa, thesis (2009), 2.6 and table 3.6.  W. Tiller, CAD 24 (1992)
445-453.  L. Piegl, W. Tiller, *The NURBS Book* (1997), 5.4 and 9.4.
T. Lyche, K. Morken, "Knot removal for parametric B-spline curves and
surfaces", CAGD 4 (1987) 217-230 (removal by least squares, the data-reduction view).
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field, replace
from typing import Callable, Optional

import numpy as np

from .bspline import BSplineCurve, CurveError, extreme_scale
from .budget import Progress, TimeBudget
from .checks import real_number, whole_number
from .distance_certified import certified_deviation
from .optimal_knots import optimal_removal
from .refit import DeviationChecker, Refitter, end_order
from .knot_removal_local import certified_state, local_tolerance_removal
from .tiller import interior_knots, removal_step

__all__ = [
    "KnotRemovalResult",
    "StepInfo",
    "METHODS",
    "available_methods",
    "remove_knot",
    "remove_knots",
    "parse_method",
    "CANDIDATES_PER_STEP",
    "OPTIMAL_CANDIDATES",
    "AUTO_OPTIMAL_CANDIDATES",
    "OPTIMAL_NFEV",
    "MOVE_KNOTS",
    "SAFETY",
]

#: Candidates (ranked by Tiller's bound) tried per greedy step.
CANDIDATES_PER_STEP = 4
#: Candidates per step for the costly optimal step (alone, or as the fallback).
OPTIMAL_CANDIDATES = 2
#: With ``method="auto"``, the optimal step of a count-driven removal is tried
#: on this many candidates only: those the cheap steps did best on.
AUTO_OPTIMAL_CANDIDATES = 1
#: Residual evaluations of the optimal step's knot placement (it starts from
#: the knots of ``C''``, one removed, and settles within a few).
OPTIMAL_NFEV = 100
#: The in-loop check accepts a step below ``tol * (1 - SAFETY)``: it samples,
#: and the final measurement must not exceed ``tol``.
SAFETY = 0.02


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
        (:func:`sketchwb_core.distance_certified.certified_deviation`: not below the true value).
    parametric_deviation : float
        Certified bound of the distance at equal parameters.
    method : str
        How the final curve was made: ``"standard"``, ``"lsq"``, ``"optimal"``,
        with ``"+moved"`` when the knots were moved; ``"none"`` if nothing was removed.
    steps : tuple of StepInfo
        Every removal, in order, with the method used.
    poles_before, poles_after : int
    stopped : str
        Empty, or why the removal ended early: ``"time budget of 30 s reached
        after 41 of 87 removals"``.  The curve is then the best one so far
        (fewer removals than asked for, or than the tolerance would allow),
        still measured as above.
    """

    curve: BSplineCurve
    max_deviation: float
    parametric_deviation: float
    method: str
    steps: tuple[StepInfo, ...] = field(default_factory=tuple)
    poles_before: int = 0
    poles_after: int = 0
    stopped: str = ""

    def summary(self) -> dict:
        """The result as plain numbers and strings (the command line's JSON summary)."""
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
            "stopped": self.stopped or None,
        }


# ------------------------------------------------------- method registry
#: A removal step: ``(context, current curve, knot value) -> new curve or None``.
StepFunction = Callable[["_Context", BSplineCurve, float], "BSplineCurve | None"]


@dataclass
class _Context:
    original: BSplineCurve
    fitter: Refitter | None
    end_order: int
    checker: DeviationChecker
    budget: TimeBudget = field(default_factory=TimeBudget)


def _standard_step(ctx: _Context, current: BSplineCurve, u: float) -> BSplineCurve | None:
    st = removal_step(current, u)
    if not math.isfinite(st.bound):
        return None  # no valid curve (a rational one would get a weight <= 0)
    k, n = st.changed_pole, current.n_poles
    if k >= 0 and (k <= ctx.end_order or k >= n - 1 - ctx.end_order):
        return None  # would move an end pole the continuity keeps
    return st.curve


def _without(knots: np.ndarray, u: float) -> np.ndarray:
    """``knots`` with one copy (the last) of the interior knot ``u`` removed."""
    t = np.asarray(knots)
    return np.delete(t, int(np.searchsorted(t, u, side="right") - 1))


def _lsq_step(ctx: _Context, current: BSplineCurve, u: float) -> BSplineCurve | None:
    if ctx.fitter is None:
        return None
    return ctx.fitter.fit(_without(current.knots, u))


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
    if ctx.fitter is None or _optimal_applies(current) is not None:
        return None
    left = ctx.budget.remaining()
    try:
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # a knot placement cut short is still a candidate
            res = optimal_removal(current, u, max_nfev=OPTIMAL_NFEV,
                                  max_seconds=None if math.isinf(left) else max(left, 0.0))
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


#: The removal steps by name; ``"optimal"`` takes its knots from
#: :func:`sketchwb_core.optimal_knots.optimal_removal`.
METHODS: dict[str, StepFunction] = {
    "standard": _standard_step,
    "lsq": _lsq_step,
    "optimal": _optimal_step,
}


def available_methods(curve: BSplineCurve | None = None) -> list[str]:
    """The step methods that apply to ``curve`` (to some curve, without one).

    ``"standard"`` always; ``"lsq"`` on non-rational curves; ``"optimal"`` on
    non-rational cubics with simple interior knots (thesis 2.6: ``C''`` a
    continuous linear spline).
    """
    out = ["standard"]
    if curve is None or not curve.is_rational:
        out.append("lsq")
    if curve is None or _optimal_applies(curve) is None:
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
        why = _optimal_applies(curve)
        if why:
            raise CurveError(why)
    if key == "lsq" and curve.is_rational:
        raise CurveError("the least-squares refit works on non-rational curves only; use the standard method")
    return [key]


# --------------------------------------------------------------- public API
def _prepare(curve: BSplineCurve, method: str, continuity: str, budget: Optional[TimeBudget] = None):
    if not isinstance(curve, BSplineCurve):
        raise CurveError("knot removal takes a BSplineCurve")
    r = end_order(continuity)
    methods = parse_method(method, curve)
    fitter = None if curve.is_rational else Refitter(curve.require_polynomial("knot removal"), r)
    return methods, _Context(curve, fitter, r, DeviationChecker(curve), budget or TimeBudget())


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
        ``auto`` tries every method that applies to the curve
        (:func:`available_methods`) and keeps the closest result.
    continuity : {"C0", "C1"}
        End conditions kept (the end points always are).

    Returns
    -------
    KnotRemovalResult
        The curve with one pole less, its certified deviation from ``curve``
        and the method that made it (one :class:`StepInfo`).

    Raises
    ------
    CurveError
        For a curve without interior knots, an index out of range or of an
        end knot, a value that is not an interior knot, an unknown method or
        continuity, a method that does not apply to the curve (``lsq`` on a
        rational curve; ``optimal`` off non-rational cubics with simple
        interior knots), or when no method keeps the end conditions.

    See Also
    --------
    sketchwb_core.tiller.remove_knot : the standard step alone, with A5.8's tolerance.
    sketchwb_core.optimal_knots.remove_knot_optimal : the thesis's optimal step alone.

    Notes
    -----
    Thesis 2.6: the standard (Tiller) and the optimal removal of one knot,
    here with the least-squares refit of the original as a third step; the
    result is measured by
    :func:`sketchwb_core.distance_certified.certified_deviation` (the
    two-sided distance of table 3.6).  A knot that was inserted is removed
    exactly.

    Examples
    --------
    >>> from sketchwb_core.knot_insertion import insert_knot
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> r = remove_knot(insert_knot(c, 0.25), 0.25)
    >>> r.poles_before, r.poles_after, bool(r.max_deviation < 1e-12)
    (6, 5, True)
    """
    if not isinstance(curve, BSplineCurve):
        raise CurveError("knot removal takes a BSplineCurve")
    u = _knot_value(curve, index_or_value)
    sc = extreme_scale(curve)
    if sc != 1.0:
        return _rescaled(remove_knot(curve.scaled(1.0 / sc), u, method, continuity), sc)
    methods, ctx = _prepare(curve, method, continuity)
    best = _best_step(ctx, methods, curve, u, ctx.checker, None)
    if best is None:
        raise CurveError(f"no method ({', '.join(methods)}) can remove {u:g} with {continuity} ends kept")
    dev, name, out = best
    return _finish(curve, out, [StepInfo(u, name, dev, out.n_poles)], name)


def _finish(curve, out, steps, method) -> KnotRemovalResult:
    dv = certified_deviation(curve, out)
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
    max_seconds: Optional[float] = None,
    progress: Optional[Progress] = None,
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
        Move the knots (:func:`sketchwb_core.refit.move_knots`) when no more
        can be removed, then go on (only in the greedy tolerance mode, with
        the least-squares method: ``method="optimal"``; the rounds keep the
        knots among the original ones).
    candidates : int
        Knots tried per step, best Tiller bound first, ``>= 1``.  The costly
        optimal step (a nonlinear knot placement on ``C''``) is tried on
        fewer: with ``auto`` on the :data:`AUTO_OPTIMAL_CANDIDATES` the other
        steps did best on (count mode) or, where they all fail, on
        :data:`OPTIMAL_CANDIDATES` (tolerance mode); alone, on at most
        :data:`OPTIMAL_CANDIDATES`.  The rounds of the tolerance mode
        (module doc) evaluate every knot and do not use it.
    max_seconds : float, optional
        Time budget in seconds (``>= 0``; ``None``: none).  It is checked
        between removals; when it has passed, the best curve so far is
        measured and returned with :attr:`KnotRemovalResult.stopped` saying
        so, and a ``RuntimeWarning``.
    progress : callable, optional
        ``progress(done, total, message)`` after each removal: ``total`` is
        ``count`` in count mode, ``None`` in tolerance mode.

    Returns
    -------
    KnotRemovalResult
        The reduced curve, its certified two-sided and parametric deviation
        from ``curve``, the method of the last step (``"+moved"`` when the
        knots were moved) and every step.  In tolerance mode
        ``max_deviation <= tol`` always holds (if no removal keeps it, the
        input comes back with ``method == "none"``).  ``stopped`` is set when
        the time budget ended the removals early.

    Raises
    ------
    CurveError
        For neither or both of ``count`` and ``tol``, a ``count`` that is not
        a whole number in ``[0, interior knot copies]``, a negative or
        non-finite ``tol``, a ``candidates`` below 1, a bad ``max_seconds``
        or ``progress``, an unknown method or continuity, a method that
        does not apply to the curve, or (``count``) when the end conditions
        stop the removals early.

    Notes
    -----
    Thesis 2.6 removes one knot by the standard or the optimal method; the
    greedy reduction to a tolerance, the batches of least-squares refits and
    the knot moving go beyond the text (module doc).  The deviation is the
    thesis's measure of table 3.6, the infinity norm of the distance between
    the two curves, certified by
    :func:`sketchwb_core.distance_certified.certified_deviation`.

    The work of one step is the ranking (a Tiller step per distinct knot) and
    a few refits and measurements, all linear in the number of poles (banded
    normal equations, a banded knot placement for the optimal step), so
    ``auto`` costs a small factor over ``standard``.  In tolerance mode the
    rounds of local removals (:mod:`sketchwb_core.knot_removal_local`) make
    the whole reduction about linear in the poles; ``auto`` then uses the
    least-squares step (the optimal one only for ``method="optimal"``).  Poles beyond
    ``2**±200`` are scaled exactly (by a power of two) for the work.

    Examples
    --------
    >>> t = [0, 0, 0, 0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1, 1, 1, 1]
    >>> x = np.linspace(0, 3, 13)
    >>> c = BSplineCurve(3, t, np.c_[x, np.sin(x)])
    >>> r = remove_knots(c, tol=0.01)
    >>> r.poles_before, r.poles_after < 8, bool(r.max_deviation <= 0.01)
    (13, True, True)
    >>> remove_knots(c, count=2, method="standard").poles_after
    11
    """
    if (count is None) == (tol is None):
        raise CurveError("give exactly one of count (a number of knots) and tol (a distance)")
    budget = TimeBudget(max_seconds, progress)
    candidates = whole_number(candidates, "candidates", minimum=1)
    if count is not None:
        count = whole_number(count, "count", minimum=0)
    else:
        tol = real_number(tol, "tol", minimum=0)
    if not isinstance(curve, BSplineCurve):
        raise CurveError("knot removal takes a BSplineCurve")
    n_inner = int(curve.knots.size - 2 * (curve.degree + 1))
    if count is not None and count > n_inner:
        raise CurveError(f"the curve has {n_inner} interior knot copies; cannot remove {count}")
    sc = extreme_scale(curve)  # poles beyond 2**±200: the work on the curve divided by sc (exact)
    work = curve if sc == 1.0 else curve.scaled(1.0 / sc)
    methods, ctx = _prepare(work, method, continuity, budget)
    if count is not None:
        res = _remove_count(work, count, methods, ctx, candidates)
    else:
        res = _remove_tol(work, tol / sc, methods, ctx, candidates, move)
    return res if sc == 1.0 else _rescaled(res, sc)


def _rescaled(res: KnotRemovalResult, s: float) -> KnotRemovalResult:
    """A result computed on the curve divided by ``s``, for the curve itself."""
    steps = tuple(replace(st, deviation=st.deviation * s) for st in res.steps)
    return replace(res, curve=res.curve.scaled(s), max_deviation=res.max_deviation * s,
                   parametric_deviation=res.parametric_deviation * s, steps=steps)


def _stop(ctx: _Context, curve: BSplineCurve, current: BSplineCurve, steps, last: str, after: str):
    """The best curve so far, measured, marked as stopped by the budget (with a warning)."""
    message = ctx.budget.stop_message(after)
    ctx.budget.warn(f"knot removal: {message}", stacklevel=4)
    return replace(_finish(curve, current, steps, last), stopped=message)


def _remove_count(curve, count, methods, ctx, candidates) -> KnotRemovalResult:
    """``count`` greedy removals: the cheap steps on ``candidates`` knots, the optimal on few (module doc)."""
    current, steps, last = curve, [], "none"
    cheap = [m for m in methods if m != "optimal"]
    costly = "optimal" in methods
    per_step = candidates if cheap else min(candidates, OPTIMAL_CANDIDATES)
    budget = ctx.budget
    step_time, t_last = 0.0, time.monotonic()
    for k in range(count):
        if budget.expired(reserve=step_time):  # a removal that would end past the deadline is not started
            return _stop(ctx, curve, current, steps, last, f"{k} of {count} removals")
        found = []  # (deviation, method, curve, knot)
        tried = _candidates(current, per_step)
        for u in tried:
            res = _best_step(ctx, cheap, current, u, ctx.checker, None) if cheap else None
            found.append(None if res is None else res + (u,))
        if costly:  # alone on every candidate; with auto only where the cheap steps did best
            order = sorted(range(len(tried)), key=lambda i: math.inf if found[i] is None else found[i][0])
            for i in order[:AUTO_OPTIMAL_CANDIDATES] if cheap else order:
                res = _best_step(ctx, ["optimal"], current, tried[i], ctx.checker, None)
                if res is not None and (found[i] is None or res[0] < found[i][0]):
                    found[i] = res + (tried[i],)
        done = [f for f in found if f is not None]
        if not done:
            raise CurveError(
                f"could not remove more than {len(steps)} knots with {', '.join(methods)} and the end conditions"
            )
        dev, name, current, u = min(done, key=lambda f: f[0])
        steps.append(StepInfo(u, name, dev, current.n_poles))
        last = name
        budget.report(k + 1, count, f"knots removed ({name} step, deviation {dev:.3g})")
        now = time.monotonic()
        step_time, t_last = now - t_last, now
    return _finish(curve, current, steps, last)


def _remove_tol(curve, tol, methods, ctx, candidates, move) -> KnotRemovalResult:
    """Removals while the deviation stays within ``tol`` (module doc), then the final measurement."""
    if _rounds_apply(curve, methods):
        return _remove_tol_rounds(curve, tol, methods, ctx, candidates, move)
    limit = tol * (1.0 - SAFETY)
    current, steps = curve, []
    history: list[tuple[BSplineCurve, int, str]] = []
    last, stopped = "none", ""
    if "lsq" in methods and ctx.fitter is not None:
        current, batch_steps, stopped = _batches(current, ctx, ctx.checker, limit)
        for st in batch_steps:
            steps.append(st)
        if batch_steps:
            last = "lsq"
            history.append((current, len(steps), last))
    return _greedy_tol(curve, tol, methods, ctx, candidates, move, current, steps, history, last, stopped)


def _rounds_apply(curve: BSplineCurve, methods: list[str]) -> bool:
    """Whether the rounds of local removals (:mod:`sketchwb_core.knot_removal_local`) do the work."""
    if not ROUNDS or curve.is_rational:
        return False
    return "lsq" in methods or methods == ["standard"]


def _remove_tol_rounds(curve, tol, methods, ctx, candidates, move) -> KnotRemovalResult:
    """Rounds of local removals (:func:`~sketchwb_core.knot_removal_local.local_tolerance_removal`),
    certified once (:func:`~sketchwb_core.knot_removal_local.certified_state`)."""
    limit = tol * (1.0 - SAFETY)
    standard = "lsq" not in methods
    name = "standard" if standard else "lsq"
    res = local_tolerance_removal(curve, limit, ctx.end_order, standard=standard, budget=ctx.budget,
                                  progress_label=f"{name} rounds")
    steps: list[StepInfo] = [StepInfo(u, name, dev, n) for u, dev, n in res.removed]
    stopped = ""
    if res.stopped:
        stopped = ctx.budget.stop_message(f"{len(steps)} removals (the tolerance may allow more)")
        ctx.budget.warn(f"knot removal: {stopped}", stacklevel=4)
    final, k, dv = certified_state(curve, res, tol)
    label = name if k else "none"
    return KnotRemovalResult(final, dv.hausdorff, dv.parametric, label, tuple(steps[:k]),
                             curve.n_poles, final.n_poles, stopped)


def _greedy_tol(curve, tol, methods, ctx, candidates, move, current, steps, history, last,
                stopped) -> KnotRemovalResult:
    """One knot at a time from ``current`` while the deviation stays within ``tol``, then the final measurement."""
    limit = tol * (1.0 - SAFETY)
    checker, budget = ctx.checker, ctx.budget
    can_move = move and "lsq" in methods and ctx.fitter is not None
    moved, moved_at = False, -1
    # The optimal step (a nonlinear fit of C'') costs far more than the others:
    # with other methods at hand it is tried only where they all fail.
    main = [m for m in methods if m != "optimal"] or methods
    fallback = [m for m in methods if m not in main]
    per_step = candidates if main != ["optimal"] else min(candidates, OPTIMAL_CANDIDATES)
    step_time, t_last = 0.0, time.monotonic()
    while not stopped:
        if budget.expired(reserve=step_time):
            stopped = budget.stop_message(f"{len(steps)} removals (the tolerance may allow more)")
            break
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
            if interior_knots(current)[0].size > MOVE_KNOTS:
                continue
            try:
                mv = ctx.fitter.move(current.knots)
            except CurveError:  # a singular refit: no moved knots
                mv = None
            if mv is not None and checker.deviation(mv, None) < checker.deviation(current, None):
                current, moved = mv, True
                history.append((current, len(steps), _label(last, moved)))
                continue
        if best is None:
            break
        dev, last, current, u = best
        steps.append(StepInfo(u, last, dev, current.n_poles))
        history.append((current, len(steps), _label(last, moved)))
        budget.report(len(steps), None, f"knots removed ({last} step, deviation {dev:.3g})")
        now = time.monotonic()
        step_time, t_last = now - t_last, now
    if stopped:
        budget.warn(f"knot removal: {stopped}", stacklevel=4)
    # final measurement; undo steps while the true distance exceeds tol
    for cand, n, label in reversed(history):
        dv = certified_deviation(curve, cand)
        if dv.hausdorff.value <= tol:
            return KnotRemovalResult(cand, dv.hausdorff.value, dv.parametric.value, label,
                                     tuple(steps[:n]), curve.n_poles, cand.n_poles, stopped)
    return replace(_finish(curve, curve, [], "none"), stopped=stopped)


#: Tolerance removal of non-rational curves with the standard or the least-squares
#: step runs in rounds of local removals (:mod:`sketchwb_core.knot_removal_local`).
ROUNDS = True

#: Knots are moved (:meth:`sketchwb_core.refit.Refitter.move`, a finite-difference
#: Jacobian: one refit per knot per step) only up to this many distinct interior knots.
MOVE_KNOTS = 200


def _batches(current: BSplineCurve, ctx: _Context, checker: DeviationChecker, limit: float):
    """Remove many knots per refit while that stays within ``limit``.

    One copy each of the ``B`` best-ranked distinct knots goes at once; ``B``
    starts at half the candidates, halves on failure and grows again on
    success, down to 2 (single removals are left to the greedy loop).  This
    only saves refits: every accepted batch is a valid state of the greedy
    process (the refit of the original on a sub-knot-vector).  Returns the
    curve, the steps and the ``stopped`` message (empty unless the budget ran out).
    """
    steps: list[StepInfo] = []
    vals, _ = _ranked(current)
    B = vals.size // 2
    while B >= 2:
        if ctx.budget.expired():
            return current, steps, ctx.budget.stop_message(f"{len(steps)} removals (the tolerance may allow more)")
        vals, _ = _ranked(current)
        if vals.size < 2:
            break
        B = min(B, vals.size)
        take = vals[:B]
        t = current.knots
        for u in take:
            t = _without(t, u)
        try:
            out = ctx.fitter.fit(t)
        except CurveError:  # a singular refit: this batch cannot be taken
            out = None
        dev = np.inf if out is None else checker.deviation(out, limit)
        if dev <= limit:
            current = out
            steps.extend(StepInfo(float(u), "lsq", dev, out.n_poles) for u in take)
            B = max(2, (3 * B) // 2)
            ctx.budget.report(len(steps), None, "knots removed (least-squares batches)")
        else:
            B //= 2
    return current, steps, ""


def _label(last: str, moved: bool) -> str:
    return last + "+moved" if moved and last != "none" else ("lsq+moved" if moved else last)
