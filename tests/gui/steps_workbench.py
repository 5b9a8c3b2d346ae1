"""GUI steps of the Segment, Smooth segment and Remove knots commands (run by gui_test.py).

Each step drives a command through its task panel the way a user would (the
selection, the widgets by object name, OK / Cancel) and checks the document
after it: one undo step, Cancel leaves objects and undo stack as they were,
the source edge untouched.  Geometry is checked against OpenCASCADE's own
evaluation (``valueAt``, ``tangentAt``, ``distToShape``); the live updates
(segmentation threshold, segment level, knot-removal readout) are timed and
printed as ``measured:`` lines.
"""

import math
import statistics
import time

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

CTX = {}


def _vec(p):
    return (p.x, p.y, p.z)


def _dist(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(_vec(a), _vec(b))))


def _poles(obj):
    return [tuple(p) for p in obj.Shape.Edge1.Curve.getPoles()]


def _zigzag():
    import numpy as np

    from sketchwb_core.bspline import BSplineCurve, uniform_knots

    rng = np.random.default_rng(3)
    m = 2**6 + 3
    u = np.linspace(0.0, 1.0, m)
    x = np.interp(u, [0, 1 / 3, 2 / 3, 1], [0, 20, 20, 40])
    y = np.interp(u, [0, 1 / 3, 2 / 3, 1], [0, 0, 20, 20])
    return BSplineCurve(3, uniform_knots(2**6), np.c_[x, y] + 0.1 * rng.standard_normal((m, 2)))


def _panel(t, cls_name):
    """The open panel of this class (panels other steps may have left are ignored)."""
    from freecad_sketchwb.gui.panel_base import open_panels

    mine = [p for p in open_panels() if type(p).__name__ == cls_name]
    if len(mine) != 1:
        raise AssertionError(f"expected one open {cls_name}, found {len(mine)}")
    return mine[0]


def _open(t, obj, sub, command, cls_name, what=None):
    """Select ``obj.sub``, run ``command``, clear the selection; the panel it opened
    (``what``: check that panel and one preview are up, as "<what> panel and preview opened")."""
    t.select(obj, sub)
    t.run_command(command)
    if what:
        t.check(Gui.Control.activeDialog() and t.previews() == 1, f"{what} panel and preview opened")
    Gui.Selection.clearSelection()
    return _panel(t, cls_name)


def _ok_and_wait(t, panel, timeout_s=120.0):
    """OK, then the event loop until the panel has closed (a Remove knots OK
    pressed during a run commits when the run ends)."""
    t.click("ok")
    t.wait_until(lambda: panel.closed, f"{type(panel).__name__}: OK committed", timeout_s)
    t.settle()
    t.check(panel.closed, f"{type(panel).__name__} closed after OK")


def _idle(t, panel, hurry=True, what="Remove knots readout current"):
    """The event loop until the panel's readout shows the current inputs (``hurry``: a
    debounced run starts at once); the time it took is logged."""
    return t.wait_until(lambda: (hurry and panel.hurry()) or not panel.busy, what)


def _zoom(t, steps):
    """Fit the view, then zoom in ``steps`` times about its centre (the middle of the zig-zag)."""
    Gui.SendMsgToActiveView("ViewFit")
    view = Gui.ActiveDocument.ActiveView
    for _ in range(steps):
        view.zoomIn()
    t.process(3)


def step_wb_scene(t):
    from freecad_sketchwb.fcbridge import curves as pb

    if Gui.Control.activeDialog():  # a dialog an earlier step left open would block the commands
        t.say("closing a task dialog left open before these steps")
        Gui.Control.closeDialog()
        t.process(3)
    CTX.clear()
    doc = App.newDocument("WbTest")
    CTX["doc"] = doc
    CTX["curve"] = _zigzag()
    stroke = doc.addObject("Part::Feature", "Zigzag")
    stroke.Shape = pb.to_edge(CTX["curve"])
    box = doc.addObject("Part::Box", "Box")
    box.Placement.Base = App.Vector(30, -10, 0)
    box.Length = box.Width = box.Height = 5
    doc.recompute()
    CTX["stroke"], CTX["box"] = stroke, box
    Gui.ActiveDocument.ActiveView.viewTop()
    Gui.SendMsgToActiveView("ViewFit")
    combo = t.mw.findChild(QtGui.QDockWidget, "Combo View")
    if combo is not None:
        t.mw.resizeDocks([combo], [420], QtCore.Qt.Horizontal)
    t.process(5)
    cmds = Gui.listCommands()
    for n in ("Sketchwb_Segment", "Sketchwb_SmoothSegment", "Sketchwb_RemoveKnots"):
        t.check(n in cmds, f"command {n} registered")
    bars = [b for b in t.mw.findChildren(QtGui.QToolBar) if b.windowTitle() == "Sketchwb" or b.objectName() == "Sketchwb"]
    texts = [a.text() for b in bars for a in b.actions()]
    t.check(all(x in texts for x in ("Segment", "Smooth segment", "Remove knots")), f"toolbar has the three: {texts}")


