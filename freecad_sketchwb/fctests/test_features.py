"""FreeCAD tests of the Part bridge, the sources, the Fit / Smooth / Info features and the addon face.

Registered in :mod:`freecad_sketchwb.fctests` (``freecadcmd -t
freecad_sketchwb.fctests`` runs them); pytest collects them through
``tests/freecad/test_registered.py`` (and ``tests/freecad/test_addon.py`` runs
``freecadcmd -t`` on :class:`TestAddon`).
"""

from __future__ import annotations

import math
import os
import unittest

import numpy as np

import FreeCAD as App
import Part

from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots
from sketchwb_core.fitting import fit_stroke
from sketchwb_core.smoothing import smooth

from freecad_sketchwb import __version__
from freecad_sketchwb.fcbridge import curves as pb
from freecad_sketchwb.features import fit as fit_mod
from freecad_sketchwb.features import info as info_mod
from freecad_sketchwb.features import smooth as smooth_mod
from freecad_sketchwb.features import sources
from freecad_sketchwb.fctests import STARTUP_MODULES
from freecad_sketchwb.fctests.common import (
    ADDON_ROOT,
    BinaryBrep,
    DocumentCase,
    V,
    assert_same_curve,
    dist_to_shape,
    edge_curve,
    noisy_curve,
    part_points,
)


