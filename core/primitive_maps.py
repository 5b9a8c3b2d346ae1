"""Rigid maps of sketch primitives: lines, arcs, circles and free curves moved into another plane frame.

A stroke is sketched in its own plane coordinates; a Sketcher sketch that is
attached to a face, or sits in a Body, has coordinates of its own.  The two are
related by a rigid map of the plane, ``x -> A x + o`` with ``A`` orthogonal.
Lines, circles and B-spline poles map point by point (exact: an affine map
commutes with the B-spline basis); an arc keeps its radius, its end points map,
its angles are measured again from the mapped centre, and its sense of turning
flips where ``det A < 0`` (a mirror, such as the y-down screen frame to a y-up
sketch).

References
----------
L. Piegl, W. Tiller, *The NURBS Book*, 2nd ed., 1997, 4.3 (affine invariance).
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from .bspline import BSplineCurve, CurveError
from .primitives import Arc, BSpline, Circle, Line

__all__ = ["rigid_map", "map_primitive", "map_primitives"]

#: How far from orthogonal the 2 x 2 matrix of a rigid map may be.
ORTHOGONAL_TOL = 1e-9


def rigid_map(A: Any, offset: Any) -> tuple[np.ndarray, np.ndarray]:
    """Check and return ``(A, o)`` of the plane map ``x -> A x + o`` (``A`` orthogonal, 2 x 2)."""
    A = np.asarray(A, dtype=float)
    o = np.asarray(offset, dtype=float).reshape(-1)
    if A.shape != (2, 2) or o.shape != (2,) or not (np.all(np.isfinite(A)) and np.all(np.isfinite(o))):
        raise CurveError("a plane map needs a finite 2 x 2 matrix and a finite 2-vector offset")
    if np.max(np.abs(A.T @ A - np.eye(2))) > ORTHOGONAL_TOL:
        raise CurveError("the plane map is not rigid (its matrix is not orthogonal)")
    return A, o


def _angle(v: np.ndarray) -> float:
    return math.atan2(float(v[1]), float(v[0]))


def map_primitive(p: Any, A: Any, offset: Any) -> Any:
    """``p`` (:class:`~sketchwb_core.primitives.Line`, ``Arc``, ``Circle`` or ``BSpline``) under ``x -> A x + o``."""
    A, o = rigid_map(A, offset)

    def pt(x):
        return A @ np.asarray(x, dtype=float) + o

    if isinstance(p, Line):
        return Line(pt(p.p0), pt(p.p1))
    if isinstance(p, Circle):
        return Circle(pt(p.center), float(p.radius))
    if isinstance(p, Arc):
        c = pt(p.center)
        a0 = _angle(pt(p.vertex("start")) - c)
        mirror = np.linalg.det(A) < 0
        sweep = -p.sweep if mirror else p.sweep  # angles turn the other way in a mirror
        return Arc(c, float(p.radius), a0, a0 + sweep, bool(p.ccw) != bool(mirror))
    if isinstance(p, BSpline):
        c = p.curve
        curve = BSplineCurve(c.degree, np.array(c.knots), np.asarray(c.poles, float) @ A.T + o,
                             None if c.weights is None else np.array(c.weights))
        per = None if p.periodic_poles is None else np.asarray(p.periodic_poles, float) @ A.T + o
        return BSpline(curve, p.closed, per)
    raise CurveError(f"not a sketch primitive: {type(p).__name__}")


def map_primitives(prims: Sequence[Any], A: Any, offset: Any) -> list:
    """Every primitive of ``prims`` under the same rigid map (constraints are unchanged by it)."""
    return [map_primitive(p, A, offset) for p in prims]
