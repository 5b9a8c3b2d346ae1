"""Multi-level segmentation: feature points of a sketched curve (thesis 4.6).

Two methods, selected by name (:data:`METHODS`), both on the filtered curve
:math:`C` (thesis 4.5), both returning a :class:`Segmentation`:

``"thesis"`` - the rule of thesis 4.6, read literally
    1. :math:`c` = number of sign changes of the curvature
       :math:`K = (C' \\times C'') / |C'|^3` of :math:`C` (samples with
       :math:`|K|\\,\\ell <` :data:`CURVATURE_ZERO`, :math:`\\ell` the length, count as 0).
    2. Baseline level :math:`j^*`: the C0-constrained levels :math:`C_j`
       (:meth:`sketchwb_core.multires.Multiresolution.curve`, ``"C0"``) for
       :math:`j = n-1, \\dots, 0` have :math:`c_j` sign changes; among the counts
       :math:`c_j \\le c` take the largest, :math:`c^*`, and :math:`j^*` the
       coarsest level with :math:`c_{j^*} = c^*` ("the same number of changes
       ..., if it exists, or the number immediately lower"; ALGORITHMS.md:
       "the coarsest"); if every level has more changes than :math:`C`, the
       coarsest level with the fewest.
    3. :math:`d_k = |C(t_k) - C_{j^*}(t_k)|` on :data:`GRAPH_SAMPLES` equally
       spaced :math:`t_k` (ends included; :math:`d_1 = d_N = 0`), normalised:
       :math:`D_k = d_k / \\max d`.
    4. Proposed points: the local maxima of :math:`D` with :math:`D_k \\ge tr`.

    The threshold formula is damaged in the text; it reads
    "tr = 1 - d_m, c = 1;  (1 - d_m)/c <= tr <= (1 + d_m)/c, c > 1, with
    d_m = min_k d_k the minimum value found".  The minimum of :math:`D` over
    all samples is always 0 (the ends), which would make the rule empty, so
    :math:`d_m` is read as the smallest *local maximum* of the normalised graph
    (the smallest value "found" by the maximum search).  The c = 1 case is the
    lower end of the c > 1 interval, so one formula covers both:

    .. math::  tr = \\frac{1 - d_m}{\\max(c, 1)},

    the lower (inclusive) end of the thesis's interval; c = 0 (no inflection)
    is treated as c = 1.  ``threshold=`` overrides it.

``"multiscale"`` (default) - a stronger rule in the same framework
    The literal rule scores about 0.2 on real strokes (see
    ``benchmarks/bench_segmentation.py``): one baseline and one threshold
    relative to the largest peak cannot tell a corner from the far side of a
    closed circle, and the distance graph of an L2 projection rings (several
    lobes per corner).  This method works on the same filtered curve at
    several scales at once, tied to the level spans: for the fractional
    levels :math:`\\lambda \\in` :data:`SCALE_LEVELS` the window half-width is
    :math:`h = \\ell\\,2^{-\\lambda}`, the span length of level :math:`\\lambda`
    on an arc-length parametrised curve of length :math:`\\ell`.  At each
    scale the corner strength is the *turning excess*

    .. math::

        E_h(s) = \\max\\Bigl(0,\\ |a_h(s)| - \\frac{|w_h|}{|w_H|}\\,
                 \\max\\bigl(0, \\operatorname{sgn}(a_h)\\, a_H(s)\\bigr)\\Bigr),
        \\qquad H = R\\,h,

    where :math:`a_w(s)` is the signed angle between the chords
    :math:`C(s) - C(s - w)` and :math:`C(s + w) - C(s)` and :math:`|w|` the
    window lengths actually used.  On a circular arc both angles grow
    linearly with the window, so :math:`E_h = 0`; on a straight run both are
    0; at a corner of turning :math:`\\varphi` (rounded over less than
    :math:`h`) :math:`E_h \\approx \\varphi (1 - 1/R)`: a difference-of-scales
    (baseline at the coarser scale :math:`H`) on the curvature.  Scales are
    processed from fine to coarse (scale-space persistence): a maximum of
    :math:`E_h` is accepted when :math:`E_h \\ge` ``threshold`` x 180 degrees
    (default :data:`CORNER_TURN`), or when :math:`E_h \\ge` half of that and
    the pen moved slower than :data:`SLOW_SPEED` times its median speed
    within :math:`\\pm h` (not within :data:`SPEED_END_FRACTION` of the length
    from an end, where the pen is slow anyway) (the pen slows down at corners; Sezgin, Stahovich &
    Davis, PUI 2001) - the speed cue only when pen times are given; coarser
    scales only add points farther than :data:`NMS_RADIUS` :math:`h` from
    those already accepted, and their windows stop at accepted points (the
    curve is, in effect, split there and each piece looked at more coarsely).
    Points within :data:`END_FRACTION` of the length from either end are not
    proposed (pen hooks at the stroke ends), except at the fine scales: at the
    scale :math:`h` the zone is :math:`\\min(` :data:`END_FRACTION` :math:`\\ell,`
    :data:`END_SPANS` :math:`h)`, and the windows of a point near an end are
    cut at the end (shorter arms, the excess compared on the lengths used),
    so a corner at 5 % of the length from an end is still found (pen hooks,
    the short ticks at the ends, are removed before: :func:`end_hooks`).

    Accepted points of a pen stroke are then moved onto the sharpest turn of
    the samples near them (:func:`refine_on_samples`), and the stroke is
    refitted piece by piece between them (:func:`corner_curve`), so that the
    returned curve passes through the corners the samples show instead of
    rounding them off.

    The constants were tuned on the real strokes of subjects s02 and s03
    (``../shared/data/strokes``, classes with an implied corner count) and are
    reported on s04-s05 as well; they are not tuned per class.

Both methods also compute the thesis's baseline level, curvature changes and
normalised distance graph, which the result carries for display.

Defined results (documented behaviour)
--------------------------------------
* A straight stroke: no points (the turning excess and, on an exact line, the
  distance graph are zero); not an error.
* A curve that is a single point (all poles equal,
  :meth:`~sketchwb_core.bspline.BSplineCurve.is_point`): no points, a zero
  graph, ``info["degenerate"]`` says why; not an error.  (Its refit is
  rounding noise around the point, in which any rule would find "corners".)
* Any magnitude: the curve is divided by a power of two before the analysis
  (exact; every measure used is invariant under scaling), so curves at
  ``1e200`` give the same points as at 1.
* Thresholds are finite numbers ``>= 0``, fractions of the normalised graph's
  maximum (thesis) or of a half turn (multiscale); one above 1 proposes no
  point.
* A closed stroke (start = end): treated as an open curve whose ends meet;
  the closing point is an end, never proposed; a corner there is not interior.
* A pen hook (a short sharp tick at an end of a stroke): :func:`segment_stroke`
  drops its samples (:func:`end_hooks`); a closed stroke keeps them.
* One wild sample (a spike): :func:`segment_stroke` drops a single sample that
  lies farther than :data:`SPIKE_FACTOR` median steps from both neighbours
  while the neighbours are close together (:func:`drop_spikes`); the result is
  that of the stroke without it.  Runs of several wild samples are not removed.
* A very short stroke: fewer than 4 distinct points is a
  :class:`~sketchwb_core.bspline.CurveError` (as :func:`sketchwb_core.fitting.fit_stroke`); from 4
  points on the stroke is segmented (usually no points: the end zones cover it).
* A stroke drawn back and forth over itself: the reversal is a cusp, a turn
  of 180 degrees, and is proposed as one point; the two halves overlap.

Limits of the multiscale rule
-----------------------------
* Without a slowing pen, corners turning less than about 60-65 degrees are
  not proposed (the excess of a sharp turn is 5/6 of it, less the rounding of
  the fit and the filter; the threshold is 40 degrees).
* A tangent-continuous line-arc join (only the curvature jumps) is not a
  corner and is not proposed.
* Scales are fractions of the stroke's length: features closer together than
  about 1/40 of it are not told apart; a corner rounded over a radius close
  to the length of the runs beside it reads as an arc.
* On the strokes, the thesis rule proposes points on every stroke, circles
  included (the normalised graph always has a maximum of 1) and, with many
  curvature changes, a threshold near 0 proposes nearly every lobe; the
  benchmark prints its scores beside the multiscale rule's.

References
----------
L. Chieppa, thesis (2009), 4.5, 4.6, figures 4.8-4.12 and 5.2-5.5.
T. M. Sezgin, T. Stahovich, R. Davis, "Sketch based interfaces: early
processing for sketch understanding", PUI 2001 (pen speed at corners).
A. Witkin, "Scale-space filtering", IJCAI 1983 (persistence across scales).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np

from .bspline import BSplineCurve, CurveError, magnitude_scale, row_norms
from .checks import plane_points, real_number
from .fitting import DEFAULT_MAX_LEVEL, distinct_steps, chord_parameters, finest_well_posed_level, fit_stroke
from .multires import Multiresolution
from .smoothing import tremor_filter

__all__ = [
    "Segmentation",
    "METHODS",
    "DEFAULT_METHOD",
    "segment",
    "segment_stroke",
    "local_maxima",
    "plane_coordinates",
    "stroke_level",
    "drop_spikes",
    "relative_speed",
    "curvature_sign_changes",
    "baseline_level",
    "thesis_threshold",
    "GRAPH_SAMPLES",
    "CURVATURE_ZERO",
    "SCALE_LEVELS",
    "COARSE_RATIO",
    "CORNER_TURN",
    "SLOW_SPEED",
    "END_FRACTION",
    "END_SPANS",
    "SPEED_END_FRACTION",
    "NMS_RADIUS",
    "MERGE_RADIUS",
    "SPIKE_FACTOR",
    "clean_samples",
    "end_hooks",
    "HOOK_TURN",
    "HOOK_FRACTION",
    "sample_turning",
    "refine_on_samples",
    "corner_curve",
    "sample_roughness",
    "REFINE_REACH",
    "REFINE_ARM",
    "REFINE_ARM_SAMPLES",
    "REFINE_TIE",
]

METHODS = ("multiscale", "thesis")
DEFAULT_METHOD = "multiscale"

#: Samples of the distance graph and of every curve analysed (ends included).
GRAPH_SAMPLES = 2049
#: |K| times the curve's length below this counts as zero curvature (no sign).
CURVATURE_ZERO = 1e-3
#: A distance graph whose maximum is below this fraction of the curve's extent is zero.
DISTANCE_FLOOR = 1e-9
#: Thesis method: proposals closer than this (fraction of the parameter range) merge.
MERGE_RADIUS = 0.02

# Multiscale method (tuned on subjects s02-s03 of the $1 strokes, see the module doc).
#: Fractional levels whose span length sets the window half-widths h.
SCALE_LEVELS = (6.0, 5.5, 5.0, 4.5, 4.0)
#: Coarse window H = COARSE_RATIO * h (the "baseline" scale).
COARSE_RATIO = 6.0
#: Default corner threshold on the turning excess, degrees (40 degrees = 2/9 of a half turn).
CORNER_TURN = 40.0
#: With a slow pen, a turning excess of half the threshold suffices ...
SLOW_TURN_FACTOR = 0.5
#: ... when the speed falls below this fraction of the median pen speed within +-h.
SLOW_SPEED = 0.4
#: No point within this fraction of the length from either end (pen hooks).
END_FRACTION = 0.05
#: ... or, at the scale h, within END_SPANS * h if that is less: fine scales,
#: whose windows shrink at the ends, still see a corner near an end.
END_SPANS = 3.0
#: The pen is slow near the ends whatever it draws: no speed cue within this fraction of the length.
SPEED_END_FRACTION = 0.08
#: At each scale, points closer than NMS_RADIUS * h to a stronger or an accepted one are dropped.
NMS_RADIUS = 1.5
#: Relative-speed window: +- this many samples.
SPEED_WINDOW = 2
#: A sample farther than this many median steps from both neighbours is wild.
SPIKE_FACTOR = 8.0
#: Refinement on the samples: the search reaches this fraction of the way to the
#: neighbouring accepted point (or stroke end) on each side.
REFINE_REACH = 0.3
#: Arms of the sample turning angle: this fraction of the stroke's length ...
REFINE_ARM = 2.0**-6
#: ... but at least this many median sample steps.
REFINE_ARM_SAMPLES = 2.0
#: Samples turning within this fraction of the sharpest turn tie; the pen's slowest wins.
REFINE_TIE = 0.1
#: Pen hooks: a turn sharper than HOOK_TURN degrees within HOOK_FRACTION of the length from an end ...
HOOK_TURN = 80.0
HOOK_FRACTION = 0.04
#: ... measured with arms of HOOK_ARM of the length; strokes of fewer samples are left alone.
HOOK_ARM = 0.02
HOOK_MIN_SAMPLES = 12
#: Samples whose polyline is longer than ROUGH_LIMIT times that of every ROUGH_STRIDE-th
#: sample are mostly noise: no hook removal, no refinement on single samples.
ROUGH_STRIDE = 4
ROUGH_LIMIT = 1.5
#: Finest fit level :func:`stroke_level` chooses: spans of 1/1024 of the stroke
#: are far below the finest analysis scale (1/64), and the cost stays flat in N.
SEGMENT_MAX_LEVEL = 10


@dataclass(frozen=True, eq=False)
class Segmentation:
    """Feature points proposed on a curve, with what the thesis's rule computed.

    Attributes
    ----------
    method : str
        ``"thesis"`` or ``"multiscale"``.
    curve : BSplineCurve
        The (filtered) curve that was segmented; ``params`` lie in its domain.
        For a pen stroke segmented by the multiscale rule
        (:func:`segment_stroke`), the filtered stroke refitted piece by piece
        between the points (:func:`corner_curve`): it passes through the
        corner samples and is sharp there.
    params : ndarray, shape (k,)
        Interior parameters of the points, increasing; the two ends excluded.
    points : ndarray, shape (k, 2)
        ``curve(params)``.
    threshold : float
        The threshold applied: the thesis's ``tr`` on the normalised distance
        graph, or, for ``"multiscale"``, the turning excess as a fraction of a
        half turn (default ``CORNER_TURN / 180``).
    baseline_level : int
        The thesis's baseline level :math:`j^*`.
    curvature_changes : int
        Curvature sign changes :math:`c` of ``curve``.
    graph_params, graph : ndarray
        The normalised distance graph :math:`D(t_k)` between the curve and its
        baseline (thesis figure 4.11).
    graph_threshold : float
        The thesis threshold on that graph (``threshold`` for the thesis method).
    strength : ndarray or None
        Multiscale only: the turning excess at ``graph_params``, the maximum
        over the scales, as a fraction of a half turn.
    info : dict
        How the curve was obtained (fit and filter levels, dropped samples).
    """

    method: str
    curve: BSplineCurve
    params: np.ndarray
    points: np.ndarray
    threshold: float
    baseline_level: int
    curvature_changes: int
    graph_params: np.ndarray
    graph: np.ndarray
    graph_threshold: float
    strength: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The JSON form printed by ``sketchwb segment --json``."""
        return {
            "method": self.method,
            "params": [float(p) for p in self.params],
            "points": [[float(x) for x in p] for p in self.points],
            "threshold": float(self.threshold),
            "baseline_level": int(self.baseline_level),
            "curvature_changes": int(self.curvature_changes),
        }

    def edited(self, add: Sequence[float] = (), remove: Sequence[float] = (), tol: float = 0.01) -> "Segmentation":
        """The user's corrections: a new result with points removed and added.

        Each value of ``remove`` removes the proposed point nearest to it
        (within ``tol`` times the parameter range, else :class:`CurveError`);
        each value of ``add`` adds a point there (strictly inside the domain).
        """
        a, b = self.curve.domain
        params = [float(p) for p in self.params]
        for r in _as_params(remove, "remove"):
            if not params:
                raise CurveError(f"no proposed point to remove near t = {r:g}")
            i = int(np.argmin(np.abs(np.array(params) - r)))
            if abs(params[i] - r) > tol * (b - a):
                raise CurveError(f"no proposed point near t = {r:g} (nearest is {params[i]:g})")
            params.pop(i)
        for p in _as_params(add, "add"):
            if not (a < p < b):
                raise CurveError(f"an added point must lie strictly inside ({a:g}, {b:g}), got {p:g}")
            params.append(p)
        u = np.unique(np.array(params, dtype=float))
        return replace(self, params=u, points=self.curve(u) if u.size else np.zeros((0, self.curve.dim)))


