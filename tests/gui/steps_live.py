"""GUI steps of the Smooth panel at real sizes: 1027 and 10^4 poles (run by gui_test.py).

For each size a fitted noisy curve is added to a document, Smooth is opened
on it (the model - refit, multiresolution, display matrices - is built in a
worker: the panel shows the source line and a busy bar at once), and the
slider is moved a few times the way a user does it (each move delivered from
the event loop).  After each move the step checks that the preview and a
deviation bound are shown by the move itself (the GUI thread's CPU time for
it under :data:`SHOWN_BUDGET_MS`; the wall time is printed), then waits for
the certified Hausdorff distance and checks it against an independent lower
bound from dense samples (k-d tree distances less half the sample spacing)
and the bound shown (never below it).  A quick drag, a Cancel while the deviation is computed, a
Cancel while the model is built and an OK pressed while it is built (it
commits once the model is there) follow.  The Fit panel is driven the same
way on a 2000-point polyline: its fits run in a worker too.  Every figure is printed as a
``measured: live Smooth`` line (``benchmarks/bench_gui_gaps.py`` reads them);
the event-loop gaps are checked by gui_test.py for each step.
"""

import math
import time

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtGui

#: A slider move must show the new curve and a deviation (bound) within this much GUI-thread CPU time.
SHOWN_BUDGET_MS = 100.0
CTX = {}


def _curve_1027():
    """The 1027-pole curve of the timing step: noisy poles on the uniform level 10."""
    import numpy as np

    from sketchwb_core.bspline import BSplineCurve, uniform_knots

    rng = np.random.default_rng(5)
    m = 2**10 + 3
    u = np.linspace(0, 1, m)
    P = np.c_[40 * u, -45 + 6 * np.sin(6 * math.pi * u)] + 0.3 * rng.standard_normal((m, 2))
    return BSplineCurve(3, uniform_knots(2**10), P)


def _curve_10k(n_poles=10_000):
    """A least-squares cubic with ``n_poles`` poles on uniform knots (not a dyadic level: the
    panel refits it) through 4 noisy samples a pole of a wavy pen-like path."""
    import numpy as np
    from scipy.interpolate import make_lsq_spline

    from sketchwb_core.bspline import BSplineCurve

    rng = np.random.default_rng(7)
    t = np.linspace(0.0, 1.0, 4 * n_poles)
    X = np.c_[40 * t + 2 * np.sin(7 * t), -70 + 4 * np.sin(50 * t) + np.cos(130 * t)]
    X = X + rng.normal(0.0, 0.02, X.shape)
    inner = np.linspace(0.0, 1.0, n_poles - 2)[1:-1]
    k = np.r_[[0.0] * 4, inner, [1.0] * 4]
    return BSplineCurve(3, k, make_lsq_spline(t, X, k, 3).c)


def _doc(t):
    doc = CTX.get("doc")
    if doc is None or doc.Name not in App.listDocuments():
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
            t.process(3)
        doc = CTX["doc"] = App.newDocument("LiveTest")
    return doc


def _add(t, name, curve):
    from freecad_sketchwb.fcbridge import curves as pb

    doc = _doc(t)
    obj = doc.addObject("Part::Feature", name)
    obj.Shape = pb.to_edge(curve)
    doc.recompute()
    Gui.ActiveDocument.ActiveView.viewTop()
    Gui.SendMsgToActiveView("ViewFit")
    t.process(3)
    return obj


def _panel():
    from freecad_sketchwb.gui.panel_base import open_panels

    mine = [p for p in open_panels() if type(p).__name__ == "SmoothTaskPanel"]
    if len(mine) != 1:
        raise AssertionError(f"expected one open Smooth panel, found {len(mine)}")
    return mine[0]


