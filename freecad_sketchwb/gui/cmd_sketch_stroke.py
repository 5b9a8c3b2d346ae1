"""The Sketch stroke command (thesis ch. 5): freehand strokes into a Sketcher sketch.

Active with a document open in a 3D view.  The drawing plane comes from the
selection (a sketch: strokes go into it; a planar face) or, with nothing
selected, from Draft's working plane, else the XY plane or the view's plane
(:func:`.stroke_recorder.choose_plane`).  Any other selection is explained in
the report view.  The task panel (:mod:`.sketch_panel`) records and edits the
strokes; OK commits them in one undo transaction, Cancel leaves the document
untouched.
"""

from __future__ import annotations

import FreeCAD as App
import FreeCADGui as Gui

from .resources import icon_path

__all__ = ["SketchStrokeCommand", "COMMANDS"]


class SketchStrokeCommand:
    NAME = "Sketchwb_SketchStroke"
    MENU = "Sketch stroke"
    TOOLTIP = ("Draw freehand strokes in the 3D view on the working plane or a selected sketch / planar face; "
               "each is fitted, filtered and segmented, with level sliders per segment, C0/C1 joins and undo; "
               "OK puts them into a sketch as B-splines with coincident/tangent constraints")

    def GetResources(self) -> dict:
        return {"Pixmap": icon_path("sketch_stroke"), "MenuText": self.MENU, "ToolTip": self.TOOLTIP}

    def IsActive(self) -> bool:
        gd = Gui.ActiveDocument
        return (App.ActiveDocument is not None and gd is not None
                and hasattr(gd.ActiveView, "addEventCallbackPivy"))

    def Activated(self) -> None:
        from core.bspline import CurveError

        from .stroke_recorder import choose_plane

        if Gui.Control.activeDialog():
            App.Console.PrintWarning(f"sketchwb {self.MENU}: close the open task panel first\n")
            return
        view = Gui.ActiveDocument.ActiveView
        try:
            plane = choose_plane(Gui.Selection.getSelectionEx(), view)
        except CurveError as err:
            App.Console.PrintError(f"sketchwb {self.MENU}: {err}\n")
            return
        from .sketch_panel import SketchStrokePanel

        Gui.Selection.clearSelection()
        doc = plane.sketch.Document if plane.sketch is not None else App.ActiveDocument
        Gui.Control.showDialog(SketchStrokePanel(doc, plane, view))


COMMANDS = {SketchStrokeCommand.NAME: SketchStrokeCommand()}