def _as_params(values: Any, what: str) -> list[float]:
    try:
        arr = np.atleast_1d(np.array(values, dtype=float))
    except (TypeError, ValueError):
        raise CurveError(f"{what} takes a list of parameters, got {values!r}") from None
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise CurveError(f"{what} takes a flat list of finite parameters, got {values!r}")
    return arr.tolist()


# ----------------------------------------------------------------- sampling
def _check_curve(curve: BSplineCurve) -> None:
    if not isinstance(curve, BSplineCurve):
        raise CurveError(f"segmentation takes a BSplineCurve, got {type(curve).__name__}")
    if curve.dim != 2:
        raise CurveError(f"segmentation works on plane curves; this curve has {curve.dim} coordinates")


#: A 3-D curve is plane when its poles leave their best plane by at most this fraction of its size.
PLANE_REL_TOL = 1e-9


def plane_coordinates(curve: BSplineCurve, rel_tol: float = PLANE_REL_TOL) -> BSplineCurve:
    """``curve`` in coordinates of its own plane (2-D poles), by a rigid map.

    Curvature, distances and parameters are unchanged, so the feature points
    of the result are those of ``curve``.  A 2-D curve is returned as is.
    The plane is the least-squares plane of the poles (SVD); the curve lies in
    it when every pole does (convex hull).

    Raises
    ------
    CurveError
        The poles leave the plane by more than ``rel_tol`` of the extent.
    """
    if curve.dim == 2:
        return curve
    scale = magnitude_scale(curve.poles)  # exact; the SVD then squares no huge number
    P = np.asarray(curve.poles, dtype=float) / scale
    centre = P.mean(axis=0)
    _, _, vt = np.linalg.svd(P - centre, full_matrices=True)
    off = float(np.abs((P - centre) @ vt[2]).max())
    extent = float(np.ptp(P, axis=0).max()) or 1.0
    if off > rel_tol * extent:
        raise CurveError(
            f"segmentation works on plane curves; this curve leaves its best plane by {off * scale:.3g} "
            f"({off / extent:.2g} of its size)"
        )
    return BSplineCurve(curve.degree, curve.knots, np.array((P - centre) @ vt[:2].T) * scale, curve.weights)


