"""GUI steps of the Smooth panel in tolerance mode (freecad_sketchwb/gui/smooth_panel.py), run by gui_test.py.

The soapbox car (../shared/data/cad/ec_soapbox-A.stp, opened with Part's STEP
importer): Smooth on one of its B-spline edges opens in tolerance mode at the
default tolerance (a thousandth of the edge's size); the readout (poles,
level, certified deviation) arrives from the worker; G2 at both ends is
chosen, the edge meeting the start matched when the panel found one; OK makes
one Smooth in tolerance mode, within the tolerance of the edge by
OpenCASCADE's ``distToShape`` (dense samples both ways), with no more poles,
and with the source's (or the matched neighbour's) tangent and curvature at
the ends by ``Part.Edge`` derivatives.
"""

import os

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

CTX = {}
#: A B-spline edge of the soapbox (between a cylinder and a B-spline surface).
EDGE = "Edge104"


def _smooth_objects(doc):
    return [o for o in doc.Objects if getattr(getattr(o, "Proxy", None), "Type", "") == "Sketchwb::Smooth"]


def _samples(edge, n=801):
    import numpy as np

    return np.array([[p.x, p.y, p.z] for p in edge.discretize(Number=n)])


def _dist(shape, P):
    import numpy as np
    import Part

    return np.array([shape.distToShape(Part.Vertex(App.Vector(*p)))[0] for p in P])


def _end_geometry(edge, at_end):
    import numpy as np

    u = edge.LastParameter if at_end else edge.FirstParameter
    p = edge.valueAt(u)
    d1 = edge.derivative1At(u)
    T = np.array([d1.x, d1.y, d1.z]) / d1.Length
    k = edge.curvatureAt(u)
    K = np.zeros(3)
    if k > 1e-12:
        c = edge.centerOfCurvatureAt(u) - p
        K = np.array([c.x, c.y, c.z]) / c.Length * k
    return np.array([p.x, p.y, p.z]), T, K


