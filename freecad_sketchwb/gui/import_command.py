"""What the Import strokes command does: a stroke or point file into the active document.

The file dialog takes ``.csv``, ``.txt``, ``.json``, ``.jsonl`` and ``.scap``
files (:mod:`freecad_sketchwb.features.import_points`); the file becomes one
object a stroke (a polyline, or its samples as vertices), grouped when there
are several, in one undo transaction, which Fit and Segment then take as their
selection.  A file that cannot be read is named in one line of the report view
with the reason (and the line, where the reader knows it), and nothing is added.
"""

from __future__ import annotations

import os

import FreeCAD as App
import FreeCADGui as Gui

__all__ = ["import_into", "choose_and_import", "TRANSACTION"]

TRANSACTION = "Import strokes"


def import_into(path: str, doc=None, as_points: bool = False) -> list:
    """Import ``path`` into ``doc`` (default: the active one, or a new one) in one
    undo transaction; the objects made, or ``[]`` after a one-line message in the
    report view when the file cannot be imported (the document unchanged)."""
    from sketchwb_core.bspline import CurveError

    from freecad_sketchwb.features.import_points import import_file

    doc = doc or App.ActiveDocument or App.newDocument()
    doc.openTransaction(TRANSACTION)
    try:
        objs = import_file(path, doc, as_points=as_points)
    except CurveError as err:
        doc.abortTransaction()
        App.Console.PrintError(f"sketchwb Import strokes: {err}\n")
        return []
    except BaseException:
        doc.abortTransaction()
        raise
    doc.commitTransaction()
    doc.recompute()
    skip = getattr(Gui, "doCommandSkip", None)
    if skip is not None:  # the macro records the call without running it again
        skip("import freecad_sketchwb.features.import_points as sketchwb_import")
        skip(f"sketchwb_import.import_file({str(path)!r}, App.getDocument({doc.Name!r}), as_points={bool(as_points)!r})")
    App.Console.PrintMessage(f"sketchwb Import strokes: {len(objs)} object{'s' if len(objs) != 1 else ''} "
                             f"from {os.path.basename(str(path))}\n")
    return objs


def choose_and_import() -> list:
    """The file dialog, then :func:`import_into` the active document (a new one
    without); the objects made (``[]`` when the dialog was cancelled)."""
    from PySide import QtGui

    from freecad_sketchwb.features.import_points import FILE_FILTER

    start = App.ParamGet("User parameter:BaseApp/Preferences/General").GetString("FileOpenSavePath", "")
    path, _ = QtGui.QFileDialog.getOpenFileName(Gui.getMainWindow(), "Import strokes", start, FILE_FILTER)
    return import_into(str(path)) if path else []