def _grid(curve: BSplineCurve, n: int = GRAPH_SAMPLES) -> np.ndarray:
    a, b = curve.domain
    return np.linspace(a, b, n)


def _length(X: np.ndarray) -> np.ndarray:
    return np.r_[0.0, np.cumsum(row_norms(np.diff(X, axis=0)))]


def curvature_sign_changes(curve: BSplineCurve, n: int = GRAPH_SAMPLES, length: float | None = None) -> int:
    """Number of sign changes of the curvature along ``curve`` (thesis 4.6).

    :math:`K = (x'y'' - y'x'') / |C'|^3` at ``n`` equally spaced parameters;
    samples with :math:`|K|\\,\\ell <` :data:`CURVATURE_ZERO` (:math:`\\ell` the
    curve's length, or ``length`` if given) have no sign and are skipped.
    """
    scale = magnitude_scale(curve.poles)  # exact; K of C / s is s K, and |K| l is unchanged
    unit = curve.scaled(1.0 / scale)
    u = _grid(unit, n)
    d1, d2 = unit(u, 1), unit(u, 2)
    speed = np.linalg.norm(d1, axis=1)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    ell = float(_length(unit(u))[-1]) if length is None else float(length) / scale
    with np.errstate(divide="ignore", invalid="ignore"):
        k = np.where(speed > 0, cross / speed**3, 0.0)
    sgn = np.sign(k[np.abs(k) * ell >= CURVATURE_ZERO])
    return int(np.count_nonzero(sgn[1:] != sgn[:-1]))