class TestPartBridge(unittest.TestCase):
    def test_round_trip_is_exact(self):
        rng = np.random.default_rng(3)
        knots = np.r_[0, 0, 0, 0, 0.1, 0.35, 0.35, 0.8, 1, 1, 1, 1] * 7.0 - 2.0
        for dim in (2, 3):
            for weights in (None, rng.uniform(0.5, 2.0, 8)):
                c = BSplineCurve(3, knots, rng.normal(size=(8, dim)), weights)
                back = pb.from_geometry(pb.to_geometry(c))
                self.assertEqual(back.dim, dim)
                np.testing.assert_array_equal(back.poles, c.poles)
                np.testing.assert_array_equal(back.knots, c.knots)
                if weights is None:
                    self.assertIsNone(back.weights)
                else:
                    np.testing.assert_array_equal(back.weights, c.weights)

    def test_occ_evaluates_the_same_curve(self):
        rng = np.random.default_rng(4)
        knots = np.r_[0, 0, 0, 0, 0.2, 0.5, 0.5, 0.7, 1, 1, 1, 1]
        for weights in (None, rng.uniform(0.5, 2.0, 8)):
            c = BSplineCurve(3, knots, rng.normal(size=(8, 3)), weights)
            bs = pb.to_geometry(c)
            u = np.linspace(0, 1, 101)
            np.testing.assert_allclose(part_points(bs, u), c(u), atol=1e-12)

    def test_part_curve_to_core_is_exact(self):
        bs = Part.BSplineCurve()
        poles = [V(0, 0, 0), V(1, 3, 0), V(2, -1, 0), V(4, 2, 0), V(5, 0, 0), V(7, 1, 0)]
        bs.buildFromPolesMultsKnots(poles, [4, 2, 4], [0.0, 0.4, 1.5], False, 3)
        c = pb.from_geometry(bs)
        self.assertEqual(c.dim, 2)
        u = np.linspace(0.0, 1.5, 77)
        np.testing.assert_allclose(np.c_[c(u), np.zeros(u.size)], part_points(bs, u), atol=1e-13)

    def test_line_edge(self):
        e = Part.makeLine(V(1, 2, 3), V(4, 6, 3))
        conv = pb.convert_edge(e)
        self.assertTrue(conv.exact)
        c = conv.curve
        self.assertEqual((c.degree, c.dim), (1, 3))
        a, b = c.domain
        np.testing.assert_array_equal(c(a), [1, 2, 3])
        np.testing.assert_array_equal(c(b), [4, 6, 3])

    def test_arc_is_exact_and_rational(self):
        arc = Part.Edge(Part.ArcOfCircle(Part.Circle(V(1, 2, 0), V(0, 0, 1), 3.0), 0.3, 2.5))
        conv = pb.convert_edge(arc)
        self.assertTrue(conv.exact)
        self.assertTrue(conv.curve.is_rational)
        P = conv.curve.sample(400)
        np.testing.assert_allclose(np.linalg.norm(P - [1, 2], axis=1), 3.0, atol=1e-12)
        s = arc.valueAt(arc.FirstParameter)
        np.testing.assert_allclose(conv.curve(conv.curve.domain[0]), [s.x, s.y], atol=1e-12)

    def test_reversed_edge_runs_backwards(self):
        arc = Part.Edge(Part.ArcOfCircle(Part.Circle(V(0, 0, 0), V(0, 0, 1), 2.0), 0.0, 1.0))
        c = pb.convert_edge(arc.reversed()).curve
        end = arc.valueAt(arc.LastParameter)
        np.testing.assert_allclose(c(c.domain[0]), [end.x, end.y], atol=1e-12)

    def test_trimmed_bspline_edge(self):
        bs = pb.to_geometry(noisy_curve(4))
        e = Part.Edge(bs, 0.2, 0.7)
        c = pb.convert_edge(e).curve
        self.assertEqual(c.domain, (0.2, 0.7))
        u = np.linspace(0.2, 0.7, 51)
        np.testing.assert_allclose(np.c_[c(u), np.zeros(u.size)], part_points(bs, u), atol=1e-12)

    def test_bezier_edge_is_exact(self):
        P = np.array([[0, 0, 0], [1, 2, 0], [3, 1, 0], [4, 0, 1.0]])
        bz = Part.BezierCurve()
        bz.setPoles([V(*p) for p in P])
        c = pb.convert_edge(bz.toShape()).curve
        u = np.linspace(0, 1, 21)[:, None]
        bern = (1 - u) ** 3 * P[0] + 3 * u * (1 - u) ** 2 * P[1] + 3 * u**2 * (1 - u) * P[2] + u**3 * P[3]
        np.testing.assert_allclose(c(u.ravel()), bern, atol=1e-14)

    def _offset_edge(self):
        basis = pb.to_geometry(BSplineCurve(3, uniform_knots(1), [[0, 0], [1, 2], [3, 1], [4, 0]]))
        return Part.Edge(Part.OffsetCurve(basis, 0.5, V(0, 0, 1)))

    def test_offset_curve_is_approximated_within_tolerance(self):
        e = self._offset_edge()
        tol = 1e-5
        conv = pb.convert_edge(e, tolerance=tol)
        self.assertFalse(conv.exact)
        self.assertLessEqual(conv.deviation, tol)
        # independent, denser check in both directions
        d1 = dist_to_shape(e, conv.curve.sample(600)).max()
        Q = np.array([[p.x, p.y] for p in e.discretize(Number=600)])
        d2 = dist_to_shape(pb.to_edge(conv.curve), Q).max()
        self.assertLess(max(d1, d2), 2 * tol)

    def test_offset_curve_refused_when_tolerance_unreachable(self):
        with self.assertRaisesRegex(CurveError, "cannot convert the OffsetCurve edge"):
            pb.convert_edge(self._offset_edge(), tolerance=1e-15)

    def test_chain_of_many_shuffled_segments_in_order(self):
        # a 3000-segment open zigzag, shuffled and some segments reversed: the chain is the
        # known order (or its reverse), each segment flipped exactly where it was reversed
        rng = np.random.default_rng(7)
        n = 3000
        P = np.c_[np.arange(n + 1, dtype=float), (np.arange(n + 1) % 2) * 0.5, np.zeros(n + 1)]
        segs = [Part.makeLine(V(*P[k]), V(*P[k + 1])) for k in range(n)]
        perm = rng.permutation(n)
        flip = rng.random(n) < 0.5
        given = [segs[k].reversed() if f else segs[k] for k, f in zip(perm, flip)]
        order = pb.chain_edges(given)
        where = {id(e): k for k, e in enumerate(given)}
        idx = [int(perm[where[id(e)]]) for e, _f in order]
        self.assertIn(idx, (list(range(n)), list(range(n))[::-1]))
        forward = idx[0] == 0
        for e, f in order:
            self.assertEqual(f, bool(flip[where[id(e)]]) == forward)
        # a branch (a third edge at a vertex) is refused
        with self.assertRaisesRegex(CurveError, "do not form one chain"):
            pb.chain_edges(segs[:3] + [Part.makeLine(V(*P[1]), V(1.0, -3.0, 0.0))])

    def test_wire_joined_exactly_in_any_order_and_direction(self):
        l1 = Part.makeLine(V(0, 0, 0), V(2, 0, 0))
        arc = Part.Edge(Part.ArcOfCircle(V(2, 0, 0), V(3, 1, 0), V(2, 2, 0)))
        l2 = Part.makeLine(V(2, 2, 0), V(0, 2, 0))
        wire = Part.Wire([l1, arc, l2])
        conv = pb.convert_edges([l2, l1.reversed(), arc])
        self.assertTrue(conv.exact)
        c = conv.curve
        self.assertEqual(c.degree, 2)
        self.assertLess(dist_to_shape(wire, c.sample(300)).max(), 1e-9)
        ends = np.array([c(c.domain[0]), c(c.domain[1])])
        self.assertEqual(sorted(map(tuple, np.round(ends, 12))), [(0.0, 0.0), (0.0, 2.0)])
        # the chain's corners are on the curve, in order, at knots of multiplicity p (C0 glue)
        knots, mults = c.unique_knots()
        glue = knots[1:-1][mults[1:-1] == c.degree]
        G = c(glue)
        at = [int(np.argmin(np.linalg.norm(G - q, axis=1))) for q in ([2.0, 0.0], [2.0, 2.0])]
        for i, q in zip(at, ([2.0, 0.0], [2.0, 2.0])):
            np.testing.assert_allclose(G[i], q, atol=1e-12)
        starts_at_origin = bool(np.allclose(c(c.domain[0]), [0.0, 0.0]))
        self.assertEqual(at[0] < at[1], starts_at_origin)

    def test_gap_refused(self):
        with self.assertRaisesRegex(CurveError, "do not form one chain"):
            pb.convert_edges([Part.makeLine(V(0, 0, 0), V(1, 0, 0)), Part.makeLine(V(1.1, 0, 0), V(2, 0, 0))])

    def test_periodic_curve_opened_exactly(self):
        bs = Part.BSplineCurve()
        bs.interpolate([V(0, 0, 0), V(2, 1, 0), V(1, 3, 0), V(-1, 2, 0)], PeriodicFlag=True)
        e = bs.toShape()
        c = pb.convert_edge(e).curve
        self.assertLess(dist_to_shape(e, c.sample(200)).max(), 1e-10)
        np.testing.assert_allclose(c(c.domain[0]), c(c.domain[1]), atol=1e-12)

    def test_plane_required_when_asked(self):
        c = noisy_curve(3, dim=3)
        with self.assertRaisesRegex(CurveError, "not in the XY plane"):
            pb.from_geometry(pb.to_geometry(c), dim=2)


