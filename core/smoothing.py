"""Smoothing of any curve: at a level, to a tolerance, and the preliminary tremor filter.

:func:`smooth` takes any B-spline curve: one that is already cubic on uniform
knots with ``2**n + 3`` poles goes straight into the filter bank; any other is
first fitted onto such a curve by :func:`~sketchwb_core.multires.to_uniform_level`
(an L2 projection that keeps the end points and end tangents exactly), and the
deviation of that refit is reported with the result.

Levels
------
``n`` is the *finest* level of the (refitted) curve.  A real level ``L`` in
``[0, n]`` gives :math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` on the knots of
level :math:`\\lceil L \\rceil` (thesis 4.5).  Since ``n`` depends on the
curve, a *negative* level counts down from it: ``-1.5`` is ``n - 1.5``
(:func:`resolve_level`, clipped at 0).  :func:`smooth_to_tolerance` finds the
fewest poles, and on them the smoothest level, whose curve stays within a
two-sided distance of the input (:func:`default_tolerance`: a default one from
the curve's size).  The end conditions are those of thesis 4.7 (C0, C1, C2)
or the geometric G1, G2, optionally matched to neighbour curves
(:mod:`sketchwb_core.end_conditions`).

No more poles than the source (by default)
------------------------------------------
The refit of a non-uniform curve lies on a level fine enough to follow it,
which usually has more poles than the curve itself (a 56-pole edge refits onto
131).  Smoothing is meant to simplify, so by default the levels are capped:
the finest level used is the largest ``j`` with ``2**j + 3`` no more than the
source's poles (:func:`pole_cap`; a curve already on a uniform level keeps its
own finest level; a source of fewer than 4 poles can only go to level 0, the
single cubic).  A negative level counts down from that capped level; a finer
level is refused, naming the cap.  ``allow_more_poles=True`` (``sketchwb smooth
--allow-more-poles``) lifts the cap: every level of the refit is available.

Curves that smoothing cannot improve are returned as they are (the input
object itself, deviation 0):

* a single point (all poles equal, :meth:`~sketchwb_core.bspline.BSplineCurve.is_point`),
  at any level;
* a polynomial Bezier curve of degree 3 or less (one span): every level of it
  is the same curve (a line, a parabola arc, a single cubic); its only level
  is 0, and a finer one is refused;
* in :func:`smooth_to_tolerance`, an exact conic (a rational curve on a
  single ellipse or circle, :func:`is_exact_conic`): it lies within any
  tolerance of itself, and any cubic refit would make it inexact; its
  ``level`` is ``"exact"``.

Magnitudes
----------
The curve is divided by a power of two (:func:`~sketchwb_core.bspline.magnitude_scale`)
before anything is squared and the result multiplied back, so poles at
``1e300`` smooth as they do at 1 (exactly scaled), and tolerances are compared
in the same units; a result that is still not finite is a
:class:`~sketchwb_core.bspline.CurveError`.

Tremor filter
-------------
The tremor filter (thesis 4.5) smooths a fitted stroke at a fractional level.
Its default strength follows a discrepancy principle: the fit at ``m`` poles
through ``N`` samples still carries noise of RMS about
:math:`\\hat\\sigma \\sqrt{m / N}`, where :math:`\\hat\\sigma^2 = \\mathrm{RSS}/(N - m)`
is the residual variance of the fit; the filter takes the finest real level
whose L2 distance from the fit equals that amount (never more than
:data:`MAX_DEFAULT_STRENGTH` levels below the fit).  The distance is exact: the
details of different levels are L2-orthogonal, so
:math:`\\lVert f^n - f^{j+t}\\rVert^2 = \\sum_{i > j} e_i + (1 - t)^2 e_j` with
:math:`e_i = \\lVert f^{i+1} - f^i\\rVert^2`.

References
----------
L. Chieppa, thesis (2009), 4.5 (levels, fractional levels, tremor filter) and
4.7 (end constraints).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError, magnitude_scale, require_finite, scale_back
from .checks import real_number
from .distance_certified import hausdorff_bound
from .fitting import StrokeFit
from .multires import (
    CONTINUITY_ORDER,
    Multiresolution,
    RefitDecomposition,
    check_uniform_level,
    parse_continuity,
    to_uniform_level,
)

__all__ = [
    "SmoothResult",
    "smooth",
    "smooth_to_tolerance",
    "resolve_level",
    "to_uniform_level",
    "tremor_filter",
    "default_tremor_strength",
    "level_energies",
    "pole_cap",
    "is_exact_conic",
    "default_tolerance",
    "DEFAULT_REL_TOL",
    "MAX_DEFAULT_STRENGTH",
    "SEARCH_BISECTIONS",
    "smoothest_fraction",
    "CONIC_REL_TOL",
]

#: The default tremor filter never goes more than this many levels below the fit.
MAX_DEFAULT_STRENGTH = 1.5
#: Relative accuracy of the certified deviation reported with every smoothing.
DEVIATION_RTOL = 1e-3
#: Bisection steps on the fractional part in :func:`smooth_to_tolerance`
#: (the level is found to ``2**-6`` of a level).
SEARCH_BISECTIONS = 6
#: :func:`default_tolerance`: this fraction of the curve's bounding diagonal.
DEFAULT_REL_TOL = 1e-3
#: :func:`is_exact_conic`: samples within this fraction of the curve's size of
#: one ellipse (and poles within it of one plane).
CONIC_REL_TOL = 1e-9


@dataclass(frozen=True)
class SmoothResult:
    """Result of :func:`smooth` and :func:`smooth_to_tolerance`.

    Attributes
    ----------
    curve : BSplineCurve
        The smoothed curve, a uniform cubic on the input's domain; or the
        input itself when smoothing cannot improve it (module doc).
    level : float or str
        The real level taken (negative levels resolved, see
        :func:`resolve_level`); ``"exact"`` for an exact conic returned as it
        is by :func:`smooth_to_tolerance`.
    continuity : str
        The end conditions kept (``"none"``, ``"C0"``, ``"C1"``, ``"C2"``,
        ``"G1"``, ``"G2"``).
    finest_level : int
        The finest level usable: that of the input (of its refit), capped by
        :func:`pole_cap` unless more poles were allowed.
    refit_deviation : float
        Parametric deviation of the refit onto a uniform level (0 when none was needed).
    deviation : float
        Two-sided geometric (Hausdorff) distance between ``curve`` and the input,
        certified from above and within :data:`DEVIATION_RTOL` of the true value
        (:func:`~sketchwb_core.distance_certified.hausdorff_bound`).
    """

    curve: BSplineCurve
    level: float | str
    continuity: str
    finest_level: int
    refit_deviation: float
    deviation: float

    def scaled(self, factor: float) -> "SmoothResult":
        """The same result for the curve multiplied by ``factor`` (> 0)."""
        c = self.curve
        poles = scale_back(c.poles, factor, "the smoothed curve")
        return SmoothResult(
            curve=BSplineCurve.construct_fast(c.degree, c.knots, poles, c.weights),
            level=self.level,
            continuity=self.continuity,
            finest_level=self.finest_level,
            refit_deviation=self.refit_deviation * factor,
            deviation=self.deviation * factor,
        )

    def summary(self, source: BSplineCurve) -> dict:
        return {
            "poles_in": source.n_poles,
            "poles_out": self.curve.n_poles,
            "level": self.level,
            "finest_level": self.finest_level,
            "continuity": self.continuity,
            "refit_deviation": self.refit_deviation,
            "max_deviation": self.deviation,
        }


def resolve_level(level: float, finest: int) -> float:
    """The real level meant by ``level`` for a curve whose finest level is ``finest``.

    Parameters
    ----------
    level : float
        ``level >= 0`` is absolute and must not exceed ``finest``; ``level < 0``
        counts down from ``finest`` (clipped at 0).
    finest : int
        The curve's finest level ``n``.

    Returns
    -------
    float
        A level in ``[0, finest]``.

    Raises
    ------
    CurveError
        For what is not a finite number, and for a level finer than ``finest``.

    Notes
    -----
    The thesis's levels (4.5) run from 0 (one cubic Bezier) to the curve's
    finest level ``n``; which ``n`` a CAD edge has depends on its knots, so
    counting down from it is how "a little smoother" is said for any curve.

    Examples
    --------
    >>> resolve_level(-1.5, 6), resolve_level(2, 6), resolve_level(-10, 6)
    (4.5, 2.0, 0.0)
    """
    L = real_number(level, "level")
    if L < 0:
        return max(0.0, finest + L)
    if L > finest:
        raise CurveError(
            f"level must be a finite number in [0, {finest}] or negative (counted down from the finest level), "
            f"got {level!r}: it is finer than the curve's finest level {finest}"
        )
    return L


def pole_cap(curve: BSplineCurve) -> int | None:
    """The finest level a smoothing of ``curve`` takes without adding poles.

    ``None`` for a curve already on a uniform level (a cubic with ``2**n + 3``
    poles on uniform knots: every level of it has fewer poles); otherwise the
    largest ``j`` with ``2**j + 3 <= curve.n_poles``, and 0 (the single cubic,
    4 poles) for a curve of fewer than 4 poles.

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> w = 0.5 ** 0.5
    >>> pole_cap(BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, w, 1]))
    0
    >>> pole_cap(BSplineCurve(1, [0, 0] + [k / 55 for k in range(1, 55)] + [1, 1], [[k, k % 3] for k in range(56)]))
    5
    """
    if curve.degree == 3 and not curve.is_rational:
        try:
            check_uniform_level(curve)
            return None
        except CurveError:
            pass
    n = curve.n_poles
    return max(0, (n - 3).bit_length() - 1) if n >= 4 else 0


def _as_is(curve: BSplineCurve, cont: str) -> SmoothResult:
    return SmoothResult(curve=curve, level=0.0, continuity=cont, finest_level=0, refit_deviation=0.0, deviation=0.0)


def _single_bezier(curve: BSplineCurve) -> bool:
    """A polynomial Bezier curve of degree <= 3: every level is the curve itself."""
    return np.unique(curve.knots).size == 2 and curve.degree <= 3 and not curve.is_rational


def _bezier_level(level: float) -> None:
    """A single Bezier's only level is 0: a finer one is refused, naming the way to get it."""
    L = real_number(level, "level")
    if L > 0:
        raise CurveError(
            f"level {level!r} is finer than the curve's finest level 0: a single Bezier curve of degree 3 "
            f"or less is the same curve at every level; pass allow_more_poles=True (sketchwb smooth "
            f"--allow-more-poles) to write it on a finer level"
        )


