"""Tolerance-driven knot removal in rounds of local refits: near-linear work.

:func:`sketchwb_core.knot_removal.remove_knots` with ``tol`` removes knots
while the curve stays within the tolerance (thesis 2.6: the standard and the
least-squares steps).  Done one knot at a time, each removal costs a ranking
of every knot and a measurement of whole curves, so ``n`` removals cost
:math:`O(n^2)`.  This module does the same reduction in a few passes over
the original curve:

1. **Every candidate at once.**  For every distinct interior knot ``u`` of the
   current curve (one copy), the poles the removal changes, plus
   :data:`MARGIN` on each side on small curves, are refitted by least squares
   to the *original* curve over the spans they support, the other poles held
   (a *local refit*: ``p - 1 + 2 MARGIN`` unknowns, exact Gauss-Legendre
   quadrature on the original's spans, the end conditions kept).  The
   candidate differs from the current curve only on those spans, so its
   deviation from the original there is the deviation of the whole candidate
   (the rest is unchanged and already within the limit).  The error is a
   polynomial on every original span, so its values at
   ``CHECK_PER_DEGREE (p + 1) + 1`` points a span follow exactly from the
   quadrature nodes; the distance there is estimated from its normal part and
   the original's curvature (:meth:`_Remover._distance`: a shift along the
   curve costs little).  All candidates are evaluated together, vectorised
   over the nodes, in chunks of :data:`CHUNK_NODES`.
2. **Batches** (least squares only): every knot whose local removal leaves
   at most :data:`BATCH_SHARE` of the limit goes at once, one global banded
   refit (:meth:`sketchwb_core.refit.Refitter.fit`) measured on every original
   span; knots near spans over the limit are put back (:func:`_global_batches`).
3. **Rounds.**  Candidates are taken in order of their deviation while it is
   within the limit, none changing a pole another one's evaluation uses; such
   removals do not interact, the result needs no new measurement.  A denser
   set (only the changed poles apart, :data:`LOOSE`) is tried first and
   measured again on its spans, picks over the limit dropped.  After a round
   only the candidates whose poles or knots it changed are evaluated again.
   When no candidate passes, a global refit on the current knots is tried
   (:data:`GLOBAL_REFITS` times).
4. **One certificate.**  The result is measured by :func:`measure` (the
   certified hull bound of the two-sided distance, capped by the certified
   parametric bound); should it exceed the tolerance (the in-loop values are
   estimates from samples), the states of earlier rounds are certified in a
   bisection and the last one within the tolerance is returned
   (:func:`certified_state`).

A round removes up to one knot in three to nine poles, so the number of
rounds grows with the logarithm of the reduction ratio, not with the size;
each round costs :math:`O(N p)` for ``N`` spans of the original at most.  The
*standard* variant uses Tiller's step (The NURBS Book A5.8, one copy, the same
arithmetic as :func:`sketchwb_core.tiller.removal_step`) instead of the local
refit, in the same rounds and measured against the original the same way.

References
----------
L. Chieppa, thesis (2009), 2.6.  T. Lyche, K. Morken, "Knot removal for
parametric B-spline curves and surfaces", CAGD 4 (1987) 217-230 (removal by
least squares, many knots per pass).  L. Piegl, W. Tiller, *The NURBS Book*
(1997), A2.2 (the non-zero basis functions) and A5.8 (knot removal).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.polynomial.legendre import leggauss

from .bspline import BSplineCurve, CurveError
from .budget import TimeBudget
from .distance_certified import hausdorff_bound, parametric_bound
from .refit import Refitter

__all__ = ["LocalRemoval", "Measured", "local_tolerance_removal", "certified_state", "measure", "MARGIN",
           "MARGIN_POLES", "GLOBAL_REFITS", "CHECK_PER_DEGREE", "CHUNK_NODES", "BATCH_SHARE", "HOPELESS",
           "MEASURE_RTOL"]

#: Extra poles refitted on each side of the ones a removal changes, on curves of at most
#: ``MARGIN_POLES`` poles (larger ones: none, half the work per round and fewer rounds).
MARGIN = 1
MARGIN_POLES = 200
#: Start with batches of clearly redundant knots, one global refit each.
BATCHES = True
#: Measure candidates by the estimated geometric distance (normal part plus a curvature
#: term) rather than the distance at equal parameters.
GEOMETRIC = True
#: Rounds also try denser batches (changed poles apart, held ones possibly changed by a
#: neighbour), measured again on their spans; picks over the limit are dropped, up to
#: ``LOOSE_REPAIRS`` times, else the strict batch is taken.
LOOSE = True
LOOSE_REPAIRS = 2
#: A candidate whose deviation was above this many times the limit is evaluated again
#: only after a global refit (a neighbouring removal seldom brings it down that far).
HOPELESS = 1.25
#: Global least-squares refits tried once the local rounds stall.
GLOBAL_REFITS = 3
#: Check samples per span of the original, times ``degree + 1``.
CHECK_PER_DEGREE = 2
#: A batch takes every knot whose local removal leaves at most this share of the limit.
BATCH_SHARE = 0.25
#: Batches end when they would take fewer than this many knots, or this share of them.
BATCH_MIN = 8
BATCH_FRACTION = 0.02
#: Times a failed batch is repaired (knots near the spans over the limit put back).
BATCH_REPAIRS = 3
#: Relative accuracy of the final certified measurement (:func:`measure`).
MEASURE_RTOL = 1e-4
#: Candidates are evaluated in chunks of about this many quadrature nodes (memory bound).
CHUNK_NODES = 200_000


@dataclass
class LocalRemoval:
    """What :func:`local_tolerance_removal` did.

    Attributes
    ----------
    curve : BSplineCurve
        The reduced curve (the last state whose sampled deviation is within
        the limit; not yet certified).
    removed : list of (float, float, int)
        Every removal in order: knot value, sampled deviation, poles after.
    rounds : int
        Rounds of candidate evaluation.
    evaluations : int
        Candidate evaluations (local refits or Tiller steps) over all rounds.
    global_refits : int
        Global least-squares refits made.
    history : list of (BSplineCurve, int)
        The state after every round that removed knots, with the number of
        removals so far (for the bisection when the certificate fails).
    stopped : bool
        Whether the time budget ended the rounds.
    """

    curve: BSplineCurve
    removed: list = field(default_factory=list)
    rounds: int = 0
    evaluations: int = 0
    global_refits: int = 0
    history: list = field(default_factory=list)
    stopped: bool = False


# ------------------------------------------------------------------ sampling
def _gauss(breaks: np.ndarray, q: int) -> tuple[np.ndarray, np.ndarray]:
    g, gw = leggauss(q)
    a, b = breaks[:-1, None], breaks[1:, None]
    return ((a + b) / 2 + (b - a) / 2 * g[None, :]).ravel(), ((b - a) / 2 * gw[None, :]).ravel()


def _even(breaks: np.ndarray, per: int) -> np.ndarray:
    s = np.linspace(0.0, 1.0, per + 1)[:-1]
    return np.concatenate([(breaks[:-1, None] + np.diff(breaks)[:, None] * s[None, :]).ravel(), breaks[-1:]])


def _basis(x: np.ndarray, L: np.ndarray, p: int) -> np.ndarray:
    """The ``p + 1`` non-zero B-splines at ``x`` from the local knots ``L`` (The NURBS Book A2.2).

    ``L[k]`` holds ``t[s - p + 1 .. s + p]`` for the span ``s`` of ``x[k]``;
    column ``i`` of the result is :math:`N_{s - p + i, p}(x)`.
    """
    m = x.size
    N = np.zeros((m, p + 1))
    N[:, 0] = 1.0
    left = np.empty((m, p + 1))
    right = np.empty((m, p + 1))
    for j in range(1, p + 1):
        left[:, j] = x - L[:, p - j]
        right[:, j] = L[:, p - 1 + j] - x
        saved = np.zeros(m)
        for r in range(j):
            den = right[:, r + 1] + left[:, j - r]
            temp = np.divide(N[:, r], den, out=np.zeros(m), where=den != 0)
            N[:, r] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        N[:, j] = saved
    return N


def _ragged(starts: np.ndarray, stops: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Concatenated ranges ``starts[c] .. stops[c] - 1``: (owner of each entry, entry)."""
    counts = np.maximum(stops - starts, 0)
    owner = np.repeat(np.arange(starts.size), counts)
    first = np.cumsum(counts) - counts
    idx = np.arange(int(counts.sum())) - np.repeat(first - starts, counts)
    return owner, idx


