"""Standard knot removal: Tiller's algorithm (The NURBS Book, A5.8), any degree.

This is the "standard" method of thesis 2.6.  Removing one copy of a knot
:math:`u = u_r` of multiplicity :math:`s` from a degree-:math:`p` curve
replaces the poles :math:`P_{r-p}, \\dots, P_{r-s}` by one fewer.  The new
poles solve the knot-insertion equations (eq. 5.28)
:math:`P_i = \\alpha_i Q_i + (1 - \\alpha_i) Q_{i-1}`,
:math:`\\alpha_i = (u - u_i)/(u_{i+p+1} - u_i)`, from both ends at once
(eq. 5.29; the thesis prints them with the fraction bars lost):

.. math::

    Q_i = \\frac{P_i - (1 - \\alpha_i) Q_{i-1}}{\\alpha_i}, \\quad
    r - p \\le i \\le \\tfrac12 (2r - p - s - 1), \\qquad
    Q_{j-1} = \\frac{P_j - \\alpha_j Q_j}{1 - \\alpha_j}, \\quad
    \\tfrac12 (2r - p - s + 2) \\le j \\le r - s,

starting from :math:`Q_{r-p-1} = P_{r-p-1}` and :math:`Q_{r-s} = P_{r-s+1}`.
The two sweeps meet in the middle; the knot is removable exactly when they
agree there.  The discrepancy :math:`B_r` (A5.8's check; :func:`removal_bound`)
is

* :math:`p + s` even: :math:`B_r = |P_m - (\\alpha_m Q_m + (1 - \\alpha_m) Q_{m-1})|`
  with :math:`m = (2r - p - s)/2`;
* :math:`p + s` odd: :math:`B_r = |Q^{left}_{m} - Q^{right}_{m}|`, the middle pole
  computed from both sides (A5.8 keeps the right one).

Error bound
-----------
Writing the new curve back on the old knots (re-inserting :math:`u`, exact)
gives poles :math:`\\tilde P_k` that differ from :math:`P_k` at exactly one
index :math:`k`, so

.. math::

    \\lVert C(u) - \\tilde C(u) \\rVert = N_{k,p}(u) \\lVert P_k - \\tilde P_k \\rVert
    \\le \\lVert P_k - \\tilde P_k \\rVert \\le B_r ,

the bound of The NURBS Book (5.4: for a non-rational curve a removal that
passes the check with ``TOL = d`` moves no point more than ``d``).  The bound
returned here is the middle term, computed by re-insertion (:mod:`sketchwb_core.knot_insertion`).
Rational curves are processed in homogeneous space; there the check uses the
book's :math:`TOL = d\\, w_{min} / (1 + |P|_{max})` so that the Euclidean
deviation stays below ``d`` (:func:`rational_tolerance`).

References
----------
W. Tiller, "Knot-removal algorithms for NURBS curves and surfaces", CAD 24
(1992) 445-453.  L. Piegl, W. Tiller, *The NURBS Book*, 2nd ed. (1997), 5.4,
A5.8, and 9.4.4 (A9.8/A9.9: removal bounds, accumulated per span).
L. Chieppa, thesis (2009), 2.6 "Standard knot removal".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .bspline import BSplineCurve, CurveError
from .checks import real_number, whole_number
from .knot_insertion import from_homogeneous, homogeneous, insert_once

__all__ = [
    "RemovalStep",
    "TillerResult",
    "interior_knots",
    "removal_step",
    "removal_bound",
    "removal_bounds",
    "remove_knot",
    "remove_knots_bounded",
    "rational_tolerance",
]


@dataclass(frozen=True)
class RemovalStep:
    """One copy of a knot removed by the A5.8 formulas (whatever the error).

    Attributes
    ----------
    curve : BSplineCurve
        The curve with one knot fewer.
    knot : float
        The removed knot value.
    check : float
        A5.8's discrepancy :math:`B_r` (homogeneous space for rational curves).
    bound : float
        Bound of :math:`\\max_u \\lVert C(u) - \\tilde C(u) \\rVert`: the pole change
        :math:`\\lVert P_k - \\tilde P_k \\rVert` after re-insertion (converted to
        Euclidean space with ``(1 + |P|max) / wmin`` for rational curves).
        ``inf`` (and ``check`` too) when the formulas give no valid curve: on a
        rational curve a new weight would be zero or negative; ``curve`` then
        holds NaN poles and must not be used.
    changed_pole : int
        Index ``k`` of the changed pole on the old knots; ``-1`` if none.
    support : tuple of float
        Parameter interval ``[u_k, u_{k+p+1}]`` where the curve may have moved.
    """

    curve: BSplineCurve
    knot: float
    check: float
    bound: float
    changed_pole: int
    support: tuple[float, float]


@dataclass(frozen=True)
class TillerResult:
    """Result of :func:`remove_knot` or :func:`remove_knots_bounded`."""

    curve: BSplineCurve
    removed: int
    bound: float
    steps: list[RemovalStep] = field(default_factory=list)


def interior_knots(curve: BSplineCurve) -> tuple[np.ndarray, np.ndarray]:
    """Distinct interior knot values and their multiplicities.

    Parameters
    ----------
    curve : BSplineCurve
        Any curve.

    Returns
    -------
    values : numpy.ndarray
        The distinct knots strictly inside the domain, increasing.
    multiplicities : numpy.ndarray of int
        How often each occurs in ``curve.knots``.

    Notes
    -----
    The candidates of knot removal (thesis 2.6): one copy of each distinct
    interior knot.

    Examples
    --------
    >>> from sketchwb_core.knot_insertion import insert_knot
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> vals, mults = interior_knots(insert_knot(c, 0.5))
    >>> vals.tolist(), mults.tolist()
    ([0.5], [2])
    """
    vals, mults = curve.unique_knots()
    return vals[1:-1], mults[1:-1]


def rational_tolerance(curve: BSplineCurve, d: float) -> float:
    """The NURBS Book's homogeneous tolerance :math:`d\\, w_{min}/(1 + |P|_{max})`.

    Parameters
    ----------
    curve : BSplineCurve
        The curve whose knots are to be removed.
    d : float
        A Euclidean distance.

    Returns
    -------
    float
        ``d`` itself for a non-rational curve; for a rational one the
        tolerance on the homogeneous poles that keeps the Euclidean
        deviation below ``d`` (The NURBS Book 5.4; thesis 2.6).

    Examples
    --------
    >>> arc = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, 2**-0.5, 1])
    >>> round(rational_tolerance(arc, 0.1), 6)
    0.029289
    """
    if curve.weights is None:
        return float(d)
    wmin = float(np.min(curve.weights))
    pmax = float(np.max(np.linalg.norm(curve.poles, axis=1)))
    return float(d) * wmin / (1.0 + pmax)


def _knot_position(curve: BSplineCurve, u) -> tuple[float, int, int]:
    """``(value, r, s)``: the knot, the index of its last copy, its multiplicity."""
    u = real_number(u, "the knot to remove")
    t = curve.knots
    a, b = curve.domain
    s = int(np.count_nonzero(t == u))
    if s == 0:
        vals, _ = interior_knots(curve)
        near = "" if vals.size == 0 else f" (nearest interior knot: {vals[np.argmin(abs(vals - u))]:.17g})"
        raise CurveError(f"{u!r} is not a knot of the curve{near}")
    if not a < u < b:
        raise CurveError(f"only interior knots can be removed; {u!r} is an end of the domain [{a:g}, {b:g}]")
    r = int(np.searchsorted(t, u, side="right") - 1)
    return u, r, s


def _remove_once(p: int, t: np.ndarray, pw: np.ndarray, u: float, r: int, s: int):
    """A5.8 with ``num = 1`` and no tolerance: new knots, new poles, check distance."""
    first, last = r - p, r - s
    off = first - 1
    temp = np.empty((last - off + 2, pw.shape[1]))
    temp[0] = pw[off]
    temp[last + 1 - off] = pw[last + 1]
    i, j, ii, jj = first, last, 1, last - off
    while j - i > 0:
        ai = (u - t[i]) / (t[i + p + 1] - t[i])
        aj = (u - t[j]) / (t[j + p + 1] - t[j])
        temp[ii] = (pw[i] - (1.0 - ai) * temp[ii - 1]) / ai
        temp[jj] = (pw[j] - aj * temp[jj + 1]) / (1.0 - aj)
        i, ii, j, jj = i + 1, ii + 1, j - 1, jj - 1
    if j - i < 0:
        check = float(np.linalg.norm(temp[ii - 1] - temp[jj + 1]))
    else:
        ai = (u - t[i]) / (t[i + p + 1] - t[i])
        check = float(np.linalg.norm(pw[i] - (ai * temp[ii + 1] + (1.0 - ai) * temp[ii - 1])))
    q = np.array(pw)
    i, j = first, last
    while j - i > 0:
        q[i] = temp[i - off]
        q[j] = temp[j - off]
        i, j = i + 1, j - 1
    fout = (2 * r - s - p) // 2
    q = np.delete(q, fout, axis=0)
    return np.delete(t, r), q, check


def _valid_poles(q: np.ndarray, rational: bool) -> bool:
    """Finite (homogeneous) poles, with positive weights for a rational curve."""
    return bool(np.all(np.isfinite(q)) and (not rational or np.all(q[:, -1] > 0)))


def removal_step(curve: BSplineCurve, u) -> RemovalStep:
    """Remove one copy of the interior knot ``u`` by A5.8's formulas, whatever the error.

    Parameters
    ----------
    curve : BSplineCurve
        Any degree and multiplicity; rational curves in homogeneous space.
    u : float
        An interior knot value of ``curve``.

    Returns
    -------
    RemovalStep
        The curve with one pole less, A5.8's check, the bound
        :attr:`RemovalStep.bound` of the deviation
        :math:`\\max_u \\lVert C - \\tilde C \\rVert`, the changed pole and its support;
        an infinite bound when no valid curve results (a rational curve whose
        new weights would not all be positive).

    Raises
    ------
    CurveError
        When ``u`` is not a number, not a knot, or an end of the domain.

    Notes
    -----
    Thesis 2.6, "standard knot removal" (eq. 5.29 of The NURBS Book, see the
    module doc); the bound comes from re-inserting ``u`` (module doc, *Error
    bound*).

    Examples
    --------
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> st = removal_step(c, 0.5)
    >>> st.curve.n_poles, st.changed_pole, st.support
    (4, 2, (0.0, 1.0))
    """
    u, r, s = _knot_position(curve, u)
    p = curve.degree
    t = np.array(curve.knots)
    pw = homogeneous(curve)
    rational = curve.weights is not None
    t2, q, check = _remove_once(p, t, pw, u, r, s)
    if not _valid_poles(q, rational):
        # the equations have no NURBS solution: a weight would be zero or negative
        # (or the homogeneous poles overflowed); the step is not a removal
        nan = np.full_like(q, np.nan)
        return RemovalStep(BSplineCurve.construct_fast(p, t2, nan[:, :-1] if rational else nan),
                           u, math.inf, math.inf, -1, curve.domain)
    new = from_homogeneous(p, t2, q, rational)
    # Bound by re-insertion: the new curve on the old knots differs in one pole.
    t3, back = insert_once(p, t2, q, u)
    diff = np.linalg.norm(back - pw, axis=1)
    k = int(np.argmax(diff))
    scale = 1.0
    if rational:
        # |C - C~| <= (1 + |P|max) / wmin * (homogeneous deviation), The NURBS Book 5.4
        scale = (1.0 + float(np.max(np.linalg.norm(curve.poles, axis=1)))) / float(np.min(curve.weights))
    bound = float(diff[k]) * scale
    if bound == 0.0:
        k = -1
        support = (u, u)
    else:
        support = (float(t[k]), float(t[k + p + 1]))
    return RemovalStep(new, u, check, bound, k, support)


def removal_bound(curve: BSplineCurve, u) -> float:
    """Bound of the deviation caused by removing one copy of ``u`` (module doc, *Error bound*).

    Parameters
    ----------
    curve : BSplineCurve
        Any degree and multiplicity.
    u : float
        An interior knot value of ``curve``.

    Returns
    -------
    float
        The :attr:`RemovalStep.bound` of :func:`removal_step`: zero for a
        knot that was inserted.

    Raises
    ------
    CurveError
        As :func:`removal_step`.

    Notes
    -----
    Thesis 2.6, standard removal; The NURBS Book 5.4.

    Examples
    --------
    >>> from sketchwb_core.knot_insertion import insert_knot
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> removal_bound(insert_knot(c, 0.25), 0.25) < 1e-15
    True
    """
    return removal_step(curve, u).bound


def removal_bounds(curve: BSplineCurve) -> tuple[np.ndarray, np.ndarray]:
    """Every distinct interior knot and the bound of removing one copy of it (A9.8).

    Parameters
    ----------
    curve : BSplineCurve
        Any curve.

    Returns
    -------
    values, bounds : numpy.ndarray
        As :func:`interior_knots`, with :func:`removal_bound` of each (the
        ranking of knot removal, thesis 2.6).

    Examples
    --------
    >>> from sketchwb_core.knot_insertion import insert_knot
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> vals, bounds = removal_bounds(insert_knot(c, 0.25))
    >>> vals.tolist(), bool(bounds[0] < 1e-15 < bounds[1])
    ([0.25, 0.5], True)
    """
    vals, _ = interior_knots(curve)
    return vals, np.array([removal_step(curve, v).bound for v in vals])


def remove_knot(curve: BSplineCurve, u, num: int = 1, tol: float | None = None) -> TillerResult:
    """A5.8: remove the knot ``u`` up to ``num`` times.

    Parameters
    ----------
    curve : BSplineCurve
        Any degree and multiplicity; rational curves are treated in homogeneous space.
    u : float
        An interior knot value.
    num : int
        How many copies to remove at most (at most its multiplicity).
    tol : float, optional
        A5.8's tolerance ``d`` (a distance): a copy is removed only while the
        check distance is at most ``d`` (``d wmin/(1 + |P|max)`` in homogeneous
        space for rational curves).  ``None`` removes ``num`` copies whatever
        the error (the thesis's standard removal).

    Returns
    -------
    TillerResult
        ``removed`` copies were removed; ``bound`` is the sum of the step bounds,
        a bound of the deviation from the input curve.

    Raises
    ------
    CurveError
        When ``u`` is not an interior knot, ``num`` is not a whole number in
        ``[0, multiplicity]``, ``tol`` is negative or not finite, or (without
        ``tol``) when a removal from a rational curve would make a weight zero
        or negative.

    Notes
    -----
    Thesis 2.6, "standard knot removal"; The NURBS Book A5.8.

    Examples
    --------
    >>> from sketchwb_core.knot_insertion import insert_knot
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> r = remove_knot(insert_knot(c, 0.25, 2), 0.25, num=2)
    >>> r.removed, r.curve.n_poles, bool(r.bound < 1e-12)
    (2, 5, True)
    >>> remove_knot(c, 0.5, tol=0.1).removed
    0
    """
    u, r, s = _knot_position(curve, u)
    num = whole_number(num, "num", minimum=0)
    if num > s:
        raise CurveError(f"knot {u:g} has multiplicity {s}; cannot remove it {num} times")
    if tol is not None:
        tol = real_number(tol, "the tolerance", minimum=0)
    check_tol = None if tol is None else rational_tolerance(curve, tol)
    out, steps, total = curve, [], 0.0
    for _ in range(num):
        st = removal_step(out, u)
        if check_tol is not None and not st.check <= check_tol:
            break
        if not math.isfinite(st.bound):
            raise CurveError(
                f"removing knot {u:g} from this rational curve would make a weight zero or negative; "
                "give a tolerance or use another knot"
            )
        steps.append(st)
        total += st.bound
        out = st.curve
    return TillerResult(out, len(steps), total, steps)


def remove_knots_bounded(curve: BSplineCurve, tol: float, end_order: int = 0) -> TillerResult:
    """Remove knots while the accumulated Tiller bound stays within ``tol`` (A9.9 style).

    Every removal adds its bound to the spans of the *original* knot vector
    inside its support; a removal is taken (smallest bound first) only if the
    accumulated error stays at most ``tol`` there.  By the triangle inequality
    the result is then within ``tol`` of the input at equal parameters
    (non-rational curves; rational curves through :func:`rational_tolerance`).

    Parameters
    ----------
    curve : BSplineCurve
        Any degree and multiplicity; rational curves in homogeneous space.
    tol : float
        The distance the accumulated bound may reach, ``>= 0``.
    end_order : int
        Keep the end derivatives up to this order (0: end points, 1: also the
        end tangents); a removal that changes pole ``k <= end_order`` or
        ``k >= n - 1 - end_order`` is not taken.

    Returns
    -------
    TillerResult
        ``bound`` is the largest accumulated bound over the original spans,
        at most ``tol``.

    Raises
    ------
    CurveError
        When ``tol`` is negative or not finite.

    Notes
    -----
    Thesis 2.6 (standard removal, repeated); The NURBS Book 9.4.4, A9.8/A9.9.

    Examples
    --------
    >>> from sketchwb_core.knot_insertion import insert_knot
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> r = remove_knots_bounded(insert_knot(c, 0.25, 2), 1e-9)
    >>> r.removed, r.curve.n_poles
    (2, 5)
    """
    tol = real_number(tol, "the tolerance", minimum=0)
    breaks = np.unique(curve.knots)
    err = np.zeros(breaks.size - 1)
    out, steps, worst = curve, [], 0.0
    while True:
        vals, _ = interior_knots(out)
        if vals.size == 0:
            break
        cand = [removal_step(out, v) for v in vals]
        order = np.argsort([c.bound for c in cand], kind="stable")
        taken = False
        for idx in order:
            st = cand[idx]
            n = out.n_poles
            if st.changed_pole >= 0 and (st.changed_pole <= end_order or st.changed_pole >= n - 1 - end_order):
                continue
            lo, hi = st.support
            spans = (breaks[:-1] < hi) & (breaks[1:] > lo)
            new = err[spans] + st.bound
            if not math.isfinite(st.bound) or (new.size and new.max() > tol):
                continue
            err[spans] = new
            worst = max(worst, float(new.max()) if new.size else 0.0)
            steps.append(st)
            out = st.curve
            taken = True
            break
        if not taken:
            break
    return TillerResult(out, len(steps), worst, steps)
