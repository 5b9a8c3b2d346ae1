"""FreeCAD-side tests of the Segment, Smooth segment and Remove knots objects, Info on
their results, the knot-removal cache, and the GUI package's module list.

Registered in :mod:`freecad_sketchwb.fctests` (``freecadcmd -t
freecad_sketchwb.fctests`` runs them); pytest collects them through
``tests/freecad/test_registered.py``.

Oracles are OpenCASCADE's, not the core's: ``Part`` evaluation
(``valueAt``, ``tangentAt``) of the source and result edges, ``distToShape``
for distances, and geometry known by construction (the corners of a drawn
polyline, a rigid motion that must not change the segmentation).
"""

from __future__ import annotations

import ast
import os
import re
import unittest

import numpy as np

import FreeCAD as App
import Part

from sketchwb_core.bspline import BSplineCurve, CurveError, uniform_knots

from freecad_sketchwb.fcbridge import curves as pb
from freecad_sketchwb.fctests.common import (
    BinaryBrep,
    DocumentCase,
    assert_same_curves,
    dist_to_shape,
    shape_curves,
    vec,
    zigzag,
)
from freecad_sketchwb.features import base as base_mod
from freecad_sketchwb.features import info as info_mod
from freecad_sketchwb.features import remove_knots as rk_mod
from freecad_sketchwb.features import segment as seg_mod
from freecad_sketchwb.features import smooth_segment as ss_mod

V = App.Vector
#: Corners of the drawn zig-zag (by construction).
CORNERS = np.array([[20.0, 0.0], [20.0, 20.0]])


def edge_ranges(shape) -> list:
    return [(e.FirstParameter, e.LastParameter) for e in shape.Edges]


def state(doc) -> tuple:
    return ([o.Name for o in doc.Objects], doc.UndoCount)


