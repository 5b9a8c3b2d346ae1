"""Periodic cubic B-splines and their multiresolution: closed curves without a seam.

A closed curve written as a clamped :class:`~sketchwb_core.bspline.BSplineCurve`
has a seam: its start and end meet, but nothing in the representation makes
the curve smooth there, and the open multiresolution (:mod:`sketchwb_core.multires`)
treats the seam as two free ends.  Here a closed curve is a *uniform periodic
cubic* B-spline on :math:`[0, 1)`, :class:`PeriodicCurve`: ``m`` poles
:math:`P_0, \\dots, P_{m-1}`, simple knots at :math:`i / m`, and on
:math:`[i/m, (i+1)/m)` the poles :math:`P_i, \\dots, P_{i+3}` (indices modulo
``m``) act.  It is C2 everywhere; the seam :math:`u = 0 \\equiv 1` is an
interior point like any other.  This is the convention of
:class:`sketchwb_core.primitives.BSpline`'s ``periodic_poles`` and of
OpenCASCADE's periodic B-splines on the knots ``0, 1/m, ..., 1`` (all
multiplicities 1).

Levels
------
The periodic analogue of the thesis's multiresolution (thesis 1.3 and 4.5):
level ``j`` is the space :math:`V^j` of uniform periodic cubics with
:math:`n_j = n_0\\, 2^j` poles, :math:`n_0` = :data:`BASE_POLES` = 4 (the
fewest for which every span's four poles are distinct: a 4-pole periodic
cubic is already a closed oval; OpenCASCADE takes periodic cubics from 4 poles).

* Refinement :math:`P^j` (:func:`refine`): midpoint subdivision, the
  Lane-Riesenfeld mask :math:`\\tfrac18 [1, 4, 6, 4, 1]`; fine pole
  :math:`2i` is :math:`(C_i + C_{i+1}) / 2`, fine pole :math:`2i+1` is
  :math:`(C_i + 6 C_{i+1} + C_{i+2}) / 8`.
* Gram matrix :math:`G^j_{ab} = \\int_0^1 \\phi^j_a \\phi^j_b` (:func:`gram_column`):
  circulant, :math:`\\tfrac{1}{n_j}` times the autocorrelation
  :math:`\\tfrac{151}{315}, \\tfrac{397}{1680}, \\tfrac{1}{42}, \\tfrac{1}{5040}`
  of the cubic B-spline at offsets 0..3, wrapped modulo :math:`n_j`.  Solved
  by FFT (:func:`gram_solve`): :math:`O(n \\log n)`, no matrix is formed.
* Analysis (:func:`analysis_step`): :math:`G^{j-1} C^{j-1} = (P^j)^T G^j C^j`
  (the L2-best level ``j - 1`` curve; :math:`(P^j)^T G^j P^j = G^{j-1}` because
  the coarse basis is the fine basis times :math:`P^j`); the detail is kept as
  the fine-level poles of what is lost, :math:`D^{j-1} = C^j - P^j C^{j-1}`,
  L2-orthogonal to all of :math:`V^{j-1}`.
* Fractional levels :math:`f^{j+t} = (1 - t) f^j + t f^{j+1}` (thesis 4.5) on
  the knots of level ``j + 1``.

There are no end constraints (thesis 4.7 is about the ends of open curves):
every level, and every blend of two, is C2 across the seam.

References
----------
L. Chieppa, thesis (2009), 1.3 (filter bank), 4.5 (levels, fractional levels).
J. M. Lane, R. F. Riesenfeld, "A theoretical development for the computer
generation and display of piecewise polynomial surfaces", IEEE PAMI 2(1), 1980.
A. Finkelstein, D. H. Salesin, "Multiresolution curves", SIGGRAPH 1994.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.interpolate import BSpline

from .bspline import BSplineCurve, CurveError, bounding_diagonal, require_finite
from .checks import real_number, whole_number

__all__ = [
    "PeriodicCurve",
    "PeriodicMultiresolution",
    "BASE_POLES",
    "MAX_PERIODIC_LEVEL",
    "BSPLINE_AUTOCORRELATION",
    "n_poles_of_periodic_level",
    "periodic_level_of_pole_count",
    "periodic_design_matrix",
    "refine",
    "refinement_matrix",
    "gram_column",
    "gram_apply",
    "gram_solve",
    "analysis_step",
    "synthesis_step",
]

#: Poles of level 0 (:math:`n_0`); level ``j`` has ``BASE_POLES * 2**j``.
BASE_POLES = 4
#: Finest periodic level accepted (``4 * 2**22``, 16 million poles).
MAX_PERIODIC_LEVEL = 22
#: :math:`\\int N(x) N(x - d)\\, dx` of the uniform cubic B-spline on unit knots, d = 0..3.
BSPLINE_AUTOCORRELATION = (151.0 / 315.0, 397.0 / 1680.0, 1.0 / 42.0, 1.0 / 5040.0)


def n_poles_of_periodic_level(j: int) -> int:
    """Number of poles ``BASE_POLES * 2**j`` of periodic level ``j``."""
    return BASE_POLES * 2 ** whole_number(j, "level", 0, MAX_PERIODIC_LEVEL)


def periodic_level_of_pole_count(m: int) -> int | None:
    """The level ``j`` with ``BASE_POLES * 2**j == m``, or None for other counts."""
    m = int(m)
    if m < BASE_POLES or m % BASE_POLES:
        return None
    k = m // BASE_POLES
    if k & (k - 1):
        return None
    j = k.bit_length() - 1
    return j if j <= MAX_PERIODIC_LEVEL else None


def _poles_array(poles: Any) -> np.ndarray:
    try:
        P = np.array(poles, dtype=float)
    except (TypeError, ValueError, OverflowError) as err:
        raise CurveError(f"periodic poles must be numbers: {err}") from None
    if P.ndim != 2 or P.shape[1] not in (2, 3):
        raise CurveError(f"periodic poles must have shape (m, 2) or (m, 3), got {P.shape}")
    if P.shape[0] < BASE_POLES:
        raise CurveError(f"a periodic cubic needs at least {BASE_POLES} poles, got {P.shape[0]}")
    if not np.all(np.isfinite(P)):
        raise CurveError("periodic poles contain NaN or infinite values")
    return P


def _extended_knots(m: int) -> np.ndarray:
    """Knots ``-3/m, ..., (m + 3)/m`` of the unwrapped periodic spline (``m + 7`` knots)."""
    return np.arange(-3, m + 4, dtype=float) / m


def periodic_design_matrix(u: Any, m: int) -> sp.csr_matrix:
    """``B[k, i]`` = value at ``u[k]`` of basis function ``i`` of the uniform periodic cubic with ``m`` poles.

    Parameters are taken modulo 1; each row has four non-zeros (fewer when
    ``m`` is small and basis functions wrap onto each other: they are summed).
    """
    x = np.mod(np.asarray(u, dtype=float).ravel(), 1.0)
    x = np.where(x >= 1.0, 0.0, x)  # mod of a tiny negative number rounds to 1.0
    D = BSpline.design_matrix(x, _extended_knots(m), 3).tocoo()
    return sp.csr_matrix((D.data, (D.row, D.col % m)), shape=(x.size, m))


def _insert_knot(t: np.ndarray, c: np.ndarray, x: float) -> tuple[np.ndarray, np.ndarray]:
    """One insertion of the knot ``x`` into the cubic ``(t, c)`` (Boehm; NURBS Book A5.1)."""
    p = 3
    k = int(np.searchsorted(t, x, side="right")) - 1
    s = int(np.sum(t == x))
    Q = np.empty((c.shape[0] + 1, c.shape[1]))
    Q[: k - p + 1] = c[: k - p + 1]
    Q[k - s + 1 :] = c[k - s :]
    for i in range(k - p + 1, k - s + 1):
        a = (x - t[i]) / (t[i + p] - t[i])
        Q[i] = (1.0 - a) * c[i - 1] + a * c[i]
    return np.insert(t, k + 1, x), Q


@dataclass(frozen=True, eq=False)
class PeriodicCurve:
    """A uniform periodic cubic B-spline curve on :math:`[0, 1)` (module doc).

    Parameters
    ----------
    poles : array_like, shape (m, 2) or (m, 3)
        The periodic poles, ``m >= 4``: on :math:`[i/m, (i+1)/m)` the poles
        ``i .. i + 3`` (modulo ``m``) act.

    Examples
    --------
    >>> import numpy as np
    >>> sq = PeriodicCurve([[1, 0], [0, 1], [-1, 0], [0, -1]])
    >>> bool(np.allclose(sq(0.0), sq(1.0)) and np.allclose(sq(0.0, 2), sq(1.0, 2)))
    True
    >>> c = sq.to_clamped()
    >>> c.n_poles, c.domain, bool(np.allclose(c(0.3), sq(0.3)))
    (7, (0.0, 1.0), True)
    """

    poles: np.ndarray

    def __init__(self, poles: Any):
        P = _poles_array(poles)
        P.setflags(write=False)
        object.__setattr__(self, "poles", P)

    # ------------------------------------------------------------------ facts
    @property
    def n_poles(self) -> int:
        return int(self.poles.shape[0])

    @property
    def dim(self) -> int:
        return int(self.poles.shape[1])

    @property
    def degree(self) -> int:
        return 3

    @property
    def domain(self) -> tuple[float, float]:
        """One period, ``(0.0, 1.0)``."""
        return 0.0, 1.0

    @property
    def periodic_poles(self) -> np.ndarray:
        """The poles for a periodic B-spline on the knots ``0, 1/m, ..., 1`` (OpenCASCADE, FreeCAD)."""
        return np.array(self.poles)

    @property
    def periodic_knots(self) -> np.ndarray:
        """The ``m + 1`` distinct knots ``i / m`` of one period (all of multiplicity 1)."""
        return np.arange(self.n_poles + 1, dtype=float) / self.n_poles

    @property
    def level(self) -> int | None:
        """The periodic multiresolution level of this pole count, or None."""
        return periodic_level_of_pole_count(self.n_poles)

    @property
    def extent(self) -> float:
        """Diagonal of the poles' bounding box."""
        return bounding_diagonal(self.poles)

    # ------------------------------------------------------------- evaluation
    def _spline(self) -> BSpline:
        spl = self.__dict__.get("_spl")
        if spl is None:
            c = np.vstack([self.poles, self.poles[:3]])
            spl = BSpline.construct_fast(_extended_knots(self.n_poles), c, 3, extrapolate=False)
            object.__setattr__(self, "_spl", spl)
        return spl

    def __call__(self, u: Any, nu: int = 0) -> np.ndarray:
        """Points (``nu = 0``) or ``nu``-th derivatives at parameters ``u`` (taken modulo 1)."""
        uu = np.mod(np.asarray(u, dtype=float), 1.0)
        return self._spline()(uu, nu)

    def sample(self, n: int = 200, closed: bool = True) -> np.ndarray:
        """``n`` points at equally spaced parameters of one period (``closed``: the start repeated at the end)."""
        u = np.linspace(0.0, 1.0, n) if closed else np.arange(n) / n
        return self(u)

    # ------------------------------------------------------------- conversion
    def to_clamped(self) -> BSplineCurve:
        """The same curve as a clamped cubic on ``[0, 1]`` with the seam as its end knots.

        ``m + 3`` poles on the knots ``0, 0, 0, 0, 1/m, ..., (m-1)/m, 1, 1, 1, 1``:
        the seam knot raised to multiplicity 3 at both ends by Boehm's knot
        insertion (exact up to rounding; the first and last pole are the same
        point, bit for bit).
        """
        m = self.n_poles
        t = _extended_knots(m)
        c = np.vstack([self.poles, self.poles[:3]])
        for x in (0.0, 0.0, 1.0, 1.0):
            t, c = _insert_knot(t, c, x)
        a = int(np.flatnonzero(t == 0.0)[0]) - 1
        b = int(np.flatnonzero(t == 1.0)[-1]) + 1
        knots = np.array(t[a : b + 1])
        knots[0], knots[-1] = 0.0, 1.0
        poles = np.array(c[a : a + knots.size - 4])
        poles[-1] = poles[0]
        return BSplineCurve(3, knots, require_finite(poles, "the clamped curve"))

    def scaled(self, factor: float) -> "PeriodicCurve":
        """The curve with its poles multiplied by ``factor``."""
        return PeriodicCurve(self.poles * float(factor))

    def translated(self, offset: Any) -> "PeriodicCurve":
        """The curve moved by ``offset``."""
        return PeriodicCurve(self.poles + np.asarray(offset, dtype=float))

    def to_dict(self) -> dict:
        """JSON form: ``{"periodic": true, "degree": 3, "knots": [0, 1/m, ..., 1], "poles": [...]}``."""
        return {
            "periodic": True,
            "degree": 3,
            "knots": self.periodic_knots.tolist(),
            "poles": self.poles.tolist(),
        }

    @classmethod
    def from_dict(cls, d: Any) -> "PeriodicCurve":
        """The curve of :meth:`to_dict`'s form; ``knots``, when given, must be the ``m + 1`` uniform knots of one period."""
        if not isinstance(d, dict) or "poles" not in d:
            raise CurveError("a periodic curve must be a JSON object with poles (and periodic: true)")
        if int(d.get("degree", 3)) != 3:
            raise CurveError(f"a periodic curve here is cubic; got degree {d.get('degree')!r}")
        c = cls(d["poles"])
        if "knots" in d:
            k = np.asarray(d["knots"], dtype=float)
            if k.shape != (c.n_poles + 1,) or not np.allclose(k, c.periodic_knots, rtol=0, atol=1e-12):
                raise CurveError(f"a periodic curve's knots must be 0, 1/m, ..., 1 (m + 1 = {c.n_poles + 1} values)")
        return c

    def __repr__(self) -> str:
        return f"PeriodicCurve(degree=3, poles={self.n_poles}x{self.dim}, period=[0, 1))"


