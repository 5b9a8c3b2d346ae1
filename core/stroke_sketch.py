"""From a pen stroke to a constrained sketch: primitives between feature points, and their constraints.

:func:`sketch_stroke` runs the whole pipeline:

1. Closing: a stroke whose end comes back to its start
   (:func:`sketchwb_core.stroke_session.close_points`) is closed.  An open
   stroke without feature points that goes round a circle by at least
   ``circle_sweep_deg`` is taken as closed as well (pens overshoot or stop
   short), and so is one whose first and last segments are lines that
   intersect within :data:`LINE_CLOSE_REL` of its length from both its ends.
2. Feature points: :func:`sketchwb_core.segmentation.segment_stroke` (despiking,
   fit, tremor filter, multiscale corners, thesis 4.5-4.6); each point is
   mapped to the sample with the nearest chord-length parameter.
3. Closing join: on a closed stroke the directions of the first and the last
   ``seam_arm`` of its length are compared; a turn of ``seam_corner_deg`` or
   more is a corner where the pen met itself, and the first and last segments
   meet there.  Otherwise there is no seam: the last and first segments are
   one segment (the stroke is read from its last feature point round to it),
   and a closed stroke without feature points becomes one circle (when its
   rms distance to the fitted circle is at most ``circle_rms_rel`` of the
   radius: hand-drawn circles are rough) or one closed, twice continuously
   differentiable free curve
   (:func:`sketchwb_core.primitives.fit_closed_curve`).
4. Primitives: each segment is classified
   (:func:`sketchwb_core.primitives.classify_segment`) on its samples, the
   ``trim`` fraction of its length next to each corner left out of the line
   and arc fits (a drawn corner is rounded); consecutive lines that turn less
   than ``tangent_deg`` and consecutive arcs of one circle are merged when
   the merged primitive is still within the tolerance.  A segment that only
   a free curve follows is split where it leaves its chord farthest, when
   that makes it two lines or arcs (a corner the feature-point search
   missed), at most :data:`SPLIT_DEPTH` times.
5. Constraints: :func:`sketchwb_core.sketch_constraints.infer_constraints`,
   then the geometry is adjusted to satisfy them and checked against the
   tolerance (:func:`sketchwb_core.sketch_constraints.adjust_sketch`).

Coordinates are the stroke's own; angles run from +x towards +y, so on a
screen stroke (y down) an arc with ``ccw=True`` turns clockwise as seen.

References
----------
L. Chieppa, thesis (2009), 4.5-4.7 and ch. 5.
T. M. Sezgin, T. Stahovich, R. Davis, "Sketch based interfaces: early
processing for sketch understanding", PUI 2001 (lines and arcs between corners).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .bspline import CurveError, bounding_diagonal, row_norms
from .checks import plane_points, real_number
from .fitting import chord_parameters, distinct_steps
from .primitives import (PARAM_PENALTY, MIN_SWEEP_DEG, TOL_REL, TOL_SIGMA, Arc, BSpline, Circle, Line,
                         classify_segment, estimate_noise, fit_circle, fit_closed_curve, fit_line, point_distances,
                         stroke_tolerance)
from .segmentation import drop_spikes, segment_stroke
from .sketch_constraints import (CENTER_REL, HV_DEG, PARALLEL_DEG, PERPENDICULAR_DEG, RADIUS_REL, TANGENT_DEG,
                                 Join, adjust_sketch, infer_constraints)
from .stroke_session import CLOSE_REL_TOL, SEAM_CORNER_DEG, close_points

__all__ = ["StrokeSketch", "sketch_stroke", "TRIM", "ADJUST_SLACK", "SEAM_CORNER_DEG", "SEAM_ARM", "CIRCLE_SWEEP_DEG", "CIRCLE_RMS_REL"]

#: Fraction of a segment's length next to a corner left out of its line / arc fit.
TRIM = 0.12
#: An open stroke whose first and last lines intersect within this fraction of its length of
#: both its ends is closed there (see _lines_close).
LINE_CLOSE_REL = 0.1
#: A free-curve piece is split at most this many times into lines and arcs (see _split_free).
SPLIT_DEPTH = 2
#: ... at a sample that turns by at least this many degrees over SPLIT_ARM of the piece's length
SPLIT_TURN_DEG = 45.0
SPLIT_ARM = 0.1
#: ... and by at least this fraction of that over half the arm (a corner, not a bend).
SPLIT_SHARPNESS = 0.7
#: The adjusted geometry may leave its samples by this many times the fitting tolerance.
ADJUST_SLACK = 2.0
#: The end directions of a closed stroke: lines through this fraction of its length at each end.
SEAM_ARM = 0.06
#: An open stroke without corners sweeping at least this many degrees of a circle is a circle.
CIRCLE_SWEEP_DEG = 300.0
#: A whole stroke without corners is a circle when its rms distance to the fitted circle is at
#: most this fraction of the radius (hand-drawn circles are far from round: on the real strokes
#: of subjects s02-s03 the median is 0.08 and the 95th percentile 0.15).
CIRCLE_RMS_REL = 0.17


@dataclass
class StrokeSketch:
    """The sketch of one stroke.

    Attributes
    ----------
    primitives : list of Line, Arc, Circle, BSpline
        In drawing order (a closed stroke without a seam corner starts at its last feature point).
    constraints : list of Constraint
        Coincident / tangent joins first, then the inferred relations.
    closed : bool
        Whether the profile is closed.
    tolerance, noise : float
        The fitting tolerance and the stroke's noise estimate (lengths in the stroke's units).
    within_tolerance : bool
        Whether every adjusted primitive stays within the tolerance of its samples.
    dropped : list of Constraint
        Inferred constraints left out (they broke the tolerance or were redundant).
    info : dict
        Counts and per-segment classification scores.
    """

    primitives: list
    constraints: list
    closed: bool
    tolerance: float
    noise: float
    within_tolerance: bool = True
    dropped: list = field(default_factory=list)
    info: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """``{"primitives": [...], "constraints": [...]}`` (the JSON printed by ``sketchwb sketch``)."""
        return {"primitives": [p.to_dict() for p in self.primitives],
                "constraints": [c.to_dict() for c in self.constraints]}

    def counts(self) -> dict:
        """Number of primitives of each type."""
        out: dict[str, int] = {}
        for p in self.primitives:
            out[p.type] = out.get(p.type, 0) + 1
        return out


# ------------------------------------------------------------------ helpers


def _segmented_samples(X: np.ndarray, times: Any) -> np.ndarray:
    """The samples :func:`~sketchwb_core.segmentation.segment_stroke` fits (its own cleaning where
    the segmentation module offers it, else repeats and single wild samples dropped as it does)."""
    from . import segmentation

    clean = getattr(segmentation, "clean_samples", None)
    if clean is not None:
        return np.asarray(clean(X, times)[0], dtype=float)
    X = X[np.r_[True, distinct_steps(X)]]
    keep = drop_spikes(X)
    if not keep.all():
        X = X[keep]
        X = X[np.r_[True, distinct_steps(X)]]
    return X


def _arc_length(X: np.ndarray) -> np.ndarray:
    return np.r_[0.0, np.cumsum(row_norms(np.diff(X, axis=0)))]


def _trimmed(P: np.ndarray, cut_start: float, cut_end: float) -> np.ndarray:
    s = _arc_length(P)
    L = float(s[-1])
    keep = (s >= cut_start * L) & (s <= L - cut_end * L)
    return P[keep] if keep.sum() >= max(3, 0.3 * len(P)) else P


def _end_direction(X: np.ndarray, arm: float, at_start: bool) -> np.ndarray:
    s = _arc_length(X)
    L = float(s[-1])
    sel = X[s <= arm * L] if at_start else X[s >= (1 - arm) * L]
    if len(sel) < 2:
        sel = X[:3] if at_start else X[-3:]
    _, d = fit_line(sel)
    return d


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return abs(math.degrees(math.atan2(a[0] * b[1] - a[1] * b[0], a @ b)))


def _coverage(X: np.ndarray, center: np.ndarray) -> float:
    """Degrees of the circle round ``center`` swept by the polyline ``X`` (unwrapped, absolute)."""
    V = X - center
    a = np.unwrap(np.arctan2(V[:, 1], V[:, 0]))
    return abs(math.degrees(float(a[-1] - a[0])))


def _line_intersection(a: Line, b: Line) -> np.ndarray | None:
    d1, d2 = a.direction(), b.direction()
    den = d1[0] * d2[1] - d1[1] * d2[0]
    if abs(den) < math.sin(math.radians(5.0)):
        return None
    w = np.asarray(b.p0) - np.asarray(a.p0)
    t = (w[0] * d2[1] - w[1] * d2[0]) / den
    return np.asarray(a.p0) + t * d1


def _mapped(p: Any, origin: np.ndarray, unit: float) -> Any:
    """A primitive of the unit-diagonal frame in the stroke's coordinates."""
    if isinstance(p, Line):
        return Line(origin + unit * np.asarray(p.p0), origin + unit * np.asarray(p.p1))
    if isinstance(p, Arc):
        return Arc(origin + unit * np.asarray(p.center), unit * p.radius, p.start_angle, p.end_angle, p.ccw)
    if isinstance(p, Circle):
        return Circle(origin + unit * np.asarray(p.center), unit * p.radius)
    Q = None if p.periodic_poles is None else origin + unit * np.asarray(p.periodic_poles)
    return BSpline(p.curve.with_poles(origin + unit * np.asarray(p.curve.poles)), p.closed, Q)


