"""``sketchwb batch`` on real STEP/IGES files: the output reads back whole and valid.

The checks read the written files with OpenCASCADE directly (not through the
bridge), count edges and faces, run ``BRepCheck``, and measure how far every
output edge is from the input shape with ``BRepExtrema``.
"""

from __future__ import annotations

import io
import json
import os
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("OCP")
pytestmark = pytest.mark.cad

from OCP.BRep import BRep_Builder, BRep_Tool  # noqa: E402
from OCP.BRepAdaptor import BRepAdaptor_Curve  # noqa: E402
from OCP.BRepBndLib import BRepBndLib  # noqa: E402
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeVertex  # noqa: E402
from OCP.BRepCheck import BRepCheck_Analyzer  # noqa: E402
from OCP.BRepExtrema import BRepExtrema_DistShapeShape  # noqa: E402
from OCP.BRepTools import BRepTools  # noqa: E402
from OCP.Bnd import Bnd_Box  # noqa: E402
from OCP.Geom import Geom_BSplineCurve, Geom_TrimmedCurve  # noqa: E402
from OCP.IFSelect import IFSelect_RetDone  # noqa: E402
from OCP.IGESControl import IGESControl_Reader  # noqa: E402
from OCP.STEPControl import STEPControl_Reader  # noqa: E402
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE  # noqa: E402
from OCP.TopExp import TopExp  # noqa: E402
from OCP.TopoDS import TopoDS, TopoDS_Compound, TopoDS_Shape  # noqa: E402
from OCP.TopTools import TopTools_IndexedMapOfShape  # noqa: E402

from freecad_sketchwb import cli, edges  # noqa: E402
from freecad_sketchwb.cli.batch import _ProgressBar, process_file  # noqa: E402


# ----------------------------------------------- independent OpenCASCADE side
def read(path: Path) -> TopoDS_Shape:
    ext = path.suffix.lower()
    if ext == ".brep":
        s = TopoDS_Shape()
        assert BRepTools.Read_s(s, str(path), BRep_Builder())
        return s
    r = IGESControl_Reader() if ext in (".iges", ".igs") else STEPControl_Reader()
    assert r.ReadFile(str(path)) == IFSelect_RetDone
    r.TransferRoots()
    return r.OneShape()


def shapes(shape, kind) -> list:
    m = TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(shape, kind, m)
    return [m.FindKey(i) for i in range(1, m.Extent() + 1)]


def counts(shape) -> tuple[int, int]:
    return len(shapes(shape, TopAbs_EDGE)), len(shapes(shape, TopAbs_FACE))


def bspline_edges(shape) -> int:
    n = 0
    for e in shapes(shape, TopAbs_EDGE):
        e = TopoDS.Edge_s(e)
        if BRep_Tool.Degenerated_s(e):
            continue
        c = BRep_Tool.Curve_s(e, 0.0, 0.0)
        while isinstance(c, Geom_TrimmedCurve):
            c = c.BasisCurve()
        n += isinstance(c, Geom_BSplineCurve)
    return n


def diagonal(shape) -> float:
    box = Bnd_Box()
    BRepBndLib.AddOptimal_s(shape, box, False, False)
    x0, y0, z0, x1, y1, z1 = box.Get()
    return float(np.linalg.norm([x1 - x0, y1 - y0, z1 - z0]))


def edge_compound(shape) -> TopoDS_Compound:
    comp, b = TopoDS_Compound(), BRep_Builder()
    b.MakeCompound(comp)
    for e in shapes(shape, TopAbs_EDGE):
        b.Add(comp, e)
    return comp


def max_distance_to(shape_edges: TopoDS_Compound, edge, n: int = 12) -> float:
    ad = BRepAdaptor_Curve(TopoDS.Edge_s(edge))
    worst = 0.0
    for u in np.linspace(ad.FirstParameter(), ad.LastParameter(), n):
        v = BRepBuilderAPI_MakeVertex(ad.Value(float(u))).Vertex()
        d = BRepExtrema_DistShapeShape(v, shape_edges)
        assert d.IsDone()
        worst = max(worst, d.Value())
    return worst


def run_cli(*argv: str, capsys) -> tuple[int, str, str]:
    rc = cli.main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


_RUNS: dict = {}


def batch_once(src: Path, out_dir: Path, ext: str = ".step", **kw) -> tuple[dict, Path]:
    """Run a batch once per option set (the runs take seconds); reuse the result."""
    key = (str(src), ext, tuple(sorted(kw.items())))
    if key not in _RUNS:
        out = out_dir / f"out-{len(_RUNS)}{ext}"
        _RUNS[key] = (process_file(src, out, **kw), out)
    return _RUNS[key]


