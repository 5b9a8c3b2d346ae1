"""GUI steps of bad property values and of the Import strokes command (run by gui_test.py).

A bad value put into a computed object's property (a Smooth level above the
finest, a Segment corner angle above 180 degrees) and a recompute give one line
in the report view, no traceback, and the object keeps its value and shape.
The Import strokes command's import (``import_into``, what it runs after its file
dialog) reads a bundled example and a real sketch of the shared data into one
object a stroke in one undo step; Fit and Segment open on an imported stroke,
Segment's threshold reading in degrees in its spin box and its label; a bad file
gives one line and changes nothing.  Imported coordinates are compared with the
file parsed here with :mod:`json`.
"""

import json
import os
import re

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DATA = os.path.join(ROOT, "tests", "freecad", "data")
CTX = {}


def _report_lines(t):
    """The report view's lines, without the time stamp the report view may put before each."""
    return [re.sub(r"^\d\d:\d\d:\d\d(\.\d+)?\s+", "", ln) for ln in t.report_text().splitlines() if ln.strip()]


def _poles(obj):
    return [tuple(p) for p in obj.Shape.Edge1.Curve.getPoles()]


def _panel(cls_name):
    from freecad_sketchwb.gui.panel_base import open_panels

    mine = [p for p in open_panels() if type(p).__name__ == cls_name]
    if len(mine) != 1:
        raise AssertionError(f"expected one open {cls_name}, found {len(mine)}")
    return mine[0]


def step_pi_bad_property_value(t):
    import numpy as np

    from sketchwb_core.bspline import BSplineCurve, uniform_knots

    from freecad_sketchwb.fcbridge import curves as pb
    from freecad_sketchwb.features import segment as seg_mod
    from freecad_sketchwb.features import smooth as smooth_mod

    doc = App.newDocument("BadValues")
    t.process(5)
    rng = np.random.default_rng(1)
    u = np.linspace(0.0, 1.0, 2**4 + 3)
    P = np.c_[40 * u, 8 * np.sin(2 * np.pi * u)] + 0.3 * rng.standard_normal((u.size, 2))
    src = doc.addObject("Part::Feature", "Wavy")
    src.Shape = pb.to_edge(BSplineCurve(3, uniform_knots(2**4), P))
    sm = smooth_mod.make_smooth(src, 2.5, "C0", doc=doc)
    seg = seg_mod.make_segment(src, doc=doc)
    doc.recompute()
    Gui.SendMsgToActiveView("ViewFit")
    t.check(sm.isValid() and seg.isValid(), "Smooth and Segment computed")
    before = _poles(sm)
    Gui.Selection.clearSelection()
    Gui.Selection.addSelection(sm)
    t.clear_report()
    sm.Level = 99  # what the property editor sets when 99 is typed into Level
    doc.recompute()
    t.process(3)
    lines = _report_lines(t)
    t.check(len(lines) == 1 and lines[0].startswith("sketchwb Smooth: level must be") and "Traceback" not in lines[0],
            f"Level 99: one line in the report view: {lines}")
    t.check(sm.Level == 2.5 and _poles(sm) == before and sm.isValid(),
            f"the Smooth kept Level 2.5 and its shape (Level {sm.Level})")
    t.shot("pi_01_bad_level_one_line", "Level 99 typed on a Smooth: one red line in the report view, "
           "Level back at 2.5, the curve unchanged")
    t.clear_report()
    edges = [e.Length for e in seg.Shape.Edges]
    seg.CornerAngle = 300
    doc.recompute()
    t.process(3)
    lines = _report_lines(t)
    t.check(len(lines) == 1 and lines[0].startswith("sketchwb Segment: ") and "degrees" in lines[0]
            and "Traceback" not in lines[0], f"CornerAngle 300: one line: {lines}")
    t.check(abs(seg.CornerAngle.getValueAs("deg") - 40.0) < 1e-12 and [e.Length for e in seg.Shape.Edges] == edges,
            "the Segment kept 40 degrees and its edges")
    Gui.Selection.clearSelection()
    App.closeDocument(doc.Name)
    t.process(3)


