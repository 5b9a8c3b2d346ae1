"""FreeCAD tests of Smooth in tolerance mode, with G1 / G2 ends and matched neighbour edges.

Registered in :mod:`freecad_sketchwb.fctests`.  Oracles: OpenCASCADE's
``distToShape`` for the distance of the result from the source (dense
samples both ways), ``Part.Edge`` derivatives (``derivative1At``,
``curvatureAt``, ``centerOfCurvatureAt``) of the result and of the neighbour
edge, the closed-form tangent and curvature of a circle.
"""

from __future__ import annotations

import math

import numpy as np

import FreeCAD as App
import Part

from sketchwb_core.bspline import CurveError
from sketchwb_core.smoothing import default_tolerance, smooth

from freecad_sketchwb.features import smooth as smooth_mod
from freecad_sketchwb.fctests.common import DocumentCase, V, dist_to_shape, edge_curve, noisy_curve, vec


def two_sided(a_edge, b_edge, n: int = 801) -> float:
    """Largest distance of samples of each edge from the other edge (OpenCASCADE's distToShape)."""
    A = np.array([vec(p) for p in a_edge.discretize(Number=n)])
    B = np.array([vec(p) for p in b_edge.discretize(Number=n)])
    return float(max(dist_to_shape(b_edge, A).max(), dist_to_shape(a_edge, B).max()))


def edge_geometry(edge, at_end: bool):
    """Point, unit tangent along the edge, curvature vector at one end, by OpenCASCADE."""
    u = edge.LastParameter if at_end else edge.FirstParameter
    p = vec(edge.valueAt(u))
    d1 = vec(edge.derivative1At(u))
    k = edge.curvatureAt(u)
    K = np.zeros(3)
    if k > 1e-12:
        c = vec(edge.centerOfCurvatureAt(u))
        K = (c - p) / np.linalg.norm(c - p) * k
    return p, d1 / np.linalg.norm(d1), K


