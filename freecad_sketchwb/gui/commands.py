"""The workbench's GUI commands, one small class each, listed in :data:`COMMANDS`.

A command class declares what FreeCAD shows (``NAME``, ``ICON``, ``MENU``,
``TOOLTIP``), what it takes from the selection (``SELECT``, also what the
report view says when the selection does not fit) and the task panel it opens
(:meth:`PanelCommand.panel`).  Every command but Sketch stroke acts on the
current selection (``Gui.Selection.getSelectionEx``: edges of Part shapes,
sketch edges, Draft BSplines, whole wires, vertices for Fit) and is inactive
without a document or a selection; a selection it cannot take is explained in
the report view.  Commands that change the document open a task panel whose OK
commits one ``make_x(...)`` call through ``Gui.doCommand`` in one undo
transaction; Info only prints.

:data:`COMMANDS` is the toolbar and menu, in order; :func:`register_commands`
adds every one to FreeCAD (``InitGui.py`` calls it when the workbench is first
activated).  Module import is light (FreeCAD, FreeCADGui): a panel module, and
with it numpy, scipy and the core, is imported when its command runs, and an
error importing it is raised there, in the report view.
"""

from __future__ import annotations

from typing import Any

import FreeCAD as App
import FreeCADGui as Gui

from .resources import icon_path

__all__ = [
    "SketchwbCommand",
    "SelectionCommand",
    "PanelCommand",
    "FitCommand",
    "SmoothCommand",
    "SegmentCommand",
    "SmoothSegmentCommand",
    "RemoveKnotsCommand",
    "ReplaceEdgeCommand",
    "InfoCommand",
    "SketchStrokeCommand",
    "CurvatureCombCommand",
    "COMMANDS",
    "COMMAND_NAMES",
    "register_commands",
    "selection_links",
]

#: What the curve commands take (Smooth, Remove knots).
SELECT_CURVE = "select edges that meet end to end (Part shape edges, sketch B-splines, Draft BSplines) or a wire"


def selection_links() -> list[tuple[Any, tuple[str, ...]]]:
    """The selection as a link list ``[(object, (sub-element names...)), ...]``."""
    return [(s.Object, tuple(s.SubElementNames)) for s in Gui.Selection.getSelectionEx()]


def dialog_free(menu: str) -> bool:
    """True when no task panel is open; else say so in the report view."""
    if Gui.Control.activeDialog():
        App.Console.PrintWarning(f"sketchwb {menu}: close the open task panel first\n")
        return False
    return True


class SketchwbCommand:
    """A workbench command: FreeCAD's resources from the class attributes."""

    #: The name FreeCAD knows the command by (toolbars, macros, ``Gui.runCommand``).
    NAME = ""
    #: ``icons/<ICON>.svg``.
    ICON = "workbench"
    MENU = ""
    TOOLTIP = ""

    def GetResources(self) -> dict:
        return {"Pixmap": icon_path(self.ICON), "MenuText": self.MENU, "ToolTip": self.TOOLTIP}

    def IsActive(self) -> bool:
        return App.ActiveDocument is not None


class SelectionCommand(SketchwbCommand):
    """A command on the selection: active with a document and a selection;
    :meth:`run` raises :class:`~sketchwb_core.bspline.CurveError` for a
    selection it cannot take, which the report view shows with :attr:`SELECT`."""

    #: The selection the command takes, as the report view states it.
    SELECT = ""

    def IsActive(self) -> bool:
        return App.ActiveDocument is not None and bool(Gui.Selection.getSelection())

    def Activated(self) -> None:
        from sketchwb_core.bspline import CurveError

        links = selection_links()
        if not links:
            App.Console.PrintWarning(f"sketchwb {self.MENU}: nothing selected; {self.SELECT}\n")
            return
        try:
            self.run(links)
        except CurveError as err:
            App.Console.PrintError(f"sketchwb {self.MENU}: {err}\n")

    def run(self, links) -> None:  # pragma: no cover - overridden
        raise NotImplementedError


