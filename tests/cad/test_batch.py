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


def bspline_curves(shape) -> list:
    """The ``Geom_BSplineCurve`` under every (non-degenerated) B-spline edge."""
    out = []
    for e in shapes(shape, TopAbs_EDGE):
        e = TopoDS.Edge_s(e)
        if BRep_Tool.Degenerated_s(e):
            continue
        c = BRep_Tool.Curve_s(e, 0.0, 0.0)
        while isinstance(c, Geom_TrimmedCurve):
            c = c.BasisCurve()
        if isinstance(c, Geom_BSplineCurve):
            out.append(c)
    return out


def bspline_edges(shape) -> int:
    return len(bspline_curves(shape))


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
    assert all(e["poles_after"] <= e["poles_before"] for e in report["edges"])


def bspline_poles(shape) -> tuple[int, list]:
    """Poles of every B-spline edge, and the (poles, weights) of its rational quadratic ones."""
    total, conics = 0, []
    for c in bspline_curves(shape):
        total += c.NbPoles()
        if c.IsRational() and c.Degree() == 2:
            poles = [c.Pole(i).Coord() for i in range(1, c.NbPoles() + 1)]
            conics.append(np.round(np.c_[poles, [c.Weight(i) for i in range(1, c.NbPoles() + 1)]], 9))
    return total, conics


def test_smoothing_adds_no_poles_and_keeps_exact_arcs(shared_data, out_dir):
    src = shared_data / "cad" / "screw.step"
    report, out = batch_once(src, out_dir, ext=".brep")
    poles_in, conics_in = bspline_poles(read(src))
    poles_out, conics_out = bspline_poles(read(out))
    assert conics_in and poles_out < poles_in
    # the arcs come back exactly as they were (BREP keeps every digit)
    assert sorted(map(np.ndarray.tolist, conics_out)) == sorted(map(np.ndarray.tolist, conics_in))
    kept = [e for e in report["edges"] if e["reason"].startswith("exact conic kept")]
    assert len(kept) == len(conics_in)
    assert all(e["status"] == "kept" and e["poles_after"] == e["poles_before"] for e in kept)


def test_smoothing_conics_on_request_is_refused_where_it_adds_poles(shared_data, out_dir):
    import re

    src = shared_data / "cad" / "screw.step"
    report, _ = batch_once(src, out_dir, smooth_conics=True)
    _, conics_in = bspline_poles(read(src))
    adding = [re.fullmatch(r"smoothing would add poles \((\d+) -> (\d+)\)", e["reason"]) for e in report["edges"]]
    adding = [(int(m[1]), int(m[2])) for m in adding if m]
    # a 3-pole arc has fewer poles than any cubic: every one of them would gain poles
    assert len(adding) == len(conics_in) and all(a == 3 < b for a, b in adding)
    more, out = batch_once(src, out_dir, ext=".brep", smooth_conics=True, allow_more_poles=True)
    _, conics_out = bspline_poles(read(out))
    assert len(conics_out) < len(conics_in)  # now they are smoothed
    assert any(e["status"] == "replaced" and e["poles_after"] > e["poles_before"] for e in more["edges"])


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


def test_progress_of_many_files_counts_files_and_the_running_files_edges():
    from freecad_sketchwb.cli.batch import _Events

    s = io.StringIO()
    events = _Events(_ProgressBar(s, width=4, unit="files"), 2, single=False)
    events.message(("start", "a.step", 11))
    events.message(("edges", "a.step", 3, 10))
    events.bar.last = -1.0  # no throttling between the steps of this test
    events.message(("edges", "b.step", 1, 5))
    events.bar.last = -1.0
    events.file_done("a.step")
    events.bar.last = -1.0
    events.file_done("b.step")
    frames = s.getvalue().split("\r")[1:]
    assert frames[0] == "[....] 0/2 files (running: 1 files, edges 3/10)"
    assert frames[1] == "[....] 0/2 files (running: 2 files, edges 4/15)"
    assert frames[2].startswith("[##..] 1/2 files (running: 1 files, edges 1/5)")
    assert frames[3].rstrip(" \n") == "[####] 2/2 files" and frames[3].endswith("\n")
    assert len(frames[3].rstrip("\n")) >= len(frames[2].rstrip())  # the longer line before is wiped
    assert events.pids == {"a.step": 11}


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


