"""FreeCAD tests of recognised strokes in Sketcher: lines, arcs, circles, periodic free curves, constraints.

Oracles: Sketcher's own solver (status, ``FullyConstrained`` after dimensions are
added by hand), OpenCASCADE's evaluation of the sketch's edges and its distance
(``distToShape``) from the stroke's samples, the shoelace area of the edges'
dense samples against the pad's volume, and closed forms (the area of a circle).
"""

from __future__ import annotations

import math
import os
import unittest

import numpy as np

import FreeCAD as App
import Part
import Sketcher

from sketchwb_core.bspline import CurveError
from sketchwb_core.primitives import Arc, BSpline, Line
from sketchwb_core.sketch_constraints import Constraint

from freecad_sketchwb.fcbridge import sketch_primitives as sp
from freecad_sketchwb.fctests.common import DocumentCase
from freecad_sketchwb.fctests.test_sketch import STROKES

V = App.Vector


def _shared_stroke(cls: str):
    """The first shared stroke of class ``cls``, y flipped to a right-handed plane (x, y, t)."""
    from sketchwb_core.points_io import read_strokes

    if not os.path.isfile(STROKES):
        raise unittest.SkipTest(f"real strokes not found ({STROKES}; set SKETCHWB_SHARED_DATA)")
    s = next(x for x in read_strokes(STROKES) if x.meta["class"] == cls)
    return np.c_[s.xy[:, 0], -s.xy[:, 1]], s.t


def _recognised(cls: str):
    from sketchwb_core.stroke_sketch import sketch_stroke

    X, t = _shared_stroke(cls)
    return X, sketch_stroke(X, t)


def _edge_samples(shape, n: int = 400) -> np.ndarray:
    out = []
    for e in shape.Edges:
        a, b = e.ParameterRange
        out.extend([p.x, p.y] for p in (e.valueAt(a + (b - a) * k / (n - 1)) for k in range(n)))
    return np.array(out)


