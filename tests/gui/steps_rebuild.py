"""GUI step of Remove knots by rebuild (the fewest poles on equal knot spans), run by gui_test.py.

The panel opens on a smooth wavy cubic of 67 poles; the step picks the method
``rebuild`` (its degree control appears), a tolerance, waits for the readout,
tries the count mode (refused in one line), goes back and presses OK.  The
expected pole count is :func:`sketchwb_core.rebuild.rebuild_to_tolerance` run
by the step itself on the source edge's curve; the committed edge is measured
against the source with OCC's ``distToShape`` both ways.
"""

import math

import FreeCAD as App
import FreeCADGui as Gui
import numpy as np
from PySide import QtGui

CTX = {}
TOL = 0.02


def _panel(cls_name):
    from freecad_sketchwb.gui.panel_base import open_panels

    mine = [p for p in open_panels() if type(p).__name__ == cls_name]
    if len(mine) != 1:
        raise AssertionError(f"expected one open {cls_name}, found {len(mine)}")
    return mine[0]


def _source(doc):
    from sketchwb_core.bspline import BSplineCurve, uniform_knots

    from freecad_sketchwb.fcbridge import curves as pb

    rng = np.random.default_rng(1)
    u = np.linspace(0.0, 1.0, 67)
    P = np.c_[10 * u, 2 * np.sin(2 * math.pi * u), 0.5 * np.cos(3 * u)] + 0.002 * rng.standard_normal((67, 3))
    obj = doc.addObject("Part::Feature", "Wavy")
    obj.Shape = pb.to_edge(BSplineCurve(3, uniform_knots(64), P))
    doc.recompute()
    return obj


def _two_sided(a, b, n=1001):
    import Part

    da = max(b.distToShape(Part.Vertex(p))[0] for p in a.discretize(Number=n))
    db = max(a.distToShape(Part.Vertex(p))[0] for p in b.discretize(Number=n))
    return max(da, db)


def _choose(t, combo, text):
    t.user(f"{combo.objectName()} = {text}", combo.setCurrentIndex, combo.findText(text))


def step_remove_knots_rebuild(t):
    from sketchwb_core.rebuild import rebuild_to_tolerance

    from freecad_sketchwb.fcbridge import curves as pb

    if Gui.Control.activeDialog():
        Gui.Control.closeDialog()
        t.process(3)
    doc = CTX["doc"] = App.newDocument("RebuildTest")
    src = _source(doc)
    Gui.SendMsgToActiveView("ViewFit")
    with t.offloop():  # the reference, outside the feature and its cache
        want = rebuild_to_tolerance(pb.convert_edge(src.Shape.Edge1).curve, TOL, degree=3)
    before = t.doc_state(doc)
    t.select(src, "Edge1")
    t.run_command("Sketchwb_RemoveKnots")
    Gui.Selection.clearSelection()
    panel = _panel("RemoveKnotsTaskPanel")
    mode = t.widget(QtGui.QComboBox, "sketchwbRkMode")
    method = t.widget(QtGui.QComboBox, "sketchwbRkMethod")
    degree = t.widget(QtGui.QComboBox, "sketchwbRkDegree")
    tol = t.widget(QtGui.QDoubleSpinBox, "sketchwbRkTolerance")
    readout = t.widget(QtGui.QLabel, "sketchwbRkReadout")
    t.check(method.findText("rebuild") >= 0, "the method combo lists rebuild")
    t.check(not degree.isVisible(), f"degree control hidden for method {method.currentText()}")
    _choose(t, method, "rebuild")
    t.check(degree.isVisible() and degree.currentText() == "3", "rebuild: the degree control shows 3")
    t.set(tol, TOL)
    t.check(t.wait_until(lambda: (panel.hurry() or True) and not panel.busy, "rebuild readout"),
            "the rebuild readout arrives")
    text = readout.text()
    t.check(f"Poles: 67 -> {want.n_poles}" in text and "rebuild d3" in text and panel.result is not None
            and panel.result.poles_after == want.n_poles,
            f"readout: 67 -> {want.n_poles} poles (rebuild_to_tolerance run here): {text!r}")
    t.check(t.doc_state(doc) == before, "panel open: document unchanged")
    t.shot("rebuild_panel", f"Remove knots panel, rebuild degree 3 within {TOL} mm: 67 -> {want.n_poles} poles")
    _choose(t, mode, "count")
    t.wait_until(lambda: (panel.hurry() or True) and not panel.busy, "count mode readout")
    msg = panel.error_label.text()
    t.check("tolerance" in msg and "\n" not in msg and not panel.valid, f"count mode + rebuild refused: {msg!r}")
    _choose(t, mode, "tolerance")
    t.wait_until(lambda: (panel.hurry() or True) and not panel.busy, "rebuild readout again")
    t.click("ok")
    t.wait_until(lambda: panel.closed, "rebuild: OK committed")
    t.settle()
    new = [o for o in doc.Objects if o.Name not in before[0]]
    ok = len(new) == 1 and new[0].isValid()
    t.check(ok, f"one new valid object ({[o.Name for o in new]})")
    if not ok:
        return
    rk = new[0]
    E = rk.Shape.Edge1
    t.check((rk.Mode, rk.Method, rk.Degree) == ("tolerance", "rebuild", "3")
            and abs(float(rk.Tolerance) - TOL) < 1e-12, f"settings stored ({rk.Mode}, {rk.Method}, {rk.Degree})")
    t.check(E.Curve.NbPoles == want.n_poles == rk.PolesAfter and rk.RemovedCount == 67 - want.n_poles,
            f"{E.Curve.NbPoles} poles (OCC) = rebuild_to_tolerance's {want.n_poles}")
    with t.offloop():
        d = _two_sided(src.Shape.Edge1, E)
    t.check(d <= TOL + 1e-9, f"within {TOL} mm of the source by distToShape both ways ({d:.5f})")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1 and after[1][0] == "Remove knots", f"one undo step ({after[1][:2]})")
    src.ViewObject.LineColor = (0.6, 0.6, 0.6)
    Gui.SendMsgToActiveView("ViewFit")
    t.shot("rebuild_result", f"Remove knots by rebuild: {rk.PolesAfter} poles over the 67-pole source (grey)")
    App.closeDocument(doc.Name)


STEPS = [step_remove_knots_rebuild]
