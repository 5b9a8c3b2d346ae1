"""The Smooth segment task panel: a level slider for one segment, joins C0 or C1, live preview.

The chain around the selected edge is resolved once when the panel opens
(:class:`~freecad_sketchwb.features.smooth_segment.SmoothSegmentSession`,
with the segment's uniform refit); the slider runs over the segment's real
levels ``0 .. FinestLevel`` in steps of ``1 / STEPS_PER_LEVEL``, each change
recomputes :func:`sketchwb_core.splitting.smooth_segment` of the refit and redraws the
smoothed segment (orange) in the 3D view, the neighbours staying as they are.
The deviation from the original segment (the exact computation) follows once
the slider rests (:data:`DEVIATION_DELAY_MS`), in a worker thread, preceded by
the parametric upper bound of the preview (shown as a bound).  OK commits
``make_smooth_segment(...)`` (edit mode: the object's Mode, Tolerance, Level and
Continuity) as one undo step; Cancel leaves the document untouched.

Mode ``tolerance`` (the default of a new object) searches, in a worker, the
fewest poles - never more than the segment's unless "allow more poles" is
ticked - and among them the lowest level whose two-sided distance from the
segment is within the tolerance
(:meth:`~freecad_sketchwb.features.smooth_segment.SmoothSegmentSession.to_tolerance`;
the spin box starts at 3 % of the segment's bounding diagonal); the slider
then shows the level found, and the readout the poles, the certified
deviation and that of the level below.  When no such level is within the
tolerance the segment is kept as it is.  OK waits for the search.
"""

from __future__ import annotations

import time

from PySide import QtGui

from .level_controls import DEVIATION_DELAY_MS, STEPS_PER_LEVEL, LevelPanel
from .panel_base import combo_row, select_text, spin_row

__all__ = ["SmoothSegmentTaskPanel", "STEPS_PER_LEVEL", "DEVIATION_DELAY_MS"]


