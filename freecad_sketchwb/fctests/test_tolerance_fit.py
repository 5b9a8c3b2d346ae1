"""Fit and Smooth segment in tolerance mode: the document objects against OCC's distances.

Each object's edge is measured by OpenCASCADE (``distToShape`` of the points
to the edge, ``valueAt`` samples of the edge against the points' polyline),
and the level below the one taken is computed here from the core and found
outside the tolerance (no object with fewer poles of the same family is
within it).
"""

import unittest

import numpy as np
import Part
from FreeCAD import Vector as V

from sketchwb_core.bspline import BSplineCurve, CurveError, bounding_diagonal
from sketchwb_core.fit_tolerance import DEFAULT_TOLERANCE_FRACTION
from sketchwb_core.fitting import fit_stroke
from sketchwb_core.splitting import smooth_segment

from freecad_sketchwb.fcbridge import curves as pb
from freecad_sketchwb.features import fit as fit_mod
from freecad_sketchwb.features import segment as seg_mod
from freecad_sketchwb.features import smooth_segment as ss_mod

from .common import DocumentCase, dist_to_shape, vec, zigzag

__all__ = ["TestFitToleranceMode", "TestSmoothSegmentToleranceMode"]


def stroke_points(n=240, seed=11, noise=0.02):
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, n)
    return np.c_[30 * t, 8 * np.sin(5 * t), 0 * t] + np.c_[noise * rng.standard_normal((n, 2)), np.zeros(n)]


def polyline_distances(Q, X):
    """Distance of each point of ``Q`` to the polyline through ``X`` (exact point-segment distances)."""
    A, D = X[:-1], X[1:] - X[:-1]
    W = Q[:, None, :] - A[None]
    s = np.clip(np.einsum("ikj,kj->ik", W, D) / np.einsum("kj,kj->k", D, D), 0.0, 1.0)
    return np.linalg.norm(W - s[..., None] * D[None], axis=2).min(axis=1)


def edge_samples(edge, n=1501):
    return np.array([vec(edge.valueAt(float(u))) for u in np.linspace(edge.FirstParameter, edge.LastParameter, n)])


def two_sided(edge, X):
    """Largest attained distance between the edge and the points' polyline, by OCC and brute force."""
    return max(float(dist_to_shape(edge, X).max()), float(polyline_distances(edge_samples(edge), X).max()))


def core_two_sided(curve, X, n=6001):
    """The same for a core curve (polyline of X against dense samples, both ways; the attained maximum)."""
    C = curve(np.linspace(0.0, 1.0, n))
    Cz = np.c_[C, np.zeros(n)] if C.shape[1] == 2 else C
    return max(float(polyline_distances(X, Cz).max()), float(polyline_distances(Cz, X).max()))


