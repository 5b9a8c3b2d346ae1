"""The live preview: a polyline in the 3D view that is not part of the document.

A Coin sub-graph (``SoSeparator`` with an unpickable style, colour, line width,
coordinates and a line set) is added under the active view's scene graph and
removed again when the task panel closes, so previews never touch the
document, its undo stack or the selection.

Speed: pivy takes the coordinates as a list of lists, one small list per
point.  Those allocations would trigger the cyclic garbage collector, whose
full passes over FreeCAD's large heap took 20-110 ms every ten or so slider
steps (measured under Xvfb); the lists are freed by reference counting right
after the update, so the collector is paused while they exist.  Optional point markers show the
points a fit goes through.
"""

from __future__ import annotations

import gc

__all__ = ["CurvePreview", "PREVIEW_COLOR"]

#: Orange, to stand apart from FreeCAD's black edges and green selection.
PREVIEW_COLOR = (1.0, 0.45, 0.0)


class CurvePreview:
    """A temporary polyline (and optional markers) in a 3D view."""

    def __init__(self, view=None, color=PREVIEW_COLOR, width: float = 3.0, markers: bool = False):
        from pivy import coin

        import FreeCADGui as Gui

        self.view = view or Gui.ActiveDocument.ActiveView
        self.root = coin.SoSeparator()
        self.root.setName("SketchwbPreview")
        pick = coin.SoPickStyle()
        pick.style = coin.SoPickStyle.UNPICKABLE
        col = coin.SoBaseColor()
        col.rgb.setValue(*color)
        style = coin.SoDrawStyle()
        style.lineWidth = float(width)
        style.pointSize = 5.0
        self.coords = coin.SoCoordinate3()
        self.lines = coin.SoLineSet()
        self.lines.numVertices.setValue(0)
        for node in (pick, col, style, self.coords, self.lines):
            self.root.addChild(node)
        self.marker_coords = None
        if markers:
            msep = coin.SoSeparator()
            mcol = coin.SoBaseColor()
            mcol.rgb.setValue(0.1, 0.1, 0.1)
            self.marker_coords = coin.SoCoordinate3()
            self.marker_set = coin.SoPointSet()
            for node in (mcol, self.marker_coords, self.marker_set):
                msep.addChild(node)
            self.root.addChild(msep)
        self.scene = self.view.getSceneGraph()
        self.scene.addChild(self.root)

    @property
    def attached(self) -> bool:
        return self.scene is not None

    @property
    def n_points(self) -> int:
        return int(self.coords.point.getNum())

    def set_points(self, P) -> None:
        """Show the polyline through ``P`` (``(n, 3)`` array)."""
        _set_coordinates(self.coords, P)
        self.lines.numVertices.setValue(int(P.shape[0]))

    def set_markers(self, P) -> None:
        if self.marker_coords is None:
            return
        _set_coordinates(self.marker_coords, P)

    def clear(self) -> None:
        self.lines.numVertices.setValue(0)
        self.coords.point.setNum(0)

    def remove(self) -> None:
        """Take the preview out of the scene (safe to call twice)."""
        if self.scene is not None:
            idx = self.scene.findChild(self.root)
            if idx >= 0:
                self.scene.removeChild(idx)
            self.scene = None


def _set_coordinates(coords, P) -> None:
    """``coords.point = P`` with the garbage collector paused (see the module doc)."""
    n = int(P.shape[0])
    enabled = gc.isenabled()
    gc.disable()
    try:
        pts = P.tolist()
        coords.point.setNum(n)
        coords.point.setValues(0, n, pts)
        del pts
    finally:
        if enabled:
            gc.enable()
