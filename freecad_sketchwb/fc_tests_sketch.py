"""FreeCAD tests of the sketching output: Sketcher geometry and constraints, solving, padding,
Part wires, and the curvature comb of document edges.

Oracles: OpenCASCADE's evaluation of the sketch's edges against the core curves,
the shoelace area of densely sampled core curves against the pad's volume,
Sketcher's own solver status, and closed forms on circles.
"""

from __future__ import annotations

import math
import os
import unittest

import numpy as np

import FreeCAD as App
import Part

from core.bspline import CurveError
from core.stroke_session import SketchSession

from freecad_sketchwb import part_bridge as pb
from freecad_sketchwb import sketcher_out as so
from freecad_sketchwb.fc_tests import DocumentCase

V = App.Vector
STROKES = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                       "shared", "data", "strokes", "dollar1-s02-s05.jsonl")


def _rectangle_session(c1: bool = False) -> SketchSession:
    from core.points_io import read_strokes

    if not os.path.isfile(STROKES):
        raise unittest.SkipTest("real strokes not found (../shared/data/strokes)")
    s = next(x for x in read_strokes(STROKES) if x.meta["class"] == "rectangle")
    sess = SketchSession()
    # y down on the screen: flip to a right-handed plane
    sess.add_stroke(np.c_[s.xy[:, 0], -s.xy[:, 1]], s.t)
    sess.set_level(0, None, 2.0)
    if c1:
        sess.set_continuity(0, None, "C1")
    return sess


