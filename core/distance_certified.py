"""The true maximum deviation between two curves.

Two measures, both after mapping the second curve's parameter range affinely
onto the first's:

* the *parametric* deviation :math:`\\max_u \\lVert a(u) - b(u)\\rVert`;
* the two-sided *geometric* (Hausdorff) distance
  :math:`\\max\\big(\\sup_u d(a(u), b),\\ \\sup_v d(b(v), a)\\big)`, with
  :math:`d(x, c) = \\min_v \\lVert x - c(v)\\rVert`.

The Hausdorff distance never exceeds the parametric deviation (take
:math:`v = u` in the minimum), so the parametric value is also an upper bound
of the geometric one.  :mod:`sketchwb_core.distance_estimate` has a cheaper, purely sampled
version of both (a lower estimate); this module refines it.

Parametric deviation: a certified upper bound
---------------------------------------------
For non-rational curves of degree at most :math:`P` the error
:math:`e = a - b` is a polynomial of degree :math:`P` on every span of the
merged break points, so :math:`e^{(P)}` is constant there.  On a sub-interval
of length :math:`h` with end values known, every derivative is bounded from
the next one, :math:`E_d \\le \\max(|e^{(d)}(lo)|, |e^{(d)}(hi)|) + E_{d+1} h/2`,
starting from the exact :math:`E_P`.  For :math:`g = |e|^2`,
:math:`|g''| \\le M = 2 (E_1^2 + E_0 E_2)`, and an interior maximum of
:math:`g` lies within :math:`h/2` of a sample where :math:`g' = 0`, so

.. math::

    \\max_{[lo, hi]} g \\le \\max(g(lo), g(hi)) + M h^2 / 8 .

Intervals whose bound exceeds the best sampled value by more than the
requested accuracy are split in four until none does: the returned ``value``
is a *certified upper bound* (up to rounding), and ``lower`` (a value the
error actually attains) is within ``rtol`` of it.  For rational curves the
same scheme runs with :math:`M` estimated from second differences of the
samples (doubled); the result is then an estimate, not a certificate.

Hausdorff distance: dense sampling, then local optimisation
-----------------------------------------------------------
For :math:`f(u) = d(a(u), b)`:

1. :math:`a` is sampled on every span of the merged break points
   (:data:`SAMPLES_PER_SPAN`, at least ``4 (p + 1)``); each sample is
   projected onto :math:`b` by Newton's method on
   :math:`(b(v) - x) \\cdot b'(v) = 0` (The NURBS Book 6.1), started from the
   same parameter and from the two nearest of dense samples of :math:`b`
   (at least :data:`MIN_DENSE`, in a k-d tree).  Every distance so found is
   the length of a segment between the two curves, so it is never *below*
   the true :math:`f(u)`; it equals it once a seed lies in the basin of the
   nearest foot point, which the dense seeds make sure of.
2. A peak of :math:`f` between two samples exceeds the sampled values by at
   most :math:`|f''| h^2 / 8`; the second difference
   :math:`|\\Delta^2 f_k| \\approx |f''| h^2` estimates it.  Every sampled
   local maximum whose value plus :math:`|\\Delta^2 f_k| / 4` (twice the
   estimate) reaches the largest sample is refined on
   :math:`[u_{k-1}, u_{k+1}]`, vectorised over all candidates: where
   :math:`g = (a(u) - b(v)) \\cdot a'(u)` (which is :math:`f f'`, the foot
   point being stationary) changes sign from + to -, by the Illinois
   (regula falsi) method on :math:`g` until :math:`|g| \\le 10^{-9} f |a'|`;
   elsewhere (a kink of :math:`f`, where the nearest foot point jumps, or a
   maximum at an end) by golden-section search on :math:`f`
   (:data:`GOLDEN_ITERATIONS` steps shrink the bracket by
   :math:`0.618^{40} \\approx 4 \\cdot 10^{-9}`).
3. The result is the largest value found, plus the curvature margin of the
   unfinished brackets (:math:`|f''| w^2 / 8`, negligible), and at most the
   certified parametric bound.

Hence the reported distance is not below the true one within the accuracy
of step 2's peak test (tests: never below dense brute force, and within
1e-7 of it): a peak can only be missed if :math:`f` has, between two
samples, a local maximum narrower than the sample spacing (a feature far
smaller than a knot span divided by :data:`SAMPLES_PER_SPAN`); even then the
value stays at most the certified parametric bound.

Hausdorff distance: certified by Bezier hulls
---------------------------------------------
:func:`hausdorff_bound` bounds both one-sided distances from above.  For any
map :math:`\\varphi` from :math:`a`'s parameter to :math:`b`'s,
:math:`d(a(u), b) \\le \\lVert a(u) - b(\\varphi(u)) \\rVert`.  On an interval
inside one span of :math:`a`, take :math:`\\varphi` linear between the foot
points of the interval's ends; where it maps into one span of :math:`b`,
:math:`e(u) = a(u) - b(\\varphi(u))` is a polynomial of degree
:math:`m = \\max(p, q)`, its Bezier coefficients (from its values at
:math:`m + 1` Chebyshev-Lobatto points) span a convex hull containing it, and
the largest coefficient norm bounds :math:`\\lVert e \\rVert` there.  For
rational curves the same holds for the numerator
:math:`A\\, w_b(\\varphi) - B(\\varphi)\\, w_a` (degree :math:`p + q`) divided
by the smallest Bezier coefficient of the positive denominator
:math:`w_a\\, w_b(\\varphi)`.  An interval whose map crosses knots of
:math:`b` is cut at the feet on :math:`a` of those knots' points; where the
foot point jumps (the curve comes back close to itself, a closed curve's
seam), each half is held at its end's foot instead (a constant map).
Intervals whose bound exceeds the best distance found are halved, their
middles projected, until every bound is within ``rtol`` of it: the cost is
linear in the spans, plus a few halvings near the maximum.  The map need not
be the true foot-point map (any map gives an upper bound), so the bound holds
whatever the projections find; they only decide how fast it closes in.

Magnitudes
----------
Curves whose poles reach beyond ``2**±200`` (coordinates near ``1e300`` or
``1e-300``, whose squares overflow or underflow) are measured after dividing
both by a power of two, which is exact; the distances are multiplied back.

References
----------
The NURBS Book (Piegl & Tiller, 1997), 6.1 (point inversion by Newton's
method).  L. Chieppa, thesis (2009), 2.6 and table 3.6 ("infinity-norm of the
distance between the two curves").
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np
from scipy.spatial import cKDTree

from .bspline import BSplineCurve, CurveError, extreme_scale

__all__ = [
    "DistanceResult",
    "CertifiedDeviation",
    "parametric_bound",
    "refined_one_sided_distance",
    "refined_hausdorff_distance",
    "hausdorff_bound",
    "certified_deviation",
    "project_points",
    "local_distances",
    "PiecewisePolynomial",
    "SAMPLES_PER_SPAN",
]

#: Samples per span of the merged break points (at least this, and ``4 (p + 1)``).
SAMPLES_PER_SPAN = 24
#: Golden-section steps of the refinement of the Hausdorff distance.
GOLDEN_ITERATIONS = 40
#: Illinois (regula falsi) steps of the refinement at a smooth maximum.
ILLINOIS_ITERATIONS = 30
#: At most this many sampled maxima are refined (the largest).
MAX_CANDIDATES = 64
#: Fewest dense samples of a curve used to seed its projections.
MIN_DENSE = 2048
#: Newton steps of a foot-point projection.
NEWTON_ITERATIONS = 8
#: Relative accuracy of the certified parametric bound.
PARAMETRIC_RTOL = 1e-6
#: :func:`hausdorff_bound`: relative accuracy, halvings, open intervals at most, and the
#: absolute floor (times the largest pole coordinate) below which distances are rounding.
HULL_RTOL = 1e-6
#: :func:`certified_deviation`'s accuracy of the two-sided distance.
CERTIFIED_RTOL = 1e-9
HULL_ROUNDS = 48
HULL_MAX_INTERVALS = 1 << 16
HULL_ATOL = 1e-11
#: A linear map steeper than this (dst parameter per src parameter) is also bounded with
#: each half held at its end's foot point: the nearest point runs fast or jumps there.
HULL_JUMP_SLOPE = 8.0
#: Dense samples a span (at least :data:`MIN_DENSE` in all) seeding :func:`hausdorff_bound`'s projections.
HULL_SEEDS_PER_SPAN = 4
_INV_PHI = (np.sqrt(5.0) - 1.0) / 2.0


@dataclass(frozen=True)
class DistanceResult:
    """A maximum distance between two curves.

    Attributes
    ----------
    value : float
        The reported distance: an upper estimate of the true value (see the
        module documentation for how far it can be trusted).
    lower : float
        The largest distance actually found between points of the curves.
    at : float
        Parameter on the first curve where ``lower`` was found (for the
        one-sided distance from the second curve, a parameter on the second).
    side : str
        ``"parametric"``, ``"a->b"`` or ``"b->a"``: where the maximum lies.
    """

    value: float
    lower: float
    at: float
    side: str


@dataclass(frozen=True)
class CertifiedDeviation:
    """Parametric and geometric deviation of two curves (:func:`certified_deviation`)."""

    parametric: DistanceResult
    hausdorff: DistanceResult

    @property
    def value(self) -> float:
        """The two-sided geometric distance (an upper estimate)."""
        return self.hausdorff.value


def _aligned(b: BSplineCurve, a: BSplineCurve) -> BSplineCurve:
    if b.domain == a.domain:
        return b
    return b.reparametrized(*a.domain)


def _check(a: BSplineCurve, b: BSplineCurve) -> None:
    if not isinstance(a, BSplineCurve) or not isinstance(b, BSplineCurve):
        raise CurveError("distances are measured between two BSplineCurve objects")
    if a.dim != b.dim:
        raise CurveError(f"the curves live in different dimensions ({a.dim} and {b.dim})")


def _times(r: DistanceResult, s: float) -> DistanceResult:
    """``r`` with its distances multiplied by ``s``."""
    return DistanceResult(r.value * s, r.lower * s, r.at, r.side)


def _merged_breaks(a: BSplineCurve, b: BSplineCurve) -> np.ndarray:
    return np.unique(np.concatenate([a.knots, b.knots]))


def _samples(breaks: np.ndarray, per_span: int) -> np.ndarray:
    lo, hi = breaks[:-1, None], breaks[1:, None]
    s = np.linspace(0.0, 1.0, per_span + 1)[None, :-1]
    return np.concatenate([(lo + (hi - lo) * s).ravel(), breaks[-1:]])


def _per_span(*curves: BSplineCurve) -> int:
    return max(SAMPLES_PER_SPAN, 4 * (max(c.degree for c in curves) + 1))


class PiecewisePolynomial:
    """A non-rational curve as Taylor polynomials about the midpoints of the spans
    of ``breaks`` (a refinement of its own break points): exact, and evaluated
    with a few vectorised Horner steps instead of one scipy call per derivative.

    Calling it, ``ev(u, nu=0)``, gives the ``nu``-th derivative at ``u``;
    :meth:`eval012` gives the value and the first two derivatives at once (the
    ``evaluator`` of :func:`local_distances`).  The difference of two of them
    on the same breaks is the exact piecewise polynomial of the error.
    """

    def __init__(self, curve: BSplineCurve | None, breaks: np.ndarray | None = None, coef=None):
        if coef is not None:
            self.x, self.mid, self.C = coef
            return
        x = np.unique(curve.knots) if breaks is None else np.asarray(breaks, dtype=float)
        mid = 0.5 * (x[:-1] + x[1:])
        p = curve.degree
        spl = curve._spline(False)
        fact = 1.0
        C = []
        for j in range(p + 1):
            C.append(spl(mid, j) / fact)
            fact *= j + 1
        self.x, self.mid, self.C = x, mid, np.stack(C)  # (p + 1, spans, dim)

    @property
    def degree(self) -> int:
        return self.C.shape[0] - 1

    def __sub__(self, other: "PiecewisePolynomial") -> "PiecewisePolynomial":
        p = max(self.degree, other.degree)
        A = np.zeros((p + 1,) + self.C.shape[1:])
        B = np.zeros_like(A)
        A[: self.degree + 1] = self.C
        B[: other.degree + 1] = other.C
        return PiecewisePolynomial(None, coef=(self.x, self.mid, A - B))

    def span(self, u: np.ndarray) -> np.ndarray:
        k = np.searchsorted(self.x, u, side="right") - 1
        return np.minimum(np.maximum(k, 0), self.mid.size - 1)  # (np.clip is slow on small arrays)

    def __call__(self, u: np.ndarray, nu: int = 0, span: np.ndarray | None = None) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        k = self.span(u) if span is None else span
        s = (u - self.mid[k])[:, None]
        p = self.degree
        if nu > p:
            return np.zeros((u.size, self.C.shape[2]))
        # coefficients of the nu-th derivative: c_j (j)_nu, j >= nu
        Ck = self.C[:, k]
        if nu == 0:
            out = Ck[p]
            for j in range(p - 1, -1, -1):
                out = out * s + Ck[j]
            return out
        out = Ck[p] * _falling(p, nu)
        for j in range(p - 1, nu - 1, -1):
            out = out * s + Ck[j] * _falling(j, nu)
        return out

    def eval012(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Value, first and second derivative at ``u`` in one Horner sweep."""
        k = self.span(u)
        s = (u - self.mid[k])[:, None]
        p = self.degree
        Ck = self.C[:, k]
        v = Ck[p]
        if p == 0:
            return v, np.zeros_like(v), np.zeros_like(v)
        d1 = v
        v = v * s + Ck[p - 1]
        d2 = np.zeros_like(v)
        for j in range(p - 2, -1, -1):
            d2 = d2 * s + d1
            d1 = d1 * s + v
            v = v * s + Ck[j]
        return v, d1, 2.0 * d2


