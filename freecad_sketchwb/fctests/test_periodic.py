"""FreeCAD tests of periodic curves: core periodic curves as periodic Part B-splines, closed wires smoothed.

Oracles: OpenCASCADE's own evaluation (``value``, ``getDN``) of the periodic
``Part.BSplineCurve`` against the core's scipy evaluation; OCC's one-sided
derivatives at the seam of the opened copy (``setNotPeriodic``, then
``getDN`` at its first and last parameter); ``distToShape`` between the
smoothed edge and the source wire; closed forms (points on an ellipse).
"""

from __future__ import annotations

import math
import unittest

import numpy as np

import FreeCAD as App
import Part

from sketchwb_core.bspline import CurveError
from sketchwb_core.periodic import PeriodicCurve
from sketchwb_core.periodic_smoothing import smooth_closed, smooth_closed_to_tolerance

from freecad_sketchwb.fcbridge import periodic as fp
from freecad_sketchwb.fctests.common import DocumentCase, dist_to_shape

V = App.Vector


def _xyz(v) -> np.ndarray:
    return np.array([v.x, v.y, v.z], dtype=float)


def _pad(P: np.ndarray) -> np.ndarray:
    return P if P.shape[1] == 3 else np.c_[P, np.zeros(len(P))]


def _random_periodic(m: int, dim: int, seed: int) -> PeriodicCurve:
    rng = np.random.default_rng(seed)
    return PeriodicCurve(rng.normal(size=(m, dim)) * 10.0)


def _seam_jumps(bs) -> list[float]:
    """Relative jumps of derivatives 0..2 across the seam, by OCC: the opened copy's
    derivatives at its last parameter (left of the seam) against its first (right)."""
    c = bs.copy()
    c.setNotPeriodic()
    a, b = c.FirstParameter, c.LastParameter
    out = []
    for k in range(3):
        left = _xyz(c.value(b) if k == 0 else c.getDN(b, k))
        right = _xyz(c.value(a) if k == 0 else c.getDN(a, k))
        out.append(float(np.linalg.norm(left - right) / max(1.0, np.linalg.norm(right))))
    return out


def _ellipse_wire(pieces: int = 4, a: float = 30.0, b: float = 12.0):
    """A closed wire of ``pieces`` arcs of one ellipse (exact conics), starting at (a, 0)."""
    ell = Part.Ellipse(V(0, 0, 0), a, b)
    cuts = np.linspace(0.0, 2 * math.pi, pieces + 1)
    return [Part.Edge(ell, float(cuts[k]), float(cuts[k + 1])) for k in range(pieces)], ell


