"""FreeCAD-side tests of documents saved by earlier versions: they open, name classes
that still exist at the saved paths, and recompute to the same geometry.

Registered in :mod:`freecad_sketchwb.fctests` (``freecadcmd -t
freecad_sketchwb.fctests`` runs them); pytest collects them through
``tests/freecad/test_registered.py``.  The documents are under
``tests/freecad/data``.

A saved document names every proxy and view provider by module path and class
name (``module="..." class="..."`` in ``Document.xml`` and ``GuiDocument.xml``);
FreeCAD imports that module and takes that attribute when it opens the file.
Oracles: the geometry stored in the file (ASCII BREP, within
:data:`~freecad_sketchwb.fctests.common.BREP_RTOL`), what a new object with the
same settings computes now, and OpenCASCADE's ``distToShape``.
"""

from __future__ import annotations

import ast
import importlib
import os
import re
import shutil
import tempfile
import unittest
import xml.etree.ElementTree as ET
import zipfile

import numpy as np

import FreeCAD as App

from freecad_sketchwb.features import base as base_mod
from freecad_sketchwb.features import fit as fit_mod
from freecad_sketchwb.features import remove_knots as rk_mod
from freecad_sketchwb.features import segment as seg_mod
from freecad_sketchwb.features import smooth as smooth_mod
from freecad_sketchwb.features import smooth_segment as ss_mod
from freecad_sketchwb.fctests.common import (
    ADDON_ROOT,
    assert_same_curves,
    dist_to_shape,
    shape_curves,
    vec,
    zigzag,
)

DATA = os.path.join(ADDON_ROOT, "tests", "freecad", "data")


def saved_classes(path: str, member: str) -> dict:
    """``{object name: (module, class)}`` of the Python proxies in ``member``
    (``Document.xml``: feature proxies, ``GuiDocument.xml``: view providers) of the file."""
    root = ET.fromstring(zipfile.ZipFile(path).read(member))
    out = {}
    for el in root.iter():
        if el.tag not in ("Object", "ViewProvider") or "name" not in el.attrib:
            continue
        py = el.find("./Properties/Property[@name='Proxy']/Python")
        if py is not None and py.get("module"):
            out[el.get("name")] = (py.get("module"), py.get("class"))
    return out


def _class_defined(module: str, cls: str) -> bool:
    path = os.path.join(ADDON_ROOT, *module.split(".")) + ".py"
    if not os.path.exists(path):
        return False
    tree = ast.parse(open(path).read())
    return any(isinstance(n, ast.ClassDef) and n.name == cls for n in tree.body)


class SavedDocumentCase(unittest.TestCase):
    """A copy of :attr:`FIXTURE` in a temporary folder (``self.path``), closed afterwards."""

    FIXTURE = ""

    def setUp(self):
        if not os.path.exists(self.FIXTURE):
            self.skipTest(f"{self.FIXTURE} missing")
        self.tmp = tempfile.mkdtemp(prefix="sketchwb-old-")
        self.path = os.path.join(self.tmp, "old.FCStd")
        shutil.copy(self.FIXTURE, self.path)

    def tearDown(self):
        for name in list(App.listDocuments()):
            if App.getDocument(name).FileName == self.path:
                App.closeDocument(name)
        shutil.rmtree(self.tmp, ignore_errors=True)