def step_wb_wrong_selection(t):
    doc, box = CTX["doc"], CTX["box"]
    Gui.Selection.clearSelection()
    t.process(2)
    for n in ("Sketchwb_Segment", "Sketchwb_SmoothSegment", "Sketchwb_RemoveKnots"):
        t.check(not Gui.isCommandActive(n), f"{n} inactive with nothing selected")
    before = t.doc_state(doc)
    for n, word in (("Sketchwb_Segment", "Segment"), ("Sketchwb_SmoothSegment", "Smooth segment"),
                    ("Sketchwb_RemoveKnots", "Remove knots")):
        t.clear_report()
        t.select(box, "Face1")
        t.run_command(n)
        text = t.report_text()
        t.check(f"sketchwb {word}:" in text and "select" in text and "Traceback" not in text,
                f"{n} on a face says what to select: {text.strip()[-150:]!r}")
        t.check(not Gui.Control.activeDialog(), f"{n} on a face opens no task panel")
    t.check(t.doc_state(doc) == before, "wrong selections changed nothing")
    Gui.Selection.clearSelection()


def _segment_widgets(t):
    return (t.widget(QtGui.QSlider, "sketchwbSegmentThresholdSlider"),
            t.widget(QtGui.QDoubleSpinBox, "sketchwbSegmentThreshold"),
            t.widget(QtGui.QListWidget, "sketchwbSegmentList"),
            t.widget(QtGui.QComboBox, "sketchwbSegmentMethod"))


def step_wb_segment_live(t):
    from sketchwb_core.segmentation import segment

    doc, stroke = CTX["doc"], CTX["stroke"]
    before = t.doc_state(doc)
    src = _poles(stroke)
    t.select(stroke, "Edge1")
    t.check(Gui.isCommandActive("Sketchwb_Segment"), "Segment active with an edge selected")
    t.run_command("Sketchwb_Segment")
    t.check(Gui.Control.activeDialog(), "Segment opened its task panel")
    t.check(t.previews() == 1, "Segment preview in the 3D view")
    Gui.Selection.clearSelection()
    panel = _panel(t, "SegmentTaskPanel")
    slider, spin, lst, method = _segment_widgets(t)
    t.check(abs(spin.value() - 40) < 1e-9, f"default threshold 40 degrees ({spin.value():.1f})")
    with t.offloop():
        want = segment(CTX["curve"], "multiscale", round(spin.value(), 6) / 180).params
    t.check(lst.count() == len(want) == 2, f"list shows the 2 proposed corners ({lst.count()})")
    t.check(panel.preview.n_accepted == 2 and panel.preview.n_removed == 0 and panel.preview.n_segments == 3,
            "markers: 2 accepted, 3 segments drawn")
    t.shot("wb_01_segment_panel", "Segment panel on the zig-zag: 2 proposed corners (red markers), 3 segments "
           "in alternating colours")
    # the list follows the threshold, every step, and matches the core on the same curve
    ok, times = True, []
    for v in list(range(36, 720, 34)) + [400]:  # slider positions: tenths of a degree
        t0 = time.perf_counter()
        t.set(slider, v, f"Segment threshold {v / 10} degrees")
        t.settle(f"Segment proposal at {v / 10} degrees")
        times.append((time.perf_counter() - t0) * 1e3)
        with t.offloop():
            want = segment(CTX["curve"], "multiscale", round(v / 10, 6) / 180).params
        got = [float(lst.item(i).data(QtCore.Qt.UserRole)) for i in range(lst.count())]
        ok &= got == [float(x) for x in want] and abs(spin.value() - v / 10) < 1e-9
        ok &= panel.preview.n_accepted + panel.preview.n_removed == len(want)
    t.check(ok, "each threshold step: list and markers = core segmentation at that threshold")
    t.say(f"measured: Segment threshold step to list shown (segmentation of a 67-pole curve in the worker + list "
          f"+ Coin markers): "
          f"median {statistics.median(times):.1f} ms, max {max(times):.1f} ms over {len(times)} steps")
    slider.setValue(108)
    t.settle("Segment proposal at 10.8 degrees")
    n_low = lst.count()
    t.check(n_low >= 2, f"a low threshold (10.8 degrees) proposes {n_low} points")
    t.shot("wb_02_segment_low_threshold", f"Segment panel, threshold 10.8 degrees: {n_low} points proposed")
    # the user's removal survives a threshold change
    slider.setValue(400)
    t.settle("Segment proposal at 40 degrees")
    panel.set_checked(0, False)
    t.check(panel.preview.n_accepted == 1 and panel.preview.n_removed == 1, "unchecked point drawn as removed")
    slider.setValue(450)
    t.settle("Segment proposal at 45 degrees")
    t.check(lst.count() == 2 and lst.item(0).checkState() == QtCore.Qt.Unchecked,
            "removal kept when the threshold moves")
    method.setCurrentIndex(method.findText("thesis"))
    t.settle("Segment: thesis proposal")
    with t.offloop():
        n_thesis = len(segment(CTX["curve"], "thesis").params)
    t.check(lst.count() == n_thesis, f"thesis method: {lst.count()} points")
    method.setCurrentIndex(method.findText("multiscale"))
    t.settle("Segment: multiscale proposal")
    t.check(abs(spin.value() - 40) < 1e-9, "method change resets the threshold to its default")
    t.check(t.doc_state(doc) == before, "Segment panel open: document unchanged")
    t.click("cancel")
    t.check(not Gui.Control.activeDialog() and t.previews() == 0, "Segment panel and preview gone on Cancel")
    t.check(t.doc_state(doc) == before, "Segment + Cancel left objects and undo stack as they were")
    t.check(_poles(stroke) == src, "source edge untouched")