# ------------------------------------------------------------------ Segment
class TestSegmentFeature(DocumentCase):
    def make(self, **kw):
        src = self.add_curve(zigzag())
        obj = seg_mod.make_segment((src, "Edge1"), **kw)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        return src, obj

    def test_corners_proposed_and_segments_reproduce_the_source(self):
        src, obj = self.make()
        u = np.array(obj.AcceptedParameters)
        self.assertEqual(u.size, 2)
        self.assertTrue(obj.FollowProposal)
        S = src.Shape.Edge1
        pts = np.array([vec(S.valueAt(float(x)))[:2] for x in u])
        self.assertLess(float(np.abs(pts - CORNERS).max()), 1.0, pts)  # near the drawn corners
        edges = obj.Shape.Edges
        self.assertEqual(len(edges), 3)
        self.assertEqual(obj.SegmentCount, 3)
        cuts = [S.FirstParameter, *u, S.LastParameter]
        for i, e in enumerate(edges):  # edge i is the source on [u_i, u_i+1], by OCC's evaluation
            self.assertAlmostEqual(e.FirstParameter, cuts[i], places=14)
            self.assertAlmostEqual(e.LastParameter, cuts[i + 1], places=14)
            for t in np.linspace(cuts[i], cuts[i + 1], 37):
                d = np.linalg.norm(vec(e.valueAt(float(t))) - vec(S.valueAt(float(t))))
                self.assertLess(d, 1e-10)
        for i, x in enumerate(u):  # the cuts are the source's points; the pieces meet there
            p = vec(S.valueAt(float(x)))
            self.assertLess(np.linalg.norm(vec(edges[i].valueAt(edges[i].LastParameter)) - p), 1e-12)
            self.assertLess(np.linalg.norm(vec(edges[i + 1].valueAt(edges[i + 1].FirstParameter)) - p), 1e-12)
            self.assertLess(np.linalg.norm(vec(obj.SplitPoints[i]) - p), 1e-12)
        self.assertAlmostEqual(obj.Shape.Length, S.Length, delta=1e-9 * S.Length)

    def test_rigid_motion_does_not_change_the_points(self):
        c = zigzag()
        R = App.Rotation(V(1, 2, 3), 37.0)
        P3 = [R.multVec(V(x, y, 0.0)) + V(5, -3, 2) for x, y in c.poles]
        tilted = BSplineCurve(3, c.knots, np.array([[p.x, p.y, p.z] for p in P3]))
        a = seg_mod.make_segment(self.add_curve(c, "Flat"))
        b = seg_mod.make_segment(self.add_curve(tilted, "Tilted"))
        self.doc.recompute()
        self.assertTrue(b.isValid(), b.getStatusString())
        np.testing.assert_allclose(b.AcceptedParameters, a.AcceptedParameters, atol=1e-12)
        self.assertEqual(b.SegmentCount, 3)

    def test_edits_survive_a_changed_source(self):
        src = self.add_curve(zigzag())
        probe = seg_mod.segment_curve(zigzag())
        keep = [float(probe.params[1])]
        obj = seg_mod.make_segment((src, "Edge1"), accepted=keep)
        self.doc.recompute()
        self.assertEqual((obj.SegmentCount, obj.FollowProposal), (2, False))
        self.assertEqual(len(obj.ProposedParameters), 2)
        new = zigzag(seed=9)  # the source redrawn: same knots, other noise
        src.Shape = pb.to_edge(new)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertEqual(list(obj.AcceptedParameters), keep)
        e1, e2 = obj.Shape.Edges
        p = vec(src.Shape.Edge1.valueAt(keep[0]))
        self.assertLess(np.linalg.norm(vec(e1.valueAt(e1.LastParameter)) - p), 1e-12)
        self.assertLess(np.linalg.norm(vec(e2.valueAt(e2.FirstParameter)) - p), 1e-12)

    def test_follow_proposal_and_threshold(self):
        _, obj = self.make()
        obj.CornerAngle = 171.0  # degrees: no corner of the zig-zag turns that much
        self.doc.recompute()
        self.assertEqual((list(obj.AcceptedParameters), obj.SegmentCount, len(obj.Shape.Edges)), ([], 1, 1))
        obj.Method = "thesis"
        obj.Threshold = -1.0
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertEqual(obj.SegmentCount, len(obj.AcceptedParameters) + 1)

    def test_accepted_outside_the_new_range_fails_clearly(self):
        src, obj = self.make(accepted=[0.5])
        src.Shape = pb.to_edge(BSplineCurve(3, uniform_knots(4, 3, 0.0, 0.4), zigzag(2).poles))
        self.doc.recompute()
        self.assertFalse(obj.isValid())
        self.assertIn("not inside the source curve's range", obj.getStatusString())

    def test_bad_input_adds_nothing(self):
        src = self.add_curve(zigzag())
        box = self.doc.addObject("Part::Box", "Box")
        self.doc.recompute()
        before = state(self.doc)
        with self.assertRaisesRegex(CurveError, "face"):
            seg_mod.make_segment((box, "Face1"))
        with self.assertRaisesRegex(CurveError, "unknown segmentation method"):
            seg_mod.make_segment(src, method="magic")
        with self.assertRaisesRegex(CurveError, "threshold must be a finite number >= 0"):
            seg_mod.make_segment(src, threshold=-0.5)
        with self.assertRaisesRegex(CurveError, "not inside the source curve's range"):
            seg_mod.make_segment(src, accepted=[1.5])
        helix = Part.makeHelix(2.0, 6.0, 3.0).Edges[0].toNurbs().Edges[0]
        hx = self.doc.addObject("Part::Feature", "Helix")
        hx.Shape = helix
        before = state(self.doc)
        with self.assertRaisesRegex(CurveError, "plane"):
            seg_mod.make_segment(hx)
        self.assertEqual(state(self.doc), before)

    def _save_reopen(self, exact: bool) -> None:
        _, obj = self.make(accepted=None)
        before = shape_curves(obj)
        doc = self.reopen()
        obj = doc.getObject("Segment")
        self.assertEqual(type(obj.Proxy).__module__ + "." + type(obj.Proxy).__name__,
                         "freecad_sketchwb.features.segment.SegmentFeature")
        assert_same_curves(self, shape_curves(obj), before, exact)
        obj.touch()
        doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        assert_same_curves(self, shape_curves(obj), before, exact)

    def test_saved_document_recomputes_to_the_same_geometry(self):
        self._save_reopen(exact=False)

    def test_saved_binary_brep_recomputes_bit_for_bit(self):
        with BinaryBrep():
            self._save_reopen(exact=True)