def baseline_level(mr: Multiresolution, changes: int | None = None) -> tuple[int, list[int]]:
    """The thesis's baseline level :math:`j^*` and the counts :math:`c_j` (see the module doc).

    Returns ``(j_star, counts)`` with ``counts[j]`` for ``j = 0 .. n - 1``; a
    curve on level 0 is its own baseline (``(0, [])``).
    """
    n = mr.finest
    if n == 0:
        return 0, []
    top = mr.curve(n)
    ell = float(_length(top(_grid(top)))[-1])
    c = curvature_sign_changes(top, length=ell) if changes is None else int(changes)
    # the dead band uses the finest curve's length for every level (they differ little)
    # and 32 samples a span on the coarse levels (a span's C' x C'' is one cubic)
    counts = [
        curvature_sign_changes(mr.curve(j, "C0"), min(GRAPH_SAMPLES, 32 * 2**j + 1), length=ell)
        for j in range(n)
    ]
    below = [cj for cj in counts if cj <= c]
    target = max(below) if below else min(counts)
    return counts.index(target), counts


def thesis_threshold(graph: np.ndarray, changes: int) -> float:
    """:math:`tr = (1 - d_m) / \\max(c, 1)`, :math:`d_m` the smallest local maximum
    of the normalised graph (module doc); 1.0 when the graph has no maximum."""
    peaks = local_maxima(graph)
    if peaks.size == 0:
        return 1.0
    d_m = float(graph[peaks].min())
    return (1.0 - d_m) / max(int(changes), 1)


def local_maxima(y: np.ndarray) -> np.ndarray:
    """Interior indices where ``y`` rises strictly and does not rise next
    (the first sample of a plateau)."""
    if y.size < 3:
        return np.zeros(0, dtype=int)
    d = np.diff(y)
    idx = np.nonzero((d[:-1] > 0) & (d[1:] <= 0))[0] + 1
    flat = idx[y[idx + 1] == y[idx]]
    if flat.size == 0:
        return idx
    drop = []
    for i in flat:  # a plateau that rises again is not a maximum
        j = i
        while j + 1 < y.size and y[j + 1] == y[i]:
            j += 1
        if j + 1 < y.size and y[j + 1] > y[i]:
            drop.append(i)
    return np.setdiff1d(idx, np.array(drop, dtype=int))


def _nms(pos: np.ndarray, score: np.ndarray, idx: Sequence[int], radius: float, taken: Sequence[float] = ()) -> list[int]:
    """Indices ``idx`` by decreasing score, each kept if farther than ``radius``
    (in ``pos``) from every kept one and from ``taken``."""
    kept: list[int] = []
    used = [float(t) for t in taken]
    for i in sorted(idx, key=lambda k: -score[k]):
        if all(abs(pos[i] - t) > radius for t in used):
            kept.append(int(i))
            used.append(float(pos[i]))
    return sorted(kept)


# ------------------------------------------------------------ thesis graph
def _distance_graph(C: BSplineCurve, mr: Multiresolution, j_star: int, u: np.ndarray) -> np.ndarray:
    X = C(u)
    if mr.finest == 0:
        return np.zeros(u.size)
    d = np.linalg.norm(X - mr.curve(j_star, "C0")(u), axis=1)
    extent = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0)))
    top = float(d.max())
    if top <= DISTANCE_FLOOR * max(extent, 1e-300):
        return np.zeros(u.size)
    return d / top


