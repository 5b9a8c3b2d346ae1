"""GUI steps of the Smooth panel on a closed wire (freecad_sketchwb/gui/smooth_panel.py), run by gui_test.py.

A closed wire of four interpolating B-spline edges through a wobbly ellipse
(C0 joins, a smooth seam): Smooth opens in tolerance mode, the readout says
the result is periodic (C2 at the seam); moving the level slider switches to
level mode on the periodic levels (``4 * 2**k`` poles); OK makes one Smooth
whose edge is a periodic ``Part.BSplineCurve`` with the poles the readout
showed, C2 at the seam by OpenCASCADE's one-sided derivatives of the opened
copy, within the reported deviation of the wire by ``distToShape``.
"""

import math

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

CTX = {}


def _loop(doc):
    import numpy as np
    import Part

    s = np.linspace(0.0, 2 * math.pi, 97)
    P = np.c_[30 * np.cos(s) + 0.4 * np.cos(9 * s), 12 * np.sin(s) + 0.4 * np.sin(7 * s), np.zeros(s.size)]
    P[-1] = P[0]
    edges = []
    for k in range(4):
        bs = Part.BSplineCurve()
        bs.interpolate([App.Vector(*p) for p in P[24 * k: 24 * k + 25]])
        edges.append(bs.toShape())
    obj = doc.addObject("Part::Feature", "Loop")
    obj.Shape = Part.Wire(edges)
    doc.recompute()
    return obj


def _seam_jump(c) -> float:
    import numpy as np

    o = c.copy()
    o.setNotPeriodic()
    a, b = o.FirstParameter, o.LastParameter
    jumps = []
    for k in (1, 2):
        u, v = o.getDN(b, k), o.getDN(a, k)
        jumps.append((u - v).Length / max(1.0, v.Length))
    return float(np.max(jumps))


def step_smooth_closed_wire(t):
    import numpy as np
    import Part

    if Gui.Control.activeDialog():
        Gui.Control.closeDialog()
        t.process(3)
    doc = App.newDocument("SmoothClosedTest")
    CTX["doc"] = doc
    loop = _loop(doc)
    Gui.SendMsgToActiveView("ViewFit")
    before = t.doc_state(doc)
    t.select(loop)
    t.user("command Sketchwb_Smooth (closed wire)", Gui.runCommand, "Sketchwb_Smooth", kind="open")
    Gui.Selection.clearSelection()
    panel = t.panel()
    t.check(t.wait_until(lambda: panel.session is not None, "smooth closed: model ready"), "the model arrives")
    t.check(getattr(panel.session, "periodic", False), "a closed wire with a smooth seam gets the periodic model")
    t.check(t.wait_until(lambda: panel.tolerance_result is not None and panel.idle, "smooth closed: readout"),
            "the tolerance readout arrives from the worker")
    text = panel.result_label.text()
    t.check("periodic" in text and panel.tolerance_result.curve.n_poles % 4 == 0,
            f"the tolerance readout is periodic ({text!r})")
    boxes = [t.widget(QtGui.QCheckBox, n) for n in ("sketchwbMatchStart", "sketchwbMatchEnd")]
    combo = t.widget(QtGui.QComboBox, "sketchwbContinuity")
    t.check(not any(b.isEnabled() for b in boxes) and not combo.isEnabled(),
            "no ends on a closed curve: the match boxes and the continuity are off")
    t.shot("smooth_closed_tolerance", f"Smooth on a closed wire, tolerance mode: {text}")
    slider = t.widget(QtGui.QSlider, "sketchwbLevelSlider")
    steps = panel.level_control.steps
    target = min(1.5, float(panel.session.finest))
    if slider.value() == int(round(target * steps)):
        target = 0.5 * target
    t.user(f"level {target:g} on the slider", slider.setValue, int(round(target * steps)))
    mode = t.widget(QtGui.QComboBox, "sketchwbSmoothMode")
    t.check(t.wait_until(lambda: mode.currentText() == "level" and panel.idle, "smooth closed: level mode"),
            f"moving the slider switches to level mode ({mode.currentText()!r})")
    L = panel.level
    k, P = panel.session.poles(L)
    text = panel.result_label.text()
    t.check(f"{P.shape[0]} poles" in text and "periodic" in text and P.shape[0] == 4 * 2 ** k,
            f"the level readout: {P.shape[0]} periodic poles at level {L:g} ({text!r})")
    t.shot("smooth_closed_level", f"Smooth on a closed wire, level {L:g}: {text}")
    t.click("ok")
    t.check(t.wait_until(lambda: panel.closed, "smooth closed: OK committed"), "OK closes the panel")
    made = [o for o in doc.Objects if getattr(getattr(o, "Proxy", None), "Type", "") == "Sketchwb::Smooth"]
    t.check(len(made) == 1, f"one Smooth object ({[o.Name for o in made]})")
    if made:
        sm = made[0]
        c = sm.Shape.Edges[0].Curve
        t.check(sm.isValid() and sm.Mode == "level" and c.isPeriodic() and c.NbPoles == P.shape[0],
                f"a periodic edge with the poles shown ({sm.Mode}, periodic {c.isPeriodic()}, {c.NbPoles} poles)")
        t.check(_seam_jump(c) < 1e-9, f"C2 at the seam by OCC (relative jump {_seam_jump(c):.2g})")
        with t.offloop():
            e = sm.Shape.Edges[0]
            pts = [e.valueAt(float(u)) for u in np.linspace(e.FirstParameter, e.LastParameter, 300)]
            d = max(loop.Shape.distToShape(Part.Vertex(p))[0] for p in pts)
        t.check(d <= float(sm.Deviation) + 1e-6, f"within the reported deviation of the wire ({d:.4g} <= "
                f"{float(sm.Deviation):.4g} mm)")
        after = t.doc_state(doc)
        t.check(after[2] == before[2] + 1, f"one undo step ({after[1][:2]})")
    Gui.SendMsgToActiveView("ViewFit")
    t.process(3)
    t.shot("smooth_closed_result", "the periodic Smooth of the closed wire")
    App.closeDocument(doc.Name)
    CTX.clear()
    t.process(3)


STEPS = [step_smooth_closed_wire]
