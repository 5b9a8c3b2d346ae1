"""GUI steps of the Sketch stroke and Curvature comb commands (run by tests/gui/gui_test.py).

Recorded strokes (../shared/data/strokes, ../shared/data/sketches) are replayed
as Qt mouse events on the 3D view's GL widget, in real time (the recorded
times), the way a mouse would send them: the stroke's pixels are mapped into
the middle of the view.  The checks look at the document the command makes.
"""

import os
import statistics
import time

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

HERE = os.path.dirname(os.path.abspath(__file__))
# $SKETCHWB_SHARED_DATA (when set, only it), else ../shared/data beside the checkout; the steps
# skip with a message when it is absent (t.needs_shared, as the pytest suite's shared_data fixture)
DATA = os.environ.get("SKETCHWB_SHARED_DATA") or os.path.join(
    os.path.dirname(os.path.dirname(os.path.dirname(HERE))), "shared", "data")
STROKES = os.path.join(DATA, "strokes", "dollar1-s02-s05.jsonl")
SKETCHES = os.path.join(DATA, "sketches")


# ------------------------------------------------------------------ helpers
def gl_widget():
    """The widget receiving the 3D view's mouse events (the GL viewport)."""
    view = Gui.ActiveDocument.ActiveView
    try:
        return view.graphicsView().viewport()
    except Exception:  # noqa: BLE001 - older API
        pass
    mw = Gui.getMainWindow()
    views = [v for v in mw.findChildren(QtGui.QGraphicsView) if v.isVisible()]
    return views[0].viewport()


def _stroke(cls, subject="s02", rep=1):
    from sketchwb_core.points_io import read_strokes

    for s in read_strokes(STROKES):
        if s.meta["class"] == cls and s.meta["subject"] == subject and s.meta["rep"] >= rep:
            return s
    raise AssertionError(f"no {cls} stroke of {subject}")


def screen_map(strokes, widget, fill=0.55):
    """A function mapping stroke pixels (y down) into the widget (y down), all strokes together."""
    import numpy as np

    P = np.vstack([s for s in strokes])
    lo, hi = P.min(axis=0), P.max(axis=0)
    w, h = widget.width(), widget.height()
    k = fill * min(w / max(hi[0] - lo[0], 1e-9), h / max(hi[1] - lo[1], 1e-9))
    mid = (lo + hi) / 2

    def f(xy):
        return np.c_[w / 2 + k * (xy[:, 0] - mid[0]), h / 2 + k * (xy[:, 1] - mid[1])]

    return f


def _mouse(widget, kind, x, y, button, buttons):
    ev = QtGui.QMouseEvent(kind, QtCore.QPointF(float(x), float(y)), button, buttons, QtCore.Qt.NoModifier)
    QtGui.QApplication.sendEvent(widget, ev)


def replay(t, widget, pix, times=None, speed=1.0):
    """Press, move through ``pix`` (widget pixels) at the recorded times, release."""
    L, N = QtCore.Qt.LeftButton, QtCore.Qt.NoButton
    t.act("stroke replayed into the view", "stroke")
    t.hb.resume()
    t0 = time.perf_counter()
    _mouse(widget, QtCore.QEvent.MouseMove, pix[0][0], pix[0][1], N, QtCore.Qt.NoButton)
    _mouse(widget, QtCore.QEvent.MouseButtonPress, pix[0][0], pix[0][1], L, L)
    for k in range(1, len(pix)):
        if times is not None:
            due = t0 + (times[k] - times[0]) / 1e3 / speed
            while time.perf_counter() < due:  # the event loop runs meanwhile (redraws, the heartbeat)
                QtGui.QApplication.processEvents()
                time.sleep(0.001)
        _mouse(widget, QtCore.QEvent.MouseMove, pix[k][0], pix[k][1], N, L)
    _mouse(widget, QtCore.QEvent.MouseButtonRelease, pix[-1][0], pix[-1][1], L, N)
    t.process(3)
    t.act("after the stroke")