# ------------------------------------------------------------------ the remover
class _Remover:
    """The original curve's quadrature and check samples, and the rounds on one current curve."""

    def __init__(self, original: BSplineCurve, end_order: int, standard: bool):
        self.C = original
        self.p = p = original.degree
        self.r = end_order
        self.standard = standard
        br = np.unique(original.knots)
        self.xg, self.wg = _gauss(br, p + 1)
        self.Yg = original(self.xg)
        self.breaks = br
        self.xs = _even(br, CHECK_PER_DEGREE * (p + 1))
        g, _ = leggauss(p + 1)
        z = np.linspace(-1.0, 1.0, CHECK_PER_DEGREE * (p + 1) + 1)
        # Lagrange interpolation from the p + 1 Gauss nodes of a span to its check samples
        self.interp = np.stack([np.prod([(z - g[m]) / (g[k] - g[m]) for m in range(p + 1) if m != k], axis=0)
                                for k in range(p + 1)], axis=1)
        self.Xs = original(self.xs)
        self._frame(original)
        a, b = original.domain
        self.ends = (np.array([original(a, d) for d in range(end_order + 1)]),
                     np.array([original(b, d) for d in range(end_order + 1)]))
        self.fitter = None if (standard or original.is_rational) else Refitter(original, end_order)
        self.evaluations = 0
        self.margin = MARGIN if original.n_poles <= MARGIN_POLES else 0

    def _frame(self, original: BSplineCurve) -> None:
        """Unit tangent and curvature of the original at the check samples (for :meth:`_distance`)."""
        d1 = original(self.xs, 1)
        d2 = original(self.xs, 2) if self.p >= 2 else np.zeros_like(d1)
        speed = np.linalg.norm(d1, axis=1)
        ok = speed > 1e-12 * max(float(speed.max(initial=0.0)), 1e-300)
        self.T = np.zeros_like(d1)
        self.T[ok] = d1[ok] / speed[ok, None]
        if d1.shape[1] == 2:
            cross = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
        else:
            cross = np.linalg.norm(np.cross(d1, d2), axis=1)
        self.kappa = np.zeros(speed.size)
        self.kappa[ok] = cross[ok] / speed[ok] ** 3
        per = CHECK_PER_DEGREE * (self.p + 1)
        self.span_samples = np.arange(self.xs.size - 1).reshape(-1, per)
        self.span_samples = np.c_[self.span_samples, self.span_samples[:, -1] + 1]
        self.T_span = self.T[self.span_samples]
        self.kappa_span = self.kappa[self.span_samples]

    def _span_distance(self, E: np.ndarray, spans: np.ndarray) -> np.ndarray:
        """:meth:`_distance` at the check samples of the original spans ``spans``: ``E`` is ``(g, S, d)``."""
        full2 = np.einsum("gsd,gsd->gs", E, E)
        if not GEOMETRIC:
            return np.sqrt(full2)
        et = np.einsum("gsd,gsd->gs", E, self.T_span[spans])
        en = np.sqrt(np.maximum(full2 - et * et, 0.0))
        return np.minimum(np.sqrt(full2), en + 0.5 * self.kappa_span[spans] * et * et)

    def _distance(self, E: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """The distance from the original estimated from the error vectors ``E`` at check samples ``rows``.

        ``E = D - C`` at a sample; its part along the original's unit tangent
        ``T`` moves the point along the curve, so the distance to the curve is
        about the normal part plus the curvature term
        :math:`|e_n| + \\kappa e_t^2 / 2` (a point ``e_t`` along the tangent is
        that far off the curve); never more than ``|E|`` (the parametric
        distance bounds the geometric one).  With ``GEOMETRIC`` off: ``|E|``.
        """
        full2 = np.einsum("...d,...d->...", E, E)
        if not GEOMETRIC:
            return np.sqrt(full2)
        T = self.T[rows]
        et = np.einsum("...d,...d->...", E, T)
        en = np.sqrt(np.maximum(full2 - et * et, 0.0))
        return np.minimum(np.sqrt(full2), en + 0.5 * self.kappa[rows] * et * et)

    # ---------------------------------------------------------------- geometry
    def _ranges(self, t: np.ndarray, n: int, J: np.ndarray):
        """Free poles ``lo..hi`` (new indices), changed range ``lo_r..hi_r`` and the held range."""
        p, r = self.p, self.r
        n1 = n - 1
        if self.standard:
            lo, hi = J - p, J - 2  # Tiller: t-poles J-p..J-1 become J-p..J-2
        else:
            lo = np.maximum(J - p - self.margin, r + 1)
            hi = np.minimum(J - 2 + self.margin, n1 - r - 2)
        lo_r = np.maximum(np.minimum(lo, J - p), 0)
        hi_r = np.maximum(hi, J - 2)
        used0 = np.maximum(lo_r - p, 0)
        used1 = np.minimum(hi_r + p + 1, n - 1)
        return lo, hi, lo_r, hi_r, used0, used1

    def _local_knots(self, t: np.ndarray, n: int, x: np.ndarray, j: np.ndarray):
        """Span in the knots without ``t[j]`` and the local knots for :func:`_basis`."""
        p = self.p
        s = np.clip(np.searchsorted(t, x, side="right") - 1, p, n - 1)
        s = s - (s >= j)
        s = np.clip(s, p, n - 2)
        k = s[:, None] + np.arange(-p + 1, p + 1)[None, :]
        L = t[k + (k >= j[:, None])]
        return s, L

    def _end_values(self, t: np.ndarray, n: int, J: np.ndarray):
        """The held end poles 1 and ``n' - 2`` (C1 ends) on each candidate's knots."""
        p = self.p
        n1 = n - 1
        left, right = self.ends

        def tk(k):
            return t[k + (k >= J)]

        one = np.ones_like(J)
        first = left[0] + left[1] * ((tk((p + 1) * one) - tk(one)) / p)[:, None]
        last = right[0] - right[1] * ((tk((n1 + p - 1) * one) - tk((n1 - 1) * one)) / p)[:, None]
        return first, last

    def _held(self, P, n, b, cand, lo, hi, ends):
        """Pole values of the held (not refitted) basis functions ``b`` of candidates ``cand``."""
        r = self.r
        n1 = n - 1
        tb = np.where(b < lo[cand][:, None], b, b + 1)
        V = P[np.clip(tb, 0, n - 1)]
        if r >= 1:
            first, last = ends
            m1 = b == 1
            V[m1] = np.broadcast_to(first[cand][:, None, :], V.shape)[m1]
            m2 = b == n1 - 2
            V[m2] = np.broadcast_to(last[cand][:, None, :], V.shape)[m2]
        return V

    def _tiller(self, t: np.ndarray, P: np.ndarray, J: np.ndarray) -> np.ndarray:
        """Tiller's poles for one copy of ``t[J]`` each (A5.8, ``num = 1``): ``(K, p - 1, d)``.

        The same arithmetic as :func:`sketchwb_core.tiller.removal_step` (the
        recursions from both ends, then the pole ``fout`` dropped), vectorised
        over the candidates of one multiplicity ``s``.  Row ``k`` holds the
        new poles ``J - p + k``: the ``p - s`` recomputed ones, then the
        ``s - 1`` old poles ``J - s + 1 .. J - 1`` (one index lower).
        """
        p = self.p
        K, d = J.size, P.shape[1]
        out = np.zeros((K, max(p - 1, 0), d))
        s_all = _multiplicity_at(t, J)
        with np.errstate(all="ignore"):
            for sv in np.unique(s_all):
                sv = int(sv)
                sel = np.nonzero(s_all == sv)[0]
                r, u = J[sel], t[J[sel]]
                first, last = r - p, r - sv
                L = p - sv + 1  # poles first..last
                q = P[first[:, None] + np.arange(L)[None, :]].copy()  # (k, L, d)
                temp = np.zeros((sel.size, L + 2, d))
                temp[:, 0] = P[first - 1]
                temp[:, L + 1] = P[last + 1]
                i, j, ii, jj = first.copy(), last.copy(), 1, L
                while jj - ii > 0:
                    ai = ((u - t[i]) / (t[i + p + 1] - t[i]))[:, None]
                    aj = ((u - t[j]) / (t[j + p + 1] - t[j]))[:, None]
                    temp[:, ii] = (P[i] - (1.0 - ai) * temp[:, ii - 1]) / ai
                    temp[:, jj] = (P[j] - aj * temp[:, jj + 1]) / (1.0 - aj)
                    q[:, ii - 1] = temp[:, ii]
                    q[:, jj - 1] = temp[:, jj]
                    i, j, ii, jj = i + 1, j - 1, ii + 1, jj - 1
                fout = (2 * r - sv - p) // 2 - first  # the same for the whole group
                keep = np.delete(np.arange(L), int(fout[0]))
                block = q[:, keep]  # L - 1 = p - s new poles
                if sv > 1:
                    tail = P[(r - sv + 1)[:, None] + np.arange(sv - 1)[None, :]]
                    block = np.concatenate([block, tail], axis=1)
                out[sel] = block
        return out

    # ---------------------------------------------------------------- evaluate
    def evaluate(self, t: np.ndarray, P: np.ndarray, J: np.ndarray):
        """Local deviation and new poles of removing one copy of ``t[J]``, every candidate.

        Returns
        -------
        err : (K,) array
            Sampled largest distance to the original over the changed spans
            (``inf`` where the step is not valid).
        blocks : (K, W, d) array
            The new poles ``lo_r .. hi_r`` (:meth:`_ranges`) of each candidate,
            padded: they replace the current poles ``lo_r .. hi_r + 1``.
        """
        p = self.p
        n, d = P.shape
        K = J.size
        lo, hi, lo_r, hi_r, _, _ = self._ranges(t, n, J)
        f = max(int(np.max(hi - lo + 1, initial=0)), 0)
        width = max(int(np.max(hi_r - lo_r + 1, initial=0)), 0)
        err = np.full(K, np.inf)
        blocks = np.zeros((K, width, d))
        if K == 0:
            return err, blocks
        Q = np.zeros((K, f, d))
        A0 = t[lo_r]
        B0 = t[np.minimum(hi_r + p + 2, t.size - 1)]
        g0, g1 = np.searchsorted(self.xg, A0), np.searchsorted(self.xg, B0)
        ends = self._end_values(t, n, J) if self.r >= 1 else None
        good = np.ones(K, dtype=bool)
        if self.standard:
            T = self._tiller(t, P, J)
            if T.size:
                good = np.all(np.isfinite(T), axis=(1, 2))
            Q[:, : T.shape[1]] = np.nan_to_num(T)
            good &= (J - p > self.r) & (J - 2 < n - 2 - self.r)  # end poles the continuity fixes stay
        sizes = g1 - g0
        cum = np.cumsum(sizes)
        start = 0
        while start < K:
            stop = int(np.searchsorted(cum, (cum[start - 1] if start else 0) + CHUNK_NODES, "right"))
            stop = min(max(stop, start + 1), K)
            c = np.arange(start, stop)
            Q[c], err[c] = self._fit_check(t, P, n, J[c], lo[c], hi[c], f, g0[c], g1[c], ends, c, Q[c])
            start = stop
        err[~good] = np.inf
        # the blocks: held values (end poles on the new knots), the refitted ones over them
        if width:
            bidx = lo_r[:, None] + np.arange(width)[None, :]
            V = self._held(P, n, bidx, np.arange(K), lo, hi, ends)
            col = bidx - lo[:, None]
            free = (col >= 0) & (col <= (hi - lo)[:, None]) & (bidx <= hi_r[:, None])
            rows = np.nonzero(free)
            V[rows] = Q[rows[0], col[rows]]
            blocks = V
        self.evaluations += K
        return err, blocks

    def _design(self, t, P, n, J, lo, hi, f, x, owner, ends, cidx):
        """Free-column design ``A (m, f)`` and held part ``H (m, d)`` at nodes ``x``."""
        p = self.p
        j = J[owner]
        s, L = self._local_knots(t, n, x, j)
        Nb = _basis(x, L, p)
        b = s[:, None] - p + np.arange(p + 1)[None, :]
        col = b - lo[owner][:, None]
        free = (col >= 0) & (col < (hi - lo + 1)[owner][:, None])
        A = np.zeros((x.size, max(f, 1)))
        rows = np.nonzero(free)
        if f:
            A[rows[0], col[rows]] = Nb[rows]
        loc_ends = None if ends is None else (ends[0][cidx], ends[1][cidx])
        V = self._held(P, n, b, owner, lo, hi, loc_ends)
        H = np.einsum("mk,mkd->md", np.where(free, 0.0, Nb), V)
        return A[:, :f], H

    def _fit_check(self, t, P, n, J, lo, hi, f, g0, g1, ends, cidx, Q):
        """Local refit (unless standard) and the sampled deviation of candidates ``cidx``.

        One design at the Gauss nodes of the original's spans in each region:
        the normal equations, then the error ``D - C`` there.  That error is a
        polynomial of degree ``p`` on every original span, so its values at
        the check samples follow from the ``p + 1`` node values by a fixed
        interpolation matrix (exact, no second design).
        """
        p = self.p
        owner, idx = _ragged(g0, g1)
        K, d = J.size, P.shape[1]
        err = np.zeros(K)
        if idx.size == 0:
            return Q, err
        x, w, Y = self.xg[idx], self.wg[idx], self.Yg[idx]
        A, H = self._design(t, P, n, J, lo, hi, f, x, owner, ends, cidx)
        counts = g1 - g0
        starts = np.cumsum(counts) - counts
        if not self.standard and f:
            Rr = Y - H
            Aw = A * w[:, None]
            G = np.add.reduceat(Aw[:, :, None] * A[:, None, :], starts, axis=0)
            Rhs = np.add.reduceat(Aw[:, :, None] * Rr[:, None, :], starts, axis=0)
            # unknowns a candidate does not have (clipped at the ends): identity rows, zero right side
            nf = hi - lo + 1
            missing = np.arange(f)[None, :] >= nf[:, None]
            diag = np.einsum("kii->ki", G)
            scale = np.maximum(diag.max(axis=1, initial=0.0), 1e-300)
            diag[missing] = 1.0
            diag += 1e-13 * scale[:, None]
            try:
                Q = np.linalg.solve(G, Rhs)
            except np.linalg.LinAlgError:
                Q = np.stack([np.linalg.lstsq(G[k], Rhs[k], rcond=None)[0] for k in range(K)])
            Q[missing] = 0.0
        D = H
        if f:
            Qo = Q[owner]
            for k in range(f):
                D = D + A[:, k, None] * Qo[:, k, :]
        E = D - Y
        # the error at the check samples, span by span (rows of p + 1 nodes)
        dense = np.stack([E[:, k].reshape(-1, p + 1) @ self.interp.T for k in range(d)], axis=-1)
        e = self._span_distance(dense, idx[:: p + 1] // (p + 1)).max(axis=1)
        e[~np.isfinite(e)] = np.inf
        err = np.maximum.reduceat(e, starts // (p + 1))
        return Q, err

    def region_errors(self, curve: BSplineCurve, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Estimated distance of ``curve`` from the original on each region ``[lo, hi]`` (breaks of the original)."""
        p = self.p
        owner, idx = _ragged(np.searchsorted(self.xg, lo), np.searchsorted(self.xg, hi))
        out = np.zeros(lo.size)
        if idx.size == 0:
            return out
        E = curve(self.xg[idx]) - self.Yg[idx]
        dense = np.stack([E[:, k].reshape(-1, p + 1) @ self.interp.T for k in range(E.shape[1])], axis=-1)
        e = self._span_distance(dense, idx[:: p + 1] // (p + 1)).max(axis=1)
        e[~np.isfinite(e)] = np.inf
        np.maximum.at(out, owner[:: p + 1], e)
        return out

    def span_errors(self, curve: BSplineCurve) -> np.ndarray:
        """Sampled parametric distance of a whole curve from the original, per original span."""
        e = self._distance(curve(self.xs) - self.Xs, np.arange(self.xs.size))
        per = CHECK_PER_DEGREE * (self.p + 1)
        body = e[:-1].reshape(-1, per)
        out = np.maximum(body.max(axis=1), np.r_[body[1:, 0], e[-1]])
        return out

    def deviation(self, curve: BSplineCurve) -> float:
        """Sampled parametric distance of a whole curve from the original."""
        return float(np.max(self._distance(curve(self.xs) - self.Xs, np.arange(self.xs.size))))


def _multiplicity_at(t: np.ndarray, J: np.ndarray) -> np.ndarray:
    """Multiplicity of the knot ``t[J]`` (``J`` its last copy)."""
    vals, first = np.unique(t, return_index=True)
    k = np.searchsorted(vals, t[J])
    return J - first[k] + 1


def _distinct_last(t: np.ndarray, p: int) -> np.ndarray:
    """Index of the last copy of every distinct interior knot."""
    inner = np.arange(p + 1, t.size - p - 1)
    if inner.size == 0:
        return inner
    last = inner[t[inner] != t[inner + 1]]
    return last


def _select(err, used0, used1, ch0, ch1, limit: float, n: int) -> list[int]:
    """Candidates within ``limit``, smallest deviation first, none changing a pole another uses.

    ``used0..used1`` are the poles a candidate's evaluation depends on (held
    or changed), ``ch0..ch1`` those it changes; a candidate is taken when its
    changed poles are used by no candidate taken before, and its used poles
    changed by none.
    """
    ok = np.nonzero(err <= limit)[0]
    order = ok[np.argsort(err[ok], kind="stable")]
    used = np.zeros(n + 1, dtype=bool)
    changed = np.zeros(n + 1, dtype=bool)
    out = []
    for c in order:
        a, b = int(used0[c]), int(used1[c]) + 1
        x, y = int(ch0[c]), int(ch1[c]) + 1
        if changed[a:b].any() or used[x:y].any():
            continue
        used[a:b] = True
        changed[x:y] = True
        out.append(int(c))
    return out


def _touched(lo: np.ndarray, hi: np.ndarray, E_lo: np.ndarray, E_hi: np.ndarray, closed: bool = False) -> np.ndarray:
    """Whether each interval ``(lo, hi)`` meets one of the intervals ``(E_lo, E_hi)``.

    ``E`` sorted by both ends (disjoint intervals, or intervals of equal
    length in order); ``closed``: closed intervals (a common end counts).
    """
    if E_lo.size == 0:
        return np.zeros(lo.size, dtype=bool)
    k = np.searchsorted(E_hi, lo, side="left" if closed else "right")
    inside = k < E_lo.size
    out = np.zeros(lo.size, dtype=bool)
    if closed:
        out[inside] = E_lo[k[inside]] <= hi[inside]
    else:
        out[inside] = E_lo[k[inside]] < hi[inside]
    return out


def _global_batches(rm: "_Remover", t: np.ndarray, P: np.ndarray, limit: float, budget: TimeBudget,
                    out: LocalRemoval, report):
    """Many clearly redundant knots at once: one global least-squares refit per batch.

    Every knot whose local removal leaves at most :data:`BATCH_SHARE` of the
    limit goes in one batch; the L2-best curve on the remaining knots
    (:meth:`sketchwb_core.refit.Refitter.fit`, banded) is measured at the
    check samples of every original span.  Where it exceeds the limit, the
    batch's knots near those spans are put back and the refit repeated
    (at most :data:`BATCH_REPAIRS` times, else the share is halved).  Ends
    when a batch would take fewer than :data:`BATCH_MIN` knots; the rounds of
    single local removals take it from there.  Returns the knots, the poles
    and the last evaluation of the candidates if it is of that state
    (``(knot values, deviations, new poles)``, else ``None``).
    """
    p = rm.p
    share, grown = BATCH_SHARE, False
    seed = None
    while share > 1e-3:
        if budget.expired():
            out.stopped = True
            break
        J = _distinct_last(t, p)
        if J.size < BATCH_MIN:
            break
        if seed is None:
            err, blocks = rm.evaluate(t, P, J)
            seed = (t[J], err, blocks)
            out.rounds += 1
        err = seed[1]
        take = J[err <= share * limit]
        if take.size < max(BATCH_MIN, BATCH_FRACTION * J.size):
            if share >= 1.0 or grown:
                break
            share, grown = min(1.0, 2.0 * share), True
            take = J[err <= share * limit]
            if take.size < max(BATCH_MIN, BATCH_FRACTION * J.size):
                break
        else:
            grown = False
        accepted = False
        for _ in range(BATCH_REPAIRS + 1):
            t2 = np.delete(t, take)
            try:
                g = rm.fitter.fit(t2)
            except CurveError:
                g = None
            out.global_refits += 1
            if g is None or not np.all(np.isfinite(g.poles)):
                break
            span_err = rm.span_errors(g)
            bad = ~(span_err <= limit)
            if not bad.any():
                accepted = True
                break
            # put back the batch's knots within p + 1 knots (of the new vector) of a bad span
            lo_b, hi_b = rm.breaks[:-1][bad], rm.breaks[1:][bad]
            k_lo = np.clip(np.searchsorted(t2, lo_b, "right") - 1 - (p + 1), 0, t2.size - 1)
            k_hi = np.clip(np.searchsorted(t2, hi_b, "left") + (p + 1), 0, t2.size - 1)
            near = _touched(t[take], t[take], t2[k_lo], t2[k_hi], closed=True)
            if near.all():
                break
            take = take[~near]
            if take.size < BATCH_MIN:
                break
        if not accepted:
            share /= 2
            continue
        removed = t[take]
        t, P = t2, np.array(g.poles, dtype=float)
        seed = None
        out.curve = BSplineCurve.construct_fast(p, t, P)
        worst = float(span_err.max(initial=0.0))
        out.removed.extend((float(u), worst, P.shape[0]) for u in removed)
        out.history.append((out.curve, len(out.removed)))
        report(f"batch of {removed.size} removals, {P.shape[0]} poles")
    return t, P, seed


def _apply(rm: "_Remover", t, P, J, lo_r, hi_r, blocks, picks: list, limit: float | None):
    """The knots and poles with the removals ``picks`` made (their new poles spliced in).

    With ``limit``, the result is measured on every pick's spans (the picks'
    held poles may have been changed by a neighbour); picks over the limit
    are dropped and the rest applied again, up to :data:`LOOSE_REPAIRS`
    times.  Returns ``(picks kept, knots, poles)``, or ``None`` when the
    measurement still fails.
    """
    p = rm.p
    for _ in range(LOOSE_REPAIRS + 1 if limit is not None else 1):
        if not picks:
            return None
        pk = np.array(sorted(picks, key=lambda c: J[c]))
        newP = P.copy()
        drop = []
        for c in pk:
            a, w = int(lo_r[c]), int(hi_r[c] - lo_r[c] + 1)
            if w > 0:
                newP[a:a + w] = blocks[c, :w]
            drop.append(a + w)  # the poles a..a+w become a..a+w-1
        P2 = np.delete(newP, drop, axis=0)
        t2 = np.delete(t, J[pk])
        if limit is None:
            return list(pk), t2, P2
        e = rm.region_errors(BSplineCurve.construct_fast(p, t2, P2), t[lo_r[pk]],
                             t[np.minimum(hi_r[pk] + p + 2, t.size - 1)])
        bad = ~(e <= limit)
        if not bad.any():
            return list(pk), t2, P2
        picks = list(pk[~bad])
    return None


def local_tolerance_removal(original: BSplineCurve, limit: float, end_order: int, standard: bool = False,
                            budget: TimeBudget | None = None, progress_label: str = "local refits",
                            start_count: int = 0) -> LocalRemoval:
    """Remove knots of ``original`` in rounds of non-overlapping local removals (module doc).

    Parameters
    ----------
    original : BSplineCurve
        The curve every candidate is measured against (non-rational unless
        ``standard``).
    limit : float
        Largest sampled deviation from the original a removal may leave.
    end_order : int
        End derivatives ``0..end_order`` kept.
    standard : bool
        Tiller's step instead of the local least-squares refit.
    budget : TimeBudget, optional
        Checked before every round; its progress callback is told after each.
    progress_label : str
        The method named in the progress messages.
    start_count : int
        Removals already made (the progress count starts there).

    Returns
    -------
    LocalRemoval
        The reduced curve (sampled deviation within ``limit``), the removals,
        the counts of rounds and evaluations, the round history.

    Raises
    ------
    CurveError
        For a rational curve with the least-squares variant.

    Notes
    -----
    A candidate is evaluated again only where a removal of the last round
    changed the poles or knots it depends on (the spans of the poles it holds
    or changes); the others keep their deviation and new poles, which stay
    exact (the curve there is the same).  So a round costs in proportion to
    the spans the previous round changed.  Thesis 2.6 removes one knot at a
    time; the rounds are this module's (module doc).

    Examples
    --------
    >>> from sketchwb_core.knot_insertion import insert_knot
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 0.5, 1, 1, 1, 1], [[0, 0], [1, 2], [2, 2], [3, 1], [4, 0]])
    >>> d = insert_knot(insert_knot(c, 0.25), 0.75)
    >>> res = local_tolerance_removal(d, 1e-9, 0)
    >>> res.curve.n_poles, sorted(u for u, _, _ in res.removed)
    (5, [0.25, 0.75])
    """
    if original.is_rational and not standard:
        raise CurveError("the local least-squares refit works on non-rational curves only")
    budget = budget or TimeBudget()
    rm = _Remover(original, end_order, standard)
    p = original.degree
    t = np.array(original.knots, dtype=float)
    P = np.array(original.poles, dtype=float)
    out = LocalRemoval(original)
    seed = None
    if rm.fitter is not None and BATCHES:
        t, P, seed = _global_batches(rm, t, P, limit, budget, out, lambda msg: budget.report(
            start_count + len(out.removed), None, f"knots removed ({progress_label}, {msg})"))
    refits_left = GLOBAL_REFITS if rm.fitter is not None else 0
    vals = err = np.zeros(0)
    blocks = None
    dirty_all = True
    E_lo = E_hi = np.zeros(0)
    if seed is not None:  # the batches' last evaluation is of this very curve: nothing to redo
        vals, err, blocks = seed
        dirty_all = False
    while True:
        if budget.expired():
            out.stopped = True
            break
        J = _distinct_last(t, p)
        n = P.shape[0]
        if J.size == 0 or n <= 2 * (end_order + 1):
            break
        lo, hi, lo_r, hi_r, used0, used1 = rm._ranges(t, n, J)
        new_vals = t[J]
        if dirty_all or blocks is None:
            redo = np.ones(J.size, dtype=bool)
            e_new = np.full(J.size, np.inf)
            b_new = None
        else:
            dep_lo = t[used0]
            dep_hi = t[np.minimum(used1 + p + 1, t.size - 1)]
            k = np.searchsorted(vals, new_vals)
            e_new = err[k]
            # far over the limit: not worth a new evaluation until the next global refit
            redo = _touched(dep_lo, dep_hi, E_lo, E_hi) & ~(e_new > HOPELESS * limit)
            b_new = blocks[k]
        idx = np.nonzero(redo)[0]
        e_red, b_red = rm.evaluate(t, P, J[idx])
        if b_new is None or b_new.shape[1] < b_red.shape[1]:
            w = max(b_red.shape[1], 0 if b_new is None else b_new.shape[1])
            tmp = np.zeros((J.size, w, P.shape[1]))
            if b_new is not None:
                tmp[:, : b_new.shape[1]] = b_new
            b_new = tmp
        e_new[idx] = e_red
        b_new[idx, : b_red.shape[1]] = b_red
        vals, err, blocks = new_vals, e_new, b_new
        out.rounds += 1
        picks = _select(err, used0, used1, lo_r, np.minimum(hi_r + 1, n - 1), limit, n)
        if not picks:
            if refits_left <= 0:
                break
            refits_left -= 1
            try:
                g = rm.fitter.fit(t)
            except CurveError:
                g = None
            out.global_refits += 1
            if g is None or not np.all(np.isfinite(g.poles)) or rm.deviation(g) > limit:
                break
            if np.array_equal(g.poles, P):
                break
            P = np.array(g.poles, dtype=float)
            out.curve = BSplineCurve.construct_fast(p, t, P)
            dirty_all = True
            continue
        if LOOSE:  # denser: changed poles apart only, the result measured again
            loose = _select(err, lo_r, np.minimum(hi_r + 1, n - 1), lo_r, np.minimum(hi_r + 1, n - 1), limit, n)
            if len(loose) > len(picks):
                applied = _apply(rm, t, P, J, lo_r, hi_r, blocks, loose, limit)
                if applied is not None:
                    picks = applied[0]
        pk = np.array(sorted(picks, key=lambda c: J[c]))
        t_old = t
        t, P = _apply(rm, t, P, J, lo_r, hi_r, blocks, list(pk), None)[1:]
        E_lo = t_old[lo_r[pk]]
        E_hi = t_old[np.minimum(hi_r[pk] + p + 2, t_old.size - 1)]
        removed_vals = t_old[J[pk]]
        dirty_all = False
        cur = BSplineCurve.construct_fast(p, t, P)
        out.curve = cur
        npoles = P.shape[0]
        out.removed.extend((float(u), float(err[c]), npoles) for u, c in zip(removed_vals, pk))
        out.history.append((cur, len(out.removed)))
        refits_left = GLOBAL_REFITS if rm.fitter is not None else 0
        budget.report(start_count + len(out.removed), None,
                      f"knots removed ({progress_label}, round {out.rounds}, {npoles} poles)")
    out.evaluations = rm.evaluations
    return out


@dataclass(frozen=True)
class Measured:
    """Certified upper bounds of the two-sided (``hausdorff``) and parametric deviation."""

    hausdorff: float
    parametric: float


def measure(original: BSplineCurve, curve: BSplineCurve) -> Measured:
    """Certified upper bounds of the distance between ``original`` and ``curve``.

    :func:`~sketchwb_core.distance_certified.hausdorff_bound` (Bezier hulls,
    an upper bound whatever its accuracy) to :data:`MEASURE_RTOL`, capped by
    :func:`~sketchwb_core.distance_certified.parametric_bound` (the distance
    at equal parameters bounds the two-sided one).
    """
    par = parametric_bound(original, curve, MEASURE_RTOL).value
    hb = hausdorff_bound(original, curve, MEASURE_RTOL).value
    return Measured(min(hb, par), par)


def certified_state(original: BSplineCurve, res: LocalRemoval, tol: float):
    """The last state of ``res`` whose certified two-sided deviation is within ``tol``.

    Returns ``(curve, removals, measured)`` with the :func:`measure` of that
    curve, bisecting over the round history when the final state fails;
    ``(original, 0, its own measure)`` when none passes.
    """
    states = [(original, 0)] + list(res.history)
    if res.history and res.history[-1][0] is not res.curve:
        states.append((res.curve, len(res.removed)))
    elif not res.history and res.curve is not original:
        states.append((res.curve, 0))
    memo: dict[int, object] = {}

    def cert(i):
        if i not in memo:
            memo[i] = measure(original, states[i][0])
        return memo[i]

    hi = len(states) - 1
    if cert(hi).hausdorff <= tol:
        return states[hi][0], states[hi][1], cert(hi)
    lo = 0  # the original itself: deviation 0
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if cert(mid).hausdorff <= tol:
            lo = mid
        else:
            hi = mid
    return states[lo][0], states[lo][1], cert(lo)
