"""FreeCAD-side tests of property values and of the stroke import.

* A bad input property value on a computed object (a level above the finest,
  a corner angle above 180 degrees, a tolerance of 0) gives exactly one line
  ``sketchwb <Label>: ...`` on the console, no traceback, and the object keeps
  its value and its shape (bit for bit).
* Segment's corner angle is in degrees in its property and its argument; the
  result equals the core's segmentation at that angle in half turns; documents
  that stored the old fraction of a half turn open with it in degrees.
* Remove knots shows the amount of its mode only; ``RemovedCount`` is the
  poles removed, by OCC's count of the poles.
* Imported strokes (CSV, JSON lines, ``.scap``) have the file's numbers, parsed
  here with :mod:`csv` and :mod:`json` (and a few lines for ``.scap``); Fit and
  Segment take the imported object; bad files are refused in one line naming the
  file, and nothing is added.

The console is captured at the file descriptors (FreeCAD's console writes to
them from C++).
"""

from __future__ import annotations

import contextlib
import csv
import ctypes
import json
import math
import os
import tempfile
import unittest

import numpy as np

import FreeCAD as App

from sketchwb_core.bspline import CurveError
from sketchwb_core.segmentation import segment

from freecad_sketchwb.features import fit as fit_mod
from freecad_sketchwb.features import import_points as ip
from freecad_sketchwb.features import remove_knots as rk_mod
from freecad_sketchwb.features import segment as seg_mod
from freecad_sketchwb.features import smooth as smooth_mod
from freecad_sketchwb.features.sources import resolve_curve, resolve_points
from freecad_sketchwb.fctests.common import ADDON_ROOT, DocumentCase, edge_curve, noisy_curve, vec, zigzag

DATA = os.path.join(ADDON_ROOT, "tests", "freecad", "data")
_CHECKOUT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
SHARED = os.environ.get("SKETCHWB_SHARED_DATA") or os.path.join(os.path.dirname(_CHECKOUT), "shared", "data")


@contextlib.contextmanager
def console_capture():
    """Everything written to the process's stdout and stderr meanwhile, as ``out[0]``."""
    out = [""]
    libc = ctypes.CDLL(None)
    with tempfile.TemporaryFile(mode="w+b") as f:
        saved = [os.dup(1), os.dup(2)]
        libc.fflush(None)
        os.dup2(f.fileno(), 1)
        os.dup2(f.fileno(), 2)
        try:
            yield out
        finally:
            libc.fflush(None)
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)
            f.seek(0)
            out[0] = f.read().decode("utf-8", "replace")


def message_lines(text: str) -> list[str]:
    """Console lines that are messages (the recompute progress bar of freecadcmd left out)."""
    lines = text.replace("\r", "\n").replace("\t", "\n").splitlines()
    return [ln for ln in lines if ln.strip() and not ln.strip().startswith("(") and "Recompute..." not in ln]


def state(doc) -> tuple:
    return ([o.Name for o in doc.Objects], doc.UndoCount)


# ------------------------------------------------------------------ property values
class TestBadPropertyValues(DocumentCase):
    def recompute_captured(self) -> list[str]:
        with console_capture() as out:
            self.doc.recompute()
        return message_lines(out[0])

    def assert_one_line(self, lines: list[str], label: str, words: str) -> None:
        self.assertEqual(len(lines), 1, lines)
        self.assertTrue(lines[0].startswith(f"sketchwb {label}: "), lines)
        self.assertIn(words, lines[0])
        self.assertNotIn("Traceback", lines[0])

    def test_smooth_level_out_of_range_one_line_shape_kept(self):
        src = self.add_curve(noisy_curve(4))
        obj = smooth_mod.make_smooth(src, 2.5, "C0")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        before = edge_curve(obj)
        obj.Level = 99
        lines = self.recompute_captured()
        self.assert_one_line(lines, obj.Label, "level must be a finite number in [0, 4]")
        self.assertIn("kept Level = 2.5", lines[0])
        self.assertEqual(obj.Level, 2.5)
        self.assertTrue(obj.isValid(), obj.getStatusString())
        after = edge_curve(obj)
        np.testing.assert_array_equal(after.poles, before.poles)
        np.testing.assert_array_equal(after.knots, before.knots)
        obj.Level = 3.0  # a good value computes again: 2**3 + 3 poles
        self.assertEqual(self.recompute_captured(), [])
        self.assertEqual(obj.PoleCount, 11)

    def test_segment_corner_angle_above_180_one_line(self):
        src = self.add_curve(zigzag())
        obj = seg_mod.make_segment((src, "Edge1"))
        self.doc.recompute()
        before = [e.Length for e in obj.Shape.Edges]
        obj.CornerAngle = 300
        lines = self.recompute_captured()
        self.assert_one_line(lines, obj.Label, "corner angle threshold is in degrees")
        self.assertAlmostEqual(float(obj.CornerAngle.getValueAs("deg")), 40.0, places=12)
        self.assertEqual([e.Length for e in obj.Shape.Edges], before)

    def test_remove_knots_tolerance_zero_one_line(self):
        src = self.add_curve(zigzag())
        obj = rk_mod.make_remove_knots((src, "Edge1"), tolerance=0.25)
        self.doc.recompute()
        poles = edge_curve(obj).poles.copy()
        obj.Tolerance = 0.0
        lines = self.recompute_captured()
        self.assert_one_line(lines, obj.Label, "tolerance must be a distance > 0")
        self.assertEqual(float(obj.Tolerance), 0.25)
        np.testing.assert_array_equal(edge_curve(obj).poles, poles)

    def test_a_new_object_with_a_bad_value_still_fails_its_recompute(self):
        obj = smooth_mod.make_smooth(self.add_curve(noisy_curve(4)), 7.5, "C0")
        with console_capture():
            self.doc.recompute()
        self.assertFalse(obj.isValid())
        self.assertIn("level must be a finite number in [0, 4]", obj.getStatusString())
        self.assertEqual(obj.Level, 7.5)


