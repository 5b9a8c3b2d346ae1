"""Replace edge: a new curve put back into a solid (Part level and document object).

Oracles: closed forms (a Bezier bulge off a box edge, whose distance from each
side plane is 3/4 of its pole offset), OpenCASCADE's ``distToShape`` from
points of the new edge to each adjacent face, the core's scipy evaluation of
the given curve against OpenCASCADE's evaluation of the new edge, BRepCheck,
and the source's BREP text before and after.
"""

from __future__ import annotations

import os
import time
import unittest

import numpy as np

import FreeCAD as App
import Part

from sketchwb_core.bspline import BSplineCurve, CurveError

from freecad_sketchwb.features.replace_edge import edge_source, make_replace_edge, rebuild
from freecad_sketchwb.features.smooth import make_smooth
from freecad_sketchwb.fcbridge import curves as pb
from freecad_sketchwb.fcbridge.replace_edge import replace_edge

from .common import DocumentCase, vec

V = App.Vector
_CHECKOUT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHARED = os.environ.get("SKETCHWB_SHARED_DATA") or os.path.join(os.path.dirname(_CHECKOUT), "shared", "data")
SOAPBOX = os.path.join(SHARED, "cad", "ec_soapbox-A.stp")
#: A B-spline edge of the soapbox between a cylinder and a B-spline surface.
SOAPBOX_EDGE = "Edge104"


def bulge(delta: float, h: float = 3.0) -> BSplineCurve:
    """Cubic Bezier from (0,0,0) to (0,0,h) bulging to -delta in x and y: its distance from the
    planes x = 0 and y = 0 is ``0.75 * delta * 4 t (1 - t)`` at ``t``, largest ``0.75 * delta``."""
    P = np.array([[0, 0, 0], [-delta, -delta, h / 3], [-delta, -delta, 2 * h / 3], [0, 0, h]], dtype=float)
    return BSplineCurve(3, np.r_[np.zeros(4), np.ones(4)], P)


def box_edge_index(box) -> int:
    """Index of the box edge from (0,0,0) to (0,0,h)."""
    for i, e in enumerate(box.Edges):
        a, b = vec(e.Vertexes[0].Point), vec(e.Vertexes[-1].Point)
        if np.allclose(a[:2], 0) and np.allclose(b[:2], 0):
            return i
    raise AssertionError("no edge on the z axis")


def surface_params(s) -> tuple:
    """What defines a surface: its type and its parameters (exact values)."""
    kind = type(s).__name__
    if kind == "Plane":
        return kind, tuple(s.Position), tuple(s.Axis)
    if kind in ("Cylinder", "Cone", "Sphere", "Toroid"):
        vals = [tuple(s.Center), tuple(s.Axis)]
        for name in ("Radius", "MajorRadius", "MinorRadius", "SemiAngle"):
            if hasattr(s, name):
                vals.append(getattr(s, name))
        return (kind, *vals)
    if kind == "BSplineSurface":
        poles = tuple(tuple(p) for row in s.getPoles() for p in row)
        return kind, s.UDegree, s.VDegree, poles, tuple(s.getUKnots()), tuple(s.getVKnots())
    P = [tuple(s.value(u, v)) for u in (0.1, 0.5, 0.9) for v in (0.1, 0.5, 0.9)]
    return (kind, *P)


def surface_patch(face):
    """The face's surface over its parameter range widened by a tenth each side (within the
    surface's bounds): a face without the face's own boundary edges."""
    s = face.Surface
    u0, u1, v0, v1 = face.ParameterRange
    du, dv = 0.1 * (u1 - u0), 0.1 * (v1 - v0)
    U0, U1, V0, V1 = s.bounds()
    return s.toShape(max(u0 - du, U0), min(u1 + du, U1), max(v0 - dv, V0), min(v1 + dv, V1))


def edge_face_distances(shape, edge, n: int = 65) -> list[float]:
    """Largest ``distToShape`` from ``n`` points of ``edge`` (uniform in its parameter) to the
    surface of each face holding it (:func:`surface_patch`: the distance from the face's
    surface, not from the face, whose boundary holds the edge itself)."""
    out = []
    us = np.linspace(edge.FirstParameter, edge.LastParameter, n)
    for f in shape.Faces:
        if any(e.isSame(edge) for e in f.Edges):
            patch = surface_patch(f)
            out.append(max(Part.Vertex(edge.valueAt(float(u))).distToShape(patch)[0] for u in us))
    return out


