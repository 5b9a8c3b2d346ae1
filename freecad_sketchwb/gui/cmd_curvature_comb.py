"""The Curvature comb command: comb overlay and curvature plot for selected edges.

The comb is shown, not stored: the panel changes nothing in the document.
Scale (a factor on the automatic scale, logarithmic slider) and density
(teeth per edge) update the overlay live; the plot shows curvature against
arc length of the selected edges in selection order.
"""

from __future__ import annotations

import math
import time

import FreeCAD as App
import FreeCADGui as Gui
from PySide import QtCore, QtGui

from .commands import SelectionCommand
from .panel_base import PreviewPanel, spin_row

__all__ = ["CurvatureCombCommand", "CombPanel", "selected_edges", "COMMANDS"]

#: Scale slider: factor 10**(value / SCALE_STEPS) on the automatic scale, value in -2..+2 decades.
SCALE_STEPS = 50


def selected_edges(links) -> list:
    """Edges of the selection (sub-elements, or every edge of whole objects)."""
    from core.bspline import CurveError

    edges = []
    for obj, subs in links:
        shape = getattr(obj, "Shape", None)
        if shape is None or shape.isNull():
            raise CurveError(f"{obj.Label} has no shape; select edges")
        if subs:
            for sub in subs:
                if not sub.startswith("Edge"):
                    raise CurveError(f"{obj.Label}.{sub} is not an edge; select edges, a sketch or a wire")
                edges.append(shape.getElement(sub))
        else:
            if shape.Faces and not obj.isDerivedFrom("Sketcher::SketchObject"):
                raise CurveError(f"{obj.Label} is a solid or face; select its edges instead")
            edges.extend(shape.Edges)
    if not edges:
        raise CurveError("no edges in the selection")
    return edges


class CombPanel(PreviewPanel):
    TITLE = "Curvature comb"
    ICON = "curvature_comb"
    TRANSACTION = "Curvature comb"

    def __init__(self, links):
        from core.curvature import auto_scale

        from .curvature_comb import edge_curves

        self.links = links
        edges = selected_edges(links)
        self.curves = edge_curves(edges)  # raises CurveError before anything is shown
        self.auto = auto_scale(self.curves)
        super().__init__(links[0][0].Document)
        try:
            self._build()
        except BaseException:
            self.abandon()
            raise

    def _build(self) -> None:
        from .curvature_comb import CombOverlay

        self.overlay = CombOverlay()
        self.last_update_ms = float("nan")
        self.layout.addWidget(QtGui.QLabel(f"{len(self.curves)} edges; automatic scale {self.auto:.4g} mm\u00b2"))
        self.scale = QtGui.QSlider(QtCore.Qt.Horizontal)
        self.scale.setObjectName("sketchwbCombScale")
        self.scale.setRange(-2 * SCALE_STEPS, 2 * SCALE_STEPS)
        self.scale.setValue(0)
        self.scale.setToolTip("Tooth length per curvature: x0.01 .. x100 of the automatic scale")
        self.scale_label = QtGui.QLabel("")
        self.layout.addWidget(self.scale_label)
        self.layout.addWidget(self.scale)
        self.density = QtGui.QSpinBox()
        self.density.setObjectName("sketchwbCombDensity")
        self.density.setRange(2, 2000)
        self.density.setValue(100)
        self.layout.addLayout(spin_row("Teeth per edge:", self.density))
        self.plot = QtGui.QLabel("")
        self.plot.setObjectName("sketchwbCurvaturePlot")
        self.plot.setMinimumHeight(200)
        self.layout.addWidget(self.plot)
        self.finish_layout()
        self.scale.valueChanged.connect(lambda _v: self.refresh())
        self.density.valueChanged.connect(lambda _v: self.refresh())
        self.refresh()
        self._plot()

    @property
    def factor(self) -> float:
        return 10.0 ** (self.scale.value() / SCALE_STEPS)

    def compute(self) -> None:
        from core.curvature import comb

        t0 = time.perf_counter()
        s = self.auto * self.factor
        self.combs = [comb(c, int(self.density.value()), s) for c in self.curves]
        self.overlay.set_combs(self.combs)
        self.scale_label.setText(f"Scale: x{self.factor:.3g} ({s:.4g} mm per 1/mm)")
        self.last_update_ms = (time.perf_counter() - t0) * 1e3

    def _plot(self) -> None:
        from .curvature_plot import plot_png

        try:
            png = plot_png(self.curves, "curvature along the selection")
        except ImportError as err:  # matplotlib missing: the comb still works
            self.plot.setText(f"No plot: {err}")
            return
        pm = QtGui.QPixmap()
        pm.loadFromData(png, "PNG")
        self.plot.setPixmap(pm)
        self.plot_png = png

    def getStandardButtons(self) -> int:
        return int(QtGui.QDialogButtonBox.Close)

    def accept(self) -> bool:
        self.close()
        return True

    def commands(self) -> list[str]:
        return []

    def close(self) -> None:
        ov = getattr(self, "overlay", None)
        if ov is not None:
            ov.remove()
        super().close()

    def abandon(self) -> None:
        ov = getattr(self, "overlay", None)
        if ov is not None:
            ov.remove()
        super().abandon()


class CurvatureCombCommand(SelectionCommand):
    NAME = "Sketchwb_CurvatureComb"
    ICON = "curvature_comb"
    MENU = "Curvature comb"
    TOOLTIP = "Show a curvature comb (scale and density adjustable) and a curvature plot for the selected edges"
    SELECT = "select edges, a sketch or a wire"

    def run(self, links) -> None:
        if not self.dialog_free(self.MENU):
            return
        panel = CombPanel(links)
        Gui.Selection.clearSelection()
        Gui.Control.showDialog(panel)


COMMANDS = {CurvatureCombCommand.NAME: CurvatureCombCommand()}