# ----------------------------------------------------------- Smooth segment
class TestSmoothSegmentFeature(DocumentCase):
    def segmented(self):
        src = self.add_curve(zigzag())
        seg = seg_mod.make_segment((src, "Edge1"))
        self.doc.recompute()
        return src, seg

    def check_joins(self, obj, continuity: str) -> None:
        E = obj.Shape.Edges
        for a, b in zip(E[:-1], E[1:]):
            pa, pb_ = vec(a.valueAt(a.LastParameter)), vec(b.valueAt(b.FirstParameter))
            self.assertLess(np.linalg.norm(pa - pb_), 1e-12, "the segments stay joined")
            if continuity == "C1":
                ta, tb = vec(a.tangentAt(a.LastParameter)), vec(b.tangentAt(b.FirstParameter))
                self.assertLess(np.linalg.norm(ta - tb), 1e-9, f"tangents {ta} and {tb} at a C1 join")
                da = vec(a.derivative1At(a.LastParameter))
                db = vec(b.derivative1At(b.FirstParameter))
                self.assertLess(np.linalg.norm(da - db), 1e-8 * np.linalg.norm(da), "same speed in the chain")

    def test_c1_and_c0_joins_neighbours_untouched(self):
        _, seg = self.segmented()
        for cont in ("C1", "C0"):
            obj = ss_mod.make_smooth_segment((seg, "Edge2"), 2.5, cont, name=f"S{cont}")
            self.doc.recompute()
            self.assertTrue(obj.isValid(), obj.getStatusString())
            self.assertEqual((obj.SegmentIndex, obj.SegmentCount, len(obj.Shape.Edges)), (1, 3, 3))
            self.check_joins(obj, cont)
            S, R = seg.Shape.Edges, obj.Shape.Edges
            for k in (0, 2):  # neighbours: the same curve, by OCC's evaluation
                for t in np.linspace(S[k].FirstParameter, S[k].LastParameter, 21):
                    self.assertLess(np.linalg.norm(vec(R[k].valueAt(float(t))) - vec(S[k].valueAt(float(t)))), 1e-12)
            # the middle one changed, by at most the reported deviation (OCC distances)
            P = np.array([vec(R[1].valueAt(float(t))) for t in np.linspace(R[1].FirstParameter, R[1].LastParameter, 101)])
            d = dist_to_shape(S[1], P)
            self.assertGreater(d.max(), 1e-3)
            self.assertLessEqual(d.max(), float(obj.Deviation) + 1e-9)
            self.assertEqual(obj.PoleCount, 2**3 + 3)

    def test_end_segment_keeps_its_free_end(self):
        _, seg = self.segmented()
        obj = ss_mod.make_smooth_segment((seg, "Edge1"), 1.0, "C1")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.check_joins(obj, "C1")
        a, b = seg.Shape.Edge1, obj.Shape.Edge1
        self.assertLess(np.linalg.norm(vec(a.valueAt(a.FirstParameter)) - vec(b.valueAt(b.FirstParameter))), 1e-12)
        self.assertLess(np.linalg.norm(vec(a.tangentAt(a.FirstParameter)) - vec(b.tangentAt(b.FirstParameter))), 1e-9)

    def test_plain_wire_of_independent_edges(self):
        rng = np.random.default_rng(4)
        pts = [np.c_[np.linspace(0, 10, 9), rng.normal(0, 0.3, 9)],
               np.c_[10 + rng.normal(0, 0.3, 9), np.linspace(0, 10, 9)],
               np.c_[np.linspace(10, 20, 9), 10 + rng.normal(0, 0.3, 9)]]
        pts[1][0], pts[1][-1] = pts[0][-1], [pts[1][-1][0], 10.0]
        pts[2][0] = pts[1][-1]
        edges = []
        for P in pts:
            bs = Part.BSplineCurve()
            bs.interpolate([V(float(x), float(y), 0.0) for x, y in P])
            edges.append(bs.toShape())
        w = self.doc.addObject("Part::Feature", "Wire")
        w.Shape = Part.Wire([edges[1], edges[0], edges[2]])
        self.doc.recompute()
        mid = next(i for i, e in enumerate(w.Shape.Edges) if e.isSame(w.Shape.Edges[i]) and
                   abs(vec(e.valueAt(e.FirstParameter))[0] - 10) < 1 and abs(vec(e.valueAt(e.LastParameter))[0] - 10) < 1)
        obj = ss_mod.make_smooth_segment((w, f"Edge{mid + 1}"), 1.5, "C1")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertEqual((obj.SegmentCount, obj.SegmentIndex), (3, 1))
        self.check_joins(obj, "C1")

    def test_level_above_finest_fails_recompute_clearly(self):
        _, seg = self.segmented()
        obj = ss_mod.make_smooth_segment((seg, "Edge2"), 40.0, "C1")
        self.doc.recompute()
        self.assertFalse(obj.isValid())
        self.assertIn("level must be a finite number in [0,", obj.getStatusString())

    def test_bad_input_adds_nothing(self):
        src, seg = self.segmented()
        box = self.doc.addObject("Part::Box", "Box")
        self.doc.recompute()
        before = state(self.doc)
        with self.assertRaisesRegex(CurveError, "C0 or C1"):
            ss_mod.make_smooth_segment((seg, "Edge2"), 2.0, "none")
        with self.assertRaisesRegex(CurveError, "select one edge"):
            ss_mod.make_smooth_segment((seg, ["Edge1", "Edge2"]), 2.0)
        with self.assertRaisesRegex(CurveError, "not an edge"):
            ss_mod.make_smooth_segment((box, "Face1"), 2.0)
        with self.assertRaisesRegex(CurveError, "does not exist"):
            ss_mod.make_smooth_segment((seg, "Edge9"), 2.0)
        with self.assertRaisesRegex(CurveError, "level must be a finite number >= 0"):
            ss_mod.make_smooth_segment((seg, "Edge2"), -1.0)
        self.assertEqual(state(self.doc), before)

    def test_session_preview_is_the_created_segment(self):
        _, seg = self.segmented()
        for k, cont in ((2, "C1"), (1, "C0"), (3, "C1")):
            session = ss_mod.SmoothSegmentSession((seg, f"Edge{k}"))
            for L in (0.0, 1.5, 2.25, float(session.finest)):
                fast = session.preview(L, cont)
                obj = ss_mod.make_smooth_segment((seg, f"Edge{k}"), L, cont)
                self.doc.recompute()
                made = pb.convert_edge(obj.Shape.Edges[k - 1]).curve
                self.assertEqual(fast.n_poles, made.n_poles)
                np.testing.assert_allclose(fast.poles, made.poles, rtol=0, atol=1e-9)
                self.doc.removeObject(obj.Name)

    def test_saved_document_recomputes_to_the_same_geometry(self):
        _, seg = self.segmented()
        ss_mod.make_smooth_segment((seg, "Edge2"), 2.25, "C1", name="SmoothSegment")
        self.doc.recompute()
        before = shape_curves(self.doc.getObject("SmoothSegment"))
        with BinaryBrep():
            doc = self.reopen()
        obj = doc.getObject("SmoothSegment")
        self.assertIsInstance(obj.Proxy, ss_mod.SmoothSegmentFeature)
        doc.getObject("Segment").touch()
        doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        assert_same_curves(self, shape_curves(obj), before, exact=True)