# ----------------------------------------------------------------- sources
class TestSources(DocumentCase):
    def test_face_and_solid_refused(self):
        box = self.doc.addObject("Part::Box", "Box")
        self.doc.recompute()
        with self.assertRaisesRegex(CurveError, "face; select one or more edges"):
            sources.resolve_curve([(box, ("Face1",))])
        with self.assertRaisesRegex(CurveError, "with faces; pick its edges"):
            sources.resolve_curve([(box, ())])
        with self.assertRaisesRegex(CurveError, "no source edges given"):
            sources.resolve_curve([])

    def test_vertex_refused_for_curves(self):
        obj = self.add_curve(noisy_curve(3))
        with self.assertRaisesRegex(CurveError, "is a vertex; Smooth takes edges"):
            sources.resolve_curve([(obj, ("Vertex1",))], what="Smooth")

    def test_sketch_bspline_in_global_coordinates(self):
        import Sketcher  # noqa: F401

        sk = self.doc.addObject("Sketcher::SketchObject", "Sketch")
        sk.Placement = App.Placement(V(0, 0, 5), App.Rotation(V(1, 0, 0), 30))
        geo = pb.to_geometry(noisy_curve(3))
        sk.addGeometry(geo, False)
        self.doc.recompute()
        c = sources.resolve_curve([(sk, ("Edge1",))]).curve
        self.assertEqual(c.dim, 3)
        u = np.linspace(*c.domain, 41)
        want = np.array([[q.x, q.y, q.z] for q in (sk.Placement.multVec(geo.value(float(x))) for x in u)])
        np.testing.assert_allclose(c(u), want, atol=1e-9)

    def test_draft_bspline_open_and_closed(self):
        import Draft

        pts = [V(0, 0, 0), V(1, 2, 0), V(3, 1, 0), V(4, 3, 0), V(6, 2, 0)]
        open_ = Draft.make_bspline(pts)
        closed = Draft.make_bspline(pts[:4], closed=True)
        self.doc.recompute()
        def off_curve(curve, points):  # exact projection by OCC onto the converted curve
            bs = pb.to_geometry(curve)
            return max((bs.value(bs.parameter(p)) - p).Length for p in points)

        c = sources.resolve_curve([(open_, ())]).curve
        self.assertLess(off_curve(c, pts), 1e-9)  # the Draft BSpline interpolates its points
        self.assertTrue(closed.Shape.Faces)  # closed Draft BSpline: a face, its outline is used
        cc = sources.resolve_curve([(closed, ())]).curve
        np.testing.assert_allclose(cc(cc.domain[0]), cc(cc.domain[1]), atol=1e-9)
        self.assertLess(off_curve(cc, pts[:4]), 1e-9)

    def test_vertices_keep_their_order_across_objects(self):
        a = self.doc.addObject("Part::Feature", "A")
        a.Shape = Part.makePolygon([V(0, 0, 0), V(1, 0, 0), V(2, 0, 0)])
        b = self.doc.addObject("Part::Feature", "B")
        b.Shape = Part.makePolygon([V(5, 1, 0), V(6, 1, 0)])
        links = [(a, ("Vertex3",)), (b, ("Vertex2",)), (a, ("Vertex1",)), (b, ("Vertex1",))]
        P = sources.resolve_points(links).points
        np.testing.assert_array_equal(P, [[2, 0, 0], [6, 1, 0], [0, 0, 0], [5, 1, 0]])

    def test_polyline_gives_its_vertices_in_order(self):
        pts = [V(0, 0, 0), V(1, 1, 0), V(2, 0, 0), V(3, 1, 0)]
        poly = self.doc.addObject("Part::Feature", "Poly")
        poly.Shape = Part.makePolygon(pts)
        r = sources.resolve_points([(poly, ("Edge3", "Edge1", "Edge2"))])
        P = r.points
        if P[0, 0] != 0:  # the chain may run either way
            P = P[::-1]
        np.testing.assert_array_equal(P, [[p.x, p.y, p.z] for p in pts])
        self.assertIn("polyline", r.how)