class TestSmoothTolerance(DocumentCase):
    def test_new_objects_default_to_tolerance_mode_with_the_default_tolerance(self):
        src_curve = noisy_curve(6)
        src = self.add_curve(src_curve)
        obj = smooth_mod.make_smooth((src, "Edge1"))
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        tol = default_tolerance(src_curve)
        self.assertEqual(obj.Mode, "tolerance")
        self.assertAlmostEqual(float(obj.Tolerance), tol, places=12)
        self.assertLessEqual(obj.PoleCount, obj.SourcePoles)
        d = two_sided(obj.Shape.Edge1, src.Shape.Edge1)
        self.assertLessEqual(d, tol * (1 + 1e-6))
        self.assertLessEqual(float(obj.Deviation), tol)
        self.assertLessEqual(d, float(obj.Deviation) * (1 + 1e-6) + 1e-9)

    def test_tolerance_mode_takes_the_fewest_poles(self):
        src_curve = noisy_curve(6, seed=4)
        src = self.add_curve(src_curve)
        tol = 0.15
        obj = smooth_mod.make_smooth(src, tolerance=tol, continuity="C1")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertLessEqual(two_sided(obj.Shape.Edge1, src.Shape.Edge1), tol * (1 + 1e-6))
        k = math.ceil(obj.ResultLevel)
        self.assertEqual(obj.PoleCount, 2**k + 3)
        coarser = self.add_curve(smooth(src_curve, k - 1, "C1").curve, "Coarser")
        self.assertGreater(two_sided(coarser.Shape.Edge1, src.Shape.Edge1), tol)

    def test_g2_ends_keep_tangent_and_curvature(self):
        src_curve = noisy_curve(6, seed=2, noise=0.02)
        src = self.add_curve(src_curve)
        obj = smooth_mod.make_smooth(src, tolerance=0.1, continuity="G2")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        for at_end in (False, True):
            p0, T0, K0 = edge_geometry(src.Shape.Edge1, at_end)
            p1, T1, K1 = edge_geometry(obj.Shape.Edge1, at_end)
            self.assertLess(np.linalg.norm(p1 - p0), 1e-9)
            self.assertLess(np.linalg.norm(T1 - T0), 1e-9)
            self.assertLess(np.linalg.norm(K1 - K0), 1e-7 * max(1.0, np.linalg.norm(K0)))

    def test_matched_end_takes_the_neighbour_arc(self):
        R = 2.0
        arc = self.doc.addObject("Part::Feature", "Arc")
        arc.Shape = Part.Edge(Part.ArcOfCircle(Part.Circle(V(0, 0, 0), V(0, 0, 1), R), 0.0, math.pi / 3))
        end = np.array([R * math.cos(math.pi / 3), R * math.sin(math.pi / 3), 0.0])
        c = noisy_curve(5, seed=7, noise=0.01)
        P = c.poles - c.poles[0] + end[:2]  # starts where the arc ends
        from sketchwb_core.bspline import BSplineCurve

        src = self.add_curve(BSplineCurve(3, c.knots, P))
        obj = smooth_mod.make_smooth((src, "Edge1"), tolerance=0.5, continuity="G2", match_start=(arc, "Edge1"))
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        p, T, K = edge_geometry(obj.Shape.Edge1, False)
        pa, Ta, Ka = edge_geometry(arc.Shape.Edge1, True)
        self.assertLess(np.linalg.norm(p - end), 1e-9)
        self.assertLess(np.linalg.norm(T - np.array([-math.sin(math.pi / 3), math.cos(math.pi / 3), 0])), 1e-9)
        self.assertLess(np.linalg.norm(K - (-end / R**2)), 1e-7)  # 1/R towards the centre
        self.assertLess(np.linalg.norm(K - Ka), 1e-7)
        self.assertLess(np.linalg.norm(T - Ta), 1e-9)
        # the neighbour found in the same shape: a wire of the arc and the curve
        wire = self.doc.addObject("Part::Feature", "Wire")
        wire.Shape = Part.Wire([arc.Shape.Edge1, src.Shape.Edge1])
        self.doc.recompute()
        start, stop = smooth_mod.adjacent_edges((wire, "Edge2"))
        self.assertEqual((start[0].Name, start[1]), ("Wire", "Edge1"))
        self.assertIsNone(stop)

    def test_bad_arguments_add_nothing(self):
        src = self.add_curve(noisy_curve(4))
        far = self.doc.addObject("Part::Feature", "Far")
        far.Shape = Part.makeLine(V(100, 100, 0), V(101, 100, 0))
        self.doc.recompute()
        n = len(self.doc.Objects)
        with self.assertRaisesRegex(CurveError, "a level or a tolerance, not both"):
            smooth_mod.make_smooth(src, 2.0, tolerance=0.1)
        with self.assertRaisesRegex(CurveError, "tolerance must be a distance > 0"):
            smooth_mod.make_smooth(src, tolerance=-1.0)
        with self.assertRaisesRegex(CurveError, "keeps the end points"):
            smooth_mod.make_smooth(src, tolerance=0.1, continuity="none")
        with self.assertRaisesRegex(CurveError, "does not meet the start"):
            smooth_mod.make_smooth(src, tolerance=0.1, continuity="G1", match_start=(far, "Edge1"))
        self.assertEqual(len(self.doc.Objects), n)

    def test_saved_and_reopened_keeps_mode_tolerance_and_match(self):
        c = noisy_curve(5)
        src = self.add_curve(c)
        p = c(0.0)
        line = self.doc.addObject("Part::Feature", "Lead")
        line.Shape = Part.makeLine(V(p[0] - 1.0, p[1] - 0.5, 0), V(p[0], p[1], 0))
        self.doc.recompute()
        smooth_mod.make_smooth(src, tolerance=0.2, continuity="G1", match_start=(line, "Edge1"), name="ByTol")
        lv = smooth_mod.make_smooth(src, 2.5, "C1", name="ByLevel")
        self.doc.recompute()
        a = self.doc.getObject("ByTol")
        self.assertTrue(a.isValid(), a.getStatusString())
        T = edge_geometry(a.Shape.Edge1, False)[1]
        self.assertLess(np.linalg.norm(T - np.array([1.0, 0.5, 0]) / math.hypot(1.0, 0.5)), 1e-9)
        before = [edge_curve(o).poles for o in (a, lv)]
        doc = self.reopen()
        a, b = doc.getObject("ByTol"), doc.getObject("ByLevel")
        self.assertEqual((a.Mode, float(a.Tolerance), a.Continuity), ("tolerance", 0.2, "G1"))
        self.assertEqual((a.MatchStart[0].Name, list(a.MatchStart[1])), ("Lead", ["Edge1"]))
        self.assertEqual((b.Mode, b.Level, b.Continuity), ("level", 2.5, "C1"))
        for o in (a, b):
            o.touch()
        doc.recompute()
        for o, want in zip((a, b), before):  # the same result (the saved ASCII BREP source rounds at 1e-16)
            np.testing.assert_allclose(edge_curve(o).poles, want, rtol=0, atol=1e-9)