def key(widget, k, text=""):
    for kind in (QtCore.QEvent.KeyPress, QtCore.QEvent.KeyRelease):
        QtGui.QApplication.sendEvent(widget, QtGui.QKeyEvent(kind, k, QtCore.Qt.NoModifier, text))
    t_process()


def t_process():
    for _ in range(3):
        QtGui.QApplication.processEvents()


def new_doc(t, name):
    doc = App.newDocument(name)
    t.process(5)
    Gui.ActiveDocument.ActiveView.viewTop()
    Gui.ActiveDocument.ActiveView.setCameraType("Orthographic")
    t.process(3)
    return doc


def open_panel(t):
    t.run_command("Sketchwb_SketchStroke")
    return t.panel()


def constraint_kinds(sk):
    return [c.Type for c in sk.Constraints]


def _pad(doc, sketch, body=None, length: float = 10):
    """Pad ``sketch`` by ``length`` in ``body`` (a new Body holding the sketch when None); recomputed."""
    if body is None:
        body = doc.addObject("PartDesign::Body", "Body")
        body.addObject(sketch)
    pad = body.newObject("PartDesign::Pad", "Pad")
    pad.Profile = sketch
    pad.Length = length
    doc.recompute()
    return pad


NARROW = 260


def narrow(t, p, what, width=NARROW):
    """Make the Combo View ``width`` px wide and check that the panel fits in it (nothing clipped
    on the right: the form's right edge inside the dock). Returns the width to restore."""
    combo = t.mw.findChild(QtGui.QDockWidget, "Combo View")
    if combo is None:
        t.check(False, "Combo View dock not found")
        return None
    old = combo.width()
    t.mw.resizeDocks([combo], [width], QtCore.Qt.Horizontal)
    t.process(10)
    right = p.form.mapTo(combo, QtCore.QPoint(p.form.width(), 0)).x()
    t.check(right <= combo.width(), f"{what}: the panel fits a {combo.width()} px Combo View "
            f"(its right edge at {right} px, minimum width {p.form.minimumSizeHint().width()} px)")
    return old


def restore_width(t, old):
    combo = t.mw.findChild(QtGui.QDockWidget, "Combo View")
    if combo is not None and old:
        t.mw.resizeDocks([combo], [old], QtCore.Qt.Horizontal)
        t.process(5)