# ------------------------------------------------------------------ Smooth
class TestSmoothFeature(DocumentCase):
    def test_result_is_core_smoothing_of_the_source(self):
        src_curve = noisy_curve(6)
        src = self.add_curve(src_curve)
        obj = smooth_mod.make_smooth((src, "Edge1"), 3.5, "C1")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        want = smooth(src_curve, 3.5, "C1").curve
        got = edge_curve(obj)
        np.testing.assert_array_equal(got.poles, want.poles)
        np.testing.assert_array_equal(got.knots, want.knots)
        self.assertEqual((obj.FinestLevel, obj.PoleCount, obj.SourcePoles), (6, 2**4 + 3, 2**6 + 3))
        self.assertEqual(obj.SketchwbVersion, __version__)

    def test_finest_level_gives_the_source_back(self):
        src_curve = noisy_curve(5)
        obj = smooth_mod.make_smooth(self.add_curve(src_curve), 5, "none")
        self.doc.recompute()
        np.testing.assert_allclose(edge_curve(obj).poles, src_curve.poles, atol=1e-12)
        self.assertLess(float(obj.Deviation), 1e-9)

    def test_end_conditions_hold(self):
        src_curve = noisy_curve(6, seed=5)
        src = self.add_curve(src_curve)
        e = src.Shape.Edge1
        a, b = e.FirstParameter, e.LastParameter
        for cont in ("C0", "C1"):
            obj = smooth_mod.make_smooth(src, 2.3, cont)
            self.doc.recompute()
            r = obj.Shape.Edge1
            for su, ru in ((a, r.FirstParameter), (b, r.LastParameter)):
                self.assertLess((r.valueAt(ru) - e.valueAt(su)).Length, 1e-10)
                if cont == "C1":  # same parameter range: first derivatives equal
                    self.assertLess((r.Curve.getD1(ru)[1] - e.Curve.getD1(su)[1]).Length, 1e-8)
        none = smooth_mod.make_smooth(src, 2.3, "none")
        self.doc.recompute()
        self.assertGreater((none.Shape.Edge1.valueAt(a) - e.valueAt(a)).Length, 1e-6)

    def test_settings_and_source_changes_recompute(self):
        src = self.add_curve(noisy_curve(6))
        obj = smooth_mod.make_smooth(src, 4.0, "C0")
        self.doc.recompute()
        self.assertEqual(obj.PoleCount, 2**4 + 3)
        obj.Level = 2.5
        self.doc.recompute()
        self.assertEqual(obj.PoleCount, 2**3 + 3)
        obj.Continuity = "C1"
        self.doc.recompute()
        np.testing.assert_array_equal(edge_curve(obj).poles, smooth(noisy_curve(6), 2.5, "C1").curve.poles)
        new_src = noisy_curve(6, seed=9)
        src.Shape = pb.to_edge(new_src)
        self.doc.recompute()
        np.testing.assert_array_equal(edge_curve(obj).poles, smooth(new_src, 2.5, "C1").curve.poles)

    def test_source_is_not_changed(self):
        c = noisy_curve(6)
        src = self.add_curve(c)
        before = (list(src.Shape.Edge1.Curve.getPoles()), src.Placement, src.Shape.Edge1.Curve.getKnots())
        smooth_mod.make_smooth(src, 3.0, "C1")
        self.doc.recompute()
        after = (list(src.Shape.Edge1.Curve.getPoles()), src.Placement, src.Shape.Edge1.Curve.getKnots())
        self.assertEqual(before, after)
        np.testing.assert_array_equal(edge_curve(src).poles, c.poles)

    def test_non_uniform_and_joined_sources(self):
        wire = self.doc.addObject("Part::Feature", "Wire")
        wire.Shape = Part.Wire([
            Part.makeLine(V(0, 0, 0), V(4, 0, 0)),
            Part.Edge(Part.ArcOfCircle(V(4, 0, 0), V(5, 1, 0), V(4, 2, 0))),
        ])
        obj = smooth_mod.make_smooth(wire, 2.0, "C0")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        # the joined line and arc: 7 poles, so level 2 (2**2 + 3 = 7 poles) is the finest without more
        self.assertEqual((obj.SourcePoles, obj.FinestLevel, obj.PoleCount), (7, 2, 7))
        self.assertGreater(float(obj.RefitDeviation), 0.0)
        r = obj.Shape.Edge1
        ends = sorted([tuple(np.round([p.x, p.y], 9)) for p in (r.valueAt(r.FirstParameter), r.valueAt(r.LastParameter))])
        self.assertEqual(ends, [(0.0, 0.0), (4.0, 2.0)])

    def test_level_above_finest_fails_recompute_clearly(self):
        obj = smooth_mod.make_smooth(self.add_curve(noisy_curve(4)), 7.5, "C0")
        self.doc.recompute()
        self.assertFalse(obj.isValid())
        self.assertIn("level must be a finite number in [0, 4]", obj.getStatusString())

    def test_bad_arguments_add_nothing(self):
        src = self.add_curve(noisy_curve(4))
        n = len(self.doc.Objects)
        with self.assertRaisesRegex(CurveError, "continuity must be one of"):
            smooth_mod.make_smooth(src, 2.0, "G3")
        with self.assertRaisesRegex(CurveError, "level must be a finite number >= 0"):
            smooth_mod.make_smooth(src, float("nan"))
        box = self.doc.addObject("Part::Box", "Box")
        self.doc.recompute()
        with self.assertRaisesRegex(CurveError, "face"):
            smooth_mod.make_smooth((box, "Face2"), 2.0)
        self.assertEqual(len(self.doc.Objects), n + 1)

    def _save_reopen_recompute(self, exact: bool) -> None:
        src = self.add_curve(noisy_curve(6))
        smooth_mod.make_smooth((src, "Edge1"), 3.25, "C1", name="Smooth")
        self.doc.recompute()
        before = edge_curve(self.doc.getObject("Smooth"))
        doc = self.reopen()
        obj = doc.getObject("Smooth")
        self.assertIsInstance(obj.Proxy, smooth_mod.SmoothFeature)
        self.assertEqual(type(obj.Proxy).__module__ + "." + type(obj.Proxy).__name__,
                         "freecad_sketchwb.features.smooth.SmoothFeature")
        self.assertEqual((obj.Level, obj.Continuity, obj.SketchwbVersion), (3.25, "C1", __version__))
        self.assertEqual((obj.Source[0][0].Name, tuple(obj.Source[0][1])), ("Stroke", ("Edge1",)))
        assert_same_curve(self, edge_curve(obj), before, exact)
        obj.touch()
        doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        after = edge_curve(obj)
        assert_same_curve(self, after, before, exact)
        obj.touch()
        doc.recompute()
        assert_same_curve(self, edge_curve(obj), after, exact=True)  # recompute is deterministic

    def test_saved_document_reopens_and_recomputes_to_the_same_geometry(self):
        self._save_reopen_recompute(exact=False)  # FreeCAD's default ASCII BREP

    def test_saved_binary_brep_document_recomputes_bit_for_bit(self):
        with BinaryBrep():
            self._save_reopen_recompute(exact=True)

    def test_one_transaction_undone_in_one_step(self):
        self.doc.UndoMode = 1
        src = self.add_curve(noisy_curve(4))
        self.doc.openTransaction("Smooth")
        smooth_mod.make_smooth(src, 2.0, "C0")
        self.doc.recompute()
        self.doc.commitTransaction()
        self.assertEqual(len(self.doc.Objects), 2)
        self.doc.undo()
        self.assertEqual([o.Name for o in self.doc.Objects], ["Stroke"])


