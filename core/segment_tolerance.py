"""One segment of a chain smoothed to a tolerance, its joins kept C0 or C1 (thesis 4.5, 4.7, ch. 5).

:func:`smooth_segment_to_tolerance` returns the segment with the fewest poles,
and among those the smoothest (lowest real level), whose two-sided distance
from the original segment is at most the tolerance, meeting the neighbours'
join conditions (:func:`sketchwb_core.splitting.smooth_segment`; its level
``L`` has ``2**ceil(L) + 3`` poles):

1. the integer levels ``j = 0, 1, ...`` are walked up to the first one
   within the tolerance (so the level below deviates more: no smoothing of
   the segment with fewer poles is within it);
2. between ``j - 1`` and ``j`` (the same ``2**j + 3`` poles) the lowest real
   level within the tolerance is found by :data:`SEARCH_BISECTIONS`
   bisection steps.

Every deviation is the two-sided (Hausdorff) distance from the original
segment, certified from above
(:func:`sketchwb_core.distance_certified.hausdorff_bound`).

No more poles than the source (by default): only levels with
``2**j + 3`` at most the segment's poles are searched.  When none of them is
within the tolerance, the segment is kept as it is (``kept``; deviation 0) -
smoothing to a tolerance never makes a segment worse nor larger.
``allow_more_poles=True`` searches every level of the segment's refit (a
7-pole segment then may become 35 poles if that is what the tolerance takes);
if even the finest is not within the tolerance that is an error naming the
best level.

The default tolerance (:func:`default_segment_tolerance`) is
:data:`~sketchwb_core.fit_tolerance.DEFAULT_TOLERANCE_FRACTION` of the
segment's bounding diagonal, as for a fit.

References
----------
L. Chieppa, thesis (2009), 4.5, 4.7 and ch. 5 (local simplification).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError
from .checks import whole_number
from .distance_certified import hausdorff_bound
from .fit_tolerance import checked_tolerance, default_tolerance
from .multires import Multiresolution, parse_continuity
from .smoothing import SEARCH_BISECTIONS, smoothest_fraction
from .splitting import SegmentSmoothing, smooth_segment

__all__ = [
    "SegmentTolerance",
    "SegmentToleranceSearch",
    "smooth_segment_to_tolerance",
    "default_segment_tolerance",
    "segment_pole_cap",
    "SEARCH_BISECTIONS",
]

#: Samples of a segment for its default tolerance (its bounding diagonal).
_DIAGONAL_SAMPLES = 257


@dataclass(frozen=True, eq=False)
class SegmentTolerance:
    """Result of :func:`smooth_segment_to_tolerance`.

    Attributes
    ----------
    segments : tuple of BSplineCurve
        The chain with the segment replaced (unchanged when ``kept``).
    index : int
        The segment.
    level : float or None
        The real level taken; None when ``kept``.
    continuity : str
        ``"C0"`` or ``"C1"``.
    tolerance : float
        The tolerance asked for.
    deviation : float
        Certified upper bound of the Hausdorff distance of the new segment
        from the original (0 when ``kept``).
    coarser_deviation : float or None
        The same for the integer level below the one taken (more than the
        tolerance); None on level 0 or when ``kept``.
    source_poles, n_poles : int
        Poles of the original and of the new segment.
    finest_level : int
        Finest level of the segment's refit.
    cap_level : int
        Finest level searched (-1: none, the segment has fewer than 4 poles).
    kept : bool
        No level up to ``cap_level`` is within the tolerance: the segment is returned as it is.
    smoothing : SegmentSmoothing or None
        What :func:`~sketchwb_core.splitting.smooth_segment` returned at ``level``.
    """

    segments: tuple
    index: int
    level: float | None
    continuity: str
    tolerance: float
    deviation: float
    coarser_deviation: float | None
    source_poles: int
    n_poles: int
    finest_level: int
    cap_level: int
    kept: bool
    smoothing: SegmentSmoothing | None

    @property
    def segment(self) -> BSplineCurve:
        return self.segments[self.index]


def segment_pole_cap(n_poles: int) -> int:
    """Finest level with at most ``n_poles`` poles (``2**j + 3 <= n_poles``); -1 below 4.

    Examples
    --------
    >>> segment_pole_cap(7), segment_pole_cap(35), segment_pole_cap(34), segment_pole_cap(3)
    (2, 5, 4, -1)
    """
    n = int(n_poles)
    j = -1
    while j < fb.MAX_LEVEL and 2 ** (j + 1) + 3 <= n:
        j += 1
    return j


def default_segment_tolerance(segment: BSplineCurve) -> float:
    """:data:`~sketchwb_core.fit_tolerance.DEFAULT_TOLERANCE_FRACTION` of the segment's bounding diagonal."""
    return default_tolerance(segment(np.linspace(*segment.domain, _DIAGONAL_SAMPLES)))