def step_wb_segment_ok(t):
    doc, stroke = CTX["doc"], CTX["stroke"]
    before = t.doc_state(doc)
    src = _poles(stroke)
    panel = _open(t, stroke, "Edge1", "Sketchwb_Segment", "SegmentTaskPanel")
    slider, spin, lst, method = _segment_widgets(t)
    panel.set_checked(1, False)
    t.shot("wb_03_segment_removed", "Segment panel: second corner unchecked (grey cross), 2 segments drawn")
    panel.set_checked(1, True)
    want = [float(lst.item(i).data(QtCore.Qt.UserRole)) for i in range(lst.count())]
    t.click("ok")
    seg = doc.getObject("Segment")
    t.check(seg is not None and seg.isValid(), "Segment object created and valid")
    t.check(list(seg.AcceptedParameters) == want and not seg.FollowProposal,
            f"AcceptedParameters = the checked list {list(seg.AcceptedParameters)}")
    E = seg.Shape.Edges
    S = stroke.Shape.Edge1
    t.check(len(E) == 3, f"one edge per segment ({len(E)})")
    joined = all(_dist(E[i].valueAt(E[i].LastParameter), S.valueAt(u)) < 1e-12 and
                 _dist(E[i + 1].valueAt(E[i + 1].FirstParameter), S.valueAt(u)) < 1e-12 for i, u in enumerate(want))
    t.check(joined, "segments meet at the source's points at the split parameters (OCC evaluation)")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1 and after[1][0] == "Segment", f"one undo step 'Segment' ({after[1][:2]})")
    t.check(_poles(stroke) == src, "source edge untouched")
    stroke.Visibility = False
    t.shot("wb_04_segment_result", "Segment result: a wire of 3 edges (the source hidden)")
    stroke.Visibility = True
    doc.undo()
    t.process(3)
    t.check(doc.getObject("Segment") is None, "undo removes the Segment")
    doc.redo()
    t.process(3)
    t.check(doc.getObject("Segment") is not None, "redo brings it back")
    CTX["segment"] = doc.getObject("Segment")
    # edit mode: the object's list comes back; Cancel changes nothing
    state = t.doc_state(doc)
    Gui.ActiveDocument.setEdit(CTX["segment"].Name, 0)
    t.process(5)
    slider, spin, lst, method = _segment_widgets(t)
    t.check(lst.count() == 2 and all(lst.item(i).checkState() == QtCore.Qt.Checked for i in range(2)),
            "edit panel shows the accepted list")
    _panel(t, "SegmentTaskPanel").set_checked(0, False)
    t.click("cancel")
    t.check(t.doc_state(doc) == state and len(CTX["segment"].AcceptedParameters) == 2, "edit + Cancel changed nothing")