# ------------------------------------------------------------------ Segment in degrees
class TestSegmentCornerAngle(DocumentCase):
    def test_degrees_in_property_and_argument_equal_the_core_in_half_turns(self):
        src = self.add_curve(zigzag())
        a = seg_mod.make_segment((src, "Edge1"))
        b = seg_mod.make_segment((src, "Edge1"), threshold=12.6, name="Low")
        self.doc.recompute()
        self.assertEqual(float(a.CornerAngle.getValueAs("deg")), 40.0)
        self.assertEqual(float(b.CornerAngle.getValueAs("deg")), 12.6)
        plane = seg_mod.plane_curve(zigzag())
        np.testing.assert_array_equal(a.ProposedParameters, segment(plane, "multiscale").params)
        np.testing.assert_array_equal(b.ProposedParameters, segment(plane, "multiscale", 12.6 / 180).params)
        b.CornerAngle = 171.0  # no corner of the zig-zag turns that much
        self.doc.recompute()
        self.assertEqual((list(b.AcceptedParameters), b.SegmentCount), ([], 1))

    def test_the_other_methods_threshold_is_hidden(self):
        src = self.add_curve(zigzag())
        obj = seg_mod.make_segment((src, "Edge1"))
        self.assertIn("Hidden", obj.getEditorMode("Threshold"))
        self.assertNotIn("Hidden", obj.getEditorMode("CornerAngle"))
        obj.Method = "thesis"
        self.assertIn("Hidden", obj.getEditorMode("CornerAngle"))
        self.assertNotIn("Hidden", obj.getEditorMode("Threshold"))

    def test_old_documents_store_half_turns_and_open_in_degrees(self):
        src = self.add_curve(zigzag())
        obj = seg_mod.make_segment((src, "Edge1"), accepted=[0.5])
        self.doc.recompute()
        obj.removeProperty("CornerAngle")  # as version 0.1.0 saved it: the threshold in half turns
        obj.Threshold = 0.3
        doc = self.reopen()
        obj = doc.getObject("Segment")
        self.assertAlmostEqual(float(obj.CornerAngle.getValueAs("deg")), 54.0, places=9)
        self.assertEqual(obj.Threshold, -1.0)
        obj.touch()
        doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        plane = seg_mod.plane_curve(zigzag())
        np.testing.assert_allclose(obj.ProposedParameters, segment(plane, "multiscale", 0.3).params, atol=0)

    def test_saved_fixture_opens_with_the_default_angle(self):
        fixture = os.path.join(DATA, "workbench_v010_all_features.FCStd")
        if not os.path.exists(fixture):
            self.skipTest(f"{fixture} missing")
        doc = App.openDocument(fixture)
        try:
            seg = doc.getObject("Segment")
            self.assertEqual((seg.Method, seg.Threshold), ("multiscale", -1.0))
            self.assertEqual(float(seg.CornerAngle.getValueAs("deg")), 40.0)
        finally:
            App.closeDocument(doc.Name)