class SegmentToleranceSearch:
    """The search of :func:`smooth_segment_to_tolerance` on one chain, refit computed once.

    The levels are evaluated on the chain with the segment replaced by its
    uniform refit (:meth:`~sketchwb_core.multires.Multiresolution.of_curve`,
    which keeps the end points and end derivatives, so the join conditions
    are the same); the level found is then computed from the original chain
    by :func:`~sketchwb_core.splitting.smooth_segment` (what a document object
    computes) and its deviation certified again.
    """

    def __init__(self, segments: Sequence[BSplineCurve], index: int):
        self.segments = list(segments)
        self.index = whole_number(index, "segment index", 0, len(self.segments) - 1)
        self.segment = self.segments[self.index].require_polynomial("segment smoothing")
        dec = Multiresolution.of_curve(self.segment)
        self.finest = int(dec.multires.finest)
        self.refit_deviation = float(dec.refit_deviation)
        fast = list(self.segments)
        fast[self.index] = dec.refit
        self._fast = fast

    def deviation(self, curve: BSplineCurve) -> float:
        """Certified two-sided distance of ``curve`` from the original segment."""
        return float(hausdorff_bound(self.segment, curve).value)

    def at(self, level: float, continuity: str) -> BSplineCurve:
        """The smoothed segment at ``level`` from the cached refit."""
        return smooth_segment(self._fast, self.index, level, continuity).segments[self.index]

    def search(self, tol: float, continuity: str = "C1", allow_more_poles: bool = False) -> SegmentTolerance:
        """:func:`smooth_segment_to_tolerance` of this chain."""
        t = checked_tolerance(tol)
        cont = parse_continuity(continuity)
        if cont not in ("C0", "C1"):
            raise CurveError(f"a segment is smoothed with C0 or C1 continuity to its neighbours, got {continuity!r}")
        n_src = self.segment.n_poles
        cap = self.finest if allow_more_poles else min(self.finest, segment_pole_cap(n_src))
        devs: list[float] = []
        found = None
        for j in range(cap + 1):
            devs.append(self.deviation(self.at(j, cont)))
            if devs[-1] <= t:
                found = j
                break
        if found is None:
            if cap < self.finest or cap < 0:
                return SegmentTolerance(tuple(self.segments), self.index, None, cont, t, 0.0, None, n_src, n_src,
                                        self.finest, cap, True, None)
            k = int(np.argmin(devs))
            raise CurveError(
                f"no level of the segment up to its finest, {self.finest} ({fb.n_poles_of_level(self.finest)} "
                f"poles), is within {t:.4g} with {cont} joins; the best is level {k} at {devs[k]:.4g}"
            )
        best = float(found)
        if found > 0:
            best = smoothest_fraction(float(found - 1), best, lambda L: self.deviation(self.at(L, cont)) <= t)
        res = smooth_segment(self.segments, self.index, best, cont)
        new = res.segments[self.index]
        return SegmentTolerance(res.segments, self.index, best, cont, t, self.deviation(new),
                                devs[-2] if found > 0 else None, n_src, new.n_poles, self.finest, cap, False, res)


def smooth_segment_to_tolerance(
    segments: Sequence[BSplineCurve],
    index: int,
    tol: float,
    continuity: str = "C1",
    allow_more_poles: bool = False,
) -> SegmentTolerance:
    """Segment ``index`` smoothed with the fewest poles within ``tol`` of it, joined C0 or C1.

    Parameters
    ----------
    segments : sequence of BSplineCurve
        Consecutive, joined, polynomial segments
        (:func:`~sketchwb_core.splitting.split_curve`).
    index : int
        The segment to smooth; the others are returned unchanged.
    tol : float
        The largest two-sided distance, > 0, of the new segment from the original.
    continuity : {"C0", "C1"}
        What is kept at the joins (:func:`~sketchwb_core.splitting.smooth_segment`).
    allow_more_poles : bool
        False (default): no level with more poles than the segment (module
        doc); True: every level of its refit.

    Returns
    -------
    SegmentTolerance
        The new chain, the level, the certified deviation and that of the
        level below.

    Raises
    ------
    CurveError
        As :func:`~sketchwb_core.splitting.smooth_segment`, for a tolerance
        that is not a number > 0, and (``allow_more_poles`` only) when even
        the finest level deviates more than ``tol``.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5, 4.7 and ch. 5.

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.fitting import fit_stroke
    >>> from sketchwb_core.splitting import split_curve
    >>> t = np.linspace(0.0, 1.0, 300)
    >>> stroke = fit_stroke(np.c_[t, np.abs(np.sin(3 * t))], level=5).curve
    >>> segs = split_curve(stroke, [0.4, 0.7])
    >>> out = smooth_segment_to_tolerance(segs, 1, 0.01, "C1")
    >>> out.n_poles <= out.source_poles, bool(out.deviation <= 0.01 < out.coarser_deviation)
    (True, True)
    """
    return SegmentToleranceSearch(segments, index).search(tol, continuity, allow_more_poles)
