"""GUI steps of the stroke recorder with real X events (run by tests/gui/gui_test.py).

A recorded $1 rectangle (../shared/data/strokes) is drawn in the Sketch
stroke panel by ``xdotool`` - XTest pointer events the X server delivers to
FreeCAD like a real mouse's - at the recorded times, scaled into the 3D view's
screen rectangle.  A Python thread feeds ``xdotool -`` one command at each
recorded time, so FreeCAD's event loop runs freely meanwhile.  The stroke is
drawn twice: with the view as it is, and with every redraw made 40 ms slower
(a Coin callback node that sleeps), so that the view redraws far fewer times
than samples arrive.  Each time, the recorder must get at least
:data:`MIN_SHARE` of the samples sent (it counts them: ``sample_count``), the
times must be the events' own, the live line must have been drawn on its
timer (fewer updates than samples), and the rectangle must give 4 segments
(3 corners and the closing point), a closed stroke.  OK is clicked as soon as
the slowed stroke ends, while the worker still analyses it: the panel must
wait (event loop running), then commit both rectangles without an error.

A second step sends pen events (``QTabletEvent``, made in the test: Xvfb has
no tablet) with pressures and timestamps of their own, and a mouse move in
between: the stroke must keep every pen sample, its pressure and its times,
and ignore the mouse move.

The xdotool step is skipped with a message without the shared data, without ``xdotool`` (a
failure when ``CI=true``) or when Qt does not run on X11.
"""

import os
import shutil
import subprocess
import threading
import time

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

#: At least this share of the samples sent must reach the recorder.
MIN_SHARE = 0.95
#: Each redraw of the slowed view sleeps this long (s).
SLOW_REDRAW_S = 0.04
#: The part of the view's smaller side the stroke spans.
FILL = 0.55


# ------------------------------------------------------------------ helpers
def _viewport():
    return Gui.ActiveDocument.ActiveView.graphicsView().viewport()


def _rectangle(t):
    """The first rectangle of subject s02 in the shared $1 strokes (pixels y down, times ms)."""
    from sketchwb_core.points_io import read_strokes

    path = os.path.join(t.needs_shared(": it replays a recorded stroke"), "strokes", "dollar1-s02-s05.jsonl")
    if not os.path.isfile(path):
        t.skip(f"{path} is absent from the shared data")
    for s in read_strokes(path):
        if s.meta["class"] == "rectangle" and s.meta["subject"] == "s02":
            return s
    raise AssertionError(f"no rectangle of subject s02 in {path}")


def screen_pixels(xy, times, widget, fill=FILL):
    """The stroke ``xy`` (pixels, y down) scaled into the middle of ``widget``, in X screen
    pixels (``mapToGlobal``); repeats of a pixel dropped (no motion event would follow).
    Returns ``(pixels (n, 2) int, times (n,))``."""
    import numpy as np

    lo, hi = xy.min(axis=0), xy.max(axis=0)
    w, h = widget.width(), widget.height()
    k = fill * min(w / max(hi[0] - lo[0], 1e-9), h / max(hi[1] - lo[1], 1e-9))
    mid = (lo + hi) / 2
    origin = widget.mapToGlobal(QtCore.QPoint(0, 0))
    r = widget.devicePixelRatioF() if hasattr(widget, "devicePixelRatioF") else 1.0
    gx = (origin.x() + w / 2 + k * (xy[:, 0] - mid[0])) * r
    gy = (origin.y() + h / 2 + k * (xy[:, 1] - mid[1])) * r
    P = np.c_[np.round(gx), np.round(gy)].astype(int)
    keep = np.r_[True, np.any(P[1:] != P[:-1], axis=1)]
    return P[keep], np.asarray(times, dtype=float)[keep]


