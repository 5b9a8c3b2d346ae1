"""GUI test of the sketchwb workbench, run by FreeCAD itself (tests/gui/run_gui_tests.sh).

``freecad tests/gui/gui_test.py`` under Xvfb, with sketchwb installed as an
addon in a temporary user folder (tests/gui/fc_env.sh).  Once the main window
is up, the test activates the workbench, builds a document, selects edges and
drives every command through its task panel the way a user would: it finds
the panel's widgets by object name, moves the slider, picks the continuity,
clicks OK or Cancel.  It checks the document after each step (objects, undo
stack, the source untouched), measures the Smooth slider step on a curve with
2**10 + 3 = 1027 poles, and saves screenshots.

No step waits a fixed time: each waits for the condition it checks
(:meth:`GuiTest.wait_until`, a generous timeout, the time it took logged), and
:meth:`GuiTest.settle` waits until every open sketchwb panel shows the current
inputs and no readout worker runs.  User actions (commands, clicks, widget
changes: :meth:`GuiTest.user`) are delivered from the event loop, as Qt
delivers real ones.  A heartbeat (a 10 ms ``QTimer``) records the longest
event-loop gap during each step, per kind of action (:data:`GAP_KINDS`), in
wall-clock time and in CPU time of the GUI thread: a step that drives a
command fails when an input (or what the panel does after it: its timers, its
workers' results) kept the GUI thread computing for more than
:data:`MAX_GAP_MS` between two loop passes (with SKETCHWB_GUI_WALL_GAPS=1 the
wall-clock gap is checked too, for an unloaded machine; with
SKETCHWB_GUI_STRICT_GAPS=1 panel opening, OK and strokes as well).  The test's
own work between actions is not counted (every wait restarts the heartbeat;
:meth:`GuiTest.offloop`).  The gaps are printed as ``loop gap`` lines and
written to the result file.
Steps needing the shared data (``$SKETCHWB_SHARED_DATA``, else
``../shared/data`` beside the checkout) skip with a message when it is absent.

FreeCAD's own exit status says nothing about the script, so the outcome goes
to a JSON file ($SKETCHWB_GUI_RESULT) that the shell script checks; the log
goes to $SKETCHWB_SCREENSHOTS/gui_test.log next to the screenshots.
"""

import contextlib
import json
import math
import os
import statistics
import sys
import tempfile
import time
import traceback

STARTUP_MODULES = frozenset(sys.modules)  # FreeCAD is up, the workbench not yet activated

try:
    import FreeCAD as App

    _GUI_UP = bool(App.GuiUp)
except ImportError:
    _GUI_UP = False
if not _GUI_UP:  # collected by pytest (the name matches *_test.py): a GUI script, not a test module
    import pytest

    pytest.skip("tests/gui/gui_test.py runs in FreeCAD's GUI: bash tests/gui/run_gui_tests.sh",
                allow_module_level=True)

import FreeCADGui as Gui  # noqa: E402
from PySide import QtCore, QtGui  # noqa: E402

ROOT = os.environ.get("SKETCHWB_ROOT") or os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SHOTS = os.environ.get("SKETCHWB_SCREENSHOTS", "/tmp/sketchwb-screens")
RESULT = os.environ.get("SKETCHWB_GUI_RESULT", os.path.join(SHOTS, "result.json"))
#: The slider step must stay below this (the issue's requirement): median and 90th percentile.
STEP_BUDGET_MS = 30.0
TIMING_LEVEL = 10  # 2**10 + 3 = 1027 poles
TIMING_STEPS = 80
#: A step driving a command fails when the event loop was blocked longer than this (the goal: 100 ms).
MAX_GAP_MS = 250.0
HEARTBEAT_MS = 10
#: Generous: a loaded 2-core machine; the time each wait took is logged.
WAIT_TIMEOUT_S = 120.0
#: Steps that set the test up (documents, data, FreeCAD's own save) rather than drive a command:
#: their longest gap is printed, not checked.
GAP_EXEMPT = frozenset({"step_icons", "step_startup", "step_activate", "step_scene", "step_save_reopen",
                        "steps_workbench.step_wb_scene", "steps_workbench.step_wb_save_reopen",
                        "steps_workbench.step_wb_old_document"})


def shared_data_dir():
    """``$SKETCHWB_SHARED_DATA`` (when set, only it), else ``../shared/data`` beside the checkout; None if absent."""
    env = os.environ.get("SKETCHWB_SHARED_DATA")
    path = env if env else os.path.join(os.path.dirname(ROOT), "shared", "data")
    return path if os.path.isdir(path) else None


class Skip(Exception):
    """Raised by a step that cannot run here (the message says why)."""


#: Kinds of event-loop block the heartbeat tells apart.  "input": a widget change, a click in the view,
#: Cancel, and everything the panel does afterwards (its timers, the results of its workers
#: arriving): checked against MAX_GAP_MS.  "open" (a command building its panel), "commit" (OK
#: running make_x and the recompute), "stroke" (pen events replayed into the Sketch stroke panel)
#: and "setup" (the test's own document set-up): printed; checked too with SKETCHWB_GUI_STRICT_GAPS=1.
GAP_KINDS = ("input", "open", "commit", "stroke", "setup")
STRICT_GAPS = os.environ.get("SKETCHWB_GUI_STRICT_GAPS", "") not in ("", "0")
#: Check the wall-clock gaps too (meaningful on an unloaded machine; under load the OS
#: scheduler stretches every gap, whatever the code does).
WALL_GAPS = os.environ.get("SKETCHWB_GUI_WALL_GAPS", "") not in ("", "0")


