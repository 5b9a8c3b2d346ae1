"""The Smooth segment task panel: a level slider for one segment, joins C0 or C1, live preview.

The chain around the selected edge is resolved once when the panel opens
(:class:`~freecad_sketchwb.features.smooth_segment.SmoothSegmentSession`,
with the segment's uniform refit); the slider runs over the segment's real
levels ``0 .. FinestLevel`` in steps of ``1 / STEPS_PER_LEVEL``, each change
recomputes :func:`core.splitting.smooth_segment` of the refit and redraws the
smoothed segment (orange) in the 3D view, the neighbours staying as they are.
The deviation from the original segment (the exact computation) follows once
the slider rests (:data:`DEVIATION_DELAY_MS`).  OK commits
``make_smooth_segment(...)`` (edit mode: the object's Level and Continuity) as
one undo step; Cancel leaves the document untouched.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from PySide import QtCore, QtGui

from .panel_base import PreviewPanel, debounce, links_code, spin_row

__all__ = ["SmoothSegmentTaskPanel", "STEPS_PER_LEVEL"]

STEPS_PER_LEVEL = 100
DEVIATION_DELAY_MS = 250


class SmoothSegmentTaskPanel(PreviewPanel):
    TITLE = "Smooth segment"
    ICON = "smooth_segment"
    TRANSACTION = "Smooth segment"

    def __init__(self, links: Sequence[tuple[Any, Sequence[str]]], level: float | None = None,
                 continuity: str | None = None, edit_object=None):
        from freecad_sketchwb.features.smooth_segment import SmoothSegmentSession

        self.links = [(o, tuple(s)) for o, s in links]
        self.session = SmoothSegmentSession(self.links)  # a bad selection raises before anything is shown
        super().__init__(self.links[0][0].Document, edit_object, markers=True)
        from .segment_panel import draw_on_top

        draw_on_top(self.preview.root)
        try:
            self._build(level, continuity)
        except BaseException:
            self.abandon()
            raise

    def _build(self, level: float | None, continuity: str | None) -> None:
        from freecad_sketchwb.features.smooth_segment import CONTINUITIES

        s = self.session
        self.last_step_ms = float("nan")
        self._syncing = False
        self.result = None
        n = len(s.chain.segments)
        src = QtGui.QLabel(
            f"Source: {s.description}\nsegment {s.chain.index + 1} of {n}: {s.segment.n_poles} poles, "
            f"degree {s.segment.degree}; finest level {s.finest} ({2 ** s.finest + 3} poles after the refit)"
        )
        src.setWordWrap(True)
        self.layout.addWidget(src)

        self.slider = QtGui.QSlider(QtCore.Qt.Horizontal)
        self.slider.setObjectName("sketchwbSegLevelSlider")
        self.slider.setRange(0, s.finest * STEPS_PER_LEVEL)
        self.slider.setSingleStep(5)
        self.slider.setPageStep(STEPS_PER_LEVEL)
        self.slider.setTickInterval(STEPS_PER_LEVEL)
        self.slider.setTickPosition(QtGui.QSlider.TicksBelow)
        self.layout.addWidget(QtGui.QLabel("Level of the segment (coarse - fine):"))
        self.layout.addWidget(self.slider)
        self.spin = QtGui.QDoubleSpinBox()
        self.spin.setObjectName("sketchwbSegLevelSpin")
        self.spin.setRange(0.0, float(s.finest))
        self.spin.setDecimals(2)
        self.spin.setSingleStep(0.05)
        self.layout.addLayout(spin_row("Level:", self.spin))

        self.combo = QtGui.QComboBox()
        self.combo.setObjectName("sketchwbSegContinuity")
        self.combo.addItems(list(CONTINUITIES))
        self.combo.setToolTip("Kept at the joins with the neighbouring segments: C0 points, C1 also derivatives")
        self.layout.addLayout(spin_row("Continuity at the joins:", self.combo))

        self.result_label = QtGui.QLabel("")
        self.result_label.setWordWrap(True)
        self.layout.addWidget(self.result_label)
        self.deviation_label = QtGui.QLabel("")
        self.deviation_label.setWordWrap(True)
        self.layout.addWidget(self.deviation_label)
        self.finish_layout()
        self._deviation_timer = debounce(self.form, DEVIATION_DELAY_MS, self._update_deviation)

        idx = self.combo.findText(continuity or "C1")
        self.combo.setCurrentIndex(idx if idx >= 0 else self.combo.findText("C1"))
        L = max(0.0, s.finest - 2.0) if level is None else float(level)
        self.slider.valueChanged.connect(self._on_slider)
        self.spin.valueChanged.connect(self._on_spin)
        self.combo.currentIndexChanged.connect(lambda _i: self.refresh())
        self.set_level(L)

    @property
    def level(self) -> float:
        return round(float(self.spin.value()), 6)

    @property
    def continuity(self) -> str:
        return str(self.combo.currentText())

    def set_level(self, level: float) -> None:
        L = min(max(float(level), 0.0), float(self.session.finest))
        self._syncing = True
        self.spin.setValue(L)
        self.slider.setValue(int(round(L * STEPS_PER_LEVEL)))
        self._syncing = False
        self.refresh()

    def set_continuity(self, continuity: str) -> None:
        self.combo.setCurrentIndex(self.combo.findText(continuity))

    def _on_slider(self, value: int) -> None:
        if self._syncing:
            return
        self._syncing = True
        self.spin.setValue(value / STEPS_PER_LEVEL)
        self._syncing = False
        self.refresh()

    def _on_spin(self, value: float) -> None:
        if self._syncing:
            return
        self._syncing = True
        self.slider.setValue(int(round(value * STEPS_PER_LEVEL)))
        self._syncing = False
        self.refresh()

    def compute(self) -> None:
        import numpy as np

        t0 = time.perf_counter()
        new = self.session.preview(self.level, self.continuity)
        self.preview_curve = new
        self.preview.set_points(self.session.points_of(new))
        ends = new(np.array(new.domain))
        self.preview.set_markers(ends if ends.shape[1] == 3 else np.c_[ends, np.zeros(2)])
        self.result_label.setText(f"Level {self.level:.2f}: {new.n_poles} poles, {self.continuity} joins")
        self.last_step_ms = (time.perf_counter() - t0) * 1e3
        self.deviation_label.setText("Deviation from the segment: ...")
        self._deviation_timer.start()

    def _update_deviation(self) -> None:
        if self.closed or not self.valid:
            return
        from core.bspline import CurveError

        try:
            res = self.session.smooth(self.level, self.continuity)
        except CurveError as err:
            self.deviation_label.setText(str(err))
            return
        self.result = res
        self.deviation_label.setText(f"Deviation from the segment: {res.deviation:.4g} mm (at equal parameters)")

    def close(self) -> None:
        self._deviation_timer.stop()
        super().close()

    def commands(self) -> list[str]:
        L, c = self.level, self.continuity
        d = f"App.getDocument({self.doc.Name!r})"
        if self.edit_object is not None:
            ref = f"{d}.getObject({self.edit_object.Name!r})"
            return [f"{ref}.Level = {L!r}", f"{ref}.Continuity = {c!r}", f"{d}.recompute()"]
        return [
            "import freecad_sketchwb.features.smooth_segment as sketchwb_smooth_segment",
            f"sketchwb_smooth_segment.make_smooth_segment({links_code(self.doc, self.links)}, level={L!r}, "
            f"continuity={c!r}, doc={d})",
            f"{d}.recompute()",
        ]