def _usable_finest(dec: RefitDecomposition, source: BSplineCurve, allow_more_poles: bool) -> int:
    cap = None if allow_more_poles else pole_cap(source)
    return dec.multires.finest if cap is None else min(cap, dec.multires.finest)


def _resolve(level: float, finest: int, dec: RefitDecomposition, source: BSplineCurve) -> float:
    """:func:`resolve_level` against the usable ``finest``, naming the cap when it is one."""
    L = real_number(level, "level")
    if L > finest and finest < dec.multires.finest:
        raise CurveError(
            f"level {level!r} is finer than the curve's finest level {finest} without more poles "
            f"(2**{finest} + 3 = {fb.n_poles_of_level(finest)} poles; the curve has {source.n_poles}); "
            f"pass allow_more_poles=True (sketchwb smooth --allow-more-poles) for levels up to "
            f"{dec.multires.finest}"
        )
    return resolve_level(L, finest)


def _result(dec: RefitDecomposition, source: BSplineCurve, L: float, cont: str, finest: int,
            mr: Multiresolution | None = None, deviation: float | None = None) -> SmoothResult:
    mr = dec.multires if mr is None else mr
    out = mr.curve(L, cont)
    return SmoothResult(
        curve=BSplineCurve.construct_fast(3, out.knots, require_finite(out.poles, "the smoothed curve")),
        level=float(L),
        continuity=cont,
        finest_level=int(finest),
        refit_deviation=dec.refit_deviation,
        deviation=hausdorff_bound(out, source, DEVIATION_RTOL).value if deviation is None else float(deviation),
    )