class Heartbeat:
    """A 10 ms timer: the longest gap between its ticks is the longest time the event loop was
    blocked, kept per kind of action (:data:`GAP_KINDS`), both in wall-clock time and in CPU
    time of the GUI thread over the gap.  The CPU time is what the code run from the loop cost
    (the same on a loaded machine, where the wall-clock gap also holds the time the OS gave to
    other processes); a wall-clock gap much longer than its CPU time while a worker runs is the
    GUI thread waiting for the GIL (or the machine's load)."""

    def __init__(self):
        self.timer = QtCore.QTimer()
        self.timer.setInterval(HEARTBEAT_MS)
        self.timer.timeout.connect(self._tick)
        self.reset()

    def reset(self, what=""):
        self.resume()
        self.worst = {}  # kind -> (wall seconds, action)
        self.worst_cpu = {}  # kind -> (GUI-thread CPU seconds, action)
        self.kind, self.action = "setup", what
        self.long = []  # (wall seconds, cpu seconds, kind, action) over 100 ms

    @property
    def max_gap(self):
        return max((v[0] for v in self.worst.values()), default=0.0)

    def _record(self, gap, cpu, kind, what):
        if gap > self.worst.get(kind, (0.0, ""))[0]:
            self.worst[kind] = (gap, what)
        if cpu > self.worst_cpu.get(kind, (0.0, ""))[0]:
            self.worst_cpu[kind] = (cpu, what)
        if gap > 0.1:
            self.long.append((gap, cpu, kind, what))

    def _tick(self):
        now, cpu = time.perf_counter(), time.thread_time()
        self._record(now - self.last, cpu - self.last_cpu, self.kind, self.action)
        self.last, self.last_cpu = now, cpu

    def resume(self):
        """The test's own work just ended: what follows is measured from now."""
        self.last, self.last_cpu = time.perf_counter(), time.thread_time()

    def blocked(self, seconds, cpu, kind, what):
        """A user action ran ``seconds`` (``cpu`` of them computing) in the GUI thread, from the event loop."""
        self._record(seconds, cpu, kind, what)


