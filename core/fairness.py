"""Fairness report: the curvature of a curve, or of a chain of curves, as numbers (thesis ch. 5).

The thesis judges the fairness of its sketched curves by eye, on the curvature
plot and comb (ch. 5, figures 5.2-5.14).  Following Farin's rule of thumb (a
curve is fair when its curvature plot is continuous and made of few monotone
pieces), :func:`fairness_report` measures what the eye looks for:

* **curvature extrema** - how many monotone pieces the curvature plot has.
  Inside each span the curvature is an analytic function of the parameter, and
  the sign of its derivative is the sign of a *polynomial* (below), whose roots
  are found exactly (Chebyshev colleague matrix, then Newton polishing) instead
  of by differencing samples.  The span ends (both one-sided values at a knot),
  those roots and a few Chebyshev nodes of every span give an ordered sequence
  of curvature values between which the curvature is monotone.  An extremum is
  a turn of that sequence by more than ``rel_tol`` times the largest
  curvature (a hysteresis, so rounding noise on a circle's constant curvature
  counts nothing).  The ends of an open curve are not extrema; on a closed
  curve or chain the sequence is cyclic (the seam counts like any point).
  A knot where the curvature turns (a kink of the plot) counts too, and a
  jump against the trend counts twice (the plot turns on both sides of it).
* **curvature sign changes** (inflections) for plane curves: a space curve whose
  poles lie in one plane counts as a plane curve (signed curvature seen from
  the side of the plane's normal, chosen with its largest coordinate
  positive, so ``+z`` for the XY plane, as in
  :func:`~sketchwb_core.curvature.signed_curvature`).  A non-planar space curve has
  only the unsigned curvature, which has no sign: its report gives the sign
  changes of the *torsion* instead (where it twists the other way), and no
  inflections.  Values within ``zero_tol`` of zero have no sign.
* **curvature and radius minimum and maximum** (the unsigned curvature, with the
  curve, parameter and point where they are reached): exact, because the
  extremes lie among the sequence's points and the curvature's zeros.
* **curvature jumps at interior knots**, :math:`|k(u^+) - k(u^-)|`, absolute and
  relative to the larger of the two values (0 to 2; signed curvature for plane
  curves, so a jump from ``+k`` to ``-k`` is ``2k``).
* **G0 / G1 / G2 gaps at the joins** of a chain (and at the seam of a closed
  one): the distance of the end points, the angle between the tangents in
  degrees, and the difference of the curvature vectors, absolute and relative
  to the larger one.
* **a robust comb scale**: :func:`robust_comb_scale` (the Curvature comb
  object's default): an upper percentile of the unsigned curvature over arc
  length, so that a spike at a corner, short in arc length, does not set the
  scale, capped at a multiple of the median, so that tight bends over a larger
  share of the length do not shrink the teeth either; beside it the 95th
  percentile of the curvature (Gauss-Legendre nodes on every span, weighted by
  arc length), which :func:`sketchwb_core.curvature.auto_scale` scales to.
* **the deviation from a source curve**, if one is given:
  :func:`sketchwb_core.distance_certified.certified_deviation`.

The curvature's derivative and zeros on every span come from exact polynomial
forms (:mod:`sketchwb_core.curvature_polynomials`).

References
----------
L. Chieppa, thesis (2009), ch. 5; G. Farin, *Curves and Surfaces for CAGD*,
5th ed., 2002 (fairing: the curvature plot); M. P. do Carmo, *Differential
Geometry of Curves and Surfaces*, 1976, 1-5 (curvature, torsion).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from typing import Any, Sequence

import numpy as np
from .bspline import BSplineCurve, CurveError, bounding_diagonal, magnitude_scale
from .checks import real_number
from .curvature import AUTO_PERCENTILE, AUTO_TOOTH_FRACTION, SPEED_REL_TOL, auto_scale, curvature_vector, extent
from .curvature_polynomials import SpanPolynomials, real_roots
from .distance_certified import certified_deviation

__all__ = [
    "fairness_report",
    "FairnessReport",
    "CurvaturePoint",
    "KnotJump",
    "JoinGap",
    "Deviation",
    "EXTREMUM_REL_TOL",
    "ZERO_REL_TOL",
    "PLANE_REL_TOL",
    "CLOSED_REL_TOL",
    "MAX_SPANS",
    "robust_comb_scale",
    "ROBUST_PERCENTILE",
    "ROBUST_SPREAD",
]

#: Default hysteresis of :func:`fairness_report`: a turn of the curvature by less than this
#: fraction of the largest curvature is not an extremum.
EXTREMUM_REL_TOL = 1e-8
#: Curvature (or torsion) within this fraction of its largest value has no sign.
ZERO_REL_TOL = 1e-9
#: Poles within this fraction of the chain's size of one plane: a plane curve.
PLANE_REL_TOL = 1e-9
#: A chain whose last end lies within this fraction of its size of its first start is closed.
CLOSED_REL_TOL = 1e-9
#: The most spans (all curves together) a report takes.
MAX_SPANS = 20_000
#: Chebyshev nodes per span added to the sequence of curvature values (a safety net).
NODES_PER_SPAN = 8
#: :func:`robust_comb_scale`: the upper curvature percentile (over arc length) the teeth are scaled to ...
ROBUST_PERCENTILE = 90.0
#: ... but never more than this many times the median curvature (so the median tooth is at least
#: ``fraction / ROBUST_SPREAD`` of the size).
ROBUST_SPREAD = 5.0
#: Gauss-Legendre nodes per piece, and pieces per span, for the arc length and the curvature percentile.
GAUSS_NODES = 16
GAUSS_PIECES = 4


# ------------------------------------------------------------------ results
@dataclass(frozen=True)
class CurvaturePoint:
    """A place on the chain and its curvature.

    Attributes
    ----------
    curve : int
        Index of the curve in the chain (0 for a single curve).
    u : float
        Parameter on that curve (its own parametrisation, as given).
    curvature : float
        Signed curvature for plane curves (in the chain's direction: a curve
        the chain takes reversed has its sign flipped), unsigned for space
        curves; the minimum and maximum report the unsigned value.
    point : list of float
        The point of the curve there.
    kind : str
        ``"max"`` / ``"min"`` for an extremum, ``"inflection"``, ``"torsion"``, or ``""``.
    """

    curve: int
    u: float
    curvature: float
    point: list
    kind: str = ""


@dataclass(frozen=True)
class KnotJump:
    """The curvature on both sides of an interior knot.

    ``absolute`` is :math:`|k(u^+) - k(u^-)|`, ``relative`` that over
    :math:`\\max(|k(u^-)|, |k(u^+)|)` (0 when both are 0); ``angle_degrees`` is
    the turn of the tangent there (0 unless the knot is a corner).
    """

    curve: int
    u: float
    left: float
    right: float
    absolute: float
    relative: float
    angle_degrees: float = 0.0


@dataclass(frozen=True)
class JoinGap:
    """Geometric continuity where curve ``first`` ends and ``second`` starts.

    Attributes
    ----------
    first, second : int
        The curves (``second`` is 0 for the seam of a closed chain).
    point : list of float
        The end of ``first``.
    g0 : float
        Distance between the end and the start (model units).
    g1_degrees : float
        Angle between the tangents (0 for a tangent join).
    curvature_left, curvature_right : float
        Curvature on both sides (signed for plane chains).
    g2_absolute : float
        Length of the difference of the curvature vectors.
    g2_relative : float
        ``g2_absolute`` over the larger curvature (0 when both are 0).
    """

    first: int
    second: int
    point: list
    g0: float
    g1_degrees: float
    curvature_left: float
    curvature_right: float
    g2_absolute: float
    g2_relative: float


@dataclass(frozen=True)
class Deviation:
    """Distance of a curve from its source (:func:`~sketchwb_core.distance_certified.certified_deviation`).

    ``hausdorff`` is the two-sided geometric distance (an upper estimate),
    ``hausdorff_lower`` a distance actually attained, ``parametric`` the
    certified bound at equal parameters; ``at`` and ``side`` say where.
    """

    curve: int
    hausdorff: float
    hausdorff_lower: float
    parametric: float
    at: float
    side: str


@dataclass(frozen=True)
class FairnessReport:
    """The numbers of :func:`fairness_report`; :meth:`to_dict` gives them as JSON-safe values.

    Attributes
    ----------
    curves : int
        Curves in the chain.
    dim : int
        2 or 3.
    planar : bool
        The chain lies in one plane (signed curvature, inflections).
    plane_normal : list of float or None
        The normal the signed curvature is seen from (``[0, 0, 1]`` in 2-D).
    closed : bool
        The chain's last end meets its first start (the sequence is cyclic).
    reversed : list of bool
        Curves taken in the opposite direction to chain them end to start.
    length : float
        Total arc length.
    curvature_extrema : int
        Number of curvature extrema (module documentation).
    extrema : list of CurvaturePoint
        Where they are.
    curvature_sign_changes : int or None
        Inflections of a plane chain; None for a space chain.
    inflections : list of CurvaturePoint
        Where the curvature changes sign.
    torsion_sign_changes : int or None
        Sign changes of the torsion of a non-planar chain; None for a plane one.
    curvature_min, curvature_max : CurvaturePoint
        Unsigned curvature extremes and where they are.
    radius_min, radius_max : float
        ``1 / curvature_max`` and ``1 / curvature_min`` (infinite where straight).
    singular_ends : list of CurvaturePoint
        Ends of curves whose parametrisation stops there (zero speed, as with
        coincident end poles): the curvature is left out there and is unbounded
        nearby in general, so ``curvature_max`` is infinite, at the first of them.
    knot_jumps : list of KnotJump
        Every interior knot of every curve.
    max_knot_jump, max_relative_knot_jump : KnotJump or None
        The largest absolute and the largest relative jump.
    joins : list of JoinGap
        Every join of the chain (and the seam of a closed chain or curve).
    max_g0, max_g1_degrees, max_g2_relative : float
        Worst gaps over the joins (0 without joins).
    comb_scale : float
        :func:`robust_comb_scale` of the curves (the comb object's default).
    comb_curvature : float
        The ``comb_percentile`` percentile of the curvature over arc length.
    comb_percentile : float
    deviation : list of Deviation
        One per curve that has a source.
    rel_tol, zero_tol : float
        The extremum hysteresis (relative) and the curvature that counts as zero (absolute).
    """

    curves: int
    dim: int
    planar: bool
    plane_normal: list | None
    closed: bool
    reversed: list
    length: float
    curvature_extrema: int
    extrema: list
    curvature_sign_changes: int | None
    inflections: list
    torsion_sign_changes: int | None
    curvature_min: CurvaturePoint
    curvature_max: CurvaturePoint
    radius_min: float
    radius_max: float
    singular_ends: list
    knot_jumps: list
    max_knot_jump: KnotJump | None
    max_relative_knot_jump: KnotJump | None
    joins: list
    max_g0: float
    max_g1_degrees: float
    max_g2_relative: float
    comb_scale: float
    comb_curvature: float
    comb_percentile: float
    deviation: list = field(default_factory=list)
    rel_tol: float = EXTREMUM_REL_TOL
    zero_tol: float = 0.0

    @property
    def max_deviation(self) -> float | None:
        """The largest two-sided deviation from the sources (None without sources)."""
        return max((d.hausdorff for d in self.deviation), default=None)

    def to_dict(self) -> dict:
        """Every field as plain JSON values: non-finite floats (an infinite radius) become ``None``."""
        d = _json_safe(asdict(self))
        d["max_deviation"] = _json_safe(self.max_deviation)
        return d


def _json_safe(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, np.ndarray):
        return _json_safe(x.tolist())
    return x


# --------------------------------------------------------------- the chain
def _as_chain(curves: Any) -> list[BSplineCurve]:
    if isinstance(curves, BSplineCurve):
        return [curves]
    if isinstance(curves, (str, bytes)) or not isinstance(curves, Sequence) and not isinstance(curves, np.ndarray):
        raise CurveError(f"a fairness report takes a BSplineCurve or a list of them, got {type(curves).__name__}")
    chain = list(curves)
    if not chain:
        raise CurveError("a fairness report needs at least one curve")
    for i, c in enumerate(chain):
        if not isinstance(c, BSplineCurve):
            raise CurveError(f"curve {i} of the chain is a {type(c).__name__}, not a BSplineCurve")
    dims = {c.dim for c in chain}
    if len(dims) > 1:
        raise CurveError("the curves of a chain must all be 2-D or all 3-D")
    return chain


def _orient(chain: list[BSplineCurve]) -> list[bool]:
    """Which curves to reverse so that each one starts where the previous one ends."""
    if len(chain) == 1:
        return [False]
    ends = [(np.asarray(c(c.domain[0])), np.asarray(c(c.domain[1]))) for c in chain]
    first, second = ends[0], ends[1]
    d_end = min(np.linalg.norm(first[1] - q) for q in second)
    d_start = min(np.linalg.norm(first[0] - q) for q in second)
    flips = [bool(d_start < d_end)]
    tail = first[0] if flips[0] else first[1]
    for s, e in ends[1:]:
        flip = bool(np.linalg.norm(e - tail) < np.linalg.norm(s - tail))
        flips.append(flip)
        tail = s if flip else e
    return flips


def _plane(chain: list[BSplineCurve]) -> tuple[bool, np.ndarray | None, np.ndarray | None]:
    """(planar, origin, 3x3 frame with the normal last) of the chain's poles."""
    if chain[0].dim == 2:
        return True, None, None
    P = np.vstack([c.poles for c in chain])
    size = bounding_diagonal(P)
    o = P.mean(axis=0)
    _, _, vt = np.linalg.svd((P - o) / max(size, 1e-300))
    n = vt[2]
    if n[np.argmax(np.abs(n))] < 0:
        n = -n
    if float(np.max(np.abs((P - o) @ n))) > PLANE_REL_TOL * size:
        return False, None, None
    e1 = vt[0] - n * float(vt[0] @ n)
    e1 = e1 / np.linalg.norm(e1)
    e2 = np.cross(n, e1)
    return True, o, np.vstack([e1, e2, n])


def _in_plane(c: BSplineCurve, o: np.ndarray | None, frame: np.ndarray | None) -> BSplineCurve:
    if frame is None:
        return c
    P = (c.poles - o) @ frame[:2].T
    return BSplineCurve.construct_fast(c.degree, c.knots, P, c.weights)


def _zigzag(v: np.ndarray, tol: float) -> list[tuple[int, str]]:
    """``(index, "max" | "min")`` where the sequence ``v`` turns by more than ``tol`` (the ends excluded)."""
    turns: list[tuple[int, str]] = []
    n = v.size
    if n < 3:
        return turns
    lo = hi = 0
    direction = 0
    cur = 0
    for i in range(1, n):
        if direction == 0:
            if v[i] > v[hi]:
                hi = i
            if v[i] < v[lo]:
                lo = i
            if v[hi] - v[lo] > tol:
                if hi > lo:
                    direction, cur = 1, hi
                    if lo != 0:
                        turns.append((lo, "min"))
                else:
                    direction, cur = -1, lo
                    if hi != 0:
                        turns.append((hi, "max"))
        elif direction > 0:
            if v[i] >= v[cur]:
                cur = i
            elif v[cur] - v[i] > tol:
                turns.append((cur, "max"))
                direction, cur = -1, i
        else:
            if v[i] <= v[cur]:
                cur = i
            elif v[i] - v[cur] > tol:
                turns.append((cur, "min"))
                direction, cur = 1, i
    return turns


def _turns(v: np.ndarray, tol: float, cyclic: bool) -> list[tuple[int, str]]:
    if v.size == 0 or float(v.max() - v.min()) <= tol:
        return []
    if not cyclic:
        return _zigzag(v, tol)
    m = int(np.argmax(v))
    order = np.r_[np.arange(m, v.size), np.arange(0, m), m]
    inner = _zigzag(v[order], tol)
    return [(m, "max")] + [(int(order[i]), kind) for i, kind in inner]


def _sign_changes(k: np.ndarray, zero: float, cyclic: bool) -> list[tuple[int, int]]:
    """Pairs of indices (last of one sign, first of the other) of the sign changes of ``k``."""
    idx = np.nonzero(np.abs(k) > zero)[0]
    if idx.size < 2:
        return []
    s = np.sign(k[idx])
    ch = np.nonzero(s[1:] != s[:-1])[0]
    pairs = [(int(idx[i]), int(idx[i + 1])) for i in ch]
    if cyclic and s[-1] != s[0]:
        pairs.append((int(idx[-1]), int(idx[0])))
    return pairs


def fairness_report(
    curves: BSplineCurve | Sequence[BSplineCurve],
    source: BSplineCurve | Sequence[BSplineCurve | None] | None = None,
    rel_tol: float = EXTREMUM_REL_TOL,
    closed: bool | None = None,
    orient: bool = True,
) -> FairnessReport:
    """Curvature extrema, inflections, curvature jumps, join gaps, comb scale and deviation.

    Parameters
    ----------
    curves : BSplineCurve or sequence of BSplineCurve
        One curve, or a chain (a wire) of curves in order, 2-D or 3-D,
        polynomial or rational, of any degree.
    source : BSplineCurve or sequence, optional
        The curve each one was made from: its deviation from it is reported
        (:func:`~sketchwb_core.distance_certified.certified_deviation`).  For a
        chain, one source (or None) per curve.
    rel_tol : float
        Hysteresis of the extremum count, relative to the largest curvature
        (``0 < rel_tol < 1``).
    closed : bool, optional
        Whether the last end meets the first start (a cyclic curvature
        sequence and a seam join); by default when they lie within
        :data:`CLOSED_REL_TOL` of the chain's size of each other.
    orient : bool
        Reverse curves of a chain whose far end meets the previous curve
        (False: take each curve as given).

    Returns
    -------
    FairnessReport
        See the module documentation for what each number means.

    Raises
    ------
    CurveError
        For anything that is not a curve or a list of curves, mixed
        dimensions, a curve of zero length or with zero speed somewhere (its
        curvature is undefined there), too many spans (:data:`MAX_SPANS`), a
        ``rel_tol`` out of range, a source list of the wrong length.

    Notes
    -----
    The thesis judges fairness by eye on the curvature plot and comb
    (ch. 5); the report gives those judgements as numbers.

    Examples
    --------
    An ellipse with half axes 2 and 1, as three rational quadratic arcs: its
    curvature has 4 extrema (the axis ends), from :math:`b/a^2 = 0.25` to
    :math:`a/b^2 = 2`, and no inflection.

    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> ang = np.deg2rad([10, 70, 130, 190, 250, 310, 370])
    >>> w = np.cos(np.deg2rad(60))
    >>> P = np.c_[np.cos(ang), np.sin(ang)]
    >>> P[1::2] /= w
    >>> ellipse = BSplineCurve(2, [0, 0, 0, 1, 1, 2, 2, 3, 3, 3], P * [2, 1], [1, w, 1, w, 1, w, 1])
    >>> r = fairness_report(ellipse)
    >>> r.closed, r.curvature_extrema, r.curvature_sign_changes
    (True, 4, 0)
    >>> round(r.curvature_min.curvature, 9), round(r.curvature_max.curvature, 9)
    (0.25, 2.0)
    """
    chain = _as_chain(curves)
    rel_tol = real_number(rel_tol, "rel_tol", 0.0, 1.0)
    if not 0.0 < rel_tol < 1.0:
        raise CurveError(f"rel_tol must lie strictly between 0 and 1, got {rel_tol!r}")
    sources = _sources(source, len(chain))
    for i, c in enumerate(chain):
        if c.is_point():
            raise CurveError(f"curve {i} is a single point: it has no curvature")
    n_spans = sum(np.unique(c.knots).size - 1 for c in chain)
    if n_spans > MAX_SPANS:
        raise CurveError(f"the curves have {n_spans} spans; a fairness report takes at most {MAX_SPANS}")
    flips = _orient(chain) if orient else [False] * len(chain)
    oriented = [c.reversed() if f else c for c, f in zip(chain, flips)]
    planar, origin, frame = _plane(oriented)
    if chain[0].dim == 2:
        normal = [0.0, 0.0, 1.0]
    else:
        normal = frame[2].tolist() if planar else None
    scale = max(magnitude_scale(c.poles) for c in oriented)
    size = bounding_diagonal(np.vstack([c.poles for c in oriented]))
    start = np.asarray(oriented[0](oriented[0].domain[0]), dtype=float)
    end = np.asarray(oriented[-1](oriented[-1].domain[1]), dtype=float)
    if closed is None:
        closed = bool(np.linalg.norm(end - start) <= CLOSED_REL_TOL * size)
    closed = bool(closed)

    seq, inflection_roots, singular, k_gauss, w_gauss = _scan(chain, oriented, flips, planar, origin, frame, scale)
    v = seq.finish()
    kref = float(np.max(np.abs(v))) if v.size else 0.0
    straight = kref <= 1e-12 / max(size, 1e-300)
    tol = rel_tol * kref
    zero = ZERO_REL_TOL * kref
    cyclic = closed

    def point(ci: int, u: float) -> list:
        c = chain[ci]
        return np.asarray(c(_orig_u(c, flips[ci], u)), dtype=float).tolist()

    def place(i: int, kind: str = "", value: float | None = None) -> CurvaturePoint:
        ci, u = int(seq.curve[i]), float(seq.u[i])
        kv = float(v[i]) if value is None else value
        return CurvaturePoint(ci, _orig_u(chain[ci], flips[ci], u), kv, point(ci, u), kind)

    extrema = []
    if not straight:
        for i, kind in _turns(v, tol, cyclic):
            extrema.append(place(i, kind))
        extrema.sort(key=lambda e: (e.curve, e.u) if not flips[e.curve] else (e.curve, -e.u))
    inflections: list[CurvaturePoint] = []
    sign_changes = None
    if planar:
        pairs = [] if straight else _sign_changes(v, zero, cyclic)
        for i, j in pairs:
            ci, u = _inflection_place(seq, i, j, inflection_roots)
            inflections.append(CurvaturePoint(ci, _orig_u(chain[ci], flips[ci], u), 0.0, point(ci, u), "inflection"))
        sign_changes = len(pairs)
    torsion_changes = None
    if not planar:
        tv = seq.torsion_array()
        tz = ZERO_REL_TOL * float(np.max(np.abs(tv))) if tv.size else 0.0
        torsion_changes = len(_sign_changes(tv, tz, cyclic))
    av = np.abs(v)
    imax, imin = int(np.argmax(av)), int(np.argmin(av))
    kmin_value = 0.0 if av[imin] <= zero else float(av[imin])
    cmax = place(imax, "max", float(av[imax]))
    stops = [CurvaturePoint(ci, _orig_u(chain[ci], flips[ci], u), math.inf, point(ci, u), "zero speed")
             for ci, u in singular]
    if stops:  # the curvature grows without bound towards an end where the parametrisation stops
        cmax = CurvaturePoint(stops[0].curve, stops[0].u, math.inf, stops[0].point, "max")
    cmin = place(imin, "min", kmin_value)
    jumps = seq.knot_jumps(chain, flips)
    joins = _joins(oriented, planar, frame, closed, singular)
    kq = _weighted_percentile(np.concatenate(k_gauss), np.concatenate(w_gauss), AUTO_PERCENTILE)
    length = float(np.concatenate(w_gauss).sum())
    devs = [_deviation(i, c, s) for i, (c, s) in enumerate(zip(chain, sources)) if s is not None]
    return FairnessReport(
        curves=len(chain),
        dim=chain[0].dim,
        planar=planar,
        plane_normal=normal,
        closed=closed,
        reversed=flips,
        length=length,
        curvature_extrema=len(extrema),
        extrema=extrema,
        curvature_sign_changes=sign_changes,
        inflections=inflections,
        torsion_sign_changes=torsion_changes,
        curvature_min=cmin,
        curvature_max=cmax,
        radius_min=1.0 / cmax.curvature if cmax.curvature > 0 else math.inf,
        singular_ends=stops,
        radius_max=1.0 / cmin.curvature if cmin.curvature > 0 else math.inf,
        knot_jumps=jumps,
        max_knot_jump=max(jumps, key=lambda j: j.absolute, default=None),
        max_relative_knot_jump=max(jumps, key=lambda j: j.relative, default=None),
        joins=joins,
        max_g0=max((j.g0 for j in joins), default=0.0),
        max_g1_degrees=max((j.g1_degrees for j in joins), default=0.0),
        max_g2_relative=max((j.g2_relative for j in joins), default=0.0),
        comb_scale=_comb_scale(chain, kq),
        comb_curvature=kq,
        comb_percentile=float(AUTO_PERCENTILE),
        deviation=devs,
        rel_tol=rel_tol,
        zero_tol=zero,
    )


def _scan(chain: list[BSplineCurve], oriented: list[BSplineCurve], flips: list[bool], planar: bool,
          origin: np.ndarray | None, frame: np.ndarray | None, scale: float):
    """Walk every span of the chain: the curvature sequence, the zeros of the curvature, arc-length samples.

    Returns ``(sequence, inflection_roots, singular, k_gauss, w_gauss)``: the
    :class:`_Sequence`, the ``(curve, u)`` roots of :math:`A \\times B` of a plane chain,
    the ``(curve, u)`` ends where a curve's parametrisation stops (zero speed: left out
    of the sequence, the curvature is unbounded there), and the unsigned curvature with
    its arc-length weights at the Gauss-Legendre nodes of every span.
    """
    seq = _Sequence()
    inflection_roots: list[tuple[int, float]] = []
    singular: list[tuple[int, float]] = []
    k_gauss, w_gauss = [], []
    g, gw = np.polynomial.legendre.leggauss(GAUSS_NODES)
    edges = np.linspace(-1.0, 1.0, GAUSS_PIECES + 1)
    g = (0.5 * (edges[:-1, None] + edges[1:, None]) + 0.5 * (edges[1:, None] - edges[:-1, None]) * g).ravel()
    gw = np.tile(gw / GAUSS_PIECES, GAUSS_PIECES)
    nodes = np.sort(np.cos(np.pi * (np.arange(NODES_PER_SPAN) + 0.5) / NODES_PER_SPAN))
    for ci, c in enumerate(oriented):
        unit = _in_plane(c, origin, frame).scaled(1.0 / scale)
        sp = SpanPolynomials(unit, planar)
        a, b = unit.domain
        floor = SPEED_REL_TOL * max(unit.extent, 1e-300) / (b - a)
        for j in range(sp.n):
            slow = real_roots(sp.slow[:, j], float(sp.slow_size[j]))
            slow = slow[np.abs(slow) < 1.0 - 1e-9]  # a minimum at a span end is probed there
            probe = np.r_[slow, nodes, g, -1.0, 1.0]
            gauss = slice(slow.size + NODES_PER_SPAN, slow.size + NODES_PER_SPAN + g.size)
            vals = sp.values(j, probe)
            bad = ~(vals["speed"] / sp.half[j] > floor)
            drop_start = j == 0 and bool(bad[-2])  # the parametrisation stops at the curve's start
            drop_end = j == sp.n - 1 and bool(bad[-1])  # ... or at its end
            bad[-2] &= not drop_start
            bad[-1] &= not drop_end
            if bad.any():
                u_bad = _orig_u(chain[ci], flips[ci], float(sp.u(j, probe[np.nonzero(bad)[0][:1]])[0]))
                raise CurveError(f"curve {ci} is singular (zero speed) near u = {u_bad:g}; "
                                 "its curvature is undefined there")
            for t_end in ([-1.0] if drop_start else []) + ([1.0] if drop_end else []):
                singular.append((ci, float(sp.u(j, np.array([t_end]))[0])))
            k_gauss.append(np.abs(vals["k"][gauss]) / scale)
            w_gauss.append(gw * vals["speed"][gauss] * scale)
            r_dk = real_roots(sp.dk[:, j], float(sp.dk_size[j]))
            if planar:  # the zeros of the curvature, and a value between each two for its sign
                r_zero = real_roots(sp.zero[:, j], float(sp.zero_size[j]))
                inflection_roots += [(ci, float(u)) for u in sp.u(j, r_zero)]
                cuts = np.r_[-1.0, r_zero, 1.0]
                r_zero = np.r_[r_zero, 0.5 * (cuts[:-1] + cuts[1:])]
            else:
                r_zero = np.empty(0)
            inner = np.unique(np.r_[nodes, r_dk, r_zero])
            t = np.r_[[] if drop_start else [-1.0], inner[(inner > -1.0) & (inner < 1.0)], [] if drop_end else [1.0]]
            ends = sp.values(j, t)
            if not np.all(np.isfinite(ends["k"])):
                raise CurveError(f"curve {ci} has zero speed at a point; its curvature is undefined there")
            seq.add(ci, sp.u(j, t), ends["k"] / scale, ends["tangent"][[0, -1]])
        if not planar:
            seq.add_torsion(sp, nodes)
    return seq, inflection_roots, singular, k_gauss, w_gauss


def _orig_u(c: BSplineCurve, flipped: bool, u: float) -> float:
    if not flipped:
        return float(u)
    a, b = c.domain
    return float(a + b - u)


def _sources(source: Any, n: int) -> list:
    if source is None:
        return [None] * n
    if isinstance(source, BSplineCurve):
        if n != 1:
            raise CurveError(f"a chain of {n} curves takes a list of {n} sources (or None), not one curve")
        return [source]
    try:
        out = list(source)
    except TypeError:
        raise CurveError(f"source must be a BSplineCurve or a list of them, got {type(source).__name__}") from None
    if len(out) != n:
        raise CurveError(f"{len(out)} sources for {n} curves: give one (or None) per curve")
    for i, s in enumerate(out):
        if s is not None and not isinstance(s, BSplineCurve):
            raise CurveError(f"source {i} is a {type(s).__name__}, not a BSplineCurve")
    return out


class _Sequence:
    """The ordered curvature values along the chain (both sides of every knot)."""

    def __init__(self) -> None:
        self._curve: list = []
        self._span: list = []
        self._u: list = []
        self._k: list = []
        self._end: list = []
        self._torsion: list = []
        self._tangents: list = []

    def add(self, ci: int, u: np.ndarray, k: np.ndarray, tangents: np.ndarray) -> None:
        """The values of one span (``u`` increasing, both ends included) and its end tangents."""
        m = u.size
        self._curve.append(np.full(m, ci))
        self._span.append(np.full(m, len(self._span)))
        self._tangents.append(tangents)
        self._u.append(u)
        self._k.append(k)
        end = np.zeros(m, dtype=int)
        end[0], end[-1] = -1, 1
        self._end.append(end)

    def add_torsion(self, sp: SpanPolynomials, nodes: np.ndarray) -> None:
        """Sign samples of the torsion: between its roots on every span (each span scaled by its size)."""
        for j in range(sp.n):
            size = max(float(sp.zero_size[j]), 1e-300)
            r = real_roots(sp.zero[:, j], size)
            cuts = np.r_[-1.0, r, 1.0]
            t = np.unique(np.r_[nodes, 0.5 * (cuts[:-1] + cuts[1:])])
            self._torsion.append(np.vander(t, sp.zero.shape[0], increasing=True) @ sp.zero[:, j] / size)

    def finish(self) -> np.ndarray:
        """Join the spans' values; return the curvature sequence."""
        self.curve = np.concatenate(self._curve)
        self.span = np.concatenate(self._span)
        self.u = np.concatenate(self._u)
        self.end = np.concatenate(self._end)
        self.k = np.concatenate(self._k)
        return self.k

    def torsion_array(self) -> np.ndarray:
        return np.concatenate(self._torsion) if self._torsion else np.empty(0)

    def knot_jumps(self, chain: list[BSplineCurve], flips: list[bool]) -> list[KnotJump]:
        out = []
        right = np.nonzero(self.end == 1)[0]
        for s, i in enumerate(right[:-1]):
            i2 = i + 1
            if self.curve[i2] != self.curve[i]:
                continue  # a join between curves, not a knot
            ci = int(self.curve[i])
            ta, tb = self._tangents[s][1], self._tangents[s + 1][0]
            angle = _angle(ta, tb)
            kl, kr = float(self.k[i]), float(self.k[i2])
            if flips[ci]:
                kl, kr = kr, kl
            big = max(abs(kl), abs(kr))
            jump = abs(kr - kl)
            out.append(KnotJump(ci, _orig_u(chain[ci], flips[ci], float(self.u[i])), kl, kr, jump,
                                jump / big if big > 0 else 0.0, angle))
        out.sort(key=lambda j: (j.curve, j.u))
        return out


def _inflection_place(seq: _Sequence, i: int, j: int, roots: list[tuple[int, float]]) -> tuple[int, float]:
    """Where the curvature changes sign between sequence entries ``i`` and ``j``."""
    ci, cj = int(seq.curve[i]), int(seq.curve[j])
    if ci == cj and j > i:
        lo, hi = float(seq.u[i]), float(seq.u[j])
        inside = [u for c, u in roots if c == ci and lo <= u <= hi]
        if inside:
            return ci, inside[len(inside) // 2]
        return ci, 0.5 * (lo + hi) if seq.span[i] == seq.span[j] else float(seq.u[i])
    return ci, float(seq.u[i])  # at a join: the end of the first curve


def _joins(oriented: list[BSplineCurve], planar: bool, frame: np.ndarray | None, closed: bool,
           singular: list[tuple[int, float]]) -> list[JoinGap]:
    """The gaps at every join (and the seam), in the chain's direction.

    At an end where the parametrisation stops (``singular``) the tangent is the
    limit direction, :math:`\\mp r''` (at the end / the start), and the curvature
    is unbounded: the G2 numbers are infinite there.
    """
    pairs = [(i, i + 1) for i in range(len(oriented) - 1)]
    if closed:
        pairs.append((len(oriented) - 1, 0))
    stops = set(singular)
    out = []
    for i, j in pairs:
        a, b = oriented[i], oriented[j]
        ua, ub = a.domain[1], b.domain[0]
        pa, pb = np.asarray(a(ua), dtype=float), np.asarray(b(ub), dtype=float)
        stop_a, stop_b = (i, ua) in stops, (j, ub) in stops
        ta = -np.asarray(a(ua, 2), dtype=float) if stop_a else np.asarray(a(ua, 1), dtype=float)
        tb = np.asarray(b(ub, 2), dtype=float) if stop_b else np.asarray(b(ub, 1), dtype=float)
        angle = _angle(ta, tb)
        if stop_a or stop_b:
            sa = math.inf if stop_a else _signed(curvature_vector(a, [ua])[0], ta, planar, frame)
            sb = math.inf if stop_b else _signed(curvature_vector(b, [ub])[0], tb, planar, frame)
            out.append(JoinGap(i, j, pa.tolist(), float(np.linalg.norm(pa - pb)), angle, sa, sb, math.inf, math.inf))
            continue
        ka, kb = curvature_vector(a, [ua])[0], curvature_vector(b, [ub])[0]
        sa, sb = _signed(ka, ta, planar, frame), _signed(kb, tb, planar, frame)
        diff = float(np.linalg.norm(ka - kb))
        big = max(float(np.linalg.norm(ka)), float(np.linalg.norm(kb)))
        out.append(JoinGap(i, j, pa.tolist(), float(np.linalg.norm(pa - pb)), angle, sa, sb, diff,
                           diff / big if big > 0 else 0.0))
    return out


def _angle(ta: np.ndarray, tb: np.ndarray) -> float:
    """Angle between two tangent vectors, in degrees."""
    cr = np.linalg.norm(np.cross(ta, tb)) if ta.size == 3 else abs(ta[0] * tb[1] - ta[1] * tb[0])
    return math.degrees(math.atan2(float(cr), float(ta @ tb)))


def _signed(kN: np.ndarray, tangent: np.ndarray, planar: bool, frame: np.ndarray | None) -> float:
    """The curvature from its vector: signed (seen from the plane's normal) for plane chains."""
    mag = float(np.linalg.norm(kN))
    if not planar or mag == 0.0:
        return mag
    if tangent.size == 2:
        cr = tangent[0] * kN[1] - tangent[1] * kN[0]
    else:
        cr = float(np.cross(tangent, kN) @ frame[2])
    return mag if cr >= 0 else -mag


def _comb_scale(chain: list[BSplineCurve], kq: float) -> float:
    """:func:`robust_comb_scale` (the scale of the workbench's comb object); where it cannot sample a
    curve (zero speed at an end), :func:`~sketchwb_core.curvature.auto_scale`'s rule,
    ``AUTO_TOOTH_FRACTION * extent / kq``, on the report's own percentile ``kq``."""
    try:
        return float(robust_comb_scale(chain))
    except CurveError:
        D = extent(chain)
        return AUTO_TOOTH_FRACTION * D / kq if kq > 1e-9 / max(D, 1e-300) and D > 0 else 1.0


def _weighted_percentile(values: np.ndarray, weights: np.ndarray, q: float) -> float:
    order = np.argsort(values)
    cw = np.cumsum(weights[order])
    if cw[-1] <= 0:
        return float(values.max())
    i = min(int(np.searchsorted(cw, q / 100.0 * cw[-1])), values.size - 1)
    return float(values[order][i])


def _deviation(i: int, curve: BSplineCurve, source: BSplineCurve) -> Deviation:
    d = certified_deviation(curve, source)
    h = d.hausdorff
    return Deviation(i, float(h.value), float(h.lower), float(d.parametric.value), float(h.at), str(h.side))


def robust_comb_scale(curves: BSplineCurve | Sequence[BSplineCurve], samples: int = 1025,
                      fraction: float = AUTO_TOOTH_FRACTION, percentile: float = ROBUST_PERCENTILE,
                      spread: float = ROBUST_SPREAD) -> float:
    r"""A comb scale from robust statistics of the curvature: corners and spikes do not shrink the teeth.

    The curvature :math:`\kappa` is sampled at ``samples`` points per curve
    equally spaced in arc length (:func:`~sketchwb_core.curvature.comb`), every
    sample weighted by its share of the length; samples with no curvature (the
    straight parts, :math:`\kappa D \le 10^{-9}`) are left out, so that a
    polygon with rounded corners is scaled to its corners.  With
    :math:`\kappa_{50}` and :math:`\kappa_q` the weighted median and
    ``percentile`` of the rest and :math:`D` the diagonal of the curves'
    bounding box,

    .. math::

        \kappa_{ref} = \min(\kappa_q,\ c\,\kappa_{50}), \qquad s = f\,D / \kappa_{ref},

    with :math:`c` = ``spread`` and :math:`f` = ``fraction``.  A tooth at
    :math:`\kappa_{ref}` is :math:`fD` long, and the median tooth is between
    :math:`fD/c` and :math:`fD` (4 % and 20 % of the size by default), however
    tight the corners: a percentile alone (as
    :func:`~sketchwb_core.curvature.auto_scale`) is taken over by tight bends
    once they make more than :math:`100 - q` % of the length (the rounded
    corners of a sketched polygon), and the teeth of the rest shrink to
    nothing.  The median is the robust centre (half the length may be
    spikes); the cap :math:`c\,\kappa_{50}` is a fence like Tukey's, on the
    ratio scale.  The teeth in the tight bends are then longer than
    :math:`fD`.  A circle of radius :math:`r` gets the teeth of
    :func:`~sketchwb_core.curvature.auto_scale`: :math:`fD = 0.2 \cdot 2\sqrt2\,r`.

    Parameters
    ----------
    curves : BSplineCurve or sequence of BSplineCurve
        The selection the comb is drawn on (2-D or 3-D).
    samples : int
        Curvature samples per curve, 2 .. :data:`~sketchwb_core.curvature.MAX_TEETH`.
    fraction : float
        :math:`f` > 0.
    percentile : float
        :math:`q`, in (0, 100].
    spread : float
        :math:`c` >= 1.

    Returns
    -------
    float
        The scale :math:`s` (tooth length per unit curvature) for
        :func:`~sketchwb_core.curvature.comb`; 1 for straight curves.

    Raises
    ------
    CurveError
        For an empty selection, something that is not a curve, a curve of
        zero length or with zero speed, or bad ``fraction``, ``percentile``,
        ``spread``.

    Notes
    -----
    The comb is the thesis's fairness check by eye (ch. 5) made repeatable.

    Examples
    --------
    Two arcs of radius 10 (curvature 0.1) of length 2 and one of radius 1 of
    length 1, a fifth of the total: the 90th percentile is 1, the median 0.1,
    so :math:`\kappa_{ref} = 5 \cdot 0.1` and the median tooth is 4 % of :math:`D`.

    >>> import math
    >>> def arc(r, x, angle):
    ...     w = math.cos(angle / 2)
    ...     P = [[x + r, 0], [x + r, r * math.tan(angle / 2)], [x + r * math.cos(angle), r * math.sin(angle)]]
    ...     return BSplineCurve(2, [0, 0, 0, 1, 1, 1], P, [1, w, 1])
    >>> arcs = [arc(10, 0, 0.2), arc(1, 5, 1.0), arc(10, 20, 0.2)]
    >>> from sketchwb_core.curvature import extent
    >>> round(robust_comb_scale(arcs) * 0.1 / extent(arcs), 3)
    0.04
    """
    from .checks import whole_number
    from .curvature import MAX_TEETH, comb

    chain = [curves] if isinstance(curves, BSplineCurve) else list(curves) if isinstance(curves, (list, tuple)) else None
    if not chain:
        raise CurveError("robust_comb_scale takes a BSplineCurve or a non-empty list of them")
    for i, c in enumerate(chain):
        if not isinstance(c, BSplineCurve):
            raise CurveError(f"robust_comb_scale: item {i} is a {type(c).__name__}, not a BSplineCurve")
    samples = whole_number(samples, "the number of samples", 2, MAX_TEETH)
    fraction = real_number(fraction, "robust_comb_scale: fraction", 0.0)
    percentile = real_number(percentile, "robust_comb_scale: percentile", 0.0, 100.0)
    spread = real_number(spread, "robust_comb_scale: spread", 1.0)
    if not (fraction > 0 and 0 < percentile <= 100):
        raise CurveError(f"robust_comb_scale: fraction must be > 0 and percentile in (0, 100], "
                         f"got {fraction!r}, {percentile!r}")
    k, w = [], []
    for c in chain:
        cb = comb(c, samples, 1.0)
        k.append(cb.curvature)
        w.append(np.full(samples, cb.arc_length[-1] / samples))
    k, w = np.concatenate(k), np.concatenate(w)
    D = extent(chain)
    curved = k * D > 1e-9
    if D <= 0 or not curved.any():
        return 1.0
    k, w = k[curved], w[curved]
    kq = _weighted_percentile(k, w, percentile)
    k50 = _weighted_percentile(k, w, 50.0)
    return float(fraction * D / min(kq, spread * k50))