# ------------------------------------------------------- options checked first
@pytest.mark.parametrize(
    "extra, message",
    [
        (["--level", "nan"], "--level must be a finite number in [-24, 24], got nan"),
        (["--level", "inf"], "--level must be a finite number in [-24, 24], got inf"),
        (["--level", "1e9"], "--level must be a finite number in [-24, 24], got 1000000000.0"),
        (["--level=-1e9"], "--level must be a finite number in [-24, 24]"),
        (["--tol", "nan"], "--tol must be a positive number, got nan"),
        (["--tol", "inf"], "--tol must be a positive number, got inf"),
        (["--tol", "0"], "--tol must be a positive number, got 0.0"),
        (["--rel-tol", "nan"], "--rel-tol must be a positive number, got nan"),
        (["--rel-tol=-1e-4"], "--rel-tol must be a positive number"),
        (["--operation", "remove-knots", "--continuity", "C2"], "remove-knots keeps C0 or C1 at the edge ends, not --continuity C2"),
        (["--operation", "remove-knots", "--count", "0"], "--count must be at least 1, got 0"),
        (["--operation", "remove-knots", "--allow-more-poles"], "--allow-more-poles belongs to smooth"),
    ],
)
def test_options_that_cannot_apply_are_refused_before_any_work(tmp_path, capsys, extra, message):
    """The input does not exist: an error about the option proves it was checked first."""
    argv = ["batch", str(tmp_path / "missing.step"), "-o", str(tmp_path / "out.step")]
    if "--operation" not in extra:
        argv += ["--operation", "smooth"]
    rc, out, err = run_cli(*argv, *extra, capsys=capsys)
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("sketchwb: error: ") and message in lines[0], err
    assert os.listdir(tmp_path) == []


def test_levels_in_range_are_accepted_by_the_option_check():
    from sketchwb_core.filterbank import MAX_LEVEL

    from freecad_sketchwb.cli.batch import check_options

    for level in (-MAX_LEVEL, -1.5, 0, 3.25, MAX_LEVEL):
        assert check_options("smooth", level=level).level == level
    assert check_options("smooth", continuity="c2").continuity == "C2"
    assert check_options("remove-knots", continuity="C1", count=3.0).count == 3


# ------------------------------------------------------------ many files
def copy_of(src: Path, dest: Path) -> Path:
    dest.write_bytes(src.read_bytes())
    return dest


def damaged_copy(src: Path, dest: Path, n: int = 300) -> Path:
    data = src.read_bytes()
    k = len(data) // 2
    dest.write_bytes(data[:k] + data[k + n :])
    return dest