def _scaled_back(sk: StrokeSketch, origin: np.ndarray, unit: float) -> StrokeSketch:
    sk.primitives = [_mapped(p, origin, unit) for p in sk.primitives]
    sk.tolerance *= unit
    sk.noise *= unit
    return sk


# ------------------------------------------------------------------ pipeline


@dataclass
class _Piece:
    samples: np.ndarray
    fit: np.ndarray
    prim: Any
    cls: Any = None


def _classify(samples: np.ndarray, corner_start: bool, corner_end: bool, tol: float, opts: dict) -> _Piece:
    trim = opts["trim"]
    fitp = _trimmed(samples, trim if corner_start else 0.5 * trim, trim if corner_end else 0.5 * trim)
    cls = classify_segment(samples, tol, tol_sigma=opts["tol_sigma"], param_penalty=opts["param_penalty"],
                           min_sweep_deg=opts["min_sweep_deg"], fit_points=fitp)
    return _Piece(samples, fitp, cls.primitive, cls)


def _turn_at(S: np.ndarray, s: np.ndarray, k: int, arm: float) -> float:
    """Turn (degrees) between the chords from arc length ``s[k] - arm`` to ``s[k]`` and on to ``s[k] + arm``."""
    def at(t: float) -> np.ndarray:
        t = min(max(t, 0.0), float(s[-1]))
        return np.array([np.interp(t, s, S[:, 0]), np.interp(t, s, S[:, 1])])

    return _angle(S[k] - at(s[k] - arm), at(s[k] + arm) - S[k])