class ReplaceEdgeChecks:
    """Independent checks of a rebuilt shape, shared by the tests."""

    def check_rebuilt(self, src, res, index: int, curve: BSplineCurve | None = None):
        out = res.shape
        self.assertTrue(out.isValid())
        out.check(False)  # raises on any BRepCheck error
        self.assertEqual((len(out.Faces), len(out.Edges), len(out.Vertexes)),
                         (len(src.Faces), len(src.Edges), len(src.Vertexes)))
        for i, (fo, fs) in enumerate(zip(out.Faces, src.Faces), 1):
            self.assertEqual(surface_params(fo.Surface), surface_params(fs.Surface), f"Face{i}")
        new = out.Edges[index]
        self.assertTrue(new.isSame(res.edge))
        if curve is not None:  # OpenCASCADE's evaluation of the edge against scipy's of the given curve
            a, b = new.FirstParameter, new.LastParameter
            u = np.linspace(a, b, 401)
            got = np.array([vec(new.valueAt(float(x))) for x in u])
            c = curve.reversed() if res.reversed else curve
            want = c(np.linspace(c.knots[0], c.knots[-1], 401))
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * max(1.0, float(np.abs(want).max())))
        d = edge_face_distances(out, new)
        self.assertEqual(len(d), len(res.faces))
        for di, g in zip(d, res.faces):  # the same samples: BRepExtrema against the module's projection
            self.assertLessEqual(di, res.tolerance * (1 + 1e-9) + 1e-9)
            self.assertAlmostEqual(di, g.distance, delta=1e-9 + 1e-6 * g.distance)
        for g in res.faces:
            self.assertLessEqual(g.gap, res.tolerance)
        return d


class TestReplaceEdgePart(unittest.TestCase, ReplaceEdgeChecks):
    """:func:`replace_edge` on shapes made here."""

    def test_box_bulge_closed_form(self):
        box = Part.makeBox(2, 2, 3)
        before = box.exportBrepToString()
        k = box_edge_index(box)
        delta = 1e-3
        c = bulge(delta)
        res = replace_edge(box, k + 1, c)
        self.assertEqual(res.edge_name, f"Edge{k + 1}")
        self.check_rebuilt(box, res, k, c)
        self.assertEqual(len(res.faces), 2)
        for g in res.faces:  # each side plane: 0.75 delta, in closed form
            self.assertEqual(g.surface, "Plane")
            self.assertAlmostEqual(g.distance, 0.75 * delta, delta=1e-12)
            self.assertAlmostEqual(g.gap, 0.75 * delta, delta=1e-9)
        self.assertLess(abs(res.volume_change), 3 * delta * 2)
        self.assertEqual(box.exportBrepToString(), before)

    def test_reversed_curve(self):
        box = Part.makeBox(2, 2, 3)
        k = box_edge_index(box)
        c = bulge(1e-4).reversed()
        res = replace_edge(box, f"Edge{k + 1}", pb.to_geometry(c))
        self.assertTrue(res.reversed)
        self.check_rebuilt(box, res, k, c)

    def test_placed_box(self):
        box = Part.makeBox(2, 2, 3)
        k = box_edge_index(box)
        c = bulge(1e-4)
        pl = App.Placement(V(5, -1, 2), App.Rotation(V(1, 1, 0), 30))
        box.Placement = pl
        P = np.array([vec(pl.multVec(V(*p))) for p in c.poles])
        moved = BSplineCurve(3, c.knots, P)
        res = replace_edge(box, k + 1, moved)
        self.check_rebuilt(box, res, k, moved)
        for g in res.faces:
            self.assertAlmostEqual(g.distance, 0.75e-4, delta=1e-11)

    def test_cylinder_circle_closed_edge(self):
        cyl = Part.makeCylinder(4, 10)
        k = next(i for i, e in enumerate(cyl.Edges) if isinstance(e.Curve, Part.Circle) and e.Vertexes[0].Point.z > 5)
        e = cyl.Edges[k]
        bs = e.Curve.toBSpline(e.FirstParameter, e.LastParameter)
        res = replace_edge(cyl, k + 1, bs)
        self.check_rebuilt(cyl, res, k, pb.from_geometry(bs))
        self.assertEqual(sorted(g.surface for g in res.faces), ["Cylinder", "Plane"])
        self.assertLess(res.gap, 1e-6)
        self.assertAlmostEqual(res.shape.Volume, cyl.Volume, delta=1e-6 * cyl.Volume)

    def test_far_curve_names_the_face(self):
        box = Part.makeBox(2, 2, 3)
        k = box_edge_index(box)
        faces = [i + 1 for i, f in enumerate(box.Faces) if any(x.isSame(box.Edges[k]) for x in f.Edges)]
        with self.assertRaises(CurveError) as ctx:
            replace_edge(box, k + 1, bulge(2.0))
        msg = str(ctx.exception)
        self.assertIn(f"Face{faces[0]} (Plane)", msg)
        self.assertIn("1.5", msg)  # 0.75 * 2, the closed-form distance
        self.assertNotIn("\n", msg)

    def test_bad_input(self):
        box = Part.makeBox(1, 1, 1)
        c = bulge(1e-4, 1.0)
        for edge, text in (("Edge99", "Edge1..Edge12"), ("Face1", "does not name an edge"), (0, "Edge1..Edge12")):
            with self.assertRaises(CurveError) as ctx:
                replace_edge(box, edge, c)
            self.assertIn(text, str(ctx.exception))
        with self.assertRaises(CurveError) as ctx:
            replace_edge(box, box_edge_index(box) + 1, Part.LineSegment(V(0, 0, 0), V(0, 0, 1)))
        self.assertIn("B-spline", str(ctx.exception))
        far = BSplineCurve(3, c.knots, c.poles + np.array([0.0, 0.0, 0.5]))
        with self.assertRaises(CurveError) as ctx:
            replace_edge(box, box_edge_index(box) + 1, far)
        self.assertIn("vertex", str(ctx.exception))
        cyl = Part.makeCylinder(1, 2)
        seam = next(i for i, e in enumerate(cyl.Edges) if isinstance(e.Curve, Part.Line))
        line = cyl.Edges[seam]
        with self.assertRaises(CurveError) as ctx:
            replace_edge(cyl, seam + 1, line.Curve.toBSpline(line.FirstParameter, line.LastParameter))
        self.assertIn("seam", str(ctx.exception))


