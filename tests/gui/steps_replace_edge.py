"""GUI steps of Replace edge (freecad_sketchwb/gui/replace_edge_command.py), run by gui_test.py.

The soapbox car (../shared/data/cad/ec_soapbox-A.stp, opened with Part's STEP
importer): a B-spline edge between a cylinder and a B-spline surface is
smoothed within a tolerance (Smooth), the Replace edge command puts the result
back into the solid; the new feature is valid (BRepCheck), has the source's
face and edge counts and every face on its old surface, the source is
untouched and hidden, one undo step removes the feature.  A curve that cannot
bound its faces (a level-0 Smooth of a wavy edge) adds nothing and the report
view names the face.  The command is a commit (it changes the document): its
loop gap is printed as "commit".
"""

import os

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

CTX = {}
#: A B-spline edge of the soapbox between a Cylinder and a BSplineSurface face.
EDGE = "Edge104"
#: Smooth tolerance (mm): the smoothed edge keeps within it of the source edge.
SMOOTH_TOLERANCE = 0.01


def _replace_edge_objects(doc):
    return [o for o in doc.Objects if getattr(getattr(o, "Proxy", None), "Type", "") == "Sketchwb::ReplaceEdge"]


def _surfaces_equal(a, b):
    """Same surface type and the same points on a 3 x 3 grid of ``b``'s parameter range."""
    if type(a.Surface).__name__ != type(b.Surface).__name__:
        return False
    u0, u1, v0, v1 = b.ParameterRange
    for u in (u0, 0.5 * (u0 + u1), u1):
        for v in (v0, 0.5 * (v0 + v1), v1):
            if (a.Surface.value(u, v) - b.Surface.value(u, v)).Length > 1e-9:
                return False
    return True


def _curve_difference(e1, e2, n=41):
    """Largest distance between ``e1`` and ``e2`` at ``n`` parameters uniform in each (either direction)."""
    def at(e, k, rev=False):
        a, b = e.FirstParameter, e.LastParameter
        f = k / (n - 1)
        return e.valueAt(b - f * (b - a) if rev else a + f * (b - a))

    fwd = max((at(e1, k) - at(e2, k)).Length for k in range(n))
    rev = max((at(e1, k, True) - at(e2, k)).Length for k in range(n))
    return min(fwd, rev)


def step_re_soapbox(t):
    import Part

    from freecad_sketchwb.features.smooth import make_smooth

    path = os.path.join(t.needs_shared(": it opens the soapbox STEP"), "cad", "ec_soapbox-A.stp")
    if not os.path.isfile(path):
        t.skip(f"{path} is absent")
    if Gui.Control.activeDialog():
        Gui.Control.closeDialog()
        t.process(3)
    doc = App.newDocument("ReplaceEdgeTest")
    CTX["doc"] = doc
    with t.offloop():
        Part.insert(path, doc.Name)
        doc.recompute()
    solids = [o for o in doc.Objects if o.isDerivedFrom("Part::Feature") and o.Shape.Solids]
    t.check(len(solids) == 1, f"replace edge: the soapbox STEP opened as one solid object ({[o.Name for o in solids]})")
    src = solids[0]
    edge = src.Shape.getElement(EDGE)
    t.check(type(edge.Curve).__name__ == "BSplineCurve", f"replace edge: {EDGE} is a B-spline edge")
    sm = make_smooth((src, EDGE), tolerance=SMOOTH_TOLERANCE, doc=doc)
    t.say("replace edge: Smooth made in tolerance mode "
          f"(tolerance {SMOOTH_TOLERANCE} mm, Mode {getattr(sm, 'Mode', '?')})")
    doc.recompute()
    t.check("Invalid" not in sm.State, f"replace edge: the Smooth of {EDGE} recomputed ({sm.State})")
    CTX["src"], CTX["smooth"] = src, sm
    before_brep = src.Shape.exportBrepToString()
    before = t.doc_state(doc)
    Gui.ActiveDocument.ActiveView.viewIsometric()
    Gui.SendMsgToActiveView("ViewFit")
    t.select(sm)
    t.process(2)
    t.check(Gui.isCommandActive("Sketchwb_ReplaceEdge"), "replace edge: the command is active with the Smooth selected")
    t.clear_report()
    t.user("command Sketchwb_ReplaceEdge", Gui.runCommand, "Sketchwb_ReplaceEdge", kind="commit")
    t.check(t.wait_until(lambda: _replace_edge_objects(doc), "replace edge: the feature made"),
            "replace edge: a Replace edge object was added")
    t.settle()
    made = _replace_edge_objects(doc)
    if not made:
        t.say(f"report view: {t.report_text()[-800:]}")
        return
    rep = made[0]
    CTX["rep"] = rep
    with t.offloop():
        out, shape = rep.Shape, src.Shape
        ok_check = True
        try:
            out.check(False)
        except Exception as err:  # check() raises listing the BRepCheck errors
            ok_check = False
            t.say(f"check: {err}")
        t.check(out.isValid() and ok_check, "replace edge: the result is valid (isValid, BRepCheck)")
        t.check(len(out.Faces) == len(shape.Faces) == 86,
                f"replace edge: the same face count ({len(out.Faces)} faces, source {len(shape.Faces)})")
        t.check(len(out.Edges) == len(shape.Edges), f"replace edge: the same edge count ({len(out.Edges)})")
        t.check(all(_surfaces_equal(fo, fs) for fo, fs in zip(out.Faces, shape.Faces)),
                "replace edge: every face on its old surface")
        new = out.getElement(EDGE)
        d_curve = _curve_difference(new, sm.Shape.Edges[0])
        t.check(d_curve < 1e-9, f"replace edge: {EDGE} of the result is the smoothed curve (largest difference {d_curve:.2g})")
        t.check(src.Shape.exportBrepToString() == before_brep, "replace edge: the source shape is untouched")
        t.check(not src.ViewObject.Visibility and rep.ViewObject.Visibility,
                "replace edge: the source is hidden, the result shown")
        t.check(list(doc.UndoNames)[:1] == ["Replace edge"] and doc.UndoCount == before[2] + 1,
                f"replace edge: one undo step 'Replace edge' ({list(doc.UndoNames)[:2]})")
        text = t.report_text()
        t.check(f"Replace edge: {src.Label}.{EDGE} replaced" in text,
                f"replace edge: the report view confirms ({text.strip().splitlines()[-1:] if text.strip() else ''})")
        t.say(f"measured: replace edge soapbox {EDGE}: smooth deviation {sm.Deviation.Value:.3g} mm; "
              f"{'; '.join(rep.FaceGaps)}; edge tolerance {rep.EdgeTolerance.Value:.3g}; "
              f"volume change {rep.VolumeChange:.3g} mm^3 of {shape.Volume:.6g}")
    sm.ViewObject.Visibility = False
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(doc.Name, rep.Name, EDGE)
    Gui.ActiveDocument.ActiveView.setViewDirection((1.0, 0.35, -0.5))  # from the car's -x side, where the edge is
    Gui.SendMsgToActiveView("ViewFit")
    t.process(3)
    t.shot("replace_edge_soapbox", f"the soapbox with {EDGE} replaced by its Smooth (within "
           f"{SMOOTH_TOLERANCE} mm), the new edge selected; the result valid with 86 faces")
    Gui.Selection.clearSelection()
    t.act("replace edge: undo")
    doc.undo()
    t.process(3)
    t.check(not _replace_edge_objects(doc) and t.doc_state(doc)[0] == before[0],
            "replace edge: one undo removes the feature")
    t.check(src.ViewObject.Visibility, "replace edge: undo shows the source again")
    t.check(src.Shape.exportBrepToString() == before_brep, "replace edge: the source is untouched after undo")


