"""Multiresolution curves: every level, fractional levels, end constraints.

A :class:`Multiresolution` holds the poles :math:`C^j` of every level from the
finest ``n`` down to ``lowest`` (by default 0, the single Bezier segment) and
the wavelet details :math:`D^j` between them (thesis 1.3, 4.5).  From it:

* :meth:`Multiresolution.poles` - the level-``j`` poles, the L2-best curve on
  level ``j``, optionally with the end conditions of thesis 4.7 (``"C0"``: end
  points kept; ``"C1"``: also the end first derivatives; ``"C2"``: also the
  second derivatives) or the geometric ones (``"G1"``: end points and tangent
  directions; ``"G2"``: also the curvature vectors;
  :mod:`sketchwb_core.end_conditions`), optionally taken from neighbour
  curves (:meth:`Multiresolution.matched`);
* :meth:`Multiresolution.curve` - the curve at a *real* level
  :math:`L = j + t`, :math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` (thesis 4.5),
  written on the knots of level :math:`\\lceil L \\rceil`;
* :meth:`Multiresolution.with_coarse_poles` - edit the sweep: new poles on a
  coarse level, reconstructed with the old details (Finkelstein & Salesin's
  "change the sweep, keep the character").

Any curve (thesis 4.5)
----------------------
The filter bank takes cubics with ``2**n + 3`` poles on uniform knots.
:func:`to_uniform_level` fits any other curve onto one: the L2 projection onto
level ``n`` keeping the end points and end first derivatives exactly, on the
first level whose parametric deviation is below :data:`REFIT_REL_TOL` of the
curve's size.  :meth:`Multiresolution.of_curve` is that refit and its
decomposition in one step, with the refit's deviation
(:class:`RefitDecomposition`).

End constraints (thesis 4.7, interpreted)
------------------------------------------
The thesis writes the curve as a skeleton :math:`\\bar C` (the line through the
end points for C0, the cubic Bezier with the end points and end derivatives for
C1) plus a detail :math:`K = C - \\bar C` whose end poles vanish, smooths
:math:`K` and adds the skeleton back.  Since the skeleton is a polynomial of
degree at most 3 it lies in every level's space, and the construction is the
L2 projection onto the affine set of level-``j`` curves whose first and last
``r + 1`` poles are fixed by the end conditions (``r`` = 0, 1, 2).  That
projection is computed here directly: with :math:`G = I^j` split into fixed
(F) and free (U) poles and :math:`C^j` the unconstrained level-``j`` poles,

.. math::

    G_{UU}\\, c_U = G_{UU}\\, C^j_U + G_{UF}\\, (C^j_F - c_F),

a banded solve.  It is the L2-best level-``j`` curve among those meeting the
end conditions, because :math:`C^j` is the projection of the finest curve onto
the level-``j`` space, which contains the whole affine set.

References
----------
L. Chieppa, thesis (2009), 1.3, 4.5, 4.7.  A. Finkelstein, D. H. Salesin,
"Multiresolution curves", SIGGRAPH 1994.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Sequence

import numpy as np
from numpy.polynomial.legendre import leggauss
from scipy.interpolate import BSpline

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError, bounding_diagonal, magnitude_scale, require_finite, scale_back, uniform_knots
from .checks import real_number, whole_number
from .distance_estimate import estimate_parametric_distance
from .end_conditions import (
    GEOMETRIC,
    EndTarget,
    _end_basis_derivatives,
    _free_blocks,
    constrain_geometric,
    end_states,
    tangent_lengths,
)

__all__ = [
    "Continuity",
    "CONTINUITY_ORDER",
    "Multiresolution",
    "RefitDecomposition",
    "to_uniform_level",
    "check_uniform_level",
    "constrain_ends",
    "end_poles",
    "poles_to_curve",
    "level_knots",
    "parse_continuity",
    "REFIT_REL_TOL",
    "REFIT_EXTRA_LEVELS",
]

Continuity = Literal["none", "C0", "C1", "C2", "G1", "G2"]
#: Number of derivatives an end condition involves (-1: none); G1 and G2 keep
#: the tangent direction (and curvature vector), not the derivatives themselves.
CONTINUITY_ORDER = {"none": -1, "C0": 0, "C1": 1, "C2": 2, "G1": 1, "G2": 2}
#: Refit of a non-uniform curve: finer levels are tried until the parametric
#: deviation is below this fraction of the bounding-box diagonal.
REFIT_REL_TOL = 1e-6
#: At most this many levels above the first guess are tried by the refit.
REFIT_EXTRA_LEVELS = 9


def parse_continuity(c: str | None) -> str:
    """Normalise ``none``/``C0``/``C1``/``C2``/``G1``/``G2`` (any case); clear error otherwise."""
    if c is None:
        return "none"
    key = str(c).strip()
    for name in CONTINUITY_ORDER:
        if key.lower() == name.lower():
            return name
    raise CurveError(f"continuity must be one of none, C0, C1, C2, G1, G2; got {c!r}")


def level_knots(j: int) -> np.ndarray:
    """Knot vector of level ``j`` on ``[0, 1]``."""
    return uniform_knots(2**j)


@dataclass
class Multiresolution:
    """All levels of a uniform clamped cubic curve, with the details between them.

    ``levels[j]`` are the poles :math:`C^j` of level ``j`` (``j`` from
    ``lowest`` to ``finest``), the L2-best curve on the ``2**j`` equal spans;
    ``details[j]`` the wavelet coefficients :math:`D^j` lost going from level
    ``j + 1`` to ``j``, so that :math:`C^{j+1} = P^{j+1} C^j + Q^{j+1} D^j`.

    Build with :meth:`of_curve` (any curve, refitted first), :meth:`from_curve`
    (a curve already on a uniform level) or :meth:`from_poles`.

    Parameters
    ----------
    finest : int
        The level ``n`` of the decomposed curve (``2**n + 3`` poles).
    lowest : int
        The coarsest level kept (0: one cubic Bezier segment).
    levels : dict of int to ndarray
        Poles of every level, ``(2**j + 3, d)``.
    details : dict of int to ndarray
        Wavelet coefficients between consecutive levels.
    domain : (float, float)
        The parameter range the curves of :meth:`curve` are written on.

    Notes
    -----
    Analysis and synthesis are the filter bank's banded solves
    (:mod:`sketchwb_core.filterbank`, thesis 1.3); a real level
    :math:`L = j + t` is :math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` (thesis
    4.5); the end conditions are those of thesis 4.7 (module doc).

    References
    ----------
    L. Chieppa, thesis (2009), 1.3, 4.5, 4.7.  A. Finkelstein, D. H. Salesin,
    "Multiresolution curves", SIGGRAPH 1994, doi:10.1145/192161.192270.

    Examples
    --------
    >>> import numpy as np
    >>> from sketchwb_core.bspline import BSplineCurve, uniform_knots
    >>> x = np.linspace(0.0, 6.0, 35)
    >>> mr = Multiresolution.from_curve(BSplineCurve(3, uniform_knots(32), np.c_[x, np.sin(x)]))
    >>> mr.finest, mr.levels[2].shape
    (5, (7, 2))
    >>> smooth = mr.curve(2.5, "C1")      # on the knots of level 3, ends and end tangents kept
    >>> smooth.n_poles, bool(np.allclose(smooth(1.0), [6.0, np.sin(6.0)]))
    (11, True)
    """

    finest: int
    lowest: int
    levels: dict[int, np.ndarray]
    details: dict[int, np.ndarray]
    domain: tuple[float, float] = (0.0, 1.0)
    end_source: BSplineCurve | None = field(default=None, repr=False)
    match: tuple = field(default=(None, None), repr=False)
    _cache: dict = field(default_factory=dict, repr=False)

    # ----------------------------------------------------------- building
    @classmethod
    def of_curve(cls, curve: BSplineCurve) -> "RefitDecomposition":
        """Refit any curve onto a uniform level and decompose it.

        :func:`to_uniform_level` followed by :meth:`from_curve`: one that
        already is a cubic with ``2**n + 3`` poles on uniform knots is used
        as it is (deviation 0).

        Parameters
        ----------
        curve : BSplineCurve
            Any clamped curve (rational ones and any degree are refitted).

        Returns
        -------
        RefitDecomposition
            ``multires`` (the decomposition), ``refit`` (the uniform level
            curve it decomposes, on ``curve``'s domain) and
            ``refit_deviation`` (the refit's largest distance from ``curve`` at
            equal parameters, a sampled estimate; 0 when no refit was needed).

        Raises
        ------
        CurveError
            For what is not a :class:`~sketchwb_core.bspline.BSplineCurve`.

        Notes
        -----
        The refit is the L2 projection keeping the end points and end tangents
        exactly (thesis 4.5, 4.7); see :func:`to_uniform_level`.  The end
        conditions of the levels (C1, C2) are then taken from ``curve`` itself
        (``end_source``), not from the refit: its end derivatives are the
        input's, not rounded through the refit's finest spans (a refit on
        level ``n`` knows the end tangent only to ``2**n`` times the rounding
        of its poles, and a C1 level ``j`` multiplies that by ``2**(n - j)``).

        Examples
        --------
        A quarter circle (a rational quadratic) is refitted onto level 4:

        >>> import numpy as np
        >>> from sketchwb_core.bspline import BSplineCurve
        >>> w = np.sqrt(0.5)
        >>> arc = BSplineCurve(2, [0, 0, 0, 1, 1, 1], [[1, 0], [1, 1], [0, 1]], [1, w, 1])
        >>> dec = Multiresolution.of_curve(arc)
        >>> dec.multires.finest, dec.refit.n_poles, bool(0 < dec.refit_deviation < 1e-6)
        (4, 19, True)
        """
        if not isinstance(curve, BSplineCurve):
            raise CurveError(f"a multiresolution takes a BSplineCurve, got {type(curve).__name__}")
        fine, deviation = to_uniform_level(curve)
        mr = cls.from_curve(fine)
        if fine is not curve:
            mr.end_source = curve
        return RefitDecomposition(mr, fine, float(deviation))

    @classmethod
    def from_curve(cls, curve: BSplineCurve, lowest: int = 0) -> "Multiresolution":
        """Decompose a cubic curve with ``2**n + 3`` poles on uniform knots.

        Raises :class:`~sketchwb_core.bspline.CurveError` for any other curve; use
        :meth:`of_curve` to refit one first.
        """
        crv = curve.require_polynomial("multiresolution analysis")
        n = check_uniform_level(crv)
        return cls.from_poles(crv.poles, lowest=lowest, domain=crv.domain, finest=n)

    @classmethod
    def from_poles(
        cls,
        poles: np.ndarray,
        lowest: int = 0,
        domain: tuple[float, float] = (0.0, 1.0),
        finest: int | None = None,
    ) -> "Multiresolution":
        C = np.array(poles, dtype=float)  # a writable copy (scipy 1.10 needs one)
        if C.ndim != 2 or C.shape[1] not in (2, 3):
            raise CurveError(f"poles must have shape (n, 2) or (n, 3), got {C.shape}")
        require_finite(C, "the poles")
        n = fb.level_of_pole_count(C.shape[0]) if finest is None else finest
        if not (0 <= lowest <= n):
            raise CurveError(f"lowest level must be in 0..{n}, got {lowest}")
        levels = {n: C}
        details: dict[int, np.ndarray] = {}
        for j in range(n, lowest, -1):
            levels[j - 1], details[j - 1] = fb.analysis_step(levels[j], j)
        return cls(n, lowest, levels, details, (float(domain[0]), float(domain[1])))

    # ------------------------------------------------------------ queries
    def _check(self, j: int) -> int:
        return whole_number(j, "level", self.lowest, self.finest)

    def reconstruct(self, to_level: int | None = None, from_level: int | None = None) -> np.ndarray:
        """Synthesis with the stored details, from ``from_level`` (default the
        lowest) up to ``to_level`` (default the finest)."""
        lo = self.lowest if from_level is None else self._check(from_level)
        hi = self.finest if to_level is None else self._check(to_level)
        C = self.levels[lo]
        for j in range(lo + 1, hi + 1):
            C = fb.synthesis_step(C, self.details[j - 1], j)
        return C

    def end_derivatives(self, order: int) -> tuple[np.ndarray, np.ndarray]:
        """Derivatives 0..order at both ends (on ``[0, 1]``) that the end conditions keep:
        those of ``end_source`` when it is set (the curve a refit was made of),
        else of the finest curve."""
        if self.end_source is not None:
            src = self.end_source.reparametrized(0.0, 1.0)  # no power of a huge range to overflow
            left = np.array([src(0.0, d) for d in range(order + 1)])
            right = np.array([src(1.0, d) for d in range(order + 1)])
            return left, right
        spl = BSpline.construct_fast(level_knots(self.finest), self.levels[self.finest], 3)
        left = np.array([spl(0.0, d) for d in range(order + 1)])
        right = np.array([spl(1.0, d) for d in range(order + 1)])
        return left, right

    def matched(self, start=None, end=None) -> "Multiresolution":
        """The same levels with the start and/or end taking a neighbour's point, tangent and
        curvature (:class:`~sketchwb_core.end_conditions.EndTarget` on this curve's
        scale, or None: the curve's own end).  Returns a new object."""
        d = self.levels[self.finest].shape[1]
        for t in (start, end):
            if t is not None and not (isinstance(t, EndTarget) and np.shape(t.point) == (d,)):
                raise CurveError(f"a match target is an EndTarget of a {d}-D curve, got {t!r}")
        return Multiresolution(self.finest, self.lowest, self.levels, self.details, self.domain,
                               self.end_source, (start, end))

    @property
    def is_matched(self) -> bool:
        return any(t is not None for t in self.match)

    def end_states(self):
        """What the end conditions keep at both ends (:func:`~sketchwb_core.end_conditions.end_states`:
        the curve's own derivatives, or the match targets)."""
        if "states" not in self._cache:
            left, right = self.end_derivatives(2)
            self._cache["states"] = end_states(left, right, self.match)
        return self._cache["states"]

    def poles(self, level: int, continuity: str = "none") -> np.ndarray:
        """Poles of the L2-best level-``level`` curve meeting ``continuity``."""
        j = self._check(level)
        cont = parse_continuity(continuity)
        r = CONTINUITY_ORDER[cont]
        if r < 0 or (j == self.finest and not self.is_matched and cont != "G2"):
            return self.levels[j]
        key = (j, cont)
        if key not in self._cache:
            self._cache[key] = self._constrained(j, cont)
        return self._cache[key]

    def _constrained(self, j: int, cont: str) -> np.ndarray:
        left, right = self.end_states()
        if cont in GEOMETRIC:
            return constrain_geometric(self.levels[j], j, cont, left, right)
        r = CONTINUITY_ORDER[cont]
        return constrain_ends(self.levels[j], j, r, left.derivatives(r), right.derivatives(r))

    def fractional_poles(self, level: float, continuity: str = "none") -> tuple[int, np.ndarray]:
        """``(k, poles)`` of the curve at real ``level`` on the knots of level ``k = ceil(level)``.

        With end conditions (``C0`` and up) the end poles are the end points
        exactly: the blend of two levels' equal end poles may round them.  The
        blend keeps C0, C1, C2 and G1 ends; with G2 it is projected onto the
        G2 curves of its knots (:mod:`sketchwb_core.end_conditions`, "Fractional
        levels"), as the blend of two different end speeds changes the curvature.
        """
        L = real_number(level, "level", self.lowest, self.finest)
        j = math.floor(L)
        t = L - j
        if t == 0.0:
            return j, self.poles(j, continuity)
        cont = parse_continuity(continuity)
        fine = self.poles(j + 1, cont)
        coarse_on_fine = fb.refinement_matrix(j + 1) @ self.poles(j, cont)
        blend = (1.0 - t) * coarse_on_fine + t * fine
        if CONTINUITY_ORDER[cont] >= 0:
            blend[0], blend[-1] = fine[0], fine[-1]
        if cont == "G2":
            left, right = self.end_states()
            blend = constrain_geometric(blend, j + 1, "G2", left, right, tangent_lengths(blend, left, right))
        return j + 1, blend

    def curve(self, level: float | None = None, continuity: str = "none") -> BSplineCurve:
        """The curve at a real ``level`` (default: the finest), on this domain."""
        L = self.finest if level is None else level
        k, c = self.fractional_poles(L, continuity)
        a, b = self.domain
        return BSplineCurve.construct_fast(3, uniform_knots(2**k, 3, a, b), c)

    # --------------------------------------------------------------- edit
    def with_coarse_poles(self, level: int, poles: np.ndarray) -> "Multiresolution":
        """Change the sweep: new poles on ``level``, finer levels rebuilt from
        the old details (the character is kept).  Returns a new object."""
        j = self._check(level)
        new = np.asarray(poles, dtype=float)
        if new.shape != self.levels[j].shape:
            raise CurveError(f"level {j} has poles of shape {self.levels[j].shape}, got {new.shape}")
        require_finite(new, f"the new level-{j} poles")
        levels = {k: v for k, v in self.levels.items() if k < j}
        levels[j] = new
        for k in range(j + 1, self.finest + 1):
            levels[k] = fb.synthesis_step(levels[k - 1], self.details[k - 1], k)
        details = {k: v for k, v in self.details.items()}
        return Multiresolution(self.finest, self.lowest, levels, details, self.domain)


def check_uniform_level(curve: BSplineCurve) -> int:
    """The level ``n`` of a cubic curve with ``2**n + 3`` poles on uniform
    clamped knots; a clear :class:`CurveError` otherwise."""
    if curve.degree != 3:
        raise CurveError(f"the filter bank takes cubic curves; this one has degree {curve.degree}")
    n = fb.level_of_pole_count(curve.n_poles)
    a, b = curve.domain
    expect = uniform_knots(2**n, 3, a, b)
    if not np.allclose(curve.knots, expect, rtol=0, atol=1e-12 * max(1.0, abs(b - a))):
        raise CurveError(
            "the filter bank takes uniform knots (2**j equal spans); this curve's knots are not uniform"
        )
    return n


@dataclass(frozen=True, eq=False)
class RefitDecomposition:
    """Result of :meth:`Multiresolution.of_curve`.

    Attributes
    ----------
    multires : Multiresolution
        The decomposition of ``refit``.
    refit : BSplineCurve
        The uniform level curve (``2**n + 3`` poles) on the input's domain;
        the input itself when it already was one.
    refit_deviation : float
        Largest distance between ``refit`` and the input at equal parameters
        (a dense-sample estimate, see
        :func:`sketchwb_core.distance_estimate.estimate_parametric_distance`).
    """

    multires: Multiresolution
    refit: BSplineCurve
    refit_deviation: float


def _diag(c: BSplineCurve) -> float:
    return bounding_diagonal(c.poles)


def _project(curve: BSplineCurve, n: int) -> np.ndarray:
    """L2 projection of ``curve`` (normalised to [0, 1]) on level ``n``, keeping
    the end points and end first derivatives (C1)."""
    crv = curve.reparametrized(0.0, 1.0)
    br = np.union1d(np.unique(crv.knots), np.linspace(0.0, 1.0, 2**n + 1))
    order = (crv.degree + 3) // 2 + 1 if not crv.is_rational else 8
    g, w = leggauss(order)
    a, b = br[:-1, None], br[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * g).ravel()
    wx = ((b - a) / 2 * w).ravel()
    B = BSpline.design_matrix(x, uniform_knots(2**n), 3).tocsc()
    rhs = B.T @ (wx[:, None] * crv(x))
    C = fb.coarse_gram_factor(n).solve(np.asarray(rhs))
    left = np.array([crv(0.0), crv(0.0, 1)])
    right = np.array([crv(1.0), crv(1.0, 1)])
    return constrain_ends(C, n, 1, left, right)


def to_uniform_level(
    curve: BSplineCurve, level: int | None = None, rel_tol: float = REFIT_REL_TOL
) -> tuple[BSplineCurve, float]:
    """Fit ``curve`` onto a uniform cubic with ``2**n + 3`` poles.

    A curve that already is one is returned unchanged with deviation 0.
    Otherwise the L2 projection keeping end points and tangents is taken on
    level ``level``, or, by default, on the first level from
    ``ceil(log2(poles))`` up whose parametric deviation is at most ``rel_tol``
    times the bounding-box diagonal (at most :data:`REFIT_EXTRA_LEVELS` more).

    Parameters
    ----------
    curve : BSplineCurve
        Any clamped curve: any degree, rational or not, any knots.
    level : int, optional
        The level ``n`` to refit on; by default the first one within ``rel_tol``.
    rel_tol : float
        Refit tolerance as a fraction of the poles' bounding-box diagonal.

    Returns
    -------
    (BSplineCurve, float)
        The level curve on the original domain, and its parametric deviation
        :math:`\\max_u \\lVert f(u) - C(u) \\rVert` (a dense-sample estimate).

    Raises
    ------
    CurveError
        For a ``level`` that is not a whole number in ``0 ..``
        :data:`sketchwb_core.filterbank.MAX_LEVEL`.

    Notes
    -----
    The projection minimises :math:`\\int_0^1 \\lVert f(u) - C(u) \\rVert^2 du`
    over level-``n`` curves :math:`f` with :math:`f(0) = C(0)`,
    :math:`f(1) = C(1)` and the same end first derivatives (the constrained
    L2 projection of :func:`constrain_ends`, thesis 4.5 and 4.7), integrated
    exactly by Gauss-Legendre quadrature on the union of both knot vectors
    (8 nodes a piece for rational curves).  A curve with kinks or curvature
    jumps off the uniform grid converges slowly; the deviation says how far
    the refit got.

    Examples
    --------
    >>> from sketchwb_core.bspline import BSplineCurve
    >>> quad = BSplineCurve(2, [0, 0, 0, 0.3, 1, 1, 1], [[0, 0], [1, 2], [3, 1], [4, 0]])
    >>> fine, dev = to_uniform_level(quad, level=4)
    >>> fine.n_poles, fine.domain, bool(dev < 0.01)
    (19, (0.0, 1.0), True)
    """
    if curve.degree == 3 and not curve.is_rational:
        try:
            n = check_uniform_level(curve)
            if level is None or level == n:
                return curve.require_polynomial("smoothing"), 0.0
        except CurveError:
            pass
    dom = curve.domain
    if level is not None:
        levels = [whole_number(level, "level", 0, fb.MAX_LEVEL)]
    else:
        first = max(2, math.ceil(math.log2(max(curve.n_poles, 4))))
        levels = list(range(first, min(fb.MAX_LEVEL, first + REFIT_EXTRA_LEVELS) + 1))
    rel = real_number(rel_tol, "refit tolerance", 0.0)
    scale = magnitude_scale(curve.poles)  # exact: the refit of 2**k C is 2**k times that of C
    unit = curve.scaled(1.0 / scale)
    tol = rel * max(_diag(unit), 1e-300)
    # projected from the start point: the projection reproduces constants only up to
    # rounding that grows with the level, which would move a curve far from the
    # origin (a line off its line) by that much times its distance from it
    start, end = unit(dom[0]), unit(dom[1])
    moved = BSplineCurve.construct_fast(unit.degree, unit.knots, unit.poles - start, unit.weights)
    best = None
    for n in levels:
        poles = _project(moved, n) + start
        poles[0], poles[-1] = start, end
        fit = BSplineCurve.construct_fast(3, uniform_knots(2**n, 3, *dom), poles)
        dev = estimate_parametric_distance(fit, unit)
        best = (fit, dev)
        if dev <= tol:
            break
    assert best is not None
    fit, dev = best
    poles = scale_back(fit.poles, scale, "the refitted curve")
    return BSplineCurve.construct_fast(3, fit.knots, poles), dev * scale


def poles_to_curve(poles: np.ndarray, level: int, domain: Sequence[float] = (0.0, 1.0)) -> BSplineCurve:
    """A level curve from its poles (trusted path)."""
    a, b = domain
    return BSplineCurve.construct_fast(3, uniform_knots(2**level, 3, a, b), poles)


def end_poles(j: int, derivs: np.ndarray) -> np.ndarray:
    """The first ``r + 1`` poles of a level-``j`` curve whose derivatives
    0..r at ``u = 0`` are ``derivs`` (shape ``(r + 1, d)``)."""
    r = derivs.shape[0] - 1
    return np.linalg.solve(_end_basis_derivatives(j, r), derivs)


def constrain_ends(
    C: np.ndarray, j: int, r: int, left: np.ndarray, right: np.ndarray
) -> np.ndarray:
    """L2-nearest level-``j`` poles to ``C`` whose derivatives 0..r at the ends are
    ``left`` (at 0) and ``right`` (at 1) (see the module doc for the formula)."""
    m = fb.n_poles_of_level(j)
    nfix = r + 1
    if 2 * nfix > m:
        raise CurveError(
            f"{['C0', 'C1', 'C2'][r]} fixes {nfix} poles at each end; level {j} has only {m} poles "
            f"(use level {max(0, math.ceil(math.log2(max(2 * nfix - 3, 1))))} or finer)"
        )
    c = np.array(C, dtype=float)
    c[:nfix] = end_poles(j, left)
    # Mirror: g(u) = f(1 - u) has g^(d)(0) = (-1)^d f^(d)(1); the knots are symmetric.
    signs = (-1.0) ** np.arange(r + 1)[:, None]
    c[m - nfix :] = end_poles(j, signs * right)[::-1]
    c[0], c[m - 1] = left[0], right[0]  # a clamped curve's end poles are its end points (the solve may round)
    if m == 2 * nfix:
        return c
    Guu, Guf = _free_blocks(j, nfix)
    free = slice(nfix, m - nfix)
    fixed = np.r_[np.arange(nfix), np.arange(m - nfix, m)]
    rhs = Guu.matrix @ C[free] + Guf @ (C[fixed] - c[fixed])
    c[free] = Guu.solve(rhs)
    return c
