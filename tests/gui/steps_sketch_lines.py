"""GUI steps of Sketch stroke's lines-and-arcs output (run by tests/gui/gui_test.py).

A recorded rectangle and a recorded circle (../shared/data/strokes) are replayed
into the 3D view as in steps_sketch; with the output "Sketch: lines, arcs,
constraints" the panel lists the inferred constraints before OK, and the
sketch it writes is checked with Sketcher's own solver and a Pad.
"""

import os
import sys

import FreeCADGui as Gui

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from steps_sketch import _pad, _stroke, constraint_kinds, gl_widget, new_doc, open_panel, replay, screen_map  # noqa: E402


def _lines_panel(t):
    from freecad_sketchwb.gui.sketch_panel import RECOGNISED

    p = open_panel(t)
    t.user("output: lines, arcs, constraints", p.output.setCurrentIndex, RECOGNISED)
    t.check(p.recognise.box.isVisible(), "the lines-and-arcs settings and constraint list are shown")
    return p


def _draw(t, p, cls, rep=1):
    s = _stroke(cls, rep=rep)
    w = gl_widget()
    m = screen_map([s.xy], w)
    replay(t, w, m(s.xy), s.t)
    t.wait_until(lambda: p.idle and not p.recognise.stale() and len(p.recognise.results) == p.session.n_strokes,
                 f"the {cls} stroke read as lines and arcs")
    return p.recognise.results[-1] if p.recognise.results else None


def step_sketch_lines_rectangle(t):
    t.needs_shared(": it replays recorded strokes")
    import Part

    doc = new_doc(t, "SketchLines")
    before = t.doc_state(doc)
    p = _lines_panel(t)
    r = _draw(t, p, "rectangle")
    ok = r is not None and not isinstance(r, str)
    t.check(ok and r.counts() == {"line": 4}, f"the rectangle stroke is 4 lines ({r if not ok else r.counts()})")
    if not ok:
        t.click("cancel")
        return
    rows = [p.recognise.list.item(k).text().strip() for k in range(p.recognise.list.count())]
    t.say("constraint list: " + " | ".join(rows))
    n_axes = sum(c.type in ("horizontal", "vertical") for c in r.constraints)
    t.check(n_axes >= 2, f"at least two horizontal / vertical lines inferred ({n_axes})")
    t.check(t.doc_state(doc) == before, "panel open with a stroke: document unchanged")
    t.shot("sketch_lines_01_rectangle", "Sketch stroke, output lines and arcs: a replayed rectangle read as "
           "4 lines, the inferred constraints listed with check boxes before OK")
    # leave the first axis constraint out: unchecked rows do not go into the sketch
    first = next(j for j, c in enumerate(r.constraints) if c.type in ("horizontal", "vertical"))
    left_out = r.constraints[first].type.capitalize()
    p.recognise.set_checked(0, first, False)
    want = [c.type.capitalize() for j, c in enumerate(r.constraints) if j != first]
    t.click("ok")
    t.wait_until(lambda: not Gui.Control.activeDialog(), "OK closed the panel")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1 and after[1][0] == "Sketch stroke", f"one undo step ({after[1][:2]})")
    sk = doc.getObject("SketchStroke")
    t.check(sk is not None, "sketch SketchStroke created")
    if sk is None:
        return
    t.check(len(sk.Geometry) == 4 and all(isinstance(g, Part.LineSegment) for g in sk.Geometry),
            f"4 line segments ({[type(g).__name__ for g in sk.Geometry]})")
    kinds = constraint_kinds(sk)
    t.check(sorted(kinds) == sorted(want), f"the checked constraints, without one {left_out} ({kinds})")
    t.check(sk.solve() == 0, "Sketcher solves it: no conflicting or redundant constraints")
    pad = _pad(doc, sk)
    ok = pad.isValid() and pad.Shape.isValid() and len(pad.Shape.Solids) == 1 and len(pad.Shape.Faces) == 6
    t.check(ok, f"the 4 lines pad to a box-like solid ({len(pad.Shape.Faces)} faces)")
    Gui.SendMsgToActiveView("ViewFit")
    t.shot("sketch_lines_02_pad", "the rectangle sketch of 4 constrained lines, padded")


def step_sketch_lines_circle(t):
    t.needs_shared(": it replays recorded strokes")
    import Part

    doc = new_doc(t, "SketchCircle")
    p = _lines_panel(t)
    r = None
    for rep in (1, 2, 3):  # the first circle stroke may be drawn open; the rule is tested on many in pytest
        r = _draw(t, p, "circle", rep=rep)
        if r is not None and not isinstance(r, str) and r.counts() == {"circle": 1}:
            break
    t.check(r is not None and not isinstance(r, str) and r.counts() == {"circle": 1},
            f"a circle stroke is one circle ({None if r is None or isinstance(r, str) else r.counts()})")
    t.shot("sketch_lines_03_circle", "a replayed circle stroke read as one circle")
    # keep only the last stroke: the others are deleted as a user would
    while p.session.n_strokes > 1:
        p.select(0, None)
        p.delete_stroke()
        t.wait_until(lambda: p.idle and not p.recognise.stale(), "stroke deleted, strokes read again")
    t.click("ok")
    t.wait_until(lambda: not Gui.Control.activeDialog(), "OK closed the panel")
    sk = doc.getObject("SketchStroke")
    ok = sk is not None and len(sk.Geometry) == 1 and isinstance(sk.Geometry[0], Part.Circle)
    t.check(ok, f"the sketch holds one circle ({None if sk is None else [type(g).__name__ for g in sk.Geometry]})")
    if ok:
        t.check(sk.solve() == 0, "the circle sketch solves")


STEPS = [step_sketch_lines_rectangle, step_sketch_lines_circle]