# ------------------------------------------------------------------ Remove knots mode
class TestRemoveKnotsMode(DocumentCase):
    def test_the_object_shows_its_mode_and_the_poles_removed(self):
        src = self.add_curve(zigzag())
        tol = rk_mod.make_remove_knots((src, "Edge1"), tolerance=0.25)
        cnt = rk_mod.make_remove_knots((src, "Edge1"), count=10, name="ByCount")
        self.doc.recompute()
        self.assertIn("Hidden", tol.getEditorMode("Count"))
        self.assertNotIn("Hidden", tol.getEditorMode("Tolerance"))
        self.assertIn("Hidden", cnt.getEditorMode("Tolerance"))
        self.assertNotIn("Hidden", cnt.getEditorMode("Count"))
        n_src = src.Shape.Edge1.Curve.NbPoles
        for obj in (tol, cnt):
            self.assertEqual(obj.RemovedCount, n_src - obj.Shape.Edge1.Curve.NbPoles)
        self.assertEqual(cnt.RemovedCount, 10)
        doc = self.reopen()
        again = doc.getObject("RemoveKnots")
        self.assertIn("Hidden", again.getEditorMode("Count"))
        again.Mode = "count"
        self.assertNotIn("Hidden", again.getEditorMode("Count"))
        self.assertIn("Hidden", again.getEditorMode("Tolerance"))


# ------------------------------------------------------------------ import
def scap_strokes(path: str) -> list[np.ndarray]:
    """The samples ``(x, y)`` of each stroke of a ``.scap`` file, read here line by line."""
    strokes, cur = [], None
    with open(path) as f:
        for raw in f:
            line = raw.strip()
            if line == "{":
                cur = []
            elif line == "}":
                strokes.append(np.array(cur, dtype=float))
                cur = None
            elif cur is not None and line and line[0] not in "#@":
                cur.append([float(v) for v in line.split()[:2]])
    return strokes


def wire_points(shape) -> np.ndarray:
    return np.array([vec(v.Point) for v in shape.OrderedVertexes])


