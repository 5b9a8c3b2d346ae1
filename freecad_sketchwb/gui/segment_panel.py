"""The Segment task panel: proposed feature points as markers, a list to accept
or remove each, the threshold changed live.

The source curve is resolved once when the panel opens
(:class:`~freecad_sketchwb.features.segment.SegmentSession`).  Every change of
the threshold (slider and spin box in the method's unit: the multiscale corner
angle in degrees, ``0 .. 180``, as the object's ``CornerAngle``; the thesis's
``tr``, ``0 .. 1``) or of the method re-runs
the segmentation and rebuilds the list; points the user unchecked stay
unchecked when a new proposal has a point within :data:`MATCH_FRACTION` of the
parameter range of them.  Checking and unchecking only redraws the preview:
filled orange circles at the accepted points, grey crosses at the removed
ones, and the segments OK would create in two alternating colours.

The user may add split points the proposal lacks: a click on the curve in the
3D view while the panel is open (a Coin event callback maps the pick ray to
the nearest curve parameter, :meth:`SegmentSession.nearest_parameter`, when
the curve passes within :data:`PICK_PIXELS` of the click), or a parameter typed
into the spin box and "Add" (a click that adds a point leaves nothing
selected).  Added points are listed as "(added)", drawn as
blue diamonds, kept through threshold and method changes (a proposed point
within :data:`MATCH_FRACTION` of one gives way to it) and committed with the
accepted ones; unchecking one removes it from the split.

The segmentation runs in a worker thread (:mod:`.worker`): the list and the
markers follow when it is done ("computing..." meanwhile, the list greyed), a
threshold or method change drops the run in progress, proposals already made are
shown at once (kept per method and threshold), and an OK pressed while one is
computed commits once it is there.

OK commits ``make_segment(source, accepted=[...], method, threshold)`` (edit
mode: the object's Method, CornerAngle or Threshold and AcceptedParameters) as one undo
step; Cancel leaves the document untouched.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from PySide import QtCore, QtGui

from .level_controls import LinkedSlider
from .panel_base import PreviewPanel, add_label, combo_row, select_text
from .preview import SceneOverlay, add_layer, set_coordinates, set_lines, set_polylines

__all__ = ["SegmentTaskPanel", "SegmentPreview", "draw_on_top", "SLIDER_STEPS", "MATCH_FRACTION", "PICK_PIXELS"]

#: Threshold slider positions over 0 .. 1 (thesis ``tr``).
SLIDER_STEPS = 1000
#: Per method: (largest value, slider positions per unit, spin decimals, spin step).
THRESHOLD_SCALES = {"multiscale": (180.0, 10, 1, 1.0), "thesis": (1.0, SLIDER_STEPS, 3, 0.01)}
#: A new proposal's point inherits the user's "removed" mark within this fraction of the range.
MATCH_FRACTION = 0.01
#: Display samples of the segments preview.
DISPLAY_SAMPLES = 1025
SEGMENT_COLORS = ((1.0, 0.45, 0.0), (0.0, 0.6, 0.3))
ACCEPTED_COLOR = (0.85, 0.1, 0.1)
REMOVED_COLOR = (0.45, 0.45, 0.45)
ADDED_COLOR = (0.1, 0.3, 0.95)
#: A click adds a point when the curve passes within this many pixels of it.
PICK_PIXELS = 8.0
ADDED_TAG = "  (added)"
#: A selection this soon after a click that added a point came from that click.
PICK_UNSELECT_S = 0.5
#: Ring radius around each marker, as a fraction of the curve's bounding-box diagonal.
RING_FRACTION = 0.012
RING_SIDES = 24


def draw_on_top(root) -> None:
    """Let a preview sub-graph ignore the depth test: drawn over the source
    edge it previews (Coin's ``SoDepthBuffer``; nothing when it is missing)."""
    from pivy import coin

    cls = getattr(coin, "SoDepthBuffer", None)
    if cls is None:
        return
    depth = cls()
    depth.test = False
    root.insertChild(depth, 0)


class SegmentPreview(SceneOverlay):
    """Coin preview: segments in alternating colours, accepted and removed markers.

    One ``SoSeparator`` named ``SketchwbPreview`` under the view's scene graph,
    unpickable, never part of the document (as :class:`.preview.CurvePreview`).
    """

    def __init__(self, view=None, ring_radius: float = 0.0, plane=None):
        from pivy import coin

        super().__init__(view)
        self.ring_radius = float(ring_radius)
        self.plane = plane  # (2, 3) orthonormal basis of the rings' plane; None: XY
        self._segments = 0
        style = coin.SoDrawStyle()
        style.lineWidth = 3.0
        self.root.addChild(style)
        self.lines = [add_layer(self.root, color) for color in SEGMENT_COLORS]
        self.markers = []
        self.rings = []
        for color, kind in ((ACCEPTED_COLOR, "CIRCLE_FILLED_9_9"), (REMOVED_COLOR, "CROSS_9_9"),
                            (ADDED_COLOR, "DIAMOND_FILLED_9_9")):
            sep = coin.SoSeparator()
            col = coin.SoBaseColor()
            col.rgb.setValue(*color)
            coords = coin.SoCoordinate3()
            ms = coin.SoMarkerSet()
            ms.markerIndex = getattr(coin.SoMarkerSet, kind)
            ms.numPoints = 0
            rstyle = coin.SoDrawStyle()
            rstyle.lineWidth = 2.0
            rcoords = coin.SoCoordinate3()
            rlines = coin.SoLineSet()
            rlines.numVertices.setValue(0)
            for n in (col, coords, ms, rstyle, rcoords, rlines):
                sep.addChild(n)
            self.root.addChild(sep)
            self.markers.append((coords, ms))
            self.rings.append((rcoords, rlines))
        draw_on_top(self.root)
        self.attach()

    @property
    def n_accepted(self) -> int:
        return int(self.markers[0][1].numPoints.getValue())

    @property
    def n_removed(self) -> int:
        return int(self.markers[1][1].numPoints.getValue())

    @property
    def n_added(self) -> int:
        return int(self.markers[2][1].numPoints.getValue())

    @property
    def n_segments(self) -> int:
        return self._segments

    def set_segments(self, pieces: Sequence) -> None:
        """Polylines ``pieces[i]`` (``(n_i, 3)``), even ones in the first colour."""
        self._segments = len(pieces)
        for k, (coords, ls) in enumerate(self.lines):
            set_polylines(coords, ls, [p for i, p in enumerate(pieces) if i % 2 == k])

    def set_markers(self, accepted, removed, added=None) -> None:
        """Filled circles at ``accepted``, crosses at ``removed``, diamonds at ``added`` (user points)."""
        import numpy as np

        added = np.zeros((0, 3)) if added is None else added
        for (coords, ms), (rcoords, rlines), P in zip(self.markers, self.rings, (accepted, removed, added)):
            if P.shape[0]:
                set_coordinates(coords, P)
            else:
                coords.point.setNum(0)
            ms.numPoints = int(P.shape[0])
            self._set_rings(rcoords, rlines, P)

    def _set_rings(self, rcoords, rlines, P) -> None:
        """A circle of ``ring_radius`` around each point, in the curve's plane."""
        import numpy as np

        if self.ring_radius <= 0 or P.shape[0] == 0:
            rcoords.point.setNum(0)
            rlines.numVertices.setValue(0)
            return
        basis = np.array([[1.0, 0, 0], [0, 1.0, 0]]) if self.plane is None else np.asarray(self.plane)
        a = np.linspace(0.0, 2.0 * np.pi, RING_SIDES + 1)
        ring = self.ring_radius * (np.cos(a)[:, None] * basis[0] + np.sin(a)[:, None] * basis[1])
        set_lines(rcoords, rlines, np.vstack([p + ring for p in P]), [RING_SIDES + 1] * P.shape[0])

    def clear(self) -> None:
        import numpy as np

        self.set_segments([])
        self.set_markers(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))