def shoelace_of_sketch(sk, n=800):
    """Area enclosed by the sketch's geometry (OCC's evaluation, sketch coordinates), in geometry order."""
    import numpy as np

    P = []
    for g in sk.Geometry:
        a, b = g.FirstParameter, g.LastParameter
        P += [[v.x, v.y] for v in (g.value(a + (b - a) * k / (n - 1)) for k in range(n))]
    P = np.array(P)
    x, y = P[:, 0], P[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def pieces(xy, t, n):
    """n pieces of a stroke; each after the first starts one sample after the cut."""
    cuts = [int(round(len(xy) * k / n)) for k in range(n + 1)]
    return [(xy[a + (1 if a else 0):b], t[a + (1 if a else 0):b]) for a, b in zip(cuts[:-1], cuts[1:])]


# --------------------------------------------------------------------- steps
def step_sketch_rectangle_pads(t):
    t.needs_shared(": it replays recorded strokes")
    import numpy as np

    doc = t.sketch_doc = new_doc(t, "SketchStroke")
    t.check(Gui.isCommandActive("Sketchwb_SketchStroke"), "Sketch stroke active with an empty selection")
    before = t.doc_state(doc)
    p = open_panel(t)
    t.say(f"drawing plane: {p.plane.description}, normal {p.plane.n.tolist()}")
    t.check(np.allclose(np.abs(p.plane.n), [0, 0, 1]), f"top view, nothing selected: the XY plane ({p.plane.description})")
    w = gl_widget()
    s = _stroke("rectangle")
    m = screen_map([s.xy], w)
    replay(t, w, m(s.xy), s.t)
    sess = p.session
    t.check(sess.n_strokes == 1, f"one stroke recorded ({sess.n_strokes})")
    if sess.n_strokes:
        n_pts = sess.model(0).raw.shape[0]
        t.check(n_pts >= 0.9 * len(s.xy), f"the stroke got {n_pts} of {len(s.xy)} replayed samples")
        t.check(sess.closed(0), "rectangle stroke closed (end snapped to start)")
        t.check(sess.state(0).n_segments == 4, f"rectangle: 4 segments ({sess.state(0).n_segments})")
        t.say(f"measured: rectangle stroke ({n_pts} samples) end -> segments shown {p.last_stroke_ms:.0f} ms")
    t.check(t.doc_state(doc) == before, "panel open with a stroke: document unchanged")
    old = narrow(t, p, "Sketch stroke")
    t.shot("sketch_01_rectangle", f"Sketch stroke in a {NARROW} px Combo View: a replayed $1 rectangle (grey), "
           "its 4 segments (blue), 3 proposed points (red); short list rows, wrapped labels")
    restore_width(t, old)
    p.select(0, None)
    p.set_level(2.0)
    t.click("ok")
    t.check(not Gui.Control.activeDialog(), "OK closed the Sketch stroke panel")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1 and after[1][0] == "Sketch stroke", f"one undo step ({after[1][:2]})")
    sk = doc.getObject("SketchStroke")
    t.check(sk is not None, "sketch SketchStroke created")
    if sk is None:
        return
    t.check(len(sk.Geometry) == 4, f"4 B-spline geometries ({len(sk.Geometry)})")
    t.check(all(type(g).__name__ == "BSplineCurve" for g in sk.Geometry), "geometry is B-splines")
    t.check(constraint_kinds(sk) == ["Coincident"] * 4, f"3 join + 1 closing coincident ({constraint_kinds(sk)})")
    t.check(sk.solve() == 0, "sketch solves (solve() == 0)")
    pad = _pad(doc, sk)
    ok = pad.isValid() and pad.Shape.isValid() and len(pad.Shape.Solids) == 1 and pad.Shape.Volume > 0
    t.check(ok, f"the closed stroke pads to a valid solid (volume {pad.Shape.Volume:.1f})")
    Gui.SendMsgToActiveView("ViewFit")
    Gui.ActiveDocument.ActiveView.viewIsometric()
    t.shot("sketch_02_pad", "the rectangle stroke's sketch padded in Part Design")
    Gui.ActiveDocument.ActiveView.viewTop()
    doc.undo()  # the Pad and Body stay; nothing else to check here


