"""The Remove knots task panel: count or tolerance, method, continuity, live readout.

The method ``rebuild`` (by tolerance only) has a degree control, shown for it alone.

Every change of an input runs :func:`~freecad_sketchwb.features.remove_knots.run_removal`
on the source curve (resolved once when the panel opens) and shows the poles
before and after, the true two-sided deviation and the method that made the
result; the reduced curve is drawn in orange, its knots as markers.

A removal can take from milliseconds to seconds (the optimal method, many
knots), so it runs in a worker thread (the panels' shared :class:`.worker.LatestJob`:
a new run interrupts the one in progress, Cancel stops it) and the readout says "computing..."
meanwhile, with a busy bar and the time elapsed; while the previous removal took more than :data:`FAST_MS`, new
inputs wait :data:`DEBOUNCE_MS` of quiet (a ``QTimer``) before a run starts,
and a run for inputs that changed meanwhile is discarded and redone for the
current ones (the one in progress is interrupted).  The Coin preview is only touched from the GUI thread.

OK commits ``make_remove_knots(...)`` (edit mode: the object's settings) as
one undo step.  The result shown is the one committed:
:func:`~freecad_sketchwb.features.remove_knots.run_removal` keeps it, so the
check in ``make_remove_knots`` and the recompute take it instead of computing
again.  OK pressed while the removal for the current settings still runs does
not block the GUI: the panel says "finishing..." and commits as soon as the
result is there (or shows the error and stays open); changing a setting
meanwhile withdraws that OK.  Cancel leaves the document untouched.
"""

from __future__ import annotations

import time
from typing import Any, Sequence

from PySide import QtGui

import FreeCAD as App

from .panel_base import FINISHING, PreviewPanel, add_label, combo_row, select_text, spin_row
from .worker import POLL_MS

__all__ = ["RemoveKnotsTaskPanel", "FAST_MS", "DEBOUNCE_MS", "POLL_MS"]

#: A removal faster than this is redone at once on every change.
FAST_MS = 100.0
#: Otherwise new inputs wait this long without change.
DEBOUNCE_MS = 150
COMPUTING = "computing..."


