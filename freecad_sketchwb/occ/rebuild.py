"""Rebuilding edges in shapes: a new 3-D curve on an old edge's vertices, with pcurves.

:func:`rebuild_edge` makes the replacement of one edge of a shape: the new 3-D
curve on the old vertices, a same-parameter pcurve on each face (exact on
planes; elsewhere a least-squares cubic through the foot points of dense
samples, projected starting from the old pcurve so that periodic surfaces stay
on the old branch), the edge's tolerance raised to the measured distance
between the 3-D curve and each pcurve on its surface; it also measures the
geometric distance of the new curve from each surface
(:func:`surface_distances`).  :func:`replace_edges` rebuilds the shape around
a set of new edges (``BRepTools_ReShape``: faces keep their surfaces, located
shapes stay in place); :func:`faces_after` rebuilds single faces to check them
one by one, and :func:`new_edges_of_faces` finds the new edges on given faces.

:func:`edge_gap` measures what an edge tolerance must cover (the distance
between the 3-D curve and the surface along the pcurve),
:func:`edge_surface_distance` the geometric distance of an edge from its
faces' surfaces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from OCP.Adaptor3d import Adaptor3d_CurveOnSurface
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
from OCP.BRepLib import BRepLib_ValidateEdge
from OCP.BRepTools import BRepTools_ReShape
from OCP.Geom import Geom_BSplineCurve, Geom_Curve, Geom_Plane, Geom_RectangularTrimmedSurface
from OCP.Geom2dAdaptor import Geom2dAdaptor_Curve
from OCP.Geom2d import Geom2d_BSplineCurve
from OCP.GeomAdaptor import GeomAdaptor_Curve, GeomAdaptor_Surface
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec2d
from OCP.ShapeAnalysis import ShapeAnalysis_Surface
from OCP.ShapeFix import ShapeFix_Edge
from OCP.TColgp import TColgp_Array1OfPnt2d
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS, TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from OCP.TopTools import TopTools_IndexedMapOfShape

from sketchwb_core.bspline import BSplineCurve, CurveError

from .curves import as_topods_edge, curve_points, edge_geometry, int_array, real_array, to_geometry
from .topology import require_shape

__all__ = [
    "RebuiltEdge",
    "PCURVE_SUBDIVISIONS",
    "PCURVE_SAMPLES_PER_SPAN",
    "PCURVE_MAX_SPANS",
    "rebuild_edge",
    "replace_edges",
    "faces_after",
    "new_edges_of_faces",
    "edge_gap",
    "edge_surface_distance",
    "surface_distances",
]

#: Pcurves of rebuilt edges: each knot span of the new curve is cut into
#: :data:`PCURVE_SUBDIVISIONS` spans of the pcurve, with
#: :data:`PCURVE_SAMPLES_PER_SPAN` foot points inside each.
PCURVE_SUBDIVISIONS = 4
PCURVE_SAMPLES_PER_SPAN = 6
#: Subdivisions are reduced to keep a pcurve within this many spans (one per knot span at least).
PCURVE_MAX_SPANS = 4000


@dataclass(frozen=True)
class RebuiltEdge:
    """A replacement edge made by :func:`rebuild_edge`.

    ``gap`` is the largest distance, over samples and faces, between the 3-D
    curve and the face's surface along the pcurve (what OpenCASCADE's edge
    tolerance bounds); ``tolerance`` the edge tolerance set;
    ``surface_distance`` the largest geometric distance of the 3-D curve from
    the faces' surfaces (at the samples).
    """

    edge: TopoDS_Edge
    gap: float
    tolerance: float
    surface_distance: float = 0.0


def _samples(geom: Geom_BSplineCurve, n_min: int = 64) -> np.ndarray:
    a, b = geom.FirstParameter(), geom.LastParameter()
    n = int(min(4000, max(n_min, 8 * geom.NbKnots() * max(geom.Degree(), 1))))
    return np.linspace(a, b, n)


def _gap_on_surface(c3: Geom_Curve, pc: Any, surf: Any, a: float, b: float, params: np.ndarray) -> float:
    """:math:`\\max_u \\lVert C(u) - S(c(u)) \\rVert` on ``[a, b]``: the larger of the
    samples at ``params`` and OpenCASCADE's own checker (``BRepLib_ValidateEdge``,
    exact method, the one ``BRepCheck`` relies on)."""
    gap = 0.0
    for u in params.tolist():
        uv = pc.Value(u)
        gap = max(gap, c3.Value(u).Distance(surf.Value(uv.X(), uv.Y())))
    try:
        cos = Adaptor3d_CurveOnSurface(Geom2dAdaptor_Curve(pc, a, b), GeomAdaptor_Surface(surf))
        check = BRepLib_ValidateEdge(GeomAdaptor_Curve(c3, a, b), cos, True)
        check.SetExactMethod(True)
        check.Process()
        if check.IsDone():
            gap = max(gap, float(check.GetMaxDistance()))
    except Exception:  # the checker is a second opinion; the samples stand
        pass
    return gap


def _pcurve_gap(edge: TopoDS_Edge, face: TopoDS_Face, params: np.ndarray) -> float:
    """Largest distance between the 3-D curve of ``edge`` and its curve(s) on ``face``
    (both pcurves of a seam; ``inf`` when one is missing)."""
    c3 = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    surf = BRep_Tool.Surface_s(face)
    a, b = BRep_Tool.Range_s(edge)
    orientations = [edge]
    if BRep_Tool.IsClosed_s(edge, face):
        orientations.append(TopoDS.Edge_s(edge.Reversed()))
    gap = 0.0
    for e in orientations:
        pc = BRep_Tool.CurveOnSurface_s(e, face, 0.0, 0.0)
        if pc is None:
            return math.inf
        gap = max(gap, _gap_on_surface(c3, pc, surf, a, b, params))
    return gap


def edge_gap(edge: TopoDS_Edge, faces: Sequence[TopoDS_Face]) -> float:
    """Largest distance between an edge's 3-D curve and its faces' surfaces
    along its pcurves (0 for an edge without faces); see :func:`rebuild_edge`."""
    edge = as_topods_edge(edge)
    faces = _faces(faces)
    if not faces:
        return 0.0
    crv, _, _ = edge_geometry(edge)
    if isinstance(crv, Geom_BSplineCurve):
        params = _samples(crv)
    else:
        params = np.array([])
    a, b = BRep_Tool.Range_s(edge)
    params = params[(params >= a) & (params <= b)]
    params = np.r_[np.linspace(a, b, 64), params]
    return max(_pcurve_gap(edge, f, params) for f in faces)


def _faces(faces: Sequence[Any]) -> list[TopoDS_Face]:
    """The faces, each checked (not null, a face) and downcast."""
    return [require_shape(f, f"face {k}", TopAbs_FACE) for k, f in enumerate(faces, 1)]


def _basis_surface(surf: Any) -> Any:
    while isinstance(surf, Geom_RectangularTrimmedSurface):
        surf = surf.BasisSurface()
    return surf


def _face_periods(face: TopoDS_Face) -> tuple[float, float]:
    """Periods of the face's surface in u and v (0: not periodic); a trimmed
    surface has those of its basis (projections may land a period away)."""
    surf = _basis_surface(BRep_Tool.Surface_s(face))
    pu = surf.UPeriod() if surf.IsUPeriodic() else 0.0
    pv = surf.VPeriod() if surf.IsVPeriodic() else 0.0
    return pu, pv


def _shift_to(pc: Any, ref: Any, face: TopoDS_Face, u: float) -> Any:
    """``pc`` moved by whole periods so that ``pc(u)`` is nearest to ``ref(u)`` (a copy)."""
    pu, pv = _face_periods(face)
    if (pu == 0.0 and pv == 0.0) or ref is None:
        return pc
    (rx, ry), q = ref(u)[0], pc.Value(u)
    du = round((rx - q.X()) / pu) * pu if pu else 0.0
    dv = round((ry - q.Y()) / pv) * pv if pv else 0.0
    if not (du or dv):
        return pc
    moved = pc.Copy()
    moved.Translate(gp_Vec2d(du, dv))
    return moved


def _old_pcurve_guess(old: TopoDS_Edge, face: TopoDS_Face, a: float, b: float):
    """``params -> (K, 2)`` start values from ``old``'s pcurve, its range mapped onto ``[a, b]``."""
    pc = BRep_Tool.CurveOnSurface_s(old, face, 0.0, 0.0)
    if pc is None:
        return None
    r0, r1 = BRep_Tool.Range_s(old, face)
    scale = (r1 - r0) / (b - a)
    return lambda u: np.array([pc.Value(r0 + (x - a) * scale).Coord() for x in np.atleast_1d(u).tolist()])


