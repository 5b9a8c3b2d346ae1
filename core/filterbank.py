"""Filter bank of endpoint-interpolating cubic B-spline wavelets.

Level ``j`` is the space :math:`V^j` of clamped cubic splines on ``[0, 1]`` with
``2**j`` equal spans, ``m_j = 2**j + 3`` basis functions.  For ``j >= 1`` this
module builds, as sparse matrices,

* the refinement matrix :math:`P^j` (``m_j x m_{j-1}``): :math:`\\Phi^{j-1} = \\Phi^j P^j`
  (midpoint knot insertion);
* the Gram matrix :math:`I^j` (``m_j x m_j``, 7 bands):
  :math:`I^j_{ab} = \\int_0^1 \\phi^j_a \\phi^j_b`;
* the wavelet matrix :math:`Q^j` (``m_j x 2**(j-1)``), the minimal-support
  semi-orthogonal wavelets of Finkelstein & Salesin: :math:`(P^j)^T I^j Q^j = 0`.
  Its interior columns are, up to scale, ``1, -124, 1677, -7904, 18482,
  -24264, 18482, -7904, 1677, -124, 1`` (:data:`FS_INTERIOR_WAVELET`); there
  are three special columns at each end, found here as the smallest windows of
  fine coefficients on which a vector orthogonal to all of :math:`V^{j-1}` exists.

Analysis and synthesis (thesis 1.3, eq. 1.3.1-1.3.3):

.. math::

    (P^T I P)\\, C^{j-1} = P^T I\\, C^j, \\qquad
    (Q^T I Q)\\, D^{j-1} = Q^T I\\, (C^j - P C^{j-1}), \\qquad
    C^j = P C^{j-1} + Q D^{j-1}.

The first makes the coarse curve the L2-best approximation of the fine one.
Every matrix is banded and every solve a banded Cholesky solve
(:func:`scipy.linalg.solveh_banded`): one step costs ``O(m_j)``; no dense
inverse is ever formed.

Levels up to :data:`REFERENCE_LEVEL` are computed directly (quadrature and
small null-space problems); finer levels are assembled from the reference
level's end columns and the interior stencils, which do not depend on ``j``
(knot spacing only scales the Gram matrix).

References
----------
A. Finkelstein, D. H. Salesin, "Multiresolution curves", SIGGRAPH 1994,
doi:10.1145/192161.192270.  E. J. Stollnitz, T. D. DeRose, D. H. Salesin,
"Wavelets for computer graphics: a primer, part 2", IEEE CG&A 15(4), 1995.
L. Chieppa, thesis (2009), sections 1.3 and 4.5.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import scipy.sparse as sp
from numpy.polynomial.legendre import leggauss
from scipy.interpolate import BSpline
from scipy.linalg import cho_solve_banded, cholesky_banded

from .bspline import CurveError, uniform_knots
from .checks import whole_number

__all__ = [
    "FS_INTERIOR_WAVELET",
    "REFERENCE_LEVEL",
    "MAX_LEVEL",
    "n_poles_of_level",
    "level_of_pole_count",
    "refinement_matrix",
    "gram_matrix",
    "wavelet_matrix",
    "analysis_step",
    "synthesis_step",
    "BandedSPD",
]

#: Interior wavelet column of Finkelstein & Salesin (1994), up to scale.
FS_INTERIOR_WAVELET = np.array(
    [1, -124, 1677, -7904, 18482, -24264, 18482, -7904, 1677, -124, 1], dtype=float
)
#: Levels up to this one are computed directly; finer ones are assembled.
REFERENCE_LEVEL = 5
#: Finest level the filter bank accepts (2**24 + 3 poles is already 16 million).
MAX_LEVEL = 24
#: Special (end) columns at each end: of P and Q (their 4th column is already
#: interior), and of I (whose columns 3..5 still meet the end basis functions).
_N_SPECIAL = 3
_N_SPECIAL_GRAM = 6


def n_poles_of_level(j: int) -> int:
    """Number of poles ``2**j + 3`` of level ``j``."""
    return 2**j + 3


def level_of_pole_count(m: int) -> int:
    """The level ``j`` with ``2**j + 3 == m``; a clear error for other counts."""
    k = int(m) - 3
    if k < 1 or (k & (k - 1)) != 0:
        raise CurveError(
            f"the filter bank takes 2**j + 3 poles (4, 5, 7, 11, 19, 35, ...); got {m}"
        )
    j = k.bit_length() - 1
    if j > MAX_LEVEL:
        raise CurveError(f"level {j} is finer than the supported maximum {MAX_LEVEL}")
    return j


def _check_level(j: int, lowest: int = 0) -> int:
    return whole_number(j, "level", lowest, MAX_LEVEL)


def _check_rows(A: np.ndarray, rows: int, what: str) -> None:
    """A clear error for coefficients that do not match the level."""
    shape = np.shape(A)
    if len(shape) not in (1, 2) or shape[0] != rows:
        raise CurveError(f"{what} must have {rows} rows, got an array of shape {shape}")


# --------------------------------------------------------------- direct forms
def _quadrature(j: int, order: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights, ``order`` per span of level ``j``.

    Four nodes integrate the degree-6 products of cubic basis functions exactly.
    """
    g, w = leggauss(order)
    br = np.linspace(0.0, 1.0, 2**j + 1)
    a, b = br[:-1, None], br[1:, None]
    x = ((a + b) / 2 + (b - a) / 2 * g).ravel()
    ww = ((b - a) / 2 * w).ravel()
    return x, ww