def _falling(j: int, nu: int) -> float:
    out = 1.0
    for i in range(nu):
        out *= j - i
    return out


class _Rational:
    """Same interface as :class:`PiecewisePolynomial` for rational curves (slower, through the curve)."""

    def __init__(self, curve: BSplineCurve):
        self.curve = curve

    def __call__(self, u, nu=0, span=None):
        return self.curve(u, nu)

    def eval012(self, u):
        return self.curve(u), self.curve(u, 1), self.curve(u, 2)


def _evaluator(curve: BSplineCurve, breaks: np.ndarray | None = None):
    return _Rational(curve) if curve.is_rational else PiecewisePolynomial(curve, breaks)


# --------------------------------------------------------------- parametric
def parametric_bound(a: BSplineCurve, b: BSplineCurve, rtol: float = PARAMETRIC_RTOL) -> DistanceResult:
    """:math:`\\max_u \\lVert a(u) - b(u) \\rVert`, certified from above (see module doc).

    Parameters
    ----------
    a, b : BSplineCurve
        Curves of the same dimension; ``b``'s parameter range is mapped
        affinely onto ``a``'s.
    rtol : float
        Relative accuracy: the returned ``value`` is within ``rtol`` of a
        distance the curves attain (``lower``).

    Returns
    -------
    DistanceResult
        ``value`` an upper bound of the parametric deviation (certified for
        non-rational curves, up to rounding; an estimate for rational ones),
        ``lower`` the largest deviation found, ``at`` its parameter on ``a``.

    Raises
    ------
    CurveError
        For arguments that are not curves or of different dimensions.

    Notes
    -----
    The parametric deviation bounds the two-sided distance of thesis 2.6 and
    table 3.6 from above; the bound is the interval scheme of the module
    doc (*Parametric deviation*).

    Examples
    --------
    >>> a = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1, 0]])
    >>> b = BSplineCurve(1, [0, 0, 1, 1], [[0, 1], [1, 2]])
    >>> r = parametric_bound(a, b)
    >>> r.lower, r.at, bool(2.0 <= r.value <= 2.0 * (1 + 1e-6))
    (2.0, 1.0, True)
    """
    _check(a, b)
    sc = extreme_scale(a, b)
    if sc != 1.0:
        return _times(parametric_bound(a.scaled(1.0 / sc), b.scaled(1.0 / sc), rtol), sc)
    b = _aligned(b, a)
    breaks = _merged_breaks(a, b)
    exact = not (a.is_rational or b.is_rational)
    if exact:
        e = PiecewisePolynomial(a, breaks) - PiecewisePolynomial(b, breaks)
        err = e
    else:
        ea, eb = _Rational(a), _Rational(b)
        err = lambda x, nu=0, span=None: ea(x, nu) - eb(x, nu)  # noqa: E731
    per = _per_span(a, b)
    lo = _samples(breaks, per)[:-1]
    hi = np.concatenate([lo[1:], breaks[-1:]])
    span = np.repeat(np.arange(breaks.size - 1), per)
    best, at = 0.0, float(breaks[0])
    kept_up = 0.0  # largest bound of the intervals already settled
    up = np.zeros(1)
    for _ in range(16):
        e_lo = err(lo, 0, span)
        e_hi = err(hi, 0, span)
        glo = np.einsum("ij,ij->i", e_lo, e_lo)
        ghi = np.einsum("ij,ij->i", e_hi, e_hi)
        g = np.maximum(glo, ghi)
        k = int(np.argmax(g))
        if np.sqrt(g[k]) > best:
            best = float(np.sqrt(g[k]))
            at = float(lo[k] if glo[k] >= ghi[k] else hi[k])
        h = hi - lo
        if exact:
            M = _second_derivative_bound(e, lo, hi, span)
        else:
            # rational: g'' estimated from a second difference, taken four times over
            em = err(0.5 * (lo + hi))
            gm = np.einsum("ij,ij->i", em, em)
            M = 4.0 * np.abs(glo - 2.0 * gm + ghi) / np.maximum(0.25 * h * h, 1e-300)
        up = g + M * h * h / 8.0
        bad = up > (best * (1.0 + rtol)) ** 2
        if np.any(~bad):
            kept_up = max(kept_up, float(up[~bad].max()))
        if not np.any(bad):
            break
        q = np.array([0.0, 0.25, 0.5, 0.75])[None, :]
        l4 = lo[bad, None] + (hi[bad] - lo[bad])[:, None] * q
        h4 = np.concatenate([l4[:, 1:], hi[bad, None]], axis=1)
        lo, hi, span = l4.ravel(), h4.ravel(), np.repeat(span[bad], 4)
    else:
        kept_up = max(kept_up, float(up.max()))
    value = float(np.sqrt(max(kept_up, best * best)))
    return DistanceResult(value, best, at, "parametric")


