"""Constraints a designer would draw between sketch primitives, and geometry that satisfies them.

Inference (:func:`infer_constraints`), each rule with its own tolerance:

* a join of two primitives is ``"coincident"``, or ``"tangent"`` where their
  directions of travel there differ by less than ``tangent_deg`` (an
  end-to-end tangency, which, as in FreeCAD's Sketcher, includes the
  coincidence: the two vertices meet and the curves share the tangent line);
* ``"horizontal"`` / ``"vertical"``: a line within ``hv_deg`` of an axis;
* ``"parallel"`` / ``"perpendicular"``: two lines within ``parallel_deg`` /
  ``perpendicular_deg`` of that relation;
* ``"equal"`` (radius) and ``"concentric"``: arcs or circles whose radii
  differ by at most ``radius_rel`` of the larger, whose centres are at most
  ``center_rel`` of the larger radius apart.

No redundant set: the direction relations are kept as a spanning forest of the
lines (union-find with the sketch axes as one more node: a relation between
two lines whose directions are already tied, directly or through the axes, is
left out - so a rectangle gets two horizontal and two vertical lines and no
perpendicular, and a rotated one three perpendiculars, not four; a line
parallel or perpendicular to a line on an axis is put on an axis itself, so
the relation reads as horizontal or vertical); equal radii and concentric
centres likewise.  After the geometry has been adjusted, the
set is checked once more the way a sketch solver does: a constraint whose
equations do not raise the rank of the Jacobian of the equations before it
(:func:`redundant_constraints`) is dropped.

Adjustment (:func:`solve_constraints`): the primitives' parameters (line end
points; arc centre, radius and end angles; circle centre and radius; the two
end poles on each side of a free curve) minimise the squared distances of the
segments' samples to their primitives, with the constraints as equations
(constrained Gauss-Newton on the KKT system).  :func:`adjust_sketch` then checks
that every primitive stays within its tolerance of its samples and, where one
does not, drops the inferred constraint on it with the largest misfit before
adjustment, and solves again.

References
----------
L. Chieppa, thesis (2009), ch. 5 (the sketching tool's joins, C0 and C1).
J. C. Owen, "Algebraic solution for geometry from dimensional constraints",
ACM SMA 1991 (the independence of a sketch's constraint equations).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from .bspline import CurveError
from .checks import real_number
from .primitives import Arc, BSpline, Circle, Line

__all__ = [
    "Constraint",
    "Join",
    "CONSTRAINT_TYPES",
    "infer_constraints",
    "solve_constraints",
    "redundant_constraints",
    "adjust_sketch",
    "constraint_error",
    "TANGENT_DEG",
    "HV_DEG",
    "PARALLEL_DEG",
    "PERPENDICULAR_DEG",
    "RADIUS_REL",
    "CENTER_REL",
]

#: A join turning less than this many degrees is tangent.
TANGENT_DEG = 15.0
#: A line within this many degrees of an axis is horizontal / vertical.
HV_DEG = 10.0
#: Two lines within this many degrees of parallel are parallel.
PARALLEL_DEG = 8.0
#: Two lines within this many degrees of a right angle are perpendicular.
PERPENDICULAR_DEG = 12.0
#: Radii within this fraction of the larger one are equal.
RADIUS_REL = 0.1
#: Centres within this fraction of the larger radius are concentric.
CENTER_REL = 0.1

CONSTRAINT_TYPES = ("coincident", "tangent", "horizontal", "vertical", "parallel", "perpendicular",
                    "equal", "concentric")


@dataclass(frozen=True)
class Constraint:
    """One sketch constraint.

    Attributes
    ----------
    type : str
        One of :data:`CONSTRAINT_TYPES`.
    refs : tuple of (int, str or None)
        The primitives (indices into the sketch's list) and, for the point
        constraints, their vertices: ``"start"``, ``"end"`` or ``"center"``.
        ``coincident``/``tangent``: two (index, vertex); ``horizontal``/
        ``vertical``: one line (vertex None); ``parallel``/``perpendicular``:
        two lines; ``equal``: two arcs/circles; ``concentric``: two
        (index, ``"center"``).
    value : float or None
        A dimension, where the type has one (none of the inferred types does).
    """

    type: str
    refs: tuple
    value: float | None = None

    def to_dict(self) -> dict:
        out: dict[str, Any] = {"type": self.type}
        for key, (i, v) in zip(("first", "second"), self.refs):
            out[key] = int(i)
            if v is not None:
                out[key + "_vertex"] = v
        if self.value is not None:
            out["value"] = float(self.value)
        return out

    @property
    def primitives(self) -> tuple[int, ...]:
        return tuple(int(i) for i, _ in self.refs)


@dataclass(frozen=True)
class Join:
    """Where primitive ``first`` (at ``first_vertex``) meets ``second`` (at ``second_vertex``)."""

    first: int
    first_vertex: str
    second: int
    second_vertex: str


# ----------------------------------------------------------- angles


def _angle_between(a: np.ndarray, b: np.ndarray) -> float:
    """Unsigned angle between two vectors, degrees in [0, 180]."""
    c = float(a[0] * b[1] - a[1] * b[0])
    d = float(a @ b)
    return abs(math.degrees(math.atan2(c, d)))


def _line_angle(line: Line) -> float:
    """Direction of a line modulo 180 degrees, in [0, 180)."""
    d = line.direction()
    return math.degrees(math.atan2(d[1], d[0])) % 180.0


def _mod_dist(a: float, period: float) -> float:
    a = a % period
    return min(a, period - a)


class _UnionFind:
    def __init__(self) -> None:
        self.parent: dict[Any, Any] = {}

    def find(self, x: Any) -> Any:
        self.parent.setdefault(x, x)
        while self.parent[x] != x:
            self.parent[x] = self.parent[self.parent[x]]
            x = self.parent[x]
        return x

    def union(self, a: Any, b: Any) -> bool:
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return False
        self.parent[ra] = rb
        return True


def _tangent(p: Any, vertex: str) -> np.ndarray:
    return np.asarray(p.tangent(vertex), float)


def join_turn(prims: Sequence[Any], join: Join) -> float:
    """Turn, in degrees, between the directions of travel at a join.

    For an end meeting a start this is the angle between the two directions
    of travel; a start meeting a start (or an end an end) reverses one of them.
    """
    a = _tangent(prims[join.first], join.first_vertex)
    b = _tangent(prims[join.second], join.second_vertex)
    if (join.first_vertex == "start") == (join.second_vertex == "start"):
        b = -b
    return _angle_between(a, b)


def infer_constraints(
    prims: Sequence[Any],
    joins: Sequence[Join],
    *,
    tangent_deg: float = TANGENT_DEG,
    hv_deg: float = HV_DEG,
    parallel_deg: float = PARALLEL_DEG,
    perpendicular_deg: float = PERPENDICULAR_DEG,
    radius_rel: float = RADIUS_REL,
    center_rel: float = CENTER_REL,
) -> list[Constraint]:
    """The constraints of the module doc, in priority order (joins, axes, line pairs, arcs).

    Parameters
    ----------
    prims : sequence of Line, Arc, Circle, BSpline
    joins : sequence of Join
        Where consecutive primitives meet (the pipeline's joins, the closing
        one of a closed stroke included).
    tangent_deg, hv_deg, parallel_deg, perpendicular_deg : float
        Angle tolerances in degrees, in [0, 90].
    radius_rel, center_rel : float
        Relative tolerances, >= 0.
    """
    tangent_deg = real_number(tangent_deg, "tangent_deg", 0.0, 90.0)
    hv_deg = real_number(hv_deg, "hv_deg", 0.0, 45.0)
    parallel_deg = real_number(parallel_deg, "parallel_deg", 0.0, 90.0)
    perpendicular_deg = real_number(perpendicular_deg, "perpendicular_deg", 0.0, 90.0)
    radius_rel = real_number(radius_rel, "radius_rel", 0.0)
    center_rel = real_number(center_rel, "center_rel", 0.0)
    out: list[Constraint] = []
    joined = set()
    for j in joins:
        kind = "tangent" if join_turn(prims, j) < tangent_deg else "coincident"
        out.append(Constraint(kind, ((j.first, j.first_vertex), (j.second, j.second_vertex))))
        joined.add(frozenset((j.first, j.second)))
    lines = [i for i, p in enumerate(prims) if isinstance(p, Line) and p.length > 0]
    ang = {i: _line_angle(prims[i]) for i in lines}
    uf = _UnionFind()
    axes = "axes"
    axis_rel = []
    for i in lines:
        dh = _mod_dist(ang[i], 180.0)
        dv = abs(ang[i] - 90.0)
        if dh <= hv_deg:
            axis_rel.append((dh, Constraint("horizontal", ((i, None),))))
        elif dv <= hv_deg:
            axis_rel.append((dv, Constraint("vertical", ((i, None),))))
    for _, c in sorted(axis_rel, key=lambda t: t[0]):
        if uf.union(c.refs[0][0], axes):
            out.append(c)
    pairs = []
    for a in range(len(lines)):
        for b in range(a + 1, len(lines)):
            i, k = lines[a], lines[b]
            diff = _mod_dist(ang[i] - ang[k], 180.0)
            if diff <= parallel_deg:
                pairs.append((diff / max(parallel_deg, 1e-12), Constraint("parallel", ((i, None), (k, None)))))
            elif abs(diff - 90.0) <= perpendicular_deg:
                pairs.append((abs(diff - 90.0) / max(perpendicular_deg, 1e-12),
                              Constraint("perpendicular", ((i, None), (k, None)))))
    # a join's two lines first (a designer's right angle at a corner), then by misfit
    pairs.sort(key=lambda t: (frozenset(t[1].primitives) not in joined, t[0]))
    for _, c in pairs:
        i, k = c.primitives
        gi, gk = uf.find(i) == uf.find(axes), uf.find(k) == uf.find(axes)
        if not uf.union(i, k):
            continue
        if gi != gk:  # tied to a line on an axis: the other line is on an axis as well
            free = k if gi else i
            near_h = _mod_dist(ang[free], 180.0) <= 45.0
            c = Constraint("horizontal" if near_h else "vertical", ((free, None),))
        out.append(c)
    round_ = [i for i, p in enumerate(prims) if isinstance(p, (Arc, Circle))]
    uf_r, uf_c = _UnionFind(), _UnionFind()
    cand = []
    for a in range(len(round_)):
        for b in range(a + 1, len(round_)):
            i, k = round_[a], round_[b]
            pi, pk = prims[i], prims[k]
            rmax = max(pi.radius, pk.radius)
            dc = float(np.hypot(*(np.asarray(pi.center) - np.asarray(pk.center))))
            dr = abs(pi.radius - pk.radius)
            adjacent = frozenset((i, k)) in joined
            if dc <= center_rel * rmax and not adjacent:
                cand.append((dc / rmax, Constraint("concentric", ((i, "center"), (k, "center")))))
            if dr <= radius_rel * rmax and not (adjacent and dc <= center_rel * rmax):
                cand.append((dr / rmax, Constraint("equal", ((i, None), (k, None)))))
    for _, c in sorted(cand, key=lambda t: t[0]):
        uf = uf_c if c.type == "concentric" else uf_r
        if uf.union(*c.primitives):
            out.append(c)
    return out


# ----------------------------------------------------------- parameters


class _Layout:
    """The primitives' variables as one vector, and their vertices / directions from it."""

    def __init__(self, prims: Sequence[Any]):
        self.prims = list(prims)
        self.slices: list[slice] = []
        x: list[float] = []
        for p in self.prims:
            start = len(x)
            if isinstance(p, Line):
                x += [*p.p0, *p.p1]
            elif isinstance(p, Arc):
                x += [*p.center, p.radius, p.start_angle, p.end_angle]
            elif isinstance(p, Circle):
                x += [*p.center, p.radius]
            elif isinstance(p, BSpline):
                P = np.asarray(p.curve.poles, float)
                x += [*P[0], *P[1], *P[-2], *P[-1]]
            else:
                raise CurveError(f"not a sketch primitive: {type(p).__name__}")
            self.slices.append(slice(start, len(x)))
        self.x0 = np.array(x, dtype=float)

    def var(self, x: np.ndarray, i: int) -> np.ndarray:
        return x[self.slices[i]]

    def vertex(self, x: np.ndarray, i: int, name: str) -> np.ndarray:
        p, v = self.prims[i], self.var(x, i)
        if isinstance(p, Line):
            return v[0:2] if name == "start" else v[2:4]
        if isinstance(p, Arc):
            if name == "center":
                return v[0:2]
            a = v[3] if name == "start" else v[4]
            return v[0:2] + v[2] * np.array([math.cos(a), math.sin(a)])
        if isinstance(p, Circle):
            return v[0:2]
        return v[0:2] if name == "start" else v[6:8]

    def tangent(self, x: np.ndarray, i: int, name: str) -> np.ndarray:
        p, v = self.prims[i], self.var(x, i)
        if isinstance(p, Line):
            d = v[2:4] - v[0:2]
        elif isinstance(p, Arc):
            a = v[3] if name == "start" else v[4]
            s = 1.0 if p.ccw else -1.0
            d = s * np.array([-math.sin(a), math.cos(a)])
        elif isinstance(p, BSpline):
            d = v[2:4] - v[0:2] if name == "start" else v[6:8] - v[4:6]
        else:
            raise CurveError("a circle has no end tangent")
        n = math.hypot(d[0], d[1])
        return d / n if n > 0 else d

    def radius(self, x: np.ndarray, i: int) -> float:
        return float(self.var(x, i)[2])

    def build(self, x: np.ndarray) -> list[Any]:
        out = []
        for i, p in enumerate(self.prims):
            v = self.var(x, i)
            if isinstance(p, Line):
                out.append(Line(v[0:2].copy(), v[2:4].copy()))
            elif isinstance(p, Arc):
                a0, a1, r = float(v[3]), float(v[4]), float(v[2])
                if r < 0:  # the same points with a positive radius: both angles turned by pi
                    a0, a1, r = a0 + math.pi, a1 + math.pi, -r
                out.append(Arc(v[0:2].copy(), r, a0, a0 + _arc_sweep(a0, a1, p.ccw), p.ccw))
            elif isinstance(p, Circle):
                out.append(Circle(v[0:2].copy(), float(abs(v[2]))))
            else:
                P = np.array(p.curve.poles, dtype=float)
                P[0], P[1], P[-2], P[-1] = v[0:2], v[2:4], v[4:6], v[6:8]
                if len(P) == 3:
                    P[1] = v[2:4]
                out.append(BSpline(p.curve.with_poles(P), p.closed, p.periodic_poles))
        return out


def _equations(lay: _Layout, c: Constraint, x: np.ndarray) -> np.ndarray:
    (i, vi), *rest = c.refs
    if c.type in ("coincident", "tangent", "concentric"):
        k, vk = rest[0]
        e = lay.vertex(x, i, vi) - lay.vertex(x, k, vk)
        if c.type == "tangent":
            a, b = lay.tangent(x, i, vi), lay.tangent(x, k, vk)
            e = np.r_[e, a[0] * b[1] - a[1] * b[0]]
        return e
    if c.type in ("horizontal", "vertical"):
        d = lay.vertex(x, i, "end") - lay.vertex(x, i, "start")
        n = math.hypot(d[0], d[1]) or 1.0
        return np.array([d[1] / n if c.type == "horizontal" else d[0] / n])
    if c.type in ("parallel", "perpendicular"):
        k = rest[0][0]
        a, b = lay.tangent(x, i, "start"), lay.tangent(x, k, "start")
        return np.array([a[0] * b[1] - a[1] * b[0] if c.type == "parallel" else a @ b])
    if c.type == "equal":
        return np.array([lay.radius(x, i) - lay.radius(x, rest[0][0])])
    raise CurveError(f"unknown constraint type {c.type!r}; the types are {', '.join(CONSTRAINT_TYPES)}")


def constraint_error(prims: Sequence[Any], c: Constraint) -> float:
    """Largest absolute value of the constraint's equations on the given geometry
    (lengths for point constraints, sines/cosines for directions, a length for radii)."""
    lay = _Layout(prims)
    return float(np.abs(_equations(lay, c, lay.x0)).max())


def _all_equations(lay: _Layout, cons: Sequence[Constraint], x: np.ndarray) -> np.ndarray:
    if not cons:
        return np.zeros(0)
    return np.concatenate([_equations(lay, c, x) for c in cons])


def _jacobian(f, x: np.ndarray, h: float = 1e-7) -> np.ndarray:
    f0 = f(x)
    J = np.zeros((f0.size, x.size))
    for j in range(x.size):
        e = np.zeros_like(x)
        e[j] = h
        J[:, j] = (f(x + e) - f(x - e)) / (2 * e[j])
    return J


def redundant_constraints(prims: Sequence[Any], cons: Sequence[Constraint], rel_tol: float = 1e-6) -> list[int]:
    """Indices of the constraints whose equations are dependent on those before them.

    The geometry should be of size about 1 (the pipeline works on the stroke
    scaled to a unit diagonal).  The Jacobian of the equations (in
    :func:`solve_constraints`'s variables) is
    built up constraint by constraint; one that does not raise its numerical
    rank by its number of equations (singular values below ``rel_tol`` of the
    largest) is redundant on this geometry.
    """
    lay = _Layout(prims)
    rows: list[np.ndarray] = []
    rank = 0
    out = []
    for n, c in enumerate(cons):
        J = _jacobian(lambda x: _equations(lay, c, x), lay.x0)
        trial = np.vstack(rows + [J]) if rows else J
        s = np.linalg.svd(trial, compute_uv=False)
        r = int(np.sum(s > rel_tol * max(1.0, float(s[0])))) if s.size else 0
        if r < rank + J.shape[0]:
            out.append(n)
            continue
        rows.append(J)
        rank = r
    return out


def _arc_sweep(a0: float, a1: float, ccw: bool) -> float:
    """The signed sweep from ``a0`` to ``a1`` going ``ccw`` (or not), of magnitude in (0, 2 pi]:
    what the two end angles mean whatever multiples of 2 pi the solver adds to them."""
    w = (a1 - a0) if ccw else (a0 - a1)
    w = math.fmod(w, 2 * math.pi)
    if w <= 0:
        w += 2 * math.pi
    return w if ccw else -w


def _arc_residuals(v: np.ndarray, ccw: bool, F: np.ndarray) -> np.ndarray:
    """Distances of the samples ``F`` to the arc of variables ``v`` (centre, radius, end angles):
    radial where a sample lies within the sweep, else to the nearer end point (as
    :meth:`sketchwb_core.primitives.Arc.distances`), so that an arc cannot shrink or turn away
    from its samples while its circle stays on them."""
    c = v[0:2]
    V = F - c
    radial = np.hypot(V[:, 0], V[:, 1]) - v[2]
    w = _arc_sweep(float(v[3]), float(v[4]), ccw)
    lo = float(v[3]) if ccw else float(v[4])
    rel = np.mod(np.arctan2(V[:, 1], V[:, 0]) - lo, 2 * math.pi)
    out = rel > abs(w)
    if not out.any():
        return radial
    ps = c + v[2] * np.array([math.cos(v[3]), math.sin(v[3])])
    pe = c + v[2] * np.array([math.cos(v[4]), math.sin(v[4])])
    ends = np.minimum(np.hypot(*(F - ps).T), np.hypot(*(F - pe).T))
    return np.where(out, ends, radial)


def _prim_residuals(p: Any, v: np.ndarray, v0: np.ndarray, F: np.ndarray, sigma: float) -> np.ndarray:
    """Residuals of one primitive (variables ``v``, starting values ``v0``) to its samples ``F``, over ``sigma``.

    Lines: perpendicular distances; arcs and circles: radial distances; a free
    curve: its moved poles' displacements (its shape is kept).  A weak pull
    towards the starting values fixes what the samples leave free (where the
    end points of a line slide along it).
    """
    if isinstance(p, Line):
        d = v[2:4] - v[0:2]
        n = math.hypot(d[0], d[1]) or 1.0
        return np.r_[((F[:, 0] - v[0]) * d[1] - (F[:, 1] - v[1]) * d[0]) / n / sigma, 1e-2 * (v - v0) / sigma]
    if isinstance(p, Circle):
        return (np.hypot(F[:, 0] - v[0], F[:, 1] - v[1]) - v[2]) / sigma
    if isinstance(p, Arc):
        r = (np.hypot(F[:, 0] - v[0], F[:, 1] - v[1]) - v[2]) / sigma
        return np.r_[r, np.sqrt(max(len(F), 1) / 4.0) * v[2] * (v[3:5] - v0[3:5]) / sigma]
    return np.sqrt(max(len(F), 1) / 4.0) * (v - v0) / sigma


def _data_residuals(lay: _Layout, samples: Sequence[np.ndarray], sigma: float, x: np.ndarray) -> np.ndarray:
    res = [_prim_residuals(p, lay.var(x, i), lay.var(lay.x0, i), samples[i], sigma) for i, p in enumerate(lay.prims)]
    return np.concatenate(res) if res else np.zeros(0)


def _blocks(lay: _Layout, samples: Sequence[np.ndarray], sigma: float, x: np.ndarray, h: float = 1e-7):
    """Gauss-Newton normal matrix and gradient, built primitive by primitive (each residual block
    depends on its own primitive's variables only)."""
    n = x.size
    H = np.zeros((n, n))
    grad = np.zeros(n)
    cost = 0.0
    for i, p in enumerate(lay.prims):
        sl = lay.slices[i]
        v0 = lay.x0[sl]

        def f(v: np.ndarray) -> np.ndarray:
            return _prim_residuals(p, v, v0, samples[i], sigma)

        v = x[sl]
        r = f(v)
        J = _jacobian(f, v, h)
        H[sl, sl] = J.T @ J
        grad[sl] = J.T @ r
        cost += float(r @ r)
    return H, grad, cost


def _constraint_jacobian(lay: _Layout, cons: Sequence[Constraint], x: np.ndarray, h: float = 1e-7) -> np.ndarray:
    """Jacobian of the constraint equations, each differentiated over its own primitives' variables only."""
    rows = []
    for c in cons:
        idx = np.concatenate([np.arange(lay.slices[i].start, lay.slices[i].stop) for i in sorted(set(c.primitives))])
        e0 = _equations(lay, c, x)
        J = np.zeros((e0.size, x.size))
        for j in idx:
            d = np.zeros_like(x)
            d[j] = h
            J[:, j] = (_equations(lay, c, x + d) - _equations(lay, c, x - d)) / (2 * h)
        rows.append(J)
    return np.vstack(rows) if rows else np.zeros((0, x.size))


def solve_constraints(
    prims: Sequence[Any], samples: Sequence[np.ndarray], cons: Sequence[Constraint], sigma: float,
    max_iter: int = 30,
) -> tuple[list[Any], bool]:
    """Adjust the primitives to satisfy ``cons`` while staying close to their samples.

    Constrained Gauss-Newton: each step solves the linearised problem
    :math:`\\min \\lVert r + J\\,\\delta\\rVert^2` subject to :math:`g + G\\,\\delta = 0`
    (the KKT system, by least squares, so that dependent equations do no harm),
    with :math:`r` the samples' residuals over ``sigma`` (:func:`_prim_residuals`)
    and :math:`g` the constraint equations, at most ``max_iter`` steps, until the
    cost stops falling; then minimum-norm Newton steps on :math:`g` alone bring
    the equations to rounding level.  Returns ``(primitives, converged)``;
    ``converged`` is False when an equation stays above 1e-9 of the size of the
    samples.  ``samples[i]`` are the points primitive ``i`` was fitted on; the
    geometry should be of size about 1.
    """
    lay = _Layout(prims)
    if not cons:
        return list(prims), True
    allF = np.concatenate([np.asarray(s, float) for s in samples if len(s)]) if len(samples) else np.zeros((0, 2))
    size = float(np.ptp(allF, axis=0).max()) if len(allF) else max(1.0, float(np.abs(lay.x0).max()))
    size = size or 1.0

    def eqs(x: np.ndarray) -> np.ndarray:
        return _all_equations(lay, cons, x)

    x = lay.x0.copy()
    n = x.size
    last = math.inf
    for _ in range(max_iter):
        H, grad, cost = _blocks(lay, samples, sigma, x)
        g = eqs(x)
        G = _constraint_jacobian(lay, cons, x)
        H += 1e-12 * (np.trace(H) / n + 1e-300) * np.eye(n)
        K = np.block([[H, G.T], [G, np.zeros((G.shape[0], G.shape[0]))]])
        step = np.linalg.lstsq(K, -np.r_[grad, g], rcond=1e-13)[0][:n]
        if not np.all(np.isfinite(step)):
            break
        x = x + step
        small = float(np.abs(step).max()) <= 1e-7 * size
        if small or (float(np.abs(g).max()) <= 1e-9 * size and abs(last - cost) <= 1e-10 * max(cost, 1.0)):
            break
        last = cost
    for _ in range(20):  # then onto the constraints exactly: minimum-norm Newton steps on g alone
        g = eqs(x)
        if not np.all(np.isfinite(g)) or float(np.abs(g).max()) <= 1e-13 * size:
            break
        x = x - np.linalg.lstsq(_constraint_jacobian(lay, cons, x), g, rcond=1e-10)[0]
    g = eqs(x)
    ok = bool(np.all(np.isfinite(x)) and float(np.abs(g).max()) <= 1e-9 * size)
    return lay.build(x), ok


@dataclass
class Adjusted:
    """Result of :func:`adjust_sketch`."""

    primitives: list
    constraints: list
    dropped: list = field(default_factory=list)
    within_tolerance: bool = True
    max_residuals: list = field(default_factory=list)


def adjust_sketch(
    prims: Sequence[Any],
    samples: Sequence[np.ndarray],
    cons: Sequence[Constraint],
    tol: float,
    sigma: float,
    limits: Sequence[float] | None = None,
) -> Adjusted:
    """Solve, check each primitive against ``limits`` (default ``tol``), drop what breaks it, solve again.

    Join constraints (coincident, tangent) are kept, a tangent becoming a
    coincidence only when nothing else is left to drop; the inferred relations
    (axes, line pairs, radii, centres) go first, the one with the largest
    misfit on the unadjusted geometry first.  The loop is bounded by the
    number of constraints.  Redundant constraints on the adjusted geometry are
    dropped as well (:func:`redundant_constraints`).
    """
    prims = list(prims)
    lim = list(limits) if limits is not None else [tol] * len(prims)
    cons = list(cons)
    dropped: list[Constraint] = []
    misfit = {id(c): constraint_error(prims, c) for c in cons}
    out, maxres = prims, [0.0] * len(prims)
    for _ in range(len(cons) + 2):
        out, ok = solve_constraints(prims, samples, cons, sigma)
        maxres = [float(q.distances(np.asarray(F, float)).max()) if len(F) else 0.0 for q, F in zip(out, samples)]
        bad = [i for i, (m, L) in enumerate(zip(maxres, lim)) if m > L]
        if ok and not bad:
            break
        suspects = bad if bad else list(range(len(prims)))
        soft = [c for c in cons if c.type not in ("coincident", "tangent") and set(c.primitives) & set(suspects)]
        if not soft:
            soft = [c for c in cons if c.type not in ("coincident", "tangent")]
        if soft:
            worst = max(soft, key=lambda c: misfit.get(id(c), 0.0))
        else:
            tang = [c for c in cons if c.type == "tangent" and set(c.primitives) & set(suspects)] or \
                   [c for c in cons if c.type == "tangent"]
            if not tang:
                break
            worst = tang[0]
            cons.insert(cons.index(worst), Constraint("coincident", worst.refs))
        cons.remove(worst)
        dropped.append(worst)
    red = redundant_constraints(out, cons)
    for n in reversed(red):
        dropped.append(cons.pop(n))
    maxres = [float(q.distances(np.asarray(F, float)).max()) if len(F) else 0.0 for q, F in zip(out, samples)]
    within = all(m <= L * (1 + 1e-9) for m, L in zip(maxres, lim))
    return Adjusted(out, cons, dropped, within, maxres)
