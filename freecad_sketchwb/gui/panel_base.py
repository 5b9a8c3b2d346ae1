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
"""

from __future__ import annotations

import weakref
from typing import Any, Sequence

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

from .resources import icon_path

__all__ = ["PreviewPanel", "run_transaction", "links_code", "open_panels", "ERROR_STYLE"]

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
        self.preview = CurvePreview(markers=markers)
        _OPEN.add(self)

    # -------------------------------------------------------------- helpers
    def finish_layout(self) -> None:
        self.layout.addWidget(self.error_label)
        self.layout.addStretch(1)

    def abandon(self) -> None:
        """Undo what the constructor did (the preview) when it fails half-way."""
        self.closed = True
        _OPEN.discard(self)
        self.preview.remove()

    def refresh(self) -> None:
        """Recompute the preview; show the error instead when the input is refused."""
        from core.bspline import CurveError

        try:
            self.compute()
        except CurveError as err:
            self.valid = False
            self.error_label.setText(str(err))
            self.preview.clear()
            return
        self.valid = True
        if self.error_label.text():
            self.error_label.setText("")

    def compute(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def commands(self) -> list[str]:  # pragma: no cover - overridden
        raise NotImplementedError

    # ------------------------------------------------------- task dialog API
    def getStandardButtons(self) -> int:
        return int(QtGui.QDialogButtonBox.Ok | QtGui.QDialogButtonBox.Cancel)

    def accept(self) -> bool:
        if not self.valid:
            App.Console.PrintError(f"sketchwb {self.TITLE}: {self.error_label.text()}\n")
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
        self.closed = True
        _OPEN.discard(self)
        self.preview.remove()
        if self.edit_object is not None and Gui.ActiveDocument is not None:
            Gui.ActiveDocument.resetEdit()  # the view provider's unsetEdit closes the dialog
        else:
            Gui.Control.closeDialog()

    def needsFullSpace(self) -> bool:
        return False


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