def _open(t, obj, label):
    """Run Smooth on ``obj``: the panel is up at once with its busy bar, the model follows."""
    t.select(obj, "Edge1")

    def command():
        Gui.runCommand("Sketchwb_Smooth")
        p = _panel()  # in the same event-loop pass: the worker's model cannot have been delivered yet
        return p, p.session is None, p.session is None and not p.opening.bar.isHidden()

    t0 = time.perf_counter()
    panel, early, armed = t.user(f"command Sketchwb_Smooth ({label})", command, kind="open")
    shown_ms = (time.perf_counter() - t0) * 1e3
    Gui.Selection.clearSelection()
    busy = t.widget(QtGui.QProgressBar, "sketchwbSmoothBusy")
    # the task dialog is shown on the next event-loop passes (the model may be there by then)
    t.wait_until(lambda: t.task_buttons()[0] is not None and (busy.isVisible() or panel.session is not None),
                 f"{label}: task dialog shown", 30.0)
    return panel, shown_ms, early, armed, t0


def _ready(t, panel, label, t0):
    """Wait for the model: usable (slider up), then complete (the refit's distance certified)."""
    t.wait_until(lambda: panel.session is not None or panel.closed, f"{label}: Smooth model usable")
    usable_ms = (time.perf_counter() - t0) * 1e3
    ok = t.wait_until(lambda: panel.session is not None and panel.idle, f"{label}: Smooth model ready")
    ready_ms = (time.perf_counter() - t0) * 1e3
    t.check(ok and panel.valid, f"{label}: the Smooth model arrives ({ready_ms:.0f} ms after the command)")
    return usable_ms, ready_ms


def _one_side_lower(a, b, na=4001, nb=100_001):
    """A lower bound of sup_u d(a(u), b) from samples: the nearest sample of ``b`` to a point lies
    within half the longest arc between two samples (bounded by 1.01 chord: dense samples) of the
    nearest curve point."""
    import numpy as np
    from scipy.spatial import cKDTree

    A = a(np.linspace(*a.domain, na))
    B = b(np.linspace(*b.domain, nb))
    step = 1.01 * float(np.max(np.linalg.norm(np.diff(B, axis=0), axis=1)))
    d, _ = cKDTree(B).query(A)
    return max(0.0, float(d.max()) - 0.5 * step)


def _dense_lower(a, b):
    """A lower bound of the Hausdorff distance, independent of the certified computation."""
    return max(_one_side_lower(a, b), _one_side_lower(b, a))


def _moves(t, panel, label, positions):
    """Move the slider to each position; check and print what each move shows."""

    slider = t.widget(QtGui.QSlider, "sketchwbLevelSlider")
    rows = []
    for v in positions:
        def move(v=v):
            c0, w0 = time.thread_time(), time.perf_counter()
            slider.setValue(v)  # valueChanged: poles, display points, bound, labels
            Gui.updateGui()  # the 3D view redraws the new preview
            shown = (panel.deviation_label.text(), panel.result_label.text())
            return shown, (time.perf_counter() - w0) * 1e3, (time.thread_time() - c0) * 1e3

        t0 = time.perf_counter()
        (text, result_text), shown_ms, shown_cpu = t.user(f"{label}: slider to {v / 100:.2f}", move)
        L = v / 100.0
        want_poles = 2 ** math.ceil(L) + 3 if L > 0 else 4
        shows_curve = f"Level {L:.2f}: {want_poles} poles" in result_text
        shows_bound = "\u2264" in text and "(bound" in text
        bound = float(text.split("\u2264")[1].split("mm")[0]) if shows_bound else float("nan")
        t.check(shows_curve and shows_bound,
                f"{label}, level {L:.2f}: the move shows the new curve ({result_text!r}) "
                f"and a deviation bound ({text!r})")
        t.check(shown_cpu < SHOWN_BUDGET_MS,
                f"{label}, level {L:.2f}: curve and bound shown within {SHOWN_BUDGET_MS:g} ms of GUI-thread CPU "
                f"({shown_cpu:.1f} ms; wall {shown_ms:.1f} ms with the 3D redraw)")
        got = t.wait_until(lambda: panel.deviation_final, f"{label}: Hausdorff distance at {L:.2f}")
        final_ms = (time.perf_counter() - t0) * 1e3
        final_text = panel.deviation_label.text()
        t.check(got and "(Hausdorff)" in final_text, f"{label}, level {L:.2f}: certified value follows "
                f"({final_text!r}, {final_ms:.0f} ms after the move)")
        with t.offloop():
            d = panel.session.deviation(L, panel.continuity)
            est = _dense_lower(panel.session.curve(L, panel.continuity), panel.session.source)
        # the bound shown has 4 significant digits: compare within that rounding
        t.check(est <= d * (1 + 1e-9) + 1e-12 and d <= bound * (1 + 1e-3) + 1e-12,
                f"{label}, level {L:.2f}: dense-sample lower bound {est:.6g} <= Hausdorff {d:.6g} "
                f"<= bound shown {bound:.4g}")
        line = (f"measured: live Smooth slider step, {panel.session.source.n_poles} poles, level {L:.2f}: "
                f"curve and bound shown {shown_ms:.1f} ms (GUI CPU {shown_cpu:.1f} ms; step compute "
                f"{panel.last_step_ms:.1f} ms, bound {panel.last_bound_ms:.1f} ms), Hausdorff {final_ms:.0f} ms "
                f"after the move (worker {panel.deviation_ms:.0f} ms); bound {bound:.4g} mm, Hausdorff {d:.4g} mm")
        t.say(line)
        rows.append((shown_ms, shown_cpu, final_ms))
    return rows