def step_sketch_edit_keys_undo_c1(t):
    t.needs_shared(": it replays recorded strokes")
    import numpy as np

    doc = new_doc(t, "SketchEdit")
    before = t.doc_state(doc)
    p = open_panel(t)
    w = gl_widget()
    s = _stroke("star")
    m = screen_map([s.xy], w)
    replay(t, w, m(s.xy), s.t)
    sess = p.session
    if not t.check(sess.n_strokes == 1, "star stroke recorded"):
        t.click("cancel")
        return
    n = sess.state(0).n_segments
    t.check(n == 5, f"star: 5 segments ({n})")
    p.select(0, 1)
    L0 = sess.level(0, 1)
    w.setFocus()
    key(w, QtCore.Qt.Key_Minus, "-")
    t.check(abs(sess.level(0, 1) - (L0 - 0.25)) < 1e-9, f"key '-' in the view: segment 2 coarser ({L0} -> {sess.level(0, 1)})")
    t.widget(QtGui.QPushButton, "sketchwbCoarser").click()
    t.check(abs(sess.level(0, 1) - (L0 - 0.5)) < 1e-9, f"Coarser button: coarser again ({sess.level(0, 1)})")
    key(w, QtCore.Qt.Key_Plus, "+")
    plus = abs(sess.level(0, 1) - (L0 - 0.25)) < 1e-9
    if not plus:  # '+' is Shift+'=' on a US keyboard: Coin may name it EQUAL
        key(w, QtCore.Qt.Key_Equal, "=")
    t.check(abs(sess.level(0, 1) - (L0 - 0.25)) < 1e-9, f"key '+' (or '=') in the view: finer (plus key: {plus})")
    for _ in range(3):
        key(w, QtCore.Qt.Key_Z, "z")
    t.check(abs(sess.level(0, 1) - L0) < 1e-9, "Z three times: undo back to the first level")
    key(w, QtCore.Qt.Key_Y, "y")
    t.check(abs(sess.level(0, 1) - (L0 - 0.25)) < 1e-9, "Y: redo")
    slider = t.widget(QtGui.QSlider, "sketchwbSegmentLevel")
    slider.setValue(100)
    t.check(abs(sess.level(0, 1) - 1.0) < 1e-9, "segment slider sets level 1.00")
    p.select(0, None)
    t.widget(QtGui.QSlider, "sketchwbStrokeLevel").setValue(250)
    t.check(all(abs(L - min(2.5, f)) < 1e-9 for L, f in zip(sess.state(0).levels, sess.model(0).finest_levels(sess.state(0).params))),
            f"stroke slider: every segment at 2.5 ({sess.state(0).levels})")
    combo = t.widget(QtGui.QComboBox, "sketchwbSegmentContinuity")
    for i in range(n):
        p.select(0, i)
        combo.setCurrentIndex(combo.findText("C1"))
    t.check(sess.state(0).continuity == ("C1",) * n, "C1 chosen for every segment")
    steps = sess.history_length
    t.check(steps >= 8, f"{steps} editing steps in the history")
    t.check(t.doc_state(doc) == before, "editing changed nothing in the document")
    t.shot("sketch_03_star_c1", "Sketch stroke: star at level 2.5, all segments C1 (tangent joins), segment 5 selected")
    t.click("ok")
    sk = doc.getObject("SketchStroke")
    t.check(sk is not None and len(sk.Geometry) == n, "star sketch created with one geometry per segment")
    if sk is not None:
        kinds = constraint_kinds(sk)
        want = ["Tangent"] * (n - 1) + (["Coincident"] if sess.closed(0) else [])
        t.check(kinds == want, f"tangent constraints at the C1 joins ({kinds})")
        t.check(sk.solve() == 0, "star sketch solves")
        # solving moved nothing: the geometry is what the panel showed
        curves = sess.curves(0)
        dev = max(float(np.max(np.abs(np.array([[q.x, q.y] for q in g.getPoles()]) - c.poles)))
                  for g, c in zip(sk.Geometry, curves))
        t.check(dev < 1e-6, f"solver kept the geometry (max pole change {dev:.2g})")
    # Cancel: the document as it was
    state = t.doc_state(doc)
    p = open_panel(t)
    replay(t, w, m(s.xy), None)
    t.check(p.session.n_strokes == 1, "a stroke drawn before Cancel")
    t.click("cancel")
    t.check(t.doc_state(doc) == state and not Gui.Control.activeDialog(), "Cancel left the document unchanged")
    sg = Gui.ActiveDocument.ActiveView.getSceneGraph()
    names = [sg.getChild(i).getName() for i in range(sg.getNumChildren())]
    t.check(not any(str(nm).startswith("Sketchwb") for nm in names), "overlays removed on Cancel")


