"""Exact splitting at feature points and local smoothing of one segment (thesis 4.6, 4.7, ch. 5).

After the segmentation the user accepts a list of parameters; the curve is
cut there into clamped B-spline segments and each segment can be simplified
on its own ("local simplification", thesis ch. 5) at a fractional level with
C0 or C1 continuity to its neighbours.

Splitting (exact)
-----------------
:func:`split_curve` inserts every split parameter :math:`u^*` until it has
multiplicity :math:`p` (Boehm's knot insertion, The NURBS Book A5.1):

.. math::

    Q_i = \\alpha_i P_i + (1 - \\alpha_i) P_{i-1}, \\qquad
    \\alpha_i = \\frac{u^* - t_i}{t_{i+p} - t_i},

which changes the representation, not the curve; the pole at
:math:`u^*` is then the curve point :math:`C(u^*)`, and the knot vector and
the poles are cut there.  Segment :math:`i` keeps the original parameter range
:math:`[u_i, u_{i+1}]`, so :math:`S_i(u) = C(u)` on it exactly (up to
rounding), consecutive segments share their join pole (C0), and since the
original curve's derivatives are continuous at the (simple) interior
parameters, :math:`S_i'(u_{i+1}) = S_{i+1}'(u_{i+1})` in the common
parametrisation.  Rational curves are split in homogeneous coordinates.

Smoothing one segment
---------------------
:func:`smooth_segment` refits the segment onto a uniform level curve on its
own range and decomposes it (:meth:`sketchwb_core.multires.Multiresolution.of_curve`:
the L2 projection that keeps its end points and end derivatives exactly; its
deviation is reported), and takes the
fractional level :math:`L = j + t`,
:math:`f^{j+t} = (1 - t) P^{j+1} c^j + t\\, c^{j+1}` (thesis 4.5), where
:math:`c^j, c^{j+1}` are the L2-nearest level poles meeting the end
conditions (:func:`sketchwb_core.multires.constrain_ends`, thesis 4.7).  The end
conditions are taken from the *neighbours*, not from the segment itself
(:func:`join_conditions`):

* ``"C0"``: the segment starts at the previous segment's end point and ends at
  the next one's start point.  Both are poles, so the joins stay joined
  exactly (the same floating-point numbers).
* ``"C1"``: also the derivative at each join equals the neighbour's derivative
  there, in the common parametrisation (the segment keeps its range
  :math:`[u_i, u_{i+1}]`): :math:`\\tilde S_i'(u_i) = S_{i-1}'(u_i)` and
  :math:`\\tilde S_i'(u_{i+1}) = S_{i+1}'(u_{i+1})`, vectors equal up to
  rounding, hence the same tangent direction and speed.  If a neighbour was
  smoothed with C0 before, its new tangent is the one shared.

At the two ends of the whole curve (no neighbour) the segment keeps its own
end point (C0) and end derivative (C1).  Both conditions are linear in the
poles, so the fractional combination of two constrained levels meets them too.

References
----------
L. Chieppa, thesis (2009), 4.5-4.7 and ch. 5 (figures 5.12-5.14).
L. Piegl, W. Tiller, The NURBS Book, 2nd ed., Springer 1997, A5.1 (knot insertion).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError, bounding_diagonal, require_finite, row_norms, uniform_knots
from .checks import real_number, whole_number
from .distance_estimate import estimate_parametric_distance
from .knot_insertion import from_homogeneous, homogeneous, insert_knot
from .multires import CONTINUITY_ORDER, Multiresolution, constrain_ends, parse_continuity

__all__ = [
    "insert_knot",
    "split_curve",
    "join_segments",
    "smooth_segment",
    "segment_level",
    "join_conditions",
    "SegmentSmoothing",
    "JOIN_TOL",
    "MIN_SEPARATION",
]

#: Segments meet when their join points differ by less than this fraction of their extent.
JOIN_TOL = 1e-9
#: Split parameters closer than this fraction of the range are refused.
MIN_SEPARATION = 1e-9


def _check_params(curve: BSplineCurve, params: Any) -> np.ndarray:
    try:
        u = np.array(params, dtype=float).ravel()
    except (TypeError, ValueError):
        raise CurveError(f"split parameters must be numbers, got {params!r}") from None
    if not np.all(np.isfinite(u)):
        raise CurveError("split parameters must be finite")
    a, b = curve.domain
    bad = u[(u <= a) | (u >= b)]
    if bad.size:
        raise CurveError(
            f"split parameters must lie strictly inside the curve's range ({a:g}, {b:g}); got {bad[0]:g}"
        )
    u = np.sort(u)
    gaps = np.diff(np.r_[a, u, b])
    if np.any(gaps <= MIN_SEPARATION * (b - a)):
        i = int(np.argmin(gaps))
        raise CurveError(f"split parameters must be distinct and apart from the ends; two are {gaps[i]:.3g} apart")
    return u


def split_curve(curve: BSplineCurve, params: Sequence[float]) -> list[BSplineCurve]:
    """Cut ``curve`` at ``params`` into ``len(params) + 1`` exact segments.

    Parameters
    ----------
    curve : BSplineCurve
        Any clamped curve (rational ones too).
    params : sequence of float
        Distinct parameters strictly inside the curve's range, any order
        (e.g. :attr:`sketchwb_core.segmentation.Segmentation.params`).

    Returns
    -------
    list of BSplineCurve
        Segment ``i`` on ``[u_i, u_{i+1}]`` (with ``u_0, u_{k+1}`` the range
        ends), equal to ``curve`` there; consecutive segments share their join
        pole.

    Raises
    ------
    CurveError
        For what is not a curve, and for parameters that are not finite
        numbers, lie outside ``(a, b)`` or are not distinct.

    Notes
    -----
    Each parameter is inserted until it has multiplicity ``p`` (Boehm's knot
    insertion, module doc): the representation changes, not the curve.

    References
    ----------
    L. Chieppa, thesis (2009), 4.6 (splitting at the feature points).
    L. Piegl, W. Tiller, The NURBS Book, 2nd ed., 1997, A5.1.

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve, uniform_knots
    >>> c = BSplineCurve(3, uniform_knots(4), [[0, 0], [1, 2], [2, -1], [3, 2], [4, 0], [5, 1], [6, 0]])
    >>> [s.domain for s in split_curve(c, [0.3, 0.6])]
    [(0.0, 0.3), (0.3, 0.6), (0.6, 1.0)]
    """
    if not isinstance(curve, BSplineCurve):
        raise CurveError(f"split_curve takes a BSplineCurve, got {type(curve).__name__}")
    u = _check_params(curve, params)
    p = curve.degree
    work = curve
    for x in u:
        work = insert_knot(work, float(x), p - int(np.count_nonzero(work.knots == x)))
    t = np.array(work.knots)
    Pw = homogeneous(work)
    rational = curve.weights is not None
    # now each split value x appears exactly p times, from index f on; the
    # pole Pw[f - 1] is the curve point at x
    firsts = [int(np.searchsorted(t, x, side="left")) for x in u]
    out = []
    lo_knots, lo_pole = t[: p + 1], 0  # the segment's start: knots before its interior
    lo_next = p + 1  # first interior knot of the current segment
    for x, f in zip(u, firsts):
        knots = np.r_[lo_knots, t[lo_next:f], np.full(p + 1, x)]
        out.append(from_homogeneous(p, knots, Pw[lo_pole:f], rational))
        lo_knots, lo_pole, lo_next = np.full(p + 1, x), f - 1, f + p
    knots = np.r_[lo_knots, t[lo_next:]]
    out.append(from_homogeneous(p, knots, Pw[lo_pole:], rational))
    return out


def _extent(segments: Sequence[BSplineCurve]) -> float:
    return bounding_diagonal(np.vstack([s.poles for s in segments]))


def _check_chain(segments: Sequence[BSplineCurve]) -> list[BSplineCurve]:
    segs = list(segments)
    if not segs:
        raise CurveError("no segments given")
    for i, s in enumerate(segs):
        if not isinstance(s, BSplineCurve):
            raise CurveError(f"segment {i} is not a BSplineCurve but {type(s).__name__}")
    tol = JOIN_TOL * max(_extent(segs), 1e-300)
    for i in range(len(segs) - 1):
        a, b = segs[i], segs[i + 1]
        if a.dim != b.dim:
            raise CurveError(f"segments {i} and {i + 1} have different dimensions")
        gap = float(row_norms((a(a.domain[1]) - b(b.domain[0]))[None, :])[0])
        if gap > tol:
            raise CurveError(f"segments {i} and {i + 1} do not meet: their join points are {gap:.3g} apart")
        if abs(a.domain[1] - b.domain[0]) > MIN_SEPARATION * max(1.0, abs(a.domain[1])):
            raise CurveError(
                f"segments {i} and {i + 1} do not share a parameter: {a.domain[1]:g} and {b.domain[0]:g}"
            )
    return segs


def join_segments(segments: Sequence[BSplineCurve]) -> BSplineCurve:
    """One curve from consecutive segments (knots of multiplicity ``p`` at the joins).

    The segments must be polynomial, of one degree, meet (within
    :data:`JOIN_TOL`) and have consecutive parameter ranges, as those of
    :func:`split_curve` and :func:`smooth_segment`.
    """
    segs = [s.require_polynomial("joining segments") for s in _check_chain(segments)]
    p = segs[0].degree
    if any(s.degree != p for s in segs):
        raise CurveError(f"segments of different degrees cannot be joined: {[s.degree for s in segs]}")
    knots = [segs[0].knots[:-1]]
    poles = [segs[0].poles]
    for s in segs[1:]:
        knots.append(s.knots[p + 1 : -1] if s is not segs[-1] else s.knots[p + 1 :])
        poles.append(s.poles[1:])
    if len(segs) == 1:
        return segs[0]
    # joins: p copies of each join value (the left segment's last p knots plus nothing more)
    t = np.concatenate(knots)
    return BSplineCurve(p, t, np.vstack(poles))


@dataclass(frozen=True, eq=False)
class SegmentSmoothing:
    """Result of :func:`smooth_segment` (``deviation``: see there)."""

    segments: tuple[BSplineCurve, ...]
    index: int
    level: float
    continuity: str
    finest_level: int
    refit_deviation: float
    deviation: float


def segment_level(segment: BSplineCurve) -> int:
    """Finest level of the segment's refit (the top of its level slider)."""
    return Multiresolution.of_curve(segment.require_polynomial("segment smoothing")).multires.finest


