"""FreeCAD tests of the sketching output: Sketcher geometry and constraints, solving, padding,
Part wires, and the curvature comb of document edges.

Oracles: OpenCASCADE's evaluation of the sketch's edges against the core curves,
the shoelace area of densely sampled core curves against the pad's volume,
Sketcher's own solver status, and closed forms on circles.

Registered in :mod:`freecad_sketchwb.fctests` (``freecadcmd -t
freecad_sketchwb.fctests`` runs them); pytest collects them through
``tests/freecad/test_registered.py``.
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
from sketchwb_core.stroke_session import SketchSession

from freecad_sketchwb.fcbridge import sketcher as so
from freecad_sketchwb.fctests.common import DocumentCase

V = App.Vector
#: The real strokes: $SKETCHWB_SHARED_DATA, or ../shared/data beside the checkout (the
#: real path: under ``freecadcmd -t`` this module is reached through a Mod/ link).
_CHECKOUT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.realpath(__file__))))
STROKES = os.path.join(
    os.environ.get("SKETCHWB_SHARED_DATA") or os.path.join(os.path.dirname(_CHECKOUT), "shared", "data"),
    "strokes", "dollar1-s02-s05.jsonl")


def _rectangle_session(c1: bool = False) -> SketchSession:
    from sketchwb_core.points_io import read_strokes

    if not os.path.isfile(STROKES):
        raise unittest.SkipTest(f"real strokes not found ({STROKES}; set SKETCHWB_SHARED_DATA)")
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

    def test_closed_stroke_without_a_seam_corner_closes_with_a_tangent_constraint(self):
        # a D drawn from the middle of its arc: corners at the line's ends, none where the pen met itself
        a1, a2 = np.linspace(0, np.pi / 2, 60), np.linspace(-np.pi / 2, 0, 60)
        X = np.r_[np.c_[50 * np.cos(a1), 50 * np.sin(a1)], np.c_[np.zeros(79), np.linspace(50, -50, 80)[1:]],
                  np.c_[50 * np.cos(a2), 50 * np.sin(a2)][1:]]
        X = X + np.random.default_rng(0).normal(0, 0.3, X.shape)
        X[-1] = X[0]
        sess = SketchSession()
        sess.add_stroke(X)
        sess.set_continuity(0, None, "C1")
        sess.set_level(0, None, 3.0)
        self.assertTrue(sess.closed(0) and sess.closing_tangent(0))
        curves = sess.curves(0)
        self.assertGreater(len(curves), 1)
        body = self.doc.addObject("PartDesign::Body", "Body")
        sk = body.newObject("Sketcher::SketchObject", "Profile")
        so.make_sketch(self.doc, App.Placement(), so.strokes_from_session(sess), sketch=sk)
        self.assertEqual([c.Type for c in sk.Constraints][-1], "Tangent")
        self.assertEqual(sk.solve(), 0)
        self.assertTrue(sk.Shape.Wires[0].isClosed())
        # OCC's tangents on both sides of the closing join agree (no seam corner)
        last, first = sk.Geometry[-1], sk.Geometry[0]
        u = last.getD1(last.LastParameter)[1]
        v = first.getD1(first.FirstParameter)[1]
        self.assertLess(math.degrees(u.getAngle(v)), 1e-4)
        pad = body.newObject("PartDesign::Pad", "Pad")
        pad.Profile = sk
        pad.Length = 5.0
        self.doc.recompute()
        self.assertTrue(pad.isValid(), pad.State)
        self.assertEqual(len(pad.Shape.Solids), 1)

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
            from sketchwb_core.bspline import BSplineCurve, uniform_knots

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


def _rect_xy():
    from sketchwb_core.points_io import read_strokes

    if not os.path.isfile(STROKES):
        raise unittest.SkipTest(f"real strokes not found ({STROKES}; set SKETCHWB_SHARED_DATA)")
    s = next(x for x in read_strokes(STROKES) if x.meta["class"] == "rectangle")
    return np.c_[s.xy[:, 0], -s.xy[:, 1]], s.t


def _pieces(xy, t, n):
    """n pieces; each after the first starts one sample after the cut (ends do not meet exactly)."""
    cuts = [int(round(len(xy) * k / n)) for k in range(n + 1)]
    return [(xy[a + (1 if a else 0):b], t[a + (1 if a else 0):b]) for a, b in zip(cuts[:-1], cuts[1:])]


def _sketch_global_points(sk, n=400):
    """Points of every sketch geometry, evaluated by OCC, mapped by the sketch's global placement."""
    gp = sk.getGlobalPlacement()
    out = []
    for g in sk.Geometry:
        a, b = g.FirstParameter, g.LastParameter
        out.append([list(gp.multVec(g.value(a + (b - a) * k / (n - 1)))) for k in range(n)])
    return [np.array(x) for x in out]