# --------------------------------------------------------------- filter bank
@lru_cache(maxsize=64)
def refinement_matrix(j: int) -> sp.csr_matrix:
    """:math:`P^j`, ``n_j x n_{j-1}`` (sparse): level ``j - 1`` poles to level ``j`` poles, ``j >= 1``."""
    j = whole_number(j, "level", 1, MAX_PERIODIC_LEVEL)
    n = n_poles_of_periodic_level(j - 1)
    i = np.arange(n)
    rows = np.r_[2 * i, 2 * i, 2 * i + 1, 2 * i + 1, 2 * i + 1]
    cols = np.r_[i, i + 1, i, i + 1, i + 2] % n
    vals = np.r_[np.full(n, 0.5), np.full(n, 0.5), np.full(n, 0.125), np.full(n, 0.75), np.full(n, 0.125)]
    return sp.csr_matrix((vals, (rows, cols)), shape=(2 * n, n))


def refine(C: np.ndarray) -> np.ndarray:
    """Midpoint subdivision of periodic poles (``m`` -> ``2 m``): the same curve on twice the knots."""
    C = np.asarray(C, dtype=float)
    C1, C2 = np.roll(C, -1, axis=0), np.roll(C, -2, axis=0)
    out = np.empty((2 * C.shape[0],) + C.shape[1:])
    out[0::2] = 0.5 * (C + C1)
    out[1::2] = 0.125 * (C + 6.0 * C1 + C2)
    return out


