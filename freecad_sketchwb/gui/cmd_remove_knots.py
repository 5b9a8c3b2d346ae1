"""The Remove knots command: fewer poles, by count or within a tolerance."""

from __future__ import annotations

import FreeCADGui as Gui

from .commands import SelectionCommand

__all__ = ["RemoveKnotsCommand", "COMMANDS"]


class RemoveKnotsCommand(SelectionCommand):
    NAME = "Sketchwb_RemoveKnots"
    ICON = "remove_knots"
    MENU = "Remove knots"
    TOOLTIP = ("Remove knots from the selected curve, a number of them or as many as a tolerance allows "
               "(standard, optimal, least squares or automatic); live readout of poles and deviation")
    SELECT = "select edges that meet end to end (Part shape edges, sketch B-splines, Draft BSplines) or a wire"

    def run(self, links) -> None:
        if not self.dialog_free(self.MENU):
            return
        from .remove_knots_panel import RemoveKnotsTaskPanel

        Gui.Control.showDialog(RemoveKnotsTaskPanel(links))


COMMANDS = {RemoveKnotsCommand.NAME: RemoveKnotsCommand()}
