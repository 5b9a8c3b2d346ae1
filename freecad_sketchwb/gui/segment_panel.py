"""The Segment task panel: proposed feature points as markers, a list to accept
or remove each, the threshold changed live.

The source curve is resolved once when the panel opens
(:class:`~freecad_sketchwb.features.segment.SegmentSession`).  Every change of
the threshold (slider or spin box, both over ``0 .. 1``: the multiscale
turning excess in half turns, or the thesis's ``tr``) or of the method re-runs
the segmentation and rebuilds the list; points the user unchecked stay
unchecked when a new proposal has a point within :data:`MATCH_FRACTION` of the
parameter range of them.  Checking and unchecking only redraws the preview:
filled orange circles at the accepted points, grey crosses at the removed
ones, and the segments OK would create in two alternating colours.

OK commits ``make_segment(source, accepted=[...], method, threshold)`` (edit
mode: the object's Method, Threshold and AcceptedParameters) as one undo
step; Cancel leaves the document untouched.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from PySide import QtCore, QtGui

from .panel_base import PreviewPanel, links_code, spin_row

__all__ = ["SegmentTaskPanel", "SegmentPreview", "draw_on_top", "SLIDER_STEPS", "MATCH_FRACTION"]

#: Threshold slider positions over 0 .. 1.
SLIDER_STEPS = 1000
#: A new proposal's point inherits the user's "removed" mark within this fraction of the range.
MATCH_FRACTION = 0.01
#: Display samples of the segments preview.
DISPLAY_SAMPLES = 1025
SEGMENT_COLORS = ((1.0, 0.45, 0.0), (0.0, 0.6, 0.3))
ACCEPTED_COLOR = (0.85, 0.1, 0.1)
REMOVED_COLOR = (0.45, 0.45, 0.45)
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


class SegmentPreview:
    """Coin preview: segments in alternating colours, accepted and removed markers.

    One ``SoSeparator`` named ``SketchwbPreview`` under the view's scene graph,
    unpickable, never part of the document (as :class:`.preview.CurvePreview`).
    """

    def __init__(self, view=None, ring_radius: float = 0.0, plane=None):
        from pivy import coin

        import FreeCADGui as Gui

        self.view = view or Gui.ActiveDocument.ActiveView
        self.ring_radius = float(ring_radius)
        self.plane = plane  # (2, 3) orthonormal basis of the rings' plane; None: XY
        self._segments = 0
        self.root = coin.SoSeparator()
        self.root.setName("SketchwbPreview")
        pick = coin.SoPickStyle()
        pick.style = coin.SoPickStyle.UNPICKABLE
        self.root.addChild(pick)
        style = coin.SoDrawStyle()
        style.lineWidth = 3.0
        self.root.addChild(style)
        self.lines = []
        for color in SEGMENT_COLORS:
            sep = coin.SoSeparator()
            col = coin.SoBaseColor()
            col.rgb.setValue(*color)
            coords = coin.SoCoordinate3()
            ls = coin.SoLineSet()
            ls.numVertices.setValue(0)
            for n in (col, coords, ls):
                sep.addChild(n)
            self.root.addChild(sep)
            self.lines.append((coords, ls))
        self.markers = []
        self.rings = []
        for color, kind in ((ACCEPTED_COLOR, "CIRCLE_FILLED_9_9"), (REMOVED_COLOR, "CROSS_9_9")):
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
        self.scene = self.view.getSceneGraph()
        self.scene.addChild(self.root)

    @property
    def attached(self) -> bool:
        return self.scene is not None

    @property
    def n_accepted(self) -> int:
        return int(self.markers[0][1].numPoints.getValue())

    @property
    def n_removed(self) -> int:
        return int(self.markers[1][1].numPoints.getValue())

    @property
    def n_segments(self) -> int:
        return self._segments

    def set_segments(self, pieces: Sequence) -> None:
        """Polylines ``pieces[i]`` (``(n_i, 3)``), even ones in the first colour."""
        import numpy as np

        from .preview import _set_coordinates

        self._segments = len(pieces)
        for k, (coords, ls) in enumerate(self.lines):
            group = [p for i, p in enumerate(pieces) if i % 2 == k]
            if not group:
                coords.point.setNum(0)
                ls.numVertices.setValue(0)
                continue
            _set_coordinates(coords, np.vstack(group))
            ls.numVertices.setValues(0, len(group), [int(p.shape[0]) for p in group])
            ls.numVertices.setNum(len(group))

    def set_markers(self, accepted, removed) -> None:
        from .preview import _set_coordinates

        for (coords, ms), (rcoords, rlines), P in zip(self.markers, self.rings, (accepted, removed)):
            if P.shape[0]:
                _set_coordinates(coords, P)
            else:
                coords.point.setNum(0)
            ms.numPoints = int(P.shape[0])
            self._set_rings(rcoords, rlines, P)

    def _set_rings(self, rcoords, rlines, P) -> None:
        """A circle of ``ring_radius`` around each point, in the curve's plane."""
        import numpy as np

        from .preview import _set_coordinates

        if self.ring_radius <= 0 or P.shape[0] == 0:
            rcoords.point.setNum(0)
            rlines.numVertices.setValue(0)
            return
        basis = np.array([[1.0, 0, 0], [0, 1.0, 0]]) if self.plane is None else np.asarray(self.plane)
        a = np.linspace(0.0, 2.0 * np.pi, RING_SIDES + 1)
        ring = self.ring_radius * (np.cos(a)[:, None] * basis[0] + np.sin(a)[:, None] * basis[1])
        pts = np.vstack([p + ring for p in P])
        _set_coordinates(rcoords, pts)
        n = P.shape[0]
        rlines.numVertices.setValues(0, n, [RING_SIDES + 1] * n)
        rlines.numVertices.setNum(n)

    def clear(self) -> None:
        import numpy as np

        self.set_segments([])
        self.set_markers(np.zeros((0, 3)), np.zeros((0, 3)))

    def remove(self) -> None:
        if self.scene is not None:
            idx = self.scene.findChild(self.root)
            if idx >= 0:
                self.scene.removeChild(idx)
            self.scene = None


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
        try:
            self._build(method, threshold, accepted)
        except BaseException:
            self.abandon()
            raise

    def _build(self, method, threshold, accepted) -> None:
        from freecad_sketchwb.features.segment import METHODS

        s = self.session
        self.last_step_ms = float("nan")
        self._syncing = False
        a, b = s.curve.domain
        self._tol = MATCH_FRACTION * (b - a)
        self.removed: list[float] = []  # parameters the user unchecked
        self.extra: list[float] = [float(x) for x in (accepted or [])]  # edit mode: filtered against the proposal
        self._edit_accepted = None if accepted is None else [float(x) for x in accepted]
        self.params: list[float] = []
        self.proposal = None

        src = QtGui.QLabel(f"Source: {s.description}\n{s.curve.n_poles} poles, degree {s.curve.degree} "
                           f"({s.conversion.describe()})")
        src.setWordWrap(True)
        self.layout.addWidget(src)

        self.method_combo = QtGui.QComboBox()
        self.method_combo.setObjectName("sketchwbSegmentMethod")
        self.method_combo.addItems(list(METHODS))
        self.method_combo.setToolTip("multiscale: corners by the turning excess at several scales; "
                                     "thesis: maxima of the distance graph to the baseline level (4.6)")
        self.layout.addLayout(spin_row("Method:", self.method_combo))

        self.slider = QtGui.QSlider(QtCore.Qt.Horizontal)
        self.slider.setObjectName("sketchwbSegmentThresholdSlider")
        self.slider.setRange(0, SLIDER_STEPS)
        self.slider.setSingleStep(5)
        self.slider.setPageStep(50)
        self.layout.addWidget(QtGui.QLabel("Threshold (more points - fewer points):"))
        self.layout.addWidget(self.slider)
        self.spin = QtGui.QDoubleSpinBox()
        self.spin.setObjectName("sketchwbSegmentThreshold")
        self.spin.setRange(0.0, 1.0)
        self.spin.setDecimals(3)
        self.spin.setSingleStep(0.01)
        self.layout.addLayout(spin_row("Threshold:", self.spin))
        self.threshold_label = QtGui.QLabel("")
        self.threshold_label.setWordWrap(True)
        self.layout.addWidget(self.threshold_label)

        self.layout.addWidget(QtGui.QLabel("Proposed points (uncheck to remove):"))
        self.list = QtGui.QListWidget()
        self.list.setObjectName("sketchwbSegmentList")
        self.list.setMinimumHeight(120)
        self.layout.addWidget(self.list)
        row = QtGui.QHBoxLayout()
        self.all_button = QtGui.QPushButton("Accept all")
        self.all_button.setObjectName("sketchwbSegmentAll")
        self.none_button = QtGui.QPushButton("Remove all")
        self.none_button.setObjectName("sketchwbSegmentNone")
        row.addWidget(self.all_button)
        row.addWidget(self.none_button)
        self.layout.addLayout(row)

        self.result_label = QtGui.QLabel("")
        self.result_label.setWordWrap(True)
        self.layout.addWidget(self.result_label)
        self.finish_layout()

        idx = self.method_combo.findText(method or METHODS[0])
        self.method_combo.setCurrentIndex(max(idx, 0))
        self._set_threshold(self.default_threshold() if threshold is None else float(threshold))
        self.slider.valueChanged.connect(self._on_slider)
        self.spin.valueChanged.connect(self._on_spin)
        self.method_combo.currentIndexChanged.connect(self._on_method)
        self.list.itemChanged.connect(self._on_item)
        self.all_button.clicked.connect(lambda: self._check_all(True))
        self.none_button.clicked.connect(lambda: self._check_all(False))
        self.refresh()

    # ----------------------------------------------------------- inputs
    @property
    def method(self) -> str:
        return str(self.method_combo.currentText())

    @property
    def threshold(self) -> float:
        return round(float(self.spin.value()), 6)

    def default_threshold(self) -> float:
        return float(self.session.propose(self.method, None).threshold)

    def _set_threshold(self, value: float) -> None:
        v = min(max(float(value), 0.0), 1.0)
        self._syncing = True
        self.spin.setValue(v)
        self.slider.setValue(int(round(v * SLIDER_STEPS)))
        self._syncing = False

    def set_threshold(self, value: float) -> None:
        """Move the slider and spin box to ``value``; the proposal follows."""
        self._set_threshold(value)
        self.refresh()

    def set_method(self, method: str) -> None:
        self.method_combo.setCurrentIndex(self.method_combo.findText(method))

    def _on_slider(self, value: int) -> None:
        if self._syncing:
            return
        self._syncing = True
        self.spin.setValue(value / SLIDER_STEPS)
        self._syncing = False
        self.refresh()

    def _on_spin(self, value: float) -> None:
        if self._syncing:
            return
        self._syncing = True
        self.slider.setValue(int(round(value * SLIDER_STEPS)))
        self._syncing = False
        self.refresh()

    def _on_method(self, _index: int) -> None:
        self._set_threshold(self.default_threshold())
        self.refresh()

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
        t0 = time.perf_counter()
        seg = self.session.propose(self.method, self.threshold)
        self.proposal = seg
        proposed = [float(x) for x in seg.params]
        if self._edit_accepted is not None:  # edit mode, first proposal: the object's list decides
            self.removed = [u for u in proposed if not any(abs(u - v) <= self._tol for v in self._edit_accepted)]
            self.extra = [v for v in self._edit_accepted if not any(abs(u - v) <= self._tol for u in proposed)]
            self._edit_accepted = None
        self.params = sorted(proposed + self.extra)
        P = self.session.points(self.params)
        self._syncing = True
        self.list.clear()
        for u, p in zip(self.params, P):
            tag = "  (kept from the object)" if u in self.extra else ""
            item = QtGui.QListWidgetItem(f"t = {u:.4f}   ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}){tag}")
            item.setData(QtCore.Qt.UserRole, float(u))
            item.setFlags(item.flags() | QtCore.Qt.ItemIsUserCheckable)
            item.setCheckState(QtCore.Qt.Unchecked if self._is_removed(u) else QtCore.Qt.Checked)
            self.list.addItem(item)
        self._syncing = False
        if seg.method == "multiscale":
            self.threshold_label.setText(f"turning excess {self.threshold * 180:.1f} degrees "
                                         f"(default {40:.0f})")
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
        self.preview.set_markers(self.session.points(acc), self.session.points(rem))
        self.result_label.setText(f"{len(self.params)} points proposed, {len(acc)} accepted: "
                                  f"{len(acc) + 1} segments")

    # ----------------------------------------------------------- commit
    def commands(self) -> list[str]:
        acc = [float(x) for x in self.accepted]
        m, thr = self.method, self.threshold
        d = f"App.getDocument({self.doc.Name!r})"
        if self.edit_object is not None:
            ref = f"{d}.getObject({self.edit_object.Name!r})"
            return [f"{ref}.Method = {m!r}", f"{ref}.Threshold = {thr!r}", f"{ref}.FollowProposal = False",
                    f"{ref}.AcceptedParameters = {acc!r}", f"{d}.recompute()"]
        return [
            "import freecad_sketchwb.features.segment as sketchwb_segment",
            f"sketchwb_segment.make_segment({links_code(self.doc, self.links)}, accepted={acc!r}, method={m!r}, "
            f"threshold={thr!r}, doc={d})",
            f"{d}.recompute()",
        ]