def _drag(t, panel, label, positions):
    """Moves one event-loop pass apart: the readouts of the earlier ones are superseded."""
    slider = t.widget(QtGui.QSlider, "sketchwbLevelSlider")
    t0 = time.perf_counter()
    for v in positions:
        t.set(slider, v, f"{label}: drag to {v / 100:.2f}")
    got = t.wait_until(lambda: panel.deviation_final, f"{label}: deviation after the drag")
    L = positions[-1] / 100.0
    t.check(got and "(Hausdorff)" in panel.deviation_label.text() and f"Level {L:.2f}" in panel.result_label.text(),
            f"{label}: after a drag of {len(positions)} moves the readout is the last level's "
            f"({panel.result_label.text()!r}, {panel.deviation_label.text()!r})")
    t.say(f"measured: live Smooth drag, {panel.session.source.n_poles} poles, {len(positions)} moves: "
          f"Hausdorff of the last level {(time.perf_counter() - t0) * 1e3:.0f} ms after the first move")


def _case(t, name, curve, positions, label):
    doc = _doc(t)
    obj = _add(t, name, curve)
    before = t.doc_state(doc)
    panel, open_ms, early, busy_visible, t0 = _open(t, obj, label)
    t.check(early and busy_visible, f"{label}: the command returns at once, the panel showing a busy bar "
            f"while its model is built (model pending: {early}, busy bar on: {busy_visible})")
    t.check(t.previews() == 1, f"{label}: preview node added")
    if early:
        t.shot(f"live_{name}_opening", f"Smooth panel on the {label} curve just opened: the source line and "
               "a busy bar while the multiresolution is built", settle=False)
    usable_ms, ready_ms = _ready(t, panel, label, t0)
    t.say(f"measured: live Smooth panel, {curve.n_poles} poles: panel shown {open_ms:.0f} ms after the command, "
          f"slider usable {usable_ms:.0f} ms, model ready {ready_ms:.0f} ms after it (worker {panel.opening_ms:.0f} ms)")
    combo = t.widget(QtGui.QComboBox, "sketchwbContinuity")
    t.user(f"{label}: continuity C1", combo.setCurrentIndex, combo.findText("C1"))
    t.settle(f"{label}: readout at C1")
    rows = _moves(t, panel, label, positions)
    t.shot(f"live_{name}_panel", f"Smooth panel on the {label} curve after the slider moves (C1)")
    shown = sorted(r[0] for r in rows)
    t.say(f"measured: live Smooth {curve.n_poles} poles: {len(rows)} moves, shown median "
          f"{shown[len(shown) // 2]:.1f} ms max {shown[-1]:.1f} ms wall; GUI CPU max {max(r[1] for r in rows):.1f} ms; "
          f"Hausdorff median {sorted(r[2] for r in rows)[len(rows) // 2]:.0f} ms")
    _drag(t, panel, label, [positions[0] + 7 * i for i in range(8)])
    slider = t.widget(QtGui.QSlider, "sketchwbLevelSlider")
    t.set(slider, positions[-1] - 13, f"{label}: a move, then Cancel at once")
    t.click("cancel")
    t.check(panel.closed and t.previews() == 0, f"{label}: Cancel while the deviation computes closes the panel")
    t.check(t.doc_state(doc) == before, f"{label}: Cancel left the document as it was")
    return obj, before


