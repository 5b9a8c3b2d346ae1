"""The Curvature comb object against closed forms and OpenCASCADE's own curvature.

Oracles: the circle and the ellipse in closed form (point, normal, curvature
:math:`ab / (a^2 \\sin^2 t + b^2 \\cos^2 t)^{3/2}`), ``Part.Edge.curvatureAt`` /
``normalAt`` (OCC's evaluation) on a dense parameter grid, the bounding box
OCC computes; a saved document reopened must give the same shape and numbers.
"""

from __future__ import annotations

import math
import os

import numpy as np

import FreeCAD as App
import Part

from sketchwb_core.bspline import BSplineCurve, CurveError

from freecad_sketchwb.fcbridge import curves as pb

from .common import DocumentCase, V, noisy_curve, vec


def teeth(obj) -> tuple[np.ndarray, np.ndarray]:
    """(bases, tips) of the comb's tooth edges, from the shape (start and end of each line)."""
    edges = obj.Shape.SubShapes[0].Edges
    b = np.array([vec(e.valueAt(e.FirstParameter)) for e in edges])
    t = np.array([vec(e.valueAt(e.LastParameter)) for e in edges])
    return b, t


def bowed_square(eps: float = 0.01, bow: float = 0.05, per_side: int = 6) -> BSplineCurve:
    """An open cubic around a 10 x 10 square with slightly bowed sides and near-corners
    (poles ``eps`` before and after each corner)."""
    corners = np.array([[0, 0], [10, 0], [10, 10], [0, 10]], float)
    pts = []
    for i in range(4):
        a, b = corners[i], corners[(i + 1) % 4]
        d = (b - a) / 10
        n = np.array([d[1], -d[0]])
        pts += ([a - eps * (a - corners[i - 1]) / 10] if i else []) + [a, a + eps * d]
        pts += [a + t * 10 * d + bow * 10 * math.sin(math.pi * t) * n for t in np.linspace(0, 1, per_side + 1)[1:-1]]
    pts += [corners[0] - eps * (corners[0] - corners[3]) / 10, corners[0]]
    P = np.array(pts)
    m, p = len(P), 3
    return BSplineCurve(p, np.r_[np.zeros(p + 1), np.linspace(0, 1, m - p + 1)[1:-1], np.ones(p + 1)], P)


def occ_curvature(edge, n: int = 20001) -> tuple[np.ndarray, np.ndarray]:
    """OCC's curvature and points on a dense grid of the edge's parameters."""
    u = np.linspace(edge.FirstParameter, edge.LastParameter, n)
    k = np.array([edge.curvatureAt(float(x)) for x in u])
    P = np.array([vec(edge.valueAt(float(x))) for x in u])
    return k, P