def _check_source(curve: BSplineCurve) -> None:
    if not isinstance(curve, BSplineCurve):
        raise CurveError(f"smoothing takes a BSplineCurve, got {type(curve).__name__}")


def _check_match(match, cont: str) -> tuple:
    """``(start, end)`` targets, None for none; a match needs end conditions."""
    from .end_conditions import EndTarget

    if match is None:
        return (None, None)
    try:
        m = tuple(match)
    except TypeError:
        raise CurveError(f"match is (start target or None, end target or None), got {match!r}") from None
    if len(m) != 2 or not all(t is None or isinstance(t, EndTarget) for t in m):
        raise CurveError(f"match is (start target or None, end target or None), got {match!r}")
    if any(t is not None for t in m) and cont == "none":
        raise CurveError("matching an end to a neighbour needs end conditions: use continuity C0, C1, C2, G1 or G2")
    return m


def _decompose(unit: BSplineCurve, scale: float, match: tuple) -> tuple[RefitDecomposition, Multiresolution]:
    """The refit's decomposition and its levels with the match targets (on ``unit``'s scale)."""
    dec = Multiresolution.of_curve(unit)
    mr = dec.multires
    if any(t is not None for t in match):
        mr = mr.matched(*(None if t is None else t.scaled(1.0 / scale) for t in match))
    return dec, mr