def _design(j: int, x: np.ndarray) -> sp.csr_matrix:
    return BSpline.design_matrix(x, uniform_knots(2**j), 3).tocsr()


def _gram_direct(j: int) -> np.ndarray:
    x, w = _quadrature(j)
    B = _design(j, x)
    return (B.T @ sp.diags(w) @ B).toarray()


def _refinement_direct(j: int) -> np.ndarray:
    # Coarse basis functions lie in the fine space: P = I_f^{-1} <phi_f, phi_c>.
    x, w = _quadrature(j)
    Bf, Bc = _design(j, x), _design(j - 1, x)
    G = (Bf.T @ sp.diags(w) @ Bf).toarray()
    M = (Bf.T @ sp.diags(w) @ Bc).toarray()
    P = np.linalg.solve(G, M)
    P[np.abs(P) < 1e-14] = 0.0
    return P


def _null_vector(M: np.ndarray, lo: int, hi: int) -> np.ndarray | None:
    sub = M[:, lo : hi + 1]
    rows = np.abs(sub).max(axis=1) > 0
    sub = sub[rows]
    _, s, vt = np.linalg.svd(sub)
    rank = int(np.sum(s > 1e-11 * s[0])) if s.size else 0
    if hi - lo + 1 - rank < 1:
        return None
    v = vt[-1]
    v[np.abs(v) < 1e-14 * np.abs(v).max()] = 0.0
    return v


def _wavelet_direct(j: int) -> np.ndarray:
    """Minimal-support wavelets: the smallest window per column (see module doc)."""
    P = _refinement_direct(j)
    M = P.T @ _gram_direct(j)
    m, nw = n_poles_of_level(j), 2 ** (j - 1)
    Q = np.zeros((m, nw))
    for k in range((nw + 1) // 2):
        lo = k if k < _N_SPECIAL else 2 * k - _N_SPECIAL
        for hi in range(lo, m):
            v = _null_vector(M, lo, hi)
            if v is not None:
                break
        else:  # pragma: no cover - the spaces always leave room
            raise RuntimeError(f"no wavelet window found for level {j}, column {k}")
        # Unit Euclidean norm, first non-zero entry positive; the right end
        # columns are exact mirrors of the left ones.
        v = v / np.linalg.norm(v)
        Q[lo : hi + 1, k] = v * np.sign(v[np.flatnonzero(v)[0]])
        Q[:, nw - 1 - k] = Q[::-1, k]
    return Q


# ------------------------------------------------------------ assembled forms
def _assemble(
    n_rows: int,
    n_cols: int,
    specials: list[tuple[int, np.ndarray]],
    interior: np.ndarray,
    interior_row0,
) -> sp.csc_matrix:
    """Columns: ``specials`` at the left, their mirrors at the right, the
    ``interior`` stencil in between starting at row ``interior_row0(k)``."""
    rows, cols, vals = [], [], []
    s = len(specials)
    for k, (r0, v) in enumerate(specials):
        r = np.arange(r0, r0 + v.size)
        rows += [r, n_rows - 1 - r]
        cols += [np.full(v.size, k), np.full(v.size, n_cols - 1 - k)]
        vals += [v, v]
    ks = np.arange(s, n_cols - s)
    r = interior_row0(ks)[:, None] + np.arange(interior.size)[None, :]
    rows.append(r.ravel())
    cols.append(np.repeat(ks, interior.size))
    vals.append(np.tile(interior, ks.size))
    return sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(n_rows, n_cols),
    )


def _specials(A: np.ndarray, count: int = _N_SPECIAL) -> list[tuple[int, np.ndarray]]:
    out = []
    for k in range(count):
        nz = np.flatnonzero(A[:, k])
        out.append((int(nz[0]), A[nz[0] : nz[-1] + 1, k].copy()))
    return out


@lru_cache(maxsize=None)
def _reference() -> dict:
    j = REFERENCE_LEVEL
    h = 2.0**-j
    G, P, Q = _gram_direct(j), _refinement_direct(j), _wavelet_direct(j)
    k, g = _N_SPECIAL, _N_SPECIAL_GRAM
    return {
        "gram": (_specials(G / h, g), G[g - 3 : g + 4, g] / h),
        "refine": (_specials(P), P[2 * k - 3 : 2 * k + 2, k]),
        "wavelet": (_specials(Q), FS_INTERIOR_WAVELET / np.linalg.norm(FS_INTERIOR_WAVELET)),
    }