def step_sketch_scap_several_strokes_escape(t):
    t.needs_shared(": it replays recorded strokes")
    import numpy as np

    from sketchwb_core.sketch_io import read_scap

    doc = new_doc(t, "SketchScap")
    sk_data = read_scap(os.path.join(SKETCHES, "handdrawn_SA_cluster.scap"))
    p = open_panel(t)
    w = gl_widget()
    m = screen_map([s.xy for s in sk_data.strokes], w, fill=0.7)
    for s in sk_data.strokes:
        pix = m(s.xy)
        times = 8.0 * np.arange(len(pix))  # the file has no times: 125 samples a second
        replay(t, w, pix, times)
    sess = p.session
    t.check(sess.n_strokes == len(sk_data.strokes), f"{len(sk_data.strokes)} strokes in a row ({sess.n_strokes})")
    n_seg = sum(sess.state(k).n_segments for k in range(sess.n_strokes))
    t.shot("sketch_04_scap", f"Sketch stroke: the {len(sk_data.strokes)} strokes of handdrawn.scap replayed, "
           f"{n_seg} segments")
    t.say("measured: stroke end -> segments shown (ms): " + " ".join(f"{x:.0f}" for x in p.stroke_ms))
    # a long stroke: every stroke of baobab.scap's biggest cluster end to end (one pen path)
    bao = read_scap(os.path.join(SKETCHES, "baobab.scap"))
    cl = max(bao.clusters().values(), key=lambda v: sum(len(s.xy) for s in v))
    path = np.vstack([s.xy for s in cl])
    mb = screen_map([path], w, fill=0.7)
    replay(t, w, mb(path), None)
    if sess.n_strokes == len(sk_data.strokes) + 1:
        t.say(f"measured: long stroke ({sess.model(sess.n_strokes - 1).raw.shape[0]} samples) end -> segments shown "
              f"{p.last_stroke_ms:.0f} ms")
        sess.undo()  # not wanted in the sketch
        p.update_view()
    w.setFocus()
    key(w, QtCore.Qt.Key_Escape)
    t.wait_until(lambda: not Gui.Control.activeDialog(), "Escape: the Sketch stroke panel closed", 30.0)
    t.check(not Gui.Control.activeDialog(), "Escape in the view ended the command")
    sk = doc.getObject("SketchStroke")
    t.check(sk is not None and len(sk.Geometry) == n_seg, f"Escape committed every stroke: {n_seg} geometries")
    if sk is not None:
        t.check(sk.solve() == 0, "several-stroke sketch solves")
        t.sketch_for_comb = sk


def step_sketch_on_face(t):
    t.needs_shared(": it replays recorded strokes")
    import numpy as np

    doc = new_doc(t, "SketchFace")
    box = doc.addObject("Part::Box", "Box")
    box.Length, box.Width, box.Height = 60, 40, 12
    doc.recompute()
    Gui.SendMsgToActiveView("ViewFit")
    t.process(3)
    t.select(box, "Face6")  # the top face, z = 12
    p = open_panel(t)
    t.check(abs(p.plane.o[2] - 12) < 1e-9 and np.allclose(p.plane.n, [0, 0, 1]), f"plane of the top face ({p.plane.description})")
    w = gl_widget()
    s = _stroke("circle")
    m = screen_map([s.xy], w, fill=0.3)
    replay(t, w, m(s.xy), s.t)
    t.check(p.session.n_strokes == 1, f"stroke drawn over the face recorded ({p.session.n_strokes}; "
            "the Qt filter takes the press before the selection)")
    t.widget(QtGui.QComboBox, "sketchwbStrokeOutput").setCurrentIndex(1)  # Part wires
    t.click("ok")
    objs = [o for o in doc.Objects if o.Name.startswith("SketchStroke")]
    t.check(len(objs) == 1 and objs[0].TypeId == "Part::Feature", "Part wire output")
    if objs:
        bb = objs[0].Shape.BoundBox
        t.check(abs(bb.ZMin - 12) < 1e-6 and abs(bb.ZMax - 12) < 1e-6, f"the wire lies on the face (z {bb.ZMin:.6g}..{bb.ZMax:.6g})")
    t.shot("sketch_05_face", "a circle stroke drawn on the box's top face, output as a Part wire")
    t.select(box, "Edge1")
    t.clear_report()
    t.run_command("Sketchwb_SketchStroke")
    text = t.report_text()
    t.check("select a sketch, a planar face, or nothing" in text and not Gui.Control.activeDialog(),
            f"an edge selected: the report view says what to select ({text.strip()[-120:]!r})")