def smooth(
    curve: BSplineCurve,
    level: float,
    continuity: str = "none",
    allow_more_poles: bool = False,
    match: tuple | None = None,
) -> SmoothResult:
    """Smooth ``curve`` at the real ``level`` with the given end continuity.

    Parameters
    ----------
    curve : BSplineCurve
        Any curve, any magnitude; non-uniform or non-cubic ones are refitted
        first (:func:`~sketchwb_core.multires.to_uniform_level`).
    level : float
        Real level ``L`` in ``[0, n]`` (``n`` the finest usable level, see
        ``allow_more_poles``); the result lies on the knots of level
        ``ceil(L)``.  A negative level counts down from ``n``
        (:func:`resolve_level`).
    continuity : {"none", "C0", "C1", "C2", "G1", "G2"}
        What the result keeps of the input at both ends (thesis 4.7): nothing,
        the end points, also the end first derivatives, also the second ones;
        or the end points and tangent directions (G1), also the curvature
        vectors (G2), the tangent lengths free
        (:mod:`sketchwb_core.end_conditions`).
    allow_more_poles : bool
        False (default): ``n`` is capped so the result has no more poles than
        ``curve`` (:func:`pole_cap`); True: every level of the refit.
    match : (EndTarget or None, EndTarget or None), optional
        Targets for the start and the end taken from neighbour curves
        (:func:`~sketchwb_core.end_conditions.match_end`, in ``curve``'s
        units): that end takes the neighbour's point, tangent direction and
        (G2, C2) curvature instead of the curve's own.

    Returns
    -------
    SmoothResult
        The curve, the level taken, the refit's deviation and the Hausdorff
        distance of the result from the input.  A point or a polynomial Bezier
        of degree <= 3 comes back as it is (module doc), unless an end is matched.

    Raises
    ------
    CurveError
        For a level that is not a number or finer than ``n`` (naming the cap
        and ``allow_more_poles`` when the cap is what refuses it), an unknown
        continuity, a continuity the level has too few poles for (C2 and G2
        need level 2), a match without end conditions, and a result that is
        not finite.

    Notes
    -----
    .. math::

        f^{j+t} = (1 - t)\\, P^{j+1} c^j + t\\, c^{j+1}, \\qquad L = j + t,

    with :math:`c^j` the L2-best level-:math:`j` poles meeting the end
    conditions (:class:`~sketchwb_core.multires.Multiresolution`); with G2 the
    blend is projected onto the G2 curves of its knots.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (fractional levels) and 4.7 (constraints).

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve, uniform_knots
    >>> x = np.linspace(0.0, 6.0, 35)
    >>> wavy = BSplineCurve(3, uniform_knots(32), np.c_[x, np.sin(x) + 0.05 * np.cos(40 * x)])
    >>> res = smooth(wavy, -1.5, "C1")     # 1.5 levels below the finest, 5
    >>> res.level, res.curve.n_poles, res.refit_deviation
    (3.5, 19, 0.0)
    >>> bool(np.allclose(res.curve(0.0), wavy(0.0)) and res.deviation < 0.1)
    True
    """
    _check_source(curve)
    cont = parse_continuity(continuity)
    real_number(level, "level")
    m = _check_match(match, cont)
    if not allow_more_poles and m == (None, None):
        if curve.is_point():
            return _as_is(curve, cont)
        if _single_bezier(curve):
            _bezier_level(level)
            return _as_is(curve, cont)
    scale = magnitude_scale(curve.poles)
    unit = curve.scaled(1.0 / scale)
    dec, mr = _decompose(unit, scale, m)
    finest = _usable_finest(dec, curve, allow_more_poles)
    return _result(dec, unit, _resolve(level, finest, dec, curve), cont, finest, mr).scaled(scale)