class TestFitToleranceMode(DocumentCase):
    def test_default_is_tolerance_mode_within_and_fewest_poles(self):
        P = stroke_points()
        obj = fit_mod.make_fit(P)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertEqual((obj.Mode, obj.Degree), ("tolerance", 3))
        tol = float(obj.Tolerance.Value)
        self.assertAlmostEqual(tol, DEFAULT_TOLERANCE_FRACTION * bounding_diagonal(P), places=9)
        edge = obj.Shape.Edge1
        self.assertLessEqual(two_sided(edge, P), tol + 1e-9)
        self.assertLessEqual(float(obj.Deviation.Value), tol)
        j = int(obj.FitLevel)
        self.assertEqual(obj.PoleCount, 2**j + 3)
        self.assertEqual(edge.Curve.NbPoles, 2**j + 3)
        for k in range(j):  # every coarser level is out of the tolerance
            self.assertGreater(core_two_sided(fit_stroke(P[:, :2], k).curve, P), tol)

    def test_tolerance_and_degree(self):
        P = stroke_points(seed=12)
        tol = 0.05
        obj = fit_mod.make_fit(P, mode="tolerance", tolerance=tol, degree=5)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        edge = obj.Shape.Edge1
        j = int(obj.FitLevel)
        self.assertEqual((edge.Curve.Degree, edge.Curve.NbPoles, obj.PoleCount), (5, 2**j + 5, 2**j + 5))
        self.assertLessEqual(two_sided(edge, P), tol + 1e-9)
        if j > 0:
            self.assertGreater(core_two_sided(fit_stroke(P[:, :2], j - 1, 5).curve, P), tol)

    def test_level_mode_is_the_level_fit(self):
        P = stroke_points(seed=13)
        obj = fit_mod.make_fit(P, level=4)
        self.doc.recompute()
        self.assertEqual(obj.Mode, "level")
        np.testing.assert_array_equal(pb.convert_edge(obj.Shape.Edge1).curve.poles, fit_stroke(P[:, :2], 4).curve.poles)

    def test_refusals_before_creation(self):
        P = stroke_points(seed=14)
        for kwargs, match in (({"mode": "tolerance", "tremor_filter": True}, "tremor filter"),
                              ({"tolerance": 1e-9}, "no fit of degree 3"),
                              ({"tolerance": -1.0}, "tolerance must be"),
                              ({"degree": 9}, "degree"),
                              ({"mode": "fast"}, "mode is")):
            with self.subTest(kwargs):
                with self.assertRaisesRegex(CurveError, match):
                    fit_mod.make_fit(P, **kwargs)
        self.assertEqual(len(self.doc.Objects), 0)

    def test_saved_and_reopened(self):
        P = stroke_points(seed=15)
        fit_mod.make_fit(P, tolerance=0.1, degree=4, name="Fit")
        self.doc.recompute()
        before = pb.convert_edge(self.doc.getObject("Fit").Shape.Edge1).curve
        doc = self.reopen()
        obj = doc.getObject("Fit")
        self.assertEqual((obj.Mode, float(obj.Tolerance.Value), obj.Degree), ("tolerance", 0.1, 4))
        obj.touch()
        doc.recompute()
        np.testing.assert_array_equal(pb.convert_edge(obj.Shape.Edge1).curve.poles, before.poles)

    def test_object_without_the_new_properties_restores_in_level_mode(self):
        P = stroke_points(seed=16)
        obj = fit_mod.make_fit(P, level=3)
        self.doc.recompute()
        for name in ("Mode", "Tolerance", "Degree", "Deviation"):
            obj.removeProperty(name)  # as a document of an earlier version has it
        obj.Proxy.onDocumentRestored(obj)
        self.assertEqual((obj.Mode, float(obj.Tolerance.Value), obj.Degree), ("level", 0.0, 3))
        obj.touch()
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        np.testing.assert_array_equal(pb.convert_edge(obj.Shape.Edge1).curve.poles, fit_stroke(P[:, :2], 3).curve.poles)