class GuiTest:
    def __init__(self):
        os.makedirs(SHOTS, exist_ok=True)
        self.log = open(os.path.join(SHOTS, "gui_test.log"), "w")
        self.failures = []
        self.checks = 0
        self.timings = {}
        self.shots = []
        self.skips = []
        self.gaps = {}
        self.waits = []
        self.mw = Gui.getMainWindow()
        self.shared = shared_data_dir()
        self.hb = Heartbeat()
        self.hb.timer.start()

    # ------------------------------------------------------------ plumbing
    def say(self, msg):
        """To the log file only (stdout would land in the report view)."""
        self.log.write(msg + "\n")
        self.log.flush()

    def check(self, cond, what):
        self.checks += 1
        if cond:
            self.say(f"ok    {what}")
        else:
            self.failures.append(what)
            self.say(f"FAIL  {what}")
        return bool(cond)

    def act(self, what, kind="input"):
        """Name the user action now driven (the heartbeat says which one blocked the loop longest)."""
        self.hb.kind, self.hb.action = kind, what

    def user(self, what, fn, *args, kind="input"):
        """Do a user action (a widget change, a click, a command) the way Qt delivers one: from
        the event loop (a zero timer), timed; the heartbeat sees what it blocks.  Returns fn's value."""
        box = {}

        def run():
            t0, c0 = time.perf_counter(), time.thread_time()
            try:
                box["value"] = fn(*args)
            except BaseException as err:  # raised in the step below, not swallowed by Qt
                box["error"] = err
            box["cpu"] = time.thread_time() - c0
            box["s"] = time.perf_counter() - t0

        self.act(what, kind)
        self.hb.resume()
        QtCore.QTimer.singleShot(0, run)
        end = time.perf_counter() + WAIT_TIMEOUT_S
        while "s" not in box and time.perf_counter() < end:
            QtGui.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 20)
        if "s" not in box:
            raise AssertionError(f"{what}: not delivered by the event loop in {WAIT_TIMEOUT_S:g} s")
        self.hb.blocked(box["s"], box["cpu"], kind, what)
        # what follows (the panel's timers, its workers' results) is of the same kind: after an
        # input more input work, after OK the rest of the commit (a panel that finishes on a timer)
        self.act(f"after {what}", kind)
        self.hb.resume()
        if "error" in box:
            raise box["error"]
        return box.get("value")

    def set(self, widget, value, what=None):
        """``widget.setValue(value)`` as a user action (:meth:`user`)."""
        return self.user(what or f"{widget.objectName()} = {value}", widget.setValue, value)

    @contextlib.contextmanager
    def offloop(self):
        """The test's own work (reference computations, timed loops measured step by step):
        not counted as the command blocking the event loop."""
        try:
            yield
        finally:
            self.hb.resume()

    def skip(self, why):
        raise Skip(why)

    def needs_shared(self, what=""):
        """Skip the step when the shared data is absent."""
        if self.shared is None:
            where = os.environ.get("SKETCHWB_SHARED_DATA") or os.path.join(os.path.dirname(ROOT), "shared", "data")
            self.skip(f"shared data not found ({where} is absent; set SKETCHWB_SHARED_DATA to its folder){what}")
        return self.shared

    def wait_until(self, cond, what, timeout_s=WAIT_TIMEOUT_S, quiet=False):
        """Run the event loop until ``cond()`` holds (True) or ``timeout_s`` passed (False);
        the time it took is logged."""
        self.hb.resume()  # the test's own code before the wait is not the command blocking the loop
        t0 = time.perf_counter()
        end = t0 + timeout_s
        ok = bool(cond())
        while not ok and time.perf_counter() < end:
            QtGui.QApplication.processEvents(QtCore.QEventLoop.AllEvents, 20)
            time.sleep(0.002)
            ok = bool(cond())
        QtGui.QApplication.processEvents()
        ms = (time.perf_counter() - t0) * 1e3
        self.waits.append(ms)
        if not ok:
            self.say(f"wait   {what}: NOT reached after {ms:.0f} ms")
        elif not quiet or ms > 200:
            self.say(f"wait   {what}: {ms:.0f} ms")
        return ok

    def idle(self):
        from freecad_sketchwb.gui.panel_base import open_panels

        return all(getattr(p, "idle", True) for p in open_panels())

    def settle(self, what="panels idle", timeout_s=WAIT_TIMEOUT_S):
        """Pending events handled, every open sketchwb panel's readouts current
        (no debounce timer, no worker job outstanding)."""
        self.hb.resume()  # the test's own code before (a recompute of its own) is not counted
        QtGui.QApplication.processEvents()
        ok = self.wait_until(self.idle, what, timeout_s, quiet=True)
        QtGui.QApplication.processEvents()
        return ok

    def process(self, rounds=5):
        """Let the events already posted run (``rounds`` is ignored: this waits for
        the condition, every panel settled, not for a number of rounds)."""
        self.settle()

    def workers_stopped(self, what):
        """After Cancel / close: no readout worker thread is left running."""
        from freecad_sketchwb.gui.worker import running_jobs

        self.check(self.wait_until(lambda: running_jobs() == 0, f"{what}: workers stopped", 30.0),
                   f"{what}: no readout worker left running ({running_jobs()})")

    def shot(self, name, what, settle=True):
        """Screenshot of the main window (the X server's pixels, so the 3D view
        is included); waits for the panels' readouts (deviation) to be current
        (``settle=False``: as they are now, e.g. busy)."""
        if settle:
            self.settle(f"readouts shown before screenshot {name}")
        else:
            self.hb.resume()
            QtGui.QApplication.processEvents()
        with self.offloop():
            self._grab(name, what)

    def _grab(self, name, what):
        Gui.updateGui()
        path = os.path.join(SHOTS, name + ".png")
        screen = QtGui.QApplication.primaryScreen()
        pm = screen.grabWindow(self.mw.winId())
        pm.save(path)
        self.shots.append({"file": name + ".png", "shows": what})
        self.say(f"screenshot {path}: {what}")

    def report_view(self):
        dock = self.mw.findChild(QtGui.QDockWidget, "Report view")
        return dock.widget() if dock is not None else None

    def report_text(self):
        QtGui.QApplication.processEvents()
        w = self.report_view()
        return w.toPlainText() if w is not None else ""

    def clear_report(self):
        w = self.report_view()
        if w is not None:
            w.clear()

    def doc_state(self, doc):
        return ([o.Name for o in doc.Objects], list(doc.UndoNames), doc.UndoCount)

    def previews(self):
        """sketchwb preview nodes under the 3D view's scene graph."""
        sg = Gui.ActiveDocument.ActiveView.getSceneGraph()
        return sum(1 for i in range(sg.getNumChildren()) if sg.getChild(i).getName() == "SketchwbPreview")

    def panel(self):
        from freecad_sketchwb.gui.panel_base import open_panels

        panels = open_panels()
        if len(panels) != 1:
            raise AssertionError(f"expected one open sketchwb panel, found {len(panels)}")
        return panels[0]

    def task_buttons(self):
        """The OK / Cancel buttons of the open task dialog."""
        for box in self.mw.findChildren(QtGui.QDialogButtonBox):
            ok = box.button(QtGui.QDialogButtonBox.Ok)
            cancel = box.button(QtGui.QDialogButtonBox.Cancel)
            if ok is not None and cancel is not None and box.isVisible():
                return ok, cancel
        return None, None

    def widget(self, cls, name):
        w = self.mw.findChild(cls, name)
        if w is None:
            raise AssertionError(f"task panel widget {name} not found")
        return w

    def select(self, obj, sub=None):
        self.act(f"select {obj.Name}{'.' + sub if sub else ''}")
        self.hb.resume()
        Gui.Selection.clearSelection()
        if sub:
            Gui.Selection.addSelection(obj.Document.Name, obj.Name, sub)
        else:
            Gui.Selection.addSelection(obj.Document.Name, obj.Name)
        QtGui.QApplication.processEvents()

    def run_command(self, name):
        self.user(f"command {name}", Gui.runCommand, name, kind="open")
        self.settle(f"{name}: panel settled")

    def click(self, which):
        ok, cancel = self.task_buttons()
        if ok is None:
            raise AssertionError("no task dialog with OK / Cancel is open")
        from freecad_sketchwb.gui.panel_base import open_panels

        panels = open_panels()
        self.user(f"{which} clicked", (ok if which == "ok" else cancel).click,
                  kind="commit" if which == "ok" else "input")
        self.wait_until(lambda: all(p.closed or getattr(p, "ok_pending", False) for p in panels),
                        f"{which}: panel closed (or OK waiting for its result)")
        if any(not p.closed for p in panels):
            return  # OK waits for the readout: the step checks what the panel says meanwhile
        self.settle()
        if which == "cancel":
            self.workers_stopped("Cancel")

    def _tick_final(self):
        """The gap from the last tick to now counts too (a step ending in a blocking call)."""
        self.hb._tick()

    # ------------------------------------------------------------- steps
    def step_icons(self):
        from freecad_sketchwb.gui.resources import icon_path

        names = ["workbench", "fit", "smooth", "info", "segment", "smooth_segment", "remove_knots", "sketch_stroke",
                 "curvature_comb"]
        img = QtGui.QImage(80 * len(names), 80, QtGui.QImage.Format_ARGB32)
        img.fill(QtGui.QColor("white"))
        painter = QtGui.QPainter(img)
        for i, n in enumerate(names):
            pm = QtGui.QIcon(icon_path(n)).pixmap(64, 64)
            self.check(not pm.isNull(), f"icon {n}.svg renders")
            painter.drawPixmap(8 + 80 * i, 8, pm)
        painter.end()
        img.save(os.path.join(SHOTS, "00_icons.png"))
        self.shots.append({"file": "00_icons.png", "shows": f"the {len(names)} icons: " + ", ".join(names)})

    def step_startup(self):
        self.check("SketchwbWorkbench" in Gui.listWorkbenches(), "workbench registered by InitGui.py")
        wb = Gui.getWorkbench("SketchwbWorkbench")
        self.check(os.path.isfile(wb.Icon), f"workbench icon {wb.Icon}")
        for name in ("sketchwb_core", "sketchwb_core.smoothing", "freecad_sketchwb.gui.commands", "freecad_sketchwb.fcbridge.curves", "scipy"):
            self.check(name not in STARTUP_MODULES, f"start-up did not import {name}")
        self.say(f"numpy loaded at start-up (by FreeCAD or another module): {'numpy' in STARTUP_MODULES}")

    def step_activate(self):
        Gui.activateWorkbench("SketchwbWorkbench")
        self.process(10)
        self.check(Gui.activeWorkbench().name() == "SketchwbWorkbench", "workbench activated")
        cmds = Gui.listCommands()
        from freecad_sketchwb.gui import commands as wb_commands

        for n in wb_commands.COMMAND_NAMES:
            self.check(n in cmds, f"command {n} registered")
        bars = [b for b in self.mw.findChildren(QtGui.QToolBar) if b.windowTitle() == "Sketchwb" or b.objectName() == "Sketchwb"]
        texts = [a.text() for b in bars for a in b.actions()]
        self.check(bars and all(t in texts for t in ("Fit", "Smooth", "Info")), f"toolbar Sketchwb with {texts}")
        menus = [c.MENU for c in wb_commands.COMMANDS]
        self.check([t for t in texts if t in menus] == menus, f"the toolbar shows every command in order: {texts}")
        menus = [a.text().replace("&", "") for a in self.mw.menuBar().actions()]
        self.check("Sketchwb" in menus, f"menu Sketchwb in {menus}")
        self.check("sketchwb_core.smoothing" not in sys.modules, "activation imported no numerics (sketchwb_core.smoothing)")

    def step_scene(self):
        import numpy as np
        import Part

        from sketchwb_core.bspline import BSplineCurve, uniform_knots
        from freecad_sketchwb.fcbridge import curves as pb

        V = App.Vector
        self.doc = doc = App.newDocument("GuiTest")
        rng = np.random.default_rng(11)
        m = 2**6 + 3
        u = np.linspace(0, 1, m)
        P = np.c_[40 * u, 8 * np.sin(2 * math.pi * u) + 4 * u] + 0.6 * rng.standard_normal((m, 2))
        self.stroke_curve = BSplineCurve(3, uniform_knots(2**6), P)
        self.stroke = doc.addObject("Part::Feature", "Stroke")
        self.stroke.Shape = pb.to_edge(self.stroke_curve)
        t = np.linspace(0, 1, 60)
        Q = np.c_[40 * t, -14 + 5 * np.cos(3 * t) + 0.4 * rng.standard_normal(60), 0 * t]
        self.poly = doc.addObject("Part::Feature", "Polyline")
        self.poly.Shape = Part.makePolygon([V(*q) for q in Q])
        import Sketcher  # noqa: F401

        self.sketch = doc.addObject("Sketcher::SketchObject", "Sketch")
        self.sketch.Placement = App.Placement(V(0, 22, 0), App.Rotation())
        sk_curve = BSplineCurve(3, uniform_knots(8), np.c_[np.linspace(0, 40, 11), 3 * rng.standard_normal(11)])
        self.sketch.addGeometry(pb.to_geometry(sk_curve), False)
        import Draft

        self.draft = Draft.make_bspline([V(0, -26, 0), V(10, -22, 0), V(20, -28, 0), V(30, -21, 0), V(40, -25, 0)])
        self.box = doc.addObject("Part::Box", "Box")
        self.box.Placement.Base = V(48, -5, 0)
        self.box.Length = self.box.Width = self.box.Height = 8
        doc.recompute()
        Gui.ActiveDocument.ActiveView.viewTop()
        Gui.SendMsgToActiveView("ViewFit")
        dock = self.mw.findChild(QtGui.QDockWidget, "Report view")
        if dock is not None:
            dock.show()
        combo = self.mw.findChild(QtGui.QDockWidget, "Combo View")
        if combo is not None:  # room for the task panels in the screenshots
            self.mw.resizeDocks([combo], [400], QtCore.Qt.Horizontal)
        self.shot("01_scene", "the test document: noisy stroke (B-spline, 67 poles), polyline, sketch B-spline, "
                  "Draft BSpline, a box")

    def step_wrong_selection(self):
        doc = self.doc
        Gui.Selection.clearSelection()
        self.process(2)
        for n in ("Sketchwb_Fit", "Sketchwb_Smooth", "Sketchwb_Info"):
            self.check(not Gui.isCommandActive(n), f"{n} inactive with nothing selected")
        state = self.doc_state(doc)
        for n, word in (("Sketchwb_Smooth", "Smooth"), ("Sketchwb_Fit", "Fit"), ("Sketchwb_Info", "Info")):
            self.clear_report()
            self.select(self.box, "Face1")
            self.run_command(n)
            text = self.report_text()
            self.check(f"sketchwb {word}:" in text and "face" in text and "select" in text,
                       f"{n} on a face says what to select: {text.strip()[-160:]!r}")
            self.check(not Gui.Control.activeDialog(), f"{n} on a face opens no task panel")
        self.check(self.doc_state(doc) == state, "wrong selections changed nothing in the document")
        self.shot("02_wrong_selection", "Smooth/Fit/Info with a box face selected: the report view says what to select")
        Gui.Selection.clearSelection()

    def step_fit(self):
        doc = self.doc
        before = self.doc_state(doc)
        self.select(self.poly)
        self.check(Gui.isCommandActive("Sketchwb_Fit"), "Fit active with a polyline selected")
        self.run_command("Sketchwb_Fit")
        mode = self.widget(QtGui.QComboBox, "sketchwbFitMode")
        mode.setCurrentIndex(mode.findText("level"))
        self.widget(QtGui.QSpinBox, "sketchwbFitLevel").setValue(2)
        self.click("cancel")
        self.check(not Gui.Control.activeDialog() and self.previews() == 0, "Fit panel and preview gone on Cancel")
        self.check(self.doc_state(doc) == before, "Fit + Cancel left objects and undo stack as they were")
        self.select(self.poly)
        self.run_command("Sketchwb_Fit")
        self.check(Gui.Control.activeDialog(), "Fit opened its task panel")
        self.check(self.previews() == 1, "Fit preview added to the 3D view")
        Gui.Selection.clearSelection()
        mode = self.widget(QtGui.QComboBox, "sketchwbFitMode")
        mode.setCurrentIndex(mode.findText("level"))
        self.widget(QtGui.QSpinBox, "sketchwbFitLevel").setValue(3)
        self.widget(QtGui.QCheckBox, "sketchwbFitFilter").setChecked(True)
        self.widget(QtGui.QDoubleSpinBox, "sketchwbFitStrength").setValue(0.5)
        self.process(5)
        self.check(self.doc_state(doc) == before, "Fit panel open: document unchanged")
        self.shot("03_fit_panel", "Fit task panel on the polyline: level 3, tremor filter 0.5; orange preview, points")
        self.click("ok")
        self.check(not Gui.Control.activeDialog(), "Fit panel closed by OK")
        self.check(self.previews() == 0, "Fit preview removed")
        fit = doc.getObject("Fit")
        self.check(fit is not None and fit.isValid(), "Fit object created and valid")
        self.check((fit.Level, fit.TremorFilter, fit.FilterStrength, fit.FitLevel, fit.PoleCount) == (3, True, 0.5, 2.5, 11),
                   f"Fit settings Level/TremorFilter/Strength/FitLevel/Poles = "
                   f"{(fit.Level, fit.TremorFilter, fit.FilterStrength, fit.FitLevel, fit.PoleCount)}")
        after = self.doc_state(doc)
        self.check(after[2] == before[2] + 1 and after[1][0] == "Fit", f"one undo step 'Fit' ({after[1][:3]})")
        self.fit = fit

    def _smooth_panel_widgets(self):
        return (self.widget(QtGui.QSlider, "sketchwbLevelSlider"),
                self.widget(QtGui.QDoubleSpinBox, "sketchwbLevelSpin"),
                self.widget(QtGui.QComboBox, "sketchwbContinuity"))

    def step_smooth_cancel(self):
        doc = self.doc
        before = self.doc_state(doc)
        src_poles = [tuple(p) for p in self.stroke.Shape.Edge1.Curve.getPoles()]
        self.select(self.stroke, "Edge1")
        self.run_command("Sketchwb_Smooth")
        self.check(Gui.Control.activeDialog(), "Smooth opened its task panel")
        self.check(self.previews() == 1, "Smooth preview added to the 3D view")
        Gui.Selection.clearSelection()
        slider, spin, combo = self._smooth_panel_widgets()
        self.check(slider.maximum() == 6 * 100, f"slider runs over levels 0..6 (max {slider.maximum()})")
        combo.setCurrentIndex(combo.findText("C0"))
        slider.setValue(200)
        self.check(abs(spin.value() - 2.0) < 1e-9, f"spin box follows the slider ({spin.value()})")
        self.shot("04_smooth_panel_L2", "Smooth task panel on the stroke, level 2.00, C0: orange preview (7 poles)")
        for v in range(200, 451, 25):  # a drag: one event-loop pass a step, readouts superseded
            self.set(slider, v)
        panel = self.panel()
        self.check(self.wait_until(lambda: panel.deviation_final, "Smooth: deviation after the drag"),
                   "deviation shown once the slider rests")
        self.check("(Hausdorff)" in panel.deviation_label.text() and "4.5" in panel.result_label.text(),
                   f"the deviation shown is for level 4.5: {panel.deviation_label.text()!r}")
        self.shot("05_smooth_panel_L4.5", "Smooth task panel, level 4.50, C0: preview closer to the stroke")
        self.check(self.doc_state(doc) == before, "Smooth panel open while dragging: document unchanged")
        self.click("cancel")
        self.check(not Gui.Control.activeDialog(), "Smooth panel closed by Cancel")
        self.check(self.previews() == 0, "Smooth preview removed on Cancel")
        self.check(self.doc_state(doc) == before, f"Cancel left objects and undo stack as they were {self.doc_state(doc)}")
        self.check([tuple(p) for p in self.stroke.Shape.Edge1.Curve.getPoles()] == src_poles, "source edge untouched")

    def step_smooth_ok(self):
        import numpy as np

        from sketchwb_core.smoothing import smooth
        from freecad_sketchwb.fcbridge import curves as pb

        doc = self.doc
        before = self.doc_state(doc)
        src_poles = [tuple(p) for p in self.stroke.Shape.Edge1.Curve.getPoles()]
        self.select(self.stroke, "Edge1")
        self.run_command("Sketchwb_Smooth")
        slider, spin, combo = self._smooth_panel_widgets()
        combo.setCurrentIndex(combo.findText("C1"))
        slider.setValue(350)
        self.process(3)
        self.click("ok")
        sm = doc.getObject("Smooth")
        self.check(sm is not None and sm.isValid(), "Smooth object created and valid")
        self.check((sm.Level, sm.Continuity, sm.PoleCount) == (3.5, "C1", 19),
                   f"Smooth Level/Continuity/Poles = {(sm.Level, sm.Continuity, sm.PoleCount)}")
        want = smooth(self.stroke_curve, 3.5, "C1").curve
        got = pb.convert_edge(sm.Shape.Edge1).curve
        self.check(np.array_equal(got.poles, want.poles), "Smooth geometry is sketchwb_core.smoothing.smooth(stroke, 3.5, C1)")
        after = self.doc_state(doc)
        self.check(after[2] == before[2] + 1 and after[1][0] == "Smooth", f"one undo step 'Smooth' ({after[1][:3]})")
        self.check([tuple(p) for p in self.stroke.Shape.Edge1.Curve.getPoles()] == src_poles, "source edge untouched")
        self.shot("06_smooth_result", "Smooth result (blue, level 3.5, C1) over the stroke; the Fit result below")
        doc.undo()
        self.process(3)
        self.check(doc.getObject("Smooth") is None and self.doc_state(doc)[0] == before[0], "undo removes the Smooth")
        doc.redo()
        self.process(3)
        self.check(doc.getObject("Smooth") is not None, "redo brings it back")
        self.smooth_obj = doc.getObject("Smooth")

    def step_edit(self):
        doc, sm = self.doc, self.smooth_obj
        before = self.doc_state(doc)
        Gui.ActiveDocument.setEdit(sm.Name, 0)
        self.process(5)
        self.check(Gui.Control.activeDialog(), "double-click (setEdit) opened the Smooth panel")
        slider, spin, combo = self._smooth_panel_widgets()
        self.check(abs(spin.value() - 3.5) < 1e-9 and combo.currentText() == "C1", "edit panel shows Level 3.5, C1")
        slider.setValue(150)
        self.click("cancel")
        self.check(sm.Level == 3.5 and self.doc_state(doc) == before, "edit + Cancel changed nothing")
        Gui.ActiveDocument.setEdit(sm.Name, 0)
        self.process(5)
        slider, spin, combo = self._smooth_panel_widgets()
        slider.setValue(250)
        self.click("ok")
        self.check(not Gui.Control.activeDialog(), "edit panel closed by OK")
        after = self.doc_state(doc)
        self.check(sm.Level == 2.5 and sm.PoleCount == 11 and sm.isValid(), f"edit + OK set Level {sm.Level}")
        self.check(after[2] == before[2] + 1 and after[1][0] == "Edit Smooth", f"one undo step 'Edit Smooth' ({after[1][:2]})")

    def step_other_sources(self):
        doc = self.doc
        for obj, sub, label in ((self.sketch, "Edge1", "sketch B-spline"), (self.draft, None, "Draft BSpline")):
            n = len(doc.Objects)
            self.select(obj, sub)
            self.run_command("Sketchwb_Smooth")
            self.check(Gui.Control.activeDialog(), f"Smooth panel opened on the {label}")
            slider, spin, combo = self._smooth_panel_widgets()
            slider.setValue(max(0, slider.maximum() - 150))
            self.click("ok")
            new = doc.Objects[-1]
            self.check(len(doc.Objects) == n + 1 and new.isValid(), f"Smooth of the {label} created ({new.Label})")
        Gui.Selection.clearSelection()
        self.shot("07_all_results", "all results: Fit, Smooth (edited to 2.5), Smooth of the sketch and of the Draft BSpline")

    def step_info(self):
        doc = self.doc
        before = self.doc_state(doc)
        self.clear_report()
        self.select(self.smooth_obj)
        self.run_command("Sketchwb_Info")
        text = self.report_text()
        for part in ("sketchwb info: Smooth", "degree 3, 11 poles", "knots (multiplicity):", "poles:",
                     "deviation from the source:", "(Hausdorff)"):
            self.check(part in text, f"Info report contains {part!r}")
        self.clear_report()
        self.select(self.stroke, "Edge1")
        self.run_command("Sketchwb_Info")
        text2 = self.report_text()
        self.check("degree 3, 67 poles" in text2 and "converted exactly" in text2, "Info on a plain B-spline edge")
        self.check(self.doc_state(doc) == before, "Info changed nothing in the document")
        self.clear_report()
        self.select(self.smooth_obj)
        self.run_command("Sketchwb_Info")
        self.shot("08_info_report", "Info on the Smooth object: degree, poles, knots, deviation in the report view")

    def step_timing(self):
        import numpy as np

        from sketchwb_core.bspline import BSplineCurve, uniform_knots
        from freecad_sketchwb.fcbridge import curves as pb

        doc = self.doc
        m = 2**TIMING_LEVEL + 3
        rng = np.random.default_rng(5)
        u = np.linspace(0, 1, m)
        P = np.c_[40 * u, -45 + 6 * np.sin(6 * math.pi * u)] + 0.3 * rng.standard_normal((m, 2))
        big = doc.addObject("Part::Feature", "Big")
        big.Shape = pb.to_edge(BSplineCurve(3, uniform_knots(2**TIMING_LEVEL), P))
        doc.recompute()
        Gui.SendMsgToActiveView("ViewFit")
        before = self.doc_state(doc)
        self.select(big, "Edge1")
        t0 = time.perf_counter()
        self.run_command("Sketchwb_Smooth")
        open_ms = (time.perf_counter() - t0) * 1e3
        slider, spin, combo = self._smooth_panel_widgets()
        panel = self.panel()
        Gui.Selection.clearSelection()
        self.check(slider.maximum() == TIMING_LEVEL * 100, f"1027-pole curve: slider over 0..{TIMING_LEVEL}")
        # the deviation readout of a 1027-pole curve: the bound first, then the Hausdorff distance, in a worker
        self.hb.resume()
        combo.setCurrentIndex(combo.findText("C1"))
        slider.setValue(300)
        t0 = time.perf_counter()
        got_bound = self.wait_until(lambda: "bound" in panel.deviation_label.text() or panel.deviation_final,
                                    "1027 poles: deviation bound shown")
        bound_ms = (time.perf_counter() - t0) * 1e3
        bound_text = panel.deviation_label.text()
        self.check(got_bound and ("\u2264" in bound_text or panel.deviation_final),
                   f"1027 poles, level 3: a bound shown first ({bound_text!r}, {bound_ms:.0f} ms after the step)")
        self.shot("09a_timing_bound", "Smooth panel on the 1027-pole curve, level 3, C1: the deviation bound shown "
                  "while the Hausdorff distance is computed in the worker", settle=False)
        self.hb.resume()
        slider.setValue(150)  # supersedes the Hausdorff computation in progress
        t1 = time.perf_counter()
        got = self.wait_until(lambda: panel.deviation_final, "1027 poles: Hausdorff deviation at level 1.5")
        final_ms = (time.perf_counter() - t1) * 1e3
        self.check(got and "(Hausdorff)" in panel.deviation_label.text() and "1.50" in panel.result_label.text(),
                   f"1027 poles, level 1.5: the Hausdorff deviation follows ({panel.deviation_label.text()!r}, "
                   f"{final_ms:.0f} ms after the step)")
        self.say(f"measured: Smooth 1027 poles: deviation bound shown {bound_ms:.0f} ms after a slider step; "
                 f"Hausdorff distance at level 1.5 {final_ms:.0f} ms after its step (worker "
                 f"{panel.deviation_ms:.0f} ms)")
        slider.setValue(250)  # a new readout starts; Cancel below must stop it
        results = {}
        for cont in ("none", "C1"):
            combo.setCurrentIndex(combo.findText(cont))
            values = [int(v) for v in rng.integers(0, slider.maximum() + 1, TIMING_STEPS)]
            for v in values[:5]:  # warm-up: constrained solves are cached per level
                slider.setValue(v)
            steps, cpu, redraws, computes = [], [], [], []
            for v in values:  # timed one by one below (no event-loop pass between: no readout starts)
                self.hb.resume()
                if v == slider.value():
                    v = (v + 7) % (slider.maximum() + 1)
                t0, c0 = time.perf_counter(), time.thread_time()
                slider.setValue(v)  # valueChanged -> new poles, display points, Coin update
                t1, c1 = time.perf_counter(), time.thread_time()
                Gui.updateGui()  # the 3D view redraws
                t2 = time.perf_counter()
                steps.append((t1 - t0) * 1e3)
                cpu.append((c1 - c0) * 1e3)
                computes.append(panel.last_step_ms)
                redraws.append((t2 - t1) * 1e3)
            self.hb.resume()
            results[cont] = {
                "step_median_ms": statistics.median(steps),
                "step_p90_ms": sorted(steps)[int(0.9 * len(steps))],
                "step_max_ms": max(steps),
                "step_cpu_median_ms": statistics.median(cpu),
                "step_cpu_p90_ms": sorted(cpu)[int(0.9 * len(cpu))],
                "redraw_median_ms": statistics.median(redraws),
                "compute_median_ms": statistics.median(computes),
                "compute_max_ms": max(computes),
            }
            self.say("steps (ms): " + " ".join(f"{a:.1f}/{b:.1f}" for a, b in zip(steps, computes)))
        slider.setValue(850)
        combo.setCurrentIndex(combo.findText("C1"))
        self.shot("09_timing_panel", "Smooth panel on the 1027-pole curve at level 8.5, C1 (timing run)")
        self.click("cancel")
        self.check(self.doc_state(doc) == before, "timing run: Cancel left the document as it was")
        from freecad_sketchwb.features.smooth import display_samples

        self.timings = {"poles": m, "display_points": display_samples(TIMING_LEVEL), "steps": TIMING_STEPS,
                        "panel_open_ms": open_ms, **{f"{k}_{c}": v for c, d in results.items() for k, v in d.items()}}
        for cont, r in results.items():
            line = (f"slider step, {m} poles, {display_samples(TIMING_LEVEL)} display points, continuity {cont}: "
                    f"median {r['step_median_ms']:.2f} ms, 90% {r['step_p90_ms']:.2f} ms, max {r['step_max_ms']:.2f} ms; "
                    f"of it new poles + display points + Coin update: median {r['compute_median_ms']:.2f} ms, "
                    f"max {r['compute_max_ms']:.2f} ms (then the 3D redraw: median {r['redraw_median_ms']:.1f} ms, "
                    "Xvfb software GL)")
            print(line)
            self.say(line)
            # the GUI thread's own CPU time: wall time also counts the time other processes take the
            # core (the suite must pass with CPU load beside it); both are printed
            self.say(f"slider step CPU time of the GUI thread ({cont}): median {r['step_cpu_median_ms']:.2f} ms, "
                     f"90% {r['step_cpu_p90_ms']:.2f} ms")
            self.check(r["step_cpu_median_ms"] < STEP_BUDGET_MS and r["step_cpu_p90_ms"] < STEP_BUDGET_MS,
                       f"slider step under {STEP_BUDGET_MS:g} ms of GUI-thread CPU time, median and 90th "
                       f"percentile ({cont})")
        self.say(f"Smooth panel opened on the 1027-pole curve in {open_ms:.0f} ms")
        doc.removeObject("Big")
        doc.recompute()

    def step_save_reopen(self):
        import numpy as np

        from freecad_sketchwb.fcbridge import curves as pb

        doc = self.doc
        before = {o.Name: pb.convert_edge(o.Shape.Edge1).curve for o in doc.Objects
                  if getattr(getattr(o, "Proxy", None), "Type", "").startswith("Sketchwb::")}
        path = os.path.join(tempfile.mkdtemp(prefix="sketchwb-gui-"), "gui_test.FCStd")
        doc.saveAs(path)
        App.closeDocument(doc.Name)
        self.process(5)
        doc = self.doc = App.openDocument(path)
        self.process(5)
        for name, want in before.items():
            obj = doc.getObject(name)
            vp = type(obj.ViewObject.Proxy).__name__
            self.check(vp in ("ViewProviderSmooth", "ViewProviderFit"), f"{name}: view provider restored ({vp})")
            obj.touch()
        doc.recompute()
        for name, want in before.items():
            got = pb.convert_edge(doc.getObject(name).Shape.Edge1).curve
            same = got.n_poles == want.n_poles and np.allclose(got.poles, want.poles, rtol=0, atol=1e-12)
            self.check(same, f"{name}: reopened document recomputes to the same geometry")

    def close_dialogs(self):
        """After a failed step: cancel the sketchwb panels still open (their reject
        removes previews and undoes nothing committed), then any other task dialog."""
        try:
            from freecad_sketchwb.gui.panel_base import open_panels

            for p in open_panels():
                try:
                    p.reject()
                except Exception:
                    self.say(traceback.format_exc())
        except Exception:
            self.say(traceback.format_exc())
        if Gui.Control.activeDialog():
            Gui.Control.closeDialog()
        self.process(5)

    def extra_steps(self):
        """Steps of further commands, one module per feature: ``tests/gui/steps_*.py``,
        each with ``STEPS`` = a list of functions taking this GuiTest (run in file order)."""
        import glob
        import importlib.util

        out = []
        for path in sorted(glob.glob(os.path.join(ROOT, "tests", "gui", "steps_*.py"))):
            mod_name = os.path.splitext(os.path.basename(path))[0]
            try:
                spec = importlib.util.spec_from_file_location(f"sketchwb_gui_{mod_name}", path)
                module = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(module)
            except Exception:
                self.failures.append(f"{mod_name} does not import:\n{traceback.format_exc()}")
                continue
            for fn in module.STEPS:
                out.append((f"{mod_name}.{fn.__name__}", lambda fn=fn: fn(self)))
        return out

    # --------------------------------------------------------------- run
    def run(self):
        steps = [self.step_icons, self.step_startup, self.step_activate, self.step_scene, self.step_wrong_selection,
                 self.step_fit, self.step_smooth_cancel, self.step_smooth_ok, self.step_edit,
                 self.step_other_sources, self.step_info, self.step_timing, self.step_save_reopen]
        steps = [(s.__name__, s) for s in steps] + self.extra_steps()
        only = [m for m in os.environ.get("SKETCHWB_GUI_ONLY", "").split(",") if m]
        if only:  # while developing: start-up plus the named step modules (e.g. steps_segment)
            steps = [(n, s) for n, s in steps
                     if n in ("step_startup", "step_activate") or n.split(".")[0] in only]
        for name, step in steps:
            self.say(f"== {name}")
            self.hb.reset(name)
            t0 = time.perf_counter()
            try:
                step()
            except Skip as why:
                self.skips.append(f"{name}: {why}")
                self.say(f"SKIP  {name}: {why}")
                self.close_dialogs()
                continue
            except Exception:
                self.failures.append(f"{name} raised:\n{traceback.format_exc()}")
                self.say(traceback.format_exc())
                self.close_dialogs()
                if name in ("step_startup", "step_activate", "step_scene"):
                    break
            QtGui.QApplication.processEvents()
            self._tick_final()
            worst = {k: (round(v[0] * 1e3, 1), v[1]) for k, v in self.hb.worst.items()}
            cpu = {k: (round(v[0] * 1e3, 1), v[1]) for k, v in self.hb.worst_cpu.items()}
            self.gaps[name] = {"longest_gap_ms": {k: v[0] for k, v in worst.items()},
                               "during": {k: v[1] for k, v in worst.items()},
                               "longest_gui_cpu_ms": {k: v[0] for k, v in cpu.items()},
                               "cpu_during": {k: v[1] for k, v in cpu.items()},
                               "step_s": round(time.perf_counter() - t0, 2), "checked": name not in GAP_EXEMPT}
            self.say(f"loop gap {name}: " + "; ".join(
                f"{k} {worst[k][0]:.0f} ms wall ({worst[k][1]}), {cpu[k][0]:.0f} ms GUI CPU ({cpu[k][1]})"
                for k in GAP_KINDS if k in worst))
            for gap, c, kind, what in sorted(self.hb.long, reverse=True)[:5]:
                self.say(f"   gap {gap * 1e3:.0f} ms wall, {c * 1e3:.0f} ms GUI CPU, {kind}: {what}")
            if name not in GAP_EXEMPT:
                for k in (GAP_KINDS if STRICT_GAPS else ("input",)):
                    if k in cpu:
                        self.check(cpu[k][0] <= MAX_GAP_MS, f"{name}: no {k} kept the GUI thread computing over "
                                   f"{MAX_GAP_MS:g} ms between two loop passes (longest {cpu[k][0]:.0f} ms CPU, "
                                   f"{cpu[k][1]}; wall gap {worst[k][0]:.0f} ms)")
                    if WALL_GAPS and k in worst:
                        self.check(worst[k][0] <= MAX_GAP_MS, f"{name}: the event loop never blocked over "
                                   f"{MAX_GAP_MS:g} ms on {k} (longest {worst[k][0]:.0f} ms, {worst[k][1]})")
        if self.waits:
            self.say(f"waits: {len(self.waits)}, longest {max(self.waits):.0f} ms, total {sum(self.waits) / 1e3:.1f} s")
        for sk in self.skips:
            self.say(f"skipped: {sk}")
        ok = not self.failures
        self.say(f"{self.checks} checks, {len(self.failures)} failures, {len(self.skips)} steps skipped")
        with open(RESULT, "w") as f:
            json.dump({"ok": ok, "checks": self.checks, "failures": self.failures, "skipped": self.skips,
                       "loop_gaps": self.gaps, "timings": self.timings, "screenshots": self.shots}, f, indent=2)
        self.log.close()


def main():
    try:
        GuiTest().run()
    except Exception:
        with open(RESULT, "w") as f:
            json.dump({"ok": False, "failures": [traceback.format_exc()]}, f)
    finally:
        for name in list(App.listDocuments()):
            App.closeDocument(name)
        QtGui.QApplication.instance().quit()


QtCore.QTimer.singleShot(1000, main)