class PanelCommand(SelectionCommand):
    """A selection command that opens the task panel :meth:`panel` builds."""

    #: Clear the selection once the panel is built (a panel that draws over the selected edges).
    CLEAR_SELECTION = False

    def panel(self, links):  # pragma: no cover - overridden
        """The task panel for ``links`` (its module imported here, when the command runs)."""
        raise NotImplementedError

    def run(self, links) -> None:
        if not dialog_free(self.MENU):
            return
        panel = self.panel(links)
        if self.CLEAR_SELECTION:
            Gui.Selection.clearSelection()
        Gui.Control.showDialog(panel)


class FitCommand(PanelCommand):
    NAME = "Sketchwb_Fit"
    ICON = "fit"
    MENU = "Fit"
    TOOLTIP = ("Fit one B-spline to the selected points (vertices in drawing order), "
               "a polyline or a wire; optional tremor filter")
    SELECT = "select vertices (in drawing order), a polyline or a wire"

    def panel(self, links):
        from .fit_panel import FitTaskPanel

        return FitTaskPanel(links)


class SmoothCommand(PanelCommand):
    NAME = "Sketchwb_Smooth"
    ICON = "smooth"
    MENU = "Smooth"
    TOOLTIP = ("Smooth the selected curve to a tolerance (the fewest poles within it) or at a real multiresolution "
               "level; ends none, C0, C1, C2, G1 or G2, or matched to the edge meeting them; a closed curve with a "
               "smooth seam becomes periodic; live preview")
    SELECT = SELECT_CURVE

    def panel(self, links):
        from .smooth_panel import SmoothTaskPanel

        return SmoothTaskPanel(links)


class SegmentCommand(PanelCommand):
    NAME = "Sketchwb_Segment"
    ICON = "segment"
    MENU = "Segment"
    TOOLTIP = ("Cut the selected plane curve at its feature points (corners): proposed points drawn as markers, "
               "accept or remove each, threshold changed live; the result has one edge per segment")
    SELECT = ("select one plane curve: edges that meet end to end (Part edges, sketch B-splines, Draft BSplines) "
              "or a wire")

    def panel(self, links):
        from .segment_panel import SegmentTaskPanel

        return SegmentTaskPanel(links)


class SmoothSegmentCommand(PanelCommand):
    NAME = "Sketchwb_SmoothSegment"
    ICON = "smooth_segment"
    MENU = "Smooth segment"
    TOOLTIP = ("Smooth one segment (an edge of a Segment result or of a wire) at a real level while its joins "
               "with the neighbouring edges stay C0 or C1; live preview")
    SELECT = ("select one edge of a Segment result (or of a wire / a shape whose edges meet end to end): "
              "the segment to smooth")

    def panel(self, links):
        from .smooth_segment_panel import SmoothSegmentTaskPanel

        return SmoothSegmentTaskPanel(links)


class RemoveKnotsCommand(PanelCommand):
    NAME = "Sketchwb_RemoveKnots"
    ICON = "remove_knots"
    MENU = "Remove knots"
    TOOLTIP = ("Remove knots from the selected curve, a number of them or as many as a tolerance allows "
               "(standard, optimal, least squares or automatic); live readout of poles and deviation")
    SELECT = SELECT_CURVE

    def panel(self, links):
        from .remove_knots_panel import RemoveKnotsTaskPanel

        return RemoveKnotsTaskPanel(links)


class InfoCommand(SelectionCommand):
    """Prints the report; no panel.  The call is recorded in the macro."""

    NAME = "Sketchwb_Info"
    ICON = "info"
    MENU = "Info"
    TOOLTIP = ("Print poles, knots, degree, the fairness numbers (curvature extrema, inflections, curvature / radius "
               "range, knot jumps, G0/G1/G2 gaps at joins) and the deviation from the source of the selected curves")
    SELECT = "select edges or sketchwb results"

    def run(self, links) -> None:
        from freecad_sketchwb.features.info import describe

        from .panel_base import links_code

        text = describe(links)  # raises CurveError before anything is printed
        doc = links[0][0].Document
        line = f"sketchwb_info.print_info({links_code(doc, links)})"
        skip = getattr(Gui, "doCommandSkip", None)
        if skip is not None:  # record the call in the macro without running it twice
            skip("import freecad_sketchwb.features.info as sketchwb_info")
            skip(line)
        App.Console.PrintMessage(text)