class _PickSelectionGuard:
    """Selection observer: undoes the selection a point-adding click makes."""

    def __init__(self, panel):
        self.panel = panel

    def addSelection(self, doc, obj, sub, pnt) -> None:
        if time.perf_counter() - self.panel._picked_at < PICK_UNSELECT_S:
            import FreeCADGui as Gui

            QtCore.QTimer.singleShot(0, Gui.Selection.clearSelection)


class SegmentTaskPanel(PreviewPanel):
    TITLE = "Segment"
    ICON = "segment"
    TRANSACTION = "Segment"

    def __init__(self, links: Sequence[tuple[Any, Sequence[str]]], method: str | None = None,
                 threshold: float | None = None, accepted: Sequence[float] | None = None, edit_object=None):
        from freecad_sketchwb.features.segment import SegmentSession

        self.links = [(o, tuple(s)) for o, s in links]
        self.session = SegmentSession(self.links)  # a bad selection raises before anything is shown
        super().__init__(self.links[0][0].Document, edit_object)
        self.preview.remove()
        self.preview = SegmentPreview(ring_radius=self.session.ring_radius(RING_FRACTION), plane=self.session.basis())
        self._pick_cb = None
        try:
            self._build(method, threshold, accepted, edit_object)
            self._install_pick()
        except BaseException:
            self.abandon()
            raise

    def _build(self, method, threshold, accepted, edit_object=None) -> None:
        from freecad_sketchwb.features.segment import METHODS

        s = self.session
        self.last_step_ms = float("nan")
        self._syncing = False  # the list is being rebuilt
        a, b = s.curve.domain
        self._tol = MATCH_FRACTION * (b - a)
        self.removed: list[float] = []  # parameters the user unchecked
        self.added: list[float] = [float(x) for x in (accepted or [])]  # user points (edit mode: filtered below)
        self._edit_accepted = None if accepted is None else [float(x) for x in accepted]
        self.params: list[float] = []
        self.proposal = None
        self.proposal_key = None  # (method, threshold) of the proposal listed
        self._proposals: dict = {}  # (method, threshold or None) -> Segmentation
        self.proposal_job = self.worker("segmentation")
        self.proposal_ms = float("nan")

        add_label(self.layout, f"Source: {s.description}\n{s.curve.n_poles} poles, degree {s.curve.degree} "
                               f"({s.conversion.describe()})")
        self.method_combo = combo_row(self.layout, "Method:", "sketchwbSegmentMethod", METHODS,
                                      "multiscale: corners by the turning excess at several scales; "
                                      "thesis: maxima of the distance graph to the baseline level (4.6)")
        self.threshold_control = LinkedSlider(
            self.layout, "Threshold (more points - fewer points):", "Threshold:", 1.0, SLIDER_STEPS,
            slider_name="sketchwbSegmentThresholdSlider", spin_name="sketchwbSegmentThreshold", decimals=3,
            spin_step=0.01, page_step=50, on_change=self.refresh)
        self.slider, self.spin = self.threshold_control.slider, self.threshold_control.spin
        self.threshold_label = add_label(self.layout)
        select_text(self.method_combo, method, METHODS[0])
        self._scale_threshold()
        if threshold is None and edit_object is not None and self.method == edit_object.Method:
            from freecad_sketchwb.features.segment import SegmentFeature

            threshold = SegmentFeature.threshold_of(edit_object)

        self.layout.addWidget(QtGui.QLabel("Split points (uncheck to remove):"))
        self.list = QtGui.QListWidget()
        self.list.setObjectName("sketchwbSegmentList")
        self.list.setMinimumHeight(90)
        self.list.setMaximumHeight(150)
        self.layout.addWidget(self.list)
        row = QtGui.QHBoxLayout()
        self.all_button = QtGui.QPushButton("Accept all")
        self.all_button.setObjectName("sketchwbSegmentAll")
        self.none_button = QtGui.QPushButton("Remove all")
        self.none_button.setObjectName("sketchwbSegmentNone")
        row.addWidget(self.all_button)
        row.addWidget(self.none_button)
        self.layout.addLayout(row)

        a, b = s.curve.domain
        add_row = QtGui.QHBoxLayout()
        add_row.addWidget(QtGui.QLabel("Add a point at t ="))
        self.add_spin = QtGui.QDoubleSpinBox()
        self.add_spin.setObjectName("sketchwbSegmentAddParam")
        self.add_spin.setDecimals(6)
        self.add_spin.setRange(a, b)
        self.add_spin.setSingleStep((b - a) / 100.0)
        self.add_spin.setValue(0.5 * (a + b))
        add_row.addWidget(self.add_spin, 1)
        self.add_button = QtGui.QPushButton("Add")
        self.add_button.setObjectName("sketchwbSegmentAdd")
        self.add_button.setToolTip("Add a split point at this curve parameter")
        add_row.addWidget(self.add_button)
        self.layout.addLayout(add_row)
        self.add_label = add_label(self.layout, "or click on the curve in the 3D view", "sketchwbSegmentAddStatus")
        self.result_label = add_label(self.layout)
        self.finish_layout()

        if threshold is not None:
            self.threshold_control.set_value(float(threshold))
        self.method_combo.currentIndexChanged.connect(self._on_method)
        self.list.itemChanged.connect(self._on_item)
        self.all_button.clicked.connect(lambda: self._check_all(True))
        self.none_button.clicked.connect(lambda: self._check_all(False))
        self.add_button.clicked.connect(lambda: self.add_point(self.add_spin.value()))
        if threshold is None:
            self._request_default()
        else:
            self.refresh()

    # ----------------------------------------------------------- inputs
    @property
    def method(self) -> str:
        return str(self.method_combo.currentText())

    @property
    def threshold(self) -> float:
        return self.threshold_control.value

    def default_threshold(self) -> float:
        """The method's default threshold in its unit (computes the default proposal; in the GUI thread)."""
        from freecad_sketchwb.features.segment import shown_threshold

        return shown_threshold(self.method, self._propose(self.method, None).threshold)

    def _scale_threshold(self) -> None:
        """Slider and spin box over the current method's range, in its unit."""
        c = self.threshold_control
        maximum, steps, decimals, step = THRESHOLD_SCALES[self.method]
        if (c.maximum, c.steps) == (maximum, steps):
            return
        c.maximum, c.steps = maximum, steps
        c._syncing = True
        self.spin.setDecimals(decimals)
        self.spin.setSingleStep(step)
        self.spin.setRange(0.0, maximum)
        self.spin.setSuffix(" deg" if self.method == "multiscale" else "")
        self.slider.setRange(0, int(round(maximum * steps)))
        c._syncing = False

    def _propose(self, method: str, threshold):
        key = (method, threshold)
        if key not in self._proposals:
            if len(self._proposals) > 256:
                self._proposals.clear()
            self._proposals[key] = self.session.propose(method, threshold)
        return self._proposals[key]

    def _request_default(self) -> None:
        """Move the threshold to the method's default once the worker has it, then propose."""
        from freecad_sketchwb.features.segment import shown_threshold

        method = self.method
        self._scale_threshold()
        if (method, None) in self._proposals:
            self.set_threshold(shown_threshold(method, self._proposals[(method, None)].threshold))
            return
        self.result_label.setText("computing the default threshold...")
        self.list.setEnabled(False)
        session = self.session
        self.proposal_job.submit((method, None), lambda _r: session.propose(method, None), self._on_default)

    def _on_default(self, key, seg, err, ms) -> None:
        if self.closed or key[0] != self.method:
            return
        if err is not None:
            self._refused(key, err)
            return
        from freecad_sketchwb.features.segment import shown_threshold

        self._proposals[key] = seg
        self.set_threshold(shown_threshold(key[0], seg.threshold))

    def set_threshold(self, value: float) -> None:
        """Move the slider and spin box to ``value``; the proposal follows."""
        self.threshold_control.set_value(value)
        self.refresh()

    def set_method(self, method: str) -> None:
        self.method_combo.setCurrentIndex(self.method_combo.findText(method))

    def _on_method(self, _index: int) -> None:
        self._request_default()

    def _on_item(self, item) -> None:
        if self._syncing:
            return
        u = float(item.data(QtCore.Qt.UserRole))
        if item.checkState() == QtCore.Qt.Checked:
            self.removed = [r for r in self.removed if abs(r - u) > self._tol]
        elif not any(abs(r - u) <= self._tol for r in self.removed):
            self.removed.append(u)
        self._redraw()

    def _check_all(self, on: bool) -> None:
        self._syncing = True
        for i in range(self.list.count()):
            self.list.item(i).setCheckState(QtCore.Qt.Checked if on else QtCore.Qt.Unchecked)
        self._syncing = False
        self.removed = [] if on else [float(x) for x in self.params]
        self._redraw()

    def set_checked(self, row: int, on: bool) -> None:
        """Check or uncheck list row ``row`` (as a click on its box)."""
        self.list.item(row).setCheckState(QtCore.Qt.Checked if on else QtCore.Qt.Unchecked)

    # ----------------------------------------------------------- model
    @property
    def accepted(self) -> list[float]:
        out = []
        for i in range(self.list.count()):
            it = self.list.item(i)
            if it.checkState() == QtCore.Qt.Checked:
                out.append(float(it.data(QtCore.Qt.UserRole)))
        return sorted(out)

    def _is_removed(self, u: float) -> bool:
        return any(abs(r - u) <= self._tol for r in self.removed)

    def compute(self) -> None:
        """A proposal made before is listed at once; else the worker makes it (:meth:`_on_proposal`)."""
        key = (self.method, round(float(self.threshold), 9))
        if key in self._proposals:
            self.proposal_job.cancel()
            self._show_proposal(key, self._proposals[key])
            return
        self.result_label.setText("computing the segmentation...")
        self.list.setEnabled(False)
        session = self.session
        self._t_request = time.perf_counter()
        self.proposal_job.submit(key, lambda _r: session.propose(*key), self._on_proposal)

    def _refused(self, key, err) -> None:
        from sketchwb_core.bspline import CurveError

        self.proposal_key = key  # shown: the refusal (an OK waiting for it reports it)
        self.valid = False
        self.error_label.setText(str(err) if isinstance(err, CurveError) else f"{type(err).__name__}: {err}")
        self.preview.clear()
        self.result_label.setText("")
        self.list.setEnabled(True)
        self.result_arrived()

    def _on_proposal(self, key, seg, err, ms) -> None:
        if self.closed or key != (self.method, round(float(self.threshold), 9)):
            return  # stale
        self.proposal_ms = ms
        if err is not None:
            self._refused(key, err)
            return
        self._proposals[key] = seg
        self.valid = True
        if self.error_label.text() and not self.ok_pending:
            self.error_label.setText("")
        self._show_proposal(key, seg)
        self.result_arrived()

    def commit_ready(self) -> bool:
        return self.proposal_key == (self.method, round(float(self.threshold), 9)) and not self.proposal_job.busy

    def _show_proposal(self, key, seg) -> None:
        t0 = time.perf_counter()
        self.proposal = seg
        self.proposal_key = key
        self.list.setEnabled(True)
        proposed = [float(x) for x in seg.params]
        if self._edit_accepted is not None:  # edit mode, first proposal: the object's list decides
            self.removed = [u for u in proposed if not any(abs(u - v) <= self._tol for v in self._edit_accepted)]
            self.added = [v for v in self._edit_accepted if not any(abs(u - v) <= self._tol for u in proposed)]
            self._edit_accepted = None
        proposed = [u for u in proposed if not self._near(u, self.added)]  # a user point takes the place
        self.params = sorted(proposed + self.added)
        P = self.session.points(self.params)
        self._syncing = True
        self.list.clear()
        for u, p in zip(self.params, P):
            tag = ADDED_TAG if u in self.added else ""
            item = QtGui.QListWidgetItem(f"t = {u:.4f}   ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}){tag}")
            item.setData(QtCore.Qt.UserRole, float(u))
            item.setFlags(item.flags() | QtCore.Qt.ItemIsUserCheckable)
            item.setCheckState(QtCore.Qt.Unchecked if self._is_removed(u) else QtCore.Qt.Checked)
            self.list.addItem(item)
        self._syncing = False
        if seg.method == "multiscale":
            from freecad_sketchwb.features.segment import default_corner_angle

            self.threshold_label.setText(f"corner angle {self.threshold:.1f} degrees: a corner turns that much more "
                                         f"than its surroundings (default {default_corner_angle():g})")
        else:
            self.threshold_label.setText(f"tr on the normalised distance graph; baseline level {seg.baseline_level}, "
                                         f"{seg.curvature_changes} curvature sign changes")
        self._redraw()
        self.last_step_ms = (time.perf_counter() - t0) * 1e3

    def _redraw(self) -> None:
        import numpy as np

        acc = self.accepted
        rem = [u for u in self.params if u not in acc]
        a, b = self.session.curve.domain
        cuts = [a] + acc + [b]
        n = max(8, DISPLAY_SAMPLES // (len(cuts) - 1))
        pieces = [self.session.points(np.linspace(lo, hi, n)) for lo, hi in zip(cuts[:-1], cuts[1:])]
        self.preview.set_segments(pieces)
        mine = [u for u in acc if u in self.added]
        self.preview.set_markers(self.session.points([u for u in acc if u not in self.added]),
                                 self.session.points(rem), self.session.points(mine))
        n_prop = len(self.params) - len(self.added)
        self.result_label.setText(f"{n_prop} points proposed, {len(self.added)} added, {len(acc)} accepted: "
                                  f"{len(acc) + 1} segments")

    # ----------------------------------------------------------- user points
    def _near(self, u: float, values) -> bool:
        return any(abs(u - v) <= self._tol for v in values)

    def add_point(self, u: float) -> bool:
        """Add a split point at parameter ``u`` (the Add button, a click on the
        curve); refused with a message on the panel when it is at an end of the
        curve or next to a point already listed."""
        a, b = self.session.curve.domain
        u = float(u)
        if not (a + self._tol < u < b - self._tol):
            self.add_label.setText(f"t = {u:.4f} is at an end of the curve ({a:g} .. {b:g}); not added")
            return False
        close = [v for v in self.params if abs(u - v) <= self._tol]
        if close:
            self.add_label.setText(f"t = {u:.4f} is next to the listed point t = {close[0]:.4f}; not added")
            return False
        self.added.append(u)
        self.removed = [r for r in self.removed if abs(r - u) > self._tol]
        self.add_label.setText(f"added t = {u:.4f}")
        self.refresh()
        return True

    def _view(self):
        return self.preview.view

    def _install_pick(self) -> None:
        from pivy import coin

        self._pick_type = coin.SoMouseButtonEvent.getClassTypeId()
        self._swallow_release = False
        self._pick_cb = self._on_view_event  # the same bound method object must be given to remove it
        self._view().addEventCallbackPivy(self._pick_type, self._pick_cb)
        import FreeCADGui as Gui

        self._picked_at = -1e9
        self._guard = _PickSelectionGuard(self)
        Gui.Selection.addObserver(self._guard)

    def _remove_pick(self) -> None:
        if self._pick_cb is None:
            return
        import FreeCADGui as Gui

        Gui.Selection.removeObserver(self._guard)
        try:
            self._view().removeEventCallbackPivy(self._pick_type, self._pick_cb)
        except Exception:  # the view was closed with the document
            pass
        self._pick_cb = None

    def _on_view_event(self, cb) -> None:
        from pivy import coin

        ev = cb.getEvent()
        if ev.getButton() != coin.SoMouseButtonEvent.BUTTON1:
            return
        if ev.getState() == coin.SoButtonEvent.UP:
            if self._swallow_release:
                self._swallow_release = False
                cb.setHandled()
                self._clear_selection()
            return
        if ev.wasShiftDown() or ev.wasCtrlDown() or ev.wasAltDown():
            return
        x, y = ev.getPosition().getValue()
        if self.pick_at(int(x), int(y)) is not None:
            self._swallow_release = True
            cb.setHandled()
            self._clear_selection()

    def _clear_selection(self) -> None:
        """A click that added a point selects nothing: FreeCAD selects on that click
        too, after the view's event callbacks, so a selection that follows a pick
        within :data:`PICK_UNSELECT_S` is undone (by :class:`_PickSelectionGuard`)."""
        self._picked_at = time.perf_counter()

    def pick_at(self, x: int, y: int) -> float | None:
        """The click at view pixel ``(x, y)`` (Coin's: origin bottom left): the
        curve parameter added, or None when the curve is not within
        :data:`PICK_PIXELS` of it (the click then does what it always does)."""
        import math

        import FreeCAD as App

        view = self._view()
        p = view.getPoint(int(x), int(y))  # on the focal plane
        if view.getCameraType() == "Perspective":
            c = view.getCameraNode().position.getValue()
            origin, direction = (c[0], c[1], c[2]), (p.x - c[0], p.y - c[1], p.z - c[2])
        else:
            d = view.getViewDirection()
            origin, direction = (p.x, p.y, p.z), (d.x, d.y, d.z)
        u, _ = self.session.nearest_parameter(origin, direction)
        q = self.session.points([u])[0]
        sx, sy = view.getPointOnScreen(App.Vector(*map(float, q)))
        if math.hypot(sx - x, sy - y) > PICK_PIXELS:
            return None
        return u if self.add_point(u) else None

    def close(self) -> None:
        self._remove_pick()
        super().close()

    def abandon(self) -> None:
        self._remove_pick()
        super().abandon()

    # ----------------------------------------------------------- commit
    def commands(self) -> list[str]:
        acc = [float(x) for x in self.accepted]
        m, thr = self.method, self.threshold
        if self.edit_object is not None:
            setting = {"CornerAngle": thr} if m == "multiscale" else {"Threshold": thr}
            return self.edit_commands(Method=m, FollowProposal=False, AcceptedParameters=acc, **setting)
        return self.make_commands("segment", "make_segment", f"accepted={acc!r}, method={m!r}, threshold={thr!r}")