def _shoelace(curves, n: int = 4000) -> float:
    P = np.vstack([c(np.linspace(*c.domain, n)) for c in curves])
    x, y = P[:, 0], P[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _edge_points(edge, n=50):
    a, b = edge.ParameterRange
    return np.array([[p.x, p.y, p.z] for p in (edge.valueAt(a + (b - a) * k / (n - 1)) for k in range(n))])


class TestSketcherOutput(DocumentCase):
    def test_closed_stroke_gives_closed_constrained_sketch_that_pads(self):
        sess = _rectangle_session()
        curves = sess.curves(0)
        self.assertTrue(sess.closed(0))
        body = self.doc.addObject("PartDesign::Body", "Body")
        sk = body.newObject("Sketcher::SketchObject", "Profile")
        so.make_sketch(self.doc, App.Placement(), so.strokes_from_session(sess), sketch=sk)
        self.assertEqual(sk.GeometryCount if hasattr(sk, "GeometryCount") else len(sk.Geometry), len(curves))
        kinds = [c.Type for c in sk.Constraints]
        self.assertEqual(kinds, ["Coincident"] * len(curves))  # 3 joins + the closing one
        self.assertEqual(sk.solve(), 0)
        self.assertEqual(len(sk.Shape.Wires), 1)
        self.assertTrue(sk.Shape.Wires[0].isClosed())
        # the geometry is the core's, evaluated by OCC
        for e, c in zip(sk.Shape.Edges, curves):
            u = np.linspace(*c.domain, 50)
            P = np.c_[c(u), np.zeros(50)]
            Q = np.array([[p.x, p.y, p.z] for p in (e.Curve.value(float(x)) for x in u)])
            np.testing.assert_allclose(Q, P, rtol=0, atol=1e-9)
        pad = body.newObject("PartDesign::Pad", "Pad")
        pad.Profile = sk
        pad.Length = 7.0
        self.doc.recompute()
        self.assertTrue(pad.isValid(), pad.State)
        self.assertTrue(pad.Shape.isValid())
        self.assertEqual(len(pad.Shape.Solids), 1)
        self.assertAlmostEqual(pad.Shape.Volume / (7.0 * _shoelace(curves)), 1.0, places=4)

    def test_c1_joins_become_tangent_constraints_and_solving_moves_nothing(self):
        sess = _rectangle_session(c1=True)
        curves = sess.curves(0)
        sk = so.make_sketch(self.doc, App.Placement(), so.strokes_from_session(sess))
        kinds = [c.Type for c in sk.Constraints]
        self.assertEqual(kinds, ["Tangent"] * (len(curves) - 1) + ["Coincident"])
        self.assertEqual(sk.solve(), 0)
        self.doc.recompute()
        for g, c in zip(sk.Geometry, curves):
            P = np.array([[p.x, p.y] for p in g.getPoles()])
            np.testing.assert_allclose(P, c.poles, rtol=0, atol=1e-7)

    def test_open_stroke_on_a_tilted_plane(self):
        s = np.linspace(0, 1, 300)
        sess = SketchSession()
        sess.add_stroke(np.c_[60 * s, 10 * np.sin(3 * s)])
        pl = so.plane_placement((1, 2, 3), (0, 1, 1), (1, 0, 0))
        sk = so.make_sketch(self.doc, pl, so.strokes_from_session(sess))
        self.assertEqual(sk.solve(), 0)
        c = sess.curves(0)[0]
        got = _edge_points(sk.Shape.Edges[0], 20)
        u = np.linspace(*c.domain, 20)
        want = np.array([list(pl.multVec(V(float(x), float(y), 0))) for x, y in c(u)])
        np.testing.assert_allclose(got, want, atol=1e-9)
        n = pl.Rotation.multVec(V(0, 0, 1))
        self.assertAlmostEqual(n.y, math.sqrt(0.5), places=12)
        self.assertAlmostEqual(n.z, math.sqrt(0.5), places=12)

    def test_part_wires(self):
        sess = _rectangle_session()
        objs = so.make_part_wires(self.doc, App.Placement(V(0, 0, 5), App.Rotation()), so.strokes_from_session(sess))
        self.assertEqual(len(objs), 1)
        w = objs[0].Shape
        self.assertEqual(len(w.Edges), len(sess.curves(0)))
        self.assertTrue(w.isClosed())
        self.assertAlmostEqual(w.BoundBox.ZMin, 5.0, places=9)

    def test_bad_input_changes_nothing(self):
        n = len(self.doc.Objects)
        with self.assertRaisesRegex(CurveError, "no strokes"):
            so.make_sketch(self.doc, App.Placement(), [])
        with self.assertRaisesRegex(CurveError, "plane curves"):
            from core.bspline import BSplineCurve, uniform_knots

            c3 = BSplineCurve(3, uniform_knots(1), np.eye(4, 3))
            so.make_sketch(self.doc, App.Placement(), [so.StrokeCurves([c3])])
        self.assertEqual(len(self.doc.Objects), n)

    def test_one_transaction(self):
        self.doc.UndoMode = 1
        sess = _rectangle_session()
        self.doc.openTransaction("Sketch stroke")
        so.make_sketch(self.doc, App.Placement(), so.strokes_from_session(sess))
        self.doc.commitTransaction()
        self.assertEqual(len(self.doc.Objects), 1)
        self.doc.undo()
        self.assertEqual(len(self.doc.Objects), 0)


class TestCurvatureCombEdges(DocumentCase):
    def test_comb_of_a_circle_edge(self):
        from freecad_sketchwb.gui.curvature_comb import edge_combs

        r = 4.0
        edge = Part.makeCircle(r, V(1, 2, 0))
        combs = edge_combs([edge], n_teeth=24, scale=8.0)
        self.assertEqual(len(combs), 1)
        cb = combs[0]
        d_base = np.linalg.norm(cb.base - [1, 2, 0], axis=1)
        d_tip = np.linalg.norm(cb.tips - [1, 2, 0], axis=1)
        np.testing.assert_allclose(d_base, r, rtol=1e-9)
        np.testing.assert_allclose(d_tip, r + 8.0 / r, rtol=1e-9)
        np.testing.assert_allclose(cb.curvature, 1 / r, rtol=1e-9)

    def test_comb_of_sketch_edges_in_global_coordinates(self):
        from freecad_sketchwb.gui.curvature_comb import edge_combs

        sess = _rectangle_session()
        pl = App.Placement(V(0, 0, 10), App.Rotation(V(1, 0, 0), 90))
        sk = so.make_sketch(self.doc, pl, so.strokes_from_session(sess))
        combs = edge_combs(sk.Shape.Edges, n_teeth=30, scale=1.0)
        for cb, e in zip(combs, sk.Shape.Edges):
            for p in cb.base[::7]:
                self.assertLess(e.distToShape(Part.Vertex(V(*map(float, p))))[0], 1e-7)
            # teeth lie in the sketch plane (normal = rotated z)
            n = np.array(list(pl.Rotation.multVec(V(0, 0, 1))))
            np.testing.assert_allclose((cb.tips - [0, 0, 10]) @ n, 0, atol=1e-7)
