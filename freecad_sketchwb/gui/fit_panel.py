"""The Fit task panel: tolerance or level mode, degree, tremor filter, live preview.

Mode ``tolerance`` (the default of a new fit) takes the fewest poles whose
fit lies within the tolerance of the points, both ways
(:func:`sketchwb_core.fit_tolerance.fit_to_tolerance`; the spin box starts at
the default, 3 % of the points' bounding diagonal); mode ``level`` the fit at
the level (or automatic), optionally tremor-filtered.  The readout gives the
poles, the certified deviation and, in tolerance mode, the deviation of the
level below (which the tolerance excludes).

The points are resolved once when the panel opens (vertices in selection
order, a polyline's vertices, or samples along a wire) and shown as markers
at once; each change of an input refits them
(:func:`~freecad_sketchwb.features.fit.fit_points`, with the display samples
of the result) in a worker thread (:mod:`.worker`: a new input supersedes the
fit in progress, Cancel stops it), a busy bar showing meanwhile, and the curve
is redrawn when the fit arrives.  OK commits ``make_fit(...)`` (edit mode: the
object's new settings) as one undo step; an OK pressed while the fit of the
current settings is computed commits once it is there and fits (an input the
fit refuses is shown, and OK then refuses too); Cancel leaves the document
untouched.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from PySide import QtGui

from .panel_base import PreviewPanel, combo_row, select_text, spin_row

__all__ = ["FitTaskPanel"]

#: Display samples of the fitted curve: per pole, within bounds.
SAMPLES_PER_POLE = 16
MIN_SAMPLES, MAX_SAMPLES = 256, 16384


def _fit_and_sample(points, mode, tolerance, degree, level, tremor_filter, strength, closed="auto"):
    """In the worker: the fit of the points and its display polyline ``(n, 3)``."""
    import numpy as np

    from freecad_sketchwb.features.fit import fit_points

    if mode == "tolerance":
        out = fit_points(points, mode="tolerance", tolerance=tolerance, degree=degree, closed=closed)
    else:
        out = fit_points(points, level, tremor_filter, strength, mode="level", degree=degree, closed=closed)
    c = out.curve
    n = int(min(MAX_SAMPLES, max(MIN_SAMPLES, SAMPLES_PER_POLE * c.n_poles)))
    P = c.sample(n)
    if P.shape[1] == 2:
        P = np.c_[P, np.zeros(n)]
    return out, P


class FitTaskPanel(PreviewPanel):
    TITLE = "Fit"
    ICON = "fit"
    TRANSACTION = "Fit"

    def __init__(self, links: Sequence[tuple[Any, Sequence[str]]], level: int | None = None,
                 tremor_filter: bool = False, strength: float | None = None, edit_object=None,
                 mode: str | None = None, tolerance: float | None = None, degree: int | None = None):
        from sketchwb_core.fit_tolerance import default_tolerance
        from sketchwb_core.fitting import clean_points
        from freecad_sketchwb.features.fit import fit_mode
        from freecad_sketchwb.features.sources import planar, resolve_points

        self.links = [(o, tuple(s)) for o, s in links]
        self.resolved = resolve_points(self.links)
        clean_points(self.resolved.points)  # too few / bad points: refused before the panel opens
        self.default_tolerance = default_tolerance(planar(self.resolved.points))
        if edit_object is not None and "Mode" in edit_object.PropertiesList:
            mode = str(edit_object.Mode) if mode is None else mode
            t = float(getattr(edit_object.Tolerance, "Value", edit_object.Tolerance))
            tolerance = (t if t > 0 else None) if tolerance is None else tolerance
            degree = int(edit_object.Degree) if degree is None else degree
        mode = fit_mode(mode) if mode is not None else fit_mode(None, level, tremor_filter)
        super().__init__(self.links[0][0].Document, edit_object, markers=True)
        try:
            self._build(level, tremor_filter, strength, mode, tolerance, 3 if degree is None else int(degree))
        except BaseException:
            self.abandon()
            raise

    def _build(self, level: int | None, tremor_filter: bool, strength: float | None, mode: str,
               tolerance: float | None, degree: int) -> None:
        from freecad_sketchwb.features.fit import MODES

        src = QtGui.QLabel(f"Source: {self.resolved.description}\n{self.resolved.how}")
        src.setWordWrap(True)
        self.layout.addWidget(src)

        self.mode_combo = combo_row(self.layout, "Mode:", "sketchwbFitMode", MODES,
                                    "tolerance: the fewest poles within the tolerance of the points (both ways); "
                                    "level: the fit at a level")
        self.tolerance_spin = QtGui.QDoubleSpinBox()
        self.tolerance_spin.setObjectName("sketchwbFitTolerance")
        self.tolerance_spin.setDecimals(4)
        self.tolerance_spin.setRange(1e-4, max(1e6, 100.0 * self.default_tolerance))
        self.tolerance_spin.setSingleStep(max(1e-4, round(self.default_tolerance / 10.0, 4)))
        self.tolerance_spin.setSuffix(" mm")
        self.tolerance_spin.setToolTip("Largest distance between the curve and the points, both ways "
                                       "(default: 3 % of the points' bounding diagonal)")
        self.layout.addLayout(spin_row("Tolerance:", self.tolerance_spin))
        self.degree_spin = QtGui.QSpinBox()
        self.degree_spin.setObjectName("sketchwbFitDegree")
        self.degree_spin.setRange(3, 7)
        self.degree_spin.setToolTip("Degree of the fit: 2**j + degree poles (the tremor filter needs 3)")
        self.layout.addLayout(spin_row("Degree:", self.degree_spin))

        self.level_spin = QtGui.QSpinBox()
        self.level_spin.setObjectName("sketchwbFitLevel")
        self.level_spin.setRange(-1, 16)
        self.level_spin.setSpecialValueText("automatic")
        self.level_spin.setToolTip("Level j: 2**j + 3 poles; automatic: about four points a span")
        self.layout.addLayout(spin_row("Level:", self.level_spin))

        self.filter_box = QtGui.QCheckBox("Tremor filter")
        self.filter_box.setObjectName("sketchwbFitFilter")
        self.filter_box.setToolTip("Smooth the fit at a fractional level to take out hand tremor (thesis 4.5)")
        self.layout.addWidget(self.filter_box)
        self.strength_spin = QtGui.QDoubleSpinBox()
        self.strength_spin.setObjectName("sketchwbFitStrength")
        self.strength_spin.setRange(-1.0, 16.0)
        self.strength_spin.setDecimals(2)
        self.strength_spin.setSingleStep(0.1)
        self.strength_spin.setSpecialValueText("automatic")
        self.layout.addLayout(spin_row("Filter strength (levels):", self.strength_spin))

        self.result_label = QtGui.QLabel("")
        self.result_label.setWordWrap(True)
        self.result_label.setObjectName("sketchwbFitResult")
        self.layout.addWidget(self.result_label)
        self.busy = self.busy_indicator("sketchwbFit")
        self.finish_layout()
        self.fit_job = self.worker("fit")
        self.shown_key = None  # the settings whose fit is drawn (or refused)
        self.fit_ms = float("nan")
        self.last_update_ms = float("nan")
        self._requested_at = time.perf_counter()

        self.level_spin.setValue(-1 if level is None else int(level))
        self.filter_box.setChecked(bool(tremor_filter))
        self.strength_spin.setValue(-1.0 if strength is None else float(strength))
        select_text(self.mode_combo, mode, "tolerance")
        self.tolerance_spin.setValue(self.default_tolerance if tolerance is None else float(tolerance))
        self.degree_spin.setValue(int(degree))
        self._enable()
        self.level_spin.valueChanged.connect(lambda _v: self.refresh())
        self.strength_spin.valueChanged.connect(lambda _v: self.refresh())
        self.filter_box.toggled.connect(self._on_filter)
        self.mode_combo.currentIndexChanged.connect(lambda _i: self._on_mode())
        self.tolerance_spin.valueChanged.connect(lambda _v: self.refresh())
        self.degree_spin.valueChanged.connect(lambda _v: self._on_mode())
        self.preview.set_markers(self.resolved.points)
        self.refresh()

    @property
    def level(self) -> int | None:
        v = int(self.level_spin.value())
        return None if v < 0 else v

    @property
    def strength(self) -> float | None:
        v = float(self.strength_spin.value())
        return None if v < 0 else round(v, 6)

    @property
    def tremor_filter(self) -> bool:
        """The tremor filter as committed: only in level mode, on the cubic."""
        return bool(self.filter_box.isChecked()) and self.mode == "level" and self.degree == 3

    @property
    def mode(self) -> str:
        return str(self.mode_combo.currentText())

    @property
    def tolerance(self) -> float:
        return round(float(self.tolerance_spin.value()), 6)

    @property
    def degree(self) -> int:
        return int(self.degree_spin.value())

    def _enable(self) -> None:
        level_mode = self.mode == "level"
        self.tolerance_spin.setEnabled(not level_mode)
        self.level_spin.setEnabled(level_mode)
        self.filter_box.setEnabled(level_mode and self.degree == 3)
        self.strength_spin.setEnabled(self.tremor_filter)

    def _on_mode(self) -> None:
        self._enable()
        self.refresh()

    def _on_filter(self, on: bool) -> None:
        self._enable()
        self.refresh()

    def settings(self) -> tuple:
        if self.mode == "tolerance":
            return ("tolerance", self.tolerance, self.degree, None, False, None)
        return ("level", None, self.degree, self.level, self.tremor_filter, self.strength)

    def refresh(self) -> None:
        """Ask the worker for the fit of the current settings (the one in progress is superseded)."""
        if self.closed:
            return
        if self.ok_pending:
            self.withdraw_ok()
        key = self.settings()
        points = self.resolved.points
        self._requested_at = time.perf_counter()
        self.busy.start(f"fitting {points.shape[0]} points...")
        closed = "auto" if self.edit_object is None else str(getattr(self.edit_object, "Closed", "open"))
        self.fit_job.submit(key, lambda _report: _fit_and_sample(points, *key, closed=closed), self._on_fit)

    def _on_fit(self, key, value, err, ms) -> None:
        import numpy as np

        from sketchwb_core.bspline import CurveError

        if self.closed or key != self.settings():
            return  # stale: a newer fit is on its way
        self.busy.stop()
        self.shown_key = key
        self.fit_ms = ms
        if err is not None:
            self.valid = False
            self.error_label.setText(str(err) if isinstance(err, CurveError) else f"{type(err).__name__}: {err}")
            self.preview.clear()
            self.result_label.setText("")
        else:
            out, P = value
            self.valid = True
            if not self.ok_pending:
                self.error_label.setText("")
            self.preview.set_points(P)
            c = out.curve
            rms = float(np.sqrt(np.mean(out.residuals**2)))
            text = (f"{out.fit.points.shape[0]} points -> {c.n_poles} poles (level {out.level:g}); degree {c.degree}, "
                    f"max deviation {out.deviation:.4g} mm (both ways, certified)")
            if out.tolerance is not None:
                text += f" <= tolerance {out.tolerance:.4g} mm"
                if out.coarser_deviation is not None:
                    text += f"; level {int(out.level) - 1} ({c.n_poles - 2 ** (int(out.level) - 1)} poles) " \
                            f"deviates {out.coarser_deviation:.4g} mm"
            text += f"; distance of the points: max {out.residuals.max():.4g} mm, rms {rms:.4g} mm"
            self.result_label.setText(text)
        self.last_update_ms = (time.perf_counter() - self._requested_at) * 1e3
        self.result_arrived()

    def commit_ready(self) -> bool:
        """OK commits once the fit of the current settings is shown (and valid: :meth:`accept`)."""
        return self.shown_key == self.settings() and not self.fit_job.busy

    def show_finishing(self) -> None:
        self.busy.say("finishing: OK commits the fit as soon as it is ready")

    def commands(self) -> list[str]:
        if self.edit_object is not None:
            return self.edit_commands(Mode=self.mode, Tolerance=self.tolerance, Degree=self.degree,
                                      Level=-1 if self.level is None else self.level, TremorFilter=self.tremor_filter,
                                      FilterStrength=-1.0 if self.strength is None else self.strength)
        if self.mode == "tolerance":
            return self.make_commands("fit", "make_fit", f"mode='tolerance', tolerance={self.tolerance!r}, "
                                                         f"degree={self.degree!r}")
        return self.make_commands("fit", "make_fit", f"level={self.level!r}, tremor_filter={self.tremor_filter!r}, "
                                                     f"strength={self.strength!r}, mode='level', "
                                                     f"degree={self.degree!r}")