class TestPeriodicBridge(unittest.TestCase):
    """Core periodic curves <-> periodic Part B-splines, and closed wires smoothed periodically."""

    def test_periodic_geometry_is_what_occ_evaluates(self):
        for m, dim in ((4, 2), (8, 2), (13, 3), (64, 2)):
            pc = _random_periodic(m, dim, m)
            bs = fp.to_periodic_geometry(pc)
            self.assertTrue(bs.isPeriodic())
            self.assertEqual((bs.Degree, bs.NbPoles), (3, m))
            self.assertEqual((bs.FirstParameter, bs.LastParameter), (0.0, 1.0))
            u = np.linspace(0.0, 1.0, 97)
            occ = np.array([_xyz(bs.value(float(x))) for x in u])
            scale = float(np.abs(pc.poles).max())
            self.assertLess(np.abs(occ - _pad(pc(u))).max(), 1e-12 * scale)
            for k in (1, 2):
                occ_d = np.array([_xyz(bs.getDN(float(x), k)) for x in u[1:-1]])
                core_d = _pad(pc(u[1:-1], k))
                self.assertLess(np.abs(occ_d - core_d).max(), 1e-10 * np.abs(core_d).max())
            edge = fp.to_periodic_edge(pc)
            self.assertTrue(edge.isClosed())

    def test_the_seam_is_c2_in_occ(self):
        for m in (4, 9, 32):
            bs = fp.to_periodic_geometry(_random_periodic(m, 2, 100 + m))
            self.assertEqual(bs.Continuity, "C2")
            for k, jump in enumerate(_seam_jumps(bs)):
                self.assertLess(jump, 1e-9, f"derivative {k} jumps by {jump:.3g} at the seam ({m} poles)")

    def test_round_trip_is_exact_and_any_period_is_read(self):
        pc = _random_periodic(16, 3, 7)
        back = fp.from_periodic_geometry(fp.to_periodic_geometry(pc))
        np.testing.assert_array_equal(back.poles, pc.poles)
        flat = _random_periodic(8, 2, 8)
        np.testing.assert_array_equal(fp.from_periodic_geometry(fp.to_periodic_geometry(flat)).poles, flat.poles)
        # a periodic curve on [2, 7]: the same poles, the parameter mapped affinely
        bs = Part.BSplineCurve()
        bs.buildFromPolesMultsKnots([V(*map(float, p)) for p in pc.poles], [1] * 17,
                                    [float(x) for x in np.linspace(2.0, 7.0, 17)], True, 3)
        got = fp.from_periodic_geometry(bs)
        u = np.linspace(0.0, 1.0, 41)
        occ = np.array([_xyz(bs.value(2.0 + 5.0 * float(x))) for x in u])
        self.assertLess(np.abs(occ - got(u)).max(), 1e-12 * np.abs(pc.poles).max())

    def test_other_curves_are_refused_clearly(self):
        line = Part.LineSegment(V(0, 0, 0), V(1, 0, 0)).toBSpline()
        with self.assertRaisesRegex(CurveError, "uniform periodic cubic"):
            fp.from_periodic_geometry(line)
        bs = Part.BSplineCurve()
        P = _random_periodic(8, 3, 2).poles
        bs.buildFromPolesMultsKnots([V(*map(float, p)) for p in P], [1] * 9,
                                    [0.0, 0.1, 0.3, 0.35, 0.5, 0.6, 0.8, 0.9, 1.0], True, 3)
        with self.assertRaisesRegex(CurveError, "uniform periodic cubic"):
            fp.from_periodic_geometry(bs)
        with self.assertRaisesRegex(CurveError, "XY plane"):
            fp.from_periodic_geometry(fp.to_periodic_geometry(PeriodicCurve(P)), dim=2)

    def test_closed_source_of_a_periodic_edge_is_exact(self):
        pc = _random_periodic(32, 2, 11)
        src, info = fp.closed_source([fp.to_periodic_edge(pc)])
        self.assertIsInstance(src, PeriodicCurve)
        self.assertTrue(info.smooth)
        np.testing.assert_array_equal(src.poles, pc.poles)

    def test_a_closed_wire_of_ellipse_arcs_smooths_without_a_seam(self):
        edges, ell = _ellipse_wire()
        src, info = fp.closed_source(edges)
        self.assertTrue(info.closed and info.smooth, info)
        self.assertLess(info.angle_deg, 1e-6)
        res = smooth_closed(src, 2, allow_more_poles=True)
        bs = fp.to_periodic_geometry(res.curve)
        for jump in _seam_jumps(bs):
            self.assertLess(jump, 1e-9)
        # OCC's distance from the true ellipse to the smoothed edge within the reported deviation
        s = np.linspace(0.0, 2 * math.pi, 181)
        E = np.c_[30 * np.cos(s), 12 * np.sin(s)]
        d = dist_to_shape(bs.toShape(), E)
        self.assertLessEqual(d.max(), res.deviation * (1 + 1e-3) + 1e-7)
        self.assertLess(res.deviation, 0.5)
        # and the tolerance mode stays within its tolerance, by OCC's distance
        tol = 0.05
        res_t = smooth_closed_to_tolerance(src, tol, allow_more_poles=True)
        edge = fp.to_periodic_edge(res_t.curve)
        self.assertLessEqual(dist_to_shape(edge, E).max(), tol)
        back = np.array([_xyz(edge.valueAt(float(x))) for x in np.linspace(0.0, 1.0, 181)])
        wire = Part.Wire(edges)
        self.assertLessEqual(dist_to_shape(wire, back).max(), tol)

    def test_a_corner_at_the_seam_is_reported(self):
        pts = [V(0, 0, 0), V(40, 0, 0), V(20, 30, 0)]
        edges = [Part.LineSegment(pts[k], pts[(k + 1) % 3]).toShape() for k in range(3)]
        src, info = fp.closed_source(edges)
        self.assertTrue(info.closed)
        self.assertFalse(info.smooth)
        # the turn at the start vertex of the chain is one of the triangle's exterior angles
        ext = []
        for k in range(3):
            a = _xyz(pts[k]) - _xyz(pts[k - 1])
            b = _xyz(pts[(k + 1) % 3]) - _xyz(pts[k])
            ext.append(math.degrees(math.acos(float(a @ b / np.linalg.norm(a) / np.linalg.norm(b)))))
        self.assertTrue(any(abs(info.angle_deg - e) < 1e-6 for e in ext), (info.angle_deg, ext))

    def test_an_open_chain_is_refused(self):
        edges = [Part.LineSegment(V(0, 0, 0), V(1, 0, 0)).toShape(), Part.LineSegment(V(1, 0, 0), V(1, 1, 0)).toShape()]
        with self.assertRaisesRegex(CurveError, "not form a closed curve"):
            fp.closed_source(edges)