def _base_body(doc, offset=(5.0, -3.0, 2.0), size=(60.0, 40.0), height=10.0):
    """A Body (not at the origin) with a padded rectangle: the base solid."""
    body = doc.addObject("PartDesign::Body", "Body")
    body.Placement = App.Placement(V(*offset), App.Rotation(V(0, 0, 1), 30))
    base = body.newObject("Sketcher::SketchObject", "Base")
    w, h = size
    P = [V(0, 0, 0), V(w, 0, 0), V(w, h, 0), V(0, h, 0)]
    for i in range(4):
        base.addGeometry(Part.LineSegment(P[i], P[(i + 1) % 4]), False)
    base.addConstraint([Sketcher.Constraint("Coincident", i, 2, (i + 1) % 4, 1) for i in range(4)])
    pad = body.newObject("PartDesign::Pad", "Pad")
    pad.Profile = base
    pad.Length = height
    doc.recompute()
    return body, pad


def _top_face(pad):
    """Name of the face whose normal is the Body's +z and that lies highest (body coordinates)."""
    best = None
    for i, f in enumerate(pad.Shape.Faces, 1):
        n = f.normalAt(*f.Surface.parameter(f.CenterOfMass))
        if n.z > 0.999 and (best is None or f.CenterOfMass.z > best[1]):
            best = (f"Face{i}", f.CenterOfMass.z)
    return best[0]


