"""Headless editing state of the freehand sketching tool (thesis ch. 5).

The thesis's interface (ch. 5, figure 5.1): the designer draws with a tablet
pen; the stroke is fitted and filtered (4.5), feature points are proposed
(4.6), the stroke is split there, and each piece can be simplified on its own
at a fractional multiresolution level with C0 or C1 continuity to its
neighbours (4.7, figures 5.12-5.14); tablet keys make the curve coarser or
finer, "with the possibility of unlimited undo", and touch sliders set the
level.  This module is that state, without any GUI, so that it can be tested:

* :class:`StrokeModel` - one recorded stroke, analysed once: samples (with
  times and pressure when given), closing of nearly closed strokes
  (:func:`close_points`, after the pen hooks at the ends,
  :func:`sketchwb_core.segmentation.end_hooks`, are left out when the stroke
  then closes), :func:`sketchwb_core.segmentation.segment_stroke` (fit,
  tremor filter, segmentation), the exact split (:func:`sketchwb_core.splitting.split_curve`)
  and, per segment, the refit and its multiresolution decomposition (cached),
  so that a slider step costs a constrained solve of a few poles.
* :class:`StrokeState` - what the user chose for one stroke: the accepted
  split parameters, a real level and a continuity (``"C0"``/``"C1"``) per
  segment, and the last whole-stroke level.  Immutable.
* :class:`SketchSession` - the strokes drawn while the command runs and an
  undo/redo history of their states: every edit (new stroke, level, coarser,
  finer, continuity, removed split point, deleted stroke) is one step;
  undo and redo are unlimited.

Smoothing a segment (same construction as :func:`sketchwb_core.splitting.smooth_segment`,
cached): segment :math:`S_i` on :math:`[u_i, u_{i+1}]` is refitted onto a
uniform level curve and decomposed (:meth:`sketchwb_core.multires.Multiresolution.of_curve`),
and taken at the real level :math:`L = j + t`:

.. math::

    f^{j+t} = (1 - t)\\,P^{j+1} c^j + t\\, c^{j+1},

where :math:`c^j` are the L2-nearest level-:math:`j` poles whose end point
(C0) and end derivative (C1) are fixed (:func:`stroke_join_conditions`): the
end points are those of the *unsmoothed* neighbours at the joins (the split
curve's own values), so every join point is kept exactly; for C1 at an
interior join both segments take the same derivative, the mean of the split
curve's two one-sided derivatives there (:math:`h^d S^{(d)}` on the segment's
range scaled to [0, 1]; on a curve that is C1 at the join, its derivative), so
the join is tangent-continuous whatever levels are chosen, and a corner of the
stroke (the curve of :func:`sketchwb_core.segmentation.segment_stroke` is
sharp at its corners) is rounded only when both sides ask for C1.  A join with
a C0 segment on either side is only C0: that is how a corner stays sharp.

End tangents of a stroke (C1 at the first or last segment's outer end): the
derivative of the filtered fit at its last sample follows the last wiggle of
the pen, and a coarse level forced onto it loops or hooks.  The end takes
instead a robust derivative, :func:`end_tangent`: the direction of the line
fitted to the last :data:`END_TANGENT_FRACTION` of the stroke's length, at the
curve's mean speed there, and the curve follows that line over that end piece
(:func:`straight_end_poles`): a pen often curls as it lands or lifts, by a turn
too soft for :func:`sketchwb_core.segmentation.end_hooks` to cut, and a fine
level that kept the curl while leaving the end along the line would hook
there.  A closed stroke whose ends meet without a corner (the end directions
within :data:`SEAM_CORNER_DEG`) gives its two ends one shared direction
(:func:`seam_tangent`), so with C1 its closing join is tangent like an interior
one (:meth:`StrokeModel.closing_tangent`).  (Curves that are not pen strokes, such as CAD edges
smoothed by :func:`sketchwb_core.smoothing.smooth` or
:func:`sketchwb_core.splitting.smooth_segment`, keep their exact end
derivatives.)

Whole-stroke level (interpretation): the thesis's slider moves "the
resolution of the curve"; here it sets every segment of the stroke to the same
real level, clipped to each segment's own finest level.  Coarser/finer move
the selected segment's level (or the whole-stroke level) by :data:`LEVEL_STEP`.

References
----------
L. Chieppa, thesis (2009), 4.5-4.7 and ch. 5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Sequence

import numpy as np

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError, row_norms, uniform_knots
from .checks import real_number
from .multires import Multiresolution, constrain_ends
from .segmentation import Segmentation, end_hooks, segment_stroke
from .splitting import join_conditions, split_curve

__all__ = [
    "StrokeModel",
    "StrokeState",
    "SketchSession",
    "close_points",
    "LEVEL_STEP",
    "CLOSE_REL_TOL",
    "CLOSE_RAMP",
    "CONTINUITIES",
    "DEFAULT_CONTINUITY",
    "DEFAULT_LEVEL_DROP",
    "SNAP_REL_TOL",
    "ENDS",
    "END_TANGENT_FRACTION",
    "end_tangent",
    "seam_tangent",
    "seam_turn_deg",
    "stroke_join_conditions",
    "straight_end_poles",
    "SEAM_CORNER_DEG",
]

#: Coarser / finer move a level by this much (thesis: the tablet's left/right keys).
LEVEL_STEP = 0.25
#: A stroke whose end is closer to its start than this fraction of its length is closed.
CLOSE_REL_TOL = 0.08
#: Closing moves the samples of the last CLOSE_RAMP of the length, linearly in arc length.
CLOSE_RAMP = 0.15
CONTINUITIES = ("C0", "C1")
DEFAULT_CONTINUITY = "C0"
#: A new stroke's segments start this many levels below their finest level.
DEFAULT_LEVEL_DROP = 1.0
#: An open stroke's end within this fraction of the longer stroke's length of a free end of an
#: earlier open stroke is snapped onto it (see :meth:`SketchSession.add_stroke`).
SNAP_REL_TOL = CLOSE_REL_TOL
#: Snapping moves the poles of this fraction of the curve next to the snapped end, linearly less.
SNAP_RAMP = 0.15
ENDS = ("start", "end")
#: A C1 end of a stroke takes the direction of the line fitted to this fraction of the
#: stroke's length at that end (at most half of the end segment).
END_TANGENT_FRACTION = 0.05
#: Samples per span of the curve for the end line fit (at least END_TANGENT_MIN_SAMPLES).
END_TANGENT_SAMPLES = 8
END_TANGENT_MIN_SAMPLES = 16
#: A closed stroke whose end directions (:func:`seam_turn_deg`) differ by this many degrees or
#: more has a corner where the pen met itself; else its closing join is tangent with C1.
SEAM_CORNER_DEG = 40.0


def end_tangent(curve: BSplineCurve, end: str, length: float) -> np.ndarray:
    """A robust end derivative of ``curve``: the direction of its last ``length`` of arc length.

    The curve is sampled densely over the part of arc length ``length`` at
    ``end`` (at most half the curve); the direction is that of the total
    least-squares line through the samples (the leading singular vector of the
    centred samples), oriented along the curve towards ``end`` (``"end"``) or
    away from it (``"start"``); its magnitude is the mean speed over that part
    (its arc length over its parameter range), so that the vector has the size
    of the curve's own derivative.  Unlike the derivative at the end point, it
    does not follow the last wiggle of a noisy fit.

    Returns
    -------
    ndarray (d,)
        The derivative vector with respect to the curve's own parameter.

    References
    ----------
    L. Chieppa, thesis (2009), 4.7 (end constraints of the levels).
    """
    if end not in ENDS:
        raise CurveError(f"end must be one of {ENDS}, got {end!r}")
    a, b = curve.domain
    n = max(END_TANGENT_MIN_SAMPLES, END_TANGENT_SAMPLES * curve.n_poles) * 4
    u = np.linspace(a, b, n)
    X = curve(u)
    s = np.r_[0.0, np.cumsum(row_norms(np.diff(X, axis=0)))]
    ell = float(s[-1])
    if ell <= 0:
        return curve(b if end == "end" else a, 1)
    want = min(float(length), 0.5 * ell)
    if end == "end":
        lo = float(np.interp(ell - want, s, u))
        t = np.linspace(lo, b, END_TANGENT_MIN_SAMPLES * 4)
    else:
        hi = float(np.interp(want, s, u))
        t = np.linspace(a, hi, END_TANGENT_MIN_SAMPLES * 4)
    Y = curve(t)
    arc = float(np.sum(row_norms(np.diff(Y, axis=0))))
    span = float(t[-1] - t[0])
    if arc <= 0 or span <= 0:
        return curve(b if end == "end" else a, 1)
    _, _, vt = np.linalg.svd(Y - Y.mean(axis=0), full_matrices=False)
    d = vt[0]
    if float(np.dot(d, Y[-1] - Y[0])) < 0:
        d = -d
    return d * (arc / span)


def seam_tangent(segs: Sequence[BSplineCurve], stroke_length: float) -> np.ndarray:
    """The shared derivative at the seam of a closed stroke: the mean of the two
    ends' :func:`end_tangent` over :data:`END_TANGENT_FRACTION` of ``stroke_length``
    (derivatives with respect to the stroke curve's own parameter)."""
    tail = END_TANGENT_FRACTION * float(stroke_length)
    return 0.5 * (end_tangent(segs[-1], "end", tail) + end_tangent(segs[0], "start", tail))


def seam_turn_deg(segs: Sequence[BSplineCurve], stroke_length: float) -> float:
    """Degrees between the end directions (:func:`end_tangent`) of a closed stroke's last and
    first segments at their common point: the turn of the closing join."""
    tail = END_TANGENT_FRACTION * float(stroke_length)
    u = end_tangent(segs[-1], "end", tail)
    v = end_tangent(segs[0], "start", tail)
    nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    if nu == 0 or nv == 0:
        return 180.0
    return math.degrees(math.acos(max(-1.0, min(1.0, float(u @ v) / (nu * nv)))))


def stroke_join_conditions(
    segs: Sequence[BSplineCurve], i: int, r: int, stroke_length: float, seam: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """End conditions of segment ``i`` of a pen stroke (see the module doc).

    As :func:`sketchwb_core.splitting.join_conditions` (the join points from
    the neighbours, scaled as :func:`sketchwb_core.multires.constrain_ends`
    takes them), except for C1 (``r = 1``):

    * at an interior join, both segments take the mean of the two one-sided
      derivatives there: the same vector, so the join is tangent, and on a
      curve that is C1 there (no corner) exactly its derivative;
    * at the two ends of the stroke, the derivative is :func:`end_tangent` over
      :data:`END_TANGENT_FRACTION` of ``stroke_length``;
    * with ``seam`` (a closed stroke whose ends meet without a corner), the
      two ends instead take the same vector, :func:`seam_tangent`: the closing
      join is tangent like an interior one.

    References
    ----------
    L. Chieppa, thesis (2009), 4.7 and ch. 5 (C0/C1 joins of local simplification).
    """
    left, right = join_conditions(segs, i, r)
    if r < 1:
        return left, right
    seg = segs[i]
    a, b = seg.domain
    h = b - a
    left, right = np.array(left), np.array(right)
    tail = END_TANGENT_FRACTION * float(stroke_length)
    shared = seam_tangent(segs, stroke_length) if seam and (i == 0 or i + 1 == len(segs)) else None
    if i > 0:
        nb = segs[i - 1]
        left[1] = h * 0.5 * (nb(nb.domain[1], 1) + seg(a, 1))
    else:
        left[1] = h * (shared if shared is not None else end_tangent(seg, "start", tail))
    if i + 1 < len(segs):
        nb = segs[i + 1]
        right[1] = h * 0.5 * (seg(b, 1) + nb(nb.domain[0], 1))
    else:
        right[1] = h * (shared if shared is not None else end_tangent(seg, "end", tail))
    return left, right


def straight_end_poles(poles: np.ndarray, end: str, point: np.ndarray, derivative: np.ndarray,
                       window: float) -> np.ndarray:
    """Poles of a uniform clamped cubic on ``[0, 1]`` whose ``end`` piece is the straight line of the C1 end.

    The line :math:`\\ell(u) = Q + u D` (``point`` :math:`Q`, ``derivative``
    :math:`D`, for ``"start"``; :math:`Q - (1 - u) D` for ``"end"``) is
    reproduced exactly by poles at the Greville abscissae
    :math:`\\xi_k = (t_{k+1} + t_{k+2} + t_{k+3}) / 3`, :math:`P_k = \\ell(\\xi_k)`.
    The poles whose Greville abscissae lie within the parameter ``window`` of
    that end are replaced by those: with the first :math:`k` poles on the
    line the curve is that line on :math:`[0, t_k]` (:math:`k \\ge 4`; the
    window less about a span and a half) and leaves it with continuous
    curvature; at least the first two poles (the C1 conditions: end point and
    end derivative), at most a third of them, so that the rest of the curve
    stays free.  The other poles are kept.

    References
    ----------
    L. Chieppa, thesis (2009), 4.7 (end constraints of the levels).
    """
    if end not in ENDS:
        raise CurveError(f"end must be one of {ENDS}, got {end!r}")
    P = np.array(poles, dtype=float)
    m = P.shape[0]
    if P.ndim != 2 or m < 4:
        raise CurveError(f"straight_end_poles takes the poles of a cubic, shape (m >= 4, d); got {P.shape}")
    t = uniform_knots(m - 3, 3)
    xi = (t[1:m + 1] + t[2:m + 2] + t[3:m + 3]) / 3.0
    k = int(np.count_nonzero(xi <= float(window)))
    k = min(max(k, 2), max(2, m // 3))
    xi = xi[:k]
    Q, D = np.asarray(point, dtype=float), np.asarray(derivative, dtype=float)
    if end == "start":
        P[:k] = Q + xi[:, None] * D
    else:
        P[m - k:] = (Q - xi[:, None] * D)[::-1]
    return P


def close_points(points: Any, rel_tol: float = CLOSE_REL_TOL, ramp: float = CLOSE_RAMP) -> tuple[np.ndarray, bool]:
    """Close a nearly closed stroke: ``(points, closed)``.

    If the gap :math:`g = X_0 - X_{N-1}` is at most ``rel_tol`` times the
    stroke's length :math:`\\ell`, each sample at arc length :math:`s_k` moves by
    :math:`w_k g` with :math:`w_k = \\operatorname{clip}((s_k - (1 - \\rho)\\ell)
    / (\\rho \\ell), 0, 1)`, :math:`\\rho` = ``ramp``: the last sample lands on
    the first, the first :math:`1 - \\rho` of the stroke is untouched, and no
    hook is added.  Otherwise the points come back unchanged.

    ``rel_tol`` is a finite number in ``[0, 1]`` (the gap is never longer
    than the stroke), ``ramp`` one in ``(0, 1]``.
    """
    rel_tol = real_number(rel_tol, "the closing tolerance", 0.0, 1.0)
    ramp = real_number(ramp, "the closing ramp", 0.0, 1.0)
    if ramp == 0.0:
        raise CurveError("the closing ramp must be a finite number in (0, 1], got 0")
    X = np.array(points, dtype=float)
    if X.ndim != 2 or X.shape[0] < 2:
        return X, False
    s = np.r_[0.0, np.cumsum(row_norms(np.diff(X, axis=0)))]
    ell = float(s[-1])
    gap = X[0] - X[-1]
    g = float(row_norms(gap[None, :])[0])
    if ell <= 0 or g > rel_tol * ell:
        return X, False
    if g == 0.0:
        return X, True
    w = np.clip((s - (1.0 - ramp) * ell) / (ramp * ell), 0.0, 1.0)
    X = X + w[:, None] * gap
    X[-1] = X[0]
    return X, True


@dataclass(frozen=True)
class StrokeState:
    """The user's choices for one stroke (immutable; see the module doc)."""

    params: tuple[float, ...]
    levels: tuple[float, ...]
    continuity: tuple[str, ...]
    whole: float | None = None

    @property
    def n_segments(self) -> int:
        return len(self.levels)


class _Piece:
    """One segment of a split: the exact piece, its refit's decomposition and caches."""

    def __init__(self, seg: BSplineCurve):
        self.segment = seg
        dec = Multiresolution.of_curve(seg.require_polynomial("segment smoothing"))
        self.refit_deviation = dec.refit_deviation
        self.mr = dec.multires
        self.finest = self.mr.finest
        self._poles: dict[tuple[int, int], np.ndarray] = {}
        a, b = seg.domain
        X = seg(np.linspace(a, b, 4 * max(seg.n_poles, 64) + 1))
        #: Arc length of the segment (dense polyline estimate).
        self.length = float(np.sum(row_norms(np.diff(X, axis=0))))

    def level_poles(self, j: int, r: int, left: np.ndarray, right: np.ndarray) -> np.ndarray:
        key = (j, r)
        if key not in self._poles:
            self._poles[key] = constrain_ends(self.mr.levels[j], j, r, left, right)
        return self._poles[key]


class StrokeModel:
    """One recorded stroke, analysed once (see the module doc).

    Parameters
    ----------
    points : array_like (N, 2)
        Pen positions in plane coordinates, drawing order.
    times : array_like (N,), optional
        Sample times (any unit; ms from the GUI); feed the segmentation's speed cue.
    pressure : array_like (N,), optional
        Pen pressure, kept with the stroke (not used by the numerics).
    close_tol : float
        See :func:`close_points`, in ``[0, 1]``; 0 disables closing.
    **segment_options
        Passed to :func:`sketchwb_core.segmentation.segment_stroke` (method,
        threshold, level, filter strength; checked there).
    """

    def __init__(self, points: Any, times: Any = None, pressure: Any = None, close_tol: float = CLOSE_REL_TOL,
                 **segment_options: Any):
        X = np.array(points, dtype=float)
        if X.ndim != 2 or X.shape[1] != 2:
            raise CurveError(f"a stroke takes plane points, shape (N, 2); got {X.shape}")
        close_tol = real_number(close_tol, "close_tol", 0.0, 1.0)
        self.raw = X
        self.times = None if times is None else np.array(times, dtype=float).ravel()
        self.pressure = None if pressure is None else np.array(pressure, dtype=float).ravel()
        for name, arr in (("times", self.times), ("pressure", self.pressure)):
            if arr is not None and arr.shape[0] != X.shape[0]:
                raise CurveError(f"{name} must have one value per point ({X.shape[0]}), got {arr.shape[0]}")
        self.points, self.closed = X, False
        times = self.times
        if close_tol > 0:
            # a closed shape is closed without the pen hooks at its ends (they would put a
            # tick at the seam, or keep it from closing); else as drawn
            first, last = end_hooks(X)
            if (first, last) != (0, X.shape[0] - 1):
                Y, closed = close_points(X[first : last + 1], close_tol)
                if closed:
                    self.points, self.closed = Y, True
                    times = None if times is None else times[first : last + 1]
            if not self.closed:
                self.points, self.closed = close_points(X, close_tol)
        self.segmentation: Segmentation = segment_stroke(self.points, times, **segment_options)
        self.curve: BSplineCurve = self.segmentation.curve
        self.proposed: tuple[float, ...] = tuple(float(p) for p in self.segmentation.params)
        self._pieces: dict[tuple[float, ...], list[_Piece]] = {}
        self._smoothed: dict[tuple, BSplineCurve] = {}
        self._conds: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
        #: ``{"start"|"end": (other StrokeModel, "start"|"end")}``: ends snapped onto earlier strokes.
        self.links: dict[str, tuple["StrokeModel", str]] = {}
        #: Length of the recorded polyline.
        self.length = float(np.sum(row_norms(np.diff(X, axis=0))))

    @property
    def curve_length(self) -> float:
        """Arc length of the analysed curve (dense polyline estimate)."""
        if getattr(self, "_curve_length_of", None) is not self.curve:
            a, b = self.curve.domain
            X = self.curve(np.linspace(a, b, 4 * max(self.curve.n_poles, 64) + 1))
            self._curve_length = float(np.sum(row_norms(np.diff(X, axis=0))))
            self._curve_length_of = self.curve
        return self._curve_length

    def end_point(self, end: str) -> np.ndarray:
        """The stroke's first (``"start"``) or last (``"end"``) point: its curve's end pole,
        which every smoothed version keeps exactly."""
        P = self.curve.poles
        return np.array(P[0] if end == "start" else P[-1])

    def pin(self, end: str, point: Any) -> None:
        """Move the curve's ``end`` exactly onto ``point`` (before the stroke is used).

        The end pole moves by :math:`\\delta` = point - end and the next poles by
        :math:`(1 - i/m)\\,\\delta`, :math:`m` = :data:`SNAP_RAMP` of the poles (at least 2): the
        change stays near the end and the end tangent barely turns (a B-spline's poles act locally).
        """
        if end not in ENDS:
            raise CurveError(f"end must be one of {ENDS}, got {end!r}")
        P = np.array(self.curve.poles, dtype=float)
        n = P.shape[0]
        m = max(2, int(math.ceil(SNAP_RAMP * n)))
        w = np.clip(1.0 - np.arange(n) / m, 0.0, 1.0)
        if end == "end":
            w = w[::-1]
        delta = np.asarray(point, dtype=float) - (P[0] if end == "start" else P[-1])
        P += w[:, None] * delta
        P[0 if end == "start" else -1] = np.asarray(point, dtype=float)
        self.curve = self.curve.with_poles(P)
        self._pieces.clear()
        self._smoothed.clear()
        self._conds.clear()

    # ------------------------------------------------------------ split
    def pieces(self, params: Sequence[float]) -> list[_Piece]:
        key = tuple(float(p) for p in params)
        if key not in self._pieces:
            self._pieces[key] = [_Piece(s) for s in split_curve(self.curve, list(key))]
        return self._pieces[key]

    def segments(self, params: Sequence[float]) -> list[BSplineCurve]:
        """The exact pieces of the filtered curve between the split parameters."""
        return [p.segment for p in self.pieces(params)]

    def finest_levels(self, params: Sequence[float]) -> list[int]:
        return [p.finest for p in self.pieces(params)]

    def initial_state(self) -> StrokeState:
        fin = self.finest_levels(self.proposed)
        levels = tuple(float(max(0.0, f - DEFAULT_LEVEL_DROP)) for f in fin)
        return StrokeState(self.proposed, levels, (DEFAULT_CONTINUITY,) * len(fin), None)

    # -------------------------------------------------------- smoothing
    def smoothed_segment(self, params: Sequence[float], i: int, level: float, continuity: str) -> BSplineCurve:
        """Segment ``i`` at the real ``level`` with ``continuity`` (module doc)."""
        key = (tuple(params), int(i), float(level), str(continuity))
        hit = self._smoothed.get(key)
        if hit is not None:
            return hit
        pieces = self.pieces(params)
        piece = pieces[i]
        if continuity not in CONTINUITIES:
            raise CurveError(f"continuity must be one of {', '.join(CONTINUITIES)}, got {continuity!r}")
        L = real_number(level, f"the level of segment {i + 1}", 0, piece.finest)
        r = CONTINUITIES.index(continuity)
        segs = [p.segment for p in pieces]
        left, right = self._conditions(params, i, r)
        j = math.floor(L)
        t = L - j
        cj = piece.level_poles(j, r, left, right)
        if t == 0.0:
            k, poles = j, np.array(cj)
        else:
            cj1 = piece.level_poles(j + 1, r, left, right)
            k, poles = j + 1, (1.0 - t) * (fb.refinement_matrix(j + 1) @ cj) + t * cj1
        if r == 1:
            poles = self._straight_ends(pieces, i, poles, left, right)
        poles[0], poles[-1] = left[0], right[0]  # the joins exactly
        a, b = piece.segment.domain
        out = BSplineCurve.construct_fast(3, uniform_knots(2**k, 3, a, b), poles)
        if len(self._smoothed) > 4096:
            self._smoothed.clear()
        self._smoothed[key] = out
        return out

    def _straight_ends(self, pieces: list[_Piece], i: int, poles: np.ndarray, left: np.ndarray,
                       right: np.ndarray) -> np.ndarray:
        """A C1 stroke end follows its end line over the end piece the direction was fitted on
        (:func:`straight_end_poles`; the window of :func:`end_tangent` in the segment's [0, 1])."""
        piece = pieces[i]
        want = min(END_TANGENT_FRACTION * self.curve_length, 0.5 * piece.length)
        for end, cond, at_end in (("start", left, i == 0), ("end", right, i + 1 == len(pieces))):
            speed = float(np.linalg.norm(cond[1]))
            if at_end and speed > 0 and want > 0:
                poles = straight_end_poles(poles, end, cond[0], cond[1], min(want / speed, 0.5))
        return poles

    def seam_tangent(self, params: Sequence[float]) -> bool:
        """Whether the stroke is closed without a corner at its seam (:data:`SEAM_CORNER_DEG`):
        then, with C1 at its first and last segments, the closing join is tangent."""
        if not self.closed:
            return False
        key = ("seam", tuple(float(p) for p in params))
        hit = self._conds.get(key)
        if hit is None:
            segs = [p.segment for p in self.pieces(params)]
            hit = seam_turn_deg(segs, self.curve_length) < SEAM_CORNER_DEG
            self._conds[key] = hit
        return bool(hit)

    def _conditions(self, params: Sequence[float], i: int, r: int) -> tuple[np.ndarray, np.ndarray]:
        key = (tuple(params), int(i), int(r))
        hit = self._conds.get(key)
        if hit is None:
            segs = [p.segment for p in self.pieces(params)]
            hit = stroke_join_conditions(segs, i, r, self.curve_length, self.seam_tangent(params))
            if len(self._conds) > 4096:
                self._conds.clear()
            self._conds[key] = hit
        return hit

    def curves(self, state: StrokeState) -> list[BSplineCurve]:
        """The stroke's segments as the state has them."""
        return [self.smoothed_segment(state.params, i, L, c)
                for i, (L, c) in enumerate(zip(state.levels, state.continuity))]

    def tangent_joins(self, state: StrokeState) -> list[bool]:
        """For each interior join: True where both segments beside it are C1."""
        c = state.continuity
        return [c[k] == "C1" and c[k + 1] == "C1" for k in range(len(c) - 1)]

    def closing_tangent(self, state: StrokeState) -> bool:
        """Whether the closing join (last end = first start) is tangent: a closed stroke
        without a seam corner (:meth:`seam_tangent`) whose first and last segments are C1."""
        c = state.continuity
        return c[0] == "C1" and c[-1] == "C1" and self.seam_tangent(state.params)

    def with_params(self, state: StrokeState, params: Sequence[float]) -> StrokeState:
        """A state on new split parameters; segments that survive unchanged
        (same end parameters) keep their level and continuity."""
        params = tuple(sorted(float(p) for p in params))
        a, b = self.curve.domain
        old = list(zip(np.r_[a, state.params], np.r_[state.params, b]))
        new = list(zip(np.r_[a, params], np.r_[params, b]))
        fin = self.finest_levels(params)
        levels, conts = [], []
        for (lo, hi), f in zip(new, fin):
            match = [k for k, (p, q) in enumerate(old) if p == lo and q == hi]
            if match:
                levels.append(min(state.levels[match[0]], float(f)))
                conts.append(state.continuity[match[0]])
            else:
                levels.append(float(max(0.0, f - DEFAULT_LEVEL_DROP)))
                conts.append(DEFAULT_CONTINUITY)
        return StrokeState(params, tuple(levels), tuple(conts), state.whole)


class SketchSession:
    """The strokes of one run of the sketch command and their undo history.

    The history holds snapshots ``(models, states)``; each edit pushes one,
    :meth:`undo` / :meth:`redo` move along it (unlimited), and an edit after an
    undo drops the redo branch.  Methods naming a segment take ``segment=None``
    for the whole stroke.
    """

    def __init__(self, **stroke_options: Any):
        self.stroke_options = stroke_options
        self._history: list[tuple[tuple[StrokeModel, ...], tuple[StrokeState, ...]]] = [((), ())]
        self._pos = 0

    # ------------------------------------------------------------ state
    @property
    def models(self) -> tuple[StrokeModel, ...]:
        return self._history[self._pos][0]

    @property
    def states(self) -> tuple[StrokeState, ...]:
        return self._history[self._pos][1]

    @property
    def n_strokes(self) -> int:
        return len(self.models)

    def state(self, stroke: int) -> StrokeState:
        return self.states[self._stroke(stroke)]

    def model(self, stroke: int) -> StrokeModel:
        return self.models[self._stroke(stroke)]

    def _stroke(self, k: int) -> int:
        if not (isinstance(k, (int, np.integer)) and 0 <= k < self.n_strokes):
            raise CurveError(f"stroke index must be in 0..{self.n_strokes - 1}, got {k!r}")
        return int(k)

    def _push(self, models: tuple, states: tuple) -> None:
        del self._history[self._pos + 1:]
        self._history.append((tuple(models), tuple(states)))
        self._pos += 1

    def _set(self, k: int, new: StrokeState) -> None:
        states = list(self.states)
        if states[k] == new:
            return
        states[k] = new
        self._push(self.models, tuple(states))

    @property
    def can_undo(self) -> bool:
        return self._pos > 0

    @property
    def can_redo(self) -> bool:
        return self._pos + 1 < len(self._history)

    @property
    def history_length(self) -> int:
        """Number of edits since the session started (undone ones included until overwritten)."""
        return len(self._history) - 1

    def undo(self) -> bool:
        if not self.can_undo:
            return False
        self._pos -= 1
        return True

    def redo(self) -> bool:
        if not self.can_redo:
            return False
        self._pos += 1
        return True

    # ------------------------------------------------------------ edits
    def add_stroke(self, points: Any, times: Any = None, pressure: Any = None, snap_min: float = 0.0) -> int:
        """Analyse a new stroke and add it (one undo step); returns its index.

        An open stroke's start and end snap onto free ends of earlier open strokes:
        an end of the new stroke within the snap distance of such an end - the
        nearest one - is moved exactly there (:meth:`StrokeModel.pin`) and the
        join is kept (:meth:`joins`; a coincident constraint in the sketch).  The
        snap distance is :data:`SNAP_REL_TOL` times the longer of the two strokes'
        lengths (the rule that closes a single stroke, :func:`close_points`), at
        least ``snap_min`` (the GUI passes a few screen pixels).  An end is free
        when no stroke of the current state is joined to it.  Strokes drawn one
        after another around a shape thus make one closed profile.
        A stroke that cannot be analysed raises CurveError and adds nothing;
        ``snap_min`` is a finite distance >= 0."""
        snap_min = real_number(snap_min, "snap_min", 0.0)
        model = StrokeModel(points, times, pressure, **self.stroke_options)
        if not model.closed and self.n_strokes:
            taken = set()
            for end in ENDS:
                best = None
                for m, e in self.free_ends():
                    if (id(m), e) in taken:
                        continue
                    tol = max(SNAP_REL_TOL * max(model.length, m.length), float(snap_min))
                    d = float(row_norms((m.end_point(e) - model.end_point(end))[None, :])[0])
                    if d <= tol and (best is None or d < best[0]):
                        best = (d, m, e)
                if best is not None:
                    _, m, e = best
                    model.pin(end, m.end_point(e))
                    model.links[end] = (m, e)
                    taken.add((id(m), e))
        self._push(self.models + (model,), self.states + (model.initial_state(),))
        return self.n_strokes - 1

    def free_ends(self) -> list[tuple[StrokeModel, str]]:
        """Ends of the open strokes that no stroke of the current state is joined to."""
        models = self.models
        present = {id(m) for m in models}
        used = set()
        for m in models:
            for end, (other, e) in m.links.items():
                if id(other) in present:
                    used.add((id(m), end))
                    used.add((id(other), e))
        return [(m, e) for m in models if not m.closed for e in ENDS if (id(m), e) not in used]

    def joins(self) -> list[tuple[int, str, int, str]]:
        """Snapped joins between strokes of the current state: ``(stroke, end, earlier stroke, its end)``."""
        index = {id(m): k for k, m in enumerate(self.models)}
        out = []
        for k, m in enumerate(self.models):
            for end in ENDS:
                if end in m.links and id(m.links[end][0]) in index:
                    other, e = m.links[end]
                    out.append((k, end, index[id(other)], e))
        return out

    def delete_stroke(self, stroke: int) -> None:
        k = self._stroke(stroke)
        self._push(self.models[:k] + self.models[k + 1:], self.states[:k] + self.states[k + 1:])

    def _segment(self, st: StrokeState, segment: int | None) -> int | None:
        if segment is None:
            return None
        if not (isinstance(segment, (int, np.integer)) and 0 <= segment < st.n_segments):
            raise CurveError(f"segment index must be in 0..{st.n_segments - 1}, got {segment!r}")
        return int(segment)

    def finest(self, stroke: int, segment: int | None = None) -> float:
        """Top of the level slider: the segment's finest level, or the largest over the stroke."""
        k = self._stroke(stroke)
        st = self.states[k]
        fin = self.models[k].finest_levels(st.params)
        i = self._segment(st, segment)
        return float(max(fin) if i is None else fin[i])

    def level(self, stroke: int, segment: int | None = None) -> float:
        """The segment's level, or the whole-stroke level (its last value, else the largest)."""
        st = self.state(stroke)
        i = self._segment(st, segment)
        if i is not None:
            return st.levels[i]
        return st.whole if st.whole is not None else max(st.levels)

    def set_level(self, stroke: int, segment: int | None, level: float) -> None:
        """Set one segment's real level, or (``segment=None``) every segment's,
        clipped to each segment's finest level.  Levels are clipped to the range."""
        k = self._stroke(stroke)
        st = self.states[k]
        i = self._segment(st, segment)
        L = real_number(level, "level")
        fin = self.models[k].finest_levels(st.params)
        L = round(L, 9)
        if i is None:
            L = min(max(L, 0.0), float(max(fin)))
            new = replace(st, levels=tuple(min(L, float(f)) for f in fin), whole=L)
        else:
            levels = list(st.levels)
            levels[i] = min(max(L, 0.0), float(fin[i]))
            new = replace(st, levels=tuple(levels))
        self._set(k, new)

    def coarser(self, stroke: int, segment: int | None = None, step: float = LEVEL_STEP) -> None:
        """The level ``step`` (a finite number >= 0) lower, clipped at 0."""
        step = real_number(step, "the level step", 0.0)
        self.set_level(stroke, segment, self.level(stroke, segment) - step)

    def finer(self, stroke: int, segment: int | None = None, step: float = LEVEL_STEP) -> None:
        """The level ``step`` (a finite number >= 0) higher, clipped at the finest."""
        step = real_number(step, "the level step", 0.0)
        self.set_level(stroke, segment, self.level(stroke, segment) + step)

    def set_continuity(self, stroke: int, segment: int | None, continuity: str) -> None:
        """C0 or C1 for one segment or (``None``) every segment of the stroke."""
        if continuity not in CONTINUITIES:
            raise CurveError(f"continuity must be one of {', '.join(CONTINUITIES)}, got {continuity!r}")
        k = self._stroke(stroke)
        st = self.states[k]
        i = self._segment(st, segment)
        conts = list(st.continuity)
        for m in (range(len(conts)) if i is None else [i]):
            conts[m] = continuity
        self._set(k, replace(st, continuity=tuple(conts)))

    def remove_point(self, stroke: int, index: int) -> None:
        """Reject split point ``index`` (0-based, in parameter order): its two segments merge."""
        k = self._stroke(stroke)
        st = self.states[k]
        if not (isinstance(index, (int, np.integer)) and 0 <= index < len(st.params)):
            raise CurveError(f"split point index must be in 0..{len(st.params) - 1}, got {index!r}")
        params = st.params[:index] + st.params[index + 1:]
        self._set(k, self.models[k].with_params(st, params))

    def restore_points(self, stroke: int) -> None:
        """Back to the proposed split points."""
        k = self._stroke(stroke)
        self._set(k, self.models[k].with_params(self.states[k], self.models[k].proposed))

    # ---------------------------------------------------------- results
    def curves(self, stroke: int) -> list[BSplineCurve]:
        k = self._stroke(stroke)
        return self.models[k].curves(self.states[k])

    def tangent_joins(self, stroke: int) -> list[bool]:
        k = self._stroke(stroke)
        return self.models[k].tangent_joins(self.states[k])

    def closed(self, stroke: int) -> bool:
        return self.model(stroke).closed

    def closing_tangent(self, stroke: int) -> bool:
        """Whether the stroke's closing join is tangent (:meth:`StrokeModel.closing_tangent`)."""
        k = self._stroke(stroke)
        return self.models[k].closing_tangent(self.states[k])

    def split_points(self, stroke: int) -> np.ndarray:
        st = self.state(stroke)
        c = self.model(stroke).curve
        return c(np.array(st.params)) if st.params else np.zeros((0, 2))

    def describe(self, stroke: int, segment: int) -> str:
        st = self.state(stroke)
        fin = self.model(stroke).finest_levels(st.params)
        n = self.curves(stroke)[segment].n_poles
        return f"segment {segment + 1}: level {st.levels[segment]:.2f}/{fin[segment]}, {st.continuity[segment]}, {n} poles"