class XdoStroke(threading.Thread):
    """Press, move through ``pixels`` at ``times`` (ms), release: one ``xdotool -`` process
    fed a command at each due time from this thread."""

    def __init__(self, xdotool, pixels, times, lead_s=0.3):
        super().__init__(name="sketchwb-xdotool", daemon=True)
        self.cmd = [xdotool, "-"]
        self.pixels, self.times, self.lead_s = pixels, times, lead_s
        self.sent = 0
        self.late_ms = 0.0
        self.duration_ms = float("nan")
        self.rc = None
        self.error = ""

    def run(self):
        try:
            proc = subprocess.Popen(self.cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                    stderr=subprocess.PIPE, text=True, env=dict(os.environ))

            def send(line):
                proc.stdin.write(line + "\n")
                proc.stdin.flush()

            (x, y) = self.pixels[0]
            send(f"mousemove --sync {x} {y}")
            time.sleep(self.lead_s)  # hover first, as a hand does before it presses
            t0 = time.perf_counter()
            send("mousedown 1")
            self.sent = 1
            for k in range(1, len(self.pixels)):
                due = t0 + (self.times[k] - self.times[0]) / 1e3
                wait = due - time.perf_counter()
                if wait > 0:
                    time.sleep(wait)
                else:
                    self.late_ms = max(self.late_ms, -wait * 1e3)
                x, y = self.pixels[k]
                send(f"mousemove --sync {x} {y}")
                self.sent += 1
            send("mouseup 1")
            self.duration_ms = (time.perf_counter() - t0) * 1e3
            send("mousemove --sync 2 2")  # out of the view, so that no later step hovers on it
            proc.stdin.close()
            self.rc = proc.wait(timeout=60)
            self.error = proc.stderr.read().strip()
        except Exception as err:  # noqa: BLE001 - reported by the step
            self.error = f"{type(err).__name__}: {err}"


class SlowRedraw:
    """A Coin callback node in the scene graph that sleeps :data:`SLOW_REDRAW_S` at each
    GL render traversal (the view then redraws at most ~20 times a second); counts them."""

    def __init__(self, view):
        from pivy import coin

        self.renders = 0
        self.scene = view.getSceneGraph()
        self.node = coin.SoCallback()
        self.node.setName("SketchwbSlowRedraw")
        gl = coin.SoGLRenderAction.getClassTypeId()

        def slow(_data, action):
            if action.isOfType(gl):
                self.renders += 1
                time.sleep(SLOW_REDRAW_S)

        self._fn = slow  # kept alive while the node calls it
        self.node.setCallback(slow)
        self.scene.insertChild(self.node, 0)

    def remove(self):
        idx = self.scene.findChild(self.node)
        if idx >= 0:
            self.scene.removeChild(idx)


def _xdotool(t):
    """The xdotool executable, or a skip (a failure in CI, where it must be installed)."""
    if QtGui.QGuiApplication.platformName() != "xcb":
        t.skip(f"Qt runs on {QtGui.QGuiApplication.platformName()!r}, not X11: xdotool cannot reach it")
    if not os.environ.get("DISPLAY"):
        t.skip("no DISPLAY: no X server for xdotool")
    exe = shutil.which("xdotool")
    if exe is None:
        if os.environ.get("CI") == "true":
            raise AssertionError("xdotool is not installed; in CI the real-X-event stroke test must run "
                                 "(Debian: apt-get install xdotool)")
        t.skip("xdotool is not installed (Debian: apt-get install xdotool): no real X events")
    return exe