# ------------------------------------------------------------- Remove knots
class TestRemoveKnotsFeature(DocumentCase):
    def two_sided(self, a, b, n: int = 301) -> float:
        """Two-sided distance between two edges by OCC's distToShape from samples of each."""
        Pa = np.array([vec(p) for p in a.discretize(Number=n)])
        Pb = np.array([vec(p) for p in b.discretize(Number=n)])
        return float(max(dist_to_shape(b, Pa).max(), dist_to_shape(a, Pb).max()))

    def test_tolerance_mode_stays_within_the_tolerance(self):
        src = self.add_curve(zigzag())
        for method in ("standard", "lsq"):
            obj = rk_mod.make_remove_knots((src, "Edge1"), tolerance=0.25, method=method, name=f"RK{method}")
            self.doc.recompute()
            self.assertTrue(obj.isValid(), obj.getStatusString())
            self.assertEqual(obj.PolesBefore, 67)
            self.assertLess(obj.PolesAfter, 40)
            self.assertEqual(obj.Shape.Edge1.Curve.NbPoles, obj.PolesAfter)
            d = self.two_sided(src.Shape.Edge1, obj.Shape.Edge1)
            self.assertLessEqual(d, 0.25 + 1e-9)
            self.assertLessEqual(d, float(obj.MaxDeviation) + 1e-6)  # the reported one is an upper bound
            self.assertLessEqual(float(obj.MaxDeviation), 0.25)

    def test_count_mode_and_c1_ends(self):
        src = self.add_curve(zigzag())
        obj = rk_mod.make_remove_knots(src, count=30, method="lsq", continuity="C1")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertEqual(obj.PolesAfter, 67 - 30)
        a, b = src.Shape.Edge1, obj.Shape.Edge1
        for ua, ub in ((a.FirstParameter, b.FirstParameter), (a.LastParameter, b.LastParameter)):
            self.assertLess(np.linalg.norm(vec(a.valueAt(ua)) - vec(b.valueAt(ub))), 1e-9)
            self.assertLess(np.linalg.norm(vec(a.tangentAt(ua)) - vec(b.tangentAt(ub))), 1e-9)
        obj.Count = 10
        self.doc.recompute()
        self.assertEqual(obj.PolesAfter, 57)
        obj.Mode = "tolerance"
        obj.Tolerance = 0.3
        self.doc.recompute()
        self.assertLessEqual(self.two_sided(a, obj.Shape.Edge1), 0.3 + 1e-9)

    def test_source_change_recomputes(self):
        src = self.add_curve(zigzag())
        obj = rk_mod.make_remove_knots(src, tolerance=0.2, method="standard")
        self.doc.recompute()
        src.Shape = pb.to_edge(zigzag(seed=5, noise=0.02))
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertLessEqual(self.two_sided(src.Shape.Edge1, obj.Shape.Edge1), 0.2 + 1e-9)

    def test_bad_input_adds_nothing(self):
        src = self.add_curve(zigzag(3))
        box = self.doc.addObject("Part::Box", "Box")
        self.doc.recompute()
        before = state(self.doc)
        with self.assertRaisesRegex(CurveError, "exactly one of count"):
            rk_mod.make_remove_knots(src, count=2, tolerance=0.1)
        with self.assertRaisesRegex(CurveError, "exactly one of count"):
            rk_mod.make_remove_knots(src)
        with self.assertRaisesRegex(CurveError, "cannot remove 50"):
            rk_mod.make_remove_knots(src, count=50)
        with self.assertRaisesRegex(CurveError, "method must be one of"):
            rk_mod.make_remove_knots(src, count=1, method="fast")
        with self.assertRaisesRegex(CurveError, "continuity must be one of"):
            rk_mod.make_remove_knots(src, count=1, continuity="C2")
        with self.assertRaisesRegex(CurveError, "tolerance must be a distance > 0"):
            rk_mod.make_remove_knots(src, tolerance=-1.0)
        with self.assertRaisesRegex(CurveError, "face"):
            rk_mod.make_remove_knots((box, "Face1"), count=1)
        self.assertEqual(state(self.doc), before)

    def test_saved_document_recomputes_to_the_same_geometry(self):
        src = self.add_curve(zigzag())
        rk_mod.make_remove_knots((src, "Edge1"), tolerance=0.2, method="lsq", name="RemoveKnots")
        self.doc.recompute()
        before = shape_curves(self.doc.getObject("RemoveKnots"))
        doc = self.reopen()
        obj = doc.getObject("RemoveKnots")
        self.assertEqual(type(obj.Proxy).__module__ + "." + type(obj.Proxy).__name__,
                         "freecad_sketchwb.features.remove_knots.RemoveKnotsFeature")
        self.assertEqual((obj.Mode, float(obj.Tolerance), obj.Method, obj.Continuity), ("tolerance", 0.2, "lsq", "C0"))
        obj.touch()
        doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        assert_same_curves(self, shape_curves(obj), before, exact=False)

    def test_one_transaction_undone_in_one_step(self):
        self.doc.UndoMode = 1
        src = self.add_curve(zigzag(4))
        self.doc.openTransaction("Remove knots")
        rk_mod.make_remove_knots(src, count=3, method="standard")
        self.doc.recompute()
        self.doc.commitTransaction()
        self.doc.undo()
        self.assertEqual([o.Name for o in self.doc.Objects], ["Stroke"])