def _sharp(S: np.ndarray, s: np.ndarray, k: int, arm: float) -> bool:
    """A corner at sample ``k``: it turns by :data:`SPLIT_TURN_DEG` over ``arm``, and by nearly as much
    (:data:`SPLIT_SHARPNESS`) over half of it - a smooth bend turns half as much over half the arm."""
    big = _turn_at(S, s, k, arm)
    return big >= SPLIT_TURN_DEG and _turn_at(S, s, k, 0.5 * arm) >= SPLIT_SHARPNESS * big


def _split_free(piece: _Piece, cs: bool, ce: bool, tol: float, opts: dict, depth: int) -> list[_Piece]:
    """A free-curve piece split where it leaves its chord farthest, when both halves are lines or arcs.

    A corner the feature-point search missed (a turn too soft or too close to
    another) leaves a segment that no line or arc follows; split there, each
    half is recognised on its own.  The split is tried only at a sharp turn
    (:func:`_sharp`) and kept only when neither half is a free curve (after at
    most ``depth`` further splits).
    """
    if depth <= 0 or not isinstance(piece.prim, BSpline) or len(piece.samples) < 12:
        return [piece]
    S = piece.samples
    a, b = S[0], S[-1]
    d = b - a
    L = float(np.hypot(*d))
    if L > 0:
        off = np.abs((S[:, 0] - a[0]) * d[1] - (S[:, 1] - a[1]) * d[0]) / L
    else:
        off = row_norms(S - a)
    s = _arc_length(S)
    inner = (s > 0.15 * s[-1]) & (s < 0.85 * s[-1])
    if not inner.any():
        return [piece]
    k = int(np.argmax(np.where(inner, off, -1.0)))
    if not _sharp(S, s, k, SPLIT_ARM * float(s[-1])):
        return [piece]
    left = _split_free(_classify(S[:k + 1], cs, True, tol, opts), cs, True, tol, opts, depth - 1)
    right = _split_free(_classify(S[k:], True, ce, tol, opts), True, ce, tol, opts, depth - 1)
    if any(isinstance(q.prim, BSpline) for q in left + right):
        return [piece]
    return left + right


