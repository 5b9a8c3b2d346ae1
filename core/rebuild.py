"""Rebuild to a tolerance: the fewest poles on uniform knots whose refit is within it.

Knot removal (:mod:`sketchwb_core.knot_removal`) keeps a subset of the
source's knots and its degree.  A *rebuild* drops the source's knots
altogether: for ``n`` poles of degree ``d`` it takes the clamped knot vector
with ``n - d`` equal spans and the best curve on it that follows the source
by arc length (or by the source's own parameter), the least-squares refit of thesis 2.6
(:meth:`sketchwb_core.refit.Refitter.fit`) with the source's end points (C0)
or end points and end tangents (C1) kept, improved where that is not within
the tolerance first by parameter correction (the least-squares refit
repeated at the foot points of the source's samples on the last refit,
:func:`foot_parameters`: the refit then follows the true point-to-curve
distance, not the distance at matched parameters; J. Hoschek's intrinsic
parametrization, CAGD 5 (1988)), then by the minimax refit (Lawson's
iteration, :meth:`~sketchwb_core.refit.Refitter.minimax`).  Every refit
approximates the source itself, so the degree may differ from the source's and a rational
source is refitted by a polynomial curve.  A source whose parameter runs
unevenly (CAD edges often do) is followed at equal parameters only with many
poles; by arc length a few may do, and the default (``"auto"``) tries both.

:func:`rebuild_to_tolerance` searches the fewest poles ``n`` whose refit lies
within ``tol`` of the source, two-sided and certified from above
(:func:`sketchwb_core.distance_certified.hausdorff_bound`): from the fewest
poles the degree allows, doubling until a refit is within ``tol``, then
bisecting between the last failure and the first success.  The deviation of
the best refit falls with ``n`` almost, but not exactly, monotonically (one
more pole moves every knot), so the search is not exhaustive: it ends with an
``n`` that passes whose ``n - 1`` has been refitted and measured and fails
(after the bisection ``n - 1`` is checked explicitly and the search walks
down while it passes); a smaller ``n`` further down may still pass.

References
----------
L. Chieppa, thesis (2009), 2.6 and table 3.6.  L. Piegl, W. Tiller, *The NURBS
Book* (1997), 9.4 (least-squares approximation on a chosen knot vector).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

import numpy as np
from scipy.interpolate import PchipInterpolator

from .bspline import BSplineCurve, CurveError
from .budget import Progress, TimeBudget
from .checks import real_number, whole_number
from .distance_certified import hausdorff_bound
from .refit import Refitter, _gauss, end_order

__all__ = [
    "rebuild_to_tolerance",
    "rebuild_knots",
    "rebuild_refit",
    "RebuildResult",
    "DEGREES",
    "PARAMETRIZATIONS",
    "MAX_POLES",
    "ARC_SAMPLES",
    "FOOT_POINT_ROUNDS",
    "foot_parameters",
]

#: Degrees a rebuild may be asked for (``"keep"`` also takes the source's).
DEGREES = (3, 4, 5, 6, 7)
#: Parametrizations of a rebuild: the source's own parameter, or its arc length.
PARAMETRIZATIONS = ("source", "arclength")
#: Also accepted: ``"auto"``, both, the fewer poles kept.
#: The most poles a rebuild tries when it may use more poles than the source has.
MAX_POLES = 4096
#: Pieces a span of the source for its arc length.
ARC_SAMPLES = 32
#: Rounds of parameter correction (foot points, then a refit) after a least-squares refit.
FOOT_POINT_ROUNDS = 5
#: A round of parameter correction that lowers the certified deviation by less than this share ends them.
FOOT_POINT_GAIN = 0.01
#: Newton steps of one foot-point projection.
FOOT_POINT_NEWTON = 8


@dataclass(frozen=True)
class RebuildResult:
    """What :func:`rebuild_to_tolerance` found.

    Attributes
    ----------
    curve : BSplineCurve
        The rebuilt curve (non-rational, on the rebuild's knots).
    n_poles : int
        Its number of poles.
    degree : int
        Its degree.
    deviation : float
        Its certified two-sided distance to the source (an upper bound).
    fewer_deviation : float or None
        The same for the rebuild with ``n_poles - 1`` poles (above the
        tolerance), ``None`` when ``n_poles`` is the fewest the degree and end
        conditions allow.
    tries : tuple of (int, float)
        Every pole count refitted in the chosen parametrization, in order,
        with its deviation.
    parametrization : str
        ``"arclength"`` or ``"source"``: the rebuild's parameter.
    stopped : str
        Empty, or why the search ended early (the time budget): the curve is
        then the best one found so far and may be farther than the tolerance.
    """

    curve: BSplineCurve
    n_poles: int
    degree: int
    deviation: float
    fewer_deviation: Optional[float]
    tries: tuple
    parametrization: str = "arclength"
    stopped: str = ""


class _Target:
    """The curve a rebuild approximates: the source, or the source by arc length.

    With ``by_arc`` the parameter ``s`` on the source's domain ``[a, b]`` is
    ``a + (b - a) L(u) / L(b)`` (``L`` the arc length from ``a``, by
    Gauss-Legendre quadrature of the speed on :data:`ARC_SAMPLES` pieces a
    span), the target is ``C(u(s))`` with ``u(s)`` its monotone cubic
    (PCHIP) inverse, and its end derivatives are ``C'(u) du/ds``, the unit
    tangents times ``L(b) / (b - a)``.
    """

    def __init__(self, source: BSplineCurve, by_arc: bool):
        self.C = source
        self.a, self.b = (float(v) for v in source.domain)
        self.by_arc = False
        self.breaks = np.unique(source.knots)
        if by_arc:
            pieces = _pieces(self.breaks, ARC_SAMPLES)
            g, gw = np.polynomial.legendre.leggauss(6)
            lo, hi = pieces[:-1, None], pieces[1:, None]
            x = ((lo + hi) / 2 + (hi - lo) / 2 * g[None, :]).ravel()
            speed = np.linalg.norm(source(x, 1), axis=1).reshape(-1, g.size)
            L = np.r_[0.0, np.cumsum((speed * gw[None, :]).sum(axis=1) * np.diff(pieces) / 2)]
            if L[-1] > 0 and np.all(np.isfinite(L)):
                keep = np.r_[True, np.diff(L) > 1e-14 * L[-1]]
                s = self.a + (self.b - self.a) * L[keep] / L[-1]
                s[-1] = self.b
                self.length = float(L[-1])
                self.inverse = PchipInterpolator(s, pieces[keep])
                mapped = np.interp(self.breaks, pieces[keep], s)
                mapped = mapped[(mapped > self.a) & (mapped < self.b)]
                self.breaks = np.unique(np.r_[self.a, mapped, self.b])
                self.by_arc = True

    def __call__(self, s, nu: int = 0) -> np.ndarray:
        if not self.by_arc:
            return self.C(s, nu)
        ss = np.clip(np.asarray(s, dtype=float), self.a, self.b)
        u = np.clip(self.inverse(ss), self.a, self.b)
        if nu == 0:
            return self.C(u)
        d1 = np.atleast_2d(self.C(u, 1))
        sp = np.linalg.norm(d1, axis=1)
        du = np.where(sp > 0, self.length / (self.b - self.a) / np.where(sp > 0, sp, 1.0),
                      np.atleast_1d(self.inverse(ss, 1)))
        out = d1 * du[:, None]
        return out if np.ndim(s) else out[0]


def _pieces(breaks: np.ndarray, per: int) -> np.ndarray:
    """``per`` equal pieces on every span of ``breaks``: their ends."""
    f = np.linspace(0.0, 1.0, per + 1)[:-1]
    return np.concatenate([(breaks[:-1, None] + np.diff(breaks)[:, None] * f[None, :]).ravel(), breaks[-1:]])


class _DegreeRefitter(Refitter):
    """:class:`~sketchwb_core.refit.Refitter` of degree ``degree`` (maybe not the source's).

    The least-squares integral uses ``q`` Gauss-Legendre nodes on every span of
    the target's and the rebuild's break points merged: exact for a polynomial
    source in its own parameter (the integrand has degree ``p + d`` there), a
    close quadrature otherwise (``q`` is larger then).
    """

    def __init__(self, target: _Target, degree: int, order: int):
        src = target.C
        self.C = target
        self.p = int(degree)
        self.r = int(order)
        self.a, self.b = target.a, target.b
        self.breaks = target.breaks
        exact = not (src.is_rational or target.by_arc)
        self.q = (src.degree + self.p) // 2 + 1 + (0 if exact else src.degree + 2)
        self.x, self.w = _gauss(self.breaks, self.q)
        self.Y = target(self.x)
        self.ends = (
            np.array([target(self.a, k) for k in range(order + 1)]),
            np.array([target(self.b, k) for k in range(order + 1)]),
        )

    def nodes_for(self, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        br = np.unique(knots)
        if np.all(np.isin(br, self.breaks)):
            return self.x, self.w, self.Y
        merged = np.unique(np.concatenate([br, self.breaks]))
        x, w = _gauss(merged, self.q)
        return x, w, self.C(x)


def _degree_of(curve: BSplineCurve, degree: Any) -> int:
    if isinstance(degree, str):
        if degree.strip().lower() == "keep":
            return int(curve.degree)
        raise CurveError(f"degree must be one of {', '.join(map(str, DEGREES))} or 'keep', got {degree!r}")
    if degree is None:
        return int(curve.degree)
    d = whole_number(degree, "degree")
    if d not in DEGREES:
        raise CurveError(f"degree must be one of {', '.join(map(str, DEGREES))} or 'keep', got {degree!r}")
    return d


def _parametrization_of(parametrization: Any, auto: bool = False) -> str:
    key = str(parametrization).strip().lower()
    names = PARAMETRIZATIONS + (("auto",) if auto else ())
    if key not in names:
        raise CurveError(f"parametrization must be one of {', '.join(names)}, got {parametrization!r}")
    return key


def rebuild_knots(curve: BSplineCurve, n_poles: int, degree: int) -> np.ndarray:
    """The clamped knot vector of a rebuild: ``n_poles - degree`` equal spans of the curve's domain.

    Parameters
    ----------
    curve : BSplineCurve
        The source; the knots span its domain.
    n_poles : int
        Poles of the rebuild, ``>= degree + 1``.
    degree : int
        Degree of the rebuild, ``>= 1``.

    Returns
    -------
    numpy.ndarray
        ``n_poles + degree + 1`` knots, ``degree + 1`` fold at the ends.

    Raises
    ------
    CurveError
        For too few poles.

    Examples
    --------
    >>> c = BSplineCurve(1, [0, 0, 2, 2], [[0, 0], [1, 0]])
    >>> rebuild_knots(c, 5, 3).tolist()
    [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 2.0]
    """
    p = whole_number(degree, "degree", minimum=1)
    n = whole_number(n_poles, "n_poles", minimum=p + 1)
    a, b = (float(v) for v in curve.domain)
    inner = a + (b - a) * np.linspace(0.0, 1.0, n - p + 1)[1:-1]
    return np.concatenate([np.full(p + 1, a), inner, np.full(p + 1, b)])


def foot_parameters(curve: BSplineCurve, points: np.ndarray, start: np.ndarray,
                    steps: int = FOOT_POINT_NEWTON) -> np.ndarray:
    """Parameters of the foot points of ``points`` on ``curve``, near ``start``, in order.

    Newton's method on :math:`g(u) = (C(u) - P) \\cdot C'(u) = 0`, with
    :math:`g' = C' \\cdot C' + (C - P) \\cdot C''` (The NURBS Book 6.1), for all
    points at once: a step where :math:`g' \\le 0` is the Gauss-Newton one
    (:math:`g' = |C'|^2`), a step that does not bring the point closer is
    halved once and otherwise dropped (up to rounding), the parameters are clamped to the
    curve's domain, and at the end made non-decreasing along the points (the
    refit's samples keep their order on the curve).

    Parameters
    ----------
    curve : BSplineCurve
        The curve projected onto.
    points : numpy.ndarray
        ``(m, dim)`` points.
    start : numpy.ndarray
        ``m`` starting parameters (non-decreasing for ordered points).
    steps : int
        The most Newton steps; fewer when every step has become negligible
        (below ``1e-13`` of the domain).

    Returns
    -------
    numpy.ndarray
        ``m`` parameters in the domain, non-decreasing.

    Examples
    --------
    >>> c = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [2, 0]])
    >>> foot_parameters(c, np.array([[0.5, 1.0], [1.5, -1.0]]), np.array([0.0, 0.0])).tolist()
    [0.25, 0.75]
    """
    a, b = (float(v) for v in curve.domain)
    P = np.asarray(points, dtype=float)
    u = np.clip(np.asarray(start, dtype=float).copy(), a, b)
    eps = 1e-13 * (b - a)

    def dist2(v: np.ndarray) -> np.ndarray:
        e = curve(v) - P
        return np.einsum("ij,ij->i", e, e)

    for _ in range(max(0, int(steps))):
        e = curve(u) - P
        d1, d2 = curve(u, 1), curve(u, 2)
        g = np.einsum("ij,ij->i", e, d1)
        gn = np.einsum("ij,ij->i", d1, d1)
        gp = gn + np.einsum("ij,ij->i", e, d2)
        den = np.where(gp > 0, gp, gn)
        step = np.where(den > 0, -g / np.where(den > 0, den, 1.0), 0.0)
        new = np.clip(u + step, a, b)
        now = np.einsum("ij,ij->i", e, e)
        slack = now * (1.0 + 1e-9)
        worse = dist2(new) > slack
        if np.any(worse):
            half = np.clip(u + step / 2, a, b)
            keep_half = worse & (dist2(half) <= slack)
            new = np.where(worse, np.where(keep_half, half, u), new)
        moved = float(np.max(np.abs(new - u))) if u.size else 0.0
        u = new
        if moved <= eps:
            break
    return np.maximum.accumulate(u) if u.size else u


def _check_source(curve: Any) -> BSplineCurve:
    if not isinstance(curve, BSplineCurve):
        raise CurveError(f"a rebuild needs a BSplineCurve, got {type(curve).__name__}")
    if curve.is_point():
        raise CurveError("the curve is a single point: there is nothing to rebuild")
    return curve


def rebuild_refit(curve: BSplineCurve, n_poles: int, degree: Any = 3, continuity: str = "C0",
                  parametrization: str = "arclength", minimax: bool = True, tol: Optional[float] = None,
                  foot_points: int = FOOT_POINT_ROUNDS) -> tuple[BSplineCurve, float]:
    """One rebuild with a given number of poles, and its certified deviation.

    Parameters
    ----------
    curve : BSplineCurve
        The source (rational or not).
    n_poles : int
        Poles of the rebuild.
    degree : int or "keep"
        As :func:`rebuild_to_tolerance`.
    continuity : {"C0", "C1"}
        Keep the end points, or also the end tangents (end first derivatives).
    parametrization : {"arclength", "source"}
        As :func:`rebuild_to_tolerance`.
    minimax : bool
        Also try the minimax refit (where the least-squares one is farther
        than ``tol``, or always without ``tol``) and keep the closer of the two.
    tol : float, optional
        The tolerance the parameter correction and the minimax refit are
        tried against (always without it).
    foot_points : int
        The most rounds of parameter correction after the least-squares
        refit (``0``: none): the source's samples are projected onto the last
        refit (:func:`foot_parameters`) and refitted at their foot points'
        parameters, until a round gains less than :data:`FOOT_POINT_GAIN`;
        the refit with the smallest certified deviation is kept.

    Returns
    -------
    (BSplineCurve, float)
        The refit and its two-sided distance to the source, an upper bound
        (:func:`~sketchwb_core.distance_certified.hausdorff_bound`).

    Raises
    ------
    CurveError
        For bad arguments, or too few poles for the end conditions.
    """
    src = _check_source(curve)
    d = _degree_of(src, degree)
    r = end_order(continuity)
    n = whole_number(n_poles, "n_poles", minimum=max(d + 1, 2 * (r + 1)))
    rounds = whole_number(foot_points, "foot_points", minimum=0)
    return _Search(src, d, r, _parametrization_of(parametrization), bool(minimax), tol, rounds).refit(n)


class _Search:
    """Refits of one source at one degree for any number of poles, measured and remembered."""

    def __init__(self, src: BSplineCurve, degree: int, order: int, parametrization: str, minimax: bool,
                 tol: Optional[float], foot_points: int = FOOT_POINT_ROUNDS):
        self.src, self.d, self.minimax, self.tol = src, degree, minimax, tol
        self.foot_points = int(foot_points)
        self.fitter = _DegreeRefitter(_Target(src, parametrization == "arclength"), degree, order)
        self.seen: dict[int, tuple[BSplineCurve, float]] = {}
        self.order: list[int] = []

    def _measure(self, c: BSplineCurve) -> float:
        return float(hausdorff_bound(self.src, c).value)

    def _corrected(self, t: np.ndarray, first: tuple[BSplineCurve, float]) -> tuple[BSplineCurve, float]:
        """Parameter correction: refits at the source samples' foot points on the last refit.

        The least-squares nodes' target points keep their weights; their
        parameters on the rebuild become the foot points on the previous refit
        (:func:`foot_parameters`), for at most :attr:`foot_points` rounds,
        ending early when a round lowers the certified deviation by less than
        :data:`FOOT_POINT_GAIN`; the closest refit is kept.
        """
        best = first
        x, w, Y = self.fitter.nodes_for(t)
        u, c, prev = np.array(x, dtype=float), first[0], first[1]
        for _ in range(self.foot_points):
            if self.tol is not None and best[1] <= self.tol:
                break
            u = foot_parameters(c, Y, u)
            try:
                nxt = self.fitter.fit(t, nodes=(u, w, Y))
            except CurveError:
                break
            if nxt is None or not np.all(np.isfinite(nxt.poles)):
                break
            dev = self._measure(nxt)
            if dev < best[1]:
                best = (nxt, dev)
            if not dev < prev * (1.0 - FOOT_POINT_GAIN):
                break
            c, prev = nxt, dev
        return best

    def refit(self, n: int) -> tuple[BSplineCurve, float]:
        if n in self.seen:
            return self.seen[n]
        t = rebuild_knots(self.src, n, self.d)
        c = self.fitter.fit(t)
        if c is None:
            raise CurveError(f"{n} poles are too few for the rebuild's end conditions")
        best = (c, self._measure(c))
        if self.foot_points > 0 and (self.tol is None or best[1] > self.tol):
            best = self._corrected(t, best)
        if self.minimax and (self.tol is None or best[1] > self.tol):
            m = self.fitter.minimax(t)
            if m is not None:
                dev = self._measure(m)
                if dev < best[1]:
                    best = (m, dev)
        self.seen[n] = best
        self.order.append(n)
        return best

    def passes(self, n: int) -> bool:
        return self.refit(n)[1] <= self.tol

    def tries(self) -> tuple:
        return tuple((n, self.seen[n][1]) for n in self.order)


def rebuild_to_tolerance(
    curve: BSplineCurve,
    tol: float,
    degree: Any = 3,
    continuity: str = "C0",
    allow_more_poles: bool = False,
    max_seconds: Optional[float] = None,
    *,
    parametrization: str = "auto",
    minimax: bool = True,
    foot_points: int = FOOT_POINT_ROUNDS,
    progress: Optional[Progress] = None,
) -> RebuildResult:
    """The fewest poles on equal knot spans whose refit is within ``tol`` of ``curve``.

    Parameters
    ----------
    curve : BSplineCurve
        The source, rational or not, of any degree.
    tol : float
        The largest two-sided distance allowed, ``> 0`` (in the curve's units).
    degree : int or "keep"
        Degree of the rebuild: one of :data:`DEGREES`, or ``"keep"`` (or
        ``None``) for the source's degree.
    continuity : {"C0", "C1"}
        Keep the source's end points, or its end points and end tangents (the
        end first derivatives).
    allow_more_poles : bool
        Search up to :data:`MAX_POLES` poles; otherwise up to the source's own
        number of poles (at least ``degree + 1``).
    max_seconds : float, optional
        Time budget (``>= 0``, shared by both searches of ``"auto"``), checked before each refit (a refit that would
        end past it, judged by the slowest so far, is not started): when it has
        passed, the best rebuild so far is returned with ``stopped`` set and a
        ``RuntimeWarning``.
    parametrization : {"auto", "arclength", "source"}
        The rebuild's parameter on the source's domain: proportional to arc
        length (its equal knot spans are then equal lengths of the curve, and
        with C1 the end tangents keep their directions, the first derivatives
        scaled to the new speed), or the source's own (its end first
        derivatives kept exactly with C1); ``"auto"`` (default) searches by
        arc length, then by the source's parameter up to the poles found, and
        keeps the fewer poles (``RebuildResult.parametrization`` says which).
    minimax : bool
        Where a pole count's least-squares refit is farther than ``tol``, also
        try its minimax refit and keep the closer one.
    foot_points : int
        Where a pole count's least-squares refit is farther than ``tol``,
        first up to this many rounds of parameter correction
        (:func:`rebuild_refit`); ``0`` for none.
    progress : callable, optional
        ``progress(done, None, message)`` after each refit.

    Returns
    -------
    RebuildResult
        The rebuild, its pole count, degree and certified deviation, the
        deviation of the rebuild with one pole fewer, and every count tried.

    Raises
    ------
    CurveError
        For a curve that is not a :class:`~sketchwb_core.bspline.BSplineCurve`
        or is a single point, a ``tol`` that is not a finite number ``> 0``, a
        degree, continuity or parametrization not listed above, or when even the most
        poles allowed are not within ``tol`` (the message names the smallest
        deviation found).

    Notes
    -----
    The search (module doc): ``n`` from ``max(degree + 1, 2 (r + 1))`` (``r``
    the end derivatives kept), doubled until within ``tol`` (the last try
    being the largest count allowed), then bisected; the answer's ``n - 1`` is
    refitted and fails (``fewer_deviation``).  The deviation is nearly, not
    exactly, monotone in ``n``, so a smaller count below the bisection's last
    failure could pass; it is not searched.  Rhino's Rebuild with a tolerance
    and OpenCASCADE's ``GeomAPI_PointsToBSpline`` search their pole counts the
    same way; here every candidate is the best curve on its knots in L2 (or
    minimax) and its distance is certified from above (thesis table 3.6's
    measure).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 40)
    >>> c = BSplineCurve(3, np.r_[[0.0] * 4, np.linspace(0, 1, 38)[1:-1], [1.0] * 4],
    ...                  np.c_[t, np.sin(3 * t)])
    >>> res = rebuild_to_tolerance(c, 1e-3)
    >>> res.n_poles < c.n_poles, res.deviation <= 1e-3, res.fewer_deviation > 1e-3
    (True, True, True)
    >>> bool(np.allclose(res.curve(0.0), c(0.0)) and np.allclose(res.curve(1.0), c(1.0)))
    True
    """
    src = _check_source(curve)
    limit = real_number(tol, "tol", minimum=0.0)
    if not limit > 0:
        raise CurveError(f"tol must be a finite number > 0, got {tol!r}")
    d = _degree_of(src, degree)
    r = end_order(continuity)
    how = _parametrization_of(parametrization, auto=True)
    rounds = whole_number(foot_points, "foot_points", minimum=0)
    budget = TimeBudget(max_seconds, progress)
    lo_n = max(d + 1, 2 * (r + 1))
    hi_n = MAX_POLES if allow_more_poles else max(src.n_poles, lo_n)
    found: list[RebuildResult] = []
    closest: list[tuple[float, int]] = []
    done = [0]
    for h in (PARAMETRIZATIONS[::-1] if how == "auto" else (how,)):
        if found and (found[0].stopped or found[0].n_poles == lo_n):
            break
        cap = min(hi_n, found[0].n_poles) if found else hi_n
        res, near = _search_one(src, limit, d, r, h, bool(minimax), budget, lo_n, cap, done, rounds)
        closest.append(near)
        if res is not None:
            found.append(res)
    if not found:
        dev, n = min(closest)
        raise CurveError(
            f"no rebuild of degree {d} with up to {hi_n} poles is within tol {limit:g}: the closest "
            f"is {dev:.6g} away with {n} poles" + ("" if allow_more_poles else " (allow more poles to go further)"))
    best = min(found, key=lambda x: (x.deviation > limit, x.n_poles, x.deviation))
    if any(x.stopped for x in found):
        budget.warn(f"rebuild: {next(x.stopped for x in found if x.stopped)}", stacklevel=3)
    return best


def _search_one(src: BSplineCurve, limit: float, d: int, r: int, how: str, minimax: bool, budget: TimeBudget,
                lo_n: int, hi_n: int, done: list, foot_points: int = FOOT_POINT_ROUNDS
                ) -> tuple[Optional[RebuildResult], tuple[float, int]]:
    """The search of :func:`rebuild_to_tolerance` in one parametrization, up to ``hi_n`` poles.

    Returns the result (``None`` when no count up to ``hi_n`` is within
    ``limit``) and the smallest deviation found, with its pole count;
    ``done[0]`` counts the refits of every search (the progress reports).
    """
    search = _Search(src, d, r, how, minimax, limit, foot_points)
    slowest = [0.0]

    class _Stop(Exception):
        pass

    def passes(n: int) -> bool:
        if n not in search.seen:
            if budget.expired(reserve=slowest[0]):
                raise _Stop
            start = budget.elapsed()
            search.refit(n)
            slowest[0] = max(slowest[0], budget.elapsed() - start)
            done[0] += 1
            budget.report(done[0], None, f"{n} poles ({how}): deviation {search.seen[n][1]:.3g}")
        return search.passes(n)

    try:
        bad, good = lo_n - 1, None
        n = lo_n
        while True:
            if passes(n):
                good = n
                break
            bad = n
            if n >= hi_n:
                break
            n = min(2 * n, hi_n)
        if good is None:
            k = min(search.seen, key=lambda m: search.seen[m][1])
            return None, (search.seen[k][1], k)
        while good - bad > 1:
            mid = (good + bad) // 2
            if passes(mid):
                good = mid
            else:
                bad = mid
        while good - 1 >= lo_n and passes(good - 1):
            good -= 1
        stopped = ""
    except _Stop:
        stopped = budget.stop_message(f"{len(search.order)} refits")
        if not search.seen:
            search.refit(lo_n)
        within = [k for k in search.seen if search.seen[k][1] <= limit]
        good = min(within) if within else min(search.seen, key=lambda k: search.seen[k][1])
    c, dev = search.seen[good]
    fewer = search.seen.get(good - 1)
    return (RebuildResult(c, int(good), d, float(dev), None if fewer is None else float(fewer[1]),
                          search.tries(), how, stopped), (float(dev), int(good)))