def step_wb_smooth_segment(t):
    doc, seg = CTX["doc"], CTX["segment"]
    before = t.doc_state(doc)
    seg_curves = [e.Curve.getPoles() for e in seg.Shape.Edges]
    t.clear_report()
    t.select(seg, "Edge1")
    Gui.Selection.addSelection(doc.Name, seg.Name, "Edge2")
    t.run_command("Sketchwb_SmoothSegment")
    text = t.report_text()
    t.check("sketchwb Smooth segment:" in text and "select one edge" in text and not Gui.Control.activeDialog(),
            f"two edges selected: the report says to select one ({text.strip()[-120:]!r})")
    panel = _open(t, seg, "Edge2", "Sketchwb_SmoothSegment", "SmoothSegmentTaskPanel", "Smooth segment")
    mode = t.widget(QtGui.QComboBox, "sketchwbSegMode")
    mode.setCurrentIndex(mode.findText("level"))
    slider = t.widget(QtGui.QSlider, "sketchwbSegLevelSlider")
    combo = t.widget(QtGui.QComboBox, "sketchwbSegContinuity")
    t.check([combo.itemText(i) for i in range(combo.count())] == ["C0", "C1"], "continuity C0 or C1 only")
    fin = panel.session.finest
    t.check(slider.maximum() == fin * 100, f"slider over the segment's levels 0..{fin}")
    combo.setCurrentIndex(combo.findText("C1"))
    times, ok = [], True
    for v in range(100, 400, 15):
        t0 = time.perf_counter()
        t.set(slider, v)
        times.append((time.perf_counter() - t0) * 1e3)
        new = panel.preview_curve
        ok &= new.n_poles == 2 ** math.ceil(v / 100) + 3 and panel.preview.n_points > 0
    t.check(ok, "each slider step redraws the preview with 2**ceil(L) + 3 poles")
    t.say(f"measured: Smooth segment slider step (segment of {seg.Shape.Edge2.Curve.NbPoles} poles, "
          f"refit level {fin}): median {statistics.median(times):.1f} ms, max {max(times):.1f} ms")
    slider.setValue(250)
    t.check(t.wait_until(lambda: panel.deviation_final, "Smooth segment: exact deviation at 2.5"),
            "Smooth segment: the exact deviation arrives")
    exact = panel.result.segments[1]
    t.check(panel.result.level == 2.5 and "mm" in panel.deviation_label.text(),
            f"deviation shown once the slider rests: {panel.deviation_label.text()!r}")
    import numpy as np

    t.check(np.allclose(exact.poles, panel.preview_curve.poles, rtol=0, atol=1e-9),
            "preview (from the cached refit) = the exact smoothing")
    _zoom(t, 2)
    t.shot("wb_05_smooth_segment_panel", "Smooth segment panel: middle segment at level 2.5, C1 (orange preview)")
    t.check(t.doc_state(doc) == before, "Smooth segment panel open: document unchanged")
    t.click("cancel")
    t.check(t.doc_state(doc) == before and t.previews() == 0, "Smooth segment + Cancel changed nothing")
    _open(t, seg, "Edge2", "Sketchwb_SmoothSegment", "SmoothSegmentTaskPanel")
    mode = t.widget(QtGui.QComboBox, "sketchwbSegMode")
    mode.setCurrentIndex(mode.findText("level"))
    t.widget(QtGui.QSlider, "sketchwbSegLevelSlider").setValue(250)
    t.click("ok")
    ss = doc.getObject("SmoothSegment")
    t.check(ss is not None and ss.isValid(), "Smooth segment object created and valid")
    t.check((ss.Level, ss.Continuity, ss.PoleCount) == (2.5, "C1", 11),
            f"Level/Continuity/Poles = {(ss.Level, ss.Continuity, ss.PoleCount)}")
    E = ss.Shape.Edges
    c1 = all(_dist(a.valueAt(a.LastParameter), b.valueAt(b.FirstParameter)) < 1e-12 and
             _dist(a.tangentAt(a.LastParameter), b.tangentAt(b.FirstParameter)) < 1e-9 for a, b in zip(E[:-1], E[1:]))
    t.check(c1, "joins C1 by OCC's tangentAt")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1 and after[1][0] == "Smooth segment", f"one undo step ({after[1][:2]})")
    t.check([e.Curve.getPoles() for e in seg.Shape.Edges] == seg_curves, "the Segment object untouched")
    seg.Visibility = False
    CTX["stroke"].Visibility = False
    t.shot("wb_06_smooth_segment_result", "Smooth segment result: the middle segment smoothed, C1 joins")
    _zoom(t, 0)
    seg.Visibility = True
    CTX["stroke"].Visibility = True


