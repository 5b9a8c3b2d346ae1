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

__all__ = ["CurvePreview", "SceneOverlay", "add_layer", "set_coordinates", "set_lines", "set_polylines", "PREVIEW_COLOR"]

#: Orange, to stand apart from FreeCAD's black edges and green selection.
PREVIEW_COLOR = (1.0, 0.45, 0.0)


class SceneOverlay:
    """An unpickable ``SoSeparator`` named ``name`` for a 3D view's scene graph,
    never part of the document.  Subclasses add their nodes under
    :attr:`root`, then call :meth:`attach`; :meth:`remove` takes it out."""

    def __init__(self, view=None, name: str = "SketchwbPreview"):
        from pivy import coin

        import FreeCADGui as Gui

        self.view = view or Gui.ActiveDocument.ActiveView
        self.root = coin.SoSeparator()
        self.root.setName(name)
        pick = coin.SoPickStyle()
        pick.style = coin.SoPickStyle.UNPICKABLE
        self.root.addChild(pick)
        self.scene = None

    def attach(self) -> None:
        self.scene = self.view.getSceneGraph()
        self.scene.addChild(self.root)

    @property
    def attached(self) -> bool:
        return self.scene is not None

    def remove(self) -> None:
        """Take the overlay out of the scene (safe to call twice)."""
        if self.scene is not None:
            idx = self.scene.findChild(self.root)
            if idx >= 0:
                self.scene.removeChild(idx)
            self.scene = None


def add_layer(root, color, width: float | None = None, point_size: float | None = None, lines: bool = True):
    """``(coords, shape)``: a separator under ``root`` with a colour, a draw style
    (when ``width`` or ``point_size`` is given), coordinates and an empty line set
    (``lines``) or point set."""
    from pivy import coin

    sep = coin.SoSeparator()
    col = coin.SoBaseColor()
    col.rgb.setValue(*color)
    sep.addChild(col)
    if width is not None or point_size is not None:
        style = coin.SoDrawStyle()
        if width is not None:
            style.lineWidth = float(width)
        if point_size is not None:
            style.pointSize = float(point_size)
        sep.addChild(style)
    coords = coin.SoCoordinate3()
    if lines:
        shape = coin.SoLineSet()
        shape.numVertices.setValue(0)
    else:
        shape = coin.SoPointSet()
    sep.addChild(coords)
    sep.addChild(shape)
    root.addChild(sep)
    return coords, shape


class CurvePreview(SceneOverlay):
    """A temporary polyline (and optional markers) in a 3D view."""

    def __init__(self, view=None, color=PREVIEW_COLOR, width: float = 3.0, markers: bool = False):
        from pivy import coin

        super().__init__(view)
        col = coin.SoBaseColor()
        col.rgb.setValue(*color)
        style = coin.SoDrawStyle()
        style.lineWidth = float(width)
        style.pointSize = 5.0
        self.coords = coin.SoCoordinate3()
        self.lines = coin.SoLineSet()
        self.lines.numVertices.setValue(0)
        for node in (col, style, self.coords, self.lines):
            self.root.addChild(node)
        self.marker_coords = None
        if markers:
            self.marker_coords, self.marker_set = add_layer(self.root, (0.1, 0.1, 0.1), lines=False)
        self.attach()

    @property
    def n_points(self) -> int:
        return int(self.coords.point.getNum())

    def set_points(self, P) -> None:
        """Show the polyline through ``P`` (``(n, 3)`` array)."""
        set_coordinates(self.coords, P)
        self.lines.numVertices.setValue(int(P.shape[0]))

    def set_markers(self, P) -> None:
        if self.marker_coords is None:
            return
        set_coordinates(self.marker_coords, P)

    def clear(self) -> None:
        self.lines.numVertices.setValue(0)
        self.coords.point.setNum(0)


def set_polylines(coords, lines, polylines) -> None:
    """Show ``polylines`` (``(n_i, 3)`` arrays; empty ones skipped) in one
    coordinate node and line set; none: nothing shown."""
    import numpy as np

    polylines = [p for p in polylines if len(p)]
    if not polylines:
        coords.point.setNum(0)
        lines.numVertices.setValue(0)
        return
    set_lines(coords, lines, np.vstack(polylines), [len(p) for p in polylines])


def set_lines(coords, lines, P, counts) -> None:
    """Coordinates ``P`` (``(n, 3)``) and the vertex count of each line (summing to ``n``)."""
    set_coordinates(coords, P)
    lines.numVertices.setNum(len(counts))
    lines.numVertices.setValues(0, len(counts), [int(c) for c in counts])


def set_coordinates(coords, P) -> None:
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
