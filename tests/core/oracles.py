"""Independent reference computations for the tests (no project code, no scipy BSpline)."""

from __future__ import annotations

import numpy as np


def cox_de_boor(t: np.ndarray, p: int, x: np.ndarray) -> np.ndarray:
    """Dense B-spline basis matrix ``(len(x), len(t) - p - 1)`` by the Cox-de Boor
    recursion; the right end of the domain belongs to the last span."""
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    n = len(t) - p - 1
    right = t[-1]
    N = np.zeros((x.size, len(t) - 1))
    for i in range(len(t) - 1):
        if t[i] < t[i + 1]:
            inside = (x >= t[i]) & (x < t[i + 1])
            if t[i + 1] == right:
                inside |= x == right
            N[:, i] = inside
    for k in range(1, p + 1):
        M = np.zeros((x.size, len(t) - 1 - k))
        for i in range(len(t) - 1 - k):
            a = t[i + k] - t[i]
            b = t[i + k + 1] - t[i + 1]
            if a > 0:
                M[:, i] += (x - t[i]) / a * N[:, i]
            if b > 0:
                M[:, i] += (t[i + k + 1] - x) / b * N[:, i + 1]
        N = M
    return N[:, :n]


def cox_de_boor_derivative(t: np.ndarray, p: int, x: np.ndarray, nu: int) -> np.ndarray:
    """Basis derivatives by the textbook recursion
    N'_{i,p} = p (N_{i,p-1} / (t_{i+p} - t_i) - N_{i+1,p-1} / (t_{i+p+1} - t_{i+1}))."""
    t = np.asarray(t, float)
    x = np.atleast_1d(np.asarray(x, float))
    if nu == 0:
        return cox_de_boor(t, p, x)
    lower = cox_de_boor_derivative(t, p - 1, x, nu - 1)  # n + 1 functions of degree p - 1
    n = len(t) - p - 1
    out = np.zeros((x.size, n))
    for i in range(n):
        a = t[i + p] - t[i]
        b = t[i + p + 1] - t[i + 1]
        if a > 0:
            out[:, i] += p * lower[:, i] / a
        if b > 0:
            out[:, i] -= p * lower[:, i + 1] / b
    return out


def gauss_nodes(breaks: np.ndarray, order: int = 10) -> tuple[np.ndarray, np.ndarray]:
    g, w = np.polynomial.legendre.leggauss(order)
    br = np.unique(breaks)
    a, b = br[:-1, None], br[1:, None]
    return ((a + b) / 2 + (b - a) / 2 * g).ravel(), ((b - a) / 2 * w).ravel()


def uniform_level_knots(j: int) -> np.ndarray:
    return np.r_[[0.0] * 3, np.linspace(0, 1, 2**j + 1), [1.0] * 3]


def dense_projection(fvals: np.ndarray, x: np.ndarray, w: np.ndarray, j: int,
                     left: np.ndarray | None = None, right: np.ndarray | None = None) -> np.ndarray:
    """L2-best level-j poles for samples ``fvals`` at quadrature ``(x, w)``; with
    ``left``/``right`` (derivatives 0..r at 0 and 1) solved as an equality-
    constrained least-squares problem through its KKT system."""
    t = uniform_level_knots(j)
    B = cox_de_boor(t, 3, x)
    G = B.T @ (w[:, None] * B)
    rhs = B.T @ (w[:, None] * fvals)
    if left is None:
        return np.linalg.solve(G, rhs)
    r = left.shape[0] - 1
    rows = []
    vals = []
    for d in range(r + 1):
        rows.append(cox_de_boor_derivative(t, 3, np.array([0.0]), d)[0])
        vals.append(left[d])
        rows.append(cox_de_boor_derivative(t, 3, np.array([1.0]), d)[0])
        vals.append(right[d])
    A = np.array(rows)
    m = G.shape[0]
    K = np.block([[G, A.T], [A, np.zeros((A.shape[0], A.shape[0]))]])
    sol = np.linalg.lstsq(K, np.vstack([rhs, np.array(vals)]), rcond=None)[0]
    return sol[:m]


def polyline_hausdorff(a, b, n: int = 6001, fine: int = 60001) -> float:
    """Brute-force two-sided distance: ``n`` samples of each curve against a fine polyline
    (segments, not only vertices) of ``fine`` samples of the other."""
    from scipy.spatial import cKDTree

    out = 0.0
    for c, o in ((a, b), (b, a)):
        P = c(np.linspace(*c.domain, n))
        Y = o(np.linspace(*o.domain, fine))
        _, idx = cKDTree(Y).query(P)
        best = np.linalg.norm(P - Y[idx], axis=1)
        for lo in (np.clip(idx - 1, 0, fine - 2), np.clip(idx, 0, fine - 2)):
            A, D = Y[lo], Y[lo + 1] - Y[lo]
            s = np.clip(np.einsum("ij,ij->i", P - A, D) / np.einsum("ij,ij->i", D, D), 0, 1)
            best = np.minimum(best, np.linalg.norm(P - A - s[:, None] * D, axis=1))
        out = max(out, float(best.max()))
    return out