def step_wb_remove_knots(t):
    from freecad_sketchwb.gui.remove_knots_panel import DEBOUNCE_MS, FAST_MS
    doc, stroke = CTX["doc"], CTX["stroke"]
    before = t.doc_state(doc)
    src = _poles(stroke)
    panel = _open(t, stroke, "Edge1", "Sketchwb_RemoveKnots", "RemoveKnotsTaskPanel", "Remove knots")
    mode = t.widget(QtGui.QComboBox, "sketchwbRkMode")
    count = t.widget(QtGui.QSpinBox, "sketchwbRkCount")
    tol = t.widget(QtGui.QDoubleSpinBox, "sketchwbRkTolerance")
    method = t.widget(QtGui.QComboBox, "sketchwbRkMethod")
    readout = t.widget(QtGui.QLabel, "sketchwbRkReadout")
    t.check(_idle(t, panel), "first removal finished")
    # by count, standard: the readout follows every value; time it
    mode.setCurrentIndex(mode.findText("count"))
    method.setCurrentIndex(method.findText("standard"))
    _idle(t, panel)
    times, ok = [], True
    for n in (2, 5, 8, 12, 16, 20):
        t0 = time.perf_counter()
        t.set(count, n)
        shown_computing = readout.text() == "computing..."
        _idle(t, panel, hurry=False)  # as a user sees it: debounce included
        times.append((time.perf_counter() - t0) * 1e3)
        ok &= shown_computing and f"Poles: 67 -> {67 - n}" in readout.text()
        ok &= panel.result.curve.n_poles == 67 - n and panel.preview.n_points > 0
    t.check(ok, "each count value: 'computing...' at once, then poles 67 -> 67 - n")
    t.say(f"measured: Remove knots readout update, value change to readout shown (count mode, standard method, "
          f"67 poles, debounce {DEBOUNCE_MS} ms once a run took > {FAST_MS:g} ms): median {statistics.median(times):.0f} ms, "
          f"max {max(times):.0f} ms; last core run {panel.last_compute_ms:.0f} ms")
    # by tolerance, least squares: slower, debounced
    mode.setCurrentIndex(mode.findText("tolerance"))
    method.setCurrentIndex(method.findText("lsq"))
    t0 = time.perf_counter()
    tol.setValue(0.25)
    t.check(readout.text() == "computing...", "tolerance change: 'computing...' shown")
    t.check(_idle(t, panel, hurry=False), "removal within 0.25 mm finished")
    lsq_ms = (time.perf_counter() - t0) * 1e3
    res = panel.result
    t.say(f"measured: Remove knots readout update (tolerance 0.25 mm, lsq): {lsq_ms:.0f} ms "
          f"(core {panel.last_compute_ms:.0f} ms), poles 67 -> {res.poles_after}")
    t.check(res.max_deviation <= 0.25 and res.poles_after < 67 and "Max deviation" in readout.text(),
            f"readout: {readout.text()!r}")
    # several quick changes: only the last one is shown
    for v in (0.3, 0.35, 0.4):
        t.set(tol, v)
    _idle(t, panel)
    t.check(panel._shown_key == panel.settings() and abs(panel._shown_key[2] - 0.4) < 1e-12,
            "after quick changes the readout shows the last value")
    tol.setValue(0.25)
    _idle(t, panel)
    _zoom(t, 2)
    t.shot("wb_07_remove_knots_panel", f"Remove knots panel: tolerance 0.25 mm, lsq: 67 -> {res.poles_after} poles; "
           "orange preview, knots as markers")
    t.check(t.doc_state(doc) == before, "Remove knots panel open: document unchanged")
    t.click("cancel")
    t.check(t.doc_state(doc) == before and t.previews() == 0, "Remove knots + Cancel changed nothing")
    # OK
    panel = _open(t, stroke, "Edge1", "Sketchwb_RemoveKnots", "RemoveKnotsTaskPanel")
    m2 = t.widget(QtGui.QComboBox, "sketchwbRkMethod")
    m2.setCurrentIndex(m2.findText("lsq"))
    t.widget(QtGui.QDoubleSpinBox, "sketchwbRkTolerance").setValue(0.25)
    _ok_and_wait(t, panel)  # OK while the run is pending: it commits when done
    rk = doc.getObject("RemoveKnots")
    t.check(rk is not None and rk.isValid(), "Remove knots object created and valid")
    t.check((rk.Mode, float(rk.Tolerance), rk.Method) == ("tolerance", 0.25, "lsq"), "settings stored")
    import Part

    S, R = stroke.Shape.Edge1, rk.Shape.Edge1
    d = max(max(S.distToShape(Part.Vertex(p))[0] for p in R.discretize(Number=200)),
            max(R.distToShape(Part.Vertex(p))[0] for p in S.discretize(Number=200)))
    t.check(d <= 0.25 + 1e-9 and rk.PolesAfter == R.Curve.NbPoles < 67,
            f"result within 0.25 mm of the source by distToShape ({d:.4f}), {rk.PolesAfter} poles")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1 and after[1][0] == "Remove knots", f"one undo step ({after[1][:2]})")
    t.check(_poles(stroke) == src, "source edge untouched")
    t.shot("wb_08_remove_knots_result", f"Remove knots result (blue, {rk.PolesAfter} poles) over the stroke")
    _zoom(t, 0)


def step_wb_edit(t):
    doc = CTX["doc"]
    ss, rk = doc.getObject("SmoothSegment"), doc.getObject("RemoveKnots")
    before = t.doc_state(doc)
    Gui.ActiveDocument.setEdit(ss.Name, 0)
    t.process(5)
    spin = t.widget(QtGui.QDoubleSpinBox, "sketchwbSegLevelSpin")
    t.check(Gui.Control.activeDialog() and abs(spin.value() - 2.5) < 1e-9, "Smooth segment edit panel shows level 2.5")
    spin.setValue(1.5)
    t.click("ok")
    after = t.doc_state(doc)
    t.check(ss.Level == 1.5 and ss.PoleCount == 7 and ss.isValid(), f"edit + OK: Level {ss.Level}, {ss.PoleCount} poles")
    t.check(after[2] == before[2] + 1 and after[1][0] == "Edit Smooth segment", f"one undo step ({after[1][:2]})")
    before = after
    Gui.ActiveDocument.setEdit(rk.Name, 0)
    t.process(5)
    panel = _panel(t, "RemoveKnotsTaskPanel")
    mode = t.widget(QtGui.QComboBox, "sketchwbRkMode")
    t.check(mode.currentText() == "tolerance" and abs(t.widget(QtGui.QDoubleSpinBox, "sketchwbRkTolerance").value()
                                                       - 0.25) < 1e-12, "Remove knots edit panel shows the settings")
    mode.setCurrentIndex(mode.findText("count"))
    t.widget(QtGui.QSpinBox, "sketchwbRkCount").setValue(7)
    t.widget(QtGui.QComboBox, "sketchwbRkMethod").setCurrentIndex(1)  # standard
    _idle(t, panel)
    t.click("cancel")
    t.check(t.doc_state(doc) == before and rk.Mode == "tolerance", "Remove knots edit + Cancel changed nothing")
    Gui.ActiveDocument.setEdit(rk.Name, 0)
    t.process(5)
    mode = t.widget(QtGui.QComboBox, "sketchwbRkMode")
    mode.setCurrentIndex(mode.findText("count"))
    t.widget(QtGui.QSpinBox, "sketchwbRkCount").setValue(7)
    _ok_and_wait(t, _panel(t, "RemoveKnotsTaskPanel"))
    after = t.doc_state(doc)
    t.check((rk.Mode, rk.Count, rk.PolesAfter) == ("count", 7, 60) and rk.isValid(),
            f"edit + OK: Mode {rk.Mode}, Count {rk.Count}, {rk.PolesAfter} poles")
    t.check(after[2] == before[2] + 1 and after[1][0] == "Edit Remove knots", f"one undo step ({after[1][:2]})")