class TestPartDesign(DocumentCase):
    def test_sketch_goes_into_the_body_and_pads(self):
        xy, t = _rect_xy()
        sess = SketchSession()
        sess.add_stroke(xy, t)
        body = self.doc.addObject("PartDesign::Body", "Body")
        body.Placement = App.Placement(V(5, -3, 2), App.Rotation(V(0, 0, 1), 30))
        plane = App.Placement(V(0, 0, 7), App.Rotation())  # global XY plane at z = 7
        sk = so.make_sketch(self.doc, plane, so.strokes_from_session(sess), body=body)
        self.assertIn(sk, body.Group)
        # the sketch's geometry, mapped to global coordinates, is the strokes' on the plane
        for P, c in zip(_sketch_global_points(sk, 30), sess.curves(0)):
            want = np.c_[c(np.linspace(*c.domain, 30)), np.full(30, 7.0)]
            np.testing.assert_allclose(P, want, atol=1e-7)
        pad = body.newObject("PartDesign::Pad", "Pad")
        pad.Profile = sk
        pad.Length = 6.0
        self.doc.recompute()
        self.assertTrue(pad.isValid() and pad.Shape.isValid(), pad.State)
        self.assertAlmostEqual(pad.Shape.Volume / (6.0 * _shoelace(sess.curves(0))), 1.0, places=4)

    def test_sketch_on_a_pad_face_is_attached_follows_it_and_pockets(self):
        from freecad_sketchwb.gui.stroke_recorder import WorkPlane, _face_plane

        body, pad = _base_body(self.doc)
        face = _top_face(pad)
        g = so.global_face(pad, face)
        wp = WorkPlane.from_axes(*_face_plane(g))
        xy, t = _rect_xy()
        xy = 0.2 * (xy - xy.mean(axis=0))  # about 24 x 16 mm round the face's middle (60 x 40)
        sess = SketchSession()
        sess.add_stroke(xy, t)
        sk = so.make_sketch(self.doc, wp.placement(), so.strokes_from_session(sess), body=body, support=(pad, face))
        support = sk.AttachmentSupport if hasattr(sk, "AttachmentSupport") else sk.Support
        self.assertEqual([(o.Name, tuple(s)) for o, s in support], [("Pad", (face,))])
        self.assertEqual(sk.MapMode, "FlatFace")
        self.assertIn(sk, body.Group)
        # the attached sketch shows the strokes where they were drawn (global coordinates)
        for P, c in zip(_sketch_global_points(sk, 30), sess.curves(0)):
            np.testing.assert_allclose(P, wp.to_3d(c(np.linspace(*c.domain, 30))), atol=1e-7)
        area = _shoelace(sess.curves(0))
        pocket = body.newObject("PartDesign::Pocket", "Pocket")
        pocket.Profile = sk
        pocket.Length = 4.0
        self.doc.recompute()
        self.assertTrue(pocket.isValid() and pocket.Shape.isValid(), pocket.State)
        self.assertAlmostEqual(pocket.Shape.Volume, 60 * 40 * 10 - 4.0 * area, delta=1e-4 * 60 * 40 * 10)
        # the face moves up: the attached sketch and its pocket follow
        pad.Length = 15.0
        self.doc.recompute()
        self.assertTrue(pocket.isValid(), pocket.State)
        self.assertAlmostEqual(pocket.Shape.Volume, 60 * 40 * 15 - 4.0 * area, delta=1e-4 * 60 * 40 * 15)
        top = body.getGlobalPlacement().multVec(V(0, 0, 15))
        self.assertAlmostEqual(sk.getGlobalPlacement().Base.z, top.z, places=7)

    def test_strokes_drawn_end_to_end_make_one_profile_that_pads(self):
        xy, t = _rect_xy()
        for n in (2, 3):  # gaps of 5-8 units at the joins (the fourth piece of 4 would start 12 away: no snap)
            sess = SketchSession()
            for P, T in _pieces(xy, t, n):
                sess.add_stroke(P, T)
            joins = so.joins_from_session(sess)
            self.assertEqual(len(joins), n, f"{n} pieces: {joins}")
            strokes = so.strokes_from_session(sess)
            sk = so.make_sketch(self.doc, App.Placement(), strokes, joins=joins, name=f"Joined{n}")
            n_inner = sum(len(sc.curves) - 1 for sc in strokes)
            kinds = [c.Type for c in sk.Constraints]
            self.assertEqual(kinds.count("Coincident"), n_inner + n)
            self.assertEqual(sk.solve(), 0)
            self.assertEqual(len(sk.Shape.Wires), 1)
            self.assertTrue(sk.Shape.Wires[0].isClosed())
            curves = [c for k in range(n) for c in sess.curves(k)]
            body = self.doc.addObject("PartDesign::Body", f"Body{n}")
            body.addObject(sk)
            pad = body.newObject("PartDesign::Pad", f"Pad{n}")
            pad.Profile = sk
            pad.Length = 5.0
            self.doc.recompute()
            self.assertTrue(pad.isValid() and pad.Shape.isValid(), pad.State)
            self.assertAlmostEqual(pad.Shape.Volume / (5.0 * _shoelace(curves)), 1.0, places=4)
        # Part wires: the joined strokes become one closed wire
        objs = so.make_part_wires(self.doc, App.Placement(), strokes, joins=joins)
        self.assertEqual(len(objs), 1)
        self.assertTrue(objs[0].Shape.isClosed())
        with self.assertRaisesRegex(CurveError, "join"):
            so.make_sketch(self.doc, App.Placement(), strokes, joins=[(0, "middle", 1, "end")])