# --------------------------------------------------------- multiscale rule
def _chord_angles(s: np.ndarray, X: np.ndarray, w: float, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Signed angle between the chords back and forward by ``w`` (clipped to
    ``[lo, hi]``), its turn direction (sign), and the window length used."""
    a = np.maximum(s - w, lo)
    b = np.minimum(s + w, hi)
    A = np.c_[np.interp(a, s, X[:, 0]), np.interp(a, s, X[:, 1])]
    B = np.c_[np.interp(b, s, X[:, 0]), np.interp(b, s, X[:, 1])]
    v1, v2 = X - A, B - X
    cross = v1[:, 0] * v2[:, 1] - v1[:, 1] * v2[:, 0]
    dot = np.einsum("ij,ij->i", v1, v2)
    return np.arctan2(cross, dot), b - a


def _turning_excess(s, X, h, ratio, lo, hi) -> np.ndarray:
    """:math:`E_h` of the module doc, in radians."""
    ah, lh = _chord_angles(s, X, h, lo, hi)
    aH, lH = _chord_angles(s, X, ratio * h, lo, hi)
    same = np.maximum(0.0, np.sign(ah) * aH)
    scale = np.divide(lh, lH, out=np.zeros_like(lh), where=lH > 0)
    return np.maximum(0.0, np.abs(ah) - scale * same)


def _multiscale(
    C: BSplineCurve, u: np.ndarray, turn_deg: float, speed: tuple[np.ndarray, np.ndarray] | None
) -> tuple[np.ndarray, np.ndarray]:
    """Accepted grid indices and the strength (max over scales, radians)."""
    X = C(u)
    s = _length(X)
    ell = float(s[-1])
    if ell <= 0:
        return np.zeros(0, dtype=int), np.zeros(u.size)
    hi_turn = math.radians(turn_deg)
    lo_turn = SLOW_TURN_FACTOR * hi_turn
    rho = None
    if speed is not None:
        rho = np.interp(u, speed[0], speed[1])
    accepted: list[int] = []
    strength = np.zeros(u.size)
    for lev in sorted(SCALE_LEVELS, reverse=True):  # fine to coarse
        h = ell * 2.0**-lev
        zone = min(END_FRACTION * ell, END_SPANS * h)
        inner = (s > zone) & (s < ell - zone)
        bounds = np.r_[0.0, np.sort(s[accepted]), ell]
        k = np.clip(np.searchsorted(bounds, s, side="right") - 1, 0, bounds.size - 2)
        E = _turning_excess(s, X, h, COARSE_RATIO, bounds[k], bounds[k + 1])
        strength = np.maximum(strength, E)
        cand = [i for i in local_maxima(np.r_[0.0, E[1:-1], 0.0]) if inner[i] and E[i] >= lo_turn]
        ok = []
        for i in cand:
            if E[i] >= hi_turn:
                ok.append(i)
            elif rho is not None and SPEED_END_FRACTION * ell < s[i] < (1.0 - SPEED_END_FRACTION) * ell:
                near = np.abs(s - s[i]) <= h
                r = rho[near]
                r = r[np.isfinite(r)]
                if r.size and float(r.min()) < SLOW_SPEED:
                    ok.append(i)
        accepted += _nms(s, E, ok, NMS_RADIUS * h, taken=s[accepted])
    return np.array(sorted(accepted), dtype=int), strength


# ------------------------------------------------------------------- API
def segment(
    curve: BSplineCurve,
    method: str = DEFAULT_METHOD,
    threshold: float | None = None,
    speed: tuple[np.ndarray, np.ndarray] | None = None,
    info: dict | None = None,
) -> Segmentation:
    """Propose feature points on a (filtered) plane curve (thesis 4.6).

    Parameters
    ----------
    curve : BSplineCurve
        The curve, usually :func:`sketchwb_core.smoothing.tremor_filter`'s output.  One
        that is not cubic on uniform knots is first refitted
        (:meth:`sketchwb_core.multires.Multiresolution.of_curve`) for the level analysis.
    method : {"multiscale", "thesis"}
        See the module doc.
    threshold : float, optional
        Overrides the method's threshold, a finite number ``>= 0`` (above 1
        nothing is proposed): the thesis's ``tr`` on the normalised graph, or
        the multiscale turning excess as a fraction of a half turn (0.222 =
        40 degrees by default).
    speed : (params, relative speed), optional
        Pen speed relative to its median at curve parameters (from
        :func:`relative_speed`), for the multiscale speed cue.

    Returns
    -------
    Segmentation
        The proposed parameters and points, the threshold applied, the
        baseline level, the distance graph and (multiscale) each point's strength.

    Raises
    ------
    CurveError
        For a curve that is not plane or is rational, an unknown method, a
        threshold that is not a finite number ``>= 0``.  A curve that is
        a single point is not an error: it has no feature points (module doc).

    Notes
    -----
    ``"thesis"`` is the rule of thesis 4.6: the distance graph between the
    curve and its baseline level :math:`j^*` (the coarsest level with the
    curve's number of curvature sign changes), normalised, thresholded at
    :math:`tr`, local maxima kept.  ``"multiscale"`` (the default) takes the
    turning excess of chords at several scales tied to the level spans, fine
    to coarse, with the pen's slowing down as a cue.  See the module doc for both.

    References
    ----------
    L. Chieppa, thesis (2009), 4.6 and figures 4.8-4.12.

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.fitting import fit_stroke
    >>> xy = np.r_[np.c_[np.linspace(0, 1, 50), np.zeros(50)], np.c_[np.ones(50), np.linspace(0, 1, 50)][1:]]
    >>> seg = segment(fit_stroke(xy, level=5).curve)
    >>> np.round(seg.params, 2).tolist()
    [0.5]
    """
    _check_curve(curve)
    name = str(method).strip().lower()
    if name not in METHODS:
        raise CurveError(f"unknown segmentation method {method!r}; choose one of {', '.join(METHODS)}")
    if threshold is not None:
        thr = real_number(threshold, "threshold", minimum=0)
    crv = curve.require_polynomial("segmentation")
    if crv.is_point():
        return _point_segmentation(curve, name, None if threshold is None else thr, info)
    scale = magnitude_scale(crv.poles)  # exact: every measure below is scale-invariant
    dec = Multiresolution.of_curve(crv.scaled(1.0 / scale))
    fine, mr = dec.refit, dec.multires
    u = _grid(fine)
    c = curvature_sign_changes(fine)
    j_star, _ = baseline_level(mr, c)
    graph = _distance_graph(fine, mr, j_star, u)
    tr = thesis_threshold(graph, c)
    strength = None
    if name == "thesis":
        applied = tr if threshold is None else thr
        tr_graph = applied
        peaks = [i for i in local_maxima(graph) if graph[i] >= applied]
        a, b = fine.domain
        idx = _nms(u, graph, peaks, MERGE_RADIUS * (b - a))
    else:
        applied = CORNER_TURN / 180.0 if threshold is None else thr
        tr_graph = tr
        idx, E = _multiscale(fine, u, 180.0 * applied, speed)
        strength = E / math.pi
    params = u[np.asarray(idx, dtype=int)]
    pts = curve(params) if params.size else np.zeros((0, curve.dim))
    return Segmentation(
        method=name,
        curve=curve,
        params=params,
        points=pts,
        threshold=float(applied),
        baseline_level=int(j_star),
        curvature_changes=int(c),
        graph_params=u,
        graph=graph,
        graph_threshold=float(tr_graph),
        strength=strength,
        info=dict(info or {}),
    )


def _point_segmentation(curve: BSplineCurve, name: str, threshold: float | None, info: dict | None) -> Segmentation:
    """The result for a curve that is one point: no feature points, a zero graph."""
    u = _grid(curve)
    applied = (1.0 if name == "thesis" else CORNER_TURN / 180.0) if threshold is None else threshold
    facts = dict(info or {})
    facts["degenerate"] = "the curve is a single point (all its poles are equal): it has no feature points"
    return Segmentation(
        method=name,
        curve=curve,
        params=np.zeros(0),
        points=np.zeros((0, curve.dim)),
        threshold=float(applied),
        baseline_level=0,
        curvature_changes=0,
        graph_params=u,
        graph=np.zeros(u.size),
        graph_threshold=float(applied) if name == "thesis" else 1.0,
        strength=None if name == "thesis" else np.zeros(u.size),
        info=facts,
    )


# --------------------------------------------------------------- strokes
def drop_spikes(points: np.ndarray) -> np.ndarray:
    """Mask of the samples to keep: False at single wild samples.

    Sample ``k`` (not an end) is wild when it lies more than
    :data:`SPIKE_FACTOR` median steps from both neighbours and more than
    :data:`SPIKE_FACTOR` times farther from them than they are from each
    other (a jump out and straight back).  A pen reversal (a cusp) is not
    wild: its steps are ordinary.
    """
    X = np.asarray(points, dtype=float)
    keep = np.ones(X.shape[0], dtype=bool)
    if X.shape[0] < 5:
        return keep
    X = X / magnitude_scale(X)  # exact; the comparisons below are scale-invariant
    step = row_norms(np.diff(X, axis=0))
    med = float(np.median(step))
    if med <= 0:
        return keep
    back, fwd = step[:-1], step[1:]
    skip = row_norms(X[2:] - X[:-2])
    near = np.minimum(back, fwd)
    wild = (near > SPIKE_FACTOR * med) & (near > SPIKE_FACTOR * skip)
    keep[1:-1] = ~wild
    return keep


def relative_speed(points: np.ndarray, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pen speed over +- :data:`SPEED_WINDOW` samples divided by its median,
    at the chord-length parameters of ``points``; NaN where time stands still."""
    X = np.asarray(points, dtype=float)
    T = np.asarray(times, dtype=float)
    s = _length(X)
    n = s.size
    i = np.arange(n)
    a = np.clip(i - SPEED_WINDOW, 0, n - 1)
    b = np.clip(i + SPEED_WINDOW, 0, n - 1)
    dt = T[b] - T[a]
    with np.errstate(divide="ignore", invalid="ignore"):
        v = np.where(dt > 0, (s[b] - s[a]) / dt, np.nan)
    med = np.nanmedian(v) if np.any(np.isfinite(v)) else np.nan
    if not (np.isfinite(med) and med > 0):
        return s / max(s[-1], 1e-300), np.full(n, np.nan)
    return s / s[-1], v / med


def sample_turning(X: np.ndarray, arm: float) -> np.ndarray:
    """Signed turning angle (radians) of the polyline ``X`` at each sample.

    At sample :math:`k` (arc length :math:`s_k`) the angle between the chords
    :math:`X_k - X(s_k - a)` and :math:`X(s_k + a) - X_k`, with :math:`X(s)`
    the polyline at arc length :math:`s` and the arms :math:`a` = ``arm``
    clipped at the two ends (a sample near an end gets a shorter arm on that
    side instead of none); 0 at the two end samples.
    """
    s = _length(X)
    ell = float(s[-1])
    out = np.zeros(X.shape[0])
    if X.shape[0] < 3 or ell <= 0:
        return out
    out[1:-1] = _chord_angles(s, X, arm, np.zeros_like(s), np.full_like(s, ell))[0][1:-1]
    return out


def refine_on_samples(
    points: np.ndarray, params: Sequence[float], rho: np.ndarray | None = None
) -> np.ndarray:
    """Move accepted points onto the sharpest turn of the samples near them.

    The multiscale rule finds a corner on the filtered curve at a scale of
    :math:`2^{-4}` to :math:`2^{-6}` of the length; the corner of the drawing
    is where the *samples* turn.  Each accepted chord-length parameter
    :math:`p_i` is replaced by the parameter of the sample, within
    :data:`REFINE_REACH` of the way to the neighbouring points (the stroke's
    ends for the first and last point), with the largest turning angle
    :func:`sample_turning` over arms of :data:`REFINE_ARM` of the length (at
    least :data:`REFINE_ARM_SAMPLES` median steps).  Samples turning within
    :data:`REFINE_TIE` of that largest angle tie, and then the one where the
    pen was slowest (``rho``, the relative speed per sample, when given) is
    taken: the pen slows down at a corner (Sezgin et al. 2001).  Since every
    window stays between the neighbours, the order of the points is kept.

    Parameters
    ----------
    points : ndarray (N, 2)
        The cleaned samples (:func:`clean_samples`), whose chord-length
        parameters are the fitted curve's.
    params : sequence of float
        Accepted parameters in (0, 1), increasing.
    rho : ndarray (N,), optional
        Relative pen speed per sample (NaN where unknown).

    Returns
    -------
    ndarray
        The refined parameters, increasing, strictly inside (0, 1).

    References
    ----------
    L. Chieppa, thesis (2009), 4.6 (feature points at the finest level).
    T. M. Sezgin, T. Stahovich, R. Davis, PUI 2001 (pen speed at corners).
    """
    X = np.asarray(points, dtype=float)
    p = np.asarray(params, dtype=float)
    if p.size == 0 or X.shape[0] < 3:
        return p.copy()
    X = X / magnitude_scale(X)  # exact; angles and length ratios are scale-invariant
    s = _length(X)
    ell = float(s[-1])
    u = s / ell
    step = float(np.median(np.diff(s)))
    arm = max(REFINE_ARM * ell, REFINE_ARM_SAMPLES * step)
    turn = np.abs(sample_turning(X, arm))
    bounds = np.r_[0.0, p, 1.0]
    out = p.copy()
    for i in range(p.size):
        lo = p[i] - REFINE_REACH * (p[i] - bounds[i])
        hi = p[i] + REFINE_REACH * (bounds[i + 2] - p[i])
        idx = np.nonzero((u >= lo) & (u <= hi))[0]
        idx = idx[(idx > 0) & (idx < X.shape[0] - 1)]
        if idx.size == 0:
            continue
        top = float(turn[idx].max())
        if top <= 0:
            continue
        best = idx[turn[idx] >= (1.0 - REFINE_TIE) * top]
        k = int(best[np.argmax(turn[best])])
        if rho is not None and best.size > 1:
            r = rho[best]
            if np.any(np.isfinite(r)):
                k = int(best[np.nanargmin(r)])
        out[i] = u[k]
    return out


def corner_curve(
    points: np.ndarray, params: Sequence[float], filter_strength: float | None = None, level: int | None = None
) -> BSplineCurve | None:
    """The filtered stroke refitted piece by piece between its corners.

    One fit of the whole stroke rounds every corner over about a span of the
    fit and the filter (for a sparse stroke, whose fit level is low, a visible
    part of the drawing).  Here the samples are cut at the corner samples
    (``params`` are chord-length parameters of samples of ``points``, as
    :func:`refine_on_samples` returns them), each piece is fitted on its own
    level (:func:`stroke_level` of its samples; the fit interpolates its end
    samples, or the one that gives spans about as long as those of the
    one-piece fit on level ``level`` (default :func:`stroke_level` of all the
    samples) where the piece's samples leave that well posed), tremor-filtered
    keeping its end points
    (:func:`sketchwb_core.smoothing.tremor_filter`, C0; ``filter_strength``
    levels, at most the piece's fit level, or its discrepancy rule;
    :func:`segment_stroke` passes the strength the one-piece filter took) and put on
    its chord-length range; the pieces are joined into one curve with knots of
    multiplicity 3 at the corners (:func:`sketchwb_core.splitting.join_segments`).
    The result passes through every corner sample and is sharp there; its
    parameters are the chord-length parameters of the samples, as those of the
    one-piece fit.

    Returns None when a piece has fewer than 4 distinct samples (it cannot be
    fitted); the caller keeps the one-piece curve.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (fit and tremor filter), 4.6 (splitting at
    the feature points).
    """
    from .splitting import join_segments

    X = np.asarray(points, dtype=float)
    u = chord_parameters(X)
    cuts = [int(np.argmin(np.abs(u - p))) for p in params]
    bounds = [0] + cuts + [X.shape[0] - 1]
    if any(b - a < 3 for a, b in zip(bounds[:-1], bounds[1:])):
        return None
    pieces = []
    whole = stroke_level(X) if level is None else int(level)
    for a, b in zip(bounds[:-1], bounds[1:]):
        P = X[a : b + 1]
        # spans about as long as those of the one-piece fit, where the piece's samples allow
        j = max(stroke_level(P), math.ceil(whole + math.log2(max(u[b] - u[a], 1e-300)) - 1e-9))
        j = int(min(max(j, 0), max(finest_well_posed_level(P.shape[0]), 0), DEFAULT_MAX_LEVEL))
        fit = fit_stroke(P, level=j)
        strength = None if filter_strength is None else min(float(filter_strength), float(fit.level))
        crv, _ = tremor_filter(fit, strength)
        lo, hi = float(u[a]), float(u[b])
        pieces.append(crv.reparametrized(lo, hi))
    return join_segments(pieces)


def stroke_level(points: np.ndarray) -> int:
    """Fit level for segmentation: about two samples a span, but no span
    shorter than the largest gap between samples (else the fit rings where
    the pen moved fast): :math:`\\min(\\lfloor\\log_2(N/2)\\rfloor,
    \\lfloor\\log_2(1/\\max_k \\Delta u_k)\\rfloor)`, at most
    :data:`SEGMENT_MAX_LEVEL` and at most the finest well-posed level of the
    fit (:func:`sketchwb_core.fitting.finest_well_posed_level`)."""
    N = points.shape[0]
    gap = float(np.max(np.diff(chord_parameters(points))))
    j = min(math.floor(math.log2(max(N / 2.0, 1.0))), math.floor(math.log2(1.0 / gap)))
    return int(min(max(j, 0), SEGMENT_MAX_LEVEL, DEFAULT_MAX_LEVEL, max(finest_well_posed_level(N), 0)))


def sample_roughness(points: np.ndarray) -> float:
    """Length of the polyline of the samples over that of every :data:`ROUGH_STRIDE`-th sample.

    About 1 for a pen whose jitter is small against its step; much more when
    the samples are mostly noise (then the turning of single samples means
    nothing, and :func:`end_hooks` and :func:`refine_on_samples` are not used).
    """
    X = np.asarray(points, dtype=float)
    if X.shape[0] < 2 * ROUGH_STRIDE:
        return 1.0
    X = X / magnitude_scale(X)  # exact; the ratio is scale-invariant
    idx = np.r_[np.arange(0, X.shape[0] - 1, ROUGH_STRIDE), X.shape[0] - 1]
    full = float(_length(X)[-1])
    coarse = float(_length(X[idx])[-1])
    return full / coarse if coarse > 0 else math.inf


def end_hooks(points: np.ndarray) -> tuple[int, int]:
    """Pen hooks at the two ends: ``(first, last)``, the samples to keep are ``first..last``.

    A hook is the short tick a pen often draws as it lands or lifts: within
    :data:`HOOK_FRACTION` of the length from an end the samples turn by more
    than :data:`HOOK_TURN` degrees (:func:`sample_turning`, arms of
    :data:`HOOK_ARM` of the length, at least two median steps, cut at the
    end).  The samples beyond the sharpest such turn are dropped; the turning
    sample becomes the end.  A closed stroke (first sample = last), or one of
    fewer than :data:`HOOK_MIN_SAMPLES` samples, or whose samples are mostly
    noise (:func:`sample_roughness` above :data:`ROUGH_LIMIT`), is left as it is.
    """
    X = np.asarray(points, dtype=float)
    n = X.shape[0]
    if n < HOOK_MIN_SAMPLES or np.array_equal(X[0], X[-1]) or sample_roughness(X) > ROUGH_LIMIT:
        return 0, n - 1
    X = X / magnitude_scale(X)  # exact; angles and length ratios are scale-invariant
    s = _length(X)
    ell = float(s[-1])
    if ell <= 0:
        return 0, n - 1
    arm = max(HOOK_ARM * ell, 2.0 * float(np.median(np.diff(s))))
    turn = np.abs(sample_turning(X, arm))
    limit = math.radians(HOOK_TURN)
    first, last = 0, n - 1
    near = np.nonzero((s <= HOOK_FRACTION * ell) & (np.arange(n) > 0))[0]
    if near.size and turn[near].max() > limit:
        first = int(near[np.argmax(turn[near])])
    near = np.nonzero((s >= (1.0 - HOOK_FRACTION) * ell) & (np.arange(n) < n - 1))[0]
    if near.size and turn[near].max() > limit:
        last = int(near[np.argmax(turn[near])])
    if last - first < 3:
        return 0, n - 1
    return first, last


def clean_samples(points: Any, times: Any = None) -> tuple[np.ndarray, np.ndarray | None, int, int, int]:
    """The samples :func:`segment_stroke` works on: ``(X, T, repeats, spikes, hook samples)``.

    Consecutive repeats, single wild samples (:func:`drop_spikes`) and the
    samples of pen hooks at the ends (:func:`end_hooks`) are dropped, with
    their times; ``T`` is None when no usable times were given.  The fitted
    curve's parameters are the chord-length parameters of ``X``.
    """
    X = plane_points(points, "segmentation")
    T = None
    if times is not None:
        T = np.array(times, dtype=float).ravel()
        if T.shape[0] != X.shape[0]:
            raise CurveError(f"times must have one value per point ({X.shape[0]}), got {T.shape[0]}")
        if not np.all(np.isfinite(T)) or np.any(np.diff(T) < 0):
            T = None  # unusable: the speed cue is left out
    if X.shape[0] == 0:
        raise CurveError("no points given")
    # the same repeat rule as sketchwb_core.fitting.clean_points, keeping the times aligned
    keep = np.r_[True, distinct_steps(X)]
    dup = int(X.shape[0] - keep.sum())
    X = X[keep]
    T = T[keep] if T is not None else None
    spikes = drop_spikes(X)
    nspk = int(X.shape[0] - spikes.sum())
    X = X[spikes]
    T = T[spikes] if T is not None else None
    if nspk:  # removing a spike can leave a repeat behind
        keep = np.r_[True, distinct_steps(X)]
        dup += int(X.shape[0] - keep.sum())
        X = X[keep]
        T = T[keep] if T is not None else None
    first, last = end_hooks(X)
    nhook = int(X.shape[0] - (last - first + 1))
    X = X[first : last + 1]
    T = T[first : last + 1] if T is not None else None
    return X, T, dup, nspk, nhook


def segment_stroke(
    points: Any,
    times: Any = None,
    method: str = DEFAULT_METHOD,
    threshold: float | None = None,
    level: int | None = None,
    filter_strength: float | None = None,
) -> Segmentation:
    """Fit, filter and segment pen samples (thesis 4.5-4.6).

    The samples lose their consecutive repeats and single wild samples
    (:func:`drop_spikes`), are fitted on level ``level`` (default
    :func:`stroke_level`) by :func:`sketchwb_core.fitting.fit_stroke`, filtered by
    :func:`sketchwb_core.smoothing.tremor_filter` (``filter_strength`` levels, default
    its discrepancy rule) and segmented by :func:`segment`.  Pen times, if
    given (one per point), feed the multiscale speed cue; times that are not
    finite or go backwards are left out (``info["speed_cue"]`` is then False).

    With the multiscale rule the accepted points are then moved onto the
    sharpest turn of the samples near them (:func:`refine_on_samples`; not for
    samples that are mostly noise, :func:`sample_roughness`) and the curve
    returned is the stroke refitted between them (:func:`corner_curve`), which
    keeps the corners the samples show; ``info["corner_fit"]`` says whether
    that refit was possible.  Short sharp ticks at the two ends (pen hooks,
    :func:`end_hooks`) are dropped before the fit (``info["dropped_hook_samples"]``);
    the parameters are chord-length parameters of the samples kept
    (:func:`clean_samples`).

    Ranges, checked before any work: ``level`` a whole number from 0 to the
    finest well-posed level of the cleaned samples
    (:func:`sketchwb_core.fitting.finest_well_posed_level`), ``filter_strength``
    a finite number in ``[0, level]``, ``threshold`` as in :func:`segment`.
    """
    if str(method).strip().lower() not in METHODS:
        raise CurveError(f"unknown segmentation method {method!r}; choose one of {', '.join(METHODS)}")
    if threshold is not None:
        real_number(threshold, "threshold", minimum=0)
    if filter_strength is not None:
        real_number(filter_strength, "filter strength", minimum=0)
    X, T, dup, nspk, nhook = clean_samples(points, times)
    if X.shape[0] < 4:
        raise CurveError(f"a stroke needs at least 4 distinct points, got {X.shape[0]}")
    j = stroke_level(X) if level is None else level
    fit = fit_stroke(X, level=j)
    curve, L = tremor_filter(fit, filter_strength)
    speed = relative_speed(X, T) if T is not None else None
    info = {
        "points": int(X.shape[0]),
        "dropped_duplicates": dup,
        "dropped_spikes": nspk,
        "dropped_hook_samples": nhook,
        "fit_level": int(fit.level),
        "filter_level": float(L),
        "speed_cue": speed is not None,
    }
    seg = segment(curve, method, threshold, speed=speed, info=info)
    if seg.method == "multiscale" and seg.params.size:
        rho = None if speed is None else speed[1]
        rough = sample_roughness(X) > ROUGH_LIMIT
        new = seg.params if rough else refine_on_samples(X, seg.params, rho)
        sharp = corner_curve(X, new, fit.level - L if filter_strength is None else filter_strength, fit.level)
        if sharp is not None:
            curve = sharp
        seg = replace(seg, curve=curve, params=new, points=curve(new),
                      info={**seg.info, "corner_fit": sharp is not None})
    return seg
