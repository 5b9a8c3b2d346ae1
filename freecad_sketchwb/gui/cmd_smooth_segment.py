"""The Smooth segment command: one segment smoothed, its joins kept C0 or C1."""

from __future__ import annotations

import FreeCADGui as Gui

from .commands import SelectionCommand

__all__ = ["SmoothSegmentCommand", "COMMANDS"]


class SmoothSegmentCommand(SelectionCommand):
    NAME = "Sketchwb_SmoothSegment"
    ICON = "smooth_segment"
    MENU = "Smooth segment"
    TOOLTIP = ("Smooth one segment (an edge of a Segment result or of a wire) at a real level while its joins "
               "with the neighbouring edges stay C0 or C1; live preview")
    SELECT = ("select one edge of a Segment result (or of a wire / a shape whose edges meet end to end): "
              "the segment to smooth")

    def run(self, links) -> None:
        if not self.dialog_free(self.MENU):
            return
        from .smooth_segment_panel import SmoothSegmentTaskPanel

        Gui.Control.showDialog(SmoothSegmentTaskPanel(links))


COMMANDS = {SmoothSegmentCommand.NAME: SmoothSegmentCommand()}