def step_wb_save_reopen(t):
    import os
    import tempfile

    doc = CTX["doc"]
    names = ("Segment", "SmoothSegment", "RemoveKnots")
    before = {n: [tuple(map(tuple, e.Curve.getPoles())) for e in doc.getObject(n).Shape.Edges] for n in names}
    path = os.path.join(tempfile.mkdtemp(prefix="sketchwb-wb-"), "wb.FCStd")
    doc.saveAs(path)
    App.closeDocument(doc.Name)
    t.process(5)
    doc = CTX["doc"] = App.openDocument(path)
    t.process(5)
    for n in names:
        obj = doc.getObject(n)
        vp = type(obj.ViewObject.Proxy).__name__
        t.check(vp.startswith("ViewProvider"), f"{n}: view provider restored ({vp})")
        obj.touch()
    doc.recompute()
    for n in names:
        got = [tuple(map(tuple, e.Curve.getPoles())) for e in doc.getObject(n).Shape.Edges]
        same = len(got) == len(before[n]) and all(
            len(a) == len(b) and all(abs(x - y) < 1e-9 for p, q in zip(a, b) for x, y in zip(p, q))
            for a, b in zip(got, before[n]))
        t.check(same, f"{n}: reopened document recomputes to the same geometry")
    App.closeDocument(doc.Name)
    t.process(3)


def _viewport():
    """The 3D view's viewport widget (where Qt delivers the mouse events Coin sees)."""
    view = Gui.ActiveDocument.ActiveView
    gv = view.graphicsView() if hasattr(view, "graphicsView") else None
    if gv is None:
        gv = next(w for w in Gui.getMainWindow().findChildren(QtGui.QGraphicsView) if w.isVisible())
    return gv.viewport()


def _click_view(x, y):
    """A left click at Coin pixel (x, y) (origin bottom left), as Qt mouse events on the viewport."""
    vp = _viewport()
    r = vp.devicePixelRatioF()  # Coin counts device pixels, Qt logical ones (not 1 under every X setup)
    pos = QtCore.QPointF(x / r, (vp.height() * r - 1 - y) / r)
    L, N = QtCore.Qt.LeftButton, QtCore.Qt.NoButton
    for kind, button, buttons in ((QtCore.QEvent.MouseMove, N, N), (QtCore.QEvent.MouseButtonPress, L, L),
                                  (QtCore.QEvent.MouseButtonRelease, L, N)):
        ev = QtGui.QMouseEvent(kind, pos, QtCore.QPointF(vp.mapTo(vp.window(), pos.toPoint())),
                               QtCore.QPointF(vp.mapToGlobal(pos.toPoint())), button, buttons, QtCore.Qt.NoModifier)
        QtGui.QApplication.sendEvent(vp, ev)  # all three positions given: Qt would take the cursor's for the global one
    QtGui.QApplication.processEvents()


def _list_params(lst):
    return [(float(lst.item(i).data(QtCore.Qt.UserRole)), lst.item(i).text(), lst.item(i).checkState())
            for i in range(lst.count())]