def _merge(a: _Piece, b: _Piece, tol: float, opts: dict, corner_start: bool, corner_end: bool) -> _Piece | None:
    """One primitive for two consecutive pieces of the same kind that continue each other, if it fits."""
    tangent = opts["tangent_deg"]
    if isinstance(a.prim, Line) and isinstance(b.prim, Line):
        if _angle(a.prim.direction(), b.prim.direction()) >= tangent:
            return None
    elif isinstance(a.prim, Arc) and isinstance(b.prim, Arc):
        r = max(a.prim.radius, b.prim.radius)
        if (abs(a.prim.radius - b.prim.radius) > opts["radius_rel"] * r
                or float(np.hypot(*(a.prim.center - b.prim.center))) > opts["center_rel"] * r
                or a.prim.ccw != b.prim.ccw):
            return None
    else:
        return None
    samples = np.r_[a.samples, b.samples[1:]]
    merged = _classify(samples, corner_start, corner_end, tol, opts)
    if merged.prim.type != a.prim.type or merged.cls.max_residuals.get(a.prim.type, math.inf) > merged.cls.tolerance:
        return None
    return merged


def _with_vertex(p: Any, name: str, q: np.ndarray) -> Any:
    if isinstance(p, Line):
        return Line(q.copy(), p.p1) if name == "start" else Line(p.p0, q.copy())
    if isinstance(p, Arc):
        v = q - p.center
        a = math.atan2(v[1], v[0])
        ref = p.start_angle if name == "start" else p.end_angle
        a = ref + (a - ref + math.pi) % (2 * math.pi) - math.pi
        return Arc(p.center, p.radius, a, p.end_angle, p.ccw) if name == "start" else \
            Arc(p.center, p.radius, p.start_angle, a, p.ccw)
    if isinstance(p, BSpline):
        P = np.array(p.curve.poles, dtype=float)
        k = 0 if name == "start" else -1
        k2 = 1 if name == "start" else -2
        delta = q - P[k]
        P[k] = q
        P[k2] = P[k2] + delta
        return BSpline(p.curve.with_poles(P), p.closed, p.periodic_poles)
    return p


def _lines_close(last: Any, first: Any, length: float) -> bool:
    """Whether an open stroke's last and first lines meet near its two ends (a profile closed by the lines).

    The two lines must turn by at least :data:`SEAM_CORNER_DEG` and their
    intersection must lie within :data:`LINE_CLOSE_REL` of the stroke's length
    from both the stroke's end and its start.
    """
    if not (isinstance(last, Line) and isinstance(first, Line)):
        return False
    if _angle(last.direction(), first.direction()) < SEAM_CORNER_DEG:
        return False
    q = _line_intersection(last, first)
    if q is None:
        return False
    reach = LINE_CLOSE_REL * length
    return bool(np.hypot(*(q - last.p1)) <= reach and np.hypot(*(q - first.p0)) <= reach)