class TestClosedFit(DocumentCase):
    """Fit of a closed wire (its samples close on themselves): periodic, C2 at the seam, within the tolerance."""

    def _closed_polygon(self, n: int = 120):
        a = 0.4 + 2 * math.pi * np.arange(n) / n
        P = np.c_[30 * np.cos(a), 12 * np.sin(a) + 2 * np.sin(3 * a), np.zeros(n)]
        wire = self.doc.addObject("Part::Feature", "Loop")
        wire.Shape = Part.makePolygon([V(*p) for p in np.vstack([P, P[:1]])])
        self.doc.recompute()
        return wire, P

    def test_auto_fits_a_closed_wire_periodically_within_the_tolerance(self):
        from freecad_sketchwb.features.fit import make_fit

        wire, P = self._closed_polygon()
        obj = make_fit(wire, tolerance=0.2, doc=self.doc)
        self.doc.recompute()
        c = obj.Shape.Edges[0].Curve
        self.assertTrue(c.isPeriodic())
        self.assertEqual(obj.Closed, "auto")
        self.assertEqual(obj.PoleCount, c.NbPoles)
        self.assertEqual(c.NbPoles % 4, 0)
        self.assertLess(max(_seam_jumps(c)), 1e-9)
        d = dist_to_shape(obj.Shape, P)  # OCC's distance of every vertex from the fitted edge
        self.assertLessEqual(float(d.max()), 0.2 + 1e-6)
        self.assertAlmostEqual(float(obj.MaxResidual), float(d.max()), delta=1e-3)

    def test_open_keeps_the_open_fit_and_bad_settings_are_refused(self):
        from freecad_sketchwb.features.fit import make_fit

        wire, _ = self._closed_polygon()
        obj = make_fit(wire, tolerance=0.2, doc=self.doc, closed="open", name="OpenFit")
        self.doc.recompute()
        self.assertFalse(obj.Shape.Edges[0].Curve.isPeriodic())
        n = len(self.doc.Objects)
        for kw in ({"closed": "sometimes"}, {"closed": "closed", "degree": 5},
                   {"closed": "closed", "level": 2, "tremor_filter": True}):
            with self.assertRaises(CurveError):
                make_fit(wire, doc=self.doc, **kw)
        self.assertEqual(len(self.doc.Objects), n)