class TestImportPoints(DocumentCase):
    def write(self, name: str, text: str) -> str:
        path = os.path.join(self.tmp, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    def test_csv_points_are_the_files_numbers(self):
        rows = [[0.5 * i, math.sin(0.4 * i), 0.25 * i] for i in range(30)]
        path = self.write("pts.csv", "x,y,t\n" + "".join(f"{x!r},{y!r},{t!r}\n" for x, y, t in rows))
        with open(path) as f:
            want = np.array([[float(r["x"]), float(r["y"]), 0.0] for r in csv.DictReader(f)])
        obj = ip.make_imported_points(path, self.doc)
        np.testing.assert_array_equal(wire_points(obj.Shape), want)
        pts = ip.make_imported_points(path, self.doc, name="AsPoints", as_points=True)
        self.assertEqual(pts.Shape.ShapeType, "Compound")
        np.testing.assert_array_equal(np.array([vec(v.Point) for v in pts.Shape.Vertexes]), want)
        self.assertEqual((obj.PointCount, obj.StrokeCount, obj.StrokeIndex), (30, 1, -1))

    def test_jsonl_strokes_one_object_each(self):
        path = os.path.join(DATA, "import_two_strokes.jsonl")
        with open(path) as f:
            want = [np.array([p[:2] + [0.0] for p in json.loads(line)["points"]]) for line in f if line.strip()]
        before = len(self.doc.Objects)
        objs = ip.import_file(path, self.doc)
        self.assertEqual(len(objs), len(want))
        for obj, W in zip(objs, want):
            np.testing.assert_array_equal(wire_points(obj.Shape), W)
        group = [o for o in self.doc.Objects if o.TypeId == "App::DocumentObjectGroup"]
        self.assertEqual(len(group), 1)
        self.assertEqual([o.Name for o in group[0].Group], [o.Name for o in objs])
        self.assertEqual(len(self.doc.Objects), before + len(want) + 1)
        one = ip.make_imported_points(path, self.doc, stroke=1, name="Second")
        np.testing.assert_array_equal(wire_points(one.Shape), want[1])

    def test_scap_strokes_are_the_files_numbers(self):
        path = os.path.join(DATA, "import_corner.scap")
        want = scap_strokes(path)
        obj = ip.make_imported_points(path, self.doc)
        wires = obj.Shape.Wires
        self.assertEqual(len(wires), len(want))
        for w, W in zip(wires, want):
            np.testing.assert_array_equal(wire_points(w)[:, :2], W)

    def test_fit_and_segment_take_the_imported_stroke(self):
        path = os.path.join(DATA, "import_two_strokes.jsonl")
        with open(path) as f:
            first = np.array(json.loads(f.readline())["points"])[:, :2]
        obj = ip.make_imported_points(path, self.doc, stroke=0)
        P = resolve_points([(obj, ())]).points
        np.testing.assert_array_equal(P[:, :2], first)
        curve = resolve_curve([(obj, ())], what="Segment").curve
        self.assertEqual(curve.degree, 1)
        fit = fit_mod.make_fit(obj, doc=self.doc)
        seg = seg_mod.make_segment(obj, doc=self.doc)
        vtx = ip.make_imported_points(path, self.doc, stroke=0, as_points=True, name="Samples")
        fit_v = fit_mod.make_fit(vtx, doc=self.doc, name="FitSamples")
        self.doc.recompute()
        for o in (fit, seg, fit_v):
            self.assertTrue(o.isValid(), f"{o.Name}: {o.getStatusString()}")
        self.assertEqual(fit.PointCount, first.shape[0])
        self.assertEqual(fit_v.PointCount, first.shape[0])
        corner = np.array([40.0, 0.0])  # the drawn L turns there (by construction of the file)
        self.assertEqual(seg.SegmentCount, 2)
        self.assertLess(float(np.linalg.norm(vec(seg.SplitPoints[0])[:2] - corner)), 2.0)

    def test_bad_files_are_refused_in_one_line_and_add_nothing(self):
        big = os.path.join(self.tmp, "big.csv")
        with open(big, "wb") as f:
            f.truncate(300 * 2**20)  # sparse: nothing is written
        cases = {
            os.path.join(self.tmp, "missing.csv"): "no such file",
            self.tmp: "is a folder",
            self.write("empty.jsonl", ""): "the file is empty",
            self.write("bad.jsonl", '{"points": [[0, 0, 0], [1, 1, 5]]}\n{"points": [[0, 0, 0], [1, "a", 5]]}\n'):
                "line 2",
            self.write("nan.csv", "x,y\n0,0\nnan,1\n"): "line 3",
            self.write("bad.csv", "x,y\n0,0\n\n# a note\n1,a\n"): "line 5",
            self.write("nan.jsonl", '{"points": [[0, 0, 0], [NaN, 1, 5]]}\n'): "line 1",
            self.write("bad.scap", "#10 10\n{\n#0 0\n1 2 0.5\n1 b 0\n}\n"): ":5:",
            self.write("dot.jsonl", '{"points": [[3, 4, 0], [3, 4, 9]]}\n'): "two distinct points",
            self.write("pts.dat", "1,2\n"): "unknown format",
            big: "larger than",
        }
        before = state(self.doc)
        for path, words in cases.items():
            for call in (ip.import_file, ip.make_imported_points):
                with self.subTest(path=os.path.basename(path), call=call.__name__):
                    with self.assertRaises(CurveError) as ctx:
                        call(path, self.doc)
                    text = str(ctx.exception)
                    self.assertIn(path, text)
                    self.assertIn(words, text)
                    self.assertNotIn("\n", text)
        self.assertEqual(state(self.doc), before)

    def test_too_many_samples_refused(self):
        path = self.write("many.csv", "".join(f"{i},{i % 7}\n" for i in range(50)))
        saved = ip.MAX_IMPORT_POINTS
        ip.MAX_IMPORT_POINTS = 49
        try:
            with self.assertRaisesRegex(CurveError, "50 samples, more than the 49"):
                ip.make_imported_points(path, self.doc)
        finally:
            ip.MAX_IMPORT_POINTS = saved
        self.assertEqual(len(self.doc.Objects), 0)

    def test_shared_data_strokes(self):
        jsonl = os.path.join(SHARED, "strokes", "dollar1-s02-s05.jsonl")
        scap = os.path.join(SHARED, "sketches", "handdrawn_SA_cluster.scap")
        if not (os.path.exists(jsonl) and os.path.exists(scap)):
            self.skipTest(f"real strokes not found under {SHARED}; set SKETCHWB_SHARED_DATA")
        with open(jsonl) as f:
            first = np.array(json.loads(f.readline())["points"], dtype=float)[:, :2]
        obj = ip.make_imported_points(jsonl, self.doc, stroke=0)
        keep = np.r_[True, np.any(first[1:] != first[:-1], axis=1)]  # a polyline has no repeated vertex
        np.testing.assert_array_equal(wire_points(obj.Shape)[:, :2], first[keep])
        fit = fit_mod.make_fit(obj, doc=self.doc)
        want = scap_strokes(scap)
        sk = ip.make_imported_points(scap, self.doc, name="Handdrawn")
        self.doc.recompute()
        self.assertTrue(fit.isValid(), fit.getStatusString())
        drawn = [W for W in want if np.unique(W, axis=0).shape[0] >= 2]
        self.assertEqual(len(sk.Shape.Wires), len(drawn))
        self.assertEqual(sk.SkippedStrokes, len(want) - len(drawn))
        W = drawn[0]
        keep = np.r_[True, np.any(W[1:] != W[:-1], axis=1)]
        np.testing.assert_array_equal(wire_points(sk.Shape.Wires[0])[:, :2], W[keep])


if __name__ == "__main__":  # pragma: no cover
    unittest.main()
