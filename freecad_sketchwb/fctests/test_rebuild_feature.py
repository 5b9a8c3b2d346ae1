"""FreeCAD-side tests of the Remove knots object's method ``rebuild`` (thesis 2.6).

Oracles: OpenCASCADE's ``distToShape`` from dense samples of both edges (the
two-sided distance), ``NbPoles`` and ``Degree`` of the result's
``Part.BSplineCurve``, and :func:`sketchwb_core.rebuild.rebuild_to_tolerance`
run here directly on the source edge's curve (read back from OCC), outside the
feature and its cache.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import unittest

import numpy as np

import FreeCAD as App

from sketchwb_core.bspline import CurveError
from sketchwb_core.rebuild import rebuild_to_tolerance

from freecad_sketchwb.fctests.common import (
    DocumentCase,
    assert_same_curves,
    dist_to_shape,
    edge_curve,
    noisy_curve,
    shape_curves,
    vec,
    zigzag,
)
from freecad_sketchwb.features import remove_knots as rk_mod

#: Saved by version 0.1.0 (before ``rebuild``): RemoveKnots (count 20, standard),
#: RemoveKnotsTol (tolerance 0.25, lsq, C1) of the zig-zag.
OLD_DOC = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                       "tests", "freecad", "data", "workbench_v010_all_features.FCStd")
TOL = 0.02


def two_sided(a, b, n: int = 2001) -> float:
    """Two-sided distance of two edges: OCC's distToShape from ``n`` samples of each onto the other."""
    Pa = np.array([vec(p) for p in a.discretize(Number=n)])
    Pb = np.array([vec(p) for p in b.discretize(Number=n)])
    return float(max(dist_to_shape(b, Pa).max(), dist_to_shape(a, Pb).max()))


def state(doc) -> tuple:
    return ([o.Name for o in doc.Objects], doc.UndoCount)


def hidden(obj, name: str) -> bool:
    return "Hidden" in obj.getEditorMode(name)


