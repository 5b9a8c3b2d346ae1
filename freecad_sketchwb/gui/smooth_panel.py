"""The Smooth task panel: a slider over the real level, continuity, live preview.

The slider runs over the real levels ``0 .. FinestLevel`` of the source in
steps of ``1 / STEPS_PER_LEVEL``; the spin box shows the same value.  Each
change redraws the preview from the :class:`SmoothSession` built when the
panel opened (a sparse product and a Coin field update: see ``last_step_ms``).
The Hausdorff deviation from the source is computed once the slider rests
(:data:`DEVIATION_DELAY_MS`).  OK commits ``make_smooth(...)`` (or, in edit
mode, the object's new Level and Continuity) as one undo step; Cancel leaves
the document untouched.
"""

from __future__ import annotations

import math
import time
from typing import Any, Sequence

from PySide import QtCore, QtGui

from .panel_base import PreviewPanel, debounce, links_code, spin_row

__all__ = ["SmoothTaskPanel", "STEPS_PER_LEVEL", "default_level"]

STEPS_PER_LEVEL = 100
DEVIATION_DELAY_MS = 250


def default_level(source_poles: int, finest: int) -> float:
    """One level below the source's own resolution: visibly smoother, same shape."""
    own = math.ceil(math.log2(max(source_poles - 3, 1)))
    return float(min(finest, max(0, own - 1)))


class SmoothTaskPanel(PreviewPanel):
    TITLE = "Smooth"
    ICON = "smooth"
    TRANSACTION = "Smooth"

    def __init__(self, links: Sequence[tuple[Any, Sequence[str]]], level: float | None = None,
                 continuity: str | None = None, edit_object=None):
        from freecad_sketchwb.features.smooth import SmoothSession

        self.links = [(o, tuple(s)) for o, s in links]
        # the model first: a bad selection raises before anything is shown
        self.session = SmoothSession(self.links)
        doc = self.links[0][0].Document
        super().__init__(doc, edit_object)
        try:
            self._build(level, continuity)
        except BaseException:
            self.abandon()
            raise

    def _build(self, level: float | None, continuity: str | None) -> None:
        from freecad_sketchwb.features.smooth import CONTINUITIES, DEFAULT_CONTINUITY

        s = self.session
        self.last_step_ms = float("nan")
        self._syncing = False

        src = QtGui.QLabel(
            f"Source: {s.description}\n{s.source.n_poles} poles ({s.conversion.describe()}); "
            f"finest level {s.finest} ({2 ** s.finest + 3} poles)"
            + (f", refit deviation {s.refit_deviation:.3g} mm" if s.refit_deviation > 0 else "")
        )
        src.setWordWrap(True)
        self.layout.addWidget(src)

        self.slider = QtGui.QSlider(QtCore.Qt.Horizontal)
        self.slider.setObjectName("sketchwbLevelSlider")
        self.slider.setRange(0, s.finest * STEPS_PER_LEVEL)
        self.slider.setSingleStep(5)
        self.slider.setPageStep(STEPS_PER_LEVEL)
        self.slider.setTickInterval(STEPS_PER_LEVEL)
        self.slider.setTickPosition(QtGui.QSlider.TicksBelow)
        self.slider.setToolTip("Real level: 0 = one cubic Bezier segment, right end = the source")
        self.layout.addWidget(QtGui.QLabel("Level (coarse - fine):"))
        self.layout.addWidget(self.slider)

        self.spin = QtGui.QDoubleSpinBox()
        self.spin.setObjectName("sketchwbLevelSpin")
        self.spin.setRange(0.0, float(s.finest))
        self.spin.setDecimals(2)
        self.spin.setSingleStep(0.05)
        self.layout.addLayout(spin_row("Level:", self.spin))

        self.combo = QtGui.QComboBox()
        self.combo.setObjectName("sketchwbContinuity")
        self.combo.addItems(list(CONTINUITIES))
        self.combo.setToolTip("Kept at both ends: none, C0 end points, C1 also tangents, C2 also curvature")
        self.layout.addLayout(spin_row("Continuity at the ends:", self.combo))

        self.result_label = QtGui.QLabel("")
        self.result_label.setWordWrap(True)
        self.deviation_label = QtGui.QLabel("")
        self.deviation_label.setWordWrap(True)
        self.layout.addWidget(self.result_label)
        self.layout.addWidget(self.deviation_label)
        self.finish_layout()

        lv = default_level(s.source.n_poles, s.finest) if level is None else float(level)
        cont = continuity or DEFAULT_CONTINUITY
        idx = self.combo.findText(cont)
        self.combo.setCurrentIndex(idx if idx >= 0 else self.combo.findText(DEFAULT_CONTINUITY))
        self._deviation_timer = debounce(self.form, DEVIATION_DELAY_MS, self._update_deviation)
        self.slider.valueChanged.connect(self._on_slider)
        self.spin.valueChanged.connect(self._on_spin)
        self.combo.currentIndexChanged.connect(self._on_continuity)
        self.set_level(lv)

    # ----------------------------------------------------------- inputs
    @property
    def level(self) -> float:
        return round(float(self.spin.value()), 6)

    @property
    def continuity(self) -> str:
        return str(self.combo.currentText())

    def set_level(self, level: float) -> None:
        """Move the slider (and spin box) to ``level``; the preview follows."""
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

    def _on_continuity(self, _index: int) -> None:
        self.refresh()

    # ----------------------------------------------------------- preview
    def compute(self) -> None:
        t0 = time.perf_counter()
        L, c = self.level, self.continuity
        k, poles = self.session.poles(L, c)
        self.preview.set_points(self.session.points_of(k, poles))
        self.result_label.setText(f"Level {L:.2f}: {poles.shape[0]} poles (knots of level {k}), {c} ends")
        self.last_step_ms = (time.perf_counter() - t0) * 1e3
        self.deviation_label.setText("Deviation from the source: ...")
        self._deviation_timer.start()

    def _update_deviation(self) -> None:
        if self.closed or not self.valid:
            return
        from core.bspline import CurveError

        try:
            d = self.session.deviation(self.level, self.continuity)
        except CurveError as err:
            self.deviation_label.setText(str(err))
            return
        self.deviation_label.setText(f"Deviation from the source: {d:.4g} mm (Hausdorff)")

    # ----------------------------------------------------------- commit
    def commands(self) -> list[str]:
        L, c = self.level, self.continuity
        if self.edit_object is not None:
            ref = f"App.getDocument({self.doc.Name!r}).getObject({self.edit_object.Name!r})"
            return [f"{ref}.Level = {L!r}", f"{ref}.Continuity = {c!r}", f"App.getDocument({self.doc.Name!r}).recompute()"]
        return [
            "import freecad_sketchwb.features.smooth as sketchwb_smooth",
            f"sketchwb_smooth.make_smooth({links_code(self.doc, self.links)}, level={L!r}, continuity={c!r}, "
            f"doc=App.getDocument({self.doc.Name!r}))",
            f"App.getDocument({self.doc.Name!r}).recompute()",
        ]

    def close(self) -> None:
        self._deviation_timer.stop()
        super().close()

