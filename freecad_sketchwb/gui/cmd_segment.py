"""The Segment command: feature points of the selected curve, one edge per segment."""

from __future__ import annotations

import FreeCADGui as Gui

from .commands import SelectionCommand

__all__ = ["SegmentCommand", "COMMANDS"]


class SegmentCommand(SelectionCommand):
    NAME = "Sketchwb_Segment"
    ICON = "segment"
    MENU = "Segment"
    TOOLTIP = ("Cut the selected plane curve at its feature points (corners): proposed points drawn as markers, "
               "accept or remove each, threshold changed live; the result has one edge per segment")
    SELECT = "select one plane curve: edges that meet end to end (Part edges, sketch B-splines, Draft BSplines) or a wire"

    def run(self, links) -> None:
        if not self.dialog_free(self.MENU):
            return
        from .segment_panel import SegmentTaskPanel

        Gui.Control.showDialog(SegmentTaskPanel(links))


COMMANDS = {SegmentCommand.NAME: SegmentCommand()}