@pytest.fixture(scope="module")
def out_dir(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("batch")


# ------------------------------------------------------------------ screw
def test_screw_smooth_reads_back_with_the_same_edges_and_faces(shared_data, tmp_path, capsys):
    src = shared_data / "cad" / "screw.step"
    out = tmp_path / "screw-smooth.step"
    rc, stdout, _ = run_cli("batch", str(src), "--operation", "smooth", "-o", str(out), "--json", capsys=capsys)
    assert rc == 0
    report = json.loads(stdout)
    inp, back = read(src), read(out)
    assert counts(back) == counts(inp) == (22, 10)
    assert BRepCheck_Analyzer(back).IsValid()
    t = report["totals"]
    assert t["bspline_edges"] == bspline_edges(inp) == len(report["edges"])
    assert t["replaced"] + t["kept"] == t["bspline_edges"] and t["replaced"] >= 1
    assert report["tolerance"] == pytest.approx(1e-4 * diagonal(inp), rel=1e-9)
    assert t["poles_before"] == sum(e["poles_before"] for e in report["edges"])
    assert t["poles_after"] == sum(e["poles_after"] for e in report["edges"])
    for e in report["edges"]:
        assert {"edge", "status", "poles_before", "poles_after", "deviation"} <= set(e)
        if e["status"] == "replaced":
            assert e["deviation"] <= report["tolerance"]
        else:
            assert e["reason"]
    assert os.listdir(tmp_path) == [out.name]


def test_screw_output_edges_stay_within_the_tolerance_of_the_input(shared_data, out_dir):
    src = shared_data / "cad" / "screw.step"
    report, out = batch_once(src, out_dir)
    inp, back = read(src), read(out)
    ref = edge_compound(inp)
    slack = max(BRep_Tool.Tolerance_s(TopoDS.Edge_s(e)) for e in shapes(inp, TopAbs_EDGE)) + 1e-7
    worst = max(max_distance_to(ref, e) for e in shapes(back, TopAbs_EDGE))
    assert worst <= report["tolerance"] + slack
    assert report["totals"]["max_deviation"] > 0  # something did move


def test_screw_faces_keep_their_surfaces(shared_data, out_dir):
    # BREP keeps every surface's own parametrisation (STEP may re-place a torus's axes)
    src = shared_data / "cad" / "screw.step"
    _, out = batch_once(src, out_dir, ext=".brep")
    old_faces = [TopoDS.Face_s(f) for f in shapes(read(src), TopAbs_FACE)]
    new_faces = [TopoDS.Face_s(f) for f in shapes(read(out), TopAbs_FACE)]

    def grid(face, ref_face):
        u0, u1, v0, v1 = BRepTools.UVBounds_s(ref_face)
        s = BRep_Tool.Surface_s(face)
        return np.array([s.Value(u, v).Coord() for u in np.linspace(u0, u1, 5) for v in np.linspace(v0, v1, 5)])

    for nf in new_faces:
        assert any(np.abs(grid(nf, of) - grid(of, of)).max() <= 1e-12 for of in old_faces)


@pytest.mark.parametrize("ext", [".iges", ".brep"])
def test_screw_written_as_iges_and_brep(shared_data, out_dir, ext):
    src = shared_data / "cad" / "screw.step"
    report, out = batch_once(src, out_dir, ext=ext)
    back = read(out)
    assert counts(back) == counts(read(src))
    assert report["totals"]["edges"] == 22 and report["totals"]["faces"] == 10


def test_screw_at_a_level_below_each_edges_finest(shared_data, out_dir):
    src = shared_data / "cad" / "screw.step"
    report, out = batch_once(src, out_dir, level=-1.0, tol=0.05)
    assert counts(read(out)) == (22, 10)
    replaced = [e for e in report["edges"] if e["status"] == "replaced"]
    assert replaced and all(e["level"] == max(0, e["finest_level"] - 1) for e in replaced)
    # level n - 1 of a uniform cubic has 2**(n-1) + 3 poles
    assert all(e["poles_after"] == 2 ** int(np.ceil(e["level"])) + 3 for e in replaced)


def test_screw_remove_knots(shared_data, out_dir):
    src = shared_data / "cad" / "screw.step"
    report, out = batch_once(src, out_dir, operation="remove-knots")
    back = read(out)
    assert counts(back) == (22, 10) and BRepCheck_Analyzer(back).IsValid()
    t = report["totals"]
    assert t["poles_after"] < t["poles_before"]
    ref = edge_compound(read(src))
    worst = max(max_distance_to(ref, e) for e in shapes(back, TopAbs_EDGE))
    assert worst <= report["tolerance"] + 1e-3  # slack: the screw's own edge tolerances (3e-4) and samples


def test_located_shapes_are_rebuilt_in_place(shared_data, tmp_path):
    from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
    from OCP.TopLoc import TopLoc_Location

    tr = gp_Trsf()
    tr.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 1, 0)), 0.7)
    tr.SetTranslationPart(gp_Vec(10, 20, 30))
    moved = read(shared_data / "cad" / "screw.step").Moved(TopLoc_Location(tr))
    src = tmp_path / "moved.brep"
    assert BRepTools.Write_s(moved, str(src))
    report = process_file(src, tmp_path / "out.brep", tol=0.005)
    back = read(tmp_path / "out.brep")
    assert report["totals"]["replaced"] >= 1
    assert counts(back) == (22, 10) and BRepCheck_Analyzer(back).IsValid()
    ref = edge_compound(read(src))
    assert max(max_distance_to(ref, e) for e in shapes(back, TopAbs_EDGE)) <= 0.005 + 1e-3


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("content", ["", "ISO-10303-21;\nthis is not a step file\n"], ids=["empty", "junk"])
def test_unreadable_input_is_refused_and_nothing_is_written(tmp_path, capsys, content):
    src = tmp_path / "in.step"
    src.write_text(content)
    out = tmp_path / "out.step"
    out.write_text("keep me\n")
    rc, _, err = run_cli("batch", str(src), "--operation", "smooth", "-o", str(out), capsys=capsys)
    assert rc == 2
    assert err.startswith("sketchwb: error: ") and ("empty" in err or "cannot read" in err)
    assert out.read_text() == "keep me\n"
    assert sorted(os.listdir(tmp_path)) == ["in.step", "out.step"]