class SmoothSegmentTaskPanel(LevelPanel):
    TITLE = "Smooth segment"
    ICON = "smooth_segment"
    TRANSACTION = "Smooth segment"

    MARKERS = True
    #: The session reads the chain's edges from the document (segment_chain), so it is built
    #: in the GUI thread; a segment is a piece of a curve, its refit small.
    OPEN_IN_WORKER = False
    BUSY_NAME = "sketchwbSegLevel"

    def prepare(self, links):
        return links

    def make_session(self, links, report):
        from freecad_sketchwb.features.smooth_segment import SmoothSegmentSession

        return SmoothSegmentSession(links)

    def source_text(self, s) -> str:
        if s is None:
            return ""
        return (f"Source: {s.description}\nsegment {s.chain.index + 1} of {len(s.chain.segments)}: "
                f"{s.segment.n_poles} poles, degree {s.segment.degree}; finest level {s.finest} "
                f"({2 ** s.finest + 3} poles after the refit)")

    def _wanted_mode(self, level: float | None) -> tuple[str, float | None, bool]:
        """Mode, tolerance and allow-more-poles to open with (the edited object's, or a new one's)."""
        obj = self.edit_object
        if obj is not None and "Mode" in obj.PropertiesList:
            t = float(getattr(obj.Tolerance, "Value", obj.Tolerance))
            return str(obj.Mode), (t if t > 0 else None), bool(obj.AllowMorePoles)
        if obj is not None:
            return "level", None, False
        return ("tolerance" if level is None else "level"), None, False

    def _build(self, level: float | None, continuity: str | None) -> None:
        from freecad_sketchwb.features.smooth_segment import CONTINUITIES, MODES

        s = self.session
        self.result = None
        self.tolerance_result = None
        self._tolerance_shown = None
        mode, tolerance, allow = self._wanted_mode(level)
        box = QtGui.QWidget()
        bl = QtGui.QVBoxLayout(box)
        bl.setContentsMargins(0, 0, 0, 0)
        self.mode_combo = combo_row(bl, "Mode:", "sketchwbSegMode", MODES,
                                    "tolerance: the fewest poles within the tolerance of the segment (both ways); "
                                    "level: the segment at the level of the slider")
        self.tolerance_spin = QtGui.QDoubleSpinBox()
        self.tolerance_spin.setObjectName("sketchwbSegTolerance")
        self.tolerance_spin.setDecimals(4)
        default = s.default_tolerance
        self.tolerance_spin.setRange(1e-4, max(1e6, 100.0 * default))
        self.tolerance_spin.setSingleStep(max(1e-4, round(default / 10.0, 4)))
        self.tolerance_spin.setSuffix(" mm")
        self.tolerance_spin.setToolTip("Largest distance from the original segment, both ways "
                                       "(default: 3 % of the segment's bounding diagonal)")
        bl.addLayout(spin_row("Tolerance:", self.tolerance_spin))
        self.more_poles_box = QtGui.QCheckBox("Allow more poles than the segment has")
        self.more_poles_box.setObjectName("sketchwbSegMorePoles")
        bl.addWidget(self.more_poles_box)
        self.tolerance_busy = self.busy_indicator("sketchwbSegTol", bl)
        self.body_layout.addWidget(box)
        self.tolerance_job = self.worker("tolerance")
        select_text(self.mode_combo, mode, "tolerance")
        self.tolerance_spin.setValue(default if tolerance is None else float(tolerance))
        self.more_poles_box.setChecked(allow)
        self.add_level_controls(
            s.finest, "Level of the segment (coarse - fine):",
            ("sketchwbSegLevelSlider", "sketchwbSegLevelSpin", "sketchwbSegContinuity"), CONTINUITIES,
            "Continuity at the joins:",
            "Kept at the joins with the neighbouring segments: C0 points, C1 also derivatives")
        self.start(max(0.0, s.finest - 2.0) if level is None else float(level), continuity, "C1")
        self.mode_combo.currentIndexChanged.connect(lambda _i: self.refresh())
        self.tolerance_spin.valueChanged.connect(lambda _v: self.refresh())
        self.more_poles_box.toggled.connect(lambda _on: self.refresh())

    # ------------------------------------------------------------- tolerance mode
    @property
    def mode(self) -> str:
        return str(self.mode_combo.currentText())

    @property
    def tolerance(self) -> float:
        return round(float(self.tolerance_spin.value()), 6)

    @property
    def allow_more_poles(self) -> bool:
        return bool(self.more_poles_box.isChecked())

    def _tolerance_key(self) -> tuple:
        return (self.tolerance, self.continuity, self.allow_more_poles)

    def _enable(self) -> None:
        tol = self.mode == "tolerance"
        self.tolerance_spin.setEnabled(tol)
        self.more_poles_box.setEnabled(tol)
        self.slider.setEnabled(not tol)
        self.spin.setEnabled(not tol)

    def _compute_tolerance(self) -> None:
        """Ask the worker for the tolerance search of the current inputs (the one in progress is superseded)."""
        self._deviation_timer.stop()
        self.deviation_job.cancel()
        key = self._tolerance_key()
        s = self.session
        self.result_label.setText(f"Tolerance {key[0]:.4g} mm: searching the fewest poles...")
        self.deviation_label.setText("")
        self.deviation_final = False
        self.tolerance_busy.start("searching the fewest poles within the tolerance...")
        self.tolerance_job.submit(key, lambda _report: s.to_tolerance(*key), self._on_tolerance)

    def _on_tolerance(self, key, value, err, ms) -> None:
        import numpy as np

        from sketchwb_core.bspline import CurveError

        if self.closed or self.mode != "tolerance" or key != self._tolerance_key():
            return  # stale
        self.tolerance_busy.stop()
        self._tolerance_shown = key
        self.deviation_ms = ms
        if err is not None:
            self.valid = False
            self.tolerance_result = None
            self.error_label.setText(str(err) if isinstance(err, CurveError) else f"{type(err).__name__}: {err}")
            self.preview.clear()
            self.result_label.setText("")
            self.result_arrived()
            return
        self.valid = True
        if not self.ok_pending:
            self.error_label.setText("")
        tr = self.tolerance_result = value
        new = tr.segment
        self.preview_curve = new
        self.preview.set_points(self.session.points_of(new))
        self.preview.set_markers(self.session.points_of(new, np.array(new.domain)))
        if tr.kept:
            self.result_label.setText(
                f"Tolerance {tr.tolerance:.4g} mm: kept as it is, {tr.n_poles} poles (no level with at most "
                f"{tr.source_poles} poles is within the tolerance; allow more poles to search finer levels)")
            self.deviation_label.setText("Deviation from the segment: 0 mm (unchanged)")
        else:
            self.level_control.set_value(tr.level)
            self.result_label.setText(f"Tolerance {tr.tolerance:.4g} mm: level {tr.level:.4g}, {tr.n_poles} poles "
                                      f"(the segment has {tr.source_poles}), {tr.continuity} joins")
            text = (f"Deviation from the segment: {tr.deviation:.4g} mm (both ways, certified) "
                    f"\u2264 {tr.tolerance:.4g} mm")
            if tr.coarser_deviation is not None:
                j = int(np.ceil(tr.level)) - 1
                text += f"; level {j} ({2 ** j + 3} poles) deviates {tr.coarser_deviation:.4g} mm"
            self.deviation_label.setText(text)
        self.deviation_final = True
        self.result_arrived()

    def commit_ready(self) -> bool:
        """Tolerance mode: OK waits for the search of the current inputs."""
        if not super().commit_ready():
            return False
        if self.session is None or self.mode != "tolerance":
            return True
        return self._tolerance_shown == self._tolerance_key() and not self.tolerance_job.busy

    def compute(self) -> None:
        import numpy as np

        self._enable()
        if self.mode == "tolerance":
            self._compute_tolerance()
            return
        self.tolerance_job.cancel()
        self.tolerance_busy.stop()
        t0 = time.perf_counter()
        new = self.session.preview(self.level, self.continuity)
        self.preview_curve = new
        self.preview.set_points(self.session.points_of(new))
        self.preview.set_markers(self.session.points_of(new, np.array(new.domain)))
        self.result_label.setText(f"Level {self.level:.2f}: {new.n_poles} poles, {self.continuity} joins")
        self.last_step_ms = (time.perf_counter() - t0) * 1e3
        self.deviation_pending("the segment")

    def deviation_work(self):
        s, L, c, new = self.session, self.level, self.continuity, self.preview_curve

        def work(report):
            from sketchwb_core.distance_certified import parametric_bound

            bound = parametric_bound(s.segment, new).value
            report(f"Deviation from the segment: \u2264 {bound:.4g} mm (bound; exact value computing...)")
            return s.smooth(L, c)

        return work

    def deviation_done(self, res) -> str:
        self.result = res
        return f"Deviation from the segment: {res.deviation:.4g} mm (at equal parameters)"

    def commands(self) -> list[str]:
        L, c = self.level, self.continuity
        if self.edit_object is not None:
            return self.edit_commands(Mode=self.mode, Tolerance=self.tolerance, AllowMorePoles=self.allow_more_poles,
                                      Level=L, Continuity=c)
        if self.mode == "tolerance":
            return self.make_commands("smooth_segment", "make_smooth_segment",
                                      f"continuity={c!r}, mode='tolerance', tolerance={self.tolerance!r}, "
                                      f"allow_more_poles={self.allow_more_poles!r}")
        return self.make_commands("smooth_segment", "make_smooth_segment", f"level={L!r}, continuity={c!r}, "
                                                                           f"mode='level'")