class TestCombObject(DocumentCase):
    def make(self, source, **kw):
        from freecad_sketchwb.features.comb import make_comb

        obj = make_comb(source, doc=self.doc, **kw)
        self.doc.recompute()
        self.assertFalse(obj.Shape.isNull(), f"comb not computed: {obj.State}")
        return obj

    def test_circle_teeth_in_closed_form(self):
        r, s, c = 4.0, 8.0, np.array([1.0, 2.0, 0.0])
        circ = self.doc.addObject("Part::Feature", "Circle")
        circ.Shape = Part.makeCircle(r, V(*c))
        obj = self.make(circ, scale=s, density=24)
        b, t = teeth(obj)
        self.assertEqual(len(b), 24)
        np.testing.assert_allclose(np.linalg.norm(b - c, axis=1), r, rtol=1e-12)
        # tip = point + s * kappa * outward normal: radius r + s / r, on the base's ray
        np.testing.assert_allclose(t - c, (b - c) * (r + s / r) / r, atol=1e-9)
        self.assertAlmostEqual(obj.CurvatureMin, 1 / r, places=10)
        self.assertAlmostEqual(obj.CurvatureMax, 1 / r, places=10)
        self.assertAlmostEqual(obj.RadiusMin, r, places=8)
        self.assertAlmostEqual(obj.RadiusMax, r, places=8)
        self.assertEqual((obj.CurvatureExtrema, obj.Inflections, obj.ClippedTeeth), (0, 0, 0))
        self.assertEqual((obj.ScaleUsed, obj.TeethCount), (s, 24))
        env = obj.Shape.SubShapes[1].Edges
        self.assertEqual(len(env), 23)  # a polyline through the 24 tips
        for e in env:
            self.assertAlmostEqual(np.linalg.norm(vec(e.Vertexes[0].Point) - c), r + s / r, places=9)

    def test_ellipse_teeth_and_extremes_in_closed_form(self):
        a, b_ = 4.0, 2.0
        el = self.doc.addObject("Part::Feature", "Ellipse")
        el.Shape = Part.Ellipse(V(0, 0, 0), a, b_).toShape()
        obj = self.make(el, scale=3.0, density=60)
        base, tip = teeth(obj)
        self.assertEqual(len(base), 60)
        t = np.arctan2(base[:, 1] / b_, base[:, 0] / a)
        np.testing.assert_allclose(base[:, :2], np.c_[a * np.cos(t), b_ * np.sin(t)], atol=1e-9)
        kappa = a * b_ / (a**2 * np.sin(t) ** 2 + b_**2 * np.cos(t) ** 2) ** 1.5
        out = np.c_[b_ * np.cos(t), a * np.sin(t)]
        out /= np.linalg.norm(out, axis=1)[:, None]
        np.testing.assert_allclose(tip[:, :2], base[:, :2] + 3.0 * kappa[:, None] * out, atol=1e-8)
        np.testing.assert_allclose(tip[:, 2], 0, atol=1e-12)
        self.assertAlmostEqual(obj.CurvatureMax, a / b_**2, places=8)
        self.assertAlmostEqual(obj.CurvatureMin, b_ / a**2, places=8)
        self.assertAlmostEqual(obj.RadiusMin, b_**2 / a, places=8)
        self.assertAlmostEqual(obj.RadiusMax, a**2 / b_, places=8)
        self.assertEqual(obj.CurvatureExtrema, 4)
        np.testing.assert_allclose(np.abs(vec(obj.CurvatureMaxPoint)), [a, 0, 0], atol=1e-7)
        np.testing.assert_allclose(np.abs(vec(obj.CurvatureMinPoint)), [0, b_, 0], atol=1e-7)

    def test_extremes_match_a_dense_evaluation_by_occ(self):
        src = self.add_curve(noisy_curve(5, seed=4, noise=0.08, dim=3))
        obj = self.make(src)
        from scipy.optimize import minimize_scalar

        edge = src.Shape.Edges[0]
        k, _ = occ_curvature(edge)
        u = np.linspace(edge.FirstParameter, edge.LastParameter, k.size)
        h = u[1] - u[0]

        kmax = max(k.max(), -minimize_scalar(lambda x: -edge.curvatureAt(float(x)),
                                             bounds=(max(u[0], u[k.argmax()] - h), min(u[-1], u[k.argmax()] + h)),
                                             method="bounded", options={"xatol": 1e-12}).fun)
        kmin = min(k.min(), minimize_scalar(lambda x: edge.curvatureAt(float(x)),
                                            bounds=(max(u[0], u[k.argmin()] - h), min(u[-1], u[k.argmin()] + h)),
                                            method="bounded", options={"xatol": 1e-12}).fun)
        np.testing.assert_allclose(obj.CurvatureMax, kmax, rtol=1e-7)
        np.testing.assert_allclose(obj.CurvatureMin, kmin, rtol=1e-5, atol=1e-9 * kmax)
        self.assertGreaterEqual(obj.CurvatureMax, k.max() * (1 - 1e-12))
        self.assertLessEqual(obj.CurvatureMin, k.min() * (1 + 1e-12) + 1e-15)
        # extrema: direction changes of OCC's curvature on the grid, steps below a floor ignored
        d = np.diff(k)
        sgn = np.sign(d[np.abs(d) > 1e-9 * k.max()])
        self.assertEqual(obj.CurvatureExtrema, int(np.sum(sgn[1:] != sgn[:-1])))
        self.assertEqual(obj.Inflections, -1)  # a space curve: no signed curvature

    def test_teeth_follow_occ_normals_on_a_free_curve(self):
        src = self.add_curve(noisy_curve(5, seed=2, noise=0.05, dim=2))
        obj = self.make(src, scale=2.5, density=50, limit=0)
        edge = src.Shape.Edges[0]
        base, tip = teeth(obj)
        for p, q in zip(base, tip):
            u = edge.Curve.parameter(V(*map(float, p)))
            k = edge.curvatureAt(u)
            if k < 1e-9:
                continue
            centre = vec(edge.centerOfCurvatureAt(u))
            inward = (centre - p) / np.linalg.norm(centre - p)
            np.testing.assert_allclose(q, p - 2.5 * k * inward, atol=1e-7)

    def test_robust_scale_keeps_the_median_tooth_readable_at_near_corners(self):
        src = self.add_curve(bowed_square(0.01))
        obj = self.make(src, density=400)
        k, P = occ_curvature(src.Shape.Edges[0])
        diag = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))
        self.assertGreater(k.max(), 1000 * np.median(k))  # the corners are spikes
        base, tip = teeth(obj)
        lengths = np.linalg.norm(tip - base, axis=1)
        median = float(np.median(lengths)) / diag  # teeth equally spaced in arc length: the median over length
        self.assertTrue(0.02 <= median <= 0.2, f"median tooth {median:.3%} of the diagonal")
        # the spike teeth are shortened to the limit (1 x the size), not drawn 100 x the size long
        self.assertGreater(obj.ClippedTeeth, 0)
        self.assertLessEqual(lengths.max(), diag * (1 + 1e-3))
        self.assertGreater(obj.ScaleUsed * obj.CurvatureMax, 10 * diag)

    def test_saved_and_reopened_document_keeps_the_comb(self):
        el = self.doc.addObject("Part::Feature", "Ellipse")
        el.Shape = Part.Ellipse(V(1, 1, 0), 5.0, 2.0).toShape()
        obj = self.make(el, density=80, factor=1.5)
        names = ("CurvatureMin", "CurvatureMax", "RadiusMin", "RadiusMax", "CurvatureExtrema", "Inflections",
                 "LargestJump", "ScaleUsed", "AutomaticScale", "TeethCount", "Scale", "ScaleFactor", "Density")
        before = {n: getattr(obj, n) for n in names}
        b0, t0 = teeth(obj)
        self.assertAlmostEqual(obj.ScaleUsed, 1.5 * obj.AutomaticScale, places=12)
        doc = self.reopen("comb.FCStd")
        obj = doc.getObject("CurvatureComb")
        self.assertIsNotNone(obj)
        self.assertEqual(obj.Proxy.Type, "Sketchwb::Comb")
        self.assertFalse(obj.Shape.isNull())
        b1, t1 = teeth(obj)
        np.testing.assert_allclose(t1, t0, rtol=0, atol=1e-12 * 10)  # the stored shape
        obj.touch()
        doc.recompute()
        self.assertFalse(obj.Shape.isNull())
        after = {n: getattr(obj, n) for n in names}
        for n in names:
            self.assertAlmostEqual(float(after[n]), float(before[n]), places=12, msg=n)
        b2, t2 = teeth(obj)
        np.testing.assert_allclose(t2, t0, atol=1e-9)

    def test_the_comb_follows_its_source(self):
        circ = self.doc.addObject("Part::Circle", "Circle")
        circ.Radius = 3.0
        obj = self.make(circ, density=20)
        self.assertAlmostEqual(obj.CurvatureMax, 1 / 3.0, places=10)
        circ.Radius = 6.0
        self.doc.recompute()
        self.assertAlmostEqual(obj.CurvatureMax, 1 / 6.0, places=10)
        b, t = teeth(obj)
        np.testing.assert_allclose(np.linalg.norm(b[:, :2], axis=1), 6.0, rtol=1e-12)
        # automatic scale: teeth a fifth of the diagonal (circle: 0.2 * 2 sqrt 2 r)
        np.testing.assert_allclose(np.linalg.norm(t - b, axis=1), 0.2 * 2 * math.sqrt(2) * 6.0, rtol=2e-3)

    def test_several_edges_one_scale_and_source_unchanged(self):
        a = self.doc.addObject("Part::Feature", "A")
        a.Shape = Part.makeCircle(2.0, V(0, 0, 0), V(0, 0, 1), 0, 90)
        bb = self.doc.addObject("Part::Feature", "B")
        bb.Shape = Part.makeCircle(8.0, V(20, 0, 0), V(0, 0, 1), 0, 90)
        self.doc.recompute()  # the sources' own recompute (their placement into the shape)
        before = (a.Shape.exportBrepToString(), bb.Shape.exportBrepToString())
        obj = self.make([(a, "Edge1"), (bb, "Edge1")], scale=4.0, density=10)
        base, tip = teeth(obj)
        self.assertEqual(len(base), 20)
        np.testing.assert_allclose(np.linalg.norm(tip[:10] - base[:10], axis=1), 4.0 / 2.0, rtol=1e-9)
        np.testing.assert_allclose(np.linalg.norm(tip[10:] - base[10:], axis=1), 4.0 / 8.0, rtol=1e-9)
        self.assertAlmostEqual(obj.CurvatureMax, 0.5, places=10)
        self.assertAlmostEqual(obj.CurvatureMin, 0.125, places=10)
        self.assertEqual(before, (a.Shape.exportBrepToString(), bb.Shape.exportBrepToString()))

    def test_a_straight_edge_has_no_teeth_and_infinite_radii(self):
        line = self.doc.addObject("Part::Feature", "Line")
        line.Shape = Part.makeLine(V(0, 0, 0), V(10, 5, 0))
        obj = self.make(line)
        self.assertEqual(len(obj.Shape.SubShapes[0].Edges), 0)
        self.assertEqual((obj.CurvatureMin, obj.CurvatureMax, obj.ScaleUsed), (0.0, 0.0, 1.0))
        self.assertTrue(math.isinf(obj.RadiusMin) and math.isinf(obj.RadiusMax))
        doc = self.reopen("line.FCStd")
        self.assertTrue(math.isinf(doc.getObject("CurvatureComb").RadiusMax))

    def test_bad_input_adds_nothing(self):
        from freecad_sketchwb.features.comb import make_comb

        circ = self.doc.addObject("Part::Feature", "Circle")
        circ.Shape = Part.makeCircle(2.0)
        box = self.doc.addObject("Part::Box", "Box")
        self.doc.recompute()
        n = len(self.doc.Objects)
        for kw, msg in [({"density": 1}, "density"), ({"scale": -1.0}, "scale must be > 0"),
                        ({"factor": 0.0}, "factor must be > 0"), ({"limit": -1.0}, "tooth limit")]:
            with self.assertRaisesRegex(CurveError, msg):
                make_comb(circ, doc=self.doc, **kw)
        with self.assertRaisesRegex(CurveError, "faces"):
            make_comb(box, doc=self.doc)
        with self.assertRaisesRegex(CurveError, "no source edges"):
            make_comb([], doc=self.doc)
        self.assertEqual(len(self.doc.Objects), n)

    def test_a_broken_source_fails_with_a_message(self):
        circ = self.doc.addObject("Part::Feature", "Circle")
        circ.Shape = Part.makeCircle(2.0)
        obj = self.make(circ)
        circ.Shape = Part.Shape()
        obj.touch()
        self.doc.recompute()
        self.assertIn("Invalid", obj.State)


