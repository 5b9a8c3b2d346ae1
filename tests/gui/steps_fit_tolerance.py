"""GUI steps of the tolerance modes: Fit on a polyline and Smooth segment on a segment, run by gui_test.py.

Each panel opens in tolerance mode with the default tolerance (3 % of the
bounding diagonal, computed here); the test then sets a tolerance half-way
(geometrically) between the brute-force deviations of two consecutive levels,
which it computes itself (the core's fits at every level, measured against
the points or the segment by dense sampling), so that the expected pole count
is unambiguous, waits for the readout and checks the pole count shown and
committed against it.
"""

import math

import FreeCAD as App
import FreeCADGui as Gui
import numpy as np
from PySide import QtGui

CTX = {}


def _doc(t):
    doc = CTX.get("doc")
    if doc is None or doc.Name not in App.listDocuments():
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
            t.process(3)
        doc = CTX["doc"] = App.newDocument("FitToleranceTest")
    return doc


def _panel(cls_name):
    from freecad_sketchwb.gui.panel_base import open_panels

    mine = [p for p in open_panels() if type(p).__name__ == cls_name]
    if len(mine) != 1:
        raise AssertionError(f"expected one open {cls_name}, found {len(mine)}")
    return mine[0]


def _to_polyline(Q, X):
    """Distance of each point of ``Q`` to the polyline through ``X`` (exact point-segment distances)."""
    A, D = X[:-1], X[1:] - X[:-1]
    out = np.full(Q.shape[0], np.inf)
    for k in range(0, A.shape[0], 128):
        a, d = A[k:k + 128], D[k:k + 128]
        W = Q[:, None, :] - a[None]
        s = np.clip(np.einsum("ikj,kj->ik", W, d) / np.einsum("kj,kj->k", d, d), 0.0, 1.0)
        out = np.minimum(out, np.linalg.norm(W - s[..., None] * d[None], axis=2).min(axis=1))
    return out


def _two_sided(C, X):
    """Brute-force two-sided distance between the dense samples ``C`` of a curve and the polyline ``X``."""
    return max(float(_to_polyline(C, X).max()), float(_to_polyline(X, C).max()))


def _midway_tolerance(devs, j):
    """A tolerance between the deviations of levels j - 1 and j, below every coarser level's."""
    lower = min(devs[:j])
    return math.sqrt(lower * devs[j]) if lower > devs[j] else None


def step_fit_tolerance(t):
    import Part

    from sketchwb_core.fitting import fit_stroke

    doc = _doc(t)
    rng = np.random.default_rng(21)
    n = 400
    u = np.linspace(0.0, 1.0, n)
    P = np.c_[50 * u, 10 * np.sin(7 * u) + 0.03 * rng.standard_normal(n), 0 * u]
    poly = doc.addObject("Part::Feature", "TolPoly")
    poly.Shape = Part.makePolygon([App.Vector(*p) for p in P])
    doc.recompute()
    Gui.SendMsgToActiveView("ViewFit")
    with t.offloop():  # the reference: every level's fit measured by brute force
        devs = []
        for j in range(0, 8):
            c = fit_stroke(P[:, :2], j).curve
            devs.append(_two_sided(np.c_[c(np.linspace(0, 1, 8001)), np.zeros(8001)], P))
        target = next(j for j in (4, 3, 5, 2) if _midway_tolerance(devs, j))
        tol = round(_midway_tolerance(devs, target), 4)
    want = 2**target + 3
    before = t.doc_state(doc)
    t.select(poly)
    t.run_command("Sketchwb_Fit")
    Gui.Selection.clearSelection()
    panel = _panel("FitTaskPanel")
    mode = t.widget(QtGui.QComboBox, "sketchwbFitMode")
    spin = t.widget(QtGui.QDoubleSpinBox, "sketchwbFitTolerance")
    diag = float(np.linalg.norm(P.max(axis=0) - P.min(axis=0)))
    t.check(mode.currentText() == "tolerance" and abs(spin.value() - round(0.03 * diag, 4)) < 1e-9,
            f"Fit opens in tolerance mode at 3 % of the diagonal ({mode.currentText()}, {spin.value()} mm)")
    t.set(spin, tol)
    t.check(t.wait_until(lambda: panel.idle and panel.shown_key == panel.settings(), "Fit: tolerance readout"),
            "Fit: the tolerance fit arrives")
    text = t.widget(QtGui.QLabel, "sketchwbFitResult").text()
    t.check(f"-> {want} poles (level {target}); degree 3" in text and f"tolerance {tol:.4g} mm" in text,
            f"Fit readout: {want} poles, the fewest within {tol} mm by brute force "
            f"(levels {target - 1}/{target}: {devs[target - 1]:.4g}/{devs[target]:.4g} mm): {text!r}")
    t.shot("fit_tolerance_panel", f"Fit panel in tolerance mode: {tol} mm -> {want} poles")
    t.click("ok")
    t.wait_until(lambda: panel.closed, "Fit: OK committed")
    new = [o for o in doc.Objects if o.Name not in before[0] and o.Name.startswith("Fit")]
    ok = len(new) == 1 and new[0].isValid()
    t.check(ok and (new[0].Mode, new[0].PoleCount) == ("tolerance", want)
            and abs(float(new[0].Tolerance.Value) - tol) < 1e-9,
            f"Fit object in tolerance mode with {want} poles "
            f"({[(o.Name, o.Mode, o.PoleCount, float(o.Tolerance.Value)) for o in new]})")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1, "one undo step")
    if ok:
        E = new[0].Shape.Edge1
        C = np.array([[v.x, v.y, v.z] for v in E.discretize(Number=4001)])
        t.check(_two_sided(C, P) <= tol + 1e-9, "the committed edge is within the tolerance (OCC samples)")