def _place_joins(prims: list, joins: list[Join]) -> list:
    """Starting geometry for the solver: each join at the lines' intersection, else at the mid-point."""
    prims = list(prims)
    for j in joins:
        a, b = prims[j.first], prims[j.second]
        q = None
        if isinstance(a, Line) and isinstance(b, Line):
            q = _line_intersection(a, b)
            if q is not None and float(np.hypot(*(q - a.vertex(j.first_vertex)))) > 0.5 * min(a.length, b.length):
                q = None
        if q is None:
            q = 0.5 * (a.vertex(j.first_vertex) + b.vertex(j.second_vertex))
        prims[j.first] = _with_vertex(prims[j.first], j.first_vertex, q)
        prims[j.second] = _with_vertex(prims[j.second], j.second_vertex, q)
    return prims


def sketch_stroke(
    points: Any,
    times: Any = None,
    *,
    close_tol: float = CLOSE_REL_TOL,
    method: str = "multiscale",
    threshold: float | None = None,
    tol_sigma: float = TOL_SIGMA,
    tol_rel: float = TOL_REL,
    param_penalty: float = PARAM_PENALTY,
    min_sweep_deg: float = MIN_SWEEP_DEG,
    trim: float = TRIM,
    seam_corner_deg: float = SEAM_CORNER_DEG,
    circle_sweep_deg: float = CIRCLE_SWEEP_DEG,
    circle_rms_rel: float = CIRCLE_RMS_REL,
    tangent_deg: float = TANGENT_DEG,
    hv_deg: float = HV_DEG,
    parallel_deg: float = PARALLEL_DEG,
    perpendicular_deg: float = PERPENDICULAR_DEG,
    radius_rel: float = RADIUS_REL,
    center_rel: float = CENTER_REL,
    adjust_slack: float = ADJUST_SLACK,
) -> StrokeSketch:
    """Recognise a pen stroke as lines, arcs, circles and free curves with constraints (module doc).

    Parameters
    ----------
    points : array_like (N, 2)
        Pen positions in drawing order.
    times : array_like (N,), optional
        Pen times (the segmentation's speed cue).
    close_tol : float
        :func:`sketchwb_core.stroke_session.close_points`'s gap tolerance (0: never close).
    method, threshold
        Passed to :func:`sketchwb_core.segmentation.segment_stroke`.
    tol_sigma, tol_rel, param_penalty, min_sweep_deg
        The classification (:mod:`sketchwb_core.primitives`): tolerance
        :math:`\\max(k_\\sigma \\sigma, \\rho D)`, penalty weight, smallest arc turn.
    trim : float
        Fraction of a segment's length beside a corner left out of its fit, in [0, 0.4].
    seam_corner_deg, circle_sweep_deg : float
        Closing rules (module doc), degrees.
    circle_rms_rel : float
        A stroke without feature points is a circle when its rms distance to
        the fitted circle is at most this fraction of the radius (and it is
        closed or sweeps ``circle_sweep_deg``).
    tangent_deg, hv_deg, parallel_deg, perpendicular_deg, radius_rel, center_rel
        The constraint tolerances (:func:`sketchwb_core.sketch_constraints.infer_constraints`).
    adjust_slack : float
        After the adjustment every primitive stays within ``adjust_slack``
        times the fitting tolerance of its samples (or within its distance
        before the adjustment, if that was larger); a constraint that breaks
        this is dropped.  At least 1.

    Returns
    -------
    StrokeSketch

    Raises
    ------
    CurveError
        Points that are not finite plane points, fewer than 4 distinct ones,
        or an option out of its range.

    Examples
    --------
    A rectangle drawn from its top-left corner, 200 by 100, with a little noise:

    >>> import numpy as np
    >>> c = np.array([[0, 0], [200, 0], [200, 100], [0, 100], [0, 0]], float)
    >>> pts = np.vstack([np.linspace(c[k], c[k + 1], 40, endpoint=False) for k in range(4)] + [c[:1]])
    >>> pts += np.random.default_rng(1).normal(0, 0.5, pts.shape)
    >>> sk = sketch_stroke(pts)
    >>> sk.counts(), sk.closed
    ({'line': 4}, True)
    >>> sorted(c.type for c in sk.constraints)
    ['coincident', 'coincident', 'coincident', 'coincident', 'horizontal', 'horizontal', 'vertical', 'vertical']
    >>> sk.to_dict()["constraints"][0]
    {'type': 'coincident', 'first': 0, 'first_vertex': 'end', 'second': 1, 'second_vertex': 'start'}
    """
    opts = {
        "tol_sigma": real_number(tol_sigma, "tol_sigma", 1e-9),
        "param_penalty": real_number(param_penalty, "param_penalty", 0.0),
        "min_sweep_deg": real_number(min_sweep_deg, "min_sweep_deg", 0.0, 360.0),
        "trim": real_number(trim, "trim", 0.0, 0.4),
        "tangent_deg": real_number(tangent_deg, "tangent_deg", 0.0, 90.0),
        "radius_rel": real_number(radius_rel, "radius_rel", 0.0),
        "center_rel": real_number(center_rel, "center_rel", 0.0),
    }
    tol_rel = real_number(tol_rel, "tol_rel", 0.0)
    hv_deg = real_number(hv_deg, "hv_deg", 0.0, 45.0)
    parallel_deg = real_number(parallel_deg, "parallel_deg", 0.0, 90.0)
    perpendicular_deg = real_number(perpendicular_deg, "perpendicular_deg", 0.0, 90.0)
    seam_corner_deg = real_number(seam_corner_deg, "seam_corner_deg", 0.0, 180.0)
    circle_sweep_deg = real_number(circle_sweep_deg, "circle_sweep_deg", 0.0)
    circle_rms_rel = real_number(circle_rms_rel, "circle_rms_rel", 0.0)
    close_tol = real_number(close_tol, "close_tol", 0.0, 1.0)
    adjust_slack = real_number(adjust_slack, "adjust_slack", 1.0)
    X = plane_points(points, "a stroke")
    if X.shape[0] and np.all(np.isfinite(X)):
        origin = X.min(axis=0)
        unit = bounding_diagonal(X)
    if times is not None:
        T = np.array(times, dtype=float).ravel()
        if T.shape[0] != X.shape[0]:
            raise CurveError(f"times must have one value per point ({X.shape[0]}), got {T.shape[0]}")
    closed = False
    if close_tol > 0:
        X, closed = close_points(X, close_tol)
    seg = segment_stroke(X, times, method=method, threshold=threshold)
    if not unit > 0:
        raise CurveError("all points are equal: a stroke needs at least 4 distinct points")
    # the work is done on the stroke moved to the origin and scaled to a unit diagonal
    Xc = (_segmented_samples(X, times) - origin) / unit
    curve = seg.curve.with_poles((np.asarray(seg.curve.poles) - origin) / unit)
    n = len(Xc)
    if n == seg.info.get("points", -1):
        a, b = seg.curve.domain
        uu = a + (b - a) * chord_parameters(Xc)
        idx = sorted({int(np.argmin(np.abs(uu - p))) for p in seg.params} - {0, n - 1})
        noise = estimate_noise(Xc, curve, uu)
    else:  # the segmentation cleaned the samples differently: place its points by position
        pts = (np.asarray(seg.points, dtype=float) - origin) / unit
        idx = sorted({int(np.argmin(row_norms(Xc - q))) for q in pts} - {0, n - 1})
        ab = curve.domain
        d = point_distances(Xc, curve(np.linspace(ab[0], ab[1], 2049)))
        noise = float(1.4826 * np.median(d))
    diag = bounding_diagonal(Xc)
    tol = stroke_tolerance(noise, diag, opts["tol_sigma"], tol_rel)
    info: dict = {"feature_points": len(idx), "samples": n}

    def finish(prims: list, joins: list[Join], pieces_fit: list[np.ndarray], piece_tols: list[float],
               is_closed: bool) -> StrokeSketch:
        prims = _place_joins(prims, joins)
        cons = infer_constraints(prims, joins, tangent_deg=opts["tangent_deg"], hv_deg=hv_deg,
                                 parallel_deg=parallel_deg, perpendicular_deg=perpendicular_deg,
                                 radius_rel=opts["radius_rel"], center_rel=opts["center_rel"])
        limits = []
        for p, F, t in zip(prims, pieces_fit, piece_tols):
            before = float(p.distances(F).max()) if len(F) else 0.0
            limits.append(max(adjust_slack * t, 1.05 * before))
        adj = adjust_sketch(prims, pieces_fit, cons, tol, tol / opts["tol_sigma"], limits)
        info["max_residuals"] = [unit * m for m in adj.max_residuals]
        return _scaled_back(StrokeSketch(adj.primitives, adj.constraints, is_closed, tol, noise,
                                         adj.within_tolerance, adj.dropped, info), origin, unit)

    # ---- a stroke without feature points: circle, closed free curve, or one open piece
    if not idx:
        circle = None
        try:
            cen, r = fit_circle(Xc)
            rms = float(np.sqrt(np.mean((row_norms(Xc - cen) - r) ** 2)))
            if rms <= circle_rms_rel * r and (closed or _coverage(Xc, cen) >= circle_sweep_deg):
                circle = Circle(cen, r)
        except CurveError:
            circle = None
        if circle is not None:
            return _scaled_back(StrokeSketch([circle], [], True, tol, noise, True, [], info), origin, unit)
        if closed:
            seam = _angle(_end_direction(Xc, SEAM_ARM, False), _end_direction(Xc, SEAM_ARM, True))
            if seam < seam_corner_deg and n >= 8:
                curve, Q = fit_closed_curve(Xc, tol)
                sk = StrokeSketch([BSpline(curve, True, Q)], [], True, tol, noise, True, [], info)
                return _scaled_back(sk, origin, unit)
    # ---- pieces between feature points
    bounds = [0] + idx + [n - 1]
    chunks = [Xc[bounds[k]:bounds[k + 1] + 1] for k in range(len(bounds) - 1)]
    seam_corner = True
    if closed:
        seam = _angle(_end_direction(Xc, SEAM_ARM, False), _end_direction(Xc, SEAM_ARM, True))
        seam_corner = seam >= seam_corner_deg
        info["seam_turn_deg"] = seam
        if not seam_corner and len(chunks) >= 2:
            chunks = [np.r_[chunks[-1], chunks[0][1:]]] + chunks[1:-1]
    m = len(chunks)
    # corner flags: the start of chunk k is a corner unless it is the open stroke's start
    pieces = []
    for k, C in enumerate(chunks):
        cs = closed or k > 0
        ce = closed or k < m - 1
        pieces += _split_free(_classify(C, cs, ce, tol, opts), cs, ce, tol, opts, SPLIT_DEPTH)
    # merge consecutive pieces of the same kind that continue each other
    changed = True
    while changed and len(pieces) > 1:
        changed = False
        last = len(pieces) if closed and len(pieces) > 2 else len(pieces) - 1
        for k in range(last):
            k2 = (k + 1) % len(pieces)
            cs = closed or k > 0
            ce = closed or k2 < len(pieces) - 1
            merged = _merge(pieces[k], pieces[k2], tol, opts, cs, ce)
            if merged is not None:
                if k2 == 0:  # across the closing point: the merged piece becomes the first
                    pieces = [merged] + pieces[1:-1]
                else:
                    pieces = pieces[:k] + [merged] + pieces[k2 + 1:]
                changed = True
                break
    prims = [p.prim for p in pieces]
    info["classes"] = [p.prim.type for p in pieces]
    if closed and len(prims) == 1 and isinstance(prims[0], BSpline) and n >= 8:
        seam = _angle(prims[0].tangent("end"), prims[0].tangent("start"))
        if seam < opts["tangent_deg"]:  # a smooth closed curve after all: one periodic curve, no seam
            curve, Q = fit_closed_curve(Xc, tol)
            sk = StrokeSketch([BSpline(curve, True, Q)], [], True, tol, noise, True, [], info)
            return _scaled_back(sk, origin, unit)
    if not closed and len(prims) >= 3 and _lines_close(prims[-1], prims[0], float(_arc_length(Xc)[-1])):
        closed = True  # the pen stopped short of its start, or went past it: the end lines meet
        info["closed_by_lines"] = True
    joins = [Join(k, "end", k + 1, "start") for k in range(len(prims) - 1)]
    if closed and (len(prims) > 1 or not isinstance(prims[0], Line)):
        joins.append(Join(len(prims) - 1, "end", 0, "start"))
    return finish(prims, joins, [p.fit for p in pieces], [p.cls.tolerance for p in pieces], closed)
