"""The Sketch stroke task panel: draw strokes, edit levels per segment, undo, commit.

While the panel is open the 3D view records strokes (:mod:`.stroke_recorder`).
Each stroke is analysed on release (:meth:`sketchwb_core.stroke_session.SketchSession.add_stroke`:
fit, tremor filter, segmentation, split, the snapping of its ends; thesis
sections 4.5 and 5) in a worker thread (:mod:`.worker`), so the 3D view keeps
recording and redrawing meanwhile.  Strokes drawn while one is analysed wait
in a queue and are analysed in drawing order; edits made meanwhile (keys,
buttons, the list, the sliders) wait in the same queue, since the session
belongs to the worker while it analyses (:attr:`SketchStrokePanel.busy`).
Each analysed stroke is shown: the raw stroke in grey,
the segments in blue, the proposed split points in red, the selected segment
in orange.  The panel edits the session only (nothing in the document):

* the list selects a whole stroke or one of its segments;
* "Stroke level" moves every segment of the selected stroke, "Segment level"
  the selected segment (real levels, steps of 1/100);
* "C0 / C1" sets the selected segment's continuity (a join is tangent where
  both segments beside it are C1);
* Coarser / Finer (keys ``-`` / ``+`` in the 3D view or the panel, PageDown /
  PageUp in the panel: the view's navigation zooms with them), Undo / Redo (keys ``Z`` / ``Y``, unlimited),
  Drop point (the split point at the end of the selected segment), Delete (the selected stroke);
* an open stroke whose end comes within :data:`SNAP_PIXELS` pixels (or 8 % of its
  length) of a free end of an earlier open stroke is joined to it
  (:meth:`sketchwb_core.stroke_session.SketchSession.add_stroke`): a coincident constraint in the sketch.

The panel is laid out for a narrow combo view (250 px): wrapped labels, short
list rows (the details in each row's tooltip), combo boxes that may shrink.

The output "Sketch: lines, arcs, constraints" reads every stroke again as
lines, arcs, circles and free curves with the constraints a designer would draw
(:mod:`.recognise_controls`: inference tolerances, a list of the constraints to
keep, computed in a worker); the 3D view then shows those primitives.

OK (or Escape / Enter in the 3D view) commits every stroke in one undo
transaction - into the selected sketch, or a new sketch on the drawing plane
(inside the active Part Design Body, attached to the selected planar face when
that face belongs to the same Body or none), or as Part wires - and ends the command; Cancel discards them and leaves the
document as it was.  An OK pressed while strokes are analysed says "finishing..."
and commits once the queue is empty; the event loop runs meanwhile.  Cancel
interrupts the analysis.
"""

from __future__ import annotations

import time

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

from .panel_base import FINISHING, PreviewPanel, spin_row
from .preview import SceneOverlay, add_layer, set_coordinates, set_polylines

__all__ = ["SketchStrokePanel", "StrokeOverlay", "STEPS_PER_LEVEL", "OUTPUTS"]

STEPS_PER_LEVEL = 100
OUTPUTS = ("Sketcher sketch", "Part wires", "Sketch: lines, arcs, constraints")
#: The output index whose strokes are read as lines, arcs and circles (:mod:`.recognise_controls`).
RECOGNISED = 2
RAW_COLOR = (0.55, 0.55, 0.55)
RESULT_COLOR = (0.1, 0.3, 0.8)
SELECTED_COLOR = (1.0, 0.45, 0.0)
POINT_COLOR = (0.85, 0.0, 0.0)
DISPLAY_SAMPLES = 120  # per segment


def _narrow(combo) -> None:
    """A combo box that may get narrower than its longest item (a narrow combo view)."""
    combo.setSizeAdjustPolicy(QtGui.QComboBox.AdjustToMinimumContentsLengthWithIcon)
    combo.setMinimumContentsLength(4)


#: Stroke ends this many screen pixels apart (or closer) are joined, whatever the strokes' size.
SNAP_PIXELS = 10