def step_smooth_segment_tolerance(t):
    from sketchwb_core.bspline import BSplineCurve, uniform_knots
    from sketchwb_core.splitting import smooth_segment

    from freecad_sketchwb.fcbridge import curves as pb
    from freecad_sketchwb.features import segment as seg_mod

    doc = _doc(t)
    rng = np.random.default_rng(3)
    m = 2**6 + 3
    u = np.linspace(0.0, 1.0, m)
    x = np.interp(u, [0, 1 / 3, 2 / 3, 1], [0, 20, 20, 40])
    y = np.interp(u, [0, 1 / 3, 2 / 3, 1], [0, 0, 20, 20]) + 40
    zig = BSplineCurve(3, uniform_knots(2**6), np.c_[x, y] + 0.1 * rng.standard_normal((m, 2)))
    src = doc.addObject("Part::Feature", "TolZigzag")
    src.Shape = pb.to_edge(zig)
    seg = seg_mod.make_segment((src, "Edge1"), doc=doc, name="TolSegment")
    doc.recompute()
    Gui.SendMsgToActiveView("ViewFit")
    chain = [pb.convert_edge(e).curve for e in seg.Shape.Edges]
    k = 1 if len(chain) > 2 else 0
    old = chain[k]
    cap = max(j for j in range(0, 12) if 2**j + 3 <= old.n_poles)
    with t.offloop():  # the reference: every integer level within the pole cap, by brute force
        X = old(np.linspace(*old.domain, 4001))
        devs = []
        for j in range(cap + 1):
            new = smooth_segment(chain, k, j, "C1").segments[k]
            devs.append(_two_sided(new(np.linspace(*new.domain, 4001)), X))
        target = next((j for j in range(cap, 0, -1) if _midway_tolerance(devs, j)), None)
    if target is None:
        t.check(False, f"no level of the segment separates (deviations {devs})")
        return
    tol = round(_midway_tolerance(devs, target), 4)
    want = 2**target + 3
    before = t.doc_state(doc)
    t.select(seg, f"Edge{k + 1}")
    t.run_command("Sketchwb_SmoothSegment")
    Gui.Selection.clearSelection()
    panel = _panel("SmoothSegmentTaskPanel")
    mode = t.widget(QtGui.QComboBox, "sketchwbSegMode")
    spin = t.widget(QtGui.QDoubleSpinBox, "sketchwbSegTolerance")
    Y = old(np.linspace(*old.domain, 257))
    diag = float(np.linalg.norm(Y.max(axis=0) - Y.min(axis=0)))
    t.check(mode.currentText() == "tolerance" and abs(spin.value() - round(0.03 * diag, 4)) < 1e-9,
            f"Smooth segment opens in tolerance mode at 3 % of the segment's diagonal "
            f"({mode.currentText()}, {spin.value()} mm)")
    t.check(t.wait_until(lambda: panel.deviation_final and panel.idle, "Smooth segment: default readout"),
            "Smooth segment: the default tolerance readout arrives")
    first = panel.tolerance_result
    t.check(first is not None and first.n_poles <= old.n_poles,
            f"default tolerance: no more poles than the segment's {old.n_poles} "
            f"({None if first is None else first.n_poles})")
    t.set(spin, tol)
    t.check(t.wait_until(lambda: panel.deviation_final and panel.idle, "Smooth segment: tolerance readout"),
            "Smooth segment: the tolerance readout arrives")
    res = panel.tolerance_result
    text = t.widget(QtGui.QLabel, "sketchwbSegLevelDeviation").text()
    t.check(res is not None and not res.kept and res.n_poles == want and abs(res.tolerance - tol) < 1e-12,
            f"Smooth segment: {want} poles, the fewest within {tol} mm by brute force (levels "
            f"{target - 1}/{target}: {devs[target - 1]:.4g}/{devs[target]:.4g} mm); panel: "
            f"{None if res is None else (res.n_poles, res.level)}")
    t.check("certified" in text and f"{tol:.4g} mm" in text, f"deviation readout: {text!r}")
    t.shot("smooth_segment_tolerance_panel", f"Smooth segment in tolerance mode: {tol} mm -> {want} poles")
    t.click("ok")
    t.wait_until(lambda: panel.closed, "Smooth segment: OK committed")
    new = [o for o in doc.Objects if o.Name not in before[0] and o.Name.startswith("SmoothSegment")]
    ok = len(new) == 1 and new[0].isValid()
    t.check(ok and (new[0].Mode, new[0].PoleCount) == ("tolerance", want)
            and float(new[0].Deviation.Value) <= tol,
            f"Smooth segment object in tolerance mode with {want} poles "
            f"({[(o.Name, o.Mode, o.PoleCount, float(o.Deviation.Value)) for o in new]})")
    t.check(t.doc_state(doc)[2] == before[2] + 1, "one undo step")


STEPS = [step_fit_tolerance, step_smooth_segment_tolerance]