class TestClosedSmooth(DocumentCase):
    """Smooth of a closed wire in tolerance mode: a periodic edge, C2 at the seam, within the tolerance."""

    def _wobbly_loop(self):
        """A closed wire of four B-spline edges through samples of a wobbly ellipse (C0 joins only)."""
        s = np.linspace(0.0, 2 * math.pi, 97)
        P = np.c_[30 * np.cos(s) + 0.4 * np.cos(9 * s), 12 * np.sin(s) + 0.4 * np.sin(7 * s), np.zeros(s.size)]
        P[-1] = P[0]
        edges = []
        for k in range(4):
            bs = Part.BSplineCurve()
            bs.interpolate([V(*p) for p in P[24 * k: 24 * k + 25]])
            edges.append(bs.toShape())
        obj = self.doc.addObject("Part::Feature", "Loop")
        obj.Shape = Part.Wire(edges)
        self.doc.recompute()
        return obj

    def test_a_closed_wire_smooths_periodically_within_the_tolerance(self):
        from freecad_sketchwb.features.smooth import make_smooth

        loop = self._wobbly_loop()
        before = loop.Shape.exportBrepToString()
        obj = make_smooth(loop, tolerance=0.6, doc=self.doc)
        self.doc.recompute()
        self.assertEqual(obj.Closed, "auto")
        c = obj.Shape.Edges[0].Curve
        self.assertTrue(c.isPeriodic())
        self.assertEqual(obj.PoleCount, c.NbPoles)
        self.assertLess(max(_seam_jumps(c)), 1e-9)
        # two-sided distance by OCC: samples of each within the tolerance of the other
        e = obj.Shape.Edges[0]
        mine = np.array([_xyz(e.valueAt(float(x))) for x in np.linspace(e.FirstParameter, e.LastParameter, 400)])
        theirs = np.vstack([_edge_samples(x) for x in loop.Shape.Edges])
        d = max(dist_to_shape(loop.Shape, mine).max(), dist_to_shape(obj.Shape, theirs).max())
        self.assertLessEqual(d, 0.6)
        self.assertLessEqual(d, float(obj.Deviation) + 1e-6)
        self.assertEqual(loop.Shape.exportBrepToString(), before)

    def test_open_keeps_the_seam_as_ends(self):
        from freecad_sketchwb.features.smooth import make_smooth

        loop = self._wobbly_loop()
        a = make_smooth(loop, tolerance=0.6, doc=self.doc, name="OpenSmooth")
        a.Closed = "open"
        self.doc.recompute()
        self.assertFalse(a.Shape.Edges[0].Curve.isPeriodic())
        self.assertEqual(a.PoleCount, a.Shape.Edges[0].Curve.NbPoles)

    def test_level_mode_takes_the_periodic_levels_and_the_preview_is_the_object(self):
        from freecad_sketchwb.features.smooth import PeriodicSmoothSession, make_smooth, session_for
        from freecad_sketchwb.features.sources import resolve_curve

        loop = self._wobbly_loop()
        obj = make_smooth(loop, level=2.5, doc=self.doc, name="LevelSmooth")
        self.doc.recompute()
        c = obj.Shape.Edges[0].Curve
        self.assertTrue(c.isPeriodic())
        self.assertEqual(c.NbPoles, 4 * 2**3)
        self.assertLess(max(_seam_jumps(c)), 1e-9)
        s = session_for(resolve_curve([(loop, ())]))
        self.assertIsInstance(s, PeriodicSmoothSession)
        k, P = s.poles(2.5)
        self.assertEqual((k, P.shape[0]), (3, c.NbPoles))
        # the preview's points are OCC's points of the object's edge at the same parameters
        pts = s.points(2.5, "C0")
        occ = np.array([_xyz(c.value(float(u))) for u in s.u])
        np.testing.assert_allclose(pts, occ, rtol=0, atol=1e-9 * 30)
        d = s.deviation(2.5)
        self.assertAlmostEqual(d, float(obj.Deviation), delta=1e-6)
        self.assertGreaterEqual(s.deviation_bound(2.5) * (1 + 1e-9), d)
        # a closed curve has no ends to match
        with self.assertRaises(CurveError):
            s.set_match(object(), None)


def _edge_samples(edge, n: int = 200) -> np.ndarray:
    return np.array([_xyz(edge.valueAt(float(x))) for x in np.linspace(edge.FirstParameter, edge.LastParameter, n)])
