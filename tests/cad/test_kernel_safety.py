"""The OpenCASCADE kernel is contained: null shapes, damaged files and kernel crashes end in one error.

Whatever could crash the process runs in a subprocess, so that a crash shows
as a signal exit status instead of a dead pytest.  Each case also shows, in
its own subprocess, that OpenCASCADE called directly does crash or does say
"done" on the same input: the checks under test are what stands between.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytest.importorskip("OCP")
pytestmark = pytest.mark.cad

from freecad_sketchwb import cli  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PYTHON = sys.executable


def run_python(code: str, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run ``code`` in a fresh interpreter (the checkout on its path); return the finished process."""
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run(
        [PYTHON, "-c", textwrap.dedent(code), *args],
        cwd=str(ROOT), env=env, capture_output=True, text=True, timeout=timeout,
    )


def cut_middle(src: Path, dest: Path, n: int, at: float = 0.5) -> Path:
    """``src`` with ``n`` bytes cut out at the fraction ``at`` of its length."""
    data = src.read_bytes()
    k = int(len(data) * at)
    dest.write_bytes(data[:k] + data[k + n :])
    return dest


# ------------------------------------------------------------------ null shapes
NULL_CALLS = """
import json, sys
import numpy as np
import build123d as bd
from OCP.TopoDS import TopoDS_Edge, TopoDS_Face, TopoDS_Shape
from sketchwb_core.bspline import BSplineCurve, CurveError
from freecad_sketchwb import edges, occ

box = bd.Box(1, 2, 3).wrapped
rec = occ.edge_records(box)[0]
curve = occ.convert_edge(rec.edge).curve
E, F, S = TopoDS_Edge(), TopoDS_Face(), TopoDS_Shape()
calls = {
    "edges.smooth_edge": lambda: edges.smooth_edge(E, -1),
    "edges.edge_to_curve": lambda: edges.edge_to_curve(E),
    "edges.remove_knots_edge": lambda: edges.remove_knots_edge(E, tol=0.1),
    "occ.as_topods_edge": lambda: occ.as_topods_edge(E),
    "occ.convert_edge": lambda: occ.convert_edge(E),
    "occ.split_edge": lambda: occ.split_edge(E, [0.5]),
    "occ.wrap_like": lambda: occ.wrap_like(E),
    "occ.count_topology": lambda: occ.count_topology(S),
    "occ.bounding_diagonal": lambda: occ.bounding_diagonal(S),
    "occ.edge_records": lambda: occ.edge_records(S),
    "occ.face_index_map": lambda: occ.face_index_map(S),
    "occ.face_is_valid": lambda: occ.face_is_valid(F),
    "occ.face_is_valid(edge)": lambda: occ.face_is_valid(rec.edge),
    "occ.invalid_faces": lambda: occ.invalid_faces(S),
    "occ.shape_facts": lambda: occ.shape_facts(S),
    "occ.round_trip": lambda: occ.round_trip(S, "STEP"),
    "occ.write_shape": lambda: occ.write_shape(S, sys.argv[1]),
    "occ.rebuild_edge": lambda: occ.rebuild_edge(E, [], curve),
    "occ.rebuild_edge(face)": lambda: occ.rebuild_edge(rec.edge, [F], curve),
    "occ.replace_edges": lambda: occ.replace_edges(S, {}),
    "occ.replace_edges(edge)": lambda: occ.replace_edges(box, {rec.index: (rec.edge, E)}),
    "occ.faces_after": lambda: occ.faces_after(box, {}, [F]),
    "occ.new_edges_of_faces": lambda: occ.new_edges_of_faces(S, [1], {}),
    "occ.edge_gap": lambda: occ.edge_gap(E, []),
    "occ.edge_surface_distance": lambda: occ.edge_surface_distance(E, []),
    "occ.surface_distances": lambda: occ.surface_distances(np.zeros((1, 3)), F),
}
out = {}
for name, call in calls.items():
    try:
        call()
        out[name] = "no error"
    except CurveError as err:
        out[name] = "CurveError: " + str(err)
    except Exception as err:
        out[name] = type(err).__name__ + ": " + str(err)
print(json.dumps(out))
"""


def test_opencascade_itself_crashes_on_a_null_edge():
    """The fact the checks guard against: OCP called directly on ``TopoDS_Edge()`` dies of a signal."""
    proc = run_python(
        """
        from OCP.BRep import BRep_Tool
        from OCP.TopoDS import TopoDS_Edge
        BRep_Tool.Curve_s(TopoDS_Edge(), 0.0, 0.0)
        """
    )
    if proc.returncode >= 0:
        pytest.skip(f"this OpenCASCADE build does not crash on a null edge (exit {proc.returncode})")
    assert proc.returncode in (-signal.SIGSEGV, -signal.SIGBUS, -signal.SIGABRT)


def test_null_shapes_are_refused_at_every_entry_point(tmp_path):
    target = tmp_path / "out.step"
    proc = run_python(NULL_CALLS, str(target))
    assert proc.returncode == 0, f"crashed or failed (exit {proc.returncode}):\n{proc.stderr[-2000:]}"
    results = json.loads(proc.stdout.strip().splitlines()[-1])
    assert len(results) == 26
    for name, result in results.items():
        assert result.startswith("CurveError: "), (name, result)
        assert "\n" not in result
    assert "null" in results["edges.smooth_edge"]
    assert "must be a face, got a edge" in results["occ.face_is_valid(edge)"]
    assert not target.exists() and os.listdir(tmp_path) == []