# ------------------------------------------------------------ user-added split points
class TestSegmentUserPoints(DocumentCase):
    def test_added_point_is_an_exact_join(self):
        src = self.add_curve(zigzag())
        probe = seg_mod.segment_curve(zigzag())
        added = 0.4821357  # on the vertical leg, where no corner is proposed
        acc = sorted([float(x) for x in probe.params] + [added])
        obj = seg_mod.make_segment((src, "Edge1"), accepted=acc)
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertEqual(obj.SegmentCount, 4)
        E, S = obj.Shape.Edges, src.Shape.Edge1
        k = acc.index(added)
        self.assertEqual(E[k].LastParameter, added)  # the cut is at that parameter exactly
        self.assertEqual(E[k + 1].FirstParameter, added)
        p = vec(S.valueAt(added))
        self.assertLess(np.linalg.norm(vec(E[k].valueAt(added)) - p), 1e-12)
        self.assertLess(np.linalg.norm(vec(E[k + 1].valueAt(added)) - p), 1e-12)

    def test_pick_ray_finds_the_nearest_parameter(self):
        """The panel's click: a ray through the view mapped to a parameter; OCC's
        distToShape between the edge and the ray's line gives the same parameter."""
        src = self.add_curve(zigzag())
        S = src.Shape.Edge1
        session = seg_mod.SegmentSession((src, "Edge1"))
        rng = np.random.default_rng(7)
        for u0 in (0.12, 0.4821357, 0.83):
            q = vec(S.valueAt(u0))
            d = rng.normal(size=3)
            d[2] = 3.0 + abs(d[2])  # a view from above, not quite along z
            o = q + np.array([0.01, -0.02, 0.0]) - 40.0 * d  # the ray passes 0.02 mm from the curve
            u, dist = session.nearest_parameter(o, d)
            line = Part.makeLine(V(*o), V(*(o + 80.0 * d)))
            occ_d, _, occ_info = S.distToShape(line)
            occ_u = next(inf[2] for inf in occ_info if inf[0] == "Edge")
            self.assertAlmostEqual(dist, occ_d, delta=1e-9)
            self.assertAlmostEqual(u, occ_u, delta=1e-7)
            self.assertLess(abs(u - u0), 2e-3)