def step_live_smooth_1027(t):
    doc = _doc(t)
    obj, before = _case(t, "Live1027", _curve_1027(), [300, 150, 850, 620, 975], "1027 poles")
    # OK pressed while the model is built (the dialog's OK calls accept), in the same event-loop pass
    # as the command (no pass between: the model cannot have arrived): it commits once the model is there
    t.select(obj, "Edge1")

    def open_and_ok():
        Gui.runCommand("Sketchwb_Smooth")
        p = _panel()
        early = p.session is None
        p.accept()
        return p, early, p.ok_pending, p.opening.label.text()

    panel, early, waited, busy_text = t.user("command Sketchwb_Smooth, then OK at once", open_and_ok, kind="open")
    Gui.Selection.clearSelection()
    t.check(early and waited and busy_text.startswith("finishing"),
            f"OK while the model is built (pending: {early}): the panel waits, saying {busy_text!r}")
    t.wait_until(lambda: panel.closed, "1027 poles: OK committed once the model was there")
    new = [o for o in doc.Objects if o.Name not in before[0]]
    from sketchwb_core.smoothing import default_tolerance

    tol = default_tolerance(_curve_1027())
    t.check(len(new) == 1 and new[0].isValid() and new[0].Mode == "tolerance" and float(new[0].Tolerance) == tol,
            f"OK while the model was built (pending: {early}): one Smooth at the default tolerance {tol:g} mm "
            f"({[(o.Name, getattr(o, 'Mode', None), float(getattr(o, 'Tolerance', 0))) for o in new]})")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1, "one undo step")
    doc.undo()
    t.process(3)
    doc.removeObject(obj.Name)
    doc.recompute()


def step_live_smooth_10k(t):
    doc = _doc(t)
    curve = _curve_10k()
    obj, before = _case(t, "Live10k", curve, [300, 150, 850, 1120, 1275], "10^4 poles")
    # Cancel while the model is built: nothing keeps computing
    panel, _ms, early, _busy, _t0 = _open(t, obj, "10^4 poles, Cancel at once")
    t.click("cancel")
    t.check(panel.closed and t.doc_state(doc) == before,
            f"10^4 poles: Cancel while the model is built (pending: {early}) closes the panel, document unchanged")
    App.closeDocument(doc.Name)
    CTX.clear()
    t.process(3)


def _fit_panel():
    from freecad_sketchwb.gui.panel_base import open_panels

    mine = [p for p in open_panels() if type(p).__name__ == "FitTaskPanel"]
    if len(mine) != 1:
        raise AssertionError(f"expected one open Fit panel, found {len(mine)}")
    return mine[0]