class StrokeOverlay(SceneOverlay):
    """Raw strokes, result segments, selected segment and split points, as Coin lines."""

    def __init__(self, view):
        super().__init__(view, "SketchwbStrokes")
        self.raw = add_layer(self.root, RAW_COLOR, 1.0, 1.0)
        self.result = add_layer(self.root, RESULT_COLOR, 3.0, 3.0)
        self.selected = add_layer(self.root, SELECTED_COLOR, 5.0, 5.0)
        self.points = add_layer(self.root, POINT_COLOR, 9.0, 9.0, lines=False)
        self.attach()

    def set(self, layer, polylines) -> None:
        """Show ``polylines`` in ``layer`` (a point layer: their points)."""
        import numpy as np

        from pivy import coin

        coords, shape = layer
        if isinstance(shape, coin.SoLineSet):
            set_polylines(coords, shape, polylines)
            return
        polylines = [p for p in polylines if len(p)]
        if not polylines:
            coords.point.setNum(0)
            shape.numPoints = 0
            return
        P = np.vstack(polylines)
        set_coordinates(coords, P)
        shape.numPoints = int(P.shape[0])


class SketchStrokePanel(PreviewPanel):
    TITLE = "Sketch stroke"
    ICON = "sketch_stroke"
    TRANSACTION = "Sketch stroke"
    OVERLAYS = ("recorder", "overlay")

    def __init__(self, doc, plane, view=None):
        from sketchwb_core.stroke_session import SketchSession

        self.session = SketchSession()
        self.plane = plane
        super().__init__(doc)
        self.view = view or Gui.ActiveDocument.ActiveView
        self.target = None  # (stroke, segment or None)
        self.last_stroke_ms = float("nan")
        #: GUI-thread time (ms) of showing the last analysed stroke.
        self.last_view_ms = float("nan")
        self.stroke_ms: list[float] = []
        #: Worker time (ms) of the analysis of each stroke.
        self.analysis_ms: list[float] = []
        self.messages: list[str] = []
        self._syncing = False
        #: Strokes waiting for the worker and edits waiting for the session, in order:
        #: ``("stroke", (points, times, pressure, snap_min, t_release))`` or ``("action", fn)``.
        self._queue: list = []
        self._stroke_serial = 0
        self.stroke_job = self.worker("stroke")
        try:
            self.overlay = StrokeOverlay(self.view)
            self._build()
            from .stroke_recorder import StrokeRecorder

            self.recorder = StrokeRecorder(self.view, plane, self.on_stroke, self.on_key)
        except BaseException:
            self.abandon()
            raise

    # ------------------------------------------------------------ widgets
    def _button(self, text, name, tip, slot, row):
        b = QtGui.QPushButton(text)
        b.setObjectName(name)
        b.setToolTip(tip)
        b.clicked.connect(slot)
        row.addWidget(b)
        return b

    def _build(self) -> None:
        info = QtGui.QLabel(
            f"Draw with the left mouse button on the {self.plane.description}. Strokes whose ends meet are joined. "
            "Keys in the view: - / + coarser / finer, Z / Y undo / redo, Esc or Enter: OK."
        )
        info.setToolTip("In the panel PageDown / PageUp also make the selected item coarser / finer "
                        "(in the 3D view they zoom).")
        info.setObjectName("sketchwbStrokeInfo")
        info.setWordWrap(True)
        self.layout.addWidget(info)
        self.list = QtGui.QListWidget()
        self.list.setObjectName("sketchwbSegmentList")
        self.list.setMinimumHeight(120)
        self.list.setMinimumWidth(60)
        self.list.setTextElideMode(QtCore.Qt.ElideRight)
        self.list.setToolTip("A stroke row: the whole stroke; a segment row: that segment (details in each row's tooltip)")
        self.list.currentRowChanged.connect(self._on_row)
        self.layout.addWidget(self.list)
        # the level controls (hidden for the lines-and-arcs output, where levels do not apply)
        self.level_box = QtGui.QWidget()
        self.level_box.setObjectName("sketchwbStrokeLevels")
        lay = QtGui.QVBoxLayout(self.level_box)
        lay.setContentsMargins(0, 0, 0, 0)
        self.stroke_slider = self._slider("sketchwbStrokeLevel", "Every segment of the stroke at this real level")
        self.stroke_label = QtGui.QLabel("Stroke level:")
        self.stroke_label.setWordWrap(True)
        lay.addWidget(self.stroke_label)
        lay.addWidget(self.stroke_slider)
        self.segment_slider = self._slider("sketchwbSegmentLevel", "The selected segment's real level")
        self.segment_label = QtGui.QLabel("Segment level:")
        self.segment_label.setWordWrap(True)
        lay.addWidget(self.segment_label)
        lay.addWidget(self.segment_slider)
        self.stroke_slider.valueChanged.connect(lambda v: self._on_slider(None, v))
        self.segment_slider.valueChanged.connect(lambda v: self._on_slider("segment", v))
        self.cont = QtGui.QComboBox()
        self.cont.setObjectName("sketchwbSegmentContinuity")
        self.cont.addItems(["C0", "C1"])
        _narrow(self.cont)
        self.cont.setToolTip("Kept at the selected segment's joins: C0 points; C1 also tangents (tangent "
                             "where both neighbours are C1)")
        self.cont.currentIndexChanged.connect(self._on_continuity)
        lay.addLayout(spin_row("Continuity:", self.cont))
        row1 = QtGui.QHBoxLayout()
        self.b_coarser = self._button("Coarser (-)", "sketchwbCoarser", "Lower level (PageDown)", self.coarser, row1)
        self.b_finer = self._button("Finer (+)", "sketchwbFiner", "Higher level (PageUp)", self.finer, row1)
        lay.addLayout(row1)
        self.layout.addWidget(self.level_box)
        row2 = QtGui.QHBoxLayout()
        self.b_undo = self._button("Undo (Z)", "sketchwbUndo", "Undo the last editing step", self.undo, row2)
        self.b_redo = self._button("Redo (Y)", "sketchwbRedo", "Redo", self.redo, row2)
        self.layout.addLayout(row2)
        row3 = QtGui.QHBoxLayout()
        self.b_remove = self._button("Drop point", "sketchwbRemovePoint",
                                     "Reject the split point at the end of the selected segment", self.remove_point, row3)
        self.b_delete = self._button("Delete", "sketchwbDeleteStroke", "Delete the selected stroke",
                                     self.delete_stroke, row3)
        self.layout.addLayout(row3)
        self.output = QtGui.QComboBox()
        self.output.setObjectName("sketchwbStrokeOutput")
        self.output.addItems(list(OUTPUTS))
        _narrow(self.output)
        if self.plane.sketch is not None:
            self.output.setToolTip(f"Strokes go into {self.plane.sketch.Label}")
        self.layout.addLayout(spin_row("Output:", self.output))
        from .recognise_controls import RecogniseControls

        self.recognise = RecogniseControls(self, self.layout)
        self.output.currentIndexChanged.connect(self._on_output)
        self.target_label = QtGui.QLabel(self._target_text())
        self.target_label.setObjectName("sketchwbStrokeTarget")
        self.target_label.setWordWrap(True)
        self.layout.addWidget(self.target_label)
        self.status = QtGui.QLabel("No stroke yet.")
        self.status.setObjectName("sketchwbStrokeStatus")
        self.status.setWordWrap(True)
        self.layout.addWidget(self.status)
        self.analysing = self.busy_indicator("sketchwbStroke")
        self.finish_layout()
        for keys, slot in ((("-", "PgDown"), self.coarser), (("+", "=", "PgUp"), self.finer)):
            for k in keys:
                sc = QtGui.QShortcut(QtGui.QKeySequence(k), self.form)
                sc.setContext(QtCore.Qt.WidgetWithChildrenShortcut)
                sc.activated.connect(slot)
        self.update_view()

    def _on_output(self, index: int) -> None:
        self.recognise.set_active(index == RECOGNISED)
        self.update_view()

    def _slider(self, name, tip):
        s = QtGui.QSlider(QtCore.Qt.Horizontal)
        s.setObjectName(name)
        s.setToolTip(tip)
        s.setSingleStep(5)
        s.setPageStep(STEPS_PER_LEVEL // 4)
        s.setTickInterval(STEPS_PER_LEVEL)
        s.setTickPosition(QtGui.QSlider.TicksBelow)
        return s

    # ------------------------------------------------------------- events
    @property
    def busy_strokes(self) -> bool:
        """A stroke is analysed in the worker, or strokes / edits wait for it."""
        return bool(self._queue) or self.stroke_job.busy

    @property
    def busy(self) -> bool:
        """Strokes analysed or waiting, or the lines-and-arcs reading of them still computing."""
        rec = getattr(self, "recognise", None)
        return self.busy_strokes or (rec is not None and rec.busy)

    @property
    def idle(self) -> bool:
        """Nothing analysed or waiting, no OK waiting to commit, the readouts current."""
        return not self.busy and not self.ok_pending and super().idle

    def on_stroke(self, points, times, pressure) -> None:
        """A finished stroke from the recorder: queued for the worker."""
        snap_min = SNAP_PIXELS * self.recorder.pixel_size()
        self._queue.append(("stroke", (points, times, pressure, snap_min, time.perf_counter())))
        self._drain()

    def _later(self, fn) -> None:
        """Run the edit ``fn`` now, or after the strokes before it when the worker has the session."""
        if self.busy_strokes:
            self._queue.append(("action", fn))
        else:
            fn()

    def _drain(self) -> None:
        """Run the queue up to the next stroke, which goes to the worker."""
        while self._queue and not self.stroke_job.busy and not self.closed:
            kind, item = self._queue.pop(0)
            if kind == "action":
                item()
                continue
            points, times, pressure, snap_min, t_release = item
            session = self.session
            self._stroke_serial += 1
            waiting = sum(1 for kind, _ in self._queue if kind == "stroke")
            self.analysing.start(f"Analysing the stroke ({len(points)} samples"
                                 + (f"; {waiting} more waiting" if waiting else "") + ")")

            def work(_report, points=points, times=times, pressure=pressure, snap_min=snap_min):
                k = session.add_stroke(points, times, pressure, snap_min=snap_min)
                session.curves(k)  # the segments at their levels: cached for the GUI thread's display
                return k

            self.stroke_job.submit(
                self._stroke_serial, work,
                lambda _key, value, err, ms, t_release=t_release: self._stroke_done(value, err, ms, t_release))
        if not self.busy_strokes:
            self.analysing.stop()
            if self.recognise.active and self.recognise.stale() and not self.closed:
                self.recognise.request()
            if self.ok_pending and not self.closed:
                # from the event loop: closing deletes the form, whose timers may be running this
                QtCore.QTimer.singleShot(0, self._commit_pending)

    def _commit_pending(self) -> None:
        """The OK that waited for the strokes' analysis."""
        if self.closed or not self.ok_pending or self.busy:
            return  # cancelled meanwhile, or a new stroke: _drain comes back here after it
        self.ok_pending = False
        self.accept()

    def _stroke_done(self, k, err, ms, t_release) -> None:
        """In the GUI thread: the worker added stroke ``k`` (or refused the stroke: ``err``)."""
        from sketchwb_core.bspline import CurveError

        if self.closed:
            return
        self.analysis_ms.append(ms)
        if err is not None:
            text = str(err) if isinstance(err, CurveError) else f"{type(err).__name__}: {err}"
            self.error_label.setText(f"Stroke ignored: {text}")
            if not isinstance(err, CurveError):
                App.Console.PrintError(f"sketchwb {self.TITLE}: stroke analysis failed: {text}\n")
            self.update_view()
        else:
            self.error_label.setText(FINISHING if self.ok_pending else "")
            self.target = (k, None)
            t0 = time.perf_counter()
            self.update_view()
            self.last_view_ms = (time.perf_counter() - t0) * 1e3
            self.last_stroke_ms = (time.perf_counter() - t_release) * 1e3
            self.stroke_ms.append(self.last_stroke_ms)
            self._sync_widgets()
        self._drain()

    def on_key(self, action: str) -> None:
        if action == "finish":  # not inside the Coin callback: the panel removes the callbacks
            QtCore.QTimer.singleShot(0, self._finish)
            return
        getattr(self, action)()

    def _finish(self) -> None:
        if not self.closed:
            self.accept()

    # ------------------------------------------------------------ actions
    def _edit(self, fn) -> None:
        from sketchwb_core.bspline import CurveError

        if self.target is None:
            return
        try:
            fn(*self.target)
        except CurveError as err:
            self.error_label.setText(str(err))
            return
        self.error_label.setText("")
        self.update_view()

    def coarser(self) -> None:
        self._later(lambda: self._edit(self.session.coarser))

    def finer(self) -> None:
        self._later(lambda: self._edit(self.session.finer))

    def undo(self) -> None:
        self._later(self._undo)

    def _undo(self) -> None:
        if self.session.undo():
            self._clamp_target()
            self.update_view()

    def redo(self) -> None:
        self._later(self._redo)

    def _redo(self) -> None:
        if self.session.redo():
            self._clamp_target()
            self.update_view()

    def remove_point(self) -> None:
        self._later(self._remove_point)

    def _remove_point(self) -> None:
        if self.target is None:
            return
        k, i = self.target
        n = len(self.session.state(k).params)
        if n == 0:
            self.error_label.setText("This stroke has no split point left")
            return
        idx = min(i if i is not None else n - 1, n - 1)
        self._edit(lambda s, _seg: self.session.remove_point(s, idx))
        self.target = (k, None)
        self.update_view()

    def delete_stroke(self) -> None:
        self._later(self._delete_stroke)

    def _delete_stroke(self) -> None:
        if self.target is None:
            return
        self.session.delete_stroke(self.target[0])
        self._clamp_target()
        self.update_view()

    def _clamp_target(self) -> None:
        n = self.session.n_strokes
        if n == 0:
            self.target = None
            return
        k, i = self.target if self.target is not None else (n - 1, None)
        k = min(k, n - 1)
        if i is not None and i >= self.session.state(k).n_segments:
            i = None
        self.target = (k, i)

    def select(self, stroke: int, segment: int | None = None) -> None:
        """Select a stroke (``segment=None``) or one of its segments (for scripts and tests)."""
        self._later(lambda: self._select((stroke, segment)))

    def _select(self, target) -> None:
        self.target = target
        self.update_view()

    def set_level(self, level: float) -> None:
        """Level of the current target (segment, or the whole stroke)."""
        self._later(lambda: self._edit(lambda k, i: self.session.set_level(k, i, level)))

    def _on_row(self, row: int) -> None:
        if self._syncing or row < 0:
            return
        target = self._rows[row]
        self._later(lambda: self._select(target))

    def _on_slider(self, which, value: int) -> None:
        if self._syncing or self.target is None:
            return
        k, i = self.target
        seg = i if which == "segment" else None
        if which == "segment" and i is None:
            return
        self._later(lambda: self._edit(lambda k_, _i: self.session.set_level(k_, seg, value / STEPS_PER_LEVEL)))

    def _on_continuity(self, _index: int) -> None:
        if self._syncing or self.target is None:
            return
        c = self.cont.currentText()
        self._later(lambda: self._edit(lambda k, i: self.session.set_continuity(k, i, c)))

    # ------------------------------------------------------------ display
    def update_view(self) -> None:
        import numpy as np

        s = self.session
        self._clamp_target()
        raw, res, sel, pts = [], [], [], []
        for k in range(s.n_strokes):
            m = s.model(k)
            raw.append(self.plane.to_3d(m.raw))
            for i, c in enumerate(s.curves(k)):
                P = self.plane.to_3d(c(np.linspace(*c.domain, DISPLAY_SAMPLES)))
                res.append(P)
                if self.target is not None and self.target[0] == k and self.target[1] == i:
                    sel.append(P)
            sp = s.split_points(k)
            if len(sp):
                pts.append(self.plane.to_3d(sp))
        if self.recognise.active:
            if self.recognise.stale() and not self.busy_strokes:
                self.recognise.request()
            res = [self.plane.to_3d(P) for P in self.recognise.polylines()]
            sel = []
        self.overlay.set(self.overlay.raw, raw)
        self.overlay.set(self.overlay.result, res)
        self.overlay.set(self.overlay.selected, sel)
        self.overlay.set(self.overlay.points, pts)
        self._sync_widgets()

    def _sync_widgets(self) -> None:
        s = self.session
        self._syncing = True
        try:
            self.list.clear()
            self._rows = []
            joins = s.joins()
            for k in range(s.n_strokes):
                st = s.state(k)
                closed = ", closed" if s.closed(k) else ""
                joined = [f"{e} joined to stroke {kb + 1}'s {eb}" for ka, e, kb, eb in joins if ka == k]
                joined += [f"{eb} joined to stroke {ka + 1}'s {e}" for ka, e, kb, eb in joins if kb == k]
                item = QtGui.QListWidgetItem(f"Stroke {k + 1}: {st.n_segments} seg.{closed}"
                                             + (" \u2194" * bool(joined)))
                item.setToolTip(f"Stroke {k + 1}: {st.n_segments} segments{closed}"
                                + ("; " + "; ".join(joined) if joined else ""))
                self.list.addItem(item)
                self._rows.append((k, None))
                fin = s.model(k).finest_levels(st.params)
                for i in range(st.n_segments):
                    item = QtGui.QListWidgetItem(f"  {i + 1}: L{st.levels[i]:.2f}/{fin[i]} {st.continuity[i]}")
                    item.setToolTip(f"Stroke {k + 1}, " + s.describe(k, i))
                    self.list.addItem(item)
                    self._rows.append((k, i))
            have = self.target is not None
            if have:
                self.list.setCurrentRow(self._rows.index(self.target))
                k, i = self.target
                self.stroke_slider.setRange(0, int(round(s.finest(k) * STEPS_PER_LEVEL)))
                self.stroke_slider.setValue(int(round(s.level(k) * STEPS_PER_LEVEL)))
                self.stroke_label.setText(f"Stroke {k + 1} level {s.level(k):.2f} (0..{s.finest(k):g})")
                if i is not None:
                    self.segment_slider.setRange(0, int(round(s.finest(k, i) * STEPS_PER_LEVEL)))
                    self.segment_slider.setValue(int(round(s.level(k, i) * STEPS_PER_LEVEL)))
                    self.segment_label.setText(f"Segment {i + 1} level {s.level(k, i):.2f} (0..{s.finest(k, i):g})")
                    self.cont.setCurrentIndex(self.cont.findText(s.state(k).continuity[i]))
                else:
                    self.segment_label.setText("Segment level: pick a segment in the list")
            for w in (self.stroke_slider, self.b_coarser, self.b_finer, self.b_remove, self.b_delete):
                w.setEnabled(have)
            self.segment_slider.setEnabled(have and self.target[1] is not None)
            self.cont.setEnabled(have and self.target[1] is not None)
            self.level_box.setVisible(not self.recognise.active)  # lines and arcs: no levels
            self.b_undo.setEnabled(s.can_undo)
            self.b_redo.setEnabled(s.can_redo)
            n_seg = sum(s.state(k).n_segments for k in range(s.n_strokes))
            self.status.setText(
                f"{s.n_strokes} strokes, {n_seg} segments, {len(joins)} joins; {s.history_length} steps"
                + (f"; last stroke {self.last_stroke_ms:.0f} ms" if self.stroke_ms else "")
            )
        finally:
            self._syncing = False

    # ------------------------------------------------------------- commit
    def compute(self) -> None:  # the base class's refresh is not used: edits update the view
        pass

    def commands(self) -> list[str]:
        return []

    def accept(self) -> bool:
        from sketchwb_core.bspline import CurveError
        from freecad_sketchwb.fcbridge import sketcher as so

        if self.closed:
            return True
        if self.busy:  # strokes still analysed: commit once the queue is empty (see _drain)
            self.ok_pending = True
            self.show_finishing()
            return False
        if self.session.n_strokes == 0:
            self.close()
            return True
        recognised = self.output.currentIndex() == RECOGNISED
        if recognised and self.recognise.stale():  # read the strokes first, then commit (see RecogniseControls)
            self.recognise.request()
            self.ok_pending = True
            self.show_finishing()
            return False
        try:
            chosen = self.recognise.chosen() if recognised else None
        except ValueError as err:
            self.error_label.setText(str(err))
            return False
        strokes = so.strokes_from_session(self.session)
        joins = so.joins_from_session(self.session)
        doc = self.doc
        body, support = self._destination()
        doc.openTransaction(self.TRANSACTION)
        try:
            if recognised:
                from freecad_sketchwb.fcbridge import sketch_primitives as sp

                sk = self.plane.sketch
                if sk is not None:
                    sp.make_primitive_sketch(doc, None, chosen, sketch=sk)
                else:
                    sp.make_primitive_sketch(doc, self.plane.placement(), chosen, body=body, support=support)
            elif self.output.currentIndex() == 1:
                so.make_part_wires(doc, self.plane.placement(), strokes, joins=joins)
            else:
                sk = self.plane.sketch
                if sk is not None:
                    so.make_sketch(doc, None, strokes, sketch=sk, joins=joins)
                else:
                    so.make_sketch(doc, self.plane.placement(), strokes, joins=joins, body=body, support=support)
        except (CurveError, Exception) as err:  # noqa: BLE001 - report, keep the document as it was
            doc.abortTransaction()
            App.Console.PrintError(f"sketchwb {self.TITLE}: {err}\n")
            self.error_label.setText(str(err))
            return False
        doc.commitTransaction()
        self.close()
        return True

    def _active_body(self):
        try:
            body = self.view.getActiveObject("pdbody")
        except Exception:  # noqa: BLE001 - a view without active objects
            return None
        return body if body is not None and body.Document == self.doc else None

    def _destination(self):
        """(Body or None, face support or None) of a new sketch: the active Part Design Body,
        and the selected face when it lies in the same container (a link out of a Body is refused)."""
        body = self._active_body()
        support = self.plane.support
        if support is not None:
            parent = support[0].getParentGeoFeatureGroup()
            if parent != body:
                support = None
        return body, support

    def _target_text(self) -> str:
        if self.plane.sketch is not None:
            return f"Into sketch {self.plane.sketch.Label}."
        body, support = self._destination()
        where = f"a new sketch in {body.Label}" if body is not None else "a new sketch"
        if support is not None:
            where += f", attached to {support[0].Label}.{support[1]}"
        return f"OK: {where} (or Part wires)."