def surface_distances(
    points: np.ndarray, face: TopoDS_Face, guess: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Foot points ``(K, 2)`` on the face's surface of ``points (K, 3)`` and their distances ``(K,)``.

    On a plane the orthogonal projection, in closed form.  On other surfaces
    each point is projected by Newton steps from a start value
    (``ShapeAnalysis_Surface.NextValueOfUV``): ``guess[k]`` when given (the
    old pcurve), else the previous foot point; the foot point is then moved
    by whole periods next to the start value, so that the foot points of a
    periodic surface follow one branch.  The distances are the geometric
    distances of the points from the surface.
    """
    P = np.asarray(points, dtype=float)
    face = require_shape(face, "face", TopAbs_FACE)
    surf = BRep_Tool.Surface_s(face)
    basis = _basis_surface(surf)
    if isinstance(basis, Geom_Plane):
        ax = basis.Position()
        o, x, y, z = (np.array(v.Coord()) for v in (ax.Location(), ax.XDirection(), ax.YDirection(), ax.Direction()))
        d = P - o
        return np.column_stack([d @ x, d @ y]), np.abs(d @ z)
    sas = ShapeAnalysis_Surface(surf)
    periods = np.array(_face_periods(face))
    safe = np.where(periods > 0, periods, 1.0)
    uv = np.empty((P.shape[0], 2))
    dist = np.empty(P.shape[0])
    prev = None
    for k, (px, py, pz) in enumerate(P.tolist()):
        q3 = gp_Pnt(px, py, pz)
        start = gp_Pnt2d(*guess[k]) if guess is not None else prev
        q = sas.ValueOfUV(q3, 1e-10) if start is None else sas.NextValueOfUV(start, q3, 1e-10, -1.0)
        dist[k] = sas.Gap()
        uv[k] = q.X(), q.Y()
        if start is not None:
            ref = np.array([start.X(), start.Y()])
            uv[k] += np.where(periods > 0, np.round((ref - uv[k]) / safe), 0.0) * periods
        prev = gp_Pnt2d(uv[k, 0], uv[k, 1])
    return uv, dist


def edge_surface_distance(edge: TopoDS_Edge, faces: Sequence[TopoDS_Face], n: int = 200) -> float:
    """Largest geometric distance of an edge's 3-D curve from its faces' surfaces (samples)."""
    edge = as_topods_edge(edge)
    faces = _faces(faces)
    if not faces:
        return 0.0
    crv, a, b = edge_geometry(edge)
    params = np.linspace(a, b, n)
    pts = curve_points(crv, params)
    fwd = TopoDS.Edge_s(edge.Oriented(TopAbs_FORWARD))
    out = 0.0
    for f in faces:
        guess = _old_pcurve_guess(fwd, f, a, b)
        out = max(out, float(surface_distances(pts, f, None if guess is None else guess(params))[1].max()))
    return out


def _pcurve_params(knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Breaks of the pcurve (the curve's knots, each span cut in
    :data:`PCURVE_SUBDIVISIONS`) and the sample parameters (breaks and
    :data:`PCURVE_SAMPLES_PER_SPAN` points inside each span)."""
    br = np.unique(knots)
    sub = max(1, min(PCURVE_SUBDIVISIONS, PCURVE_MAX_SPANS // max(br.size - 1, 1)))
    f = np.linspace(0.0, 1.0, sub + 1)[:-1]
    breaks = np.r_[(br[:-1, None] + np.outer(np.diff(br), f)).ravel(), br[-1]]
    g = np.linspace(0.0, 1.0, PCURVE_SAMPLES_PER_SPAN + 2)[:-1]
    params = np.r_[(breaks[:-1, None] + np.outer(np.diff(breaks), g)).ravel(), breaks[-1]]
    return breaks, params


def _bspline2d(degree: int, t: np.ndarray, c: np.ndarray, w: np.ndarray | None = None) -> Any:
    knots, mults = np.unique(t, return_counts=True)
    poles = TColgp_Array1OfPnt2d(1, c.shape[0])
    for i, (x, y) in enumerate(c.tolist(), 1):
        poles.SetValue(i, gp_Pnt2d(x, y))
    if w is None:
        return Geom2d_BSplineCurve(poles, real_array(knots), int_array(mults), degree, False)
    return Geom2d_BSplineCurve(poles, real_array(w), real_array(knots), int_array(mults), degree, False)


def _plane_pcurve(curve: BSplineCurve, face: TopoDS_Face) -> Any:
    """Exact pcurve on a plane: the orthogonal projection is affine, so the
    foot-point curve has the projected poles (and the same knots and weights)."""
    surf = _basis_surface(BRep_Tool.Surface_s(face))
    if not isinstance(surf, Geom_Plane):
        return None
    ax = surf.Position()
    o, x, y = (np.array(v.Coord()) for v in (ax.Location(), ax.XDirection(), ax.YDirection()))
    P = np.asarray(curve.poles, dtype=float)
    if P.shape[1] == 2:
        P = np.column_stack([P, np.zeros(P.shape[0])])
    uv = np.column_stack([(P - o) @ x, (P - o) @ y])
    try:
        return _bspline2d(curve.degree, np.asarray(curve.knots), uv, curve.weights)
    except Exception:
        return None


def _fit_pcurve(breaks: np.ndarray, params: np.ndarray, uv: np.ndarray, ends: np.ndarray) -> Any:
    """Least-squares cubic through the foot points, its end points fixed (same parameter).

    On the clamped knot vector of ``breaks`` (which holds the curve's knots,
    where the foot-point curve may lose smoothness) the first and last poles
    are ``ends`` (the old pcurve's end points, so that the wire stays closed
    in the parameter plane exactly as before) and the others minimise
    :math:`\\sum_k \\lVert c(u_k) - q_k \\rVert^2` (normal equations, banded).
    Written exactly as a ``Geom2d_BSplineCurve``.
    """
    import scipy.sparse.linalg as spla
    from scipy.interpolate import BSpline

    t = np.r_[np.full(3, breaks[0]), breaks, np.full(3, breaks[-1])]
    m = t.size - 4
    try:
        B = BSpline.design_matrix(np.array(params), t, 3).tocsc()
        c = np.zeros((m, 2))
        c[0], c[-1] = ends[0], ends[1]
        rhs = np.array(uv) - B[:, [0]] @ c[[0]] - B[:, [m - 1]] @ c[[m - 1]]
        Bf = B[:, 1 : m - 1]
        c[1 : m - 1] = spla.spsolve((Bf.T @ Bf).tocsc(), Bf.T @ rhs).reshape(m - 2, 2)
        if not np.all(np.isfinite(c)):
            return None
        return _bspline2d(3, t, c)
    except Exception:
        return None


def _occ_pcurve(geom: Geom_BSplineCurve, face: TopoDS_Face, tol: float) -> Any:
    """OpenCASCADE's own projection (``ShapeFix_Edge.FixAddPCurve``) on a scratch edge."""
    mk = BRepBuilderAPI_MakeEdge(geom)
    if not mk.IsDone():
        return None
    scratch = mk.Edge()
    BRep_Builder().UpdateEdge(scratch, tol)
    try:
        ShapeFix_Edge().FixAddPCurve(scratch, face, False, 0.0)
    except Exception:
        return None
    return BRep_Tool.CurveOnSurface_s(scratch, face, 0.0, 0.0)


def rebuild_edge(old: TopoDS_Edge, faces: Sequence[TopoDS_Face], curve: BSplineCurve) -> RebuiltEdge:
    """A replacement for edge ``old`` of a shape, on the new 3-D ``curve``.

    ``curve`` must run in the direction of ``old``'s underlying curve, from
    its first to its last vertex (its ends within the vertex tolerances).
    The new edge reuses ``old``'s vertices and gets, on each face, a pcurve
    with the same parameter as the 3-D curve:

    * on a plane, the exact one (projected poles);
    * else a least-squares cubic through foot points: samples :math:`C(u_k)`
      projected onto the surface starting from the old pcurve (which keeps the
      branch of a periodic surface), on the curve's knots subdivided, with the
      old pcurve's end points;
    * OpenCASCADE's projection (``ShapeFix_Edge.FixAddPCurve``, moved by whole
      periods onto the old pcurve) when that one is closer.

    The edge tolerance is raised to cover the measured gap between the 3-D
    curve and its pcurves.  Seam edges are refused.  The shared vertices are
    not touched (the curve keeps its end points).  Faces keep their surfaces.
    Everything is in global coordinates (``old`` and ``faces`` as ``TopExp``
    gives them, locations applied); :func:`replace_edges` puts the new edge
    in place.

    Parameters
    ----------
    old : TopoDS_Edge
        The edge to replace (either orientation; its forward one is used).
    faces : sequence of TopoDS_Face
        The faces ``old`` bounds (:attr:`EdgeRecord.faces`); none for a free
        edge.
    curve : BSplineCurve
        The new 3-D curve, in the direction of ``old``'s underlying curve.

    Returns
    -------
    RebuiltEdge
        The new edge (forward), the largest gap between its 3-D curve and its
        pcurves, the tolerance set, and its largest distance from the faces'
        surfaces.

    Raises
    ------
    CurveError
        When ``old`` is a seam edge, an end of ``curve`` is farther from
        ``old``'s vertex than the vertex tolerance, or OpenCASCADE cannot make
        the edge or a pcurve.

    Examples
    --------
    >>> import build123d as bd
    >>> from freecad_sketchwb import occ
    >>> box = bd.Box(1, 2, 3).wrapped
    >>> rec = occ.edge_records(box)[0]
    >>> new = occ.rebuild_edge(rec.edge, rec.faces, occ.convert_edge(rec.edge).curve)
    >>> new.gap < 1e-12
    True
    """
    old = as_topods_edge(old)
    faces = _faces(faces)
    geom = to_geometry(curve)
    fwd = TopoDS.Edge_s(old.Oriented(TopAbs_FORWARD))
    if any(BRep_Tool.IsClosed_s(fwd, f) for f in faces):
        raise CurveError("seam edges (where a closed surface meets itself) are not rebuilt")
    v1, v2 = TopExp.FirstVertex_s(fwd), TopExp.LastVertex_s(fwd)
    if v1.IsNull() or v2.IsNull():
        raise CurveError("the edge to rebuild lacks an end vertex")
    a, b = geom.FirstParameter(), geom.LastParameter()
    for v, u, name in ((v1, a, "first"), (v2, b, "last")):
        d = BRep_Tool.Pnt_s(v).Distance(geom.Value(u))
        tv = BRep_Tool.Tolerance_s(v)
        if d > tv:
            raise CurveError(f"the new curve's {name} point is {d:.3g} from the edge's vertex (tolerance {tv:.3g})")
    mk = BRepBuilderAPI_MakeEdge(geom, v1, v2, a, b)
    if not mk.IsDone() or mk.Edge().IsNull():
        raise CurveError(f"OpenCASCADE could not make the new edge on the old vertices (error {mk.Error()})")
    new = mk.Edge()
    builder = BRep_Builder()
    old_tol = max(BRep_Tool.Tolerance_s(fwd), 1e-7)
    builder.UpdateEdge(new, old_tol)
    breaks, params = _pcurve_params(np.asarray(curve.knots))
    pts = np.asarray(curve(params), dtype=float)
    if pts.shape[1] == 2:
        pts = np.column_stack([pts, np.zeros(pts.shape[0])])
    check = _samples(geom)
    surf_dist, gap = 0.0, 0.0
    for face in faces:
        surf = BRep_Tool.Surface_s(face)
        guess = _old_pcurve_guess(fwd, face, a, b)
        uv, dist = surface_distances(pts, face, None if guess is None else guess(params))
        d = float(dist.max())
        surf_dist = max(surf_dist, d)
        candidates = [_plane_pcurve(curve, face)]
        if candidates[0] is None:
            ends = uv[[0, -1]] if guess is None else guess(np.array([a, b]))
            candidates = [_fit_pcurve(breaks, params, uv, ends)]
        best, best_gap = None, math.inf
        for pc in candidates:
            if pc is not None:
                g = _gap_on_surface(geom, pc, surf, a, b, check)
                if g < best_gap:
                    best, best_gap = pc, g
        if best_gap > 1.5 * d + 1e-7:  # not as close as the foot points: try OpenCASCADE's projection
            pc = _occ_pcurve(geom, face, old_tol)
            if pc is not None:
                pc = _shift_to(pc, guess, face, a)
                g = _gap_on_surface(geom, pc, surf, a, b, check)
                if g < best_gap:
                    best, best_gap = pc, g
        if best is None:
            raise CurveError("OpenCASCADE could not project the new curve onto a face")
        builder.UpdateEdge(new, best, face, old_tol)
        gap = max(gap, best_gap)
    tol = max(old_tol, gap * 1.01 + 1e-9) if faces else old_tol
    builder.UpdateEdge(new, tol)
    return RebuiltEdge(new, float(gap), float(tol), surf_dist)


def replace_edges(shape: TopoDS_Shape, replacements: dict[int, tuple[TopoDS_Edge, TopoDS_Edge]]) -> TopoDS_Shape:
    """Rebuild ``shape`` with edges replaced (``{index: (old, new)}``, both forward).

    Faces, wires and shells that hold a replaced edge are rebuilt on the same
    surfaces (``BRepTools_ReShape``); everything else is shared with
    ``shape``, and located sub-shapes stay in place.

    Parameters
    ----------
    shape : TopoDS_Shape
        The shape that holds the old edges.
    replacements : dict of int to (TopoDS_Edge, TopoDS_Edge)
        ``{index: (old, new)}``: the edge's index (:attr:`EdgeRecord.index`)
        to the old edge and its replacement (:func:`rebuild_edge`); each is
        taken in its forward orientation.

    Returns
    -------
    TopoDS_Shape
        The new shape; ``shape`` itself when ``replacements`` is empty.

    Raises
    ------
    CurveError
        When OpenCASCADE cannot rebuild the shape.

    Examples
    --------
    >>> import build123d as bd
    >>> from freecad_sketchwb import occ
    >>> box = bd.Box(1, 2, 3).wrapped
    >>> rec = occ.edge_records(box)[0]
    >>> new = occ.rebuild_edge(rec.edge, rec.faces, occ.convert_edge(rec.edge).curve)
    >>> out = occ.replace_edges(box, {rec.index: (rec.edge, new.edge)})
    >>> occ.count_topology(out), occ.invalid_faces(out)
    ({'edges': 12, 'faces': 6}, [])
    """
    shape = require_shape(shape)
    if not replacements:
        return shape
    rs = _reshaper(replacements)
    try:
        out = rs.Apply(shape)
    except Exception as err:
        raise CurveError(f"OpenCASCADE could not rebuild the shape: {err}") from err
    if out.IsNull():
        raise CurveError("OpenCASCADE rebuilt the shape into an empty one")
    return out


def _reshaper(replacements: dict[int, tuple[TopoDS_Edge, TopoDS_Edge]]) -> BRepTools_ReShape:
    """A ``BRepTools_ReShape`` holding the replacements, each edge checked first."""
    rs = BRepTools_ReShape()
    for key, (old, new) in replacements.items():
        old = require_shape(old, f"old edge {key}", TopAbs_EDGE)
        new = require_shape(new, f"new edge {key}", TopAbs_EDGE)
        rs.Replace(old.Oriented(TopAbs_FORWARD), new.Oriented(TopAbs_FORWARD))
    return rs


def faces_after(shape: TopoDS_Shape, replacements: dict[int, tuple[TopoDS_Edge, TopoDS_Edge]],
                faces: Sequence[TopoDS_Face]) -> list[TopoDS_Shape]:
    """The given faces rebuilt with the replacements (to check them one by one)."""
    require_shape(shape)
    rs = _reshaper(replacements)
    return [rs.Apply(f) for f in _faces(faces)]


def new_edges_of_faces(shape: TopoDS_Shape, face_indices: Sequence[int], new_edges: dict[int, TopoDS_Edge]) -> list[int]:
    """Keys of ``new_edges`` whose edge bounds one of the given faces of ``shape``."""
    fm = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(require_shape(shape), TopAbs_FACE, fm)
    found = []
    for i in face_indices:
        if not 1 <= i <= fm.Extent():
            raise CurveError(f"face index {i} is not in the shape's range 1..{fm.Extent()}")
        em = TopTools_IndexedMapOfShape()
        TopExp.MapShapes_s(fm.FindKey(i), TopAbs_EDGE, em)
        for key, e in new_edges.items():
            if key not in found and em.Contains(e):
                found.append(key)
    return found