def _refine_adjoint(F: np.ndarray) -> np.ndarray:
    """:math:`(P^j)^T F` for fine values ``F`` (``2 n`` rows) -> ``n`` rows."""
    F = np.asarray(F, dtype=float)
    E, O = F[0::2], F[1::2]
    return (
        0.5 * (E + np.roll(E, 1, axis=0))
        + 0.125 * (O + np.roll(O, 2, axis=0))
        + 0.75 * np.roll(O, 1, axis=0)
    )


def gram_column(m: int) -> np.ndarray:
    """First column of the circulant Gram matrix of the ``m``-pole periodic basis on ``[0, 1)``."""
    g = np.zeros(m)
    for d, a in enumerate(BSPLINE_AUTOCORRELATION):
        g[d % m] += a / m
        if d:
            g[-d % m] += a / m
    return g


@lru_cache(maxsize=64)
def _gram_spectrum(m: int) -> np.ndarray:
    return np.fft.rfft(gram_column(m))


def gram_apply(C: np.ndarray) -> np.ndarray:
    """:math:`G C` for periodic poles ``C`` (``m`` rows): the inner products with the basis."""
    C = np.asarray(C, dtype=float)
    m = C.shape[0]
    g = gram_column(m)
    out = g[0] * C
    for d in range(1, min(4, m)):
        out = out + (BSPLINE_AUTOCORRELATION[d] / m) * (np.roll(C, d, axis=0) + np.roll(C, -d, axis=0))
    return out


