"""The L1 distance between a function and a continuous linear spline (thesis 2.2).

* :func:`quarter_lines` - on every piece the line through ``f`` at the
  quarter points (2.2.3), the L1-best line for convex or concave ``f``;
* :func:`l1_error` - :math:`\\int_a^b |f - s|`, split at the crossings of ``f``
  and ``s`` (found on samples, refined by Illinois false position) and
  integrated by adaptive Gauss-Legendre quadrature;
* :func:`best_values` - the L1-best continuous linear spline on *fixed* knots
  (a convex problem in the values), by Newton's method with the exact
  gradient and Hessian.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.linalg import solve_banded

from .bspline import CurveError
from .budget import TimeBudget
from .real_function import Function

__all__ = [
    "QuarterLines",
    "quarter_lines",
    "l1_error",
    "best_values",
    "lines_error",
    "adaptive_abs_integral",
    "CROSSING_SAMPLES",
    "REL_TOL",
    "BLOCK",
]

Func = Callable[[np.ndarray], np.ndarray]

#: Samples per piece when looking for the crossings of ``f`` and a line.
CROSSING_SAMPLES = 33
_GL_NODES, _GL_WEIGHTS = leggauss(16)
#: Relative accuracy asked of each part of an integral, and the most parts refined at once.
REL_TOL = 1e-13
MAX_INTERVALS = 20000
#: Pieces handled at once by the integrals and the crossing search (their
#: memory stays bounded, whatever the number of knots).
BLOCK = 4096


# ------------------------------------------------------------- quarter lines
@dataclass(frozen=True)
class QuarterLines:
    """The best lines :math:`l_i` of the pieces (thesis 2.2.3), as arrays over pieces."""

    beta1: np.ndarray
    beta2: np.ndarray
    f1: np.ndarray
    f2: np.ndarray
    slope: np.ndarray  # m_i
    left: np.ndarray  # l_i(u_(i-1))
    right: np.ndarray  # l_i(u_i)

    @property
    def jumps(self) -> np.ndarray:
        """:math:`\\Phi_i = l_i(u_i) - l_{i+1}(u_i)` at the interior knots (2.2.4)."""
        return self.right[:-1] - self.left[1:]

    def joined_values(self) -> np.ndarray:
        """Values at the knots: ``l_1(a)``, the means of the two lines inside, ``l_n(b)``."""
        mid = 0.5 * (self.right[:-1] + self.left[1:])
        return np.concatenate([self.left[:1], mid, self.right[-1:]], axis=0)


def quarter_lines(f: Func, knots: np.ndarray) -> QuarterLines:
    """Lines through ``f`` at the quarter points of every piece (2.2.3).

    ``f`` may return vectors (shape ``(..., d)``) for curves.
    """
    u = np.asarray(knots, dtype=float)
    lo, hi = u[:-1], u[1:]
    b1, b2 = (3 * lo + hi) / 4, (lo + 3 * hi) / 4
    both = np.asarray(f(np.concatenate([b1, b2])), dtype=float)
    n = lo.size
    f1, f2 = both[:n], both[n:]
    h = (hi - lo).reshape((-1,) + (1,) * (f1.ndim - 1))
    return QuarterLines(b1, b2, f1, f2, 2 * (f2 - f1) / h, (3 * f1 - f2) / 2, (3 * f2 - f1) / 2)


# ------------------------------------------------------------- the L1 error
def adaptive_abs_integral(
    g: Callable[[np.ndarray, np.ndarray], np.ndarray],
    lo: np.ndarray,
    hi: np.ndarray,
    tol_density: float,
    max_rounds: int = 40,
) -> np.ndarray:
    """``int_lo^hi |g(x, k)| dx`` for many intervals ``k`` at once.

    Adaptive Gauss-Legendre (16 nodes): an interval is accepted when the
    whole-interval rule and the rule on its two halves agree to
    ``tol_density * length`` or to :data:`REL_TOL` relatively; otherwise it is
    halved.  One vectorised call of ``g`` per round, for :data:`BLOCK`
    intervals at a time.
    """
    if lo.size > BLOCK:
        parts = []
        for s0 in range(0, lo.size, BLOCK):
            s1 = min(s0 + BLOCK, lo.size)
            parts.append(adaptive_abs_integral(lambda x, k, s0=s0: g(x, k + s0), lo[s0:s1], hi[s0:s1],
                                               tol_density, max_rounds))
        return np.concatenate(parts)
    out = np.zeros(lo.size)
    idx = np.arange(lo.size)
    L, H = lo.astype(float), hi.astype(float)
    keep = H > L
    idx, L, H = idx[keep], L[keep], H[keep]
    for rnd in range(max_rounds):
        if idx.size == 0:
            break
        M = 0.5 * (L + H)
        # nodes of [L, H], [L, M], [M, H]
        parts = [(L, H), (L, M), (M, H)]
        xs = np.concatenate([((a + b) / 2)[:, None] + ((b - a) / 2)[:, None] * _GL_NODES for a, b in parts])
        ks = np.concatenate([idx] * 3)
        vals = np.abs(g(xs.ravel(), np.repeat(ks, _GL_NODES.size))).reshape(xs.shape)
        w = np.concatenate([((b - a) / 2)[:, None] * _GL_WEIGHTS for a, b in parts])
        I = np.sum(vals * w, axis=1)
        m = idx.size
        whole, halves = I[:m], I[m : 2 * m] + I[2 * m :]
        ok = np.abs(whole - halves) <= tol_density * (H - L) + REL_TOL * np.abs(halves) + 1e-300
        if rnd == max_rounds - 1 or idx.size > MAX_INTERVALS:
            ok[:] = True  # give up refining (noise-limited); the estimate stands
        np.add.at(out, idx[ok], halves[ok])
        bad = ~ok
        idx = np.concatenate([idx[bad], idx[bad]])
        L, H = np.concatenate([L[bad], M[bad]]), np.concatenate([M[bad], H[bad]])
    return out


def _bracketed_roots(
    g: Callable[[np.ndarray, np.ndarray], np.ndarray],
    a: np.ndarray,
    b: np.ndarray,
    ga: np.ndarray,
    gb: np.ndarray,
) -> np.ndarray:
    """Roots of ``g`` in many brackets ``[a_j, b_j]`` (``g`` changes sign) at once.

    ``g(x, j)`` evaluates the function of bracket ``j`` at ``x`` (arrays).
    Illinois false position (superlinear; a bisection step whenever the secant
    point is not inside the bracket), one vectorised call per step on the
    brackets not yet converged: to the last bits of the abscissa, or until the
    iterates stall.
    """
    a, b, ga, gb = (np.array(z, dtype=float) for z in (a, b, ga, gb))
    x = 0.5 * (a + b)
    side = np.zeros(a.size)
    act = np.arange(a.size)
    eps = np.finfo(float).eps
    for _ in range(200):
        if act.size == 0:
            break
        A, B, GA, GB = a[act], b[act], ga[act], gb[act]
        with np.errstate(all="ignore"):
            xs = (A * GB - B * GA) / (GB - GA)
        ok = np.isfinite(xs) & (xs > A) & (xs < B)
        X = np.where(ok, xs, 0.5 * (A + B))
        GX = g(X, act)
        zero = GX == 0
        right = np.sign(GX) == np.sign(GA)  # the root is in [X, B]
        S = side[act]
        GB = np.where(right & (S == 1), 0.5 * GB, GB)  # Illinois: the same end kept twice
        GA = np.where(~right & (S == -1), 0.5 * GA, GA)
        A, GA = np.where(right | zero, X, A), np.where(right | zero, GX, GA)
        B, GB = np.where(~right | zero, X, B), np.where(~right | zero, GX, GB)
        stall = np.abs(X - x[act]) <= 4 * eps * np.abs(X) + 1e-300
        a[act], b[act], ga[act], gb[act], x[act] = A, B, GA, GB, X
        side[act] = np.where(right, 1, -1)
        done = zero | stall | (B - A <= 4 * eps * np.maximum(np.abs(A), np.abs(B)) + 1e-300)
        act = act[~done]
    return x


def _crossings(
    g: Callable[[np.ndarray, np.ndarray], np.ndarray], lo: np.ndarray, hi: np.ndarray, samples: int
) -> list[list[float]]:
    """Points where ``g(., k)`` changes sign inside ``(lo_k, hi_k)``, for every ``k``.

    Sign changes between ``samples`` equally spaced points per piece are
    refined by :func:`_bracketed_roots`; :data:`BLOCK` pieces at a time.
    """
    if lo.size > BLOCK:
        out_all: list[list[float]] = []
        for s0 in range(0, lo.size, BLOCK):
            s1 = min(s0 + BLOCK, lo.size)
            out_all += _crossings(lambda x, k, s0=s0: g(x, k + s0), lo[s0:s1], hi[s0:s1], samples)
        return out_all
    n = lo.size
    s = np.linspace(0.0, 1.0, samples)
    x = lo[:, None] + (hi - lo)[:, None] * s
    v = g(x.ravel(), np.repeat(np.arange(n), samples)).reshape(n, samples)
    out: list[list[float]] = [[] for _ in range(n)]
    sv = np.sign(v)
    ks, js = np.nonzero(sv[:, :-1] * sv[:, 1:] < 0)
    if ks.size:
        roots = _bracketed_roots(lambda t, j: g(t, ks[j]), x[ks, js], x[ks, js + 1], v[ks, js], v[ks, js + 1])
        for k, r in zip(ks, roots):
            out[k].append(float(r))
    for k, j in zip(*np.nonzero(sv[:, 1:-1] == 0)):
        out[k].append(float(x[k, j + 1]))
    return [sorted(c) for c in out]


def _piecewise_abs_error(
    f: Func,
    lo: np.ndarray,
    hi: np.ndarray,
    y0: np.ndarray,
    slope: np.ndarray,
    scale: float,
    known: Optional[np.ndarray] = None,
) -> np.ndarray:
    """Per piece ``k``: :math:`\\int_{lo_k}^{hi_k} |f(x) - y0_k - m_k (x - lo_k)| dx`.

    The pieces are split at the crossings (``known``: an array ``(k, c)`` of
    crossing points, or found by sampling and Brent's method), then each part
    is integrated adaptively.
    """

    def g(x: np.ndarray, k: np.ndarray) -> np.ndarray:
        return f(x) - (y0[k] + slope[k] * (x - lo[k]))

    if known is None:
        cross = _crossings(g, lo, hi, CROSSING_SAMPLES)
    else:
        cross = [[c for c in row if lo[k] < c < hi[k]] for k, row in enumerate(np.asarray(known))]
    a_list, b_list, k_list = [], [], []
    for k in range(lo.size):
        pts = [lo[k], *cross[k], hi[k]]
        a_list += pts[:-1]
        b_list += pts[1:]
        k_list += [k] * (len(pts) - 1)
    ka = np.asarray(k_list)
    parts = adaptive_abs_integral(
        lambda x, j: g(x, ka[j]), np.asarray(a_list), np.asarray(b_list), 1e-14 * scale
    )
    out = np.zeros(lo.size)
    np.add.at(out, ka, parts)
    return out


def l1_error(f: Func, knots: Any, values: Any, a: Optional[float] = None, b: Optional[float] = None) -> float:
    """:math:`\\int_a^b |f(x) - s(x)| dx` for the continuous linear spline ``s``.

    Parameters
    ----------
    f : callable or Function
        The function.
    knots : array_like, shape (n + 1,)
        All knots, ends included.
    values : array_like, shape (n + 1,)
        Values of ``s`` at the knots.

    Notes
    -----
    Each piece is split at the sign changes of ``f - s`` (found on 33 samples
    per piece and refined by Brent's method); each part is integrated with
    adaptive Gauss-Legendre quadrature to about ``1e-14 * max|f|`` per unit
    length.
    """
    u = np.asarray(knots, dtype=float)
    v = np.asarray(values, dtype=float)
    if v.shape != u.shape:
        raise CurveError(f"need one value per knot: {u.size} knots, values of shape {v.shape}")
    F = f if isinstance(f, Function) else Function(f, u[0] if a is None else a, u[-1] if b is None else b)
    lo, hi = u[:-1], u[1:]
    m = np.diff(v) / np.diff(u)
    total = float(np.sum(_piecewise_abs_error(F, lo, hi, v[:-1], m, F.scale)))
    if not np.isfinite(total):
        raise CurveError(f"the L1 distance between {F.name} and the spline is not finite ({total})")
    return total


def lines_error(F: Function, u: np.ndarray, lines: QuarterLines, convex: bool) -> float:
    """``E(u)``: the error of the piecewise best lines (discontinuous at the knots)."""
    known = np.column_stack([lines.beta1, lines.beta2]) if convex else None
    return float(
        np.sum(_piecewise_abs_error(F, u[:-1], u[1:], lines.left, lines.slope, F.scale, known))
    )


# --------------------------------------------------------- best values (fixed knots)
def best_values(
    f: Func | Function,
    knots: Any,
    start: Optional[np.ndarray] = None,
    gtol: float = 1e-13,
    max_iter: int = 60,
    budget: Optional[TimeBudget] = None,
) -> tuple[np.ndarray, float]:
    """The L1-best continuous linear spline on *fixed* knots: its values and error.

    Minimises the convex function :math:`F(v) = \\int_a^b |f - s_v|` over the
    values ``v`` at the knots by a damped Newton method with exact
    derivatives: with the crossings ``r`` of ``f`` and ``s_v`` and the hat
    functions :math:`B_j`,

    .. math::

        \\partial_j F = -\\int_a^b \\operatorname{sign}(f - s_v) B_j, \\qquad
        \\partial_j \\partial_k F = \\sum_r \\frac{2 B_j(r) B_k(r)}{|f'(r) - s_v'(r)|}

    (moving ``v_k`` shifts each crossing by :math:`B_k(r) / (f' - s')(r)` and
    the sign jumps by 2 there).  The Hessian is tridiagonal.  A step is kept
    only if ``F`` decreases; otherwise it is damped (Levenberg).  With a
    ``budget`` (:class:`sketchwb_core.budget.TimeBudget`) no step starts
    after its deadline: every step lowers ``F``, so the values so far are the
    best ones found.

    Returns
    -------
    values : ndarray, shape (n + 1,)
    error : float
        :math:`F` at the values.
    """
    u = np.asarray(knots, dtype=float)
    F = f if isinstance(f, Function) else Function(f, u[0], u[-1])
    n = u.size - 1
    h = np.diff(u)
    v = quarter_lines(F, u).joined_values() if start is None else np.array(start, dtype=float)

    def err(vv: np.ndarray) -> float:
        return float(np.sum(_piecewise_abs_error(F, u[:-1], u[1:], vv[:-1], np.diff(vv) / h, F.scale)))

    def grad_hess(vv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = np.diff(vv) / h

        def g(x: np.ndarray, k: np.ndarray) -> np.ndarray:
            return F(x) - (vv[k] + m[k] * (x - u[k]))

        cross = _crossings(g, u[:-1], u[1:], CROSSING_SAMPLES)
        grad = np.zeros(n + 1)
        ab = np.zeros((3, n + 1))  # banded Hessian: ab[0, 1:] super, ab[1] diag, ab[2, :-1] sub
        for k in range(n):
            lo, hi = u[k], u[k + 1]
            pts = np.array([lo, *cross[k], hi])
            mids = 0.5 * (pts[:-1] + pts[1:])
            sg = np.sign(g(mids, np.full(mids.size, k)))
            p, q = pts[:-1], pts[1:]
            int_left = ((hi - p) ** 2 - (hi - q) ** 2) / (2 * h[k])  # int of B_k (falls to 0 at hi)
            int_right = ((q - lo) ** 2 - (p - lo) ** 2) / (2 * h[k])  # int of B_(k+1)
            grad[k] -= np.sum(sg * int_left)
            grad[k + 1] -= np.sum(sg * int_right)
            r = np.asarray(cross[k])
            if r.size:
                denom = np.abs(F.d1(r) - m[k])
                w = 2.0 / np.maximum(denom, 1e-300)
                bl, br = (hi - r) / h[k], (r - lo) / h[k]
                ab[1, k] += np.sum(w * bl * bl)
                ab[1, k + 1] += np.sum(w * br * br)
                off = np.sum(w * bl * br)
                ab[0, k + 1] += off
                ab[2, k] += off
        return grad, ab

    e = err(v)
    radius = F.scale  # trust radius for the largest value change
    scale_g = float(u[-1] - u[0])
    for _ in range(max_iter):
        if budget is not None and budget.expired():
            break
        grad, ab = grad_hess(v)
        if np.max(np.abs(grad)) <= gtol * scale_g:
            break
        dmax = float(np.max(ab[1])) if np.max(ab[1]) > 0 else 1.0
        # A hat function seeing no crossing has no curvature: regularise
        # slightly and let the trust radius bound the step instead.
        A = ab.copy()
        A[1] += 1e-10 * dmax
        try:
            step = solve_banded((1, 1), A, -grad)
        except (np.linalg.LinAlgError, ValueError):
            step = -grad
        if not np.all(np.isfinite(step)):
            step = -grad
        improved = False
        for _try in range(40):
            big = float(np.max(np.abs(step)))
            trial = step if big <= radius else step * (radius / big)
            vn = v + trial
            en = err(vn)
            if en < e:
                v, e = vn, en
                improved = True
                if big > radius:
                    radius *= 2.0
                break
            radius = min(radius, big) / 4.0
            if radius <= 1e-15 * F.scale or (budget is not None and budget.expired()):
                break
        if not improved:
            break
    return v, e