def join_conditions(
    segs: Sequence[BSplineCurve], i: int, r: int
) -> tuple[np.ndarray, np.ndarray]:
    """End conditions of segment ``i`` taken from its neighbours (module doc).

    Parameters
    ----------
    segs : sequence of BSplineCurve
        Consecutive, joined segments.
    i : int
        The segment.
    r : int
        Highest derivative kept: 0 (C0) or 1 (C1).

    Returns
    -------
    (ndarray, ndarray)
        ``left`` and ``right``, each ``(r + 1, d)``: the join point and the
        derivatives 1..r there, from the previous and the next segment (the
        segment's own at the ends of the chain), scaled to the segment's range
        as ``[0, 1]`` (:math:`h^d S^{(d)}`, ``h`` its length), as
        :func:`sketchwb_core.multires.constrain_ends` takes them.
    """
    seg = segs[i]
    a, b = seg.domain
    h = b - a
    if i > 0:
        nb = segs[i - 1]
        left = [nb.poles[-1]] + [nb(nb.domain[1], d) for d in range(1, r + 1)]
    else:
        left = [seg.poles[0]] + [seg(a, d) for d in range(1, r + 1)]
    if i + 1 < len(segs):
        nb = segs[i + 1]
        right = [nb.poles[0]] + [nb(nb.domain[0], d) for d in range(1, r + 1)]
    else:
        right = [seg.poles[-1]] + [seg(b, d) for d in range(1, r + 1)]
    scale = h ** np.arange(r + 1)[:, None]
    return scale * np.array(left, dtype=float), scale * np.array(right, dtype=float)