def _shoelace_of_wire(wire, n: int = 2000) -> float:
    P = np.array([[p.x, p.y] for p in wire.discretize(n)])
    x, y = P[:, 0], P[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _max_distance(points: np.ndarray, shape) -> float:
    pts = [Part.Vertex(V(float(x), float(y), 0)) for x, y in points[:: max(1, len(points) // 200)]]
    return max(shape.distToShape(v)[0] for v in pts)


class TestPrimitiveSketch(DocumentCase):
    def test_rectangle_stroke_becomes_four_constrained_lines_that_pad(self):
        X, rec = _recognised("rectangle")
        self.assertEqual(rec.counts(), {"line": 4})
        body = self.doc.addObject("PartDesign::Body", "Body")
        sk = body.newObject("Sketcher::SketchObject", "Profile")
        sp.make_primitive_sketch(self.doc, App.Placement(), [rec], sketch=sk)
        kinds = sorted(c.Type for c in sk.Constraints)
        self.assertEqual(kinds.count("Coincident"), 4)
        self.assertGreaterEqual(kinds.count("Horizontal") + kinds.count("Vertical"), 2)
        self.assertEqual(sk.solve(), 0)  # no conflicting or redundant constraints
        self.assertFalse(sk.FullyConstrained)
        # the solved sketch stays within the fitting tolerance of the stroke (with the slack
        # allowed for snapping a line to an axis), away from the corners (the pen rounds a
        # corner that the sketch makes sharp; the fit leaves out TRIM of each line's length there)
        from sketchwb_core.stroke_sketch import ADJUST_SLACK, TRIM

        geo = sk.Geometry
        corners = np.array([[g.StartPoint.x, g.StartPoint.y] for g in geo])
        reach = np.array([1.25 * TRIM * max(geo[k].length(), geo[k - 1].length()) for k in range(len(geo))])
        far = np.all(np.linalg.norm(X[:, None, :] - corners[None], axis=2) > reach[None], axis=1)
        self.assertGreater(far.mean(), 0.3)  # the pen slows down at corners: many samples there
        self.assertLessEqual(_max_distance(X[far], sk.Shape), ADJUST_SLACK * rec.tolerance * 1.001)
        # a designer adds a width and a height, then places one corner: fully constrained
        lines = [i for i, g in enumerate(sk.Geometry) if isinstance(g, Part.LineSegment)]
        d = {i: sk.Geometry[i].EndPoint - sk.Geometry[i].StartPoint for i in lines}
        h = max(lines, key=lambda i: abs(d[i].x))
        v = max(lines, key=lambda i: abs(d[i].y))
        sk.addConstraint(Sketcher.Constraint("DistanceX", h, 1, h, 2, float(d[h].x)))
        sk.addConstraint(Sketcher.Constraint("DistanceY", v, 1, v, 2, float(d[v].y)))
        self.assertEqual(sk.solve(), 0)
        p = sk.Geometry[h].StartPoint
        sk.addConstraint(Sketcher.Constraint("DistanceX", -1, 1, h, 1, float(p.x)))
        sk.addConstraint(Sketcher.Constraint("DistanceY", -1, 1, h, 1, float(p.y)))
        self.assertEqual(sk.solve(), 0)
        self.doc.recompute()
        self.assertTrue(sk.FullyConstrained, "two dimensions and a placed corner leave degrees of freedom")
        pad = body.newObject("PartDesign::Pad", "Pad")
        pad.Profile = sk
        pad.Length = 5.0
        self.doc.recompute()
        self.assertTrue(pad.isValid(), pad.State)
        self.assertTrue(pad.Shape.isValid())
        self.assertEqual(len(pad.Shape.Solids), 1)
        self.assertEqual(len(pad.Shape.Faces), 6)
        self.assertAlmostEqual(pad.Shape.Volume / (5.0 * _shoelace_of_wire(sk.Shape.Wires[0])), 1.0, places=4)

    def test_circle_strokes_become_one_circle(self):
        from sketchwb_core.points_io import read_strokes
        from sketchwb_core.stroke_sketch import sketch_stroke

        if not os.path.isfile(STROKES):
            raise unittest.SkipTest(f"real strokes not found ({STROKES}; set SKETCHWB_SHARED_DATA)")
        strokes = [x for x in read_strokes(STROKES) if x.meta["class"] == "circle"][:5]
        recs = [(np.c_[x.xy[:, 0], -x.xy[:, 1]], sketch_stroke(np.c_[x.xy[:, 0], -x.xy[:, 1]], x.t)) for x in strokes]
        circles = [(X, r) for X, r in recs if r.counts() == {"circle": 1}]
        # the goal is 0.9 of all circle strokes (benchmarks/bench_stroke_sketch.py); here the first five
        self.assertGreaterEqual(len(circles), 4, [r.counts() for _, r in recs])
        X, rec = circles[0]
        sk = sp.make_primitive_sketch(self.doc, App.Placement(), [rec])
        self.assertEqual(len(sk.Geometry), 1)
        g = sk.Geometry[0]
        self.assertIsInstance(g, Part.Circle)
        c = rec.primitives[0]
        self.assertAlmostEqual(g.Radius, c.radius, places=9)
        self.assertAlmostEqual(g.Center.x, c.center[0], places=9)
        self.assertEqual(sk.solve(), 0)
        # a drawn circle is rough: the rule is on the rms distance relative to the radius
        from sketchwb_core.stroke_sketch import CIRCLE_RMS_REL

        d = np.array([sk.Shape.distToShape(Part.Vertex(V(float(x), float(y), 0)))[0] for x, y in X])
        self.assertLessEqual(float(np.sqrt(np.mean(d**2))), CIRCLE_RMS_REL * c.radius * 1.001)
        face = Part.Face(sk.Shape.Wires[0])
        self.assertAlmostEqual(face.Area / (math.pi * c.radius**2), 1.0, places=9)

    def test_clockwise_arc_vertices_and_d_shape_closes(self):
        # a D: a line up the y axis, then a clockwise half circle back to its start
        line = Line(np.array([0.0, -10.0]), np.array([0.0, 10.0]))
        arc = Arc(np.array([0.0, 0.0]), 10.0, math.pi / 2, -math.pi / 2, False)
        cons = [Constraint("coincident", ((0, "end"), (1, "start"))),
                Constraint("coincident", ((1, "end"), (0, "start"))),
                Constraint("vertical", ((0, None),))]

        class Rec:
            primitives = [line, arc]
            constraints = cons

        sk = sp.make_primitive_sketch(self.doc, App.Placement(), [Rec])
        self.assertEqual(sk.solve(), 0)
        self.doc.recompute()
        g = sk.Geometry[1]
        self.assertIsInstance(g, Part.ArcOfCircle)
        # Sketcher's vertex numbers of the drawing-order ends are where the core says they are
        for name in ("start", "end"):
            q = sk.getPoint(1, sp.sketcher_vertex(arc, name))
            np.testing.assert_allclose([q.x, q.y], arc.vertex(name), atol=1e-9)
        # the arc passes through (10, 0): the half circle on the +x side, as drawn
        self.assertAlmostEqual(sk.Shape.Edges[1].distToShape(Part.Vertex(V(10, 0, 0)))[0], 0.0, places=9)
        self.assertEqual(len(sk.Shape.Wires), 1)
        self.assertTrue(sk.Shape.Wires[0].isClosed())
        area = Part.Face(sk.Shape.Wires[0]).Area
        self.assertAlmostEqual(area, math.pi * 100 / 2, places=6)

    def test_tangent_line_arc_join_and_equal_concentric(self):
        line = Line(np.array([-10.0, 10.0]), np.array([0.0, 10.0]))
        arc = Arc(np.array([0.0, 0.0]), 10.0, math.pi / 2, 0.0, False)  # clockwise, tangent to the line
        arc2 = Arc(np.array([0.0, 0.0]), 10.0, 0.0, -math.pi / 2, False)
        cons = [Constraint("tangent", ((0, "end"), (1, "start"))),
                Constraint("tangent", ((1, "end"), (2, "start"))),
                Constraint("horizontal", ((0, None),))]

        class Rec:
            primitives = [line, arc, arc2]
            constraints = cons

        sk = sp.make_primitive_sketch(self.doc, App.Placement(), [Rec])
        self.assertEqual(sk.solve(), 0)
        before = _edge_samples(sk.Shape, 50)
        np.testing.assert_allclose(before[:50], line.sample(50), atol=1e-9)
        # two arcs of one circle, tangent: equal radius would be redundant with the tangency
        # only if concentric were also given; concentric alone ties the centres
        sk2 = sp.make_primitive_sketch(self.doc, App.Placement(), [type("R", (), {
            "primitives": [arc, arc2], "constraints": [Constraint("concentric", ((0, "center"), (1, "center"))),
                                                       Constraint("equal", ((0, None), (1, None)))]})])
        self.assertEqual(sk2.solve(), 0)
        kinds = [c.Type for c in sk2.Constraints]
        self.assertEqual(kinds, ["Coincident", "Equal"])
        self.assertEqual((sk2.Constraints[0].FirstPos, sk2.Constraints[0].SecondPos), (3, 3))

    def test_closed_free_curve_is_periodic_and_pads(self):
        from sketchwb_core.primitives import fit_closed_curve

        a = np.linspace(0, 2 * math.pi, 400, endpoint=False)
        r = 20 + 4 * np.cos(3 * a)
        X = np.c_[r * np.cos(a), r * np.sin(a)]
        curve, per = fit_closed_curve(X, tol=0.05)
        prim = BSpline(curve, True, per)

        class Rec:
            primitives = [prim]
            constraints = []

        sk = sp.make_primitive_sketch(self.doc, App.Placement(), [Rec])
        g = sk.Geometry[0]
        self.assertIsInstance(g, Part.BSplineCurve)
        self.assertTrue(g.isPeriodic())
        self.assertEqual(sk.solve(), 0)
        self.assertTrue(sk.Shape.Wires[0].isClosed())
        # the periodic geometry is the core's clamped curve (the same curve, other knots)
        u = np.linspace(*curve.domain, 60)
        P = curve(u)
        d = max(sk.Shape.Edges[0].distToShape(Part.Vertex(V(float(x), float(y), 0)))[0] for x, y in P)
        self.assertLess(d, 1e-7)
        # its area against the polar formula 1/2 integral r(a)^2 da of the sampled outline
        face = Part.Face(sk.Shape.Wires[0])
        self.assertTrue(face.isValid())
        self.assertAlmostEqual(face.Area / (math.pi * (20**2 + 4**2 / 2)), 1.0, delta=0.01)

    def test_placement_moves_primitives_rigidly(self):
        line = Line(np.array([0.0, 0.0]), np.array([10.0, 0.0]))
        arc = Arc(np.array([10.0, 5.0]), 5.0, -math.pi / 2, math.pi / 2, True)

        class Rec:
            primitives = [line, arc]
            constraints = [Constraint("tangent", ((0, "end"), (1, "start"))), Constraint("horizontal", ((0, None),))]

        face_obj = self.doc.addObject("Part::Box", "Box")
        face_obj.Length = face_obj.Width = face_obj.Height = 40
        self.doc.recompute()
        top = next(f"Face{i + 1}" for i, f in enumerate(face_obj.Shape.Faces) if abs(f.CenterOfMass.z - 40) < 1e-9)
        pl = App.Placement(V(0, 0, 40), App.Rotation())
        sk = sp.make_primitive_sketch(self.doc, pl, [Rec], support=(face_obj, top))
        self.assertEqual(sk.solve(), 0)
        self.doc.recompute()
        # in global coordinates the edges are where the strokes were drawn
        for prim in Rec.primitives:
            for q in prim.sample(7):
                want = pl.multVec(V(float(q[0]), float(q[1]), 0))
                self.assertLess(sk.Shape.distToShape(Part.Vertex(want))[0], 1e-7)

    def test_bad_input_changes_nothing(self):
        n = len(self.doc.Objects)
        line = Line(np.array([0.0, 0.0]), np.array([1.0, 0.0]))

        class Bad:
            primitives = [line]
            constraints = [Constraint("coincident", ((0, "end"), (3, "start")))]

        with self.assertRaisesRegex(CurveError, "primitive 3"):
            sp.make_primitive_sketch(self.doc, App.Placement(), [Bad])
        Bad.constraints = [Constraint("perpendicular", ((0, None), (0, None))), Constraint("equal", ((0, None), (0, None)))]
        with self.assertRaisesRegex(CurveError, "arcs or circles"):
            sp.make_primitive_sketch(self.doc, App.Placement(), [Bad])
        with self.assertRaisesRegex(CurveError, "no strokes"):
            sp.make_primitive_sketch(self.doc, App.Placement(), [])
        self.assertEqual(len(self.doc.Objects), n)