class RemoveKnotsTaskPanel(PreviewPanel):
    TITLE = "Remove knots"
    ICON = "remove_knots"
    TRANSACTION = "Remove knots"

    def __init__(self, links: Sequence[tuple[Any, Sequence[str]]], mode: str = "tolerance", count: int | None = None,
                 tolerance: float | None = None, method: str = "auto", continuity: str = "C0", edit_object=None,
                 degree: str | None = None):
        from freecad_sketchwb.features.sources import resolve_curve

        self.links = [(o, tuple(s)) for o, s in links]
        self.resolved = resolve_curve(self.links, what="Remove knots")  # bad selection: refused before showing
        self.curve = self.resolved.curve
        super().__init__(self.links[0][0].Document, edit_object, markers=True)
        from .segment_panel import draw_on_top

        draw_on_top(self.preview.root)
        try:
            if degree is None:
                degree = str(getattr(edit_object, "Degree", "3"))
            self._build(mode, count, tolerance, method, continuity, str(degree))
        except BaseException:
            self.abandon()
            raise

    def _build(self, mode, count, tolerance, method, continuity, degree) -> None:
        import numpy as np

        from freecad_sketchwb.features.remove_knots import CONTINUITIES, DEGREES, METHODS, MODES

        c = self.curve
        self.n_inner = int(c.knots.size - 2 * (c.degree + 1))
        self.last_compute_ms = 0.0
        self.last_update_ms = float("nan")
        self.result = None
        self._requested_at = None
        self.removal_job = self.worker("removal")
        self._busy_timer = self.timer(100, self._update_busy)  # the elapsed time while it runs
        diag = float(np.linalg.norm(np.ptp(c.poles, axis=0)))

        add_label(self.layout, f"Source: {self.resolved.description}\n{c.n_poles} poles, degree {c.degree}, "
                               f"{self.n_inner} interior knot copies ({self.resolved.conversion.describe()})")
        self.mode_combo = combo_row(self.layout, "Remove by:", "sketchwbRkMode", MODES,
                                    "count: remove that many knots; tolerance: as many as keep the curve within it")
        self.count_spin = QtGui.QSpinBox()
        self.count_spin.setObjectName("sketchwbRkCount")
        self.count_spin.setRange(0, max(self.n_inner, 0))
        self.layout.addLayout(spin_row("Knots to remove:", self.count_spin))
        self.tol_spin = QtGui.QDoubleSpinBox()
        self.tol_spin.setObjectName("sketchwbRkTolerance")
        self.tol_spin.setDecimals(4)
        self.tol_spin.setRange(1e-4, max(1.0, diag))
        self.tol_spin.setSingleStep(max(1e-4, float(f"{diag * 1e-3:.1g}")))
        self.tol_spin.setSuffix(" mm")
        self.layout.addLayout(spin_row("Tolerance:", self.tol_spin))
        self.method_combo = combo_row(self.layout, "Method:", "sketchwbRkMethod", METHODS,
                                      "auto: the best of every available step; standard: Tiller; "
                                      "lsq: least-squares refit; optimal: the thesis's method (2.6); "
                                      "rebuild (by tolerance): the fewest poles on equal knot spans")
        self.degree_combo = QtGui.QComboBox()
        self.degree_combo.setObjectName("sketchwbRkDegree")
        self.degree_combo.addItems(list(DEGREES))
        self.degree_combo.setToolTip("rebuild: the degree of the result, 3 to 7, or keep (the source's)")
        self.degree_label = QtGui.QLabel("Degree:")
        row = QtGui.QHBoxLayout()
        row.addWidget(self.degree_label)
        row.addWidget(self.degree_combo, 1)
        self.layout.addLayout(row)
        self.cont_combo = combo_row(self.layout, "Continuity at the ends:", "sketchwbRkContinuity", CONTINUITIES,
                                    "The ends keep their points (C0) or also their tangents (C1)")
        self.readout = add_label(self.layout, "", "sketchwbRkReadout")
        self.busy_bar = QtGui.QProgressBar()
        self.busy_bar.setObjectName("sketchwbRkBusy")
        self.busy_bar.setRange(0, 0)  # no known end: Qt's busy indicator
        self.busy_bar.setTextVisible(False)
        self.busy_bar.setMaximumHeight(10)
        self.layout.addWidget(self.busy_bar)
        self.busy_label = add_label(self.layout, "", "sketchwbRkBusyText")
        self.finish_layout()

        select_text(self.mode_combo, mode)
        self.count_spin.setValue(self.n_inner // 2 if count is None else int(count))
        self.tol_spin.setValue(float(f"{5e-3 * diag:.2g}") if tolerance is None else float(tolerance))
        select_text(self.method_combo, method)
        select_text(self.cont_combo, continuity)
        select_text(self.degree_combo, degree)
        self._update_enabled()
        self._debounce = self.timer(DEBOUNCE_MS, self._start)
        self.mode_combo.currentIndexChanged.connect(self._on_mode)
        for sig in (self.count_spin.valueChanged, self.tol_spin.valueChanged,
                    self.method_combo.currentIndexChanged, self.cont_combo.currentIndexChanged,
                    self.degree_combo.currentIndexChanged):
            sig.connect(lambda _v: self.refresh())
        self.method_combo.currentIndexChanged.connect(lambda _v: self._update_enabled())
        self.refresh()

    # ----------------------------------------------------------- inputs
    def settings(self) -> tuple:
        return (self.mode_combo.currentText(), int(self.count_spin.value()), round(float(self.tol_spin.value()), 9),
                self.method_combo.currentText(), self.cont_combo.currentText(), self.degree_combo.currentText())

    def _update_enabled(self) -> None:
        by_count = self.mode_combo.currentText() == "count"
        self.count_spin.setEnabled(by_count)
        self.tol_spin.setEnabled(not by_count)
        rebuild = self.method_combo.currentText() == "rebuild"
        self.degree_combo.setVisible(rebuild)
        self.degree_label.setVisible(rebuild)

    def _on_mode(self, _index: int) -> None:
        self._update_enabled()
        self.refresh()

    @property
    def busy(self) -> bool:
        """A removal is waiting or running, or the shown one is not for the current inputs."""
        return self.removal_job.busy or self._debounce.isActive() or self._shown_key != self.settings()

    _shown_key = None

    @property
    def idle(self) -> bool:
        return not self.busy and super().idle

    # ----------------------------------------------------------- preview
    def refresh(self) -> None:
        """Ask for the current inputs' removal (at once when the last one was fast)."""
        if self.closed:
            return
        self._requested_at = time.perf_counter()
        self.readout.setText(COMPUTING)
        self.withdraw_ok()  # a setting changed after OK: that OK no longer stands
        self._update_busy()
        if self.removal_job.busy:  # the run in progress is for other inputs: replace it at once
            self._start()
        elif self.last_compute_ms > FAST_MS:
            self._debounce.start()
        else:
            self._start()

    def _start(self) -> None:
        from freecad_sketchwb.features.remove_knots import run_removal

        if self.closed:
            return
        self._debounce.stop()
        key = self.settings()
        curve = self.curve

        def work(_report):
            try:
                return run_removal(curve, *key), None
            except Exception as err:  # CurveError, or a core failure shown instead of a traceback
                return None, err

        self.removal_job.submit(key, work, self._on_done)
        self._busy_timer.start()

    def _on_done(self, key, value, err, ms) -> None:
        if self.closed:
            return
        self.last_compute_ms = ms
        if key != self.settings():  # the inputs changed meanwhile (a newer run is pending)
            return
        res, error = value if value is not None else (None, err)
        self._show(key, res, error, ms)

    def _update_busy(self) -> None:
        """The busy bar and its text: shown while the current settings' result is not there."""
        busy = self.busy
        self.busy_bar.setVisible(busy)
        if not busy:
            self.busy_label.setText("")
            return
        waited = time.perf_counter() - (self._requested_at or time.perf_counter())
        what = FINISHING if self.ok_pending else COMPUTING
        self.busy_label.setText(f"{what} ({waited:.1f} s)")
        self._busy_timer.start()

    def _show(self, key, res, err, ms) -> None:
        import numpy as np

        from sketchwb_core.bspline import CurveError

        self._shown_key = key
        if err is not None:
            self.valid = False
            self.result = None
            msg = str(err) if isinstance(err, CurveError) else f"{type(err).__name__}: {err}"
            self.error_label.setText(msg)
            self.readout.setText("")
            self.preview.clear()
            self.preview.set_markers(np.zeros((0, 3)))
        else:
            self.valid = True
            self.result = res
            self.error_label.setText("")
            c = res.curve
            n = int(min(16384, max(513, 8 * c.n_poles)))
            P = c(np.linspace(*c.domain, n))
            K = c(np.unique(c.knots))
            if P.shape[1] == 2:
                P, K = np.c_[P, np.zeros(n)], np.c_[K, np.zeros(K.shape[0])]
            self.preview.set_points(P)
            self.preview.set_markers(K)
            gone = res.poles_before - res.poles_after
            what = f"{gone} poles fewer, rebuilt" if key[3] == "rebuild" else f"{gone} knots removed"
            self.readout.setText(
                f"Poles: {res.poles_before} -> {res.poles_after} ({what})\n"
                f"Max deviation: {res.max_deviation:.4g} mm (two-sided, certified); method {res.method}\n"
                + (f"computed in {ms:.0f} ms" if ms >= 1.0 else "the same settings' earlier result")
            )
        if self._requested_at is not None:
            self.last_update_ms = (time.perf_counter() - self._requested_at) * 1e3
        self._update_busy()
        self.result_arrived()

    def wait_idle(self, timeout_s: float = 120.0, hurry: bool = True) -> bool:
        """Process events until the readout shows the current inputs (scripts, tests);
        ``hurry``: start a debounced run at once instead of waiting for the timer."""
        end = time.perf_counter() + timeout_s
        while self.busy and not self.closed and time.perf_counter() < end:
            if hurry:
                self.hurry()
            QtGui.QApplication.processEvents()
            time.sleep(0.005)
        return not self.busy

    # ----------------------------------------------------------- commit
    def commit_ready(self) -> bool:
        """OK commits the result shown for the current settings; else "finishing..."
        and it commits once the result arrives (the GUI stays live)."""
        return not self.busy

    def show_finishing(self) -> None:
        self._update_busy()

    def hurry(self) -> None:
        if self._debounce.isActive():  # no reason to wait for the typing pause now
            self._start()
        self._update_busy()

    def commands(self) -> list[str]:
        mode, count, tol, method, cont, degree = self.settings()
        if self.edit_object is not None:
            amount = {"Count": count} if mode == "count" else {"Tolerance": tol}
            if method == "rebuild" or "Degree" in self.edit_object.PropertiesList:
                amount["Degree"] = degree
            return self.edit_commands(Mode=mode, Method=method, Continuity=cont, **amount)
        amount = f"count={count!r}" if mode == "count" else f"tolerance={tol!r}"
        extra = f", degree={degree!r}" if method == "rebuild" else ""
        return self.make_commands("remove_knots", "make_remove_knots",
                                  f"{amount}, method={method!r}, continuity={cont!r}{extra}")