def step_live_fit(t):
    """The Fit panel fits in its worker: markers at once, a busy bar, the newest settings win,
    OK during a fit commits once it is there, Cancel stops it."""
    import numpy as np
    import Part

    doc = _doc(t)
    # reading a polyline of n segments costs the GUI thread O(n**2) (fcbridge.curves.chain_edges):
    # 2000 points keep the command's own gap modest
    n = 2000
    rng = np.random.default_rng(13)
    u = np.linspace(0.0, 1.0, n)
    Q = np.c_[40 * u, 30 + 5 * np.sin(9 * u) + 0.05 * rng.standard_normal(n), 0 * u]
    poly = doc.addObject("Part::Feature", "LivePoly")
    poly.Shape = Part.makePolygon([App.Vector(*q) for q in Q])
    doc.recompute()
    Gui.SendMsgToActiveView("ViewFit")
    before = t.doc_state(doc)
    auto = int(np.floor(np.log2(n / 4.0)))  # the documented automatic level: about four points a span

    def open_fit(what):
        t.select(poly)

        def command():
            Gui.runCommand("Sketchwb_Fit")
            p = _fit_panel()  # in the same event-loop pass: the first fit cannot have been delivered yet
            return p, p.shown_key is None, p.shown_key is None and not p.busy.bar.isHidden()

        panel, early, armed = t.user(f"command Sketchwb_Fit ({what})", command, kind="open")
        Gui.Selection.clearSelection()
        t.wait_until(lambda: t.task_buttons()[0] is not None, f"Fit ({what}): task dialog shown", 30.0)
        return panel, early, armed

    panel, early, busy_ok = open_fit(f"{n} points")
    t.check(early and busy_ok, f"Fit on {n} points: the command returns at once, a busy bar on while the first "
            f"fit computes (pending: {early}, busy bar on: {busy_ok})")
    if early:
        t.shot("live_fit_busy", f"Fit panel on a {n}-point polyline just opened: the points as markers and a "
               "busy bar while the first fit computes", settle=False)
    t0 = time.perf_counter()
    t.check(t.wait_until(lambda: panel.idle, "Fit: first fit shown"), "Fit: the first fit arrives")
    mode = t.widget(QtGui.QComboBox, "sketchwbFitMode")
    t.user("sketchwbFitMode = level", mode.setCurrentIndex, mode.findText("level"))
    t.check(t.wait_until(lambda: panel.idle, "Fit: level mode fit shown"), "Fit: the level mode fit arrives")
    text = t.widget(QtGui.QLabel, "sketchwbFitResult").text()
    t.check(f"{n} points -> {2 ** auto + 3} poles (level {auto})" in text,
            f"Fit: automatic level {auto} ({2 ** auto + 3} poles): {text!r}")
    t.say(f"measured: live Fit panel, {n} points: first fit shown {(time.perf_counter() - t0) * 1e3:.0f} ms "
          f"after the panel (worker {panel.fit_ms:.0f} ms)")
    spin = t.widget(QtGui.QSpinBox, "sketchwbFitLevel")
    t0 = time.perf_counter()
    for L in (6, 7, 8):  # one event-loop pass apart: each supersedes the fit before
        t.set(spin, L)
    t.check(t.wait_until(lambda: panel.idle, "Fit: fit of the last level"), "Fit: settled after three changes")
    text = t.widget(QtGui.QLabel, "sketchwbFitResult").text()
    t.check(f"-> {2 ** 8 + 3} poles (level 8)" in text and panel.shown_key == ("level", None, 3, 8, False, None),
            f"Fit: the last of three quick changes is shown: {text!r}")
    t.say(f"measured: live Fit, three level changes in a row: the last one's fit shown "
          f"{(time.perf_counter() - t0) * 1e3:.0f} ms after the first change (worker {panel.fit_ms:.0f} ms)")
    t.shot("live_fit_panel", f"Fit panel on the {n}-point polyline at level 8 (259 poles)")
    t.set(spin, 9)
    t.click("ok")
    t.check(panel.closed or panel.ok_pending, "Fit: OK right after a change commits or waits for the fit")
    t.wait_until(lambda: panel.closed, "Fit: OK committed once the fit was there")
    new = [o for o in doc.Objects if o.Name not in before[0] and o.Name.startswith("Fit")]
    t.check(len(new) == 1 and new[0].isValid() and (new[0].Level, new[0].PoleCount) == (9, 2 ** 9 + 3),
            f"Fit: OK during the fit made one Fit at level 9 ({[(o.Name, o.Level, o.PoleCount) for o in new]})")
    doc.undo()
    t.process(3)
    t.check(t.doc_state(doc)[0] == before[0], "Fit: undo removes it")
    panel, early, _ok = open_fit("Cancel at once")
    t.click("cancel")
    t.check(panel.closed and t.doc_state(doc)[0] == before[0] and t.previews() == 0,
            f"Fit: Cancel while the fit computes (pending: {early}) closes the panel, document unchanged")
    doc.removeObject(poly.Name)
    doc.recompute()


STEPS = [step_live_fit, step_live_smooth_1027, step_live_smooth_10k]