def step_pi_import_bundled(t):
    import numpy as np

    from freecad_sketchwb.gui.import_command import TRANSACTION, import_into

    path = os.path.join(DATA, "import_two_strokes.jsonl")
    with open(path) as f:
        want = [np.array([p[:2] for p in json.loads(line)["points"]]) for line in f if line.strip()]
    doc = App.newDocument("Imported")
    t.process(5)
    before = t.doc_state(doc)
    t.check(Gui.isCommandActive("Sketchwb_ImportStrokes"), "Import strokes is active")
    t.clear_report()
    objs = import_into(path, doc)
    t.process(3)
    after = t.doc_state(doc)
    t.check(len(objs) == len(want) and after[2] == before[2] + 1 and after[1][0] == TRANSACTION,
            f"{len(objs)} objects in one undo step {after[1][:1]}")
    same = all(np.array_equal(np.array([[v.Point.x, v.Point.y] for v in o.Shape.OrderedVertexes]), W)
               for o, W in zip(objs, want))
    t.check(same, "imported vertices = the file's numbers (parsed with json)")
    t.check(any("sketchwb Import strokes: 2 objects" in ln for ln in _report_lines(t)), "report: 2 objects")
    Gui.SendMsgToActiveView("ViewFit")
    # Segment on the imported L: threshold in degrees in spin box and label
    t.select(objs[0])
    t.check(Gui.isCommandActive("Sketchwb_Segment"), "Segment active on the imported stroke")
    t.run_command("Sketchwb_Segment")
    t.settle("Segment proposal on the imported stroke")
    panel = _panel("SegmentTaskPanel")
    spin = t.widget(QtGui.QDoubleSpinBox, "sketchwbSegmentThreshold")
    label = panel.threshold_label.text()
    t.check(abs(spin.value() - 40.0) < 1e-9 and spin.suffix().strip() == "deg" and "40.0 degrees" in label,
            f"threshold in degrees: spin {spin.value()} {spin.suffix()!r}, label {label!r}")
    t.check(panel.list.count() == 1, f"one corner proposed on the L ({panel.list.count()})")
    t.shot("pi_02_segment_on_import", "Segment panel on an imported L stroke: threshold 40.0 deg in the spin box "
           "and the label, one corner proposed")
    t.click("cancel")
    t.check(not Gui.Control.activeDialog(), "Segment panel closed")
    t.select(objs[1])
    t.run_command("Sketchwb_Fit")
    t.settle("Fit on the imported arc")
    t.check(Gui.Control.activeDialog() is not None, "Fit opened its panel on the imported arc")
    t.click("cancel")
    Gui.Selection.clearSelection()
    t.check(t.doc_state(doc) == after, "the two Cancels changed nothing")
    # a bad file: one line, nothing added
    bad = os.path.join(App.getUserAppDataDir(), "bad_strokes.jsonl")
    with open(bad, "w") as f:
        f.write('{"points": [[0, 0, 0], [1, 1, 5]]}\n{"points": [[0, 0, 0], [NaN, 1, 5]]}\n')
    t.clear_report()
    t.check(import_into(bad, doc) == [], "a bad file imports nothing")
    t.process(3)
    lines = _report_lines(t)
    t.check(len(lines) == 1 and bad in lines[0] and "line 2" in lines[0] and "Traceback" not in lines[0],
            f"bad file: one line naming it and its line 2: {lines}")
    t.check(t.doc_state(doc) == after, "a bad file changed nothing")
    CTX["doc"] = doc


def step_pi_import_shared_sketch(t):
    import numpy as np

    from freecad_sketchwb.gui.import_command import import_into

    shared = t.needs_shared(" (the .scap sketch)")
    path = os.path.join(shared, "sketches", "handdrawn_SA_cluster.scap")
    if not os.path.exists(path):
        t.skip(f"{path} missing")
    doc = CTX.get("doc") or App.newDocument("Imported")
    for o in list(doc.Objects):
        o.Visibility = False
    objs = import_into(path, doc)
    t.process(3)
    strokes, cur = [], None
    with open(path) as f:
        for raw in f:
            line = raw.strip()
            if line == "{":
                cur = []
            elif line == "}":
                strokes.append(np.array(cur))
                cur = None
            elif cur is not None and line and line[0] not in "#@":
                cur.append([float(v) for v in line.split()[:2]])
    drawn = [W for W in strokes if np.unique(W, axis=0).shape[0] >= 2]
    t.check(len(objs) == len(drawn), f"one object a stroke: {len(objs)} of {len(strokes)} strokes")
    W = drawn[0]
    W = W[np.r_[True, np.any(W[1:] != W[:-1], axis=1)]]
    got = np.array([[v.Point.x, v.Point.y] for v in objs[0].Shape.OrderedVertexes])
    t.check(np.array_equal(got, W), "first stroke's vertices = the file's numbers")
    Gui.ActiveDocument.ActiveView.viewTop()
    Gui.SendMsgToActiveView("ViewFit")
    t.shot("pi_03_imported_scap", f"handdrawn_SA_cluster.scap imported: {len(objs)} strokes as polylines "
           "(y grows downwards in the file: the drawing is mirrored in the top view)")
    App.closeDocument(doc.Name)
    t.process(3)


STEPS = [step_pi_bad_property_value, step_pi_import_bundled, step_pi_import_shared_sketch]