@lru_cache(maxsize=64)
def gram_matrix(j: int) -> sp.csc_matrix:
    """Gram matrix :math:`I^j` of level ``j`` (sparse, symmetric, 7 bands)."""
    j = _check_level(j)
    if j <= REFERENCE_LEVEL:
        return sp.csc_matrix(_gram_direct(j))
    specials, interior = _reference()["gram"]
    h = 2.0**-j
    m = n_poles_of_level(j)
    return _assemble(m, m, [(r, v * h) for r, v in specials], interior * h, lambda k: k - 3)


@lru_cache(maxsize=64)
def refinement_matrix(j: int) -> sp.csc_matrix:
    """Refinement matrix :math:`P^j`, ``(2**j + 3) x (2**(j-1) + 3)``, ``j >= 1``."""
    j = _check_level(j, 1)
    if j <= REFERENCE_LEVEL:
        return sp.csc_matrix(_refinement_direct(j))
    specials, interior = _reference()["refine"]
    return _assemble(
        n_poles_of_level(j), n_poles_of_level(j - 1), specials, interior, lambda k: 2 * k - 3
    )


@lru_cache(maxsize=64)
def wavelet_matrix(j: int) -> sp.csc_matrix:
    """Wavelet matrix :math:`Q^j`, ``(2**j + 3) x 2**(j-1)``, ``j >= 1``."""
    j = _check_level(j, 1)
    if j <= REFERENCE_LEVEL:
        return sp.csc_matrix(_wavelet_direct(j))
    specials, interior = _reference()["wavelet"]
    return _assemble(n_poles_of_level(j), 2 ** (j - 1), specials, interior, lambda k: 2 * k - 3)


# ------------------------------------------------------------ banded solving
class BandedSPD:
    """A symmetric positive definite banded matrix, factored once by Cholesky."""

    def __init__(self, A: sp.spmatrix):
        A = sp.coo_matrix(A)
        upper = A.col >= A.row
        r, c, v = A.row[upper], A.col[upper], A.data[upper]
        u = int((c - r).max()) if r.size else 0
        ab = np.zeros((u + 1, A.shape[0]))
        ab[u + r - c, c] = v
        self.u = u
        self.ab = ab
        self.n = A.shape[0]
        self.matrix = A.tocsr()

        self._cb = cholesky_banded(ab)

    def solve(self, b: np.ndarray) -> np.ndarray:

        return cho_solve_banded((self._cb, False), b)


@lru_cache(maxsize=64)
def coarse_gram_factor(j: int) -> BandedSPD:
    """Cholesky factor of :math:`I^j` (the coarse-side matrix of analysis)."""
    return BandedSPD(gram_matrix(j))


@lru_cache(maxsize=64)
def _detail_operators(j: int) -> tuple[sp.csr_matrix, BandedSPD]:
    Q = wavelet_matrix(j)
    QtI = (Q.T @ gram_matrix(j)).tocsr()
    return QtI, BandedSPD(QtI @ Q)


@lru_cache(maxsize=64)
def _analysis_operator(j: int) -> sp.csr_matrix:
    return (refinement_matrix(j).T @ gram_matrix(j)).tocsr()


def analysis_step(C: np.ndarray, j: int) -> tuple[np.ndarray, np.ndarray]:
    """Level ``j`` poles -> (level ``j - 1`` poles, wavelet details).

    ``C`` has shape ``(2**j + 3, d)``.  The coarse poles are the L2-best
    approximation on level ``j - 1`` (thesis eq. 1.3.1); the details are the
    wavelet coefficients of what is lost (eq. 1.3.2).
    """
    j = _check_level(j, 1)
    _check_rows(C, n_poles_of_level(j), f"level-{j} poles")
    Cc = coarse_gram_factor(j - 1).solve(_analysis_operator(j) @ C)
    QtI, QtIQ = _detail_operators(j)
    D = QtIQ.solve(QtI @ (C - refinement_matrix(j) @ Cc))
    return Cc, D


def synthesis_step(Cc: np.ndarray, D: np.ndarray | None, j: int) -> np.ndarray:
    """(Level ``j - 1`` poles, details) -> level ``j`` poles (eq. 1.3.3).

    ``D = None`` reconstructs without details: the same curve on finer knots.
    """
    j = _check_level(j, 1)
    _check_rows(Cc, n_poles_of_level(j - 1), f"level-{j - 1} poles")
    if D is not None:
        _check_rows(D, 2 ** (j - 1), f"level-{j - 1} details")
    C = refinement_matrix(j) @ Cc
    if D is not None:
        C = C + wavelet_matrix(j) @ D
    return C

