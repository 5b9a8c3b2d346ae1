"""GUI steps of the Curvature comb object (run by tests/gui/gui_test.py).

The Curvature comb command's panel on a curve with near-corners: Cancel leaves
nothing, OK adds one Curvature comb object in one undo step; the object is
hidden and shown, undone and redone, saved, the document closed and reopened
(the comb is there, visible, with its view provider and the same numbers), and
edited by a double click.  The checks compare with OCC's own curvature on a
dense grid of the source edge (``Part.Edge.curvatureAt``).
"""

import math
import os
import tempfile

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui


def _bowed_square(eps=0.01, bow=0.05, per_side=6):
    """An open cubic around a 10 x 10 square with slightly bowed sides and near-corners."""
    import numpy as np

    from sketchwb_core.bspline import BSplineCurve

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


def _teeth_lengths(obj):
    import numpy as np

    return np.array([e.Length for e in obj.Shape.SubShapes[0].Edges])


def _numbers(obj):
    return {n: getattr(obj, n) for n in ("CurvatureMin", "CurvatureMax", "CurvatureExtrema", "Inflections",
                                         "ScaleUsed", "TeethCount", "Density")}


def step_comb_object_panel_save_reopen(t):
    import numpy as np

    from freecad_sketchwb.fcbridge import curves as pb

    doc = App.newDocument("CombObject")
    t.process(5)
    Gui.ActiveDocument.ActiveView.viewTop()
    src = doc.addObject("Part::Feature", "Stroke")
    src.Shape = pb.to_edge(_bowed_square())
    doc.recompute()
    Gui.SendMsgToActiveView("ViewFit")
    t.process(3)
    edge = src.Shape.Edges[0]
    u = np.linspace(edge.FirstParameter, edge.LastParameter, 20001)
    k_occ = np.array([edge.curvatureAt(float(x)) for x in u])
    source_before = src.Shape.exportBrepToString()
    # Cancel leaves nothing
    before = t.doc_state(doc)
    t.select(src)
    t.run_command("Sketchwb_CurvatureComb")
    p = t.panel()
    t.settle("comb panel readouts")
    numbers = t.widget(QtGui.QLabel, "sketchwbCombNumbers").text()
    t.check("curvature extrema" in numbers and "/mm" in numbers, f"the panel gives the curvature as numbers "
            f"({numbers!r})")
    t.check(p.overlay.n_teeth == 100, f"preview: 100 teeth ({p.overlay.n_teeth})")
    t.click("cancel")
    t.check(t.doc_state(doc) == before and not Gui.Control.activeDialog(), "Cancel: nothing added, no undo step")
    # OK adds one comb object in one undo step
    t.select(src)
    t.run_command("Sketchwb_CurvatureComb")
    t.set(t.widget(QtGui.QSpinBox, "sketchwbCombDensity"), 300)
    t.settle("comb at 300 teeth")
    t.shot("comb_object_00_panel", "the Curvature comb panel: preview at the default robust scale, 300 teeth, "
           "the curvature as numbers and the curvature plot")
    t.click("ok")
    after = t.doc_state(doc)
    combs = [o for o in doc.Objects if getattr(getattr(o, "Proxy", None), "Type", "") == "Sketchwb::Comb"]
    t.check(len(combs) == 1 and after[2] == before[2] + 1 and after[1][0] == "Curvature comb",
            f"OK: one comb object in one undo step ({after[1][:2]})")
    if not combs:
        return
    obj = combs[0]
    t.check(not obj.Shape.isNull() and obj.Density == 300 and obj.TeethCount == 300,
            f"the comb object has its shape, 300 teeth ({obj.TeethCount})")
    t.check(source_before == src.Shape.exportBrepToString(), "the source is unchanged")
    t.check(abs(obj.CurvatureMax / k_occ.max() - 1) < 1e-4 and obj.CurvatureMin <= k_occ.min() * (1 + 1e-9),
            f"curvature max {obj.CurvatureMax:.6g} (OCC dense {k_occ.max():.6g}), min {obj.CurvatureMin:.4g} "
            f"(OCC dense {k_occ.min():.4g})")
    diag = src.Shape.BoundBox.DiagonalLength
    med = float(np.median(_teeth_lengths(obj))) / diag
    t.check(0.02 <= med <= 0.2, f"default scale on near-corners: median tooth {med:.1%} of the diagonal")
    t.say(f"measured: comb on near-corners: median tooth {med:.1%} of the diagonal, {obj.ClippedTeeth} teeth "
          f"shortened to the size, curvature {obj.CurvatureMin:.3g} .. {obj.CurvatureMax:.3g} /mm")
    vo = obj.ViewObject
    t.check(vo.Visibility and type(vo.Proxy).__name__ == "ViewProviderComb", "the comb is shown, ViewProviderComb")
    Gui.SendMsgToActiveView("ViewFit")
    t.shot("comb_object_01_created", "Curvature comb object (300 teeth, default robust scale) on a curve with "
           "four near-corners: readable teeth along the bowed sides, the corner teeth shortened to the size")
    # hide and show, as the user does (Space on the selection)
    t.select(obj)
    t.user("Space: hide the comb", Gui.runCommand, "Std_ToggleVisibility")
    t.check(t.wait_until(lambda: not vo.Visibility, "comb hidden"), "Std_ToggleVisibility hid the comb")
    t.shot("comb_object_02_hidden", "the comb object hidden: the curve alone")
    t.user("Space: show the comb", Gui.runCommand, "Std_ToggleVisibility")
    t.check(t.wait_until(lambda: vo.Visibility, "comb shown"), "Std_ToggleVisibility showed it again")
    Gui.Selection.clearSelection()
    # undo and redo the creation
    name = obj.Name
    t.user("undo", doc.undo)
    t.check(doc.getObject(name) is None, "undo removed the comb")
    t.user("redo", doc.redo)
    obj = doc.getObject(name)
    t.check(obj is not None and not obj.Shape.isNull(), "redo brought it back")
    if obj is None:
        return
    want = _numbers(obj)
    tips = [e.Vertexes[-1].Point for e in obj.Shape.SubShapes[0].Edges]
    # save, close, reopen
    path = os.path.join(tempfile.mkdtemp(prefix="sketchwb-comb-"), "comb.FCStd")
    doc.saveAs(path)
    App.closeDocument(doc.Name)
    t.process(5)
    doc = App.openDocument(path)
    t.process(5)
    obj = doc.getObject("CurvatureComb")
    t.check(obj is not None, "reopened: the comb object is there")
    if obj is None:
        return
    vo = obj.ViewObject
    t.check(type(vo.Proxy).__name__ == "ViewProviderComb" and vo.Visibility, "reopened: ViewProviderComb, visible")
    got = [e.Vertexes[-1].Point for e in obj.Shape.SubShapes[0].Edges]
    t.check(len(got) == len(tips) and max((a - b).Length for a, b in zip(got, tips)) < 1e-9,
            f"reopened: the stored comb has the same {len(got)} teeth")
    obj.touch()
    doc.recompute()
    again = _numbers(obj)
    t.check(not obj.Shape.isNull() and all(abs(again[n] - want[n]) <= 1e-12 * max(1.0, abs(want[n])) for n in want),
            f"reopened and recomputed: the same numbers ({again})")
    Gui.SendMsgToActiveView("ViewFit")
    t.shot("comb_object_03_reopened", "the saved document reopened: the comb object is there and visible")
    # a double click edits it: the panel starts at its settings, OK sets them in one undo step
    undo = doc.UndoCount
    t.user("double-click the comb", Gui.ActiveDocument.setEdit, obj, 0, kind="open")
    t.settle("edit panel")
    p = t.panel()
    dens = t.widget(QtGui.QSpinBox, "sketchwbCombDensity")
    t.check(p.edit_object is obj and dens.value() == 300, f"edit panel at the comb's density ({dens.value()})")
    t.set(t.widget(QtGui.QSlider, "sketchwbCombScale"), 25)
    t.set(dens, 80)
    t.settle("edit panel at x3.16, 80 teeth")
    t.click("ok")
    t.check(abs(obj.ScaleFactor - 10 ** 0.5) < 1e-9 and obj.Density == 80 and obj.TeethCount == 80
            and doc.UndoCount == undo + 1 and doc.UndoNames[0] == "Edit Curvature comb",
            f"edit OK: ScaleFactor {obj.ScaleFactor:.4g}, Density {obj.Density}, one undo step ({doc.UndoNames[:1]})")
    t.check(abs(obj.ScaleUsed / obj.AutomaticScale - 10 ** 0.5) < 1e-9, "the scale used is the factor on the "
            "automatic scale")
    t.shot("comb_object_04_edited", "the comb edited by a double click: scale x3.16, 80 teeth")
    App.closeDocument(doc.Name)
    t.process(3)


STEPS = [step_comb_object_panel_save_reopen]
