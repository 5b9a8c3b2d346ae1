"""Knot insertion (Boehm's algorithm) for curves of any degree.

Inserting a knot never changes a curve: the new poles are convex combinations
of the old ones (The NURBS Book, eq. 5.15, algorithm A5.1).  Inserting
:math:`\\bar u \\in [u_k, u_{k+1})` once into a degree-:math:`p` curve gives

.. math::

    Q_i = \\alpha_i P_i + (1 - \\alpha_i) P_{i-1}, \\qquad
    \\alpha_i = \\begin{cases} 1 & i \\le k - p \\\\
    \\dfrac{\\bar u - u_i}{u_{i+p} - u_i} & k - p + 1 \\le i \\le k \\\\
    0 & i \\ge k + 1 \\end{cases}

Rational curves are handled in homogeneous coordinates :math:`(w P, w)`.
Knot removal uses this module as its exact inverse: a knot that was inserted
can be removed again without error, and re-inserting a removed knot writes the
new curve on the old knot vector, which is how the error of a removal step is
bounded (see :mod:`sketchwb_core.tiller`).

References
----------
L. Piegl, W. Tiller, *The NURBS Book*, 2nd ed., Springer 1997, 5.2 (A5.1).
W. Boehm, "Inserting new knots into B-spline curves", CAD 12 (1980) 199-201.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np

from .bspline import BSplineCurve, CurveError, homogeneous_scale
from .checks import real_number, whole_number

__all__ = ["insert_knot", "refine_knots", "insert_once", "homogeneous", "from_homogeneous"]


def homogeneous(curve: BSplineCurve) -> np.ndarray:
    """Poles in homogeneous form ``(w x, w y[, w z], w)``; plain poles for a polynomial curve.

    Weights far from 1 (or whose products with the poles would overflow) are
    first divided by a common power of two (:func:`~sketchwb_core.bspline.homogeneous_scale`):
    the same curve, with every product finite."""
    if curve.weights is None:
        return np.array(curve.poles)
    w = np.asarray(curve.weights)[:, None]
    s = homogeneous_scale(curve.weights, curve.poles)
    if s != 1.0:
        w = w / s
    return np.hstack([curve.poles * w, w])


def from_homogeneous(degree: int, knots: np.ndarray, pw: np.ndarray, rational: bool) -> BSplineCurve:
    """Inverse of :func:`homogeneous` (trusted path, no validation)."""
    if not rational:
        return BSplineCurve.construct_fast(degree, knots, pw)
    w = pw[:, -1]
    return BSplineCurve.construct_fast(degree, knots, pw[:, :-1] / w[:, None], w)


def insert_once(p: int, t: np.ndarray, pw: np.ndarray, u: float) -> tuple[np.ndarray, np.ndarray]:
    """One insertion of ``u`` (A5.1) on raw arrays: knots ``t``, (homogeneous) poles ``pw``.

    No checks (a trusted path for :func:`insert_knot` and for the removal
    bounds of :mod:`sketchwb_core.tiller`); returns the new knots and poles.
    """
    # k: the span index with t[k] <= u < t[k+1] (u at the right end belongs to the last span)
    k = int(np.searchsorted(t, u, side="right") - 1)
    k = min(k, t.size - p - 2)
    n = pw.shape[0]
    q = np.empty((n + 1, pw.shape[1]))
    q[: k - p + 1] = pw[: k - p + 1]
    q[k + 1 :] = pw[k:]
    for i in range(k - p + 1, k + 1):
        a = (u - t[i]) / (t[i + p] - t[i])
        q[i] = a * pw[i] + (1.0 - a) * pw[i - 1]
    return np.insert(t, k + 1, u), q


def insert_knot(curve: BSplineCurve, u: float, times: int = 1) -> BSplineCurve:
    """The same curve with the knot ``u`` inserted ``times`` times.

    Parameters
    ----------
    curve : BSplineCurve
        Any curve, rational or not, of any degree.
    u : float
        A parameter strictly inside the domain.
    times : int
        How many copies to insert; the multiplicity of ``u`` may not exceed the
        degree afterwards.

    Returns
    -------
    BSplineCurve
        The same curve (up to rounding) with ``times`` more poles.

    Raises
    ------
    CurveError
        When ``u`` is not a finite number strictly inside the domain,
        ``times`` is not a whole number ``>= 0``, or the multiplicity would
        exceed the degree.

    Notes
    -----
    Boehm's algorithm (The NURBS Book A5.1, module doc).  Thesis 2.6 uses it
    backwards: a removal is bounded by re-inserting the removed knot
    (:mod:`sketchwb_core.tiller`), and an inserted knot is removed exactly.

    Examples
    --------
    >>> import numpy as np
    >>> c = BSplineCurve(3, [0, 0, 0, 0, 1, 1, 1, 1], [[0, 0], [1, 1], [2, -1], [3, 0]])
    >>> d = insert_knot(c, 0.3)
    >>> d.n_poles, bool(np.allclose(d(np.linspace(0, 1, 9)), c(np.linspace(0, 1, 9))))
    (5, True)
    """
    a, b = curve.domain
    u = real_number(u, "the knot to insert")
    if not a < u < b:
        raise CurveError(f"a knot can only be inserted inside the domain ({a:g}, {b:g}); got {u!r}")
    times = whole_number(times, "times", minimum=0)
    p = curve.degree
    have = int(np.count_nonzero(curve.knots == u))
    if have + times > p:
        raise CurveError(
            f"inserting {u:g} {times} time(s) would give multiplicity {have + times} > degree {p}"
        )
    t = np.array(curve.knots)
    pw = homogeneous(curve)
    for _ in range(times):
        t, pw = insert_once(p, t, pw, u)
    return from_homogeneous(p, t, pw, curve.weights is not None)


def refine_knots(curve: BSplineCurve, new_knots: Iterable[float]) -> BSplineCurve:
    """The same curve with every value of ``new_knots`` inserted (repeats allowed)."""
    out = curve
    for u in sorted(float(x) for x in new_knots):
        out = insert_knot(out, u)
    return out