def gram_solve(b: np.ndarray) -> np.ndarray:
    """Solve :math:`G x = b` (``b`` with ``m`` rows) by FFT: G is circulant, symmetric, positive definite."""
    b = np.asarray(b, dtype=float)
    m = b.shape[0]
    spec = _gram_spectrum(m).real  # a symmetric circulant has a real spectrum
    shape = (-1,) + (1,) * (b.ndim - 1)
    return np.fft.irfft(np.fft.rfft(b, axis=0) / spec.reshape(shape), n=m, axis=0)


def analysis_step(C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Level ``j`` poles (``2 n`` rows) -> (the L2-best level ``j - 1`` poles, the detail ``C - P C_coarse``)."""
    C = np.asarray(C, dtype=float)
    if C.shape[0] % 2 or C.shape[0] < 2 * BASE_POLES:
        raise CurveError(f"a periodic analysis step takes an even number >= {2 * BASE_POLES} of poles, got {C.shape[0]}")
    coarse = gram_solve(_refine_adjoint(gram_apply(C)))
    return coarse, C - refine(coarse)


def synthesis_step(coarse: np.ndarray, detail: np.ndarray | None = None) -> np.ndarray:
    """(Coarse poles, detail) -> the finer level's poles, :math:`P C + D` (``detail = None``: just refined)."""
    fine = refine(coarse)
    if detail is not None:
        detail = np.asarray(detail, dtype=float)
        if detail.shape != fine.shape:
            raise CurveError(f"the detail must have shape {fine.shape}, got {detail.shape}")
        fine = fine + detail
    return fine


# --------------------------------------------------------- multiresolution
@dataclass
class PeriodicMultiresolution:
    """Every periodic level of a closed curve, with the details between them (module doc).

    ``levels[j]`` are the poles :math:`C^j` (``BASE_POLES * 2**j`` rows) of
    the L2-best level-``j`` curve, ``details[j] = C^{j+1} - P^{j+1} C^j``.

    Examples
    --------
    >>> import numpy as np
    >>> a = 2 * np.pi * np.arange(32) / 32
    >>> mr = PeriodicMultiresolution.from_poles(np.c_[np.cos(a), np.sin(a) + 0.02 * np.cos(11 * a)])
    >>> mr.finest, mr.levels[1].shape, mr.curve(2.5).n_poles
    (3, (8, 2), 32)
    """

    finest: int
    levels: dict[int, np.ndarray]
    details: dict[int, np.ndarray]

    @classmethod
    def from_poles(cls, poles: Any) -> "PeriodicMultiresolution":
        """Decompose periodic poles whose count is ``BASE_POLES * 2**n``."""
        C = _poles_array(poles)
        n = periodic_level_of_pole_count(C.shape[0])
        if n is None:
            raise CurveError(
                f"the periodic multiresolution takes {BASE_POLES} * 2**j poles (4, 8, 16, 32, ...); got {C.shape[0]}"
            )
        levels = {n: C}
        details: dict[int, np.ndarray] = {}
        for j in range(n, 0, -1):
            levels[j - 1], details[j - 1] = analysis_step(levels[j])
        return cls(n, levels, details)

    @classmethod
    def from_curve(cls, curve: PeriodicCurve) -> "PeriodicMultiresolution":
        """Decompose a :class:`PeriodicCurve` on a level (``BASE_POLES * 2**n`` poles)."""
        if not isinstance(curve, PeriodicCurve):
            raise CurveError(f"expected a PeriodicCurve, got {type(curve).__name__}")
        return cls.from_poles(curve.poles)

    def poles(self, level: int) -> np.ndarray:
        """Poles of the L2-best level-``level`` curve."""
        return self.levels[whole_number(level, "level", 0, self.finest)]

    def reconstruct(self, to_level: int | None = None) -> np.ndarray:
        """Synthesis from level 0 with the stored details up to ``to_level`` (default the finest)."""
        hi = self.finest if to_level is None else whole_number(to_level, "level", 0, self.finest)
        C = self.levels[0]
        for j in range(hi):
            C = synthesis_step(C, self.details[j])
        return C

    def fractional_poles(self, level: float) -> tuple[int, np.ndarray]:
        """``(k, poles)`` of :math:`f^{j+t} = (1-t) f^j + t f^{j+1}` on level ``k = ceil(level)``."""
        L = real_number(level, "level", 0.0, float(self.finest))
        j = math.floor(L)
        t = L - j
        if t == 0.0:
            return j, self.levels[j]
        return j + 1, (1.0 - t) * refine(self.levels[j]) + t * self.levels[j + 1]

    def curve(self, level: float | None = None) -> PeriodicCurve:
        """The periodic curve at a real ``level`` (default: the finest)."""
        _, C = self.fractional_poles(self.finest if level is None else level)
        return PeriodicCurve(C)

    def energies(self) -> np.ndarray:
        """``e[j]`` = :math:`\\lVert f^{j+1} - f^j \\rVert_{L^2}^2`, ``j = 0 .. finest - 1`` (summed over coordinates)."""
        return np.array([float(np.sum(D * gram_apply(D))) for D in (self.details[j] for j in range(self.finest))])