def test_missing_input_and_bad_options(tmp_path, capsys):
    out = tmp_path / "o.step"
    cases = [
        (["batch", str(tmp_path / "nope.step"), "--operation", "smooth", "-o", str(out)], "no such file"),
        (["batch", str(tmp_path / "in.step"), "--operation", "smooth", "-o", str(tmp_path / "o.obj")], "unknown file type"),
        (["batch", "x.step", "--operation", "smooth", "--tol", "-1", "-o", str(out)], "--tol must be a positive"),
        (["batch", "x.step", "--operation", "smooth", "--continuity", "none", "-o", str(out)], "end points"),
        (["batch", "x.step", "--operation", "remove-knots", "--level", "-1", "-o", str(out)], "--level belongs to smooth"),
    ]
    (tmp_path / "in.step").write_text("x")
    for argv, message in cases:
        rc, _, err = run_cli(*argv, capsys=capsys)
        assert rc == 2 and message in err, (argv, err)
    assert not out.exists()


def test_progress_bar_draws_on_a_stream():
    s = io.StringIO()
    bar = _ProgressBar(s, width=10)
    for k in range(1, 8):
        bar(k, 7)
    text = s.getvalue()
    assert text.endswith("[##########] 7/7 edges\n")
    assert text.startswith("\r[#")


# -------------------------------------------------------------- the others
@pytest.mark.slow
@pytest.mark.parametrize(
    "name, ext",
    [("t4mec.stp", ".stp"), ("trj4_k1_geo-tu-214.stp", ".step"), ("ec_soapbox-A.stp", ".brep"), ("hammer.iges", ".iges")],
)
def test_real_files_read_back_whole_and_valid(shared_data, tmp_path, name, ext):
    src = shared_data / "cad" / name
    out = tmp_path / f"out{ext}"
    report = process_file(src, out)
    inp, back = read(src), read(out)
    assert counts(back) == counts(inp)
    assert BRepCheck_Analyzer(back).IsValid() == BRepCheck_Analyzer(inp).IsValid()
    t = report["totals"]
    assert t["bspline_edges"] == bspline_edges(inp)
    assert t["replaced"] > 0
    for e in report["edges"]:
        if e["status"] == "replaced":
            assert e["deviation"] <= report["tolerance"]


def test_faces_that_fail_after_the_rebuild_get_their_edges_back():
    """The safety net after the rebuild, on a stand-in for the OCC module:
    edge 5 spoils face 2; it alone is taken back."""
    from types import SimpleNamespace

    from freecad_sketchwb.cli.batch import _rebuild_checked

    def replace_edges(shape, current):
        return frozenset(current)

    def invalid_faces(out):
        return [2] if isinstance(out, frozenset) and 5 in out else []

    def new_edges_of_faces(out, bad, new_edges):
        return [i for i in new_edges if i == 5]

    stub = SimpleNamespace(replace_edges=replace_edges, invalid_faces=invalid_faces, new_edges_of_faces=new_edges_of_faces)
    accepted = {3: ("old3", "new3"), 5: ("old5", "new5"), 8: ("old8", "new8")}
    out, reverted, bad = _rebuild_checked(stub, "input", accepted, [])
    assert out == frozenset({3, 8}) and reverted == [5] and bad == []
