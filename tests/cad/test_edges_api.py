"""The headless edge API: each library's edges keep their type through every operation.

Checks are against independent computations: OpenCASCADE evaluating the
edges, dense parametric distances computed here, exact identities (end points,
end tangents), and the documented examples run as they are.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("OCP")
pytestmark = pytest.mark.cad

import build123d as bd  # noqa: E402
import cadquery as cq  # noqa: E402
from OCP.BRep import BRep_Tool  # noqa: E402
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge  # noqa: E402
from OCP.Geom import Geom_Circle, Geom_OffsetCurve  # noqa: E402
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt  # noqa: E402
from OCP.TopoDS import TopoDS_Edge  # noqa: E402

from sketchwb_core.bspline import CurveError  # noqa: E402
from sketchwb_core.multires import Multiresolution  # noqa: E402
from sketchwb_core.smoothing import resolve_level, smooth_to_tolerance  # noqa: E402
from freecad_sketchwb import edges  # noqa: E402
from freecad_sketchwb import occ  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
WAVE = [(x, 5 * np.sin(x / 6) + 0.3 * np.sin(3.1 * x), 0.2 * np.cos(x / 4)) for x in np.linspace(0, 40, 25)]


def make(lib: str, pts=WAVE, periodic=False):
    if lib == "build123d":
        return bd.Edge.make_spline([tuple(map(float, p)) for p in pts], periodic=periodic)
    if lib == "cadquery":
        return cq.Edge.makeSpline([cq.Vector(*map(float, p)) for p in pts], periodic=periodic)
    mk = bd.Edge.make_spline([tuple(map(float, p)) for p in pts], periodic=periodic)
    return mk.wrapped  # raw TopoDS_Edge


LIBS = ["build123d", "cadquery", "topods"]
TYPES = {"build123d": bd.Edge, "cadquery": cq.Edge, "topods": TopoDS_Edge}


def geom_of(edge):
    return BRep_Tool.Curve_s(occ.as_topods_edge(edge), 0.0, 0.0)


def occ_points(edge, n=400):
    """Points of an edge, evaluated by OpenCASCADE over its own range."""
    e = occ.as_topods_edge(edge)
    g = BRep_Tool.Curve_s(e, 0.0, 0.0)
    a, b = BRep_Tool.Range_s(e)
    return np.array([g.Value(u).Coord() for u in np.linspace(a, b, n)])


def occ_d1(edge, u):
    from OCP.gp import gp_Vec

    p, v = gp_Pnt(), gp_Vec()
    geom_of(edge).D1(float(u), p, v)
    return np.array(v.Coord())


# ------------------------------------------------------------------ smoothing
@pytest.mark.parametrize("lib", LIBS)
def test_smoothing_keeps_the_type_the_ends_and_the_end_tangents(lib):
    e = make(lib)
    out = edges.smooth_edge(e, 3, "C1")
    assert type(out) is TYPES[lib]
    src = edges.edge_to_curve(e)
    new = edges.edge_to_curve(out)
    assert new.n_poles == 2**3 + 3 and new.domain == src.domain
    a, b = src.domain
    for u in (a, b):
        assert np.linalg.norm(new(u) - src(u)) <= 1e-10 * np.abs(src.poles).max()
        # C1: the derivative vectors, as OpenCASCADE evaluates both edges
        d_old, d_new = occ_d1(e, u), occ_d1(out, u)
        assert np.linalg.norm(d_new - d_old) <= 1e-8 * np.linalg.norm(d_old)


@pytest.mark.parametrize("lib", ["build123d", "cadquery"])
def test_smoothing_result_reports_the_true_deviation(lib):
    e = make(lib)
    info = edges.smooth_edge_result(e, -2.5, "C1")
    res = info.result
    assert res.level == res.finest_level - 2.5
    # independent: distance of dense OCC points of the smoothed edge to the source's polyline
    src = occ_points(e, 20000)
    got = occ_points(info.edge, 3000)
    from scipy.spatial import cKDTree

    d = cKDTree(src).query(got)[0].max()
    assert d <= res.deviation * 1.02 + 1e-9
    assert res.deviation <= 1.05 * d + 1e-6  # the reported value is not inflated either


def test_levels_negative_count_down_from_the_finest_and_bad_levels_are_refused():
    e = make("build123d")
    n = Multiresolution.of_curve(edges.edge_to_curve(e)).multires.finest
    assert resolve_level(-1, n) == n - 1
    assert resolve_level(-100, n) == 0.0
    assert resolve_level(2.5, n) == 2.5
    with pytest.raises(CurveError, match="finer than the curve's finest level"):
        edges.smooth_edge(e, n + 1)
    with pytest.raises(CurveError, match="level must be a number"):
        edges.smooth_edge(e, "coarse")
    with pytest.raises(CurveError, match="continuity must be one of"):
        edges.smooth_edge(e, 2, "G3")


def test_smooth_to_tolerance_takes_the_smoothest_level_within_it():
    c = edges.edge_to_curve(make("build123d"))
    tol = 0.05
    res = smooth_to_tolerance(c, tol, "C1")
    mr = Multiresolution.of_curve(c).multires
    from scipy.spatial import cKDTree

    def dist(L):  # two-sided distance, brute force on dense samples
        A = mr.curve(L, "C1")(np.linspace(*c.domain, 20001))
        B = c(np.linspace(*c.domain, 20001))
        return max(cKDTree(B).query(A)[0].max(), cKDTree(A).query(B)[0].max())

    assert res.deviation <= tol and dist(res.level) <= tol * 1.001
    # a little coarser is out of tolerance (the search stops within 2**-6 of a level)
    assert res.level == 0 or dist(max(0.0, res.level - 2.0**-5)) > tol


# ------------------------------------------------------------ rational, periodic
def test_rational_edges_are_converted_exactly_and_smoothed_by_refitting():
    circle = Geom_Circle(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 3.0)
    arc = bd.Edge(BRepBuilderAPI_MakeEdge(circle, 0.2, 2.8).Edge())
    src = edges.edge_to_curve(arc)
    assert src.is_rational
    info = edges.smooth_edge_result(arc, -1, "C1")
    assert type(info.edge) is bd.Edge and info.conversion == "Circle"
    assert info.result.refit_deviation > 0  # a rational curve is refitted, and says so
    P = occ_points(info.edge, 2000)
    assert np.abs(np.linalg.norm(P[:, :2], axis=1) - 3.0).max() <= info.result.deviation * 1.02 + 1e-12


@pytest.mark.parametrize("lib", ["build123d", "cadquery"])
def test_periodic_edges_are_unperiodized_and_stay_closed(lib):
    ring = [(np.cos(a) * 4, np.sin(a) * 3, 0.3 * np.sin(3 * a)) for a in np.linspace(0, 2 * np.pi, 13)[:-1]]
    e = make(lib, ring, periodic=True)
    assert geom_of(e).IsPeriodic()
    c = edges.edge_to_curve(e)
    g = geom_of(e)
    u = np.linspace(*c.domain, 501)
    assert np.abs(c(u) - np.array([g.Value(x).Coord() for x in u])).max() <= 1e-13
    out = edges.smooth_edge(e, -1, "C1")
    assert type(out) is TYPES[lib]
    s = edges.edge_to_curve(out)
    a, b = s.domain
    assert np.linalg.norm(s(a) - s(b)) <= 1e-12  # still closed


def test_curves_without_an_exact_form_are_refused_clearly():
    base = occ.to_geometry(edges.edge_to_curve(make("build123d")))
    off = bd.Edge(BRepBuilderAPI_MakeEdge(Geom_OffsetCurve(base, 0.1, gp_Dir(0, 0, 1))).Edge())
    with pytest.raises(CurveError, match="OffsetCurve, which has no exact B-spline form"):
        edges.smooth_edge(off, -1)
    out = edges.smooth_edge(off, -1, approx_tol=1e-4)
    assert type(out) is bd.Edge
    with pytest.raises(CurveError, match="expected an edge"):
        edges.smooth_edge(bd.Wire([make("build123d")]), -1)
    with pytest.raises(CurveError, match="expected an edge"):
        edges.edge_to_curve("not an edge")


# ------------------------------------------------------------------ fitting
def test_fit_edge_through_points_in_each_type():
    t = np.linspace(0, 2.5, 300)
    pts = np.c_[5 * np.cos(t), 5 * np.sin(t), t]
    raw = edges.fit_edge(pts)
    assert isinstance(raw, TopoDS_Edge)
    e_bd = edges.fit_edge([bd.Vector(*p) for p in pts], like=bd.Edge)
    e_cq = edges.fit_edge([cq.Vector(*p) for p in pts], like=cq.Edge)
    assert type(e_bd) is bd.Edge and type(e_cq) is cq.Edge
    from sketchwb_core.distance_estimate import estimate_point_distances

    for e in (raw, e_bd, e_cq):
        c = edges.edge_to_curve(e)
        assert estimate_point_distances(pts, c).max() <= 1e-4
        assert np.allclose(occ_points(e, 2)[[0, -1]], pts[[0, -1]], atol=1e-12)  # ends interpolated
    filtered = edges.fit_edge(pts + np.random.default_rng(0).normal(0, 0.01, pts.shape), tremor="auto")
    assert isinstance(filtered, TopoDS_Edge)
    with pytest.raises(CurveError, match="at least 4"):
        edges.fit_edge(pts[:3])


# --------------------------------------------------------- split, segment
@pytest.mark.parametrize("lib", ["build123d", "cadquery"])
def test_split_edge_keeps_the_type_and_the_curve(lib):
    e = make(lib)
    c = edges.edge_to_curve(e)
    a, b = c.domain
    cuts = [a + 0.3 * (b - a), a + 0.55 * (b - a)]
    pieces = edges.split_edge(e, cuts)
    assert [type(p) for p in pieces] == [TYPES[lib]] * 3
    bounds = [a, *cuts, b]
    for k, p in enumerate(pieces):
        P = occ_points(p, 101)
        assert np.abs(P - c(np.linspace(bounds[k], bounds[k + 1], 101))).max() <= 1e-12 * np.abs(c.poles).max()


@pytest.mark.parametrize("lib", ["build123d", "cadquery"])
def test_segment_edge_keeps_the_type_and_finds_a_corner(lib):
    # a plane edge, tilted out of z = 0, with a right-angle corner at (10, 0)
    pts = [(x, abs(x - 10.0), 0.5 * x) for x in np.linspace(0, 20, 41)]
    e = make(lib, pts)
    seg = edges.segment_edge(e)
    assert all(type(p) is TYPES[lib] for p in seg.edges)
    assert len(seg.edges) == len(seg.params) + 1 >= 2
    c = edges.edge_to_curve(e)
    assert np.allclose(seg.points, c(seg.params), atol=1e-12)
    assert np.linalg.norm(seg.points - [10.0, 0.0, 5.0], axis=1).min() < 1.0
    with pytest.raises(CurveError, match="plane curves"):
        edges.segment_edge(make(lib))  # the wave leaves every plane


@pytest.mark.parametrize("lib", ["build123d", "cadquery"])
def test_remove_knots_edge_keeps_the_type_the_ends_and_the_tolerance(lib):
    e = make(lib)
    src = edges.edge_to_curve(e)
    tol = 0.02
    out = edges.remove_knots_edge(e, tol=tol, continuity="C1")
    assert type(out) is TYPES[lib]
    new = edges.edge_to_curve(out)
    assert new.n_poles < src.n_poles
    a, b = src.domain
    for u in (a, b):
        assert np.linalg.norm(new(u) - src(u)) <= 1e-9
    from scipy.spatial import cKDTree

    d = cKDTree(occ_points(e, 20000)).query(occ_points(out, 2000))[0].max()
    assert d <= tol * 1.01
    one = edges.remove_knots_edge(e, count=1)
    assert edges.edge_to_curve(one).n_poles == src.n_poles - 1


# ---------------------------------------------------------- documentation
def _doc_blocks() -> list[str]:
    text = (ROOT / "docs" / "headless_api.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_the_documentation_has_a_build123d_and_a_cadquery_example():
    blocks = _doc_blocks()
    assert len(blocks) == 2
    assert "import build123d" in blocks[0] and "import cadquery" in blocks[1]


@pytest.mark.parametrize("index", [0, 1], ids=["build123d", "cadquery"])
def test_documented_examples_run(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code = _doc_blocks()[index]
    exec(compile(code, f"docs/headless_api.md[{index}]", "exec"), {"__name__": "__doc_example__"})
    assert capsys.readouterr().out.strip()  # the example prints its results


def test_docstring_examples_run():
    import doctest

    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    out: list[str] = []
    for test in doctest.DocTestFinder().find(edges, edges.__name__):
        runner.run(test, out=out.append)
    failed, attempted = runner.summarize(verbose=False)
    assert attempted >= 20 and failed == 0, "".join(out)