def step_wb_segment_add(t):
    """Add split points: a click on the curve in the 3D view, and the spin box + Add."""
    from freecad_sketchwb.gui.segment_panel import PICK_PIXELS

    doc, stroke = CTX["doc"], CTX["stroke"]
    before = t.doc_state(doc)
    S = stroke.Shape.Edge1
    panel = _open(t, stroke, "Edge1", "Sketchwb_Segment", "SegmentTaskPanel")
    slider, spin, lst, method = _segment_widgets(t)
    view = Gui.ActiveDocument.ActiveView
    u0 = 0.5  # the middle of the vertical leg: no corner proposed there
    x, y = view.getPointOnScreen(S.valueAt(u0))
    n0 = lst.count()
    t0 = time.perf_counter()
    _click_view(x, y)
    click_ms = (time.perf_counter() - t0) * 1e3
    rows = _list_params(lst)
    added = [u for u, text, _ in rows if text.endswith("(added)")]
    rows = _list_params(lst)
    added = [u for u, text, _ in rows if text.endswith("(added)")]
    t.check(lst.count() == n0 + 1 and len(added) == 1, f"a click on the curve adds one point: {rows}")
    ua = added[0] if added else float("nan")
    # the added point is the curve point under the click: OCC's point at ua projects onto the click pixel
    sx, sy = view.getPointOnScreen(S.valueAt(ua)) if added else (1e9, 1e9)
    t.check(math.hypot(sx - x, sy - y) < 1.5 and abs(ua - u0) < 3e-3,
            f"added t = {ua:.5f} (clicked at t = {u0}): its point is {math.hypot(sx - x, sy - y):.2f} px from the click")
    t.process(5)
    sel = [(o.ObjectName, o.SubElementNames) for o in Gui.Selection.getSelectionEx()]
    t.check(not sel, f"the click added a point and selected nothing ({sel})")
    t.check(panel.preview.n_added == 1 and panel.preview.n_segments == 4, "a blue diamond at the added point, 4 segments")
    t.say(f"measured: Segment panel, click on the curve to point added (pick ray, nearest parameter, redraw): "
          f"{click_ms:.0f} ms")
    _click_view(x + 40 * PICK_PIXELS, y + 40 * PICK_PIXELS)  # far from the curve: an ordinary click
    t.check(lst.count() == n0 + 1, "a click away from the curve adds nothing")
    # the spin box + Add
    add_spin = t.widget(QtGui.QDoubleSpinBox, "sketchwbSegmentAddParam")
    add_spin.setValue(0.85)
    t.widget(QtGui.QPushButton, "sketchwbSegmentAdd").click()
    t.process(2)
    added = [u for u, text, _ in _list_params(lst) if text.endswith("(added)")]
    t.check(added == sorted([ua, 0.85]), f"Add button adds t = 0.85: {added}")
    t.widget(QtGui.QPushButton, "sketchwbSegmentAdd").click()
    status = t.widget(QtGui.QLabel, "sketchwbSegmentAddStatus").text()
    t.check("not added" in status and lst.count() == n0 + 2, f"the same point twice is refused: {status!r}")
    _zoom(t, 0)
    t.shot("wb_09_segment_added", "Segment panel: a point added by a click on the vertical leg and t = 0.85 by the "
           "spin box (blue diamonds, '(added)' in the list)")
    # threshold changes keep the added points
    for v in (60, 500, 222):
        slider.setValue(v)
        t.settle(f"Segment proposal at {v / 1000}")
        added_now = [u for u, text, c in _list_params(lst) if text.endswith("(added)") and c == QtCore.Qt.Checked]
        t.check(added_now == sorted([ua, 0.85]), f"threshold {v / 1000}: added points kept ({added_now})")
    want = sorted(panel.accepted)
    t.check(ua in want and 0.85 in want and len(want) == 4, f"accepted: 2 corners + 2 added {want}")
    t.click("ok")
    seg = doc.getObject("Segment")
    t.check(seg is not None and seg.isValid() and list(seg.AcceptedParameters) == want,
            f"AcceptedParameters hold the added points: {list(seg.AcceptedParameters) if seg else None}")
    if seg is not None:
        E = seg.Shape.Edges
        k = want.index(ua)
        ok = E[k].LastParameter == ua and E[k + 1].FirstParameter == ua
        ok &= _dist(E[k].valueAt(ua), S.valueAt(ua)) < 1e-12 and _dist(E[k + 1].valueAt(ua), S.valueAt(ua)) < 1e-12
        t.check(len(E) == 5 and ok, "the segments meet at the clicked parameter exactly (OCC valueAt)")
    doc.undo()
    t.process(3)
    t.check(t.doc_state(doc)[0] == before[0], "undo removes it again")