# ---------------------------------------------------------------------- Info
INFO_HEAD = re.compile(r"degree (\d+), (\d+) poles, (\d+) distinct knots, .*parameter range \[(\S+), (\S+)\]")
INFO_KNOT = re.compile(r"^\s+(\S+) \((\d+)\)$")
INFO_POLE = re.compile(r"^\s+(\d+): \(([^)]*)\)")
INFO_EDGE = re.compile(r"^\s+Edge(\d+) of (\d+):$")


def parse_info(text: str) -> dict:
    """Curve blocks of the Info text by edge number (None: a one-edge object):
    degree, pole count, range, knots, multiplicities, poles, the block's lines."""
    out, cur, part, key = {}, None, None, None
    for line in text.splitlines():
        m = INFO_EDGE.match(line)
        if m:
            key = int(m.group(1))
            continue
        m = INFO_HEAD.search(line)
        if m:
            cur = out[key] = {"degree": int(m.group(1)), "n": int(m.group(2)),
                              "range": (float(m.group(4)), float(m.group(5))),
                              "knots": [], "mults": [], "poles": [], "lines": []}
            continue
        if cur is None:
            continue
        cur["lines"].append(line)
        if line.strip().startswith("knots"):
            part = "knots"
        elif line.strip().startswith("poles"):
            part = "poles"
        elif part == "poles" and INFO_POLE.match(line):
            cur["poles"].append([float(x) for x in INFO_POLE.match(line).group(2).split(",")])
        elif part == "knots" and INFO_KNOT.match(line):
            k, m_ = INFO_KNOT.match(line).groups()
            cur["knots"].append(float(k))
            cur["mults"].append(int(m_))
        else:
            part = None
    return out


def numbers_after(text: str, label: str) -> list:
    line = next(ln for ln in text.splitlines() if label in ln)
    return [float(x) for x in re.findall(r"-?\d+\.?\d*(?:e-?\d+)?", line.split(label, 1)[1])]