def _lowest_level(continuity: str) -> int:
    """Coarsest level on which the end conditions fit (C2 and G2 fix 3 poles an end: level 2)."""
    return 2 if CONTINUITY_ORDER[continuity] >= 2 else 0


def default_tolerance(curve: BSplineCurve) -> float:
    """The tolerance a smoothing takes when none is given.

    Parameters
    ----------
    curve : BSplineCurve
        The curve to smooth.

    Returns
    -------
    float
        :data:`DEFAULT_REL_TOL` of the curve's size, rounded down to one
        significant digit.

    Raises
    ------
    CurveError
        For what is not a curve, and for a single point (no size).

    Notes
    -----
    The size is the diagonal of the bounding box of dense samples of the curve
    (not of its poles, which can lie far off it).  A thousandth of it is about
    a pixel when the curve fills the view: a change the eye does not take for
    a change of shape, yet hundreds of times the rounding of a CAD edge, so
    the smoothing (thesis 4.5) has room to take far fewer poles.

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> default_tolerance(BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [300, 400]]))
    0.5
    """
    _check_source(curve)
    spans = np.unique(curve.knots).size - 1
    X = curve(np.linspace(*curve.domain, 16 * max(spans, 1) + 33))
    size = float(np.linalg.norm(np.ptp(X, axis=0)))
    if not np.isfinite(size) or size == 0.0:
        raise CurveError("a single point has no size to take a default tolerance from: give the tolerance")
    t = DEFAULT_REL_TOL * size
    e = math.floor(math.log10(t))
    return float(math.floor(t / 10.0**e) * 10.0**e)


def smooth_to_tolerance(
    curve: BSplineCurve,
    tol: float,
    continuity: str = "C1",
    level: float | None = None,
    allow_more_poles: bool = False,
    match: tuple | None = None,
) -> SmoothResult:
    """The fewest poles, and on them the smoothest level, within ``tol`` of ``curve``.

    Parameters
    ----------
    curve : BSplineCurve
        Any curve, any magnitude (refitted first, as in :func:`smooth`).
    tol : float
        The largest two-sided (Hausdorff) distance, > 0, between the result
        and the curve (in the curve's units).
    continuity : {"C0", "C1", "C2", "G1", "G2"}
        What the ends keep (thesis 4.7, :mod:`sketchwb_core.end_conditions`);
        the end points are always kept.
    level : float, optional
        Take this level (see :func:`resolve_level`) instead of searching; the
        caller checks the deviation.
    allow_more_poles : bool
        False (default): no level with more poles than ``curve``
        (:func:`pole_cap`), and an exact conic is returned as it is; True:
        every level of the refit, conics refitted too.
    match : (EndTarget or None, EndTarget or None), optional
        Neighbour targets for the ends, as in :func:`smooth`.

    Returns
    -------
    SmoothResult
        As :func:`smooth`; ``deviation`` is the certified Hausdorff distance
        from ``curve``, at most ``tol``.  An exact conic
        (:func:`is_exact_conic`) comes back as it is with ``level == "exact"``
        and deviation 0 (unless ``allow_more_poles`` or a match); so do a
        point and a polynomial Bezier of degree <= 3 (level 0).

    Raises
    ------
    CurveError
        For a tolerance that is not a number > 0, continuity ``"none"``, when
        even the refit (the finest level) is farther than ``tol``, and when
        the finest level without more poles is (the message says so).

    Notes
    -----
    With :math:`d(L)` the two-sided distance of the level-``L`` curve from
    ``curve``, certified from above
    (:func:`~sketchwb_core.distance_certified.hausdorff_bound`), the integer
    levels are walked *up* from the coarsest the end conditions fit on to the
    first ``j`` with :math:`d(j) \\le tol`: every coarser level, each with
    fewer poles, is farther than ``tol`` (as far as the certified bound, within
    :data:`DEVIATION_RTOL` of the true distance, tells).  On the
    :math:`2^j + 3` poles of level ``j`` the smoothest real level
    :math:`L \\in (j - 1, j]` within ``tol`` is found by
    :data:`SEARCH_BISECTIONS` bisection steps (:math:`d` is continuous in the
    level; the result is always one whose certified distance is within
    ``tol``).  An exact conic is within any tolerance of itself, and a cubic
    refit would only approximate it.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (fractional levels) and 4.7 (constraints).

    Examples
    --------
    A quarter circle is an exact conic: kept as it is, unless a cubic refit
    (with more poles) is asked for:

    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> w = np.sqrt(0.5)
    >>> arc = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, w, 1])
    >>> kept = smooth_to_tolerance(arc, 1e-3, "C1")
    >>> kept.curve is arc, kept.level, kept.deviation
    (True, 'exact', 0.0)
    >>> res = smooth_to_tolerance(arc, 1e-3, "C1", allow_more_poles=True)
    >>> res.finest_level, bool(res.level < res.finest_level and res.deviation <= 1e-3)
    (4, True)
    """
    _check_source(curve)
    t = real_number(tol, "tolerance")
    if t <= 0:
        raise CurveError(f"tolerance must be a finite number > 0, got {tol!r}")
    cont = parse_continuity(continuity)
    if cont == "none":
        raise CurveError("smoothing to a tolerance keeps the end points: use continuity C0, C1, C2, G1 or G2")
    if level is not None:
        real_number(level, "level")
    m = _check_match(match, cont)
    if not allow_more_poles and m == (None, None):
        if curve.is_point():
            return _as_is(curve, cont)
        if _single_bezier(curve):
            if level is not None:
                _bezier_level(level)
            return _as_is(curve, cont)
        if is_exact_conic(curve):
            return SmoothResult(curve, "exact", cont, 0, 0.0, 0.0)
    scale = magnitude_scale(curve.poles)
    unit = curve.scaled(1.0 / scale)
    return _to_tolerance(unit, curve, t, scale, cont, level, allow_more_poles, m).scaled(scale)


