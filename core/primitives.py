"""Sketch primitives fitted to pen samples: lines, circular arcs, circles, free curves.

A segment of a stroke (the samples between two feature points, thesis 4.6) is
recognised as the simplest primitive that explains it within the stroke's noise:

* :func:`fit_line` - the total least-squares line (the principal axis of the
  samples: the direction minimising the sum of squared perpendicular distances);
* :func:`fit_circle` - Taubin's algebraic circle (Chernov's Newton form),
  refined by Gauss-Newton on the geometric distances
  :math:`\\lVert X_k - c\\rVert - r` (:func:`scipy.optimize.least_squares`);
* a free curve - the thesis's fit and tremor filter (4.5) and knot removal to
  the fewest poles within the tolerance (2.6, :func:`sketchwb_core.knot_removal.remove_knots`).

Noise and tolerance
-------------------
:func:`estimate_noise` measures the stroke's own noise: the robust spread
(1.4826 times the median absolute deviation) of the normal components of the
residuals between the samples and the finely fitted, tremor-filtered curve.
Hand-drawn strokes also wobble on a larger scale than the tremor, so the
fitting tolerance of a stroke is :math:`\\tau = \\max(k_\\sigma \\sigma,\\;
\\rho\\, D)`, ``tol_sigma`` :math:`k_\\sigma` times the noise but at least
``tol_rel`` :math:`\\rho` of the bounding-box diagonal :math:`D`.

Classification rule (:func:`classify_segment`)
----------------------------------------------
A segment's own tolerance is :math:`\\tau_s = \\max(\\tau,\\; s_r\\, c)`, ``seg_rel``
:math:`s_r` of its chord :math:`c` at least (a hand-drawn straight stroke bows
by a few percent of its length: on the real strokes of subjects s02-s03 the
largest distance from a line is below 0.05 of the chord for 95% of the
segments that should be lines).  Below, :math:`\\tau` stands for :math:`\\tau_s`.
With :math:`\\sigma_e = \\tau / k_\\sigma`, each candidate model :math:`M` with
:math:`k_M` parameters (line 2, arc or circle 3, free curve twice its poles)
gets the score

.. math::  S_M = \\frac{1}{n}\\sum_k \\frac{d_k^2}{\\sigma_e^2} + \\lambda\\, k_M,

an information criterion with known noise, per sample: each parameter more
must lower the mean squared residual by ``param_penalty`` :math:`\\lambda`
times :math:`\\sigma_e^2`.  A model is *admissible* when its largest distance
:math:`\\max_k d_k` is at most :math:`\\tau`; the admissible model with the
lowest score wins; a free curve is always admissible (its knot removal stops
within :math:`\\tau`).  An admissible line scores at most
:math:`k_\\sigma^2 + 2\\lambda`, an arc :math:`k_\\sigma^2 + 3\\lambda`, a free
curve (4 poles at least) at least :math:`8\\lambda`; with the defaults
(:math:`k_\\sigma = 4, \\lambda = 8`) a free curve never beats an admissible
line or arc, so it is fitted only when neither is admissible.  So a slightly
bent line (its largest distance within the tolerance, its rms distance below
about 0.7 of it) stays a line, and a real curve, which no line or arc follows within
:math:`\\tau`, stays a curve.  An arc must also turn by at least
``min_sweep_deg`` (a flatter one is a line or a free curve).

Directions: angles are measured from the +x axis towards +y in the samples'
own coordinates.  On screen strokes (y growing downwards) an arc that is
counter-clockwise here (``ccw=True``, angles increasing) looks clockwise.

References
----------
L. Chieppa, thesis (2009), 2.6 (knot removal), 4.5 (fit and filter), 4.6 (segments).
G. Taubin, "Estimation of planar curves, surfaces and nonplanar space curves
defined by implicit equations", IEEE PAMI 13 (1991); N. Chernov, *Circular and
linear regression*, CRC 2010, ch. 5 (the Newton form of Taubin's fit).
G. Schwarz, "Estimating the dimension of a model", Ann. Stat. 6 (1978) (BIC).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from .bspline import BSplineCurve, CurveError, row_norms
from .checks import plane_points, real_number

__all__ = [
    "Line",
    "Arc",
    "Circle",
    "BSpline",
    "Primitive",
    "Classification",
    "fit_line",
    "fit_circle",
    "circle_arc",
    "estimate_noise",
    "stroke_tolerance",
    "classify_segment",
    "fit_free_curve",
    "fit_closed_curve",
    "point_distances",
    "VERTICES",
    "TOL_SIGMA",
    "TOL_REL",
    "PARAM_PENALTY",
    "MIN_SWEEP_DEG",
    "SEG_REL",
]

#: Fitting tolerance = TOL_SIGMA times the noise ...
TOL_SIGMA = 4.0
#: ... but at least this fraction of the stroke's bounding-box diagonal.
TOL_REL = 0.025
#: Penalty per parameter of the information criterion (in units of the squared noise).
PARAM_PENALTY = 8.0
#: A segment's tolerance is at least this fraction of its chord (a hand-drawn straight
#: line bows by a few percent of its length).
SEG_REL = 0.05
#: An arc turns by at least this many degrees.
MIN_SWEEP_DEG = 20.0
#: Names of the vertices a constraint can refer to, per primitive type.
VERTICES = {"line": ("start", "end"), "arc": ("start", "end", "center"), "circle": ("center",),
            "bspline": ("start", "end")}

# ---------------------------------------------------------------- primitives


def _pt(p: Any) -> list[float]:
    return [float(p[0]), float(p[1])]


@dataclass(frozen=True)
class Line:
    """A line segment from ``p0`` (vertex ``"start"``) to ``p1`` (``"end"``)."""

    p0: np.ndarray
    p1: np.ndarray
    type = "line"

    def vertex(self, name: str) -> np.ndarray:
        return {"start": self.p0, "end": self.p1}[name]

    def direction(self) -> np.ndarray:
        d = np.asarray(self.p1, float) - np.asarray(self.p0, float)
        n = float(np.hypot(*d))
        return d / n if n > 0 else d

    def tangent(self, name: str) -> np.ndarray:
        """Unit direction of travel at a vertex."""
        return self.direction()

    @property
    def length(self) -> float:
        return float(np.hypot(*(np.asarray(self.p1) - np.asarray(self.p0))))

    def distances(self, X: np.ndarray) -> np.ndarray:
        """Distance of each point to the segment."""
        a, b = np.asarray(self.p0, float), np.asarray(self.p1, float)
        d = b - a
        L2 = float(d @ d)
        t = np.zeros(len(X)) if L2 == 0 else np.clip((X - a) @ d / L2, 0.0, 1.0)
        return row_norms(X - (a + t[:, None] * d))

    def sample(self, n: int = 50) -> np.ndarray:
        t = np.linspace(0.0, 1.0, n)[:, None]
        return (1 - t) * np.asarray(self.p0, float) + t * np.asarray(self.p1, float)

    def to_dict(self) -> dict:
        return {"type": "line", "start": _pt(self.p0), "end": _pt(self.p1)}


@dataclass(frozen=True)
class Arc:
    """A circular arc: ``center``, ``radius``, from ``start_angle`` to ``end_angle``.

    ``ccw`` True: the angle increases from start to end (counter-clockwise with
    y up, clockwise on a y-down screen); the sweep ``end_angle - start_angle`` is
    positive for ``ccw`` and negative otherwise, of magnitude below 2 pi.
    Vertices ``"start"``, ``"end"`` (in drawing order) and ``"center"``.
    """

    center: np.ndarray
    radius: float
    start_angle: float
    end_angle: float
    ccw: bool
    type = "arc"

    def point(self, angle: float) -> np.ndarray:
        c = np.asarray(self.center, float)
        return c + self.radius * np.array([math.cos(angle), math.sin(angle)])

    def vertex(self, name: str) -> np.ndarray:
        if name == "center":
            return np.asarray(self.center, float)
        return self.point(self.start_angle if name == "start" else self.end_angle)

    def tangent(self, name: str) -> np.ndarray:
        a = self.start_angle if name == "start" else self.end_angle
        s = 1.0 if self.ccw else -1.0
        return s * np.array([-math.sin(a), math.cos(a)])

    @property
    def sweep(self) -> float:
        return float(self.end_angle - self.start_angle)

    def distances(self, X: np.ndarray) -> np.ndarray:
        """Distance of each point to the arc (to the nearer end where it lies outside the sweep)."""
        c = np.asarray(self.center, float)
        V = X - c
        ang = np.arctan2(V[:, 1], V[:, 0])
        lo, sw = (self.start_angle, self.sweep) if self.ccw else (self.end_angle, -self.sweep)
        rel = np.mod(ang - lo, 2 * math.pi)
        inside = rel <= sw
        radial = np.abs(row_norms(V) - self.radius)
        ends = np.minimum(row_norms(X - self.vertex("start")), row_norms(X - self.vertex("end")))
        return np.where(inside, radial, ends)

    def sample(self, n: int = 50) -> np.ndarray:
        a = np.linspace(self.start_angle, self.end_angle, n)
        return np.asarray(self.center, float) + self.radius * np.c_[np.cos(a), np.sin(a)]

    def to_dict(self) -> dict:
        mid = 0.5 * (self.start_angle + self.end_angle)
        return {"type": "arc", "center": _pt(self.center), "radius": float(self.radius),
                "start_angle": float(self.start_angle), "end_angle": float(self.end_angle),
                "ccw": bool(self.ccw), "start": _pt(self.vertex("start")), "end": _pt(self.vertex("end")),
                "mid": _pt(self.point(mid))}


@dataclass(frozen=True)
class Circle:
    """A whole circle (vertex ``"center"``)."""

    center: np.ndarray
    radius: float
    type = "circle"

    def vertex(self, name: str) -> np.ndarray:
        return np.asarray(self.center, float)

    def distances(self, X: np.ndarray) -> np.ndarray:
        return np.abs(row_norms(X - np.asarray(self.center, float)) - self.radius)

    def sample(self, n: int = 100) -> np.ndarray:
        a = np.linspace(0.0, 2 * math.pi, n)
        return np.asarray(self.center, float) + self.radius * np.c_[np.cos(a), np.sin(a)]

    def to_dict(self) -> dict:
        return {"type": "circle", "center": _pt(self.center), "radius": float(self.radius)}


@dataclass(frozen=True)
class BSpline:
    """A free curve: a clamped :class:`~sketchwb_core.bspline.BSplineCurve` (vertices ``"start"``, ``"end"``).

    ``closed``: the curve ends where it starts and is twice continuously
    differentiable across that point (it came from a periodic fit); then
    ``periodic_poles`` are the poles of the same curve as a uniform periodic
    cubic B-spline on the knots ``0, 1, ..., m`` (``m`` poles, all knots simple;
    on :math:`[i, i+1)` the poles :math:`i, \\dots, i+3` modulo :math:`m` act, and
    the parameter :math:`u \\in [0, m)` is the clamped curve's :math:`u / m`).
    """

    curve: BSplineCurve
    closed: bool = False
    periodic_poles: np.ndarray | None = None
    type = "bspline"

    def vertex(self, name: str) -> np.ndarray:
        P = self.curve.poles
        return np.asarray(P[0] if name == "start" else P[-1], float)

    def tangent(self, name: str) -> np.ndarray:
        P = np.asarray(self.curve.poles, float)
        d = P[1] - P[0] if name == "start" else P[-1] - P[-2]
        n = float(np.hypot(*d))
        if n == 0:
            u = self.curve.domain[0 if name == "start" else 1]
            d = self.curve(np.array([u]), 1)[0]
            n = float(np.hypot(*d)) or 1.0
        return d / n

    def sample(self, n: int = 400) -> np.ndarray:
        a, b = self.curve.domain
        return self.curve(np.linspace(a, b, n))

    def distances(self, X: np.ndarray) -> np.ndarray:
        return point_distances(X, self.sample(max(400, 40 * self.curve.n_poles)))

    def to_dict(self) -> dict:
        out = {"type": "bspline", "degree": int(self.curve.degree),
               "knots": [float(k) for k in self.curve.knots],
               "poles": [_pt(p) for p in self.curve.poles], "closed": bool(self.closed)}
        if self.periodic_poles is not None:
            m = len(self.periodic_poles)
            out["periodic_poles"] = [_pt(p) for p in self.periodic_poles]
            out["periodic_knots"] = [float(k) for k in range(m + 1)]
        return out


Primitive = Line | Arc | Circle | BSpline


def point_distances(X: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance of each point of ``X`` to a densely sampled polyline."""
    from scipy.spatial import cKDTree

    X = np.asarray(X, float)
    P = np.asarray(polyline, float)
    _, i = cKDTree(P).query(X)
    best = row_norms(X - P[i])
    for j in (i - 1, i):  # the two polyline edges beside the nearest vertex
        ok = (j >= 0) & (j + 1 < len(P))
        jj = np.clip(j, 0, len(P) - 2)
        a, b = P[jj], P[jj + 1]
        d = b - a
        L2 = np.einsum("ij,ij->i", d, d)
        t = np.clip(np.einsum("ij,ij->i", X - a, d) / np.where(L2 > 0, L2, 1.0), 0.0, 1.0)
        e = row_norms(X - (a + t[:, None] * d))
        best = np.where(ok, np.minimum(best, e), best)
    return best


# ---------------------------------------------------------------- fits


def fit_line(X: Any) -> tuple[np.ndarray, np.ndarray]:
    """Total least-squares line: ``(point, unit direction)``.

    The line through the centroid along the principal axis of the points
    (the right singular vector of the largest singular value), which minimises
    the sum of squared perpendicular distances.  The direction points from the
    first point towards the last.

    Examples
    --------
    >>> c, d = fit_line([[0, 0], [1, 1], [2, 2]])
    >>> np.round(c, 6).tolist(), np.round(d, 6).tolist()
    ([1.0, 1.0], [0.707107, 0.707107])
    """
    A = plane_points(X, "fit_line", 2)
    c = A.mean(axis=0)
    _, _, vt = np.linalg.svd(A - c, full_matrices=False)
    d = vt[0]
    if float((A[-1] - A[0]) @ d) < 0:
        d = -d
    return c, d


def line_through(X: np.ndarray) -> Line:
    """The TLS line of ``X`` as a segment between the projections of the first and last point."""
    c, d = fit_line(X)
    return Line(c + float((X[0] - c) @ d) * d, c + float((X[-1] - c) @ d) * d)


def _taubin(X: np.ndarray) -> tuple[np.ndarray, float] | None:
    m = X.mean(axis=0)
    x, y = (X - m).T
    z = x * x + y * y
    Mxx, Myy, Mxy = (x * x).mean(), (y * y).mean(), (x * y).mean()
    Mxz, Myz, Mzz = (x * z).mean(), (y * z).mean(), (z * z).mean()
    Mz = Mxx + Myy
    cov = Mxx * Myy - Mxy * Mxy
    A3 = 4 * Mz
    A2 = -3 * Mz * Mz - Mzz
    A1 = Mzz * Mz + 4 * cov * Mz - Mxz * Mxz - Myz * Myz - Mz**3
    A0 = Mxz * Mxz * Myy + Myz * Myz * Mxx - Mzz * cov - 2 * Mxz * Myz * Mxy + Mz * Mz * cov
    xn, yn = 0.0, 1e300
    for _ in range(50):
        yo = yn
        yn = A0 + xn * (A1 + xn * (A2 + xn * A3))
        if abs(yn) > abs(yo):
            xn = 0.0
            break
        dy = A1 + xn * (2 * A2 + 3 * xn * A3)
        if dy == 0:
            break
        xo = xn
        xn = xo - yn / dy
        if xn == 0 or abs((xn - xo) / xn) < 1e-14:
            break
        if xn < 0:
            xn = 0.0
            break
    det = xn * xn - xn * Mz + cov
    if not math.isfinite(det) or abs(det) < 1e-300:
        return None
    cx = (Mxz * (Myy - xn) - Myz * Mxy) / det / 2
    cy = (Myz * (Mxx - xn) - Mxz * Mxy) / det / 2
    r2 = cx * cx + cy * cy + Mz
    if not (math.isfinite(cx) and math.isfinite(cy) and r2 > 0):
        return None
    return np.array([cx, cy]) + m, math.sqrt(r2)


def fit_circle(X: Any) -> tuple[np.ndarray, float]:
    """Geometric least-squares circle: ``(center, radius)``.

    Taubin's algebraic fit (Chernov's Newton form) as the start, then
    Gauss-Newton / Levenberg-Marquardt on :math:`\\lVert X_k - c\\rVert - r`.

    Raises
    ------
    CurveError
        Fewer than 3 points, or points on a line (no finite circle).

    Examples
    --------
    >>> a = np.linspace(0, 3, 20)
    >>> c, r = fit_circle(np.c_[2 + 5 * np.cos(a), -1 + 5 * np.sin(a)])
    >>> np.round(c, 9).tolist(), round(r, 9)
    ([2.0, -1.0], 5.0)
    """
    A = plane_points(X, "fit_circle", 3)
    ext = float(np.ptp(A, axis=0).max())
    if ext == 0:
        raise CurveError("fit_circle: all points are equal")
    m = A.mean(axis=0)
    U = (A - m) / ext
    start = _taubin(U)
    if start is None or start[1] > 1e6:
        raise CurveError("fit_circle: the points lie on a line (no finite circle fits them)")

    def res(p: np.ndarray) -> np.ndarray:
        return np.hypot(U[:, 0] - p[0], U[:, 1] - p[1]) - p[2]

    def jac(p: np.ndarray) -> np.ndarray:
        dx, dy = U[:, 0] - p[0], U[:, 1] - p[1]
        rr = np.maximum(np.hypot(dx, dy), 1e-300)
        return np.c_[-dx / rr, -dy / rr, -np.ones(len(U))]

    p0 = np.r_[start[0], start[1]]
    sol = least_squares(res, p0, jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=200)
    p = sol.x if np.all(np.isfinite(sol.x)) and sol.x[2] > 0 else p0
    if abs(p[2]) > 1e6:
        raise CurveError("fit_circle: the points lie on a line (no finite circle fits them)")
    return m + ext * p[:2], float(ext * abs(p[2]))


def circle_arc(X: np.ndarray, center: np.ndarray, radius: float) -> Arc:
    """The arc of the circle ``(center, radius)`` swept by the points ``X`` in their order."""
    V = np.asarray(X, float) - center
    ang = np.unwrap(np.arctan2(V[:, 1], V[:, 0]))
    a0, a1 = float(ang[0]), float(ang[-1])
    if abs(a1 - a0) >= 2 * math.pi:
        a1 = a0 + math.copysign(2 * math.pi - 1e-9, a1 - a0)
    return Arc(np.asarray(center, float), float(radius), a0, a1, bool(a1 >= a0))


def estimate_noise(points: np.ndarray, curve: BSplineCurve, params: np.ndarray) -> float:
    """Robust noise level of a stroke: 1.4826 x MAD of the normal residuals to its filtered curve.

    ``params`` are the samples' parameters on ``curve`` (chord lengths for
    :func:`sketchwb_core.fitting.fit_stroke`).  0 for exact samples.
    """
    X = np.asarray(points, float)
    P = curve(params)
    D = curve(params, 1)
    n = row_norms(D)
    N = np.c_[-D[:, 1], D[:, 0]] / np.where(n > 0, n, 1.0)[:, None]
    e = np.einsum("ij,ij->i", X - P, N)
    return float(1.4826 * np.median(np.abs(e - np.median(e))))


def stroke_tolerance(noise: float, diagonal: float, tol_sigma: float = TOL_SIGMA, tol_rel: float = TOL_REL) -> float:
    """The fitting tolerance :math:`\\max(k_\\sigma \\sigma, \\rho D)` (module doc)."""
    tol_sigma = real_number(tol_sigma, "tol_sigma", 0.0)
    tol_rel = real_number(tol_rel, "tol_rel", 0.0)
    tau = max(tol_sigma * float(noise), tol_rel * float(diagonal))
    if not tau > 0:
        raise CurveError("the fitting tolerance is 0: give tol_rel > 0 or a stroke with a size")
    return tau


# ---------------------------------------------------------------- free curves


def fit_free_curve(X: np.ndarray, tol: float, max_seconds: float = 2.0) -> BSplineCurve:
    """Thesis fit + tremor filter of the samples, then knot removal to the fewest poles within ``tol``.

    The end points stay those of the filtered fit (C0 knot removal).
    """
    from .fitting import fit_stroke
    from .knot_removal import remove_knots
    from .segmentation import stroke_level
    from .smoothing import tremor_filter

    X = np.asarray(X, float)
    fit = fit_stroke(X, level=stroke_level(X))
    curve, _ = tremor_filter(fit)
    if curve.n_poles <= 4:
        return curve
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = remove_knots(curve, tol=0.5 * tol, continuity="C0", max_seconds=max_seconds)
    return res.curve


def _periodic_matrix(u: np.ndarray, m: int) -> np.ndarray:
    """Basis of the uniform periodic cubic B-spline with ``m`` poles at ``u`` in [0, 1)."""
    from scipy.interpolate import BSpline as SciBSpline

    t = np.arange(-3, m + 4, dtype=float)
    x = np.mod(u, 1.0) * m
    B = SciBSpline.design_matrix(np.clip(x, 0.0, m - 1e-12), t, 3).toarray()  # m + 3 columns
    out = B[:, :m].copy()
    out[:, :3] += B[:, m:m + 3]
    return out


def _clamped_from_periodic(Q: np.ndarray) -> BSplineCurve:
    """The clamped cubic on [0, 1] equal to the periodic uniform cubic with poles ``Q``.

    On one period the periodic curve is a cubic spline with simple knots at the
    whole numbers, so the least-squares fit onto the clamped knots reproduces it exactly.
    """
    from scipy.interpolate import BSpline as SciBSpline
    from scipy.interpolate import make_lsq_spline

    m = len(Q)
    spl = SciBSpline(np.arange(-3, m + 4, dtype=float), np.r_[Q, Q[:3]], 3)
    grid = np.linspace(0.0, m, 8 * m + 1)
    knots = np.r_[[0.0] * 4, np.arange(1, m, dtype=float), [float(m)] * 4]
    ls = make_lsq_spline(grid, spl(grid), knots, k=3)
    poles = np.array(ls.c)
    poles[-1] = poles[0]  # the same point, also in the last bit
    return BSplineCurve(3, knots / m, poles)


def fit_closed_curve(X: np.ndarray, tol: float, max_poles: int = 64) -> tuple[BSplineCurve, np.ndarray]:
    """Closed free curve: the periodic uniform cubic B-spline with the fewest poles within ``tol``.

    Least squares on chord-length parameters of the closed polygon of ``X``
    (its first and last point coincide); the pole count grows from 4 until
    every sample lies within ``tol``, at most ``max_poles``.  Returns the
    clamped form (start = end, C2 across) and the periodic poles.
    """
    X = np.asarray(X, float)
    if np.allclose(X[0], X[-1]):
        X = X[:-1]
    s = np.r_[0.0, np.cumsum(row_norms(np.diff(np.r_[X, X[:1]], axis=0)))]
    u = s[:-1] / s[-1]
    best = None
    for m in range(4, min(max_poles, len(X) // 2) + 1):
        B = _periodic_matrix(u, m)
        Q, *_ = np.linalg.lstsq(B, X, rcond=None)
        err = float(row_norms(B @ Q - X).max())
        best = Q
        if err <= tol:
            break
    if best is None:
        raise CurveError(f"a closed free curve needs at least 8 samples, got {len(X)}")
    return _clamped_from_periodic(best), best


# ---------------------------------------------------------------- classification


@dataclass(frozen=True)
class Classification:
    """The winning primitive of a segment and the numbers behind the choice.

    ``scores`` and ``max_residuals`` map each candidate type tried to its score
    :math:`S_M` and largest distance; ``admissible`` lists the types within the tolerance.
    """

    primitive: Any
    scores: dict
    max_residuals: dict
    admissible: tuple
    tolerance: float = 0.0


def _score(d: np.ndarray, k: int, sigma: float, weight: float) -> float:
    return float(np.mean(d * d) / sigma**2 + weight * k) if len(d) else weight * k


def classify_segment(
    X: Any,
    tol: float,
    *,
    tol_sigma: float = TOL_SIGMA,
    param_penalty: float = PARAM_PENALTY,
    min_sweep_deg: float = MIN_SWEEP_DEG,
    seg_rel: float = SEG_REL,
    allow_free: bool = True,
    fit_points: np.ndarray | None = None,
) -> Classification:
    """Classify the samples of one segment as a line, an arc or a free curve (module doc).

    Parameters
    ----------
    X : array_like (n, 2)
        The segment's samples in drawing order (the free curve is fitted on them).
    tol : float
        The stroke's fitting tolerance :math:`\\tau` (:func:`stroke_tolerance`).
    tol_sigma : float
        :math:`k_\\sigma`; the score's noise is :math:`\\tau / k_\\sigma`.
    param_penalty : float
        :math:`\\lambda`, the penalty per parameter.
    min_sweep_deg : float
        Smallest turn of an arc, degrees.
    seg_rel : float
        The segment's tolerance is at least this fraction of its chord
        (:math:`\\tau_s = \\max(\\tau, \\text{seg\\_rel}\\,|X_{n-1} - X_0|)`).
    allow_free : bool
        Whether a free curve may be chosen (needs at least 8 samples).
    fit_points : array_like, optional
        The samples the line and arc are fitted and measured on (default
        ``X``): the pipeline leaves out the rounded ends next to corners.

    Examples
    --------
    >>> t = np.linspace(0, 1, 40)
    >>> classify_segment(np.c_[10 * t, 0.05 * np.sin(np.pi * t)], tol=0.2).primitive.type
    'line'
    >>> a = np.linspace(0, 2, 40)
    >>> classify_segment(np.c_[np.cos(a), np.sin(a)], tol=0.02).primitive.type
    'arc'
    """
    A = plane_points(X, "classify_segment", 2)
    F = A if fit_points is None else plane_points(fit_points, "classify_segment", 2)
    tol = real_number(tol, "tol", 0.0)
    if tol == 0:
        raise CurveError("classify_segment: the tolerance must be > 0")
    tol = max(tol, real_number(seg_rel, "seg_rel", 0.0) * float(np.hypot(*(A[-1] - A[0]))))
    ks = real_number(tol_sigma, "tol_sigma", 1e-12)
    sigma = tol / ks
    weight = real_number(param_penalty, "param_penalty", 0.0)
    sweep_min = math.radians(real_number(min_sweep_deg, "min_sweep_deg", 0.0, 360.0))
    cands: dict[str, tuple[Any, np.ndarray, int]] = {}
    line = line_through(A)
    c, dvec = fit_line(F)
    dl = np.abs((F - c) @ np.array([-dvec[1], dvec[0]]))
    line = Line(c + float((A[0] - c) @ dvec) * dvec, c + float((A[-1] - c) @ dvec) * dvec)
    cands["line"] = (line, dl, 2)
    if len(F) >= 3:
        try:
            cen, r = fit_circle(F)
        except CurveError:
            cen = None
        if cen is not None:
            arc = circle_arc(A, cen, r)
            if abs(arc.sweep) >= sweep_min:
                cands["arc"] = (arc, np.abs(row_norms(F - cen) - r), 3)
    simple = [k for k, (_, d, _) in cands.items() if len(d) and float(d.max()) <= tol]
    never = bool(simple) and ks**2 + 3 * weight < 8 * weight  # an admissible line/arc always wins
    if allow_free and len(A) >= 8 and not never:
        try:
            curve = fit_free_curve(A, tol)
            cands["bspline"] = (BSpline(curve), point_distances(F, BSpline(curve).sample(400)), 2 * curve.n_poles)
        except CurveError:
            pass
    scores = {k: _score(d, n, sigma, weight) for k, (_, d, n) in cands.items()}
    maxres = {k: float(d.max()) if len(d) else 0.0 for k, (_, d, _) in cands.items()}
    adm = tuple(k for k in cands if maxres[k] <= tol or k == "bspline")
    pool = adm or tuple(cands)
    best = min(pool, key=lambda k: scores[k])
    return Classification(cands[best][0], scores, maxres, adm, tol)