class TestCombInfo(DocumentCase):
    def test_info_on_a_comb_prints_its_numbers(self):
        from freecad_sketchwb.features.comb import make_comb
        from freecad_sketchwb.features.info import describe

        el = self.doc.addObject("Part::Feature", "Ellipse")
        el.Shape = Part.Ellipse(V(0, 0, 0), 4.0, 2.0).toShape()
        obj = make_comb(el, doc=self.doc)
        self.doc.recompute()
        text = describe(obj)
        self.assertIn("curvature comb", text)
        self.assertIn("4 curvature extrema", text)
        # b / a^2 .. a / b^2, radius b^2 / a .. a^2 / b
        self.assertIn("curvature 0.125 .. 1 /mm, radius 1 .. 8 mm", text)
        self.assertIn("0 inflections", text)

    def test_info_prints_fairness_and_join_gaps(self):
        import re

        from freecad_sketchwb.features.info import describe

        # a quarter circle of radius 2 ending at (0, 2) going -x, then one of radius 1 starting there
        # the same way (centre (0, 1)): G0 = 0, G1 = 0, curvature vectors (0, -1/2) and (0, -1): G2 1/2
        a = self.doc.addObject("Part::Feature", "A")
        a.Shape = Part.makeCircle(2.0, V(0, 0, 0), V(0, 0, 1), 0, 90)
        b = self.doc.addObject("Part::Feature", "B")
        b.Shape = Part.makeCircle(1.0, V(0, 1, 0), V(0, 0, 1), 90, 180)
        self.doc.recompute()
        text = describe([(a, "Edge1"), (b, "Edge1")])
        self.assertIn("curvature 0.5 .. 0.5 /mm, radius 2 .. 2 mm", text)
        self.assertIn("curvature 1 .. 1 /mm, radius 1 .. 1 mm", text)
        self.assertEqual(text.count("fairness: curvature extrema 0, inflections 0"), 2)
        self.assertIn("joins of the 2 selected edges", text)
        m = re.search(r"join 1-2 at \(([^)]*)\): G0 (\S+) mm, G1 (\S+) deg, G2 (\S+) relative \((\S+) /mm\)", text)
        self.assertIsNotNone(m, text)
        np.testing.assert_allclose([float(v) for v in m.group(1).split(",")], [0, 2, 0], atol=1e-9)
        g0, g1, g2, g2abs = (float(m.group(i)) for i in range(2, 6))
        self.assertLess(g0, 1e-9)
        self.assertLess(g1, 1e-6)
        self.assertAlmostEqual(g2, 0.5, places=6)
        self.assertAlmostEqual(g2abs, 0.5, places=6)