def step_curvature_comb(t):
    t.needs_shared(": the comb is drawn on the sketch replayed from it")
    sk = getattr(t, "sketch_for_comb", None)
    if sk is None:
        t.check(False, "no sketch for the comb (an earlier step failed)")
        return
    doc = sk.Document
    App.setActiveDocument(doc.Name)
    Gui.ActiveDocument = Gui.getDocument(doc.Name)
    Gui.SendMsgToActiveView("ViewFit")
    before = t.doc_state(doc)
    t.select(sk)
    t.check(Gui.isCommandActive("Sketchwb_CurvatureComb"), "Curvature comb active with a sketch selected")
    t.run_command("Sketchwb_CurvatureComb")
    p = t.panel()
    import numpy as np

    n_edges = len(sk.Shape.Edges)
    # the default: over the curved teeth (equally spaced in arc length, all edges), the smaller of the
    # 90th-percentile tooth and 5 x the median tooth is 1/5 of the selection's bounding-box diagonal
    # (OCC's optimal box of the sketch's shape)
    lengths = np.concatenate([np.linalg.norm(c.tips - c.base, axis=1) for c in p.combs])
    steps = np.concatenate([np.full(len(c.base), c.arc_length[-1] / len(c.base)) for c in p.combs])
    bb = sk.Shape.optimalBoundingBox() if hasattr(sk.Shape, "optimalBoundingBox") else sk.Shape.BoundBox
    diag = bb.DiagonalLength
    curved = lengths > 1e-9 * diag
    o = np.argsort(lengths[curved])
    cw = np.cumsum(steps[curved][o])
    q90, q50 = (lengths[curved][o][np.searchsorted(cw, q * cw[-1])] for q in (0.9, 0.5))
    ref = min(q90, 5 * q50)
    t.check(abs(ref / (0.2 * diag) - 1) < 0.05, f"default comb: reference tooth min(q90 {q90:.3g}, 5 x median "
            f"{q50:.3g}) mm = 1/5 of the diagonal {diag:.3g} mm ({ref / diag:.1%})")
    t.say(f"measured: default comb longest tooth {lengths.max():.3g} mm, 90th percentile {q90:.3g} mm, median "
          f"{q50:.3g} mm, selection diagonal {diag:.3g} mm")
    info = t.widget(QtGui.QLabel, "sketchwbCombInfo").text()
    t.check("20%" in info and "mm\u00b2" not in info, f"the comb panel states the scale in words ({info!r})")
    t.check(p.overlay.n_teeth == 100 * n_edges, f"100 teeth per edge ({p.overlay.n_teeth} for {n_edges} edges)")
    dens = t.widget(QtGui.QSpinBox, "sketchwbCombDensity")
    dens.setValue(40)
    t.settle("comb at 40 teeth")
    t.check(p.overlay.n_teeth == 40 * n_edges, "density 40: the overlay follows")
    scale = t.widget(QtGui.QSlider, "sketchwbCombScale")
    times = []
    for v in range(0, 60, 5):
        t.set(scale, v)
        t.settle(f"comb at scale {v}")
        times.append(p.last_update_ms)
    t.check(abs(p.factor - 10 ** (55 / 50)) < 1e-9, f"scale factor x{p.factor:.3g}")
    t.say(f"measured: comb update ({n_edges} edges x 40 teeth) median {statistics.median(times):.1f} ms")
    plot = t.widget(QtGui.QLabel, "sketchwbCurvaturePlot")
    t.check(plot.pixmap() is not None and not plot.pixmap().isNull(), "curvature plot shown (matplotlib)")
    scale.setValue(0)
    t.settle("comb at scale 0")
    old = narrow(t, p, "Curvature comb")
    t.shot("sketch_06_comb", f"Curvature comb at the default scale (longest teeth 1/5 of the size) on the handdrawn "
           f"sketch, 40 teeth per edge, and the curvature plot, in a {NARROW} px Combo View")
    restore_width(t, old)
    with open(os.path.join(os.environ.get("SKETCHWB_SCREENSHOTS", "/tmp"), "sketch_07_plot.png"), "wb") as f:
        f.write(p.plot_png)
    t.click("cancel")
    t.check(not Gui.Control.activeDialog(), "Cancel ended the comb panel")
    t.check(t.doc_state(doc) == before, "Cancel: the comb left nothing in the document")