def test_a_null_edge_given_to_the_api_is_a_curve_error_in_process():
    """Now that it is checked, the same call is safe in this process too."""
    from OCP.TopoDS import TopoDS_Edge

    from freecad_sketchwb import edges
    from sketchwb_core.bspline import CurveError

    with pytest.raises(CurveError, match="null TopoDS_Edge"):
        edges.smooth_edge(TopoDS_Edge(), -1)


# ------------------------------------------------------------------ damaged files
READ = """
import sys
from OCP.IFSelect import IFSelect_RetDone
from OCP.STEPControl import STEPControl_Reader
from sketchwb_core.bspline import CurveError
from freecad_sketchwb import occ
status = STEPControl_Reader().ReadFile(sys.argv[1])  # what the reader says on its own, no transfer
print("raw:", "done" if status == IFSelect_RetDone else "failed", flush=True)
try:
    shape = occ.read_shape(sys.argv[1])
    print("read", occ.count_topology(shape))
except CurveError as err:
    print("CurveError:", err)
"""


@pytest.mark.parametrize("at", [0.5, 0.3, 0.7])
def test_a_step_file_with_bytes_cut_out_is_refused_naming_the_file(shared_data, tmp_path, at):
    bad = cut_middle(shared_data / "cad" / "screw.step", tmp_path / "screw-cut.step", 300, at)
    proc = run_python(READ, str(bad))
    assert proc.returncode == 0, f"crashed (exit {proc.returncode}):\n{proc.stderr[-2000:]}"
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(("raw:", "read", "CurveError:"))]
    assert lines[0] == "raw: done"  # the reader's status alone says "done"
    assert lines[1].startswith(f"CurveError: {bad}: the STEP file is damaged: "), lines[1]
    assert "entities failed to load" in lines[1]


def test_the_batch_refuses_a_damaged_step_file_and_writes_nothing(shared_data, tmp_path):
    bad = cut_middle(shared_data / "cad" / "screw.step", tmp_path / "screw-cut.step", 300)
    out = tmp_path / "out.step"
    proc = subprocess.run(
        [PYTHON, "-m", "freecad_sketchwb.cli", "batch", str(bad), "--operation", "smooth", "-o", str(out)],
        cwd=str(ROOT), capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 2, proc.stderr[-2000:]
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sketchwb: error: {bad}: the STEP file is damaged")
    assert sorted(os.listdir(tmp_path)) == ["screw-cut.step"]


# ------------------------------------------------------------------ kernel crashes
#: Bytes cut out of hammer.iges where OpenCASCADE's IGES reader crashes in ReadFile
#: (found by cutting 300 bytes at many places; nothing can be checked before that call).
IGES_CRASH_AT, IGES_CRASH_CUT = 237206, 300

RAW_IGES = """
import sys
from OCP.IGESControl import IGESControl_Reader
IGESControl_Reader().ReadFile(sys.argv[1])
print("read")
"""


@pytest.fixture
def crashing_iges(shared_data, tmp_path) -> tuple[Path, int]:
    """A damaged copy of hammer.iges on which OpenCASCADE's reader itself crashes, and the signal."""
    data = (shared_data / "cad" / "hammer.iges").read_bytes()
    path = tmp_path / "hammer-cut.iges"
    path.write_bytes(data[:IGES_CRASH_AT] + data[IGES_CRASH_AT + IGES_CRASH_CUT :])
    raw = run_python(RAW_IGES, str(path))
    if raw.returncode >= 0:
        pytest.skip(f"this OpenCASCADE build reads the damaged IGES file without crashing (exit {raw.returncode})")
    return path, -raw.returncode


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_a_kernel_crash_is_a_per_file_error_and_the_other_files_go_on(shared_data, tmp_path, crashing_iges, capsys, jobs):
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp
    from OCP.TopTools import TopTools_IndexedMapOfShape

    crash, signum = crashing_iges
    good = tmp_path / "screw.step"
    good.write_bytes((shared_data / "cad" / "screw.step").read_bytes())
    out = tmp_path / "out"
    # the crashing file first: with one job the pool must be rebuilt for the good one
    rc = cli.main(["batch", str(crash), str(good), "--operation", "smooth", "-o", str(out), "--jobs", jobs, "--json"])
    captured = capsys.readouterr()
    assert rc == 2
    doc = json.loads(captured.out)
    by_name = {Path(e["input"]).name: e for e in doc["files"]}
    assert by_name["hammer-cut.iges"]["status"] == "crashed"
    assert by_name["hammer-cut.iges"]["status_text"] == f"crashed (signal {signum})"
    assert by_name["screw.step"]["status"] == "done"
    assert doc["totals"] == {"files": 2, "done": 1, "skipped": 0, "error": 0, "crashed": 1, "kept as BREP": 0}
    errors = captured.err.strip().splitlines()
    assert errors == [f"sketchwb: error: {crash}: the worker process crashed (signal {signum}, "
                      f"{signal.Signals(signum).name}) while working on this file; nothing written"]
    assert sorted(os.listdir(out)) == ["screw.step"]  # nothing for the crashed file, no temp files
    r = STEPControl_Reader()
    assert r.ReadFile(str(out / "screw.step")) == IFSelect_RetDone and r.TransferRoots() == 1
    back = r.OneShape()
    em, fm = TopTools_IndexedMapOfShape(), TopTools_IndexedMapOfShape()
    TopExp.MapShapes_s(back, TopAbs_EDGE, em)
    TopExp.MapShapes_s(back, TopAbs_FACE, fm)
    assert (em.Extent(), fm.Extent()) == (22, 10) and BRepCheck_Analyzer(back).IsValid()