def _wavy_block(doc):
    import numpy as np
    import Part

    V = App.Vector
    x = np.linspace(0.0, 20.0, 35)
    P = np.c_[x, 3.0 + np.sin(x / 1.5), np.zeros_like(x)]
    bs = Part.BSplineCurve()
    bs.interpolate([V(*p) for p in P])
    wave = bs.toShape()
    w0, w1 = wave.Vertexes[0].Point, wave.Vertexes[-1].Point
    wire = Part.Wire([Part.LineSegment(V(0, -2, 0), w0).toShape(), wave,
                      Part.LineSegment(w1, V(20, -2, 0)).toShape(), Part.LineSegment(V(20, -2, 0), V(0, -2, 0)).toShape()])
    obj = doc.addObject("Part::Feature", "WavyBlock")
    obj.Shape = Part.Face(wire).extrude(V(0, 0, 5))
    k = next(i for i, e in enumerate(obj.Shape.Edges)
             if type(e.Curve).__name__ == "BSplineCurve" and abs(e.Vertexes[0].Point.z) < 1e-9)
    return obj, f"Edge{k + 1}"


def step_re_far_curve(t):
    from freecad_sketchwb.features.smooth import make_smooth

    if Gui.Control.activeDialog():
        Gui.Control.closeDialog()
        t.process(3)
    doc = App.newDocument("ReplaceEdgeFar")
    with t.offloop():
        block, edge = _wavy_block(doc)
        sm = make_smooth((block, edge), 0.0, doc=doc)  # one cubic: far from the wavy side face
        doc.recompute()
    before = t.doc_state(doc)
    t.select(sm)
    t.clear_report()
    t.user("command Sketchwb_ReplaceEdge (a curve far off its faces)", Gui.runCommand, "Sketchwb_ReplaceEdge",
           kind="commit")
    t.settle()
    text = t.report_text()
    t.check(t.doc_state(doc) == before, "replace edge: a curve far off its faces adds nothing (objects, undo stack)")
    last = [ln for ln in text.splitlines() if "Replace edge" in ln][-1:]
    t.check(bool(last) and "Face" in last[0] and "more than the allowed" in last[0],
            f"replace edge: the report view names the face ({last})")
    t.check(block.ViewObject.Visibility, "replace edge: the source stays visible when nothing is made")
    Gui.ActiveDocument.ActiveView.viewIsometric()
    Gui.SendMsgToActiveView("ViewFit")
    t.shot("replace_edge_refused", f"a level-0 Smooth of a wavy edge refused: {last[0] if last else ''}")


def step_re_close(t):
    for name in list(App.listDocuments()):
        if name.startswith("ReplaceEdge"):
            App.closeDocument(name)
    t.process(2)


STEPS = [step_re_soapbox, step_re_far_curve, step_re_close]
