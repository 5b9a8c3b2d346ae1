"""A slider and a spin box over one real value, and the level panels built on them.

:class:`LinkedSlider` keeps a ``QSlider`` (integer positions, ``steps`` a unit)
and a ``QDoubleSpinBox`` on the same value: moving one moves the other and
calls ``on_change`` once; setting the value from code calls nothing.

:class:`LevelPanel` is the task panel of the smoothing commands (Smooth,
Smooth segment): a slider over the real levels ``0 .. finest`` in steps of
``1 / STEPS_PER_LEVEL``, a continuity combo box, a result line and a
deviation line.  The preview (poles, the drawn curve) is computed in the GUI
thread at each step, with a fast upper bound of the deviation when the panel
has one (labelled as a bound); the exact deviation follows once the slider
rests (:data:`DEVIATION_DELAY_MS`), in a worker (:mod:`.worker`).  A new step
drops the readout in progress; Cancel leaves nothing computing.  The model
(the multiresolution of the source) is built in a worker when the panel
opens: the source line and a busy bar show meanwhile.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

from PySide import QtCore, QtGui

from .panel_base import FINISHING, PreviewPanel, add_label, combo_row, debounce, select_text, spin_row

__all__ = ["LinkedSlider", "LevelPanel", "STEPS_PER_LEVEL", "DEVIATION_DELAY_MS"]

STEPS_PER_LEVEL = 100
#: The deviation readout starts once the slider has rested this long.
DEVIATION_DELAY_MS = 60


class LinkedSlider:
    """A slider (``title`` above it) and a spin box (``label`` before it) over
    ``0 .. maximum``, added to ``layout``."""

    def __init__(self, layout, title: str, label: str, maximum: float, steps: int, *, slider_name: str,
                 spin_name: str, decimals: int, spin_step: float, page_step: int, ticks: bool = False,
                 tooltip: str | None = None, on_change: Callable[[], None] | None = None):
        self.maximum = float(maximum)
        self.steps = int(steps)
        self.on_change = on_change
        self._syncing = False
        self.slider = QtGui.QSlider(QtCore.Qt.Horizontal)
        self.slider.setObjectName(slider_name)
        self.slider.setRange(0, int(round(self.maximum * self.steps)))
        self.slider.setSingleStep(5)
        self.slider.setPageStep(page_step)
        if ticks:
            self.slider.setTickInterval(page_step)
            self.slider.setTickPosition(QtGui.QSlider.TicksBelow)
        if tooltip:
            self.slider.setToolTip(tooltip)
        layout.addWidget(QtGui.QLabel(title))
        layout.addWidget(self.slider)
        self.spin = QtGui.QDoubleSpinBox()
        self.spin.setObjectName(spin_name)
        self.spin.setRange(0.0, self.maximum)
        self.spin.setDecimals(decimals)
        self.spin.setSingleStep(spin_step)
        layout.addLayout(spin_row(label, self.spin))
        self.slider.valueChanged.connect(self._on_slider)
        self.spin.valueChanged.connect(self._on_spin)

    @property
    def value(self) -> float:
        return round(float(self.spin.value()), 6)

    def set_value(self, value: float) -> None:
        """Move both widgets to ``value`` (clipped to the range); ``on_change`` is not called."""
        v = min(max(float(value), 0.0), self.maximum)
        self._syncing = True
        self.spin.setValue(v)
        self.slider.setValue(int(round(v * self.steps)))
        self._syncing = False

    def _on_slider(self, position: int) -> None:
        if self._syncing:
            return
        self._syncing = True
        self.spin.setValue(position / self.steps)
        self._syncing = False
        self._changed()

    def _on_spin(self, value: float) -> None:
        if self._syncing:
            return
        self._syncing = True
        self.slider.setValue(int(round(value * self.steps)))
        self._syncing = False
        self._changed()

    def _changed(self) -> None:
        if self.on_change is not None:
            self.on_change()


class LevelPanel(PreviewPanel):
    """Base of the level panels.

    A subclass defines :meth:`prepare` (in the GUI thread: read the selection,
    refuse a bad one before anything is shown; cheap), :meth:`make_session`
    (the model of what ``prepare`` returned: numerics only, run in a worker
    when :attr:`OPEN_IN_WORKER`), :meth:`source_text` (the source line, before
    and after the model is there), ``_build(level, continuity)`` (once the
    model is there: :meth:`add_level_controls` and :meth:`start`, into
    :attr:`body_layout`), :meth:`compute` (calling :meth:`deviation_pending`
    at the end) and :meth:`deviation_work` (the readout shown once the slider
    rests).

    While the model is computed the panel shows the source line and a busy
    bar with the time elapsed; OK then waits for the model and commits
    (the GUI stays live), Cancel interrupts it.
    """

    #: Point markers in the preview, which is then drawn over the source edge.
    MARKERS = False
    #: Build the model in a worker thread (else in the GUI thread, before the panel shows).
    OPEN_IN_WORKER = True
    #: Object-name prefix of the opening busy bar (``<name>Busy``, ``<name>BusyText``).
    BUSY_NAME = "sketchwbLevel"
    #: What the exact deviation readout is called while it computes.
    EXACT_NAME = "exact value"

    def __init__(self, links: Sequence[tuple[Any, Sequence[str]]], level: float | None = None,
                 continuity: str | None = None, edit_object=None):
        self.links = [(o, tuple(s)) for o, s in links]
        self.prepared = self.prepare(self.links)
        self.session = None
        super().__init__(self.links[0][0].Document, edit_object, markers=self.MARKERS)
        if self.MARKERS:
            from .segment_panel import draw_on_top

            draw_on_top(self.preview.root)
        try:
            self._open(level, continuity)
        except BaseException:
            self.abandon()
            raise

    def _open(self, level: float | None, continuity: str | None) -> None:
        import time

        self.source_label = add_label(self.layout, self.source_text(None))
        self.body = QtGui.QWidget()
        self.body_layout = QtGui.QVBoxLayout(self.body)
        self.body_layout.setContentsMargins(0, 0, 0, 0)
        self.layout.addWidget(self.body)
        self.opening = self.busy_indicator(self.BUSY_NAME)
        self.finish_layout()
        self.opening_ms = float("nan")
        self._wanted = (level, continuity)
        self.opening_job = self.worker("opening")
        if not self.OPEN_IN_WORKER:
            t0 = time.perf_counter()
            session = self.make_session(self.prepared, lambda _text: None)
            self._session_ready(session, (time.perf_counter() - t0) * 1e3)
            return
        self.opening.start(self.opening_text())
        prepared, make = self.prepared, self.make_session
        self.opening_job.submit("open", lambda report: make(prepared, report), self._on_session,
                                self._on_opening_partial)

    def prepare(self, links):  # pragma: no cover - overridden
        """In the GUI thread: what :meth:`make_session` needs of the selection (raises for a bad one)."""
        raise NotImplementedError

    def make_session(self, prepared, report):  # pragma: no cover - overridden
        """The model (in a worker when :attr:`OPEN_IN_WORKER`); ``report(text)`` says what it computes
        now, ``report(model)`` hands the model over early (the panel is usable while the job
        finishes what the model still lacks: :meth:`session_complete` follows)."""
        raise NotImplementedError

    def session_complete(self) -> None:
        """The opening job finished after handing the model over early (override)."""

    def source_text(self, session) -> str:
        """The source line; ``session`` is None while the model is computed."""
        return ""

    def opening_text(self) -> str:
        return "preparing..."

    def _on_opening_partial(self, _key, value) -> None:
        if self.closed:
            return
        if isinstance(value, str):
            self.opening.say(value)
        elif self.session is None:
            self._session_ready(value, self.opening_job.elapsed() * 1e3)

    def _on_session(self, key, session, err, ms) -> None:
        from sketchwb_core.bspline import CurveError

        if self.closed:
            return
        self.opening.stop()
        if self.session is not None:  # handed over early
            self.opening_ms = ms
            if err is None:
                self.session_complete()
            return
        if err is not None:
            self.valid = False
            self.error_label.setText(str(err) if isinstance(err, CurveError) else f"{type(err).__name__}: {err}")
            self.result_arrived()  # an OK that waited reports the error
            return
        self._session_ready(session, ms)

    def _session_ready(self, session, ms: float) -> None:
        self.session = session
        self.opening_ms = ms
        self.source_label.setText(self.source_text(session))
        level, continuity = self._wanted
        waiting, self.ok_pending = self.ok_pending, False  # the first preview is no change of the inputs
        self._build(level, continuity)
        self.ok_pending = waiting
        self.result_arrived()

    def show_finishing(self) -> None:
        if self.opening.active:
            self.opening.say(FINISHING)
        else:
            super().show_finishing()

    def commit_ready(self) -> bool:
        """OK needs the model (the level it commits may be its default): it waits while it is computed."""
        return self.session is not None or not self.opening_job.busy

    def refresh(self) -> None:
        if self.session is None:
            return
        super().refresh()

    def add_level_controls(self, finest: int, title: str, names: tuple[str, str, str], continuities: Sequence[str],
                           continuity_label: str, continuity_tooltip: str, tooltip: str | None = None) -> None:
        """The level slider and spin box over ``0 .. finest``, the continuity combo
        (``names``: their object names), the result and deviation labels."""
        self.last_step_ms = float("nan")
        self.level_control = LinkedSlider(
            self.body_layout, title, "Level:", float(finest), STEPS_PER_LEVEL, slider_name=names[0], spin_name=names[1],
            decimals=2, spin_step=0.05, page_step=STEPS_PER_LEVEL, ticks=True, tooltip=tooltip,
            on_change=self.refresh)
        self.slider, self.spin = self.level_control.slider, self.level_control.spin
        self.combo = combo_row(self.body_layout, continuity_label, names[2], continuities, continuity_tooltip)
        self.result_label = add_label(self.body_layout)
        self.deviation_label = add_label(self.body_layout)
        self.deviation_label.setObjectName(names[0].replace("Slider", "Deviation"))
        self.deviation_ms = float("nan")
        self.deviation_final = False
        self._deviation_what = ""
        self._deviation_timer = self.timer(DEVIATION_DELAY_MS, self._start_deviation)
        self.deviation_job = self.worker("deviation")

    def start(self, level: float, continuity: str | None, default_continuity: str) -> None:
        """Select the continuity, connect the combo box, show ``level``."""
        select_text(self.combo, continuity, default_continuity)
        self.combo.currentIndexChanged.connect(lambda _i: self.refresh())
        self.set_level(level)

    # ----------------------------------------------------------- inputs
    @property
    def level(self) -> float:
        return self.level_control.value

    @property
    def continuity(self) -> str:
        return str(self.combo.currentText())

    def set_level(self, level: float) -> None:
        """Move the slider (and spin box) to ``level``; the preview follows."""
        self.level_control.set_value(level)
        self.refresh()

    def set_continuity(self, continuity: str) -> None:
        self.combo.setCurrentIndex(self.combo.findText(continuity))

    # ----------------------------------------------------------- deviation
    def deviation_pending(self, what: str, bound: float | None = None) -> None:
        """Say the deviation from ``what`` follows (``bound``: a certified upper bound known
        now, shown as one); compute it once the slider rests."""
        self._deviation_what = what
        self.deviation_final = False
        self.show_bound(bound)
        self.deviation_job.cancel()  # for the inputs before: stale
        self._deviation_timer.start()

    def show_bound(self, bound: float | None) -> None:
        """While the exact deviation computes: "..." or the certified upper bound ``bound``."""
        what = self._deviation_what
        if bound is None:
            self.deviation_label.setText(f"Deviation from {what}: ...")
        else:
            self.deviation_label.setText(f"Deviation from {what}: \u2264 {bound:.4g} mm "
                                         f"(bound; {self.EXACT_NAME} computing...)")

    def deviation_work(self):  # pragma: no cover - overridden
        """In the GUI thread: ``work(report)`` for the current inputs, run in the worker;
        it may ``report(text)`` a bound first and returns what :meth:`deviation_done` shows."""
        raise NotImplementedError

    def deviation_done(self, value) -> str:
        """In the GUI thread: the final deviation line of ``value`` (what ``work`` returned)."""
        return str(value)

    def _deviation_key(self):
        return (self.level, self.continuity)

    def _start_deviation(self) -> None:
        if self.closed or not self.valid:
            return
        self.deviation_job.submit(self._deviation_key(), self.deviation_work(), self._on_deviation,
                                  self._on_deviation_bound)

    def hurry(self) -> None:
        if self.session is not None and self._deviation_timer.isActive():
            self._deviation_timer.stop()
            self._start_deviation()

    def _on_deviation_bound(self, key, text) -> None:
        if key == self._deviation_key():
            self.deviation_label.setText(text)

    def _on_deviation(self, key, value, err, ms) -> None:
        from sketchwb_core.bspline import CurveError

        if self.closed or key != self._deviation_key():
            return  # stale
        self.deviation_ms = ms
        if err is not None:
            self.deviation_label.setText(str(err) if isinstance(err, CurveError) else f"{type(err).__name__}: {err}")
        else:
            self.deviation_label.setText(self.deviation_done(value))
        self.deviation_final = True
        self.result_arrived()