def step_sketch_joined_strokes(t):
    """A rectangle drawn as 3 strokes one after another (a $1 rectangle cut in 3, each piece starting one
    sample after the cut): the ends snap, one closed profile that pads."""
    t.needs_shared(": it replays recorded strokes")
    import numpy as np

    doc = new_doc(t, "SketchJoin")
    p = open_panel(t)
    w = gl_widget()
    s = _stroke("rectangle")
    m = screen_map([s.xy], w)
    pcs = pieces(s.xy, s.t, 3)
    for xy, ts in pcs:
        replay(t, w, m(xy), ts)
    sess = p.session
    t.check(sess.n_strokes == 3, f"3 strokes recorded ({sess.n_strokes})")
    joins = sess.joins()
    t.check(sorted(joins) == [(1, "start", 0, "end"), (2, "end", 0, "start"), (2, "start", 1, "end")],
            f"each stroke's start snapped onto the previous end, the last end onto the first start ({joins})")
    gaps = [float(np.linalg.norm(sess.curves(k)[-1].poles[-1] - sess.curves((k + 1) % 3)[0].poles[0])) for k in range(3)]
    t.check(max(gaps) == 0.0, f"joined ends are the same points (gaps {gaps})")
    raw = [float(np.linalg.norm(sess.model(k).raw[-1] - sess.model((k + 1) % 3).raw[0])) for k in range(3)]
    t.say("measured: replayed gaps between the pieces' raw ends (model units): " + " ".join(f"{g:.2f}" for g in raw))
    t.shot("sketch_08_joined", "three strokes drawn one after another round a rectangle, their ends snapped together")
    t.click("ok")
    sk = doc.getObject("SketchStroke")
    if not t.check(sk is not None, "sketch created from the joined strokes"):
        return
    n_inner = sum(sess.state(k).n_segments - 1 for k in range(3))
    kinds = constraint_kinds(sk)
    t.check(kinds.count("Coincident") == n_inner + 3, f"{n_inner} joins inside strokes + 3 between them ({kinds})")
    t.check(sk.solve() == 0 and len(sk.Shape.Wires) == 1 and sk.Shape.Wires[0].isClosed(),
            "the sketch solves and is one closed wire")
    pad = _pad(doc, sk)
    area = shoelace_of_sketch(sk)
    ok = pad.isValid() and pad.Shape.isValid() and abs(pad.Shape.Volume / (10 * area) - 1) < 1e-3
    t.check(ok, f"the joined strokes pad: volume {pad.Shape.Volume:.1f} = 10 x shoelace area {area:.1f}")


def _base_body(doc):
    import Part
    import Sketcher

    body = doc.addObject("PartDesign::Body", "Body")
    base = body.newObject("Sketcher::SketchObject", "Base")
    V = App.Vector
    P = [V(-30, -20, 0), V(30, -20, 0), V(30, 20, 0), V(-30, 20, 0)]
    for i in range(4):
        base.addGeometry(Part.LineSegment(P[i], P[(i + 1) % 4]), False)
    base.addConstraint([Sketcher.Constraint("Coincident", i, 2, (i + 1) % 4, 1) for i in range(4)])
    return body, _pad(doc, base, body)