def draw(t, p, exe, pixels, times, label, slow=None, ok_early=False):
    """Draw the stroke with xdotool, wait until the panel analysed it; the measured figures.
    ``ok_early``: click OK as soon as the stroke has ended (the analysis still running)."""
    rec = p.recorder
    n0, r0 = p.session.n_strokes, (slow.renders if slow else 0)
    th = XdoStroke(exe, pixels, times)
    t.act(f"xdotool stroke ({label})", "stroke")
    t.hb.resume()
    th.start()
    if ok_early:
        a0 = len(p.analysis_ms)
        ended = t.wait_until(lambda: p.busy or len(p.analysis_ms) > a0, f"{label}: xdotool stroke ended",
                             timeout_s=times[-1] / 1e3 + 90.0)
        t.check(ended, f"{label}: the stroke ended")
        ok, _cancel = t.task_buttons()
        t.clear_report()
        busy = p.busy
        t.user("OK clicked while the stroke is analysed", ok.click, kind="commit")
        if busy and p.busy:
            t.check(p.ok_pending and not p.closed, f"{label}: OK while the stroke is analysed waits for it, the "
                    f"event loop running (waiting {p.ok_pending}, closed {p.closed})")
        else:
            t.say(f"{label}: the analysis had ended before OK was clicked (OK did not have to wait)")
    done = t.wait_until(lambda: not th.is_alive() and not rec.drawing and (p.closed if ok_early else p.idle),
                        f"{label}: xdotool stroke sent, recorded and analysed",
                        timeout_s=times[-1] / 1e3 + 90.0)
    t.act(f"after the xdotool stroke ({label})")
    t.check(done, f"{label}: the stroke ended and was analysed (xdotool alive: {th.is_alive()}, "
            f"recorder drawing: {rec.drawing}, panel idle: {p.idle})")
    if ok_early:
        report = t.report_text()
        t.check("Traceback" not in report and "Error" not in report,
                f"{label}: the OK that waited committed without an error in the report view ({report[-300:]!r})")
    t.check(th.rc == 0 and not th.error, f"{label}: xdotool ran (exit {th.rc}, {th.error!r})")
    got = rec.sample_count
    renders = (slow.renders - r0) if slow else None
    rt = rec.times
    span = rt[-1] - rt[0] if len(rt) > 1 else 0.0
    worker_ms = p.analysis_ms[-1] if p.analysis_ms else float("nan")
    t.say(f"measured: real X events, {label}: {th.sent} samples sent by xdotool over {th.duration_ms:.0f} ms "
          f"(latest command {th.late_ms:.0f} ms late), {got} recorded ({rec.event_count} pointer events), "
          f"{rec.live_updates} live-line updates"
          + (f", {renders} slowed redraws" if slow else "")
          + f"; recorded times span {span:.0f} ms; analysis {worker_ms:.0f} ms"
          f" in the worker, stroke end -> segments shown {p.last_stroke_ms:.0f} ms (showing them "
          f"{p.last_view_ms:.0f} ms in the GUI thread)")
    t.check(rec.filtered, f"{label}: the recorder takes the viewport's Qt events (event filter installed)")
    t.check(got >= MIN_SHARE * th.sent, f"{label}: {got} of {th.sent} samples sent reached the recorder "
            f"(at least {MIN_SHARE:.0%})")
    t.check(got <= th.sent + 1, f"{label}: no more samples recorded ({got}) than sent ({th.sent}) plus the release")
    t.check(not rec.clock_times and all(b >= a for a, b in zip(rt, rt[1:])),
            f"{label}: sample times are the X events' own timestamps, never decreasing")
    t.check(0.5 * th.duration_ms <= span <= 1.5 * th.duration_ms + 100,
            f"{label}: the recorded times span {span:.0f} ms, the stroke was sent over {th.duration_ms:.0f} ms")
    from freecad_sketchwb.gui.stroke_recorder import LIVE_MS

    # on a timer, not per event: at most one update per LIVE_MS of the stroke (a loaded machine
    # delays the timer, giving fewer), and fewer updates than samples
    most = min(got - 1, 1.5 * th.duration_ms / LIVE_MS + 3)  # 1.5: events queued behind a redraw arrive late
    t.check(1 <= rec.live_updates <= most, f"{label}: the live line followed the stroke on its {LIVE_MS} ms timer "
            f"({rec.live_updates} updates for {got} samples over {th.duration_ms:.0f} ms; at most {most:.0f})")
    if slow is not None:
        t.check(renders is not None and 1 <= renders < 0.6 * th.sent,
                f"{label}: the view redrew {renders} times for {th.sent} samples (slowed: fewer redraws than samples)")
    sess = p.session
    if not t.check(sess.n_strokes == n0 + 1, f"{label}: one stroke added ({sess.n_strokes - n0})"):
        return got, th.sent
    k = sess.n_strokes - 1
    t.check(sess.closed(k), f"{label}: the rectangle stroke is closed")
    t.check(sess.state(k).n_segments == 4, f"{label}: rectangle in 4 segments ({sess.state(k).n_segments}: "
            "3 corners and the closing point)")
    return got, th.sent