class TestRebuildFeature(DocumentCase):
    def source(self):
        return self.add_curve(noisy_curve(6, noise=0.002, dim=3))

    def test_within_the_tolerance_with_the_fewest_poles(self):
        src = self.source()
        obj = rk_mod.make_remove_knots((src, "Edge1"), tolerance=TOL, method="rebuild")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        a, b = src.Shape.Edge1, obj.Shape.Edge1
        d = two_sided(a, b)
        self.assertLessEqual(d, TOL + 1e-9)
        self.assertLessEqual(d, float(obj.MaxDeviation) + 1e-6)  # the reported deviation is an upper bound
        self.assertLessEqual(float(obj.MaxDeviation), TOL)
        want = rebuild_to_tolerance(edge_curve(src), TOL, degree=3)
        self.assertEqual(b.Curve.NbPoles, want.n_poles)
        self.assertEqual(obj.PolesAfter, b.Curve.NbPoles)
        self.assertEqual(obj.PolesBefore, a.Curve.NbPoles)
        self.assertEqual(obj.RemovedCount, obj.PolesBefore - obj.PolesAfter)
        self.assertLess(obj.PolesAfter, obj.PolesBefore // 4)
        self.assertEqual(b.Curve.Degree, 3)
        self.assertTrue(obj.UsedMethod.startswith("rebuild d3"), obj.UsedMethod)
        for ua, ub in ((a.FirstParameter, b.FirstParameter), (a.LastParameter, b.LastParameter)):
            self.assertLess(np.linalg.norm(vec(a.valueAt(ua)) - vec(b.valueAt(ub))), 1e-9)  # C0 ends kept

    def test_degree_property_and_its_visibility(self):
        src = self.source()
        obj = rk_mod.make_remove_knots(src, tolerance=TOL, method="rebuild", degree=4)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertEqual(obj.Degree, "4")
        self.assertFalse(hidden(obj, "Degree"))
        self.assertEqual(obj.Shape.Edge1.Curve.Degree, 4)
        self.assertEqual(obj.Shape.Edge1.Curve.NbPoles, rebuild_to_tolerance(edge_curve(src), TOL, degree=4).n_poles)
        self.assertLessEqual(two_sided(src.Shape.Edge1, obj.Shape.Edge1), TOL + 1e-9)
        obj.Method = "lsq"
        self.assertTrue(hidden(obj, "Degree"))
        obj.Method = "rebuild"
        self.assertFalse(hidden(obj, "Degree"))
        other = rk_mod.make_remove_knots(src, tolerance=0.1, method="lsq", name="RKlsq")
        self.assertTrue(hidden(other, "Degree"))
        self.assertEqual(other.Degree, rk_mod.DEFAULT_DEGREE)

    def test_count_mode_refused_in_one_line_nothing_added(self):
        src = self.source()
        self.doc.recompute()
        before = state(self.doc)
        with self.assertRaises(CurveError) as cm:
            rk_mod.make_remove_knots(src, count=3, method="rebuild")
        msg = str(cm.exception)
        self.assertNotIn("\n", msg)
        self.assertIn("tolerance", msg)
        with self.assertRaisesRegex(CurveError, "degree must be one of"):
            rk_mod.make_remove_knots(src, tolerance=TOL, method="rebuild", degree=9)
        self.assertEqual(state(self.doc), before)

    def test_count_mode_set_on_an_object_keeps_its_result(self):
        src = self.source()
        obj = rk_mod.make_remove_knots(src, tolerance=TOL, method="rebuild")
        self.doc.recompute()
        shape = shape_curves(obj)
        obj.Mode = "count"
        self.doc.recompute()
        self.assertEqual(obj.Mode, "tolerance")  # the edit that cannot be computed is taken back
        assert_same_curves(self, shape_curves(obj), shape, exact=True)

    def test_saved_document_keeps_it(self):
        src = self.source()
        rk_mod.make_remove_knots((src, "Edge1"), tolerance=TOL, method="rebuild", degree="keep", name="RB")
        self.doc.recompute()
        before = shape_curves(self.doc.getObject("RB"))
        doc = self.reopen()
        obj = doc.getObject("RB")
        self.assertIsInstance(obj.Proxy, rk_mod.RemoveKnotsFeature)
        self.assertEqual((obj.Mode, float(obj.Tolerance), obj.Method, obj.Degree), ("tolerance", TOL, "rebuild", "keep"))
        self.assertFalse(hidden(obj, "Degree"))
        assert_same_curves(self, shape_curves(obj), before, exact=False)  # as saved (BREP text)
        obj.touch()
        doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        assert_same_curves(self, shape_curves(obj), before, exact=False)  # recomputed: equal up to rounding
        self.assertEqual(obj.Shape.Edge1.Curve.NbPoles, obj.PolesAfter)

    def test_one_transaction_undone_in_one_step(self):
        self.doc.UndoMode = 1
        src = self.source()
        self.doc.openTransaction("Remove knots")
        rk_mod.make_remove_knots(src, tolerance=TOL, method="rebuild")
        self.doc.recompute()
        self.doc.commitTransaction()
        self.doc.undo()
        self.assertEqual([o.Name for o in self.doc.Objects], ["Stroke"])


class TestRebuildOldDocument(unittest.TestCase):
    """A document saved before ``rebuild``: its methods kept, ``rebuild`` offered."""

    def setUp(self):
        if not os.path.exists(OLD_DOC):
            self.skipTest(f"{OLD_DOC} missing")
        self.tmp = tempfile.mkdtemp(prefix="sketchwb-old-")
        self.path = os.path.join(self.tmp, "old.FCStd")
        shutil.copy(OLD_DOC, self.path)

    def tearDown(self):
        for name in list(App.listDocuments()):
            if App.getDocument(name).FileName == self.path:
                App.closeDocument(name)
        shutil.rmtree(self.tmp, ignore_errors=True)

    def test_opens_with_its_methods_and_offers_rebuild(self):
        doc = App.openDocument(self.path)
        rk, tol = doc.getObject("RemoveKnots"), doc.getObject("RemoveKnotsTol")
        self.assertEqual((rk.Method, tol.Method, tol.Continuity), ("standard", "lsq", "C1"))
        for obj in (rk, tol):
            self.assertEqual(tuple(obj.getEnumerationsOfProperty("Method")), rk_mod.METHODS)
            self.assertEqual(obj.Degree, rk_mod.DEFAULT_DEGREE)
            self.assertTrue(hidden(obj, "Degree"))
        tol.Method = "rebuild"
        doc.recompute()
        self.assertTrue(tol.isValid(), tol.getStatusString())
        src = doc.getObject("Zigzag").Shape.Edge1
        self.assertLessEqual(two_sided(src, tol.Shape.Edge1), float(tol.Tolerance) + 1e-9)
        self.assertEqual(tol.Shape.Edge1.Curve.NbPoles,
                         rebuild_to_tolerance(edge_curve(doc.getObject("Zigzag")), float(tol.Tolerance),
                                              continuity="C1").n_poles)
        self.assertEqual(tol.RemovedCount, tol.PolesBefore - tol.PolesAfter)
        self.assertEqual(zigzag().n_poles, tol.PolesBefore)