def test_a_folder_is_processed_file_by_file_with_a_summary_table(shared_data, tmp_path, capsys):
    screw = shared_data / "cad" / "screw.step"
    folder = tmp_path / "in"
    folder.mkdir()
    copy_of(screw, folder / "a.step")
    damaged_copy(screw, folder / "b-damaged.step")
    copy_of(screw, folder / "c.stp")
    (folder / "notes.txt").write_text("not a CAD file\n")
    out = tmp_path / "out"  # made by the batch
    report_file = tmp_path / "report.json"
    rc, stdout, err = run_cli("batch", str(folder), "--operation", "smooth", "-o", str(out), "--jobs", "2",
                              "--report", str(report_file), capsys=capsys)
    assert rc == 2
    assert sorted(os.listdir(out)) == ["a.step", "c.stp"]
    assert sorted(os.listdir(tmp_path)) == ["in", "out", "report.json"]  # no temp file beside the report
    doc = json.loads(report_file.read_text())
    statuses = {Path(e["input"]).name: e["status"] for e in doc["files"]}
    assert statuses == {"a.step": "done", "b-damaged.step": "error", "c.stp": "done"}
    a_report = next(e["report"] for e in doc["files"] if e["input"].endswith("a.step"))
    assert a_report["totals"]["poles_after"] == sum(c.NbPoles() for c in bspline_curves(read(out / "a.step")))
    for name in ("a.step", "c.stp"):
        back = read(out / name)
        assert counts(back) == (22, 10) and BRepCheck_Analyzer(back).IsValid()
    lines = stdout.splitlines()
    assert lines[0].split() == ["file", "replaced", "kept", "poles", "before", "poles", "after", "max", "deviation",
                                "status", "seconds"]
    rows = {ln.split()[0]: ln.split() for ln in lines[2:5]}
    assert rows["a.step"][6] == rows["c.stp"][6] == "done"
    assert rows["a.step"][1:5] == rows["c.stp"][1:5] and int(rows["a.step"][4]) < int(rows["a.step"][3])
    assert rows["b-damaged.step"][1:7] == ["-"] * 5 + ["error"]
    assert lines[5].startswith("3 files in ") and lines[5].endswith("2 done, 1 error")
    errors = err.strip().splitlines()
    assert len(errors) == 1 and errors[0].startswith(f"sketchwb: error: {folder / 'b-damaged.step'}: the STEP file is damaged")


def test_resume_skips_outputs_newer_than_their_input(shared_data, tmp_path, capsys):
    src = copy_of(shared_data / "cad" / "screw.step", tmp_path / "screw.step")
    out = tmp_path / "out.step"
    argv = ["batch", str(src), "--operation", "smooth", "-o", str(out), "--resume"]
    rc, stdout, _ = run_cli(*argv, capsys=capsys)
    assert rc == 0 and "written to" in stdout
    first = out.stat().st_mtime_ns
    rc, stdout, err = run_cli(*argv, capsys=capsys)
    assert rc == 0 and stdout == ""
    assert err.strip() == f"sketchwb: {src}: skipped: the output exists and is newer than the input (--resume)"
    assert out.stat().st_mtime_ns == first
    os.utime(src, ns=(first + 10**9, first + 10**9))  # the input changed after the output was made
    rc, stdout, _ = run_cli(*argv, capsys=capsys)
    assert rc == 0 and "written to" in stdout and out.stat().st_mtime_ns != first


@pytest.mark.parametrize("case", ["output is a file", "same name twice", "output replaces input", "empty folder"])
def test_impossible_file_plans_are_refused(tmp_path, capsys, case):
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    for d in ("a", "b"):
        (tmp_path / d / "x.step").write_text("x")
    (tmp_path / "file.step").write_text("x")
    (tmp_path / "empty").mkdir()
    argv, message = {
        "output is a file": ([str(tmp_path / "a"), "-o", str(tmp_path / "file.step")], "-o must be a folder"),
        "same name twice": ([str(tmp_path / "a"), str(tmp_path / "b"), "-o", str(tmp_path / "o")], "would both be written to"),
        "output replaces input": ([str(tmp_path / "a"), str(tmp_path / "file.step"), "-o", str(tmp_path / "a")], "would replace its input"),
        "empty folder": ([str(tmp_path / "empty"), "-o", str(tmp_path / "o")], "no STEP, IGES or BREP files"),
    }[case]
    before = sorted(p.name for p in tmp_path.rglob("*"))
    rc, _, err = run_cli("batch", *argv, "--operation", "smooth", capsys=capsys)
    assert rc == 2 and message in err and len(err.strip().splitlines()) == 1, err
    assert sorted(p.name for p in tmp_path.rglob("*")) == before


# ------------------------------------------------------ never lose work
def occ_step_round_trip(shape, path: Path) -> tuple[int, int]:
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    w = STEPControl_Writer()
    assert w.Transfer(shape, STEPControl_AsIs) == IFSelect_RetDone and w.Write(str(path)) == IFSelect_RetDone
    return counts(read(path))