# --------------------------------------------------------------------- steps
def step_recorder_xdotool_rectangle(t):
    s = _rectangle(t)
    exe = _xdotool(t)
    import numpy as np

    doc = App.newDocument("RecorderX")
    t.settle()
    view = Gui.ActiveDocument.ActiveView
    view.viewTop()
    view.setCameraType("Orthographic")
    t.settle()
    before = t.doc_state(doc)
    t.run_command("Sketchwb_SketchStroke")
    p = t.panel()
    w = _viewport()
    t.mw.activateWindow()
    t.settle()
    pixels, times = screen_pixels(np.asarray(s.xy, dtype=float), s.t, w)
    t.say(f"rectangle s02 rep {s.meta['rep']}: {len(s.xy)} recorded samples, {len(pixels)} distinct screen pixels, "
          f"{times[-1] - times[0]:.0f} ms; view {w.width()} x {w.height()} px at screen "
          f"({w.mapToGlobal(QtCore.QPoint(0, 0)).x()}, {w.mapToGlobal(QtCore.QPoint(0, 0)).y()})")
    try:
        draw(t, p, exe, pixels, times, "view as it is")
        slow = SlowRedraw(view)
        try:
            t.shot("recorder_01_xdotool", "a rectangle drawn with real X events (xdotool) in the Sketch stroke "
                   "panel: 4 segments", settle=True)
            draw(t, p, exe, pixels, times, f"every redraw {SLOW_REDRAW_S * 1e3:.0f} ms slower", slow, ok_early=True)
        finally:
            slow.remove()
    finally:
        if not p.closed:
            t.click("cancel")
    after = t.doc_state(doc)
    t.check(after[2] == before[2] + 1 and after[1][:1] == ["Sketch stroke"],
            f"OK committed the strokes as one undo step ({after[1][:2]})")
    sk = doc.getObject("SketchStroke")
    if t.check(sk is not None, "OK: the sketch SketchStroke created"):
        t.check(len(sk.Geometry) == 8, f"OK: both rectangles in the sketch, 4 geometries each ({len(sk.Geometry)})")
        t.check(sk.solve() == 0, "the sketch solves")
    t.shot("recorder_02_sketch", "the sketch of the two xdotool rectangles (the second drawn with every redraw "
           "40 ms slower, OK clicked while it was analysed)")
    App.closeDocument(doc.Name)
    t.settle()


def _tablet_event(kind, pos, gpos, pressure, button, buttons):
    """A QTabletEvent of a pen (Qt 5 and Qt 6 constructors); None when neither is available."""
    QT = QtGui.QTabletEvent
    try:  # Qt 5
        return QT(kind, pos, gpos, QT.Stylus, QT.Pen, pressure, 0, 0, 0.0, 0.0, 0, QtCore.Qt.NoModifier, 1,
                  button, buttons)
    except (TypeError, AttributeError):
        pass
    try:  # Qt 6
        dev = QtGui.QPointingDevice.primaryPointingDevice()
        return QT(kind, dev, pos, gpos, pressure, 0.0, 0.0, 0.0, 0.0, 0.0, QtCore.Qt.NoModifier, button, buttons)
    except (TypeError, AttributeError):
        return None