class TestInfoOnResults(DocumentCase):
    """Info's text against Part's own data of the edge (6 significant digits printed)."""

    def assert_block_is_edge(self, block: dict, edge) -> None:
        bs = edge.Curve
        self.assertEqual((block["degree"], block["n"]), (bs.Degree, bs.NbPoles))
        np.testing.assert_allclose(block["range"], (edge.FirstParameter, edge.LastParameter), rtol=1e-5, atol=1e-9)
        np.testing.assert_allclose(block["knots"], bs.getKnots(), rtol=1e-5, atol=1e-9)
        self.assertEqual(block["mults"], list(bs.getMultiplicities()))
        want = np.array([vec(p) for p in bs.getPoles()])
        got = np.array(block["poles"])
        self.assertEqual(got.shape[0], want.shape[0])
        if got.shape[1] == 2:
            self.assertTrue(np.all(want[:, 2] == 0.0))
            want = want[:, :2]
        np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-5)

    def segmented(self, extra=(0.4821357,)):
        src = self.add_curve(zigzag())
        acc = sorted([float(x) for x in seg_mod.segment_curve(zigzag()).params] + list(extra))
        seg = seg_mod.make_segment((src, "Edge1"), accepted=acc)
        self.doc.recompute()
        return src, seg, acc

    def test_segment_sub_edge(self):
        src, seg, acc = self.segmented()
        text = info_mod.describe((seg, "Edge2"), max_rows=1000)
        self.assertNotIn("recompute it", text)
        blocks = parse_info(text)
        self.assertEqual(list(blocks), [2])
        self.assert_block_is_edge(blocks[2], seg.Shape.Edges[1])
        np.testing.assert_allclose(blocks[2]["range"], acc[0:2], rtol=1e-5)
        np.testing.assert_allclose(numbers_after(text, "split parameters (source curve):")[:len(acc)], acc, rtol=1e-5)
        self.assertIn("deviation from the source: 0 (this edge is the source curve", text)
        self.assertIn("method multiscale", text)

    def test_segment_whole_object_lists_every_edge(self):
        _, seg, acc = self.segmented()
        blocks = parse_info(info_mod.describe(seg, max_rows=1000))
        self.assertEqual(sorted(blocks), [1, 2, 3, 4])
        for k, e in enumerate(seg.Shape.Edges, start=1):
            self.assert_block_is_edge(blocks[k], e)

    def test_any_wire_sub_edge(self):
        _, seg, _ = self.segmented()
        wire = self.doc.addObject("Part::Feature", "Wire")
        wire.Shape = seg.Shape.copy()
        self.doc.recompute()
        blocks = parse_info(info_mod.describe((wire, "Edge3"), max_rows=1000))
        self.assert_block_is_edge(blocks[None], wire.Shape.Edges[2])

    def test_smooth_segment_edges(self):
        _, seg, _ = self.segmented(extra=())
        obj = ss_mod.make_smooth_segment((seg, "Edge2"), 2.25, "C1")
        self.doc.recompute()
        text = info_mod.describe((obj, "Edge2"), max_rows=1000)
        blocks = parse_info(text)
        R, S = obj.Shape.Edges[1], seg.Shape.Edges[1]
        self.assert_block_is_edge(blocks[2], R)
        dev = numbers_after(text, "the smoothed segment: deviation")[0]
        # independent: OCC evaluation of the two edges at equal parameters (same range)
        self.assertAlmostEqual(R.FirstParameter, S.FirstParameter, places=12)
        t = np.linspace(R.FirstParameter, R.LastParameter, 4001)
        occ = max(np.linalg.norm(vec(R.valueAt(float(x))) - vec(S.valueAt(float(x)))) for x in t)
        self.assertAlmostEqual(dev, occ, delta=2e-3 * occ)
        self.assertIn("level 2.25 of finest", text)
        self.assertIn("joins C1", text)
        text1 = info_mod.describe((obj, "Edge1"), max_rows=1000)
        self.assertIn("unchanged: deviation 0", text1)
        self.assert_block_is_edge(parse_info(text1)[1], seg.Shape.Edges[0])  # the neighbour is the source's edge

    def test_remove_knots_properties(self):
        src = self.add_curve(zigzag())
        obj = rk_mod.make_remove_knots((src, "Edge1"), tolerance=0.25, method="lsq")
        self.doc.recompute()
        text = info_mod.describe(obj, max_rows=1000)
        self.assert_block_is_edge(parse_info(text)[None], obj.Shape.Edge1)
        dev = numbers_after(text, "deviation from the source:")[0]
        a, b = src.Shape.Edge1, obj.Shape.Edge1
        Pa = np.array([vec(p) for p in a.discretize(Number=400)])
        Pb = np.array([vec(p) for p in b.discretize(Number=400)])
        occ = max(dist_to_shape(b, Pa).max(), dist_to_shape(a, Pb).max())
        self.assertGreaterEqual(dev, occ - 1e-6)  # a certified upper bound, printed to 6 digits
        self.assertLessEqual(dev, 0.25)
        self.assertIn(f"method lsq (step used: {obj.UsedMethod})", text)
        self.assertIn("removal by tolerance 0.25 mm", text)
        self.assertIn(f"poles 67 -> {b.Curve.NbPoles}", text)

    def test_bad_sub_edge(self):
        _, seg, _ = self.segmented()
        with self.assertRaisesRegex(CurveError, "not one of its 4 edges"):
            info_mod.describe((seg, "Edge9"))