def smooth_segment(
    segments: Sequence[BSplineCurve], index: int, level: float, continuity: str = "C0"
) -> SegmentSmoothing:
    """Smooth segment ``index`` at the real ``level``, joined C0 or C1 to its neighbours.

    Parameters
    ----------
    segments : sequence of BSplineCurve
        Consecutive, joined segments (:func:`split_curve`); polynomial.
    index : int
        The segment to smooth; the others are returned unchanged.
    level : float
        Real level in ``[0, n]``, ``n`` = :func:`segment_level` of the
        segment (the finest level of its refit; ``n`` leaves it as refitted).
    continuity : {"C0", "C1"}
        What is kept at the joins (module doc).

    Returns
    -------
    SegmentSmoothing
        The new segments, the refit's level and deviation, and the deviation
        of the smoothed segment from the original one: the largest distance at
        equal parameters (a dense-sample estimate), an upper bound of the
        geometric (Hausdorff) distance.

    Raises
    ------
    CurveError
        For segments that do not meet, rational segments, an index out of
        range, a continuity other than C0/C1, a level outside ``[0, n]``.

    Notes
    -----
    .. math::

        \\tilde S_i = (1 - t)\\, P^{j+1} c^j + t\\, c^{j+1}, \\qquad L = j + t,

    with :math:`c^j` the L2-nearest level-:math:`j` poles whose end
    conditions are the neighbours' (:func:`join_conditions`).

    References
    ----------
    L. Chieppa, thesis (2009), 4.5, 4.7 and ch. 5 (local simplification,
    figures 5.12-5.14).

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.fitting import fit_stroke
    >>> t = np.linspace(0.0, 1.0, 300)
    >>> stroke = fit_stroke(np.c_[t, np.abs(np.sin(3 * t))], level=5).curve
    >>> segs = split_curve(stroke, [0.4, 0.7])
    >>> out = smooth_segment(segs, 1, 1.5, "C1")
    >>> out.segments[1].n_poles, out.segments[1].domain
    (7, (0.4, 0.7))
    >>> bool(np.array_equal(out.segments[1].poles[0], segs[0].poles[-1]))   # joined exactly
    True
    """
    segs = _check_chain(segments)
    i = whole_number(index, "segment index", 0, len(segs) - 1)
    cont = parse_continuity(continuity)
    if cont not in ("C0", "C1"):
        raise CurveError(f"a segment is smoothed with C0 or C1 continuity to its neighbours, got {continuity!r}")
    r = CONTINUITY_ORDER[cont]
    seg = segs[i].require_polynomial("segment smoothing")
    for k in (i - 1, i + 1):
        if 0 <= k < len(segs):
            segs[k].require_polynomial("segment smoothing")
    dec = Multiresolution.of_curve(seg)
    mr = dec.multires
    L = real_number(level, "level", 0, mr.finest)
    left, right = join_conditions(segs, i, r)
    j = math.floor(L)
    t = L - j
    cj = constrain_ends(mr.levels[j], j, r, left, right)
    if t == 0.0:
        k, poles = j, cj
    else:
        cj1 = constrain_ends(mr.levels[j + 1], j + 1, r, left, right)
        k, poles = j + 1, (1.0 - t) * (fb.refinement_matrix(j + 1) @ cj) + t * cj1
    # the end poles are the join points exactly (the combination may round them)
    poles = np.array(poles)
    poles[0], poles[-1] = left[0], right[0]
    a, b = seg.domain
    new = BSplineCurve.construct_fast(3, uniform_knots(2**k, 3, a, b), require_finite(poles, "the smoothed segment"))
    out = list(segs)
    out[i] = new
    return SegmentSmoothing(
        segments=tuple(out),
        index=i,
        level=L,
        continuity=cont,
        finest_level=mr.finest,
        refit_deviation=dec.refit_deviation,
        deviation=estimate_parametric_distance(new, seg),
    )
