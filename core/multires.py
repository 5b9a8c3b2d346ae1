"""Multiresolution curves: every level, fractional levels, end constraints.

A :class:`Multiresolution` holds the poles :math:`C^j` of every level from the
finest ``n`` down to ``lowest`` (by default 0, the single Bezier segment) and
the wavelet details :math:`D^j` between them (thesis 1.3, 4.5).  From it:

* :meth:`Multiresolution.poles` - the level-``j`` poles, the L2-best curve on
  level ``j``, optionally with the end conditions of thesis 4.7 (``"C0"``: end
  points kept; ``"C1"``: also the end first derivatives; ``"C2"``: also the
  second derivatives);
* :meth:`Multiresolution.curve` - the curve at a *real* level
  :math:`L = j + t`, :math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` (thesis 4.5),
  written on the knots of level :math:`\\lceil L \\rceil`;
* :meth:`Multiresolution.with_coarse_poles` - edit the sweep: new poles on a
  coarse level, reconstructed with the old details (Finkelstein & Salesin's
  "change the sweep, keep the character").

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
from functools import lru_cache
from typing import Literal, Sequence

import numpy as np
from scipy.interpolate import BSpline

from . import filterbank as fb
from .bspline import BSplineCurve, CurveError, uniform_knots

__all__ = ["Continuity", "CONTINUITY_ORDER", "Multiresolution", "level_knots", "parse_continuity"]

Continuity = Literal["none", "C0", "C1", "C2"]
#: Number of derivatives kept at each end (-1: none).
CONTINUITY_ORDER = {"none": -1, "C0": 0, "C1": 1, "C2": 2}


def parse_continuity(c: str | None) -> str:
    """Normalise ``none``/``C0``/``C1``/``C2`` (any case); clear error otherwise."""
    if c is None:
        return "none"
    key = str(c).strip()
    for name in CONTINUITY_ORDER:
        if key.lower() == name.lower():
            return name
    raise CurveError(f"continuity must be one of none, C0, C1, C2; got {c!r}")


def level_knots(j: int) -> np.ndarray:
    """Knot vector of level ``j`` on ``[0, 1]``."""
    return uniform_knots(2**j)


@lru_cache(maxsize=64)
def _end_basis_derivatives(j: int, r: int) -> np.ndarray:
    """``D[d, i]``: the d-th derivative at 0 of basis function ``i`` of level
    ``j`` (``i, d <= r``); lower triangular, as only ``N_0..N_d`` reach order d."""
    t = level_knots(j)[:8]  # N_0..N_3 depend on the first 8 knots only
    spl = BSpline(t, np.eye(4), 3)
    return np.array([spl(0.0, d)[: r + 1] for d in range(r + 1)])


@dataclass
class Multiresolution:
    """All levels of a uniform clamped cubic curve, with the details between them.

    Build with :meth:`from_curve`.  ``levels[j]`` are the poles of level ``j``
    (``j`` from ``lowest`` to ``finest``), ``details[j]`` the wavelet
    coefficients lost going from level ``j + 1`` to ``j``.
    """

    finest: int
    lowest: int
    levels: dict[int, np.ndarray]
    details: dict[int, np.ndarray]
    domain: tuple[float, float] = (0.0, 1.0)
    _cache: dict = field(default_factory=dict, repr=False)

    # ----------------------------------------------------------- building
    @classmethod
    def from_curve(cls, curve: BSplineCurve, lowest: int = 0) -> "Multiresolution":
        """Decompose a cubic curve with ``2**n + 3`` poles on uniform knots.

        Raises :class:`~core.bspline.CurveError` for any other curve; use
        :func:`core.smoothing.to_uniform_level` to fit one first.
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
        if int(j) != j or not (self.lowest <= j <= self.finest):
            raise CurveError(f"level must be an integer in {self.lowest}..{self.finest}, got {j}")
        return int(j)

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
        """Derivatives 0..order of the finest curve (on ``[0, 1]``) at both ends."""
        spl = BSpline.construct_fast(level_knots(self.finest), self.levels[self.finest], 3)
        left = np.array([spl(0.0, d) for d in range(order + 1)])
        right = np.array([spl(1.0, d) for d in range(order + 1)])
        return left, right

    def poles(self, level: int, continuity: str = "none") -> np.ndarray:
        """Poles of the L2-best level-``level`` curve meeting ``continuity``."""
        j = self._check(level)
        cont = parse_continuity(continuity)
        r = CONTINUITY_ORDER[cont]
        if r < 0 or j == self.finest:
            return self.levels[j]
        key = (j, cont)
        if key not in self._cache:
            self._cache[key] = self._constrained(j, r)
        return self._cache[key]

    def _constrained(self, j: int, r: int) -> np.ndarray:
        key = ("ends", r)
        if key not in self._cache:
            self._cache[key] = self.end_derivatives(r)
        left, right = self._cache[key]
        return constrain_ends(self.levels[j], j, r, left, right)

    def fractional_poles(self, level: float, continuity: str = "none") -> tuple[int, np.ndarray]:
        """``(k, poles)`` of the curve at real ``level`` on the knots of level ``k = ceil(level)``."""
        L = float(level)
        if not (math.isfinite(L) and self.lowest <= L <= self.finest):
            raise CurveError(f"level must be a number in [{self.lowest}, {self.finest}], got {level!r}")
        j = math.floor(L)
        t = L - j
        if t == 0.0:
            return j, self.poles(j, continuity)
        fine = self.poles(j + 1, continuity)
        coarse_on_fine = fb.refinement_matrix(j + 1) @ self.poles(j, continuity)
        return j + 1, (1.0 - t) * coarse_on_fine + t * fine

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
    if m == 2 * nfix:
        return c
    Guu, Guf = _free_blocks(j, nfix)
    free = slice(nfix, m - nfix)
    fixed = np.r_[np.arange(nfix), np.arange(m - nfix, m)]
    rhs = Guu.matrix @ C[free] + Guf @ (C[fixed] - c[fixed])
    c[free] = Guu.solve(rhs)
    return c


@lru_cache(maxsize=128)
def _free_blocks(j: int, nfix: int) -> tuple[fb.BandedSPD, sp.csr_matrix]:
    """Gram blocks (free x free, factored; free x fixed) of level ``j`` with
    ``nfix`` poles fixed at each end.  They depend on ``(j, nfix)`` only."""
    G = fb.gram_matrix(j).tocsr()
    m = G.shape[0]
    rows = G[nfix : m - nfix]
    fixed = np.r_[np.arange(nfix), np.arange(m - nfix, m)]
    return fb.BandedSPD(rows[:, nfix : m - nfix]), rows[:, fixed].tocsr()