def step_sketch_on_pad_face_in_body(t):
    """Part Design: a face of a Pad selected, the Body active -> the new sketch is inside the Body,
    attached to that face (FlatFace), and pockets at once."""
    t.needs_shared(": it replays recorded strokes")
    doc = new_doc(t, "SketchBody")
    body, pad = _base_body(doc)
    Gui.ActiveDocument.ActiveView.setActiveObject("pdbody", body)
    Gui.SendMsgToActiveView("ViewFit")
    t.process(3)
    top = next(f"Face{i}" for i, f in enumerate(pad.Shape.Faces, 1)
               if abs(f.CenterOfMass.z - 10) < 1e-9 and f.normalAt(0, 0).z > 0.99)
    t.select(pad, top)
    p = open_panel(t)
    text = t.widget(QtGui.QLabel, "sketchwbStrokeTarget").text()
    t.check(f"in {body.Label}" in text and f"attached to {pad.Label}.{top}" in text, f"the panel says where OK puts it ({text!r})")
    old = narrow(t, p, "Sketch stroke on a face")
    w = gl_widget()
    s = _stroke("rectangle", rep=2)
    m = screen_map([s.xy], w, fill=0.3)
    replay(t, w, m(s.xy), s.t)
    t.check(p.session.n_strokes == 1 and p.session.closed(0), "a closed stroke drawn on the pad's top face")
    t.click("ok")
    restore_width(t, old)
    sks = [o for o in body.Group if o.Name.startswith("SketchStroke")]
    if not t.check(len(sks) == 1, f"the new sketch is inside the active Body ({[o.Name for o in body.Group]})"):
        return
    sk = sks[0]
    sup = sk.AttachmentSupport if hasattr(sk, "AttachmentSupport") else sk.Support
    t.check([(o.Name, tuple(x)) for o, x in sup] == [(pad.Name, (top,))] and sk.MapMode == "FlatFace",
            f"attached to {pad.Name}.{top}, FlatFace ({[(o.Name, x) for o, x in sup]}, {sk.MapMode})")
    t.check(abs(sk.getGlobalPlacement().Base.z - 10) < 1e-7, "the sketch lies on the face (z = 10)")
    area = shoelace_of_sketch(sk)
    pocket = body.newObject("PartDesign::Pocket", "Pocket")
    pocket.Profile = sk
    pocket.Length = 4
    doc.recompute()
    want = 60 * 40 * 10 - 4 * area
    ok = pocket.isValid() and pocket.Shape.isValid() and abs(pocket.Shape.Volume - want) < 1e-4 * want
    t.check(ok, f"pocket 4 mm deep: volume {pocket.Shape.Volume:.1f} = 24000 - 4 x {area:.1f}")
    pad.Length = 15
    doc.recompute()
    want = 60 * 40 * 15 - 4 * area
    t.check(pocket.isValid() and abs(pocket.Shape.Volume - want) < 1e-4 * want and
            abs(sk.getGlobalPlacement().Base.z - 15) < 1e-7, "pad made 15 mm: the attached sketch and pocket follow")
    Gui.ActiveDocument.ActiveView.viewIsometric()
    Gui.SendMsgToActiveView("ViewFit")
    t.shot("sketch_09_pocket", "a rectangle stroke drawn on the top face of a Pad: attached sketch in the Body, pocketed")
    Gui.ActiveDocument.ActiveView.viewTop()


STEPS = [step_sketch_rectangle_pads, step_sketch_edit_keys_undo_c1, step_sketch_scap_several_strokes_escape,
         step_sketch_on_face, step_curvature_comb, step_sketch_joined_strokes, step_sketch_on_pad_face_in_body]