def _second_derivative_bound(e: PiecewisePolynomial, lo, hi, span):
    """Bound of max |g''| for g = |e|^2 on each [lo, hi] inside one span (module doc)."""
    h = hi - lo
    P = e.degree
    bound = np.linalg.norm(e(lo, P, span), axis=1)  # e^(P) is constant on the span
    bounds = {P: bound}
    for d in range(P - 1, -1, -1):
        vlo = np.linalg.norm(e(lo, d, span), axis=1)
        vhi = np.linalg.norm(e(hi, d, span), axis=1)
        bounds[d] = np.maximum(vlo, vhi) + bounds[d + 1] * h / 2.0
    zero = np.zeros_like(bounds[0])
    E0, E1, E2 = bounds[0], bounds.get(1, zero), bounds.get(2, zero)
    return 2.0 * (E1 * E1 + E0 * E2)


# --------------------------------------------------------------- projection
def _foot_step(r: np.ndarray, d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    """The parameter step towards a foot point, for residuals ``r = c(v) - x`` and the curve's
    first and second derivatives there: Newton's on :math:`r \\cdot c' = 0` where the
    distance is locally convex, else a Gauss-Newton step (The NURBS Book 6.1)."""
    f = np.einsum("ij,ij->i", r, d1)
    gn = np.einsum("ij,ij->i", d1, d1)
    fp = gn + np.einsum("ij,ij->i", r, d2)
    return f / np.where(fp > 0, fp, np.maximum(gn, 1e-300))


def project_points(
    points: np.ndarray,
    curve: BSplineCurve,
    seeds: np.ndarray | None = None,
    per_span: int | None = None,
    nearest: int = 2,
) -> tuple[np.ndarray, np.ndarray]:
    """Foot points of ``points`` on ``curve``: parameters and distances.

    Newton's method on :math:`(c(v) - x) \\cdot c'(v) = 0` (The NURBS Book 6.1),
    started from each seed column of ``seeds`` (shape ``(m,)`` or ``(m, k)``)
    and from the two nearest of dense samples of the curve (``per_span`` a
    knot span); the smallest
    distance reached is kept.  Every returned distance is attained by a point
    of the curve, hence never below the true distance.
    """
    return _Projector(curve, per_span)(np.asarray(points, dtype=float), seeds, nearest)


class _Projector:
    """Dense samples of a curve in a k-d tree, for repeated projections."""

    def __init__(self, curve: BSplineCurve, per_span: int | None = None):
        self.curve = curve
        self.domain = curve.domain
        br = np.unique(curve.knots)
        per = int(per_span or _per_span(curve))
        # at least MIN_DENSE samples in all: the nearest one must lie in the
        # basin of the nearest foot point, also where the curve comes back close
        per = max(per, -(-MIN_DENSE // (br.size - 1)))
        V = _samples(br, per)
        self.ev = _evaluator(curve)
        self.V, self.Y = V, self.ev(V)
        self.tree = cKDTree(self.Y)

    def __call__(
        self, X: np.ndarray, seeds: np.ndarray | None = None, nearest: int = 2
    ) -> tuple[np.ndarray, np.ndarray]:
        c0, c1 = self.domain
        ev = self.ev
        m = X.shape[0]
        kq = min(nearest, self.V.size)
        _, idx = self.tree.query(X, k=kq)
        idx = np.asarray(idx).reshape(m, -1)
        best_v = self.V[idx[:, 0]].copy()
        best_d = np.linalg.norm(X - self.Y[idx[:, 0]], axis=1)
        cols = [self.V[idx[:, j]] for j in range(idx.shape[1])]
        if seeds is not None:
            S = np.asarray(seeds, dtype=float).reshape(m, -1)
            cols.extend(S[:, j] for j in range(S.shape[1]))
        k = len(cols)
        vv = np.minimum(np.maximum(np.column_stack(cols), c0), c1).ravel()
        Xr = np.repeat(X, k, axis=0)
        bd = np.full(vv.size, np.inf)
        bv = vv.copy()
        step_tol = 1e-14 * (c1 - c0)
        act = np.arange(vv.size)  # iterates still moving
        v_act, X_act = vv, Xr
        for it in range(NEWTON_ITERATIONS + 1):
            val, d1, d2 = ev.eval012(v_act)
            r = val - X_act
            dist = np.sqrt(np.einsum("ij,ij->i", r, r))
            # keep the latest iterate unless it is clearly worse: near the foot
            # point the distance is flat, and choosing by it would scatter the
            # parameter by sqrt(machine epsilon)
            better = dist <= bd[act] * (1.0 + 1e-12) + 1e-300
            bd[act[better]] = dist[better]
            bv[act[better]] = v_act[better]
            if it == NEWTON_ITERATIONS:
                break
            new = np.minimum(np.maximum(v_act - _foot_step(r, d1, d2), c0), c1)
            moving = np.abs(new - v_act) > step_tol
            # a converged iterate is evaluated once more at its last step
            last = ~moving
            if np.any(last):
                vl = new[last]
                rl = ev(vl) - X_act[last]
                dl = np.sqrt(np.einsum("ij,ij->i", rl, rl))
                ok = dl <= bd[act[last]] * (1.0 + 1e-12) + 1e-300
                idx = act[last][ok]
                bd[idx] = dl[ok]
                bv[idx] = vl[ok]
            act, v_act, X_act = act[moving], new[moving], X_act[moving]
            if act.size == 0:
                break
        bd = bd.reshape(m, k)
        bv = bv.reshape(m, k)
        j = np.argmin(bd, axis=1)
        rows = np.arange(m)
        take = bd[rows, j] < best_d
        return np.where(take, bv[rows, j], best_v), np.where(take, bd[rows, j], best_d)


def local_distances(points: np.ndarray, curve: BSplineCurve, seeds: np.ndarray, steps: int = 2,
                    evaluator=None) -> np.ndarray:
    """Distances from ``points`` to ``curve`` after ``steps`` Newton steps from ``seeds``.

    No global search: for points close to the curve near their seed parameter
    (a curve and a slight modification of it).  Each value is attained by a
    point of the curve, so it is never below the true distance.
    """
    ev = evaluator or _evaluator(curve)
    c0, c1 = curve.domain
    X = np.asarray(points, dtype=float)
    v = np.minimum(np.maximum(np.asarray(seeds, dtype=float), c0), c1)
    best = np.full(X.shape[0], np.inf)
    for it in range(steps + 1):
        if it == steps:
            r = ev(v) - X
            return np.minimum(best, np.sqrt(np.einsum("ij,ij->i", r, r)))
        val, d1, d2 = ev.eval012(v)
        r = val - X
        best = np.minimum(best, np.sqrt(np.einsum("ij,ij->i", r, r)))
        v = np.minimum(np.maximum(v - _foot_step(r, d1, d2), c0), c1)
    return best


# ------------------------------------------------------------ hull bound
_BERNSTEIN: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def _bernstein_from_values(m: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev-Lobatto points ``t`` of [0, 1] and the matrix taking a degree-``m``
    polynomial's values there to its Bernstein (Bezier) coefficients."""
    if m not in _BERNSTEIN:
        t = 0.5 * (1.0 - np.cos(np.pi * np.arange(m + 1) / max(m, 1)))
        k = np.arange(m + 1)
        B = np.array([comb(m, j) for j in k]) * t[:, None] ** k * (1.0 - t[:, None]) ** (m - k)
        _BERNSTEIN[m] = (t, np.linalg.inv(B))
    return _BERNSTEIN[m]


def _homogeneous(curve: BSplineCurve):
    """``u -> (w x, w)`` of a curve (``w = 1`` for a polynomial one), degree-``p`` pieces."""
    if curve.weights is not None:
        return curve._spline(True)
    spl = curve._spline(False)
    return lambda u: np.concatenate([spl(u), np.ones((np.size(u), 1))], axis=1)


class _HullSide:
    """One direction src -> dst of :func:`hausdorff_bound`: intervals of src's parameter,
    each inside one span of src, with a linear map into one span of dst."""

    def __init__(self, src: BSplineCurve, dst: BSplineCurve, name: str):
        self.src, self.dst, self.name = src, dst, name
        self.sbr = np.unique(src.knots)
        self.dbr = np.unique(dst.knots)
        self.rational = src.is_rational or dst.is_rational
        if self.rational:
            self.hs, self.hd = _homogeneous(src), _homogeneous(dst)
            self.m = src.degree + dst.degree
        else:
            self.ps = PiecewisePolynomial(src, self.sbr)
            self.pd = PiecewisePolynomial(dst, self.dbr)
            self.m = max(src.degree, dst.degree)
        self.proj = _Projector(dst, HULL_SEEDS_PER_SPAN)
        self.dinner = self.dbr[1:-1]

    def start(self):
        """Foot points on dst of src's break points (seeded by the same parameter and the two nearest dense samples)."""
        u = self.sbr
        v, f = self.proj(self.src(u), u)
        return u, v, f

    def split_at_knots(self, ul, uh, vl, vh):
        """Cut the intervals whose linear map crosses knots of dst, at the feet on src of
        dst's knot points, so that each piece maps into one span of dst.  Intervals where
        the foot point jumps (far-apart end feet, or a foot of a knot point that is not
        inside) stay whole: :meth:`bounds` holds each half at its end's foot."""
        k = self.dinner
        i0 = np.searchsorted(k, np.minimum(vl, vh), side="right")
        i1 = np.searchsorted(k, np.maximum(vl, vh), side="left")
        cnt = np.maximum(i1 - i0, 0)
        cnt[np.abs(vh - vl) > HULL_JUMP_SLOPE * (uh - ul)] = 0
        if not cnt.any():
            return ul, uh, vl, vh
        rep = cnt + 1
        first = np.cumsum(rep) - rep
        g = np.repeat(np.arange(ul.size), rep)
        j = np.arange(g.size) - first[g]
        up = vh[g] >= vl[g]
        # the knots in the order the map runs; the j-th piece starts at the j-th one
        knot = lambda jj: k[np.clip(np.where(up, i0[g] + jj - 1, i1[g] - jj), 0, max(k.size - 1, 0))]  # noqa: E731
        vs = np.where(j == 0, vl[g], knot(j))
        ve = np.where(j == cnt[g], vh[g], knot(j + 1))
        us = ul[g].copy()
        inner = j > 0
        lo, hi = ul[g][inner], uh[g][inner]
        dv = (vh - vl)[g][inner]
        seed = lo + (vs[inner] - vl[g][inner]) / dv * (hi - lo)
        us[inner] = self.snap(self.dst(vs[inner]), seed, lo, hi)
        ue = np.r_[us[1:], 0.0]
        ue[first + cnt] = uh
        # a cut that is not strictly inside, or out of order: that interval stays whole
        bad = np.zeros(ul.size, dtype=bool)
        np.logical_or.at(bad, g[inner], (us[inner] <= lo) | (us[inner] >= hi))
        np.logical_or.at(bad, g, ue < us)
        cut = ~bad[g]
        whole = bad & (cnt > 0)
        return (np.r_[us[cut], ul[whole]], np.r_[ue[cut], uh[whole]],
                np.r_[vs[cut], vl[whole]], np.r_[ve[cut], vh[whole]])

    def snap(self, dst_points, seed, lo, hi, steps=6):
        """Parameters in [lo, hi] of the points of src nearest dst_points (Newton from seed)."""
        u = np.clip(seed, lo, hi)
        for _ in range(steps):
            val, d1, d2 = self.src_eval012(u)
            u = np.clip(u - _foot_step(val - dst_points, d1, d2), lo, hi)
        return u

    def src_eval012(self, u):
        if self.rational:
            return self.src(u), self.src(u, 1), self.src(u, 2)
        return self.ps.eval012(u)

    def is_jump(self, ul, uh, vl, vh):
        """Intervals still crossing a knot of dst after :meth:`split_at_knots`: the foot point jumps inside."""
        k = self.dinner
        return np.searchsorted(k, np.maximum(vl, vh), side="left") > np.searchsorted(k, np.minimum(vl, vh), side="right")

    def bounds(self, ul, uh, vl, vh):
        """Upper bound of |src(u) - dst(phi(u))| on each interval; where the foot point
        jumps, of the two halves held at the end foot points."""
        jump = self.is_jump(ul, uh, vl, vh)
        out = np.full(ul.size, np.inf)
        ok = ~jump
        out[ok] = self.hull_bounds(ul[ok], uh[ok], vl[ok], vh[ok])
        # steep maps (the foot point runs fast or jumps): also the halves held at the end feet
        held = jump | (np.abs(vh - vl) > HULL_JUMP_SLOPE * (uh - ul))
        if held.any():
            um = 0.5 * (ul[held] + uh[held])
            a0, a1 = vl[held], vh[held]
            two = np.maximum(self.hull_bounds(ul[held], um, a0, a0), self.hull_bounds(um, uh[held], a1, a1))
            out[held] = np.minimum(out[held], two)
        return out

    def hull_bounds(self, ul, uh, vl, vh):
        """Upper bound of |src(u) - dst(phi(u))| on each interval (Bernstein hull)."""
        t, Minv = _bernstein_from_values(self.m)
        if ul.size == 0:
            return np.zeros(0)
        U = ul[:, None] + (uh - ul)[:, None] * t[None, :]
        V = vl[:, None] + (vh - vl)[:, None] * t[None, :]
        if self.rational:
            d = self.src.dim
            Hs = self.hs(U.ravel()).reshape(U.shape + (d + 1,))
            Hd = self.hd(V.ravel()).reshape(V.shape + (d + 1,))
            N = Hs[..., :d] * Hd[..., d:] - Hd[..., :d] * Hs[..., d:]
            D = Hs[..., d] * Hd[..., d]
            CN = np.einsum("kj,ijd->ikd", Minv, N)
            CD = np.einsum("kj,ij->ik", Minv, D)
            top = np.sqrt(np.einsum("ikd,ikd->ik", CN, CN)).max(axis=1)
            low = CD.min(axis=1)
            return np.where(low > 0, top / np.where(low > 0, low, 1.0), np.inf)
        mid_u = 0.5 * (ul + uh)
        mid_v = 0.5 * (vl + vh)
        su = np.repeat(self.ps.span(mid_u), t.size)
        sv = np.repeat(self.pd.span(mid_v), t.size)
        E = (self.ps(U.ravel(), 0, su) - self.pd(V.ravel(), 0, sv)).reshape(U.shape + (-1,))
        C = np.einsum("kj,ijd->ikd", Minv, E)
        return np.sqrt(np.einsum("ikd,ikd->ik", C, C)).max(axis=1)

    def pair_distance(self, u, v):
        """|src(u) - dst(v)| for paired parameters."""
        return np.linalg.norm(self.src(u) - self.dst(v), axis=1)

    def project(self, u, seed):
        """Foot points on dst of src(u), seeded by ``seed``, by ``u`` and by the two nearest dense samples
        (two: at a closed curve's seam the nearest can lie at the wrong end)."""
        return self.proj(self.src(u), np.column_stack([seed, u]))


def hausdorff_bound(a: BSplineCurve, b: BSplineCurve, rtol: float = HULL_RTOL) -> DistanceResult:
    """The two-sided (Hausdorff) distance, certified from above by Bezier hulls (module doc).

    Parameters
    ----------
    a, b : BSplineCurve
        Curves of the same dimension; ``b``'s parameter range is mapped
        affinely onto ``a``'s.
    rtol : float
        Refine until ``value <= lower * (1 + rtol)`` (or :data:`HULL_ROUNDS`
        halvings, or :data:`HULL_MAX_INTERVALS` open intervals: then ``value``
        is still an upper bound, only a looser one).

    Returns
    -------
    DistanceResult
        ``value`` an upper bound of the distance (up to rounding, also for
        rational curves), ``lower`` the largest distance found at a foot
        point, ``at`` and ``side`` where.

    Raises
    ------
    CurveError
        As :func:`parametric_bound`.

    Notes
    -----
    Cost linear in the spans of both curves plus a few refinements near the
    maximum; about a tenth of :func:`certified_deviation`'s sampled
    refinement on a 1027-pole curve against a 35-pole one
    (``benchmarks/bench_deviation.py``).  Thesis table 3.6's measure.

    Examples
    --------
    >>> a = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1, 0]])
    >>> b = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[0, 0.5], [0.8, 0.5], [1, 0.5]])
    >>> r = hausdorff_bound(a, b)
    >>> bool(0.5 <= r.value <= 0.5 * (1 + 1e-6)), r.lower
    (True, 0.5)
    """
    _check(a, b)
    sc = extreme_scale(a, b)
    if sc != 1.0:
        return _times(hausdorff_bound(a.scaled(1.0 / sc), b.scaled(1.0 / sc), rtol), sc)
    b = _aligned(b, a)
    if _same(a, b):
        return DistanceResult(0.0, 0.0, float(a.domain[0]), "a->b")
    sides = [_HullSide(a, b, "a->b"), _HullSide(b, a, "b->a")]
    atol = HULL_ATOL * max(float(np.abs(c.poles).max()) for c in (a, b))
    best, at, where = 0.0, float(a.domain[0]), "a->b"
    kept = 0.0  # the largest bound of the intervals settled
    work = []
    for s in sides:
        u, v, f = s.start()
        k = int(np.argmax(f))
        if f[k] > best:
            best, at, where = float(f[k]), float(u[k]), s.name
        work.append(s.split_at_knots(u[:-1], u[1:], v[:-1], v[1:]))
    for _ in range(HULL_ROUNDS):
        bounds = [s.bounds(*w) for s, w in zip(sides, work)]
        thr = max(best * (1.0 + rtol), atol)
        open_ = sum(int(np.count_nonzero(bd > thr)) for bd in bounds)
        for bd in bounds:
            if np.any(bd <= thr):
                kept = max(kept, float(bd[bd <= thr].max()))
        if open_ == 0 or open_ > HULL_MAX_INTERVALS:
            work = [tuple(x[bd > thr] for x in w) for w, bd in zip(work, bounds)]
            break
        nxt = []
        for s, w, bd in zip(sides, work, bounds):
            ul, uh, vl, vh = (x[bd > thr] for x in w)
            if ul.size == 0:
                nxt.append((ul, uh, vl, vh))
                continue
            # an end paired with a point of dst farther than the best distance (a knot cut whose
            # foot lies elsewhere) is paired anew with its own foot point: every end then stays
            # within the best distance, and the bounds close in on it as the intervals shrink
            for uu, vv in ((ul, vl), (uh, vh)):
                far = np.flatnonzero(s.pair_distance(uu, vv) > thr)
                if far.size:
                    vv[far], ff = s.project(uu[far], vv[far])
                    k = int(np.argmax(ff))
                    if ff[k] > best:
                        best, at, where = float(ff[k]), float(uu[far][k]), s.name
            um = 0.5 * (ul + uh)
            vm, fm = s.project(um, 0.5 * (vl + vh))
            k = int(np.argmax(fm))
            if fm[k] > best:
                best, at, where = float(fm[k]), float(um[k]), s.name
            nxt.append(s.split_at_knots(np.r_[ul, um], np.r_[um, uh], np.r_[vl, vm], np.r_[vm, vh]))
        work = nxt
    for s, w in zip(sides, work):
        if w[0].size:
            kept = max(kept, float(s.bounds(*w).max()))
    out = DistanceResult(max(kept, best), best, at, where)
    if not np.isfinite(out.value):  # no finite hull (weights too wild for the rational bound)
        return _sampled_two_sided(a, b, None, out)
    return out


def _sampled_two_sided(a: BSplineCurve, b: BSplineCurve, per_span: int | None,
                       hull: DistanceResult) -> DistanceResult:
    """Both one-sided distances by sampling and local optimisation (module doc), at most ``hull``."""
    breaks = _merged_breaks(a, b)
    per = per_span or _per_span(a, b)
    ab = _one_sided(a, b, breaks, per, "a->b")
    ba = _one_sided(b, a, breaks, per, "b->a")
    s = ab if ab.lower >= ba.lower else ba
    return DistanceResult(min(max(ab.value, ba.value), hull.value), max(ab.lower, ba.lower, hull.lower), s.at, s.side)


def _same(a: BSplineCurve, b: BSplineCurve) -> bool:
    """The same curve, written the same way."""
    return (a.degree == b.degree and np.array_equal(a.knots, b.knots) and np.array_equal(a.poles, b.poles)
            and (a.weights is None) == (b.weights is None)
            and (a.weights is None or np.array_equal(a.weights, b.weights)))


# ---------------------------------------------------------------- hausdorff
def refined_one_sided_distance(a: BSplineCurve, b: BSplineCurve, per_span: int | None = None) -> DistanceResult:
    """:math:`\\sup_u d(a(u), b)`, by sampling and local optimisation (module doc)."""
    _check(a, b)
    sc = extreme_scale(a, b)
    if sc != 1.0:
        return _times(refined_one_sided_distance(a.scaled(1.0 / sc), b.scaled(1.0 / sc), per_span), sc)
    b = _aligned(b, a)
    return _one_sided(a, b, _merged_breaks(a, b), per_span or _per_span(a, b), "a->b")


def _one_sided(a, b, breaks, per, side) -> DistanceResult:
    u = _samples(breaks, per)
    ea = _evaluator(a, breaks)
    eb = _evaluator(b)
    X = ea(u)
    proj = _Projector(b, per)
    v, f = proj(X, u)
    n = f.size
    fmax = float(f.max())
    scale = float(np.abs(X).max()) + float(np.ptp(X, axis=0).max())
    if fmax <= 1e-15 * scale:
        # the curves coincide to rounding: nothing to refine
        return DistanceResult(fmax, fmax, float(u[int(np.argmax(f))]), side)
    if n < 3:
        k = int(np.argmax(f))
        return DistanceResult(fmax, fmax, float(u[k]), side)
    d2 = np.zeros(n)
    d2[1:-1] = np.abs(f[:-2] - 2.0 * f[1:-1] + f[2:])
    d2[0], d2[-1] = d2[1], d2[-2]
    left = np.r_[-np.inf, f[:-1]]
    right = np.r_[f[1:], -np.inf]
    is_max = (f >= left) & (f >= right)
    cand = np.flatnonzero(is_max & (f + 0.25 * d2 >= fmax))
    if cand.size > MAX_CANDIDATES:
        cand = np.sort(cand[np.argsort(-(f[cand] + 0.25 * d2[cand]))[:MAX_CANDIDATES]])
    lo = u[np.maximum(cand - 1, 0)]
    hi = u[np.minimum(cand + 1, n - 1)]
    best_f, best_x = f[cand].copy(), u[cand].copy()

    def fg(x: np.ndarray, seed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Distance, foot parameter, g = (a - b(v)) . a' at x, and the scale f |a'|."""
        X = ea(x, 0)
        vx, fx = proj(X, np.column_stack([seed, x]))
        d1 = ea(x, 1)
        g = np.einsum("ij,ij->i", X - eb(vx, 0), d1)
        return fx, vx, g, fx * np.linalg.norm(d1, axis=1)

    def record(fx: np.ndarray, x: np.ndarray) -> None:
        nonlocal best_f, best_x
        up = fx > best_f
        best_f = np.where(up, fx, best_f)
        best_x = np.where(up, x, best_x)

    # f'(x) = g(x) / f(x) (the foot point moves, but (a - b(v)) . b'(v) = 0):
    # an interior maximum is a sign change of g from + to -.
    lo = u[np.maximum(cand - 1, 0)]
    hi = u[np.minimum(cand + 1, n - 1)]
    vlo, vhi = v[np.maximum(cand - 1, 0)], v[np.minimum(cand + 1, n - 1)]
    _, _, glo, _ = fg(lo, vlo)
    _, _, ghi, _ = fg(hi, vhi)
    bracketed = (glo > 0) & (ghi < 0)
    width = np.zeros(cand.size)
    if np.any(bracketed):
        # Illinois (modified regula falsi) on g, vectorised over the candidates
        i = np.flatnonzero(bracketed)
        L, H, gL, gH, vL, vH = lo[i], hi[i], glo[i], ghi[i], vlo[i], vhi[i]
        last = np.zeros(i.size)
        for _ in range(ILLINOIS_ITERATIONS):
            x = np.minimum(np.maximum((L * gH - H * gL) / (gH - gL), L), H)
            x = np.where((x <= L) | (x >= H), 0.5 * (L + H), x)
            seed = np.where(np.abs(x - L) < np.abs(H - x), vL, vH)
            fx, vx, gx, scale = fg(x, seed)
            bf, bx = best_f[i], best_x[i]
            better = fx > bf
            best_f[i] = np.where(better, fx, bf)
            best_x[i] = np.where(better, x, bx)
            right = gx > 0  # the maximum lies right of x
            gH = np.where(right & (last == 1), 0.5 * gH, gH)
            gL = np.where(~right & (last == -1), 0.5 * gL, gL)
            L, gL, vL = np.where(right, x, L), np.where(right, gx, gL), np.where(right, vx, vL)
            H, gH, vH = np.where(right, H, x), np.where(right, gH, gx), np.where(right, vH, vx)
            last = np.where(right, 1, -1)
            # |g| / (f |a'|) = cos of the angle between the offset and the tangent;
            # at 1e-9 the value of f is exact to far below 1e-12 (f is flat there)
            done = np.abs(gx) <= 1e-9 * scale
            if np.all(done | (H - L <= 1e-13 * (breaks[-1] - breaks[0]))):
                break
        # at a root of g the bracket need not be small: the maximum is there
        width[i] = np.where(done, 0.0, H - L)
    rest = np.flatnonzero(~bracketed)
    if rest.size:
        # not bracketed (a kink of f or a maximum at an end): golden section on f
        L, H = lo[rest], hi[rest]
        seeds3 = np.column_stack([vlo[rest], v[cand[rest]], vhi[rest]])
        cols = lambda x: np.column_stack([seeds3, x])  # noqa: E731
        x1 = H - _INV_PHI * (H - L)
        x2 = L + _INV_PHI * (H - L)
        f1, f2 = proj(ea(x1, 0), cols(x1))[1], proj(ea(x2, 0), cols(x2))[1]
        for _ in range(GOLDEN_ITERATIONS):
            for fx, xx in ((f1, x1), (f2, x2)):
                bf, bx = best_f[rest], best_x[rest]
                best_f[rest] = np.where(fx > bf, fx, bf)
                best_x[rest] = np.where(fx > bf, xx, bx)
            go_right = f2 > f1
            L = np.where(go_right, x1, L)
            H = np.where(go_right, H, x2)
            nx1 = np.where(go_right, x2, H - _INV_PHI * (H - L))
            nx2 = np.where(go_right, L + _INV_PHI * (H - L), x1)
            nx = np.where(go_right, nx2, nx1)
            nf = proj(ea(nx, 0), cols(nx))[1]
            f1, f2 = np.where(go_right, f2, nf), np.where(go_right, nf, f1)
            x1, x2 = nx1, nx2
        for fx, xx in ((f1, x1), (f2, x2)):
            bf, bx = best_f[rest], best_x[rest]
            best_f[rest] = np.where(fx > bf, fx, bf)
            best_x[rest] = np.where(fx > bf, xx, bx)
        width[rest] = H - L
    k = int(np.argmax(best_f))
    lower = max(float(best_f[k]), fmax)
    at = float(best_x[k]) if best_f[k] >= fmax else float(u[int(np.argmax(f))])
    h = float(np.diff(u).max())
    w = float(width.max()) if width.size else 0.0
    margin = float(d2.max()) / (h * h) * w * w / 8.0
    return DistanceResult(lower + margin, lower, at, side)


def refined_hausdorff_distance(a: BSplineCurve, b: BSplineCurve, per_span: int | None = None) -> DistanceResult:
    """The two-sided geometric (Hausdorff) distance; at most the certified parametric bound.

    Parameters
    ----------
    a, b : BSplineCurve
        Curves of the same dimension; ``b``'s parameter range is mapped
        affinely onto ``a``'s.
    per_span : int, optional
        Samples per span of the merged break points (default
        :data:`SAMPLES_PER_SPAN`, at least ``4 (p + 1)``).

    Returns
    -------
    DistanceResult
        ``value`` the distance (not below the true one within the accuracy of
        the module doc), ``lower`` a distance attained, ``side`` the direction
        (``"a->b"`` or ``"b->a"``) where it lies.

    Raises
    ------
    CurveError
        As :func:`parametric_bound`.

    Notes
    -----
    Thesis table 3.6, "the infinity norm of the distance between the two
    curves"; the :attr:`CertifiedDeviation.hausdorff` part of
    :func:`certified_deviation`.

    Examples
    --------
    >>> a = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1, 0]])
    >>> b = BSplineCurve(1, [0, 0, 1, 1], [[0, 1], [1, 2]])
    >>> r = refined_hausdorff_distance(a, b)
    >>> r.value, r.side
    (2.0, 'b->a')
    """
    return certified_deviation(a, b, per_span).hausdorff


def certified_deviation(a: BSplineCurve, b: BSplineCurve, per_span: int | None = None) -> CertifiedDeviation:
    """Parametric and two-sided geometric deviation of ``a`` and ``b``.

    Parameters
    ----------
    a, b : BSplineCurve
        Curves of the same dimension; ``b``'s parameter range is mapped
        affinely onto ``a``'s.
    per_span : int, optional
        Samples per span for the geometric distance (as
        :func:`refined_hausdorff_distance`).

    Returns
    -------
    CertifiedDeviation
        ``parametric`` (:func:`parametric_bound`) and ``hausdorff`` (the
        two-sided distance, capped by the parametric bound); ``value`` is the
        latter.

    Raises
    ------
    CurveError
        As :func:`parametric_bound`.

    Notes
    -----
    Thesis 2.6 and table 3.6 compare knot removals by the infinity norm of
    the distance between the curves; knot removal reports this measure
    (:func:`sketchwb_core.knot_removal.remove_knots`).  The two-sided distance
    never exceeds the parametric one, and is far smaller when only the
    parametrisation differs (the example).

    Examples
    --------
    >>> a = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1, 0]])
    >>> b = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[0, 0], [0.8, 0], [1, 0]])
    >>> d = certified_deviation(a, b)
    >>> round(d.parametric.lower, 12), bool(d.value < 1e-12)
    (0.15, True)
    """
    _check(a, b)
    sc = extreme_scale(a, b)
    if sc != 1.0:
        d = certified_deviation(a.scaled(1.0 / sc), b.scaled(1.0 / sc), per_span)
        return CertifiedDeviation(_times(d.parametric, sc), _times(d.hausdorff, sc))
    b = _aligned(b, a)
    par = parametric_bound(a, b)
    hull = hausdorff_bound(a, b, CERTIFIED_RTOL)
    if hull.value <= hull.lower * (1.0 + PARAMETRIC_RTOL):
        h = hull
    else:  # the hulls did not close in (a nearest point that jumps often): sample densely as well
        h = _sampled_two_sided(a, b, per_span, hull)
    value = min(h.value, par.value)
    lower = min(h.lower, par.value)
    return CertifiedDeviation(par, DistanceResult(value, lower, h.at, h.side))