class SketchStrokeCommand(SketchwbCommand):
    """Freehand strokes into a Sketcher sketch (thesis ch. 5).

    Active with a document open in a 3D view.  The drawing plane comes from
    the selection (a sketch: strokes go into it; a planar face) or, with
    nothing selected, from Draft's working plane, else the XY plane or the
    view's plane (:func:`.stroke_recorder.choose_plane`); any other selection
    is explained in the report view.  The panel (:mod:`.sketch_panel`)
    records and edits the strokes; OK commits them in one undo transaction,
    Cancel leaves the document untouched.
    """

    NAME = "Sketchwb_SketchStroke"
    ICON = "sketch_stroke"
    MENU = "Sketch stroke"
    TOOLTIP = ("Draw freehand strokes in the 3D view on the working plane or a selected sketch / planar face; "
               "each is fitted, filtered and segmented, with level sliders per segment, C0/C1 joins and undo; "
               "OK puts them into a sketch as B-splines with coincident/tangent constraints")

    def IsActive(self) -> bool:
        gd = Gui.ActiveDocument
        return (App.ActiveDocument is not None and gd is not None
                and hasattr(gd.ActiveView, "addEventCallbackPivy"))

    def Activated(self) -> None:
        from sketchwb_core.bspline import CurveError

        from .sketch_panel import SketchStrokePanel
        from .stroke_recorder import choose_plane

        if not dialog_free(self.MENU):
            return
        view = Gui.ActiveDocument.ActiveView
        try:
            plane = choose_plane(Gui.Selection.getSelectionEx(), view)
        except CurveError as err:
            App.Console.PrintError(f"sketchwb {self.MENU}: {err}\n")
            return
        Gui.Selection.clearSelection()
        doc = plane.sketch.Document if plane.sketch is not None else App.ActiveDocument
        Gui.Control.showDialog(SketchStrokePanel(doc, plane, view))


class CurvatureCombCommand(PanelCommand):
    NAME = "Sketchwb_CurvatureComb"
    ICON = "curvature_comb"
    MENU = "Curvature comb"
    TOOLTIP = ("Curvature comb of the selected edges (scale and density adjustable, curvature numbers and plot); "
               "OK keeps it as a document object that follows the edges")
    SELECT = "select edges, a sketch or a wire"
    CLEAR_SELECTION = True

    def panel(self, links):
        from .comb_panel import CombPanel

        return CombPanel(links)


class ImportStrokesCommand(SketchwbCommand):
    """A stroke or point file into the document, one object a stroke (:mod:`.import_command`)."""

    NAME = "Sketchwb_ImportStrokes"
    ICON = "import_strokes"
    MENU = "Import strokes"
    TOOLTIP = ("Import pen strokes or points (CSV, JSON, JSON lines, StrokeStrip .scap) as polylines, "
               "one object a stroke, for Fit and Segment")

    def IsActive(self) -> bool:
        return True

    def Activated(self) -> None:
        from .import_command import choose_and_import

        choose_and_import()


class ReplaceEdgeCommand(SelectionCommand):
    """A Smooth / Remove knots result put back into its solid as a new feature
    (:mod:`.replace_edge_command`): no panel, one undo transaction."""

    NAME = "Sketchwb_ReplaceEdge"
    ICON = "replace_edge"
    MENU = "Replace edge"
    TOOLTIP = ("Put the selected Smooth / Remove knots result back into its solid as a new Part feature: "
               "its source edge on the new curve, the faces on their surfaces, checked valid; the source is kept")
    SELECT = "select a Smooth or Remove knots result made from one edge of a solid"

    def run(self, links) -> None:
        from .replace_edge_command import replace_selected

        replace_selected(links, self.MENU, self.SELECT)


#: The workbench's commands in toolbar and menu order.
COMMANDS = (
    FitCommand,
    SmoothCommand,
    SegmentCommand,
    SmoothSegmentCommand,
    RemoveKnotsCommand,
    ReplaceEdgeCommand,
    InfoCommand,
    SketchStrokeCommand,
    CurvatureCombCommand,
    ImportStrokesCommand,
)
#: Their FreeCAD names, in the same order.
COMMAND_NAMES = tuple(cmd.NAME for cmd in COMMANDS)


def register_commands() -> list[str]:
    """Add every command of :data:`COMMANDS` to FreeCAD; return their names in toolbar order."""
    for cmd in COMMANDS:
        Gui.addCommand(cmd.NAME, cmd())
    return list(COMMAND_NAMES)