def step_wb_remove_knots_slow(t):
    """A removal of seconds (method optimal: the exact greedy loop; tolerance removal by auto is fast now): busy bar, OK while it runs says 'finishing' and
    commits when ready; OK on a shown result computes nothing again."""
    from freecad_sketchwb.features import remove_knots as rk_mod

    doc, stroke = CTX["doc"], CTX["stroke"]
    for case in ("ok-while-computing", "ok-after-result"):
        before = t.doc_state(doc)
        rk_mod.clear_cache()
        panel = _open(t, stroke, "Edge1", "Sketchwb_RemoveKnots", "RemoveKnotsTaskPanel")
        _idle(t, panel)
        busy = t.widget(QtGui.QProgressBar, "sketchwbRkBusy")
        busy_text = t.widget(QtGui.QLabel, "sketchwbRkBusyText")
        t.check(not busy.isVisible(), f"{case}: no busy bar while the result is shown")
        m = t.widget(QtGui.QComboBox, "sketchwbRkMethod")
        m.setCurrentIndex(m.findText("optimal"))
        t.widget(QtGui.QDoubleSpinBox, "sketchwbRkTolerance").setValue(0.1)
        runs0 = rk_mod.CACHE_STATS["runs"]
        t0 = time.perf_counter()
        t.wait_until(lambda: not panel.busy or (busy.isVisible() and busy_text.text().startswith("computing...") and
                     busy_text.text() != "computing... (0.0 s)"), "Remove knots: busy bar with the time")
        t.check(busy.isVisible() and busy_text.text().startswith("computing..."),
                f"{case}: busy bar and {busy_text.text()!r} while the optimal removal runs")
        if case == "ok-while-computing":
            t.shot("wb_10_remove_knots_busy", "Remove knots panel: method auto, 0.1 mm, computing (busy bar, time)",
                   settle=False)
            t.click("ok")
            t.check(panel.ok_pending and not panel.closed and busy_text.text().startswith("finishing"),
                    f"OK during the run: panel stays, says {busy_text.text()!r}")
            t.shot("wb_11_remove_knots_finishing", "Remove knots panel after OK during the run: 'finishing'",
                   settle=False)
            n0 = len(t.hb.long)
            t.wait_until(lambda: panel.closed, "Remove knots: OK during the run committed")
            gaps = [0.1] + [g for g, _cpu, _kind, _what in t.hb.long[n0:]]  # the heartbeat keeps gaps over 100 ms
            done_ms = (time.perf_counter() - t0) * 1e3
            t.check(panel.closed, "the panel closed itself when the result came")
            t.say(f"measured: Remove knots OK during an optimal run (67 poles, 0.1 mm): core {panel.last_compute_ms:.0f} ms, "
                  f"settings change to object created {done_ms:.0f} ms; longest GUI event-loop gap while waiting "
                  f"{'under ' if len(gaps) == 1 else ''}{max(gaps) * 1e3:.0f} ms")
        else:
            t.check(_idle(t, panel, hurry=False), "auto removal finished")
            core_ms = panel.last_compute_ms
            t1 = time.perf_counter()
            t.click("ok")
            ok_ms = (time.perf_counter() - t1) * 1e3
            t.check(panel.closed, "OK on a shown result closes at once")
            t.say(f"measured: Remove knots OK with the result shown (optimal, 0.1 mm): {ok_ms:.0f} ms from click to "
                  f"object created (the core run it reused took {core_ms:.0f} ms)")
        rk = [o for o in doc.Objects if o.Name.startswith("RemoveKnots") and o.Name not in before[0]]
        t.check(len(rk) == 1 and rk[0].isValid() and rk[0].Method == "optimal" and float(rk[0].Tolerance) == 0.1,
                f"{case}: one new Remove knots object, optimal, 0.1 mm")
        t.check(rk_mod.CACHE_STATS["runs"] - runs0 == 1,
                f"{case}: one core computation in all (the panel's), {rk_mod.CACHE_STATS['runs'] - runs0} made")
        if rk:
            t.check(rk[0].PolesAfter == rk[0].Shape.Edge1.Curve.NbPoles < 67 and float(rk[0].MaxDeviation) <= 0.1,
                    f"{case}: {rk[0].PolesAfter} poles within {float(rk[0].MaxDeviation):.4f} mm")
        after = t.doc_state(doc)
        t.check(after[2] == before[2] + 1, f"{case}: one undo step")
        doc.undo()
        t.process(3)


def step_wb_old_document(t):
    """A document saved in the GUI before new_feature named the view providers itself."""
    import os
    import shutil
    import tempfile

    from freecad_sketchwb.fctests.common import ADDON_ROOT

    src = os.path.join(ADDON_ROOT, "tests", "freecad", "data", "workbench_saved_before_vp_change.FCStd")
    path = os.path.join(tempfile.mkdtemp(prefix="sketchwb-old-"), "old.FCStd")
    shutil.copy(src, path)
    doc = App.openDocument(path)
    t.process(5)
    names = ("Segment", "SmoothSegment", "RemoveKnots")
    saved = {n: [tuple(map(tuple, e.Curve.getPoles())) for e in doc.getObject(n).Shape.Edges] for n in names}
    for n in names:
        vp = doc.getObject(n).ViewObject.Proxy
        t.check(type(vp).__module__ == "freecad_sketchwb.gui.view_providers_more" and
                type(vp).__name__ == f"ViewProvider{n}", f"old document: {n} has its view provider ({type(vp).__name__})")
        doc.getObject(n).touch()
    doc.recompute()
    # the exact operations give the saved geometry; Remove knots may improve between
    # versions, so it is checked for its count (the headless test compares it with a new object)
    for n in ("Segment", "SmoothSegment"):
        got = [tuple(map(tuple, e.Curve.getPoles())) for e in doc.getObject(n).Shape.Edges]
        same = len(got) == len(saved[n]) and all(abs(x - y) < 1e-9 for a, b in zip(got, saved[n])
                                                 for p, q in zip(a, b) for x, y in zip(p, q))
        t.check(same, f"old document: {n} recomputes to the geometry saved with it")
    rk = doc.getObject("RemoveKnots")
    t.check(rk.isValid() and len(rk.Shape.Edge1.Curve.getPoles()) == len(saved["RemoveKnots"][0]),
            f"old document: RemoveKnots recomputes, {len(saved['RemoveKnots'][0])} poles as saved")
    App.closeDocument(doc.Name)
    t.process(3)


STEPS = [step_wb_scene, step_wb_wrong_selection, step_wb_segment_live, step_wb_segment_add,
         step_wb_segment_ok, step_wb_smooth_segment, step_wb_remove_knots, step_wb_remove_knots_slow, step_wb_edit,
         step_wb_save_reopen, step_wb_old_document]