class TestSmoothSegmentToleranceMode(DocumentCase):
    def segmented(self):
        src = self.add_curve(zigzag())
        seg = seg_mod.make_segment((src, "Edge1"))
        self.doc.recompute()
        return src, seg

    def test_default_is_tolerance_mode_within_the_source_segment(self):
        _, seg = self.segmented()
        obj = ss_mod.make_smooth_segment((seg, "Edge2"))
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertEqual((obj.Mode, obj.Continuity), ("tolerance", "C1"))
        S, R = seg.Shape.Edges, obj.Shape.Edges
        tol = float(obj.Tolerance.Value)
        src = pb.convert_edge(S[1]).curve
        self.assertAlmostEqual(tol, DEFAULT_TOLERANCE_FRACTION * bounding_diagonal(src.sample(257)), places=9)
        self.assertLessEqual(obj.PoleCount, obj.SourcePoleCount)
        self.assertEqual(obj.SourcePoleCount, S[1].Curve.NbPoles)
        self.assertEqual(R[1].Curve.NbPoles, obj.PoleCount)
        # within the tolerance both ways (OCC's distances)
        self.assertLessEqual(float(dist_to_shape(S[1], edge_samples(R[1], 301)).max()), tol + 1e-9)
        self.assertLessEqual(float(dist_to_shape(R[1], edge_samples(S[1], 301)).max()), tol + 1e-9)
        self.assertLessEqual(float(obj.Deviation.Value), tol)
        # joins kept C1 and the neighbours untouched
        for a, b in zip(R[:-1], R[1:]):
            self.assertLess(np.linalg.norm(vec(a.valueAt(a.LastParameter)) - vec(b.valueAt(b.FirstParameter))), 1e-12)
            da, db = vec(a.derivative1At(a.LastParameter)), vec(b.derivative1At(b.FirstParameter))
            self.assertLess(np.linalg.norm(da - db), 1e-8 * np.linalg.norm(da))
        # the integer level below (fewer poles) is out of the tolerance, computed here from the chain
        level = float(obj.ResultLevel)
        self.assertGreaterEqual(level, 0.0)
        j = int(np.ceil(level))
        self.assertEqual(obj.PoleCount, 2**j + 3)
        if j > 0:
            chain = [pb.convert_edge(e).curve for e in S]
            coarse = smooth_segment(chain, 1, j - 1, "C1").segments[1]
            C = coarse(np.linspace(*coarse.domain, 301))
            C3 = np.c_[C, np.zeros(len(C))] if C.shape[1] == 2 else C
            self.assertGreater(float(dist_to_shape(S[1], C3).max()), tol)

    def test_seven_pole_segment_does_not_grow(self):
        mid = BSplineCurve(3, [1, 1, 1, 1, 1.1, 1.5, 1.6, 2, 2, 2, 2],
                           [[1, 0], [1.3, 0.8], [1.6, -0.5], [2, 1.2], [2.4, 0.1], [2.7, 0.6], [3, 0]])
        left = BSplineCurve(1, [0, 0, 1, 1], [[0, 0], [1, 0]])
        right = BSplineCurve(1, [2, 2, 3, 3], [[3, 0], [4, 0]])
        wire = self.doc.addObject("Part::Feature", "Chain")
        wire.Shape = Part.Wire([pb.to_edge(c) for c in (left, mid, right)])
        self.doc.recompute()
        for tol in (None, 1e-6):
            with self.subTest(tol=tol):
                obj = ss_mod.make_smooth_segment((wire, "Edge2"), tolerance=tol, continuity="C0")
                self.doc.recompute()
                self.assertTrue(obj.isValid(), obj.getStatusString())
                self.assertEqual(obj.SourcePoleCount, 7)
                self.assertLessEqual(obj.PoleCount, 7)
                self.assertLessEqual(obj.Shape.Edges[1].Curve.NbPoles, 7)
        self.assertEqual(float(obj.ResultLevel), -1.0)  # 1e-6: no level with at most 7 poles: kept as it is
        more = ss_mod.make_smooth_segment((wire, "Edge2"), tolerance=1e-3, continuity="C0", allow_more_poles=True)
        self.doc.recompute()
        self.assertTrue(more.isValid(), more.getStatusString())
        self.assertGreater(more.PoleCount, 7)
        self.assertLessEqual(float(dist_to_shape(wire.Shape.Edges[1], edge_samples(more.Shape.Edges[1], 301)).max()),
                             1e-3 + 1e-9)

    def test_level_mode_unchanged_and_old_objects(self):
        _, seg = self.segmented()
        obj = ss_mod.make_smooth_segment((seg, "Edge2"), 2.5, "C1")
        self.doc.recompute()
        self.assertEqual((obj.Mode, obj.PoleCount), ("level", 2**3 + 3))
        poles = pb.convert_edge(obj.Shape.Edges[1]).curve.poles
        for name in ("Mode", "Tolerance", "AllowMorePoles", "ResultLevel", "SourcePoleCount"):
            obj.removeProperty(name)
        obj.Proxy.onDocumentRestored(obj)
        self.assertEqual(obj.Mode, "level")
        obj.touch()
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        np.testing.assert_array_equal(pb.convert_edge(obj.Shape.Edges[1]).curve.poles, poles)

    def test_bad_tolerance_refused(self):
        _, seg = self.segmented()
        n = len(self.doc.Objects)
        for kwargs, match in (({"tolerance": 0.0}, "tolerance must be"), ({"mode": "x"}, "mode is")):
            with self.subTest(kwargs):
                with self.assertRaisesRegex(CurveError, match):
                    ss_mod.make_smooth_segment((seg, "Edge2"), **kwargs)
        self.assertEqual(len(self.doc.Objects), n)


if __name__ == "__main__":  # pragma: no cover
    unittest.main()
