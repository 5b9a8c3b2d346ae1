"""The workbench's GUI commands and their registration.

Every command acts on the current selection (``Gui.Selection.getSelectionEx``:
edges of Part shapes, sketch edges, Draft BSplines, whole wires, vertices for
Fit).  It is inactive without a document or a selection; a selection it cannot
take is explained in the report view (what to select instead).  Commands that
change the document open a task panel whose OK commits one ``make_x(...)``
call through ``Gui.doCommand`` in one undo transaction; Info only prints.

Later commands (Segment, Smooth segment, Remove knots) slot in as modules
listed in :data:`COMMAND_MODULES`, each defining ``COMMANDS`` (a dict name ->
command object, usually :class:`SelectionCommand` subclasses); a module not
there yet is left out.  :data:`TOOLBAR_ORDER` fixes their place.

Module import is light: numpy, scipy and the core are imported in ``Activated``.
"""

from __future__ import annotations

import importlib
from typing import Any

import FreeCAD as App
import FreeCADGui as Gui

from .resources import icon_path

__all__ = [
    "SelectionCommand",
    "FitCommand",
    "SmoothCommand",
    "InfoCommand",
    "COMMANDS",
    "COMMAND_MODULES",
    "TOOLBAR_ORDER",
    "register_commands",
    "selection_links",
]

#: Modules adding commands later; each defines ``COMMANDS: dict[str, command]``.
COMMAND_MODULES = (
    "freecad_sketchwb.gui.cmd_segment",
    "freecad_sketchwb.gui.cmd_smooth_segment",
    "freecad_sketchwb.gui.cmd_remove_knots",
    "freecad_sketchwb.gui.cmd_sketch_stroke",
    "freecad_sketchwb.gui.cmd_curvature_comb",
)
#: Toolbar and menu order; commands not listed go last.
TOOLBAR_ORDER = (
    "Sketchwb_Fit",
    "Sketchwb_Smooth",
    "Sketchwb_Segment",
    "Sketchwb_SmoothSegment",
    "Sketchwb_RemoveKnots",
    "Sketchwb_Info",
    "Sketchwb_SketchStroke",
    "Sketchwb_CurvatureComb",
)


def selection_links() -> list[tuple[Any, tuple[str, ...]]]:
    """The selection as a link list ``[(object, (sub-element names...)), ...]``."""
    return [(s.Object, tuple(s.SubElementNames)) for s in Gui.Selection.getSelectionEx()]


class SelectionCommand:
    """A command on the selection.  Subclasses set the class attributes and
    define :meth:`run` (raise CurveError for a selection they cannot take)."""

    NAME = ""
    ICON = "workbench"
    MENU = ""
    TOOLTIP = ""
    #: Also what the report view says when the selection does not fit.
    SELECT = ""

    def GetResources(self) -> dict:
        return {"Pixmap": icon_path(self.ICON), "MenuText": self.MENU, "ToolTip": self.TOOLTIP}

    def IsActive(self) -> bool:
        return App.ActiveDocument is not None and bool(Gui.Selection.getSelection())

    def Activated(self) -> None:
        from core.bspline import CurveError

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

    @staticmethod
    def dialog_free(menu: str) -> bool:
        if Gui.Control.activeDialog():
            App.Console.PrintWarning(f"sketchwb {menu}: close the open task panel first\n")
            return False
        return True


class FitCommand(SelectionCommand):
    NAME = "Sketchwb_Fit"
    ICON = "fit"
    MENU = "Fit"
    TOOLTIP = ("Fit one B-spline to the selected points (vertices in drawing order), "
               "a polyline or a wire; optional tremor filter")
    SELECT = "select vertices (in drawing order), a polyline or a wire"

    def run(self, links) -> None:
        if not self.dialog_free(self.MENU):
            return
        from .fit_panel import FitTaskPanel

        Gui.Control.showDialog(FitTaskPanel(links))


class SmoothCommand(SelectionCommand):
    NAME = "Sketchwb_Smooth"
    ICON = "smooth"
    MENU = "Smooth"
    TOOLTIP = ("Smooth the selected curve at a real multiresolution level, keeping nothing, "
               "the end points (C0) or also the end tangents (C1); live preview")
    SELECT = "select edges that meet end to end (Part shape edges, sketch B-splines, Draft BSplines) or a wire"

    def run(self, links) -> None:
        if not self.dialog_free(self.MENU):
            return
        from .smooth_panel import SmoothTaskPanel

        Gui.Control.showDialog(SmoothTaskPanel(links))


class InfoCommand(SelectionCommand):
    NAME = "Sketchwb_Info"
    ICON = "info"
    MENU = "Info"
    TOOLTIP = "Print poles, knots, degree and the deviation from the source of the selected curves"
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


COMMANDS = {c.NAME: c for c in (FitCommand(), SmoothCommand(), InfoCommand())}


def _load_optional(name: str) -> dict:
    try:
        mod = importlib.import_module(name)
    except ModuleNotFoundError as err:
        if err.name == name:
            return {}
        raise
    return dict(getattr(mod, "COMMANDS", {}))


def all_commands() -> dict:
    cmds = dict(COMMANDS)
    for name in COMMAND_MODULES:
        cmds.update(_load_optional(name))
    return cmds


def register_commands() -> list[str]:
    """Add every command to FreeCAD; return their names in toolbar order."""
    cmds = all_commands()
    for name, cmd in cmds.items():
        Gui.addCommand(name, cmd)
    ordered = [n for n in TOOLBAR_ORDER if n in cmds]
    return ordered + [n for n in cmds if n not in ordered]
