"""Task panel base: the preview's life cycle, OK / Cancel, one undo transaction.

* Opening a panel changes nothing in the document: its preview is a Coin node
  (:mod:`.preview`), its model is computed in memory.
* Cancel removes the preview and closes the panel: the document's objects,
  properties and undo stack are as before.
* OK runs the panel's :meth:`PreviewPanel.commands` - Python lines calling the
  headless ``make_x(...)`` - through ``Gui.doCommand`` (so the macro recorder
  gets them) inside one transaction named after the command.
* A panel opened by double-clicking an existing object (edit mode) sets that
  object's properties instead, also in one transaction.
* Readouts that take time run in worker threads (:meth:`PreviewPanel.worker`,
  :mod:`.worker`); Cancel and close stop them.  A panel whose OK needs a readout
  (:meth:`PreviewPanel.commit_ready`) does not block when OK comes early: it says
  "finishing..." and commits when the result arrives (:meth:`PreviewPanel.result_arrived`).
* What a panel computes when it opens (a multiresolution, a first fit) runs in
  a worker too: the panel shows at once what it knows (the source, its
  poles) with a :class:`BusyIndicator`, and the rest when it arrives.
"""

from __future__ import annotations

import weakref
from typing import Any, Sequence

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

from .resources import icon_path

__all__ = ["PreviewPanel", "run_transaction", "links_code", "open_panels", "ERROR_STYLE", "spin_row", "debounce",
           "add_label", "combo_row", "select_text", "FINISHING", "BusyIndicator"]

FINISHING = "finishing: OK commits the result as soon as it is ready"

ERROR_STYLE = "color: #b00020;"
_OPEN: "weakref.WeakSet[PreviewPanel]" = weakref.WeakSet()


def open_panels() -> list:
    """The sketchwb task panels now open (for scripts and tests driving them)."""
    return [p for p in list(_OPEN) if not p.closed]


def links_code(doc, links: Sequence[tuple[Any, Sequence[str]]]) -> str:
    """Python source of a link list, by document and object name:
    ``[(App.getDocument('D').getObject('Sketch'), ('Edge1',))]`` (``doc`` is
    the document the result goes to; each object names its own)."""
    items = []
    for obj, subs in links:
        subs = tuple(s for s in subs if s)
        ref = f"App.getDocument({obj.Document.Name!r}).getObject({obj.Name!r})"
        items.append(f"({ref}, {subs!r})" if subs else ref)
    return "[" + ", ".join(items) + "]"


def run_transaction(doc, title: str, lines: Sequence[str]) -> None:
    """Run ``lines`` with ``Gui.doCommand`` as one undo step named ``title``."""
    doc.openTransaction(title)
    try:
        for line in lines:
            Gui.doCommand(line)
    except Exception:
        doc.abortTransaction()
        raise
    doc.commitTransaction()