class TestSavedBeforeViewProviderChange(SavedDocumentCase):
    """A document saved in the GUI by version 0.1.0 before ``new_feature`` named
    view providers itself (``attach_view`` in features/segment.py): Segment
    (accepted 0.3276, 0.5, 0.6714), Smooth segment (Edge2, level 2.25, C1),
    Remove knots (count 20, standard) of the zig-zag."""

    FIXTURE = os.path.join(DATA, "workbench_saved_before_vp_change.FCStd")

    def test_view_provider_paths_unchanged(self):
        gui_xml = zipfile.ZipFile(self.FIXTURE).read("GuiDocument.xml").decode()
        saved = {c: m for m, c in re.findall(r'module="(freecad_sketchwb[^"]*)" class="(\w+)"', gui_xml)}
        for feat in (seg_mod.SegmentFeature, ss_mod.SmoothSegmentFeature, rk_mod.RemoveKnotsFeature):
            module, _, cls = feat.VIEW_PROVIDER.rpartition(".")
            self.assertEqual(saved.get(cls), module, f"{feat.__name__}: the document names {saved}")
            self.assertTrue(_class_defined(module, cls), f"{feat.VIEW_PROVIDER} is defined")

    def test_reopened_and_recomputed_to_the_same_geometry(self):
        doc = App.openDocument(self.path)
        names = ("Segment", "SmoothSegment", "RemoveKnots")
        saved = {n: shape_curves(doc.getObject(n)) for n in names}  # as version 0.1.0 computed them
        self.assertEqual([len(saved[n]) for n in names], [4, 4, 1])
        for n, cls in zip(names, (seg_mod.SegmentFeature, ss_mod.SmoothSegmentFeature, rk_mod.RemoveKnotsFeature)):
            self.assertIsInstance(doc.getObject(n).Proxy, cls)
            doc.getObject(n).touch()
        doc.getObject("Zigzag").touch()
        doc.recompute()
        for n in names:
            obj = doc.getObject(n)
            self.assertTrue(obj.isValid(), f"{n}: {obj.getStatusString()}")
        # Segment and Smooth segment are exact operations: the same geometry as saved
        for n in ("Segment", "SmoothSegment"):
            assert_same_curves(self, shape_curves(doc.getObject(n)), saved[n], exact=False)
        # Remove knots may improve between versions: the reopened object must compute
        # what a new one with its settings computes now, remove Count knots and stay
        # within its reported deviation (OCC's distToShape)
        rk = doc.getObject("RemoveKnots")
        fresh = rk_mod.make_remove_knots(list(rk.Source), count=rk.Count, method=rk.Method,
                                         continuity=rk.Continuity, doc=doc, name="RemoveKnotsNew")
        doc.recompute()
        assert_same_curves(self, shape_curves(rk), shape_curves(fresh), exact=True)
        self.assertEqual(rk.Shape.Edge1.Curve.NbPoles, saved["RemoveKnots"][0].n_poles)
        src = doc.getObject("Zigzag").Shape.Edge1
        P = np.array([vec(p) for p in src.discretize(Number=301)])
        self.assertLessEqual(float(dist_to_shape(rk.Shape.Edge1, P).max()), float(rk.MaxDeviation.Value) + 1e-9)
        seg = doc.getObject("Segment")
        self.assertEqual(list(seg.AcceptedParameters), [0.3276, 0.5, 0.6714])
        E, S = seg.Shape.Edges, doc.getObject("Zigzag").Shape.Edge1
        self.assertLess(np.linalg.norm(vec(E[1].valueAt(0.5)) - vec(S.valueAt(0.5))), 1e-12)