class TestSmoothSession(unittest.TestCase):
    def test_preview_points_are_the_created_curve(self):
        c = noisy_curve(7, seed=2)
        s = smooth_mod.SmoothSession(curve=c)
        a, b = c.domain
        for L in (0.0, 1.5, 3.75, 6.2, 7.0):
            for cont in ("none", "C0", "C1"):
                want = smooth(c, L, cont).curve(a + s.u * (b - a))
                got = s.points(L, cont)
                np.testing.assert_allclose(got[:, :2], want, atol=1e-11)
                np.testing.assert_array_equal(got[:, 2], 0.0)

    def test_refit_source_uses_the_same_levels_as_the_feature(self):
        rng = np.random.default_rng(0)
        br = np.r_[0.0, np.sort(rng.uniform(0, 1, 20)), 1.0]
        c = BSplineCurve(3, np.r_[[0.0] * 3, br, [1.0] * 3], rng.normal(size=(24, 2)))
        s = smooth_mod.SmoothSession(curve=c)
        r = smooth(c, 2.5, "C1")
        self.assertEqual(s.finest, r.finest_level)
        np.testing.assert_array_equal(s.curve(2.5, "C1").poles, r.curve.poles)


# --------------------------------------------------------------------- Fit
class TestFitFeature(DocumentCase):
    def test_points_on_a_line_are_fitted_exactly(self):
        s = np.sort(np.r_[0.0, np.random.default_rng(1).uniform(0, 1, 40), 1.0])
        P = np.c_[1 + 3 * s, 2 - s, 0 * s]
        obj = fit_mod.make_fit(P)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertLess(float(obj.MaxResidual), 1e-12)
        c = edge_curve(obj)
        u = np.linspace(0, 1, 11)
        np.testing.assert_allclose(c(u), np.c_[1 + 3 * u, 2 - u], atol=1e-12)

    def test_result_is_core_fit(self):
        rng = np.random.default_rng(7)
        t = np.linspace(0, 1, 300)
        P = np.c_[10 * t, np.sin(6 * t)] + 0.01 * rng.standard_normal((300, 2))
        obj = fit_mod.make_fit(P, level=4)
        self.doc.recompute()
        np.testing.assert_array_equal(edge_curve(obj).poles, fit_stroke(P, 4).curve.poles)
        self.assertEqual((obj.PoleCount, obj.FitLevel, obj.PointCount), (19, 4.0, 300))

    def test_polyline_source_is_parametric(self):
        rng = np.random.default_rng(2)
        P = np.c_[np.linspace(0, 10, 40), rng.normal(size=40) * 0.1, np.zeros(40)]
        poly = self.doc.addObject("Part::Feature", "Poly")
        poly.Shape = Part.makePolygon([V(*p) for p in P])
        obj = fit_mod.make_fit(poly, level=2)
        self.doc.recompute()
        np.testing.assert_array_equal(edge_curve(obj).poles, fit_stroke(P[:, :2], 2).curve.poles)
        P2 = P.copy()
        P2[:, 1] *= -3
        poly.Shape = Part.makePolygon([V(*p) for p in P2])
        self.doc.recompute()
        np.testing.assert_array_equal(edge_curve(obj).poles, fit_stroke(P2[:, :2], 2).curve.poles)

    def test_tremor_filter_gives_a_fractional_level(self):
        t = np.linspace(0, 1, 200)
        P = np.c_[t, np.sin(5 * t) + 0.01 * np.random.default_rng(3).standard_normal(200)]
        obj = fit_mod.make_fit(P, level=5, tremor_filter=True, strength=0.5)
        self.doc.recompute()
        self.assertEqual(obj.FitLevel, 4.5)
        self.assertEqual(obj.PoleCount, 2**5 + 3)

    def test_too_few_points_refused_before_creation(self):
        with self.assertRaisesRegex(CurveError, "at least 4 distinct points"):
            fit_mod.make_fit([[0, 0], [1, 1], [2, 0]])
        self.assertEqual(len(self.doc.Objects), 0)

    def _save_reopen_recompute(self, exact: bool) -> None:
        poly = self.doc.addObject("Part::Feature", "Poly")
        poly.Shape = Part.makePolygon([V(x, math.sin(x), 0) for x in np.linspace(0, 6, 50)])
        fit_mod.make_fit(poly, tremor_filter=True, name="Fit")
        self.doc.recompute()
        before = edge_curve(self.doc.getObject("Fit"))
        doc = self.reopen()
        obj = doc.getObject("Fit")
        self.assertEqual(type(obj.Proxy).__module__ + "." + type(obj.Proxy).__name__,
                         "freecad_sketchwb.features.fit.FitFeature")
        self.assertTrue(obj.TremorFilter)
        assert_same_curve(self, edge_curve(obj), before, exact)
        obj.touch()
        doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        assert_same_curve(self, edge_curve(obj), before, exact)

    def test_saved_document_reopens_and_recomputes_to_the_same_geometry(self):
        self._save_reopen_recompute(exact=False)

    def test_saved_binary_brep_document_recomputes_bit_for_bit(self):
        with BinaryBrep():
            self._save_reopen_recompute(exact=True)