def _to_tolerance(
    unit: BSplineCurve,
    source: BSplineCurve,
    tol: float,
    scale: float,
    cont: str,
    level: float | None,
    allow_more_poles: bool,
    match: tuple = (None, None),
) -> SmoothResult:
    """:func:`smooth_to_tolerance` on ``unit = source / scale`` (``tol`` in the source's units)."""
    t = tol / scale
    dec, mr = _decompose(unit, scale, match)
    finest = _usable_finest(dec, source, allow_more_poles)
    if level is not None:
        return _result(dec, unit, _resolve(level, finest, dec, source), cont, finest, mr)
    if dec.refit_deviation > t:
        raise CurveError(
            f"the curve cannot be refitted onto a uniform level within the tolerance "
            f"(refit deviation {dec.refit_deviation * scale:.3g} > {tol:.3g})"
        )
    known: dict[float, float] = {}

    def dist(L: float) -> float:
        if L not in known:
            known[L] = hausdorff_bound(mr.curve(L, cont), unit, DEVIATION_RTOL).value
        return known[L]

    lowest = min(_lowest_level(cont), finest)
    found = None
    for j in range(lowest, finest + 1):
        if dist(float(j)) <= t:
            found = j
            break
    if found is None:
        top = dist(float(finest))
        if finest < mr.finest:
            raise CurveError(
                f"even level {finest}, the finest without more poles than the curve's {source.n_poles} "
                f"({fb.n_poles_of_level(finest)} poles), deviates {top * scale:.3g} > {tol:.3g}; "
                f"pass allow_more_poles=True (--allow-more-poles) to search the finer levels"
            )
        raise CurveError(f"the finest level already deviates {top * scale:.3g}, more than {tol:.3g}")
    best = float(found)
    if found > lowest:
        best = smoothest_fraction(float(found - 1), best, lambda L: dist(L) <= t)
    return _result(dec, unit, best, cont, finest, mr, dist(best))