def test_a_shape_opencascade_does_not_round_trip_is_still_written(shared_data, tmp_path, capsys):
    """Free copies of three edges: STEP reads them back as extra edges, input and output alike."""
    screw = read(shared_data / "cad" / "screw.step")
    comp, b = TopoDS_Compound(), BRep_Builder()
    b.MakeCompound(comp)
    b.Add(comp, screw)
    for e in shapes(screw, TopAbs_EDGE)[:3]:
        b.Add(comp, e)
    src = tmp_path / "with-free-edges.brep"
    assert BRepTools.Write_s(comp, str(src))
    assert counts(read(src)) == (22, 10)
    own = occ_step_round_trip(comp, tmp_path / "plain.step")
    assert own[0] > 22  # OpenCASCADE's own round trip changes the edge count
    out = tmp_path / "out.step"
    rc, stdout, err = run_cli("batch", str(src), "--operation", "smooth", "-o", str(out), "--json", capsys=capsys)
    assert rc == 0, err
    report = json.loads(stdout)
    assert report["status"] == "written" and report["totals"]["replaced"] >= 1
    assert counts(read(out)) == own
    assert (report["readback"]["expected"]["edges"], report["readback"]["expected"]["faces"]) == own


def test_a_result_that_does_not_read_back_is_kept_as_brep(shared_data, tmp_path, monkeypatch, capsys):
    import argparse

    from freecad_sketchwb import occ
    from freecad_sketchwb.cli.batch import _report_single

    real = occ.write_shape

    def failing_step_writer(shape, path, verify=True, reference=None):
        if Path(path).suffix != ".brep":
            facts = {"edges": 21, "faces": 10, "invalid_faces": [3]}
            raise occ.ReadBackError(f"{path}: simulated read-back failure; not written", facts, facts)
        return real(shape, path, verify, reference)

    monkeypatch.setattr(occ, "write_shape", failing_step_writer)
    src = shared_data / "cad" / "screw.step"
    out = tmp_path / "out.step"
    report = process_file(src, out)
    kept = tmp_path / "out.brep"
    assert report["status"] == "kept as BREP" and report["kept_as"] == str(kept)
    assert "simulated read-back failure" in report["error"]
    assert os.listdir(tmp_path) == ["out.brep"]  # not the requested file, no temp file
    back = read(kept)
    assert counts(back) == (22, 10) and BRepCheck_Analyzer(back).IsValid()
    assert bspline_poles(back)[0] < bspline_poles(read(src))[0]  # the work is in it
    args = argparse.Namespace(json=False)
    rc = _report_single(args, {"status": "kept as BREP", "report": report, "error": report["error"]})
    outerr = capsys.readouterr()
    assert rc == 2
    assert f"written to {kept} in" in outerr.out
    assert outerr.err.strip() == (
        f"sketchwb: error: {report['error']}; the result is kept in {kept} (BREP, which round-trips exactly)"
    )