def extruded_spline(doc):
    """A solid: a wavy B-spline closed by a line in the XY plane, extruded along z (a Part::Feature)."""
    x = np.linspace(0.0, 20.0, 35)
    P = np.c_[x, 3.0 + np.sin(x / 3.0) + 0.02 * np.cos(7.0 * x), np.zeros_like(x)]
    bs = Part.BSplineCurve()
    bs.interpolate([V(*p) for p in P])
    wave = bs.toShape()
    base = Part.LineSegment(V(20, 0, 0), V(0, 0, 0)).toShape()
    side1 = Part.LineSegment(V(0, 0, 0), wave.Vertexes[0].Point).toShape()
    side2 = Part.LineSegment(wave.Vertexes[-1].Point, V(20, 0, 0)).toShape()
    face = Part.Face(Part.Wire([side1, wave, side2, base]))
    obj = doc.addObject("Part::Feature", "Block")
    obj.Shape = face.extrude(V(0, 0, 5))
    k = next(i for i, e in enumerate(obj.Shape.Edges)
             if isinstance(e.Curve, Part.BSplineCurve) and abs(e.Vertexes[0].Point.z) < 1e-9)
    return obj, f"Edge{k + 1}"


class TestReplaceEdgeFeature(DocumentCase, ReplaceEdgeChecks):
    """:func:`make_replace_edge`: the document object."""

    def test_smooth_back_into_block(self):
        obj, edge = extruded_spline(self.doc)
        sm = make_smooth((obj, edge), 3.0, doc=self.doc)
        self.doc.recompute()  # gives the shape an identity location: compare from here
        before = obj.Shape.exportBrepToString()
        self.assertEqual(edge_source(sm), (obj, edge))
        rep = make_replace_edge(obj, edge, sm, doc=self.doc)
        self.doc.recompute()
        self.assertNotIn("Invalid", rep.State)
        src = obj.Shape
        out = rep.Shape
        self.assertTrue(out.isValid())
        out.check(False)
        self.assertEqual((len(out.Faces), len(out.Edges)), (len(src.Faces), len(src.Edges)))
        k = int(edge[4:]) - 1
        new = out.Edges[k]
        sm_edge = sm.Shape.Edges[0]
        u = np.linspace(sm_edge.FirstParameter, sm_edge.LastParameter, 201)
        un = np.linspace(new.FirstParameter, new.LastParameter, 201)
        got = np.array([vec(new.valueAt(float(x))) for x in un])
        want = np.array([vec(sm_edge.valueAt(float(x))) for x in u])
        if rep.CurveReversed:
            want = want[::-1]
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
        d = edge_face_distances(out, new)
        self.assertEqual(len(d), 2)
        self.assertTrue(all(di <= rep.EdgeTolerance.Value * (1 + 1e-9) + 1e-9 for di in d), (d, rep.EdgeTolerance))
        self.assertLessEqual(max(d), sm.Deviation.Value * 1.01 + 1e-7)  # the edge lay on both faces
        self.assertLess(abs(out.Volume - src.Volume), 1e-3 * src.Volume)
        self.assertEqual(len(rep.FaceGaps), 2)
        self.assertEqual(obj.Shape.exportBrepToString(), before)

    def test_remove_knots_back_into_block(self):
        from freecad_sketchwb.features.remove_knots import make_remove_knots

        obj, edge = extruded_spline(self.doc)
        rk = make_remove_knots((obj, edge), tolerance=0.01, doc=self.doc)
        self.doc.recompute()
        self.assertEqual(edge_source(rk), (obj, edge))
        rep = make_replace_edge(obj, edge, rk, doc=self.doc)
        self.doc.recompute()
        out, src = rep.Shape, obj.Shape
        self.assertTrue(out.isValid())
        out.check(False)
        self.assertEqual((len(out.Faces), len(out.Edges)), (len(src.Faces), len(src.Edges)))
        new = out.Edges[int(edge[4:]) - 1]
        self.assertEqual(new.Curve.NbPoles, rk.Shape.Edges[0].Curve.NbPoles)
        self.assertLess(new.Curve.NbPoles, src.Edges[int(edge[4:]) - 1].Curve.NbPoles)
        d = edge_face_distances(out, new)
        self.assertTrue(all(di <= rep.EdgeTolerance.Value * (1 + 1e-9) + 1e-9 for di in d), (d, rep.EdgeTolerance))
        self.assertLessEqual(max(d), 0.01 * 1.01)

    def test_parametric_on_curve_change(self):
        box = self.doc.addObject("Part::Box", "Box")
        box.Length, box.Width, box.Height = 2, 2, 3
        self.doc.recompute()
        k = box_edge_index(box.Shape)
        curve = self.add_curve(bulge(1e-3), "Curve")
        rep = make_replace_edge(box, f"Edge{k + 1}", curve, doc=self.doc)
        self.doc.recompute()
        self.assertAlmostEqual(rep.Gap.Value, 0.75e-3, delta=1e-9)
        curve.Shape = pb.to_edge(bulge(4e-3))
        self.doc.recompute()
        self.assertAlmostEqual(rep.Gap.Value, 3e-3, delta=1e-9)
        self.assertTrue(rep.Shape.isValid())

    def test_last_rebuild_reused_while_inputs_unchanged(self):
        box = self.doc.addObject("Part::Box", "Box")
        box.Length, box.Width, box.Height = 2, 2, 3
        self.doc.recompute()
        k = box_edge_index(box.Shape)
        curve = self.add_curve(bulge(1e-3), "Curve")
        first = rebuild(box, f"Edge{k + 1}", curve)
        self.assertIs(rebuild(box, f"Edge{k + 1}", curve), first)
        curve.Shape = pb.to_edge(bulge(2e-3))
        second = rebuild(box, f"Edge{k + 1}", curve)
        self.assertIsNot(second, first)
        self.assertAlmostEqual(second.gap, 1.5e-3, delta=1e-9)
        box.Height = 4
        self.doc.recompute()
        with self.assertRaises(CurveError):  # the curve ends at z = 3, the edge now at z = 4
            rebuild(box, f"Edge{k + 1}", curve)

    def test_saved_and_reopened(self):
        box = self.doc.addObject("Part::Box", "Box")
        box.Length, box.Width, box.Height = 2, 2, 3
        self.doc.recompute()
        k = box_edge_index(box.Shape)
        curve = self.add_curve(bulge(1e-3), "Curve")
        make_replace_edge(box, f"Edge{k + 1}", curve, doc=self.doc)
        self.doc.recompute()
        doc = self.reopen()
        rep = doc.getObject("ReplaceEdge")
        self.assertEqual(rep.Proxy.Type, "Sketchwb::ReplaceEdge")
        self.assertEqual(list(rep.Edge[1]), [f"Edge{k + 1}"])
        rep.touch()
        doc.recompute()
        self.assertNotIn("Invalid", rep.State)
        self.assertTrue(rep.Shape.isValid())
        self.assertAlmostEqual(rep.Gap.Value, 0.75e-3, delta=1e-9)

    def test_failure_adds_nothing(self):
        box = self.doc.addObject("Part::Box", "Box")
        box.Length, box.Width, box.Height = 2, 2, 3
        self.doc.recompute()
        k = box_edge_index(box.Shape)
        curve = self.add_curve(bulge(2.0), "Far")
        names = [o.Name for o in self.doc.Objects]
        with self.assertRaises(CurveError) as ctx:
            make_replace_edge(box, f"Edge{k + 1}", curve, doc=self.doc)
        self.assertRegex(str(ctx.exception), r"Face\d+ \(Plane\)")
        self.assertEqual([o.Name for o in self.doc.Objects], names)

    def test_edge_source_refuses(self):
        curve = self.add_curve(bulge(1e-3), "Curve")
        with self.assertRaises(CurveError) as ctx:
            edge_source(curve)
        self.assertIn("no Source edge", str(ctx.exception))
        sm = make_smooth(curve, 0.0, doc=self.doc)
        with self.assertRaises(CurveError) as ctx:
            edge_source(sm)
        self.assertIn("not one edge", str(ctx.exception))

    def test_soapbox_edge(self):
        if not os.path.isfile(SOAPBOX):
            self.skipTest(f"the soapbox STEP is not found ({SOAPBOX}); set SKETCHWB_SHARED_DATA")
        obj = self.doc.addObject("Part::Feature", "Soapbox")
        obj.Shape = Part.read(SOAPBOX)
        sm = make_smooth((obj, SOAPBOX_EDGE), 4.0, doc=self.doc)
        self.doc.recompute()  # gives the shape an identity location: compare from here
        before = obj.Shape.exportBrepToString()
        t0 = time.perf_counter()
        rep = make_replace_edge(obj, SOAPBOX_EDGE, sm, doc=self.doc)
        self.doc.recompute()
        seconds = time.perf_counter() - t0
        src, out = obj.Shape, rep.Shape
        self.assertTrue(out.isValid())
        out.check(False)
        self.assertEqual((len(out.Faces), len(out.Edges)), (len(src.Faces), len(src.Edges)))
        for i, (fo, fs) in enumerate(zip(out.Faces, src.Faces), 1):
            self.assertEqual(surface_params(fo.Surface), surface_params(fs.Surface), f"Face{i}")
        new = out.Edges[int(SOAPBOX_EDGE[4:]) - 1]
        d = edge_face_distances(out, new)
        self.assertEqual(len(d), 2)
        self.assertTrue(all(di <= rep.EdgeTolerance.Value * (1 + 1e-9) + 1e-9 for di in d))
        reported = [float(row.split("distance ")[1]) for row in rep.FaceGaps]
        for di, r in zip(d, reported):  # 3 significant digits shown
            self.assertAlmostEqual(di, r, delta=1e-9 + 6e-3 * r)
        self.assertLess(abs(out.Volume - src.Volume), 1e-4 * src.Volume)
        self.assertEqual(obj.Shape.exportBrepToString(), before)
        print(f"soapbox {SOAPBOX_EDGE}: {'; '.join(rep.FaceGaps)}; distToShape {['%.3g' % x for x in d]}; "
              f"tolerance {rep.EdgeTolerance.Value:.3g}; smooth deviation {sm.Deviation.Value:.3g}; "
              f"volume change {rep.VolumeChange:.3g}; make + recompute {seconds:.2f} s")