# -------------------------------------------------------- knot-removal cache
class TestRemovalCache(DocumentCase):
    def test_same_inputs_reuse_other_inputs_compute(self):
        rk_mod.clear_cache()
        c = zigzag()
        runs = rk_mod.CACHE_STATS["runs"]
        a = rk_mod.run_removal(c, "count", 10, 0.0, "standard", "C0")
        b = rk_mod.run_removal(BSplineCurve(3, np.array(c.knots), np.array(c.poles)), "count", 10, 0.0, "standard", "C0")
        self.assertIs(a, b)
        self.assertEqual(rk_mod.CACHE_STATS["runs"], runs + 1)
        P = np.array(c.poles)
        P[5, 1] += 1e-9  # another curve, by one bit of geometry
        d = rk_mod.run_removal(BSplineCurve(3, c.knots, P), "count", 10, 0.0, "standard", "C0")
        e = rk_mod.run_removal(c, "count", 11, 0.0, "standard", "C0")
        self.assertEqual(rk_mod.CACHE_STATS["runs"], runs + 3)
        self.assertIsNot(d, a)
        self.assertEqual(e.poles_after, a.poles_after - 1)
        rk_mod.clear_cache()
        fresh = rk_mod.run_removal(c, "count", 10, 0.0, "standard", "C0")  # an uncached run: the same curve
        np.testing.assert_array_equal(fresh.curve.poles, a.curve.poles)

    def test_make_and_recompute_take_the_computed_result(self):
        rk_mod.clear_cache()
        src = self.add_curve(zigzag())
        from freecad_sketchwb.features.sources import resolve_curve

        rk_mod.run_removal(resolve_curve([(src, ("Edge1",))]).curve, "tolerance", 0, 0.2, "lsq", "C0")  # the panel
        runs = rk_mod.CACHE_STATS["runs"]
        obj = rk_mod.make_remove_knots((src, "Edge1"), tolerance=0.2, method="lsq")
        self.doc.recompute()
        self.assertTrue(obj.isValid(), obj.getStatusString())
        self.assertEqual(rk_mod.CACHE_STATS["runs"], runs)


class TestNewFeatureViewProvider(unittest.TestCase):
    def test_names(self):
        self.assertEqual(base_mod.new_feature.__defaults__, (None,))
        for feat in (seg_mod.SegmentFeature, ss_mod.SmoothSegmentFeature, rk_mod.RemoveKnotsFeature):
            self.assertTrue(feat.VIEW_PROVIDER.startswith("freecad_sketchwb.gui.view_providers_more."))
        self.assertFalse(hasattr(seg_mod, "attach_view"))


class TestGuiPackageDoc(unittest.TestCase):
    def test_module_list_is_complete(self):
        import freecad_sketchwb

        gui = os.path.join(os.path.dirname(freecad_sketchwb.__file__), "gui")
        doc = ast.get_docstring(ast.parse(open(os.path.join(gui, "__init__.py")).read()))
        section = doc.split("Modules\n-------\n", 1)[1].split("\n\n", 1)[0]
        listed = {ln.split()[0] for ln in section.splitlines() if ln and not ln.startswith(" ")}
        present = {f[:-3] for f in os.listdir(gui) if f.endswith(".py") and f != "__init__.py"}
        self.assertEqual(present - listed, set(), "modules missing from gui/__init__.py")
        self.assertEqual(listed - present, set(), "listed modules that do not exist")


class TestGuiCommands(unittest.TestCase):
    """The command list of :mod:`freecad_sketchwb.gui.commands` (imported headless:
    FreeCADGui and PySide load in freecadcmd)."""

    def test_every_command_is_listed_once_with_its_icon(self):
        from freecad_sketchwb.gui import commands
        from freecad_sketchwb.gui.resources import icon_path

        defined = [c for c in vars(commands).values() if isinstance(c, type)
                   and issubclass(c, commands.SketchwbCommand) and c.NAME]
        self.assertEqual(sorted(c.__name__ for c in commands.COMMANDS), sorted(c.__name__ for c in defined))
        self.assertEqual(len(set(commands.COMMAND_NAMES)), len(commands.COMMANDS))
        self.assertEqual(commands.COMMAND_NAMES, tuple(c.NAME for c in commands.COMMANDS))
        for cls in commands.COMMANDS:
            res = cls().GetResources()
            self.assertTrue(cls.NAME.startswith("Sketchwb_"), cls.NAME)
            self.assertTrue(os.path.isfile(res["Pixmap"]), res["Pixmap"])
            self.assertEqual(res["Pixmap"], icon_path(cls.ICON))
            self.assertTrue(res["MenuText"] and res["ToolTip"], cls.NAME)

    def test_each_panel_command_names_a_panel_that_imports(self):
        import importlib
        import inspect
        import textwrap

        from freecad_sketchwb.gui import commands

        panels = [c for c in commands.COMMANDS if issubclass(c, commands.PanelCommand)]
        self.assertEqual(len(panels), 6)
        for cls in panels:
            tree = ast.parse(textwrap.dedent(inspect.getsource(cls.panel)))
            imports = [n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)]
            self.assertEqual(len(imports), 1, f"{cls.__name__}.panel imports its panel class")
            module = importlib.import_module(f"freecad_sketchwb.gui.{imports[0].module}")
            for alias in imports[0].names:
                self.assertIsInstance(getattr(module, alias.name, None), type, f"{cls.__name__}: {alias.name}")


if __name__ == "__main__":  # pragma: no cover
    unittest.main()