def step_smooth_tolerance_soapbox(t):
    import numpy as np
    import Part

    from freecad_sketchwb.fcbridge import curves as pb
    from sketchwb_core.smoothing import default_tolerance

    path = os.path.join(t.needs_shared(": it opens the soapbox STEP"), "cad", "ec_soapbox-A.stp")
    if not os.path.isfile(path):
        t.skip(f"{path} is absent")
    if Gui.Control.activeDialog():
        Gui.Control.closeDialog()
        t.process(3)
    doc = App.newDocument("SmoothToleranceTest")
    CTX["doc"] = doc
    with t.offloop():
        Part.insert(path, doc.Name)
        doc.recompute()
    solids = [o for o in doc.Objects if o.isDerivedFrom("Part::Feature") and o.Shape.Solids]
    t.check(len(solids) == 1, f"smooth tolerance: the soapbox STEP opened as one solid ({[o.Name for o in solids]})")
    src = solids[0]
    edge = src.Shape.getElement(EDGE)
    source_curve = pb.convert_edge(edge).curve
    tol = default_tolerance(source_curve)
    before = t.doc_state(doc)
    Gui.ActiveDocument.ActiveView.viewIsometric()
    Gui.SendMsgToActiveView("ViewFit")
    t.select(src, EDGE)
    t.user("command Sketchwb_Smooth (soapbox edge)", Gui.runCommand, "Sketchwb_Smooth", kind="open")
    Gui.Selection.clearSelection()
    panel = t.panel()
    t.check(t.wait_until(lambda: panel.session is not None, "smooth tolerance: model ready"), "the model arrives")
    mode = t.widget(QtGui.QComboBox, "sketchwbSmoothMode")
    spin = t.widget(QtGui.QDoubleSpinBox, "sketchwbSmoothTolerance")
    t.check(mode.currentText() == "tolerance", f"the panel opens in tolerance mode ({mode.currentText()!r})")
    t.check(abs(spin.value() - tol) <= 1e-9, f"the default tolerance is a thousandth of the edge's size "
            f"({spin.value():g} mm; default_tolerance {tol:g} mm)")
    t.check(t.wait_until(lambda: panel.tolerance_result is not None and panel.idle, "smooth tolerance: readout"),
            "the tolerance readout arrives from the worker")
    res = panel.tolerance_result
    t.check(res.deviation <= tol and f"{res.curve.n_poles} poles" in panel.result_label.text()
            and "(Hausdorff, certified" in panel.deviation_label.text(),
            f"readout: {panel.result_label.text()!r}; {panel.deviation_label.text()!r}")
    t.say(f"measured: smooth tolerance, soapbox {EDGE} ({source_curve.n_poles} poles, degree {source_curve.degree}): "
          f"default tolerance {tol:g} mm -> {res.curve.n_poles} poles at level {res.level}, deviation "
          f"{res.deviation:.3g} mm, computed in {panel.tolerance_ms:.0f} ms")
    t.shot("smooth_tolerance_soapbox_C0", f"Smooth panel on the soapbox {EDGE}, tolerance mode at the default "
           f"{tol:g} mm: {res.curve.n_poles} poles, C0 ends")
    # G2 at both ends, the start matched to the edge meeting it when there is one
    combo = t.widget(QtGui.QComboBox, "sketchwbContinuity")
    t.user("continuity G2", combo.setCurrentIndex, combo.findText("G2"))
    box = t.widget(QtGui.QCheckBox, "sketchwbMatchStart")
    matched = box.isEnabled()
    if matched:
        t.user("match the edge meeting the start", box.setChecked, True)
    t.check(t.wait_until(lambda: panel.tolerance_result is not None and panel.idle
                         and panel.tolerance_result.continuity == "G2", "smooth tolerance: G2 readout"),
            f"the G2 readout arrives ({panel.result_label.text()!r}; {panel.error_label.text()!r})")
    t.shot("smooth_tolerance_soapbox_G2", f"the same edge with G2 ends{' (start matched)' if matched else ''}: "
           f"{panel.result_label.text()}")
    t.click("ok")
    t.check(t.wait_until(lambda: panel.closed, "smooth tolerance: OK committed"), "OK closes the panel")
    made = _smooth_objects(doc)
    t.check(len(made) == 1, f"one Smooth object ({[o.Name for o in made]})")
    if not made:
        return
    sm = made[0]
    t.check(sm.isValid() and sm.Mode == "tolerance" and abs(float(sm.Tolerance) - tol) < 1e-12
            and sm.Continuity == "G2", f"Smooth in tolerance mode, G2 ({sm.Mode}, {float(sm.Tolerance):g}, "
            f"{sm.Continuity}, {sm.getStatusString()})")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1 and after[1][0] == "Smooth", f"one undo step 'Smooth' ({after[1][:2]})")
    with t.offloop():
        out = sm.Shape.Edge1
        d = max(_dist(edge, _samples(out)).max(), _dist(out, _samples(edge)).max())
        t.check(d <= tol * (1 + 1e-6), f"the result is within the tolerance of the edge by distToShape "
                f"({d:.4g} mm <= {tol:g} mm; reported {float(sm.Deviation):.4g} mm)")
        t.check(sm.PoleCount <= sm.SourcePoles, f"no more poles than the source ({sm.PoleCount} <= {sm.SourcePoles})")
        ends_ok = []
        for at_end in (False, True):
            nb_link = sm.MatchStart if not at_end else sm.MatchEnd
            if nb_link and nb_link[0] is not None:
                nb = nb_link[0].Shape.getElement(nb_link[1][0])
                p = _end_geometry(out, at_end)[0]
                near_last = (nb.valueAt(nb.LastParameter) - App.Vector(*p)).Length < \
                    (nb.valueAt(nb.FirstParameter) - App.Vector(*p)).Length
                want = _end_geometry(nb, near_last)
                if near_last == at_end:  # the neighbour runs the other way here: its tangent reversed
                    want = (want[0], -want[1], want[2])
            else:
                want = _end_geometry(edge, at_end)
            got = _end_geometry(out, at_end)
            ends_ok.append(np.linalg.norm(got[0] - want[0]) < 1e-7 and np.linalg.norm(got[1] - want[1]) < 1e-7
                           and np.linalg.norm(got[2] - want[2]) <= 1e-6 * max(1.0, np.linalg.norm(want[2])))
        t.check(all(ends_ok), f"G2 ends: point, tangent and curvature those of the source / neighbour {ends_ok}")
    t.say(f"measured: smooth tolerance soapbox {EDGE}: G2{' matched' if matched else ''}: {sm.PoleCount} poles "
          f"(source {sm.SourcePoles}), level {sm.ResultLevel:.3g}, deviation {float(sm.Deviation):.3g} mm")
    Gui.SendMsgToActiveView("ViewFit")
    t.process(3)
    t.shot("smooth_tolerance_soapbox_result", f"the Smooth of {EDGE} (G2, within {tol:g} mm) on the soapbox")
    App.closeDocument(doc.Name)
    CTX.clear()
    t.process(3)


STEPS = [step_smooth_tolerance_soapbox]