def step_recorder_tablet_events(t):
    """Pen events (made here, this X server has no tablet) carry pressure and their own timestamps
    into the stroke; mouse events Qt would make up from them during the stroke are ignored."""
    import numpy as np

    doc = App.newDocument("RecorderPen")
    t.settle()
    view = Gui.ActiveDocument.ActiveView
    view.viewTop()
    view.setCameraType("Orthographic")
    t.settle()
    t.run_command("Sketchwb_SketchStroke")
    p = t.panel()
    w = _viewport()
    try:
        n = 60
        u = np.linspace(0.0, 1.0, n)
        cx, cy, r = w.width() / 2, w.height() / 2, 0.3 * min(w.width(), w.height())
        pix = np.c_[cx + r * np.cos(np.pi * u), cy - 0.6 * r * np.sin(np.pi * u)]  # an arch, y down
        pressure = 0.2 + 0.7 * np.sin(np.pi * u)
        stamps = 5_000_000 + np.cumsum(np.r_[0, np.full(n - 1, 7)])  # the pen's own clock, ms
        L, N = QtCore.Qt.LeftButton, QtCore.Qt.NoButton
        E = QtCore.QEvent
        first = _tablet_event(E.TabletPress, QtCore.QPointF(*pix[0]), QtCore.QPointF(*pix[0]), 0.5, L, L)
        if first is None or not hasattr(first, "setTimestamp"):
            t.skip("QTabletEvent cannot be made with this Qt binding (no constructor or setTimestamp)")
        rec = p.recorder
        accepted = []
        t.act("pen events sent to the view", "stroke")
        for k in range(n):
            kind = E.TabletPress if k == 0 else (E.TabletRelease if k == n - 1 else E.TabletMove)
            pos = QtCore.QPointF(float(pix[k, 0]), float(pix[k, 1]))
            ev = _tablet_event(kind, pos, QtCore.QPointF(w.mapToGlobal(pos.toPoint())), float(pressure[k]),
                               N if kind == E.TabletMove else L, N if kind == E.TabletRelease else L)
            ev.setTimestamp(int(stamps[k]))
            QtGui.QApplication.sendEvent(w, ev)
            accepted.append(ev.isAccepted())
            if k == n // 2:  # a mouse move made up from the pen: not a sample
                off = QtCore.QPointF(float(pix[k, 0]) + 40, float(pix[k, 1]) + 40)
                QtGui.QApplication.sendEvent(w, QtGui.QMouseEvent(E.MouseMove, off, N, L, QtCore.Qt.NoModifier))
        t.settle("pen stroke analysed")
        t.check(all(accepted), "the recorder accepted every pen event (Qt makes no mouse events of them)")
        t.check(rec.source == "tablet" and not rec.clock_times, f"a pen stroke, timed by its events ({rec.source})")
        t.check(rec.sample_count == n, f"every pen sample recorded ({rec.sample_count} of {n}; the mouse move "
                "in between ignored)")
        sess = p.session
        if t.check(sess.n_strokes == 1, f"the pen stroke analysed and added ({sess.n_strokes})"):
            m = sess.model(0)
            t.check(m.pressure is not None and np.allclose(m.pressure, pressure, atol=1e-6),
                    "the stroke keeps each sample's pen pressure")
            t.check(m.times is not None and np.allclose(m.times, stamps - stamps[0]),
                    f"sample times are the pen events' timestamps from the press (last {m.times[-1]:.0f} ms)")
            # the samples are where the pixels are on the plane: the top view, orthographic, so the
            # same scale in x and y, x to the right and y up (the arch's top above its ends)
            span = np.ptp(m.raw, axis=0)
            want = np.ptp(pix[:, 1]) / np.ptp(pix[:, 0])
            t.check(abs(span[1] / span[0] - want) < 0.02 and m.raw[n // 2, 1] > m.raw[0, 1] + 0.5 * span[1],
                    f"the pen samples keep the arch's shape on the plane (height/width {span[1] / span[0]:.3f}, "
                    f"drawn {want:.3f}; its top above its ends)")
    finally:
        if not p.closed:
            t.click("cancel")
    App.closeDocument(doc.Name)
    t.settle()


STEPS = [step_recorder_xdotool_rectangle, step_recorder_tablet_events]
