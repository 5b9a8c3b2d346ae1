"""End conditions of a smoothing: parametric (C0, C1, C2), geometric (G1, G2), matched ends.

The multiresolution levels (thesis 4.5) are L2 projections; thesis 4.7 keeps
the ends by fixing the first and last poles (:func:`~sketchwb_core.multires.constrain_ends`:
the end points, also the end first derivatives, also the second ones).  The
geometric conditions keep only what a designer sees:

* ``G1``: the end point and the end tangent *direction*; the tangent's length
  is free (> 0);
* ``G2``: also the end curvature *vector* (its direction and magnitude); the
  tangent's length and the tangential part of the second derivative are free.

That is what Rhino's *Fair* keeps, and it lets the level move the end speed,
which a C1 or C2 level cannot: a fairer curve within less deviation.

A *matched* end takes its point, tangent direction and curvature vector from
a neighbour curve instead of the source (:func:`match_end`): the curve is then
tangent (G1) or curvature-continuous (G2) to it.  With ``C1`` or ``C2`` a
matched end keeps the source's own end speed (and tangential acceleration)
along the neighbour's tangent, with the neighbour's curvature.

The L2-best level with geometric ends
-------------------------------------
Let :math:`C` be the unconstrained level-``j`` poles (the projection of the
finest curve), :math:`G` the level's Gram matrix.  Every level-``j`` curve
:math:`c` differs from the finest one by :math:`c - C` plus a part orthogonal
to the level, so the L2-best curve under end conditions minimises
:math:`(c - C)^T G (c - C)`.  Split the poles into the ``r + 1`` first and
last ones (F, fixed by the conditions) and the others (U): for given
:math:`c_F` the best :math:`c_U` solves
:math:`G_{UU} c_U = G_{UU} C_U + G_{UF} (C_F - c_F)` and what remains is

.. math::

    q(c_F) = (C_F - c_F)^T S\\, (C_F - c_F), \\qquad
    S = G_{FF} - G_{FU} G_{UU}^{-1} G_{UF}

(the Schur complement; a ``2 (r + 1)`` square, summed over the coordinates).

At the start (the end is mirrored, :math:`g(u) = f(1 - u)`, whose tangent is
the reversed one), with :math:`D` the lower triangular matrix of the first
basis functions' derivatives at 0 (:math:`f' = D_{11} (c_1 - c_0)`,
:math:`f'' = D_{20} c_0 + D_{21} c_1 + D_{22} c_2`) and :math:`P, T, K` the
target point, unit tangent and curvature vector:

* G1: :math:`c_0 = P`, :math:`c_1 = P + a T` with :math:`a > 0` free; ``q`` is
  quadratic in the two lengths (one an end): a 2 x 2 least-squares problem,
  solved with the bound :math:`a \\ge a_{min}` by trying the active sets.
* G2: the speed is :math:`s = D_{11} a`; the curvature vector is the part of
  :math:`f''` normal to :math:`T` over :math:`s^2`, so keeping it means
  :math:`f'' = s^2 K + \\beta T` with :math:`\\beta` free, i.e.

  .. math::

      c_2 = P + a \\Big(-\\frac{D_{21}}{D_{22}}\\Big) T
            + a^2 \\frac{D_{11}^2}{D_{22}} K + \\frac{\\beta}{D_{22}} T

  (using :math:`D_{20} + D_{21} + D_{22} = 0`).  For fixed lengths
  :math:`a` the problem is linear in :math:`\\beta` (eliminated exactly: ``q``
  becomes :math:`r(a)^T M r(a)` with :math:`M` the projection of ``S`` off the
  :math:`\\beta` directions), and :math:`r(a) = r_0 - a\\, b_1 - a^2 b_2` makes
  it a quartic polynomial in each length.  Its minimum over
  :math:`a \\ge a_{min}` is among the real roots of the cubic derivative and
  the bound: one length after the other is set to that minimiser (exact
  coordinate descent; both ends only couple through ``S``, weakly on fine
  levels) until neither moves.

Whatever lengths are taken, the end conditions hold by construction: the
tangent direction and the curvature vector are exact to rounding.

Fractional levels
-----------------
The blend :math:`(1 - t) f^j + t f^{j+1}` of two levels (thesis 4.5) keeps
parametric conditions and G1 (both tangents point along :math:`T`), but not G2:
its speed is :math:`s = (1-t) s_j + t s_{j+1}` and the normal part of its
second derivative :math:`((1-t) s_j^2 + t s_{j+1}^2) K`, more than
:math:`s^2 K` when the speeds differ.  The G2 fractional level is therefore
the G2 projection (above) of the blend onto its own knots: the nearest G2
curve to it, the blend itself whenever it already is G2 (at ``t = 0, 1``).

References
----------
L. Chieppa, thesis (2009), 4.5 (levels, fractional levels) and 4.7 (end
constraints).  McNeel, Rhinoceros *Fair* command (tangency and curvature kept
at the ends, within a tolerance).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Sequence

import numpy as np

import scipy.sparse as sp
from scipy.interpolate import BSpline

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError, bounding_diagonal, uniform_knots

__all__ = [
    "GEOMETRIC",
    "EndTarget",
    "EndState",
    "end_target",
    "curve_end_targets",
    "end_states",
    "match_end",
    "match_targets",
    "constrain_geometric",
    "tangent_lengths",
    "MATCH_REL_TOL",
    "A_MIN_FRACTION",
]

#: The geometric continuities and the number of derivatives each involves.
GEOMETRIC = {"G1": 1, "G2": 2}
#: :func:`match_end`: ends closer than this fraction of the larger curve's
#: bounding diagonal meet.
MATCH_REL_TOL = 1e-4
#: A free tangent length never goes below this fraction of the source's own end speed
#: (shorter ones make a near-cusp at the end: a curvature spike, not a fairer curve).
A_MIN_FRACTION = 0.1
#: Exact coordinate descent of the G2 lengths: at most this many sweeps.
G2_SWEEPS = 200


@dataclass(frozen=True, eq=False)
class EndTarget:
    """What an end takes: a point, a unit tangent and a curvature vector.

    The tangent points along the curve's parameter (into the curve at its
    start, out of it at its end); the curvature vector
    :math:`\\kappa N = d^2 x / ds^2` does not depend on the direction.
    """

    point: np.ndarray
    tangent: np.ndarray
    curvature: np.ndarray

    def scaled(self, factor: float) -> "EndTarget":
        """The target of the curve multiplied by ``factor`` (> 0): curvature divides."""
        return EndTarget(self.point * factor, self.tangent, self.curvature / factor)

    def reversed(self) -> "EndTarget":
        """The same end seen from a curve running the other way."""
        return EndTarget(self.point, -self.tangent, self.curvature)


def _unit(v: np.ndarray, what: str) -> np.ndarray:
    n = float(np.linalg.norm(v))
    if not np.isfinite(n) or n == 0.0:
        raise CurveError(f"{what} has a zero tangent: G1, G2 and matching need a tangent direction there")
    return v / n


def end_target(derivs: np.ndarray, what: str = "the curve's end") -> EndTarget:
    """The target of an end from its derivatives 0, 1, 2 (rows; any parametrisation)."""
    d = np.asarray(derivs, dtype=float)
    T = _unit(d[1], what)
    s2 = float(d[1] @ d[1])
    K = (d[2] - (d[2] @ T) * T) / s2
    return EndTarget(d[0].copy(), T, K)


def curve_end_targets(curve: BSplineCurve) -> tuple[EndTarget, EndTarget]:
    """Targets of the start and the end of ``curve`` (its own derivatives)."""
    c = curve.reparametrized(0.0, 1.0)
    a = np.array([c(0.0, k) for k in range(3)])
    b = np.array([c(1.0, k) for k in range(3)])
    return end_target(a, "the start of the curve"), end_target(b, "the end of the curve")


@dataclass(frozen=True, eq=False)
class EndState:
    """All one end condition can keep at one end, on the parameter range [0, 1].

    ``point``, ``d1``, ``d2`` (the derivatives a C-condition keeps, along the
    curve's parameter), ``tangent`` and ``curvature`` (what G1 and G2 keep;
    None where the source's end tangent is zero), ``speed`` (``|d1|``).
    """

    point: np.ndarray
    d1: np.ndarray
    d2: np.ndarray
    tangent: np.ndarray | None
    curvature: np.ndarray | None
    speed: float

    def derivatives(self, order: int) -> np.ndarray:
        """Rows 0..order of ``point, d1, d2`` (what :func:`~sketchwb_core.multires.constrain_ends` takes)."""
        return np.array([self.point, self.d1, self.d2][: order + 1])


def _state(derivs: np.ndarray, target: EndTarget | None, what: str) -> EndState:
    d = np.asarray(derivs, dtype=float)
    s = float(np.linalg.norm(d[1]))
    if target is None:
        if s == 0.0:
            return EndState(d[0], d[1], d[2], None, None, 0.0)
        own = end_target(d, what)
        return EndState(d[0], d[1], d[2], own.tangent, own.curvature, s)
    own_T = d[1] / s if s > 0.0 else target.tangent
    tau = float(d[2] @ own_T)
    T, K = target.tangent, target.curvature
    return EndState(target.point, s * T, s * s * K + tau * T, T, K, s)


def end_states(
    left: np.ndarray, right: np.ndarray, match: Sequence[EndTarget | None] = (None, None)
) -> tuple[EndState, EndState]:
    """The end states of a curve with derivatives ``left`` (at 0) and ``right`` (at 1), rows 0..2
    on [0, 1], each end replaced by its ``match`` target when one is given (module doc)."""
    m = tuple(match) if match is not None else (None, None)
    if len(m) != 2:
        raise CurveError(f"match takes one target (or None) per end, got {len(m)}")
    return _state(left, m[0], "the start of the curve"), _state(right, m[1], "the end of the curve")


# ------------------------------------------------------------------ matching
def _ends(curve: BSplineCurve) -> tuple[EndTarget, EndTarget]:
    if not isinstance(curve, BSplineCurve):
        raise CurveError(f"matching takes BSplineCurves, got {type(curve).__name__}")
    return curve_end_targets(curve)


def match_end(
    curve: BSplineCurve, neighbour: BSplineCurve, tol: float | None = None, end: str | None = None
) -> tuple[int, EndTarget]:
    """Which end of ``curve`` the ``neighbour`` meets, and the target it gives there.

    Parameters
    ----------
    curve : BSplineCurve
        The curve to smooth.
    neighbour : BSplineCurve
        An adjacent curve; one of its ends lies on one of ``curve``'s.
    tol : float, optional
        Largest distance between meeting ends; default :data:`MATCH_REL_TOL`
        times the larger bounding diagonal of the two curves' poles.
    end : {"start", "end"}, optional
        Which end of ``curve`` to match (for a neighbour meeting both, as two
        curves closing a loop); by default the nearest pair of ends.

    Returns
    -------
    (int, EndTarget)
        0 for ``curve``'s start, 1 for its end; the neighbour's point, unit
        tangent (oriented along ``curve``: pointing into it at the start, out
        of it at the end) and curvature vector at its meeting end.

    Raises
    ------
    CurveError
        When no end of ``neighbour`` is within ``tol`` of the end(s) asked,
        naming the nearest distance; for a neighbour with a zero end tangent.

    Notes
    -----
    The tangent is the neighbour's first derivative over its length, the
    curvature vector :math:`(C'' - (C'' \\cdot T) T) / \\lVert C' \\rVert^2`
    (both from its own derivatives, any parametrisation); a neighbour whose
    start meets the curve's start (or end meets end) runs the other way, so
    its tangent is reversed, its curvature vector is not.  The end conditions
    it feeds are those of thesis 4.7 and their geometric variants (module doc).

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> a = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1, 0]])
    >>> b = BSplineCurve(1, [0, 0, 1, 1], [[1, 1], [1, 0]])    # ends where a ends, going down
    >>> side, t = match_end(a, b)
    >>> side, t.point.tolist(), (t.tangent + 0.0).tolist()    # reversed: along a, out of its end
    (1, [1.0, 0.0], [0.0, 1.0])
    """
    mine = _ends(curve)
    theirs = _ends(neighbour)
    if tol is None:
        tol = MATCH_REL_TOL * max(bounding_diagonal(curve.poles), bounding_diagonal(neighbour.poles))
    sides = {None: (0, 1), "start": (0,), "end": (1,)}
    if end not in sides:
        raise CurveError(f"end must be 'start' or 'end', got {end!r}")
    best = None
    for i in sides[end]:
        for k in (0, 1):
            dist = float(np.linalg.norm(mine[i].point - theirs[k].point))
            if best is None or dist < best[0]:
                best = (dist, i, k)
    assert best is not None
    dist, i, k = best
    if not dist <= tol:
        which = {None: "no end", "start": "the start", "end": "the end"}[end]
        raise CurveError(
            f"the neighbour does not meet {which} of the curve: nearest ends {dist:.3g} apart (> {tol:.3g})"
        )
    t = theirs[k]
    # a neighbour's start meeting our start (or its end our end) runs the other way
    return i, (t.reversed() if i == k else t)


def match_targets(
    curve: BSplineCurve, neighbours: Sequence[BSplineCurve], tol: float | None = None
) -> tuple[EndTarget | None, EndTarget | None]:
    """``(start target or None, end target or None)`` from up to two neighbours, each matched
    at the end it meets (:func:`match_end`); two at the same end are refused."""
    out: list[EndTarget | None] = [None, None]
    nb = list(neighbours)
    if len(nb) > 2:
        raise CurveError(f"a curve has two ends: at most 2 neighbours to match, got {len(nb)}")
    for n in nb:
        i, t = match_end(curve, n, tol)
        if out[i] is not None:
            side = ("start", "end")[i]
            if len(nb) == 2:  # the other neighbour took this end first: try the other end for this one
                try:
                    j, t2 = match_end(curve, n, tol, ("end", "start")[i])
                    out[j] = t2
                    continue
                except CurveError:
                    pass
            raise CurveError(f"two neighbours meet the {side} of the curve: match one per end")
        out[i] = t
    return out[0], out[1]


# --------------------------------------------------------- geometric levels
@lru_cache(maxsize=64)
def _end_basis_derivatives(j: int, r: int) -> np.ndarray:
    """``D[d, i]``: the d-th derivative at 0 of basis function ``i`` of level
    ``j`` (``i, d <= r``); lower triangular, as only ``N_0..N_d`` reach order d."""
    t = uniform_knots(2**j)[:8]  # N_0..N_3 depend on the first 8 knots only
    spl = BSpline(t, np.eye(4), 3)
    return np.array([spl(0.0, d)[: r + 1] for d in range(r + 1)])


@lru_cache(maxsize=128)
def _free_blocks(j: int, nfix: int) -> tuple[fb.BandedSPD, sp.csr_matrix]:
    """Gram blocks (free x free, factored; free x fixed) of level ``j`` with
    ``nfix`` poles fixed at each end.  They depend on ``(j, nfix)`` only."""
    G = fb.gram_matrix(j).tocsr()
    m = G.shape[0]
    rows = G[nfix : m - nfix]
    fixed = np.r_[np.arange(nfix), np.arange(m - nfix, m)]
    return fb.BandedSPD(rows[:, nfix : m - nfix]), rows[:, fixed].tocsr()


@lru_cache(maxsize=64)
def _schur(j: int, nfix: int) -> tuple[np.ndarray, np.ndarray]:
    """``(S, order)``: the Schur complement of the free poles of level ``j`` on the fixed ones,
    rows in the order start 0..nfix-1, end m-1 down to m-nfix (``order``: their pole indices)."""
    m = fb.n_poles_of_level(j)
    std = np.r_[np.arange(nfix), np.arange(m - nfix, m)]
    G = fb.gram_matrix(j).toarray()
    Gff = G[np.ix_(std, std)]
    if m > 2 * nfix:
        Guu, Guf = _free_blocks(j, nfix)
        S_std = Gff - Guf.toarray().T @ Guu.solve(Guf.toarray())
    else:
        S_std = Gff
    order = np.r_[np.arange(nfix), m - 1 - np.arange(nfix)]
    pos = np.r_[np.arange(nfix), 2 * nfix - 1 - np.arange(nfix)]
    S = S_std[np.ix_(pos, pos)]
    return 0.5 * (S + S.T), order


def _fill(C: np.ndarray, j: int, nfix: int, c: np.ndarray) -> np.ndarray:
    """``c`` with its free poles set to the best ones for its fixed ones (module doc)."""
    m = c.shape[0]
    if m == 2 * nfix:
        return c
    Guu, Guf = _free_blocks(j, nfix)
    free = slice(nfix, m - nfix)
    fixed = np.r_[np.arange(nfix), np.arange(m - nfix, m)]
    c[free] = Guu.solve(Guu.matrix @ C[free] + Guf @ (C[fixed] - c[fixed]))
    return c


def _check_geometric(states: Sequence[EndState], cont: str) -> None:
    for s, name in zip(states, ("start", "end")):
        if s.tangent is None:
            raise CurveError(f"the {name} of the curve has a zero tangent: {cont} needs a tangent direction there")


def tangent_lengths(c: np.ndarray, left: EndState, right: EndState) -> tuple[float, float]:
    """The lengths ``a`` of the second (and last but one) pole along the end tangents."""
    return float((c[1] - c[0]) @ left.tangent), float((c[-1] - c[-2]) @ right.tangent)


def constrain_geometric(
    C: np.ndarray,
    j: int,
    continuity: str,
    left: EndState,
    right: EndState,
    start: tuple[float, float] | None = None,
) -> np.ndarray:
    """The L2-nearest level-``j`` poles to ``C`` meeting G1 or G2 ends (module doc).

    Parameters
    ----------
    C : ndarray, shape (2**j + 3, d)
        The unconstrained poles (on [0, 1]).
    j : int
        The level.
    continuity : {"G1", "G2"}
    left, right : EndState
        What the ends keep (:func:`end_states`).
    start : (float, float), optional
        First tangent lengths of the G2 descent; default the source's own
        (the lengths that make the end speeds ``left.speed``, ``right.speed``).

    Returns
    -------
    ndarray
        The poles: end points, tangent directions (and curvature vectors) exact.

    Raises
    ------
    CurveError
        For a level with too few poles (G2 fixes 3 at each end: level 2 or
        finer) or a zero end tangent.
    """
    order = GEOMETRIC[continuity]
    nfix = order + 1
    m = fb.n_poles_of_level(j)
    if 2 * nfix > m:
        raise CurveError(
            f"{continuity} fixes {nfix} poles at each end; level {j} has only {m} poles "
            f"(use level {0 if nfix == 2 else 2} or finer)"
        )
    _check_geometric((left, right), continuity)
    C = np.asarray(C, dtype=float)
    dim = C.shape[1]
    D = _end_basis_derivatives(j, 2) if m >= 3 else None
    S, idx = _schur(j, nfix)
    W = np.kron(S, np.eye(dim))
    y = C[idx].ravel()
    ends = ((left.point, left.tangent, left.curvature), (right.point, -right.tangent, right.curvature))
    rows = lambda e: slice(e * nfix, (e + 1) * nfix)  # noqa: E731 - rows of end e in the fixed block
    amin = [A_MIN_FRACTION * max(s.speed, 1e-300) / D[1, 1] for s in (left, right)]
    b0 = np.zeros((2 * nfix, dim))
    for e, (P, _T, _K) in enumerate(ends):
        b0[rows(e)] = P
    if order == 1:
        E = []
        for e, (_P, T, _K) in enumerate(ends):
            X = np.zeros((2 * nfix, dim))
            X[e * nfix + 1] = T
            E.append(X.ravel())
        lengths = _bounded_lsq(np.array(E).T, W, y - b0.ravel(), np.array(amin))
        cF = b0.copy()
        for e, (_P, T, _K) in enumerate(ends):
            cF[e * nfix + 1] += lengths[e] * T
    else:
        d11, d21, d22 = D[1, 1], D[2, 1], D[2, 2]
        b1, b2, E = [], [], []
        for e, (_P, T, K) in enumerate(ends):
            X1, X2, XE = (np.zeros((2 * nfix, dim)) for _ in range(3))
            X1[e * nfix + 1] = T
            X1[e * nfix + 2] = (-d21 / d22) * T
            X2[e * nfix + 2] = (d11 * d11 / d22) * K
            XE[e * nfix + 2] = T / d22
            b1.append(X1.ravel())
            b2.append(X2.ravel())
            E.append(XE.ravel())
        Em = np.array(E).T
        WE = W @ Em
        M = W - WE @ np.linalg.solve(Em.T @ WE, WE.T)
        M = 0.5 * (M + M.T)
        a0 = [s.speed / d11 for s in (left, right)] if start is None else list(start)
        a = _g2_lengths(M, y - b0.ravel(), b1, b2, [max(x, lo) for x, lo in zip(a0, amin)], amin)
        base = b0.ravel() + sum(a[e] * b1[e] + a[e] ** 2 * b2[e] for e in range(2))
        beta = np.linalg.solve(Em.T @ WE, WE.T @ (y - base))
        cF = (base + Em @ beta).reshape(2 * nfix, dim)
    c = np.array(C, dtype=float)
    c[idx] = cF
    c[0], c[-1] = left.point, right.point
    return _fill(C, j, nfix, c)


def _bounded_lsq(E: np.ndarray, W: np.ndarray, r: np.ndarray, lo: np.ndarray) -> np.ndarray:
    """``argmin ||r - E x||_W`` over ``x >= lo`` (two variables: every active set tried)."""
    n = E.shape[1]
    best = None
    for mask in range(1 << n):
        fixed = np.array([(mask >> i) & 1 == 1 for i in range(n)])
        x = np.where(fixed, lo, 0.0)
        free = ~fixed
        rr = r - E[:, fixed] @ lo[fixed]
        if free.any():
            Ef = E[:, free]
            x[free] = np.linalg.solve(Ef.T @ W @ Ef, Ef.T @ W @ rr)
        if np.any(x < lo * (1 - 1e-12)):
            continue
        res = r - E @ x
        val = float(res @ W @ res)
        if best is None or val < best[0]:
            best = (val, x)
    assert best is not None  # all at the bound is always feasible
    return best[1]


def _g2_lengths(M: np.ndarray, r: np.ndarray, b1: list, b2: list, a: list, amin: list) -> list:
    """Exact coordinate descent of ``q(a) = (r - sum a_e b1_e + a_e^2 b2_e)^T M (...)`` over
    ``a_e >= amin_e`` (module doc)."""
    a = [float(x) for x in a]

    def resid(skip: int) -> np.ndarray:
        return r - sum(a[e] * b1[e] + a[e] ** 2 * b2[e] for e in range(2) if e != skip)

    for _ in range(G2_SWEEPS):
        moved = 0.0
        for e in range(2):
            r0 = resid(e)
            p, q = b1[e], b2[e]
            Mr, Mp, Mq = M @ r0, M @ p, M @ q
            c4, c3 = float(q @ Mq), 2.0 * float(p @ Mq)
            c2 = float(p @ Mp) - 2.0 * float(r0 @ Mq)
            c1 = -2.0 * float(r0 @ Mp)
            cands = [amin[e], a[e]]
            coeffs = np.array([4 * c4, 3 * c3, 2 * c2, c1])
            if np.any(coeffs != 0):
                for z in np.roots(np.trim_zeros(coeffs, "f")):
                    if abs(z.imag) <= 1e-9 * max(1.0, abs(z.real)) and z.real >= amin[e]:
                        cands.append(float(z.real))

            def f(x: float) -> float:
                return ((c4 * x + c3) * x + c2) * x * x + c1 * x

            new = min(cands, key=f)
            if f(new) >= f(a[e]):
                new = a[e]
            moved = max(moved, abs(new - a[e]) / max(abs(a[e]), 1e-300))
            a[e] = new
        if moved <= 1e-13:
            break
    return a
