"""The OpenCASCADE bridge: exact curve exchange, edges of every kind, files.

Every value the bridge produces is checked against OpenCASCADE evaluating its
own curves (``Geom_Curve.Value`` / ``D1``), or against exact identities.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

pytest.importorskip("OCP")
pytestmark = pytest.mark.cad

from OCP.BRep import BRep_Tool  # noqa: E402
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge  # noqa: E402
from OCP.Geom import Geom_BezierCurve, Geom_BSplineCurve, Geom_Circle, Geom_Line, Geom_OffsetCurve  # noqa: E402
from OCP.GeomConvert import GeomConvert  # noqa: E402
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt, gp_Vec  # noqa: E402
from OCP.TColgp import TColgp_Array1OfPnt  # noqa: E402
from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal  # noqa: E402
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE  # noqa: E402
from OCP.TopExp import TopExp  # noqa: E402
from OCP.TopTools import TopTools_IndexedMapOfShape  # noqa: E402

from sketchwb_core.bspline import BSplineCurve, CurveError, clamped_knots  # noqa: E402
from freecad_sketchwb import occ  # noqa: E402


# ------------------------------------------------------------------ helpers
def random_curve(degree=3, dim=3, rational=False, seed=0, mult=1, a=-1.5, b=4.0):
    """A non-uniform clamped curve, optionally with interior knots of multiplicity ``mult``."""
    rng = np.random.default_rng(seed)
    inner = np.sort(rng.uniform(a, b, 6))
    br = np.r_[a, inner, b]
    t = clamped_knots(br, degree)
    if mult > 1:
        t = np.sort(np.r_[t, np.repeat(inner[[1, 3]], mult - 1)])
    n = t.size - degree - 1
    w = rng.uniform(0.3, 3.0, n) if rational else None
    return BSplineCurve(degree, t, rng.normal(size=(n, dim)), w)


def occ_values(geom, u):
    return np.array([geom.Value(float(x)).Coord() for x in u])


def occ_d1(geom, u):
    out = []
    for x in u:
        p, v = gp_Pnt(), gp_Vec()
        geom.D1(float(x), p, v)
        out.append(v.Coord())
    return np.array(out)


def as3(P):
    P = np.asarray(P)
    return P if P.shape[1] == 3 else np.column_stack([P, np.zeros(len(P))])


def occ_bspline(poles, knots, mults, degree, periodic=False, weights=None):
    ap = TColgp_Array1OfPnt(1, len(poles))
    for i, p in enumerate(poles, 1):
        ap.SetValue(i, gp_Pnt(*map(float, p)))
    ak = TColStd_Array1OfReal(1, len(knots))
    for i, k in enumerate(knots, 1):
        ak.SetValue(i, float(k))
    am = TColStd_Array1OfInteger(1, len(mults))
    for i, m in enumerate(mults, 1):
        am.SetValue(i, int(m))
    if weights is None:
        return Geom_BSplineCurve(ap, ak, am, degree, periodic)
    aw = TColStd_Array1OfReal(1, len(weights))
    for i, w in enumerate(weights, 1):
        aw.SetValue(i, float(w))
    return Geom_BSplineCurve(ap, aw, ak, am, degree, periodic)


def count(shape, kind):
    m = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, kind, m)
    return m.Extent()


# -------------------------------------------------- core -> OCC -> core
CASES = [
    dict(degree=1),
    dict(degree=2, dim=2),
    dict(degree=3),
    dict(degree=3, mult=2),
    dict(degree=3, mult=3),
    dict(degree=5, rational=True),
    dict(degree=3, dim=2, rational=True, mult=2),
]


@pytest.mark.parametrize("case", CASES)
def test_core_occ_core_round_trip_is_identical(case):
    c = random_curve(**case)
    g = occ.to_geometry(c)
    back = occ.from_geometry(g, dim=c.dim)
    assert back.degree == c.degree
    np.testing.assert_array_max_ulp(back.knots, c.knots, maxulp=0)
    assert np.max(np.abs(back.poles - c.poles)) <= 1e-15
    if c.is_rational:
        assert np.max(np.abs(back.weights - c.weights)) <= 1e-15
    else:
        assert back.weights is None
    # the OCC form holds distinct knots with multiplicities summing to n + p + 1
    vals, mults = np.unique(c.knots, return_counts=True)
    assert list(g.Knots()) == vals.tolist() and list(g.Multiplicities()) == mults.tolist()
    assert not g.IsPeriodic() and g.IsRational() == c.is_rational


@pytest.mark.parametrize("case", CASES)
def test_occ_evaluates_the_converted_curve_like_the_core(case):
    c = random_curve(**case, seed=3)
    g = occ.to_geometry(c)
    u = np.linspace(*c.domain, 301)
    scale = np.abs(c.poles).max()
    assert np.abs(occ_values(g, u) - as3(c(u))).max() <= 1e-12 * scale
    d1 = as3(c(u, 1))
    assert np.abs(occ_d1(g, u) - d1).max() <= 1e-10 * np.abs(d1).max()


def test_two_dimensional_curves_lie_in_z0_and_dim2_refuses_others():
    c = random_curve(dim=2)
    g = occ.to_geometry(c)
    assert all(g.Pole(i).Z() == 0.0 for i in range(1, g.NbPoles() + 1))
    with pytest.raises(CurveError, match="z = 0"):
        occ.from_geometry(occ.to_geometry(random_curve(dim=3)), dim=2)


def test_degree_above_occ_limit_is_refused():
    t = clamped_knots([0.0, 1.0], 26)
    c = BSplineCurve(26, t, np.random.default_rng(0).normal(size=(27, 3)))
    with pytest.raises(CurveError, match="degrees up to 25"):
        occ.to_geometry(c)


# -------------------------------------------------- OCC -> core
def test_periodic_curve_is_unperiodized_exactly():
    # periodic cubic, 6 poles, period 6, knots of multiplicity 1
    ang = np.linspace(0, 2 * np.pi, 7)[:-1]
    P = np.c_[np.cos(ang), np.sin(ang), 0.2 * np.sin(2 * ang)]
    g = occ_bspline(P, range(7), [1] * 7, 3, periodic=True)
    assert g.IsPeriodic()
    c = occ.from_geometry(g)
    assert c.domain == (0.0, 6.0)
    u = np.linspace(0, 6, 401)
    assert np.abs(c(u) - occ_values(g, u)).max() <= 1e-14
    # the original is untouched
    assert g.IsPeriodic() and g.NbPoles() == 6


def test_periodic_range_across_the_origin_is_cut_exactly():
    ang = np.linspace(0, 2 * np.pi, 7)[:-1]
    P = np.c_[np.cos(ang), np.sin(ang), np.zeros(6)]
    g = occ_bspline(P, range(7), [1] * 7, 3, periodic=True)
    c = occ.from_geometry(g, 4.5, 7.5)  # 7.5 is 1.5 in the next period
    assert c.domain == (4.5, 7.5)
    u = np.linspace(4.5, 7.5, 301)
    assert np.abs(c(u) - occ_values(g, u)).max() <= 1e-14


def test_trimmed_edge_converts_the_used_part_only():
    c = random_curve(seed=5)
    g = occ.to_geometry(c)
    a, b = c.domain
    u0, u1 = a + 0.3 * (b - a), a + 0.7 * (b - a)
    edge = BRepBuilderAPI_MakeEdge(g, u0, u1).Edge()
    ec = occ.convert_edge(edge)
    assert ec.trimmed and ec.exact and ec.range == (u0, u1)
    assert ec.curve.domain == (u0, u1)
    u = np.linspace(u0, u1, 301)
    assert np.abs(ec.curve(u) - c(u)).max() <= 1e-13 * np.abs(c.poles).max()


def test_rational_periodic_circle_is_converted_exactly():
    circle = Geom_Circle(gp_Ax2(gp_Pnt(1, 2, 3), gp_Dir(0, 0, 1)), 2.5)
    g = GeomConvert.CurveToBSplineCurve_s(circle)  # a periodic rational B-spline
    assert g.IsPeriodic() and g.IsRational()
    c = occ.from_geometry(g)
    assert c.is_rational
    u = np.linspace(*c.domain, 501)
    P = c(u)
    r = np.linalg.norm(P[:, :2] - [1, 2], axis=1)
    assert np.abs(r - 2.5).max() <= 1e-13 and np.abs(P[:, 2] - 3).max() <= 1e-13
    assert np.abs(P - occ_values(g, u)).max() <= 1e-13


def test_edges_of_every_kind():
    line = BRepBuilderAPI_MakeEdge(gp_Pnt(0, 0, 0), gp_Pnt(3, 4, 0)).Edge()
    ec = occ.convert_edge(line)
    assert ec.kind == "Line" and ec.exact and ec.curve.degree == 1
    assert np.allclose(ec.curve(np.array(ec.curve.domain)), [[0, 0, 0], [3, 4, 0]], atol=1e-15)

    circle = Geom_Circle(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 2.0)
    arc = BRepBuilderAPI_MakeEdge(circle, 0.3, 2.0).Edge()
    ec = occ.convert_edge(arc)
    assert ec.kind == "Circle" and ec.curve.is_rational
    P = ec.curve.sample(400)
    assert np.abs(np.linalg.norm(P, axis=1) - 2.0).max() <= 1e-13
    ends = ec.curve(np.array(ec.curve.domain))
    assert np.allclose(ends[:, :2], [[2 * math.cos(0.3), 2 * math.sin(0.3)], [2 * math.cos(2.0), 2 * math.sin(2.0)]])

    poles = TColgp_Array1OfPnt(1, 4)
    for i, p in enumerate([(0, 0, 0), (1, 2, 0), (3, 2, 1), (4, 0, 0)], 1):
        poles.SetValue(i, gp_Pnt(*p))
    bez = Geom_BezierCurve(poles)
    ec = occ.convert_edge(BRepBuilderAPI_MakeEdge(bez).Edge())
    assert ec.kind == "BezierCurve" and not ec.curve.is_rational
    u = np.linspace(0, 1, 101)
    assert np.abs(ec.curve(u) - occ_values(bez, u)).max() <= 1e-14


def test_offset_curves_are_refused_or_approximated_within_the_stated_tolerance():
    base = occ.to_geometry(random_curve(seed=2, dim=2))
    off = Geom_OffsetCurve(base, 0.05, gp_Dir(0, 0, 1))
    edge = BRepBuilderAPI_MakeEdge(off).Edge()
    with pytest.raises(CurveError, match="OffsetCurve.*approx_tol"):
        occ.convert_edge(edge)
    ec = occ.convert_edge(edge, approx_tol=1e-5)
    assert not ec.exact and 0 < ec.deviation <= 1e-5
    # the approximation keeps the parametrisation: compare at equal random parameters
    u0, u1 = ec.range
    u = np.sort(np.random.default_rng(0).uniform(u0, u1, 3001))
    assert np.linalg.norm(ec.curve(u) - occ_values(off, u), axis=1).max() <= 1e-5
    with pytest.raises(CurveError, match="cannot be approximated within"):
        occ.convert_edge(edge, approx_tol=1e-14)


def test_non_edges_and_degenerate_input_are_refused():
    import build123d as bd

    box = bd.Box(1, 2, 3)
    with pytest.raises(CurveError, match="expected an edge.*Box"):
        occ.as_topods_edge(box)
    with pytest.raises(CurveError, match="expected an edge.*int"):
        occ.as_topods_edge(3)
    infinite = BRepBuilderAPI_MakeEdge(Geom_Line(gp_Pnt(0, 0, 0), gp_Dir(1, 0, 0))).Edge()
    with pytest.raises(CurveError, match="infinite"):
        occ.convert_edge(infinite)


# ------------------------------------------------ build123d and cadquery
def test_build123d_and_cadquery_import_together_and_share_ocp():
    import build123d as bd
    import cadquery as cq
    from OCP.TopoDS import TopoDS_Edge

    pts = [(0, 0, 0), (1, 2, 0), (3, 1, 1), (4, 3, 0)]
    e_bd = bd.Edge.make_spline(pts)
    e_cq = cq.Edge.makeSpline([cq.Vector(*p) for p in pts])
    assert isinstance(e_bd.wrapped, TopoDS_Edge) and isinstance(e_cq.wrapped, TopoDS_Edge)
    for e in (e_bd, e_cq):
        ec = occ.convert_edge(e)
        g = BRep_Tool.Curve_s(e.wrapped, 0.0, 0.0)
        u = np.linspace(*ec.curve.domain, 101)
        assert np.abs(ec.curve(u) - occ_values(g, u)).max() <= 1e-13
        assert np.allclose(ec.curve(ec.curve.domain[0]), pts[0], atol=1e-12)
    # each library's edge comes back as its own type, and a raw edge as a raw edge
    assert type(occ.wrap_like(occ.to_edge(occ.convert_edge(e_bd).curve), e_bd)) is bd.Edge
    assert type(occ.wrap_like(occ.to_edge(occ.convert_edge(e_cq).curve), e_cq)) is cq.Edge
    assert isinstance(occ.wrap_like(occ.to_edge(occ.convert_edge(e_cq).curve), e_cq.wrapped), TopoDS_Edge)


def test_reversed_edges_keep_their_orientation():
    import build123d as bd
    from OCP.TopAbs import TopAbs_REVERSED
    from OCP.TopoDS import TopoDS

    e = bd.Edge.make_spline([(0, 0, 0), (1, 2, 0), (3, 1, 1), (4, 3, 0)])
    rev = bd.Edge(TopoDS.Edge_s(e.wrapped.Reversed()))
    ec = occ.convert_edge(rev)
    assert ec.reversed
    out = occ.wrap_like(occ.to_edge(ec.curve), rev)
    assert out.wrapped.Orientation() == TopAbs_REVERSED
    assert np.allclose(tuple(out.start_point()), tuple(rev.start_point()), atol=1e-12)


def test_split_edge_is_exact_and_shares_vertices():
    c = random_curve(seed=7)
    edge = occ.to_edge(c)
    a, b = c.domain
    cuts = [a + 0.25 * (b - a), a + 0.6 * (b - a)]
    pieces = occ.split_edge(edge, cuts)
    assert len(pieces) == 3
    bounds = [a, *cuts, b]
    for k, p in enumerate(pieces):
        pc = occ.convert_edge(p).curve
        assert pc.domain == pytest.approx((bounds[k], bounds[k + 1]), abs=0)
        u = np.linspace(bounds[k], bounds[k + 1], 101)
        assert np.abs(pc(u) - c(u)).max() <= 1e-13 * np.abs(c.poles).max()
    assert TopExp.LastVertex_s(pieces[0]).IsSame(TopExp.FirstVertex_s(pieces[1]))
    assert TopExp.LastVertex_s(pieces[1]).IsSame(TopExp.FirstVertex_s(pieces[2]))
    with pytest.raises(CurveError, match="strictly inside"):
        occ.split_edge(edge, [b + 1])


# ------------------------------------------------------------------ files
def test_read_errors_are_clear(tmp_path):
    with pytest.raises(CurveError, match="no such file"):
        occ.read_shape(tmp_path / "missing.step")
    (tmp_path / "empty.step").write_text("")
    with pytest.raises(CurveError, match="empty"):
        occ.read_shape(tmp_path / "empty.step")
    (tmp_path / "junk.step").write_text("this is not a STEP file\n")
    with pytest.raises(CurveError, match="cannot read it as a STEP file"):
        occ.read_shape(tmp_path / "junk.step")
    (tmp_path / "junk.brep").write_text("nonsense\n")
    with pytest.raises(CurveError, match="BREP"):
        occ.read_shape(tmp_path / "junk.brep")
    with pytest.raises(CurveError, match="unknown file type"):
        occ.read_shape(tmp_path / "model.obj")


@pytest.mark.parametrize("ext", [".step", ".iges", ".brep"])
def test_write_read_round_trip_of_a_solid(tmp_path, ext):
    import build123d as bd

    solid = bd.Box(2, 3, 4) - bd.Cylinder(0.5, 5)
    path = tmp_path / f"part{ext}"
    info = occ.write_shape(solid.wrapped, path)
    back = occ.read_shape(path)
    assert (count(back, TopAbs_EDGE), count(back, TopAbs_FACE)) == (
        count(solid.wrapped, TopAbs_EDGE),
        count(solid.wrapped, TopAbs_FACE),
    ) == (info["edges"], info["faces"])
    assert os.listdir(tmp_path) == [path.name]  # no temporary file left
    plain = tmp_path.parent / f"plain-{tmp_path.name}{ext}"
    plain.write_text("")  # permissions as any new file gets them
    assert (path.stat().st_mode & 0o777) == (plain.stat().st_mode & 0o777)
    plain.unlink()


def test_failed_write_leaves_an_existing_file_alone(tmp_path, monkeypatch):
    import build123d as bd

    path = tmp_path / "out.step"
    path.write_text("precious\n")

    def broken_read(p, fmt, name):
        raise CurveError("simulated read-back failure")

    monkeypatch.setattr(occ.shapes, "_read_file", broken_read)  # write_shape reads back through it
    with pytest.raises(CurveError, match="simulated"):
        occ.write_shape(bd.Box(1, 1, 1).wrapped, path)
    assert path.read_text() == "precious\n"
    assert os.listdir(tmp_path) == ["out.step"]


def _edges_added_twice():
    """A box with two of its edges also added as free edges: one shape to OpenCASCADE
    (12 distinct edges), but STEP writes the free copies apart, so it reads back with more."""
    import build123d as bd
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    box = bd.Box(1, 2, 3).wrapped
    comp, builder = TopoDS_Compound(), BRep_Builder()
    builder.MakeCompound(comp)
    builder.Add(comp, box)
    for rec in occ.edge_records(box)[:2]:
        builder.Add(comp, rec.edge)
    return comp


def test_write_shape_compares_with_the_references_own_round_trip(tmp_path):
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Reader, STEPControl_Writer

    comp = _edges_added_twice()
    assert (count(comp, TopAbs_EDGE), count(comp, TopAbs_FACE)) == (12, 6)
    # OpenCASCADE itself does not round-trip it through STEP
    plain = tmp_path / "plain.step"
    w = STEPControl_Writer()
    w.Transfer(comp, STEPControl_AsIs)
    w.Write(str(plain))
    r = STEPControl_Reader()
    r.ReadFile(str(plain))
    r.TransferRoots()
    own = (count(r.OneShape(), TopAbs_EDGE), count(r.OneShape(), TopAbs_FACE))
    assert own[0] > 12 and own[1] == 6
    path = tmp_path / "out.step"
    with pytest.raises(occ.ReadBackError, match=f"reads back with {own[0]} edges and 6 faces instead of 12 and 6"):
        occ.write_shape(comp, path)
    assert sorted(os.listdir(tmp_path)) == ["plain.step"]  # nothing written, no temp file
    info = occ.write_shape(comp, path, reference=comp)  # compared with the same round trip: accepted
    assert (info["edges"], info["faces"]) == own == (info["expected"]["edges"], info["expected"]["faces"])
    assert sorted(os.listdir(tmp_path)) == ["out.step", "plain.step"]


def test_write_shape_names_the_faces_that_became_invalid(tmp_path):
    import build123d as bd
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.GeomAPI import GeomAPI_PointsToBSpline

    box = bd.Box(1, 2, 3).wrapped
    rec = occ.edge_records(box)[0]
    v1, v2 = TopExp.FirstVertex_s(rec.edge), TopExp.LastVertex_s(rec.edge)
    a, b = np.array(BRep_Tool.Pnt_s(v1).Coord()), np.array(BRep_Tool.Pnt_s(v2).Coord())
    pts = TColgp_Array1OfPnt(1, 5)
    for i, t in enumerate(np.linspace(0.0, 1.0, 5), 1):  # bulges off both faces, no pcurves
        pts.SetValue(i, gp_Pnt(*(a + t * (b - a) + np.array([0.3, 0.3, 0.0]) * math.sin(math.pi * t))))
    bulge = BRepBuilderAPI_MakeEdge(GeomAPI_PointsToBSpline(pts).Curve(), v1, v2).Edge()
    bad = occ.replace_edges(box, {rec.index: (rec.edge, bulge)})
    m = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(bad, TopAbs_FACE, m)
    broken = [i for i in range(1, m.Extent() + 1) if not BRepCheck_Analyzer(m.FindKey(i)).IsValid()]
    assert len(broken) == 2 and BRepCheck_Analyzer(box).IsValid()
    path = tmp_path / "out.brep"
    with pytest.raises(occ.ReadBackError) as info:
        occ.write_shape(bad, path, reference=box)
    assert f"faces {broken[0]}, {broken[1]}) fail BRepCheck" in str(info.value)
    assert info.value.written["invalid_faces"] == broken and info.value.expected["invalid_faces"] == []
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("target", ["folder", "pipe", "missing folder"])
def test_write_shape_refuses_what_is_not_a_file(tmp_path, target):
    import build123d as bd

    path = tmp_path / "no" / "x.brep" if target == "missing folder" else tmp_path / "d.step"
    if target == "folder":
        path.mkdir()
    elif target == "pipe":
        os.mkfifo(path)
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(CurveError, match="cannot write"):
        occ.write_shape(bd.Box(1, 1, 1).wrapped, path)
    assert sorted(os.listdir(tmp_path)) == before  # the pipe or folder is still there, no temp file