def test_sigterm_during_a_batch_write_leaves_no_temporary_file(shared_data, tmp_path):
    import signal
    import subprocess
    import time

    folder = tmp_path / "in"
    folder.mkdir()
    for name in ("a.step", "b.step"):
        copy_of(shared_data / "cad" / "screw.step", folder / name)
    out = tmp_path / "out"
    root = Path(__file__).resolve().parents[2]
    proc = subprocess.Popen(
        [sys.executable, "-m", "freecad_sketchwb.cli", "batch", str(folder), "--operation", "smooth", "-o", str(out),
         "--jobs", "2"],
        cwd=str(root), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
    )
    try:
        deadline, seen = time.monotonic() + 240, []
        while time.monotonic() < deadline and proc.poll() is None and not seen:
            seen = [n for n in (os.listdir(out) if out.is_dir() else []) if n.startswith(".") and n.endswith(".tmp")]
            time.sleep(0.002)
        assert seen, "no temporary output file was seen before the batch ended"
        os.kill(proc.pid, signal.SIGTERM)
        proc.wait(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == -signal.SIGTERM, proc.stderr.read()[-2000:]
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:  # the workers and the fork server are gone with it
        try:
            os.killpg(proc.pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.1)
    else:
        pytest.fail("processes of the stopped batch are still running")
    left = os.listdir(out)
    assert not [n for n in left if n.startswith(".")], left
    for name in left:  # whatever was placed before the signal is whole
        assert counts(read(out / name)) == (22, 10)


def test_batch_on_a_dask_cluster(shared_data, tmp_path, capsys):
    distributed = pytest.importorskip("distributed", reason="dask.distributed is not installed (the dask extra)")
    screw = shared_data / "cad" / "screw.step"
    a = copy_of(screw, tmp_path / "a.step")
    bad = damaged_copy(screw, tmp_path / "bad.step")
    out = tmp_path / "out"
    with distributed.LocalCluster(n_workers=1, processes=False, threads_per_worker=1, dashboard_address=None) as cluster:
        rc, stdout, err = run_cli(
            "batch", str(a), str(bad), "--operation", "smooth", "-o", str(out), "--scheduler", cluster.scheduler_address,
            "--json", capsys=capsys,
        )
    assert rc == 2
    doc = json.loads(stdout)
    assert [(Path(e["input"]).name, e["status"]) for e in doc["files"]] == [("a.step", "done"), ("bad.step", "error")]
    assert sorted(os.listdir(out)) == ["a.step"] and counts(read(out / "a.step")) == (22, 10)
    assert "the STEP file is damaged" in err


def test_an_unreachable_scheduler_is_one_error(shared_data, tmp_path, capsys, monkeypatch):
    pytest.importorskip("distributed", reason="dask.distributed is not installed (the dask extra)")
    from freecad_sketchwb.cli import batch

    monkeypatch.setattr(batch, "SCHEDULER_TIMEOUT", 2.0)
    src = copy_of(shared_data / "cad" / "screw.step", tmp_path / "a.step")
    rc, _, err = run_cli("batch", str(src), "--operation", "smooth", "-o", str(tmp_path / "o.step"),
                         "--scheduler", "tcp://127.0.0.1:9", capsys=capsys)
    assert rc == 2 and err.startswith("sketchwb: error: --scheduler tcp://127.0.0.1:9: cannot reach")
    assert len(err.strip().splitlines()) == 1
    assert os.listdir(tmp_path) == ["a.step"]


# --------------------------------------------------- every shared file (slow)
@pytest.mark.slow
def test_the_benchmark_on_the_two_smallest_shared_files_and_a_damaged_copy(shared_data):
    """``benchmarks/batch_shared_files.py --smallest 2``: its table gives each file's status."""
    import subprocess

    root = Path(__file__).resolve().parents[2]
    cad = sorted((p for p in (shared_data / "cad").iterdir() if p.suffix.lower() in (".step", ".stp", ".iges", ".igs")),
                 key=lambda p: p.stat().st_size)
    proc = subprocess.run(
        [sys.executable, str(root / "benchmarks" / "batch_shared_files.py"), "--smallest", "2", "--no-crash", "--jobs", "2"],
        cwd=str(root), capture_output=True, text=True, timeout=900,
        env=dict(os.environ, SKETCHWB_SHARED_DATA=str(shared_data)),
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    lines = proc.stdout.splitlines()
    head = next(i for i, ln in enumerate(lines) if ln.startswith("file "))
    end = next(i for i in range(head, len(lines)) if " files in " in lines[i])  # the batch's count line
    rows = {ln.split()[0]: ln.split() for ln in lines[head + 2 : end]}
    assert {name: row[-2] for name, row in rows.items()} == {cad[0].name: "done", cad[1].name: "done",
                                                             "damaged-screw.step": "error"}
    for name in (cad[0].name, cad[1].name):
        replaced, kept, before, after = map(int, rows[name][1:5])
        assert replaced >= 1 and after <= before
    assert "wall time" in proc.stdout