# -------------------------------------------------------------------- Info
class TestInfo(DocumentCase):
    def test_edge_report_lists_the_part_data(self):
        bs = Part.BSplineCurve()
        bs.buildFromPolesMultsKnots([V(0, 0, 0), V(1, 3, 0), V(2, -1, 0), V(4, 2, 0), V(5, 0, 0)],
                                    [4, 1, 4], [0.0, 0.25, 1.0], False, 3)
        obj = self.doc.addObject("Part::Feature", "Curve")
        obj.Shape = bs.toShape()
        text = info_mod.describe((obj, "Edge1"))
        self.assertIn("degree 3, 5 poles, 3 distinct knots", text)
        for k, m in zip(bs.getKnots(), bs.getMultiplicities()):
            self.assertIn(f"{k:.6g} ({m})", text)
        for i, p in enumerate(bs.getPoles()):
            self.assertIn(f"{i:5d}: ({p.x:.6g}, {p.y:.6g})", text)
        self.assertIn("converted exactly", text)

    def test_smooth_report_gives_the_deviation(self):
        src = self.add_curve(noisy_curve(5))
        obj = smooth_mod.make_smooth(src, 2.0, "C1")
        self.doc.recompute()
        text = info_mod.describe(obj)
        self.assertIn(f"{float(obj.Deviation):.6g} mm (Hausdorff)", text)
        self.assertIn("degree 3, 7 poles", text)
        self.assertIn("continuity C1", text)

    def test_face_refused(self):
        box = self.doc.addObject("Part::Box", "Box")
        self.doc.recompute()
        with self.assertRaisesRegex(CurveError, "face"):
            info_mod.describe((box, "Face1"))