class TestSavedV010AllFeatures(SavedDocumentCase):
    """A document saved in the GUI by version 0.1.0 while the commands still
    lived in ``gui/cmd_*.py`` modules: one object of every feature.  Zigzag (:func:`~freecad_sketchwb.fctests.common.zigzag`, one
    B-spline edge), Points (a 199-edge polyline), Fit (Points, level 4, tremor
    filter), Smooth (Zigzag Edge1, level 3.4, C1), Segment (Zigzag Edge1,
    accepted 0.3276, 0.5, 0.6714), SmoothSegment (Segment Edge2, level 2.25, C1),
    RemoveKnots (Zigzag Edge1, count 20, standard), RemoveKnotsTol (Zigzag
    Edge1, tolerance 0.25, lsq, C1)."""

    FIXTURE = os.path.join(DATA, "workbench_v010_all_features.FCStd")
    #: Each feature object of the document and the proxy class it must restore to.
    FEATURES = {
        "Fit": fit_mod.FitFeature,
        "Smooth": smooth_mod.SmoothFeature,
        "Segment": seg_mod.SegmentFeature,
        "SmoothSegment": ss_mod.SmoothSegmentFeature,
        "RemoveKnots": rk_mod.RemoveKnotsFeature,
        "RemoveKnotsTol": rk_mod.RemoveKnotsFeature,
    }
    #: Recomputed to the saved geometry: exact operations, or deterministic least squares.
    SAME_GEOMETRY = ("Fit", "Smooth", "Segment", "SmoothSegment")
    REMOVALS = ("RemoveKnots", "RemoveKnotsTol")

    def test_saved_proxy_paths_import_to_the_current_classes(self):
        proxies = saved_classes(self.FIXTURE, "Document.xml")
        self.assertEqual(sorted(proxies), sorted(self.FEATURES))
        for name, (module, cls) in proxies.items():
            found = getattr(importlib.import_module(module), cls, None)
            self.assertIs(found, self.FEATURES[name], f"{name}: {module}.{cls}")

    def test_saved_view_provider_paths_import_to_the_current_classes(self):
        views = saved_classes(self.FIXTURE, "GuiDocument.xml")
        self.assertEqual(sorted(views), sorted(self.FEATURES))
        for name, (module, cls) in views.items():
            found = getattr(importlib.import_module(module), cls, None)
            self.assertIsInstance(found, type, f"{name}: {module}.{cls}")
            current = base_mod.view_provider_class(self.FEATURES[name].VIEW_PROVIDER)
            self.assertIs(found, current, f"{name}: {module}.{cls} is what a new object gets")

    def test_reopened_and_recomputed_to_the_same_geometry(self):
        doc = App.openDocument(self.path)
        zz, points = doc.getObject("Zigzag"), doc.getObject("Points")
        assert_same_curves(self, shape_curves(zz), [zigzag()], exact=False)  # the fixture is what it says
        self.assertEqual(len(points.Shape.Edges), 199)
        saved = {n: shape_curves(doc.getObject(n)) for n in self.FEATURES}  # as version 0.1.0 computed them
        self.assertEqual([len(saved[n]) for n in self.SAME_GEOMETRY], [1, 1, 4, 4])
        for n, cls in self.FEATURES.items():
            self.assertIs(type(doc.getObject(n).Proxy), cls, n)
        for obj in doc.Objects:
            obj.touch()
        doc.recompute()
        for obj in doc.Objects:
            self.assertTrue(obj.isValid(), f"{obj.Name}: {obj.getStatusString()}")
        for n in self.SAME_GEOMETRY:
            with self.subTest(n):
                assert_same_curves(self, shape_curves(doc.getObject(n)), saved[n], exact=False)
        fit, smooth = doc.getObject("Fit"), doc.getObject("Smooth")
        self.assertEqual((fit.Level, fit.TremorFilter, fit.PointCount), (4, True, 200))
        self.assertEqual((smooth.Level, smooth.Continuity), (3.4, "C1"))
        self.assertEqual(list(doc.getObject("Segment").AcceptedParameters), [0.3276, 0.5, 0.6714])

    def test_knot_removals_compute_what_a_new_object_computes(self):
        """Remove knots may improve between versions: each reopened object must
        compute what a new one with its settings computes now and stay within its
        reported deviation, both ways (OCC's distToShape)."""
        doc = App.openDocument(self.path)
        saved = {n: shape_curves(doc.getObject(n)) for n in self.REMOVALS}
        for obj in doc.Objects:
            obj.touch()
        doc.recompute()
        src = doc.getObject("Zigzag").Shape.Edge1
        P = np.array([vec(p) for p in src.discretize(Number=301)])
        for n in self.REMOVALS:
            with self.subTest(n):
                rk = doc.getObject(n)
                self.assertTrue(rk.isValid(), f"{n}: {rk.getStatusString()}")
                amount = {"count": rk.Count} if rk.Mode == "count" else {"tolerance": float(rk.Tolerance)}
                fresh = rk_mod.make_remove_knots(list(rk.Source), method=rk.Method, continuity=rk.Continuity,
                                                 doc=doc, name=f"{n}New", **amount)
                doc.recompute()
                self.assertTrue(fresh.isValid(), fresh.getStatusString())
                assert_same_curves(self, shape_curves(rk), shape_curves(fresh), exact=True)
                bound = float(rk.MaxDeviation.Value) + 1e-9
                R = np.array([vec(p) for p in rk.Shape.Edge1.discretize(Number=301)])
                self.assertLessEqual(float(dist_to_shape(rk.Shape.Edge1, P).max()), bound)
                self.assertLessEqual(float(dist_to_shape(src, R).max()), bound)
                if rk.Mode == "count":
                    self.assertEqual(rk.Shape.Edge1.Curve.NbPoles, saved[n][0].n_poles)
                    self.assertEqual(rk.PolesBefore - rk.PolesAfter, rk.Count)
                else:
                    self.assertLessEqual(float(rk.MaxDeviation.Value), float(rk.Tolerance))
        rt = doc.getObject("RemoveKnotsTol")
        self.assertEqual((rt.Mode, rt.Method, rt.Continuity, float(rt.Tolerance)), ("tolerance", "lsq", "C1", 0.25))
        rc = doc.getObject("RemoveKnots")
        self.assertEqual((rc.Mode, rc.Method, rc.Count), ("count", "standard", 20))


if __name__ == "__main__":  # pragma: no cover
    unittest.main()
