"""The Fit task panel: level (or automatic), tremor filter, live preview.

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

from .panel_base import PreviewPanel, spin_row

__all__ = ["FitTaskPanel"]

#: Display samples of the fitted curve: per pole, within bounds.
SAMPLES_PER_POLE = 16
MIN_SAMPLES, MAX_SAMPLES = 256, 16384


def _fit_and_sample(points, level, tremor_filter, strength):
    """In the worker: the fit of the points and its display polyline ``(n, 3)``."""
    import numpy as np

    from freecad_sketchwb.features.fit import fit_points

    out = fit_points(points, level, tremor_filter, strength)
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
                 tremor_filter: bool = False, strength: float | None = None, edit_object=None):
        from sketchwb_core.fitting import clean_points
        from freecad_sketchwb.features.sources import resolve_points

        self.links = [(o, tuple(s)) for o, s in links]
        self.resolved = resolve_points(self.links)
        clean_points(self.resolved.points)  # too few / bad points: refused before the panel opens
        super().__init__(self.links[0][0].Document, edit_object, markers=True)
        try:
            self._build(level, tremor_filter, strength)
        except BaseException:
            self.abandon()
            raise

    def _build(self, level: int | None, tremor_filter: bool, strength: float | None) -> None:

        src = QtGui.QLabel(f"Source: {self.resolved.description}\n{self.resolved.how}")
        src.setWordWrap(True)
        self.layout.addWidget(src)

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
        self.strength_spin.setEnabled(bool(tremor_filter))
        self.level_spin.valueChanged.connect(lambda _v: self.refresh())
        self.strength_spin.valueChanged.connect(lambda _v: self.refresh())
        self.filter_box.toggled.connect(self._on_filter)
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
        return bool(self.filter_box.isChecked())

    def _on_filter(self, on: bool) -> None:
        self.strength_spin.setEnabled(on)
        self.refresh()

    def settings(self) -> tuple:
        return (self.level, self.tremor_filter, self.strength)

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
        self.fit_job.submit(key, lambda _report: _fit_and_sample(points, *key), self._on_fit)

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
            self.result_label.setText(
                f"{out.fit.points.shape[0]} points -> {c.n_poles} poles (level {out.level:g}); "
                f"distance of the points: max {out.residuals.max():.4g} mm, rms {rms:.4g} mm"
            )
        self.last_update_ms = (time.perf_counter() - self._requested_at) * 1e3
        self.result_arrived()

    def commit_ready(self) -> bool:
        """OK commits once the fit of the current settings is shown (and valid: :meth:`accept`)."""
        return self.shown_key == self.settings() and not self.fit_job.busy

    def show_finishing(self) -> None:
        self.busy.say("finishing: OK commits the fit as soon as it is ready")

    def commands(self) -> list[str]:
        if self.edit_object is not None:
            return self.edit_commands(Level=-1 if self.level is None else self.level, TremorFilter=self.tremor_filter,
                                      FilterStrength=-1.0 if self.strength is None else self.strength)
        return self.make_commands("fit", "make_fit", f"level={self.level!r}, tremor_filter={self.tremor_filter!r}, "
                                                     f"strength={self.strength!r}")