# ------------------------------------------------------------------- addon
class TestAddon(unittest.TestCase):
    """Checks that make sense when FreeCAD loaded sketchwb as an addon
    (``freecadcmd -t freecad_sketchwb.fctests.TestAddon`` with the addon in a
    Mod folder)."""

    def test_registered_for_freecadcmd_t(self):
        self.assertIn("freecad_sketchwb.fctests", App.__unit_test__)

    def test_addon_folder_is_the_repository(self):
        dirs = [os.path.realpath(d) for d in getattr(App, "__ModDirs__", [])]
        self.assertIn(os.path.realpath(ADDON_ROOT), dirs)

    def test_package_metadata(self):
        meta = App.Metadata(os.path.join(ADDON_ROOT, "package.xml"))
        self.assertEqual(meta.Name, "sketchwb")
        self.assertEqual(meta.Version, __version__)
        self.assertTrue(meta.supportsCurrentFreeCAD())
        wb = meta.Content["workbench"][0]
        self.assertEqual(wb.Classname, "SketchwbWorkbench")
        self.assertTrue(os.path.isfile(os.path.join(ADDON_ROOT, wb.Subdirectory, wb.Icon)))

    def test_start_up_imported_no_numerics(self):
        for name in ("sketchwb_core", "sketchwb_core.smoothing", "freecad_sketchwb.fcbridge.curves", "scipy"):
            self.assertNotIn(name, STARTUP_MODULES)