class PreviewPanel:
    """Base of the sketchwb task panels.

    Subclasses build their widgets into ``self.layout``, call :meth:`refresh`
    when an input changes, and define :meth:`compute` (update the preview;
    raise CurveError for input it cannot take) and :meth:`commands`.
    """

    TITLE = "sketchwb"
    ICON = "workbench"
    TRANSACTION = "sketchwb"
    #: Attributes holding more 3D-view parts (with a ``remove()``) that close and abandon take away.
    OVERLAYS: tuple[str, ...] = ()

    def __init__(self, doc, edit_object=None, markers: bool = False):
        from .preview import CurvePreview

        self.doc = doc
        self.edit_object = edit_object
        self.closed = False
        self.form = QtGui.QWidget()
        self.form.setWindowTitle(self.TITLE)
        self.form.setWindowIcon(QtGui.QIcon(icon_path(self.ICON)))
        self.layout = QtGui.QVBoxLayout(self.form)
        self.error_label = QtGui.QLabel("")
        self.error_label.setStyleSheet(ERROR_STYLE)
        self.error_label.setWordWrap(True)
        self.valid = True
        self.ok_pending = False
        self._workers: list = []
        self._timers: list = []
        self._busy: list = []
        self.preview = CurvePreview(markers=markers)
        _OPEN.add(self)

    # -------------------------------------------------------------- workers
    def worker(self, name: str):
        """A :class:`.worker.LatestJob` of this panel (stopped when the panel closes)."""
        from .worker import LatestJob

        job = LatestJob(self.form, f"sketchwb-{self.TITLE.lower().replace(' ', '-')}-{name}")
        self._workers.append(job)
        return job

    def busy_indicator(self, name: str, layout=None) -> "BusyIndicator":
        """A :class:`BusyIndicator` added to ``layout`` (default the panel's), stopped on close."""
        b = BusyIndicator(self.layout if layout is None else layout, self.form, name)
        self._busy.append(b)
        return b

    def timer(self, msec: int, slot) -> QtCore.QTimer:
        """A single-shot timer of this panel (a debounce; counted by :attr:`idle`, stopped on close)."""
        t = debounce(self.form, msec, slot)
        self._timers.append(t)
        return t

    @property
    def idle(self) -> bool:
        """Nothing waiting or computing: every readout shows the current inputs (a closed
        panel stopped everything; its timers may be gone with its form)."""
        if self.closed:
            return True
        return not any(w.busy for w in self._workers) and not any(t.isActive() for t in self._timers)

    def _stop_workers(self) -> None:
        for t in self._timers:
            t.stop()
        for w in self._workers:
            w.close()
        for b in self._busy:
            b.stop()

    def commit_ready(self) -> bool:
        """Whether OK can commit now; panels whose OK needs a readout still computing say False."""
        return True

    def hurry(self) -> None:
        """OK was pressed early: start what a debounce timer is holding back (override)."""

    def show_finishing(self) -> None:
        """Say that OK waits for the readout (override to show it elsewhere)."""
        self.error_label.setText(FINISHING)

    def result_arrived(self) -> None:
        """Subclasses call this after showing a readout: an OK that waited for it commits on the
        next event-loop pass (not inside the worker's delivery, whose timer the closing panel
        deletes with its form)."""
        if self.ok_pending and not self.closed and self.commit_ready():
            QtCore.QTimer.singleShot(0, self._commit_waiting)

    def _commit_waiting(self) -> None:
        if not (self.ok_pending and not self.closed and self.commit_ready()):
            return
        self.ok_pending = False
        if self.valid:
            PreviewPanel.accept(self)
        else:
            App.Console.PrintError(f"sketchwb {self.TITLE}: {self.error_label.text()}\n")

    def withdraw_ok(self) -> None:
        """An input changed while OK waited: that OK no longer stands."""
        if self.ok_pending:
            self.ok_pending = False
            self.error_label.setText("settings changed while OK waited: press OK again for these")

    # -------------------------------------------------------------- helpers
    def finish_layout(self) -> None:
        self.layout.addWidget(self.error_label)
        self.layout.addStretch(1)

    def _remove_overlays(self) -> None:
        for name in self.OVERLAYS:
            part = getattr(self, name, None)
            if part is not None:
                part.remove()

    def abandon(self) -> None:
        """Undo what the constructor did (the preview) when it fails half-way."""
        self._stop_workers()
        self._remove_overlays()
        self.closed = True
        _OPEN.discard(self)
        self.preview.remove()

    def refresh(self) -> None:
        """Recompute the preview; show the error instead when the input is refused."""
        from sketchwb_core.bspline import CurveError

        try:
            self.compute()
        except CurveError as err:
            self.valid = False
            self.error_label.setText(str(err))
            self.preview.clear()
            return
        self.valid = True
        if self.ok_pending:
            self.withdraw_ok()
        elif self.error_label.text():
            self.error_label.setText("")

    def compute(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def doc_code(self) -> str:
        """Python source naming the panel's document."""
        return f"App.getDocument({self.doc.Name!r})"

    def edit_commands(self, **values: Any) -> list[str]:
        """Edit mode: lines setting the edited object's properties, then a recompute."""
        d = self.doc_code()
        ref = f"{d}.getObject({self.edit_object.Name!r})"
        return [f"{ref}.{name} = {value!r}" for name, value in values.items()] + [f"{d}.recompute()"]

    def make_commands(self, module: str, function: str, arguments: str) -> list[str]:
        """Create mode: ``freecad_sketchwb.features.<module>.<function>(links, arguments,
        doc=...)`` on the panel's links, then a recompute."""
        d = self.doc_code()
        alias = f"sketchwb_{module}"
        return [
            f"import freecad_sketchwb.features.{module} as {alias}",
            f"{alias}.{function}({links_code(self.doc, self.links)}, {arguments}, doc={d})",
            f"{d}.recompute()",
        ]

    def commands(self) -> list[str]:  # pragma: no cover - overridden
        raise NotImplementedError

    # ------------------------------------------------------- task dialog API
    def getStandardButtons(self) -> int:
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def accept(self) -> bool:
        if not self.valid:
            App.Console.PrintError(f"sketchwb {self.TITLE}: {self.error_label.text()}\n")
            return False
        if not self.commit_ready():  # the readout OK needs is on its way: commit when it lands
            self.ok_pending = True
            self.hurry()
            self.show_finishing()
            return False
        title = f"Edit {self.TRANSACTION}" if self.edit_object is not None else self.TRANSACTION
        try:
            run_transaction(self.doc, title, self.commands())
        finally:
            self.close()
        return True

    def reject(self) -> bool:
        self.close()
        return True

    def close(self) -> None:
        if self.closed:
            return
        self._stop_workers()
        self._remove_overlays()
        self.closed = True
        _OPEN.discard(self)
        self.preview.remove()
        if self.edit_object is not None and Gui.ActiveDocument is not None:
            Gui.ActiveDocument.resetEdit()  # the view provider's unsetEdit closes the dialog
        else:
            Gui.Control.closeDialog()

    def needsFullSpace(self) -> bool:
        return False


class BusyIndicator:
    """Qt's busy bar (no known end) and a line saying what is computing and for how long.

    ``start(text)`` shows both and counts the seconds from then (updated by a timer of
    ``parent``), ``say(text)`` changes the text and keeps the count, ``stop()`` hides them.
    ``name`` is the object name prefix (``<name>Busy`` bar, ``<name>BusyText`` label).
    """

    def __init__(self, layout, parent: QtGui.QWidget, name: str):
        import time

        self._clock = time.perf_counter
        self.bar = QtGui.QProgressBar()
        self.bar.setObjectName(f"{name}Busy")
        self.bar.setRange(0, 0)
        self.bar.setTextVisible(False)
        self.bar.setMaximumHeight(10)
        layout.addWidget(self.bar)
        self.label = add_label(layout, "", f"{name}BusyText")
        self._text = ""
        self._since = 0.0
        self._timer = QtCore.QTimer(parent)
        self._timer.setInterval(100)
        self._timer.timeout.connect(self._tick)
        self.stop()

    @property
    def active(self) -> bool:
        return self._timer.isActive()

    def start(self, text: str) -> None:
        self._since = self._clock()
        self.say(text)
        self._timer.start()

    def say(self, text: str) -> None:
        self._text = text
        self.bar.setVisible(True)
        self.label.setVisible(True)
        self._tick()

    def _tick(self) -> None:
        self.label.setText(f"{self._text} ({self._clock() - self._since:.1f} s)")

    def stop(self) -> None:
        self._timer.stop()
        self.bar.setVisible(False)
        self.label.setVisible(False)
        self.label.setText("")


def spin_row(label: str, widget: QtGui.QWidget) -> QtGui.QHBoxLayout:
    row = QtGui.QHBoxLayout()
    row.addWidget(QtGui.QLabel(label))
    row.addWidget(widget, 1)
    return row


def debounce(parent: QtGui.QWidget, msec: int, slot) -> QtCore.QTimer:
    t = QtCore.QTimer(parent)
    t.setSingleShot(True)
    t.setInterval(msec)
    t.timeout.connect(slot)
    return t


def add_label(layout, text: str = "", name: str | None = None) -> QtGui.QLabel:
    """A word-wrapping label added to ``layout``."""
    label = QtGui.QLabel(text)
    if name:
        label.setObjectName(name)
    label.setWordWrap(True)
    layout.addWidget(label)
    return label


def combo_row(layout, label: str, name: str, items: Sequence[str], tooltip: str | None = None) -> QtGui.QComboBox:
    """A combo box of ``items`` named ``name``, added to ``layout`` after ``label``."""
    combo = QtGui.QComboBox()
    combo.setObjectName(name)
    combo.addItems(list(items))
    if tooltip:
        combo.setToolTip(tooltip)
    layout.addLayout(spin_row(label, combo))
    return combo


def select_text(combo: QtGui.QComboBox, text: str | None, default: str | None = None) -> None:
    """Select the item ``text`` (else ``default``, else the first item)."""
    idx = combo.findText(text) if text else -1
    if idx < 0 and default is not None:
        idx = combo.findText(default)
    combo.setCurrentIndex(max(idx, 0))