def smoothest_fraction(lo: float, hi: float, within) -> float:
    """The smoothest real level in ``(lo, hi]`` found within a tolerance, by bisection.

    ``within(hi)`` holds and ``within(lo)`` does not; :data:`SEARCH_BISECTIONS`
    halvings of the interval keep the lowest level tried for which ``within``
    holds (the deviation is continuous in the level; where it is not
    monotone the answer can only be less smooth, never outside the tolerance).
    All levels in ``(lo, hi]`` have the poles of level ``ceil(hi)``.
    """
    best = hi
    for _ in range(SEARCH_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if within(mid):
            best = hi = mid
        else:
            lo = mid
    return best


def _plane_basis(P: np.ndarray, rel_tol: float) -> tuple[np.ndarray, np.ndarray] | None:
    """``(centre, two orthonormal rows)`` of the best plane of the 3-D points ``P``;
    None when some point leaves it by more than ``rel_tol`` of their size."""
    centre = P.mean(axis=0)
    Q = P - centre
    _, _, vt = np.linalg.svd(Q, full_matrices=True)
    size = float(np.ptp(Q, axis=0).max()) or 1.0
    if float(np.abs(Q @ vt[2]).max()) > rel_tol * size:
        return None
    return centre, vt[:2]


def is_exact_conic(curve: BSplineCurve, rel_tol: float = CONIC_REL_TOL) -> bool:
    """True when ``curve`` is rational and lies on one ellipse (a circle included).

    Parameters
    ----------
    curve : BSplineCurve
        Any curve; only rational ones can be exact conics.
    rel_tol : float
        How close (a fraction of the curve's size) its samples must be to the
        ellipse, and its poles to one plane.

    Notes
    -----
    Dense samples (16 a span), centred and scaled, determine the conic
    :math:`a x^2 + b xy + c y^2 + d x + e y + f = 0` as the smallest singular
    vector of their design matrix; the curve is on it when every sample's
    first-order distance :math:`|F| / \\lVert \\nabla F \\rVert` is below
    ``rel_tol`` of the size, and it is an ellipse when :math:`b^2 < 4ac`.
    Circles and ellipses read from CAD files are rational quadratics (one
    to four pieces); a polynomial curve is never taken for one.

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> w = 0.5 ** 0.5
    >>> is_exact_conic(BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, w, 1]))
    True
    >>> is_exact_conic(BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]]))   # a parabola arc
    False
    """
    if not isinstance(curve, BSplineCurve) or not curve.is_rational or curve.is_point():
        return False
    unit = curve.scaled(1.0 / magnitude_scale(curve.poles))
    spans = np.unique(unit.knots).size - 1
    X = unit(np.linspace(*unit.domain, 16 * spans + 33))
    if X.shape[1] == 3:  # a space curve: in the plane of its poles, if it has one
        plane = _plane_basis(np.asarray(unit.poles, dtype=float), rel_tol)
        if plane is None:
            return False
        X = (X - plane[0]) @ plane[1].T
    centre = X.mean(axis=0)
    size = float(np.linalg.norm(np.ptp(X, axis=0)))
    if size == 0.0:
        return False
    x, y = ((X - centre) / size).T
    D = np.c_[x * x, x * y, y * y, x, y, np.ones_like(x)]
    vt = np.linalg.svd(D, full_matrices=False)[2]
    a, b, c, d, e, _f = vt[-1]
    F = D @ vt[-1]
    grad = np.hypot(2 * a * x + b * y + d, b * x + 2 * c * y + e)
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = np.abs(F) / grad
    ok = bool(np.all(np.isfinite(dist)) and dist.max() <= rel_tol)
    return ok and bool(b * b < 4 * a * c)


def level_energies(mr: Multiresolution, scale: float = 1.0) -> np.ndarray:
    """``e[j] = ||f^{j+1} - f^j||^2`` (L2 on [0, 1]) for ``j = lowest .. finest-1``,
    of the curve divided by ``scale`` (a power of two keeps it exact)."""
    e = []
    for j in range(mr.lowest, mr.finest):
        Q = fb.wavelet_matrix(j + 1)
        d = Q @ (mr.details[j] / scale)
        e.append(float(np.sum(d * (fb.gram_matrix(j + 1) @ d))))
    return np.array(e)


def default_tremor_strength(fit: StrokeFit, mr: Multiresolution | None = None) -> float:
    """Default filter strength (levels below the fit) from the discrepancy principle.

    ``mr``, if given, is the decomposition of ``fit.curve``.  Squares are taken
    of the curve divided by a power of two, so any magnitude works.
    """
    scale = magnitude_scale(fit.curve.poles)
    if mr is None:
        unit = Multiresolution.from_curve(fit.curve.scaled(1.0 / scale))
        return _discrepancy_strength(fit, unit, level_energies(unit), scale)
    return _discrepancy_strength(fit, mr, level_energies(mr, scale), scale)


def _discrepancy_strength(fit: StrokeFit, mr: Multiresolution, e: np.ndarray, scale: float) -> float:
    """The strength of the module doc; ``e`` are the level energies of the fit over ``scale**2``."""
    N, m = fit.points.shape[0], fit.curve.n_poles
    if N <= m:
        return 0.0
    rss = float(np.sum((fit.residuals / scale) ** 2))
    target2 = rss / (N - m) * (m / N)
    n = mr.finest
    tail = 0.0  # ||f^n - f^{j+1}||^2
    for j in range(n - 1, mr.lowest - 1, -1):
        ej = e[j - mr.lowest]
        if tail + ej >= target2:
            t = 1.0 - math.sqrt(max(target2 - tail, 0.0) / ej) if ej > 0 else 1.0
            return float(min(MAX_DEFAULT_STRENGTH, n - (j + t)))
        tail += ej
    return float(min(MAX_DEFAULT_STRENGTH, n - mr.lowest))


def tremor_filter(
    fit: StrokeFit, strength: float | None = None, continuity: str = "C0"
) -> tuple[BSplineCurve, float]:
    """Preliminary filter of a fitted stroke: the stroke a little below its fit level.

    Parameters
    ----------
    fit : StrokeFit
        A stroke fitted by :func:`sketchwb_core.fitting.fit_stroke`, on level ``n``.
    strength : float, optional
        Levels below the fit, in ``[0, n]``; by default
        :func:`default_tremor_strength` (the discrepancy principle of the
        module doc, at most :data:`MAX_DEFAULT_STRENGTH`).
    continuity : {"none", "C0", "C1", "C2"}
        End conditions (thesis 4.7); C1 and C2 fall back to C0 below level 2.

    Returns
    -------
    (BSplineCurve, float)
        The stroke at the fractional level ``L = n - strength`` and ``L``.

    Raises
    ------
    CurveError
        For a strength that is not a finite number in ``[0, n]``.

    Notes
    -----
    The fit's poles through the pen samples still carry the hand's tremor; the
    thesis removes it before segmenting by taking the stroke at a fractional
    level just below the fit's, :math:`f^{n - s}` with the end points kept.

    References
    ----------
    L. Chieppa, thesis (2009), 4.5 (the preliminary filter at a fractional level).

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.fitting import fit_stroke
    >>> s = np.linspace(0.0, 1.0, 400)
    >>> pen = np.c_[3 * s, np.sin(2 * np.pi * s)] + np.random.default_rng(0).normal(0, 0.01, (400, 2))
    >>> fit = fit_stroke(pen)
    >>> curve, level = tremor_filter(fit)
    >>> fit.level, bool(fit.level - 1.5 <= level < fit.level), bool(np.allclose(curve(0.0), fit.curve(0.0)))
    (6, True, True)
    """
    if not isinstance(fit, StrokeFit):
        raise CurveError(f"the tremor filter takes a StrokeFit (from fit_stroke), got {type(fit).__name__}")
    n = check_uniform_level(fit.curve)
    if strength is not None:
        real_number(strength, "filter strength", 0.0, n)
    cont = parse_continuity(continuity)
    scale = magnitude_scale(fit.curve.poles)
    mr = Multiresolution.from_curve(fit.curve.scaled(1.0 / scale))
    if strength is None:
        s = _discrepancy_strength(fit, mr, level_energies(mr), scale)
    else:
        s = float(strength)
    L = mr.finest - s
    # C1/C2 need enough poles on the coarse level; fall back to C0 near level 0.
    if CONTINUITY_ORDER[cont] >= 1 and L < 2:
        cont = "C0"
    out = mr.curve(L, cont)
    return BSplineCurve.construct_fast(3, out.knots, scale_back(out.poles, scale, "the filtered stroke")), L
