"""Curvature plot: curvature against arc length for curves (matplotlib, PNG bytes).

Plane curves (all in one plane) get the signed curvature (sign from the
plane's normal, fitted by SVD of the points); others the unsigned curvature.
Joins between consecutive curves are marked with dotted lines: a jump there
is a curvature discontinuity (a C1 join), a sign change an inflection.
matplotlib is imported when a plot is made (a bare Figure, rendered by Agg; no pyplot, no window).
"""

from __future__ import annotations

import io
from typing import Sequence

import numpy as np

__all__ = ["curvature_series", "plot_png", "SAMPLES"]

SAMPLES = 400


def curvature_series(curves: Sequence, samples: int = SAMPLES) -> tuple[list, list, bool]:
    """Per curve: arc lengths (continuing from the previous curve) and curvature;
    and whether the curvature is signed."""
    from sketchwb_core.curvature import arc_length, curvature_vector

    P = np.vstack([np.asarray(c(np.linspace(*c.domain, 50)))[:, :3] for c in curves])
    if P.shape[1] == 2:
        P = np.c_[P, np.zeros(P.shape[0])]
    Q = P - P.mean(axis=0)
    _, sv, vt = np.linalg.svd(Q, full_matrices=False)
    normal = vt[-1]
    planar = sv[-1] <= 1e-9 * max(sv[0], 1e-300)
    s_all, k_all = [], []
    offset = 0.0
    for c in curves:
        u = np.linspace(*c.domain, samples)
        kN = curvature_vector(c, u)
        k = np.linalg.norm(kN, axis=1)
        if planar:
            d1 = np.asarray(c(u, 1))
            d2 = np.asarray(c(u, 2))
            if d1.shape[1] == 2:
                d1, d2 = np.c_[d1, np.zeros(len(u))], np.c_[d2, np.zeros(len(u))]
            k = k * np.sign(np.cross(d1, d2) @ normal)
        s = arc_length(c, u)
        s_all.append(offset + s)
        k_all.append(k)
        offset += float(s[-1])
    return s_all, k_all, bool(planar)


def plot_png(curves: Sequence, title: str = "", width_px: int = 380, height_px: int = 240) -> bytes:
    """The plot as PNG bytes."""
    from matplotlib.figure import Figure  # no pyplot: FreeCAD's own backend choice is left alone

    s_all, k_all, signed = curvature_series(curves)
    dpi = 100
    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
    ax = fig.add_subplot(1, 1, 1)
    for i, (s, k) in enumerate(zip(s_all, k_all)):
        ax.plot(s, k, color="#8c59d9" if i % 2 == 0 else "#d91a73", lw=1.4)
        if i:
            ax.axvline(s[0], color="0.5", ls=":", lw=0.8)
    ax.axhline(0.0, color="0.3", lw=0.6)
    ax.set_xlabel("arc length (mm)", fontsize=8)
    ax.set_ylabel("signed curvature (1/mm)" if signed else "curvature (1/mm)", fontsize=8)
    ax.tick_params(labelsize=7)
    if title:
        ax.set_title(title, fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    return buf.getvalue()
