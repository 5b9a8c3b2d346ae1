"""The Curvature comb task panel: comb overlay and curvature plot for selected edges.

The comb is shown, not stored: the panel changes nothing in the document.
Scale (a factor on the automatic scale, logarithmic slider) and density
(teeth per edge) update the overlay live (:mod:`.curvature_comb`); the plot
(:mod:`.curvature_plot`) shows curvature against arc length of the selected
edges in selection order.  Combs and plot are computed in worker threads
(:mod:`.worker`; the newest scale / density wins) and drawn in the GUI thread.  Opened by
:class:`freecad_sketchwb.gui.commands.CurvatureCombCommand`.
"""

from __future__ import annotations

import time

from PySide import QtCore, QtGui

from .panel_base import PreviewPanel, spin_row

__all__ = ["CombPanel", "FitPixmapLabel", "selected_edges", "SCALE_STEPS"]


class FitPixmapLabel(QtGui.QLabel):
    """A picture that shrinks with the panel (aspect kept): a narrow combo view does not clip it."""

    def __init__(self):
        super().__init__("")
        self._source = None
        self.setMinimumSize(120, 80)
        self.setSizePolicy(QtGui.QSizePolicy.Ignored, QtGui.QSizePolicy.Preferred)
        self.setAlignment(QtCore.Qt.AlignLeft | QtCore.Qt.AlignTop)

    def set_source(self, pm) -> None:
        self._source = pm
        self._fit()

    def _fit(self) -> None:
        if self._source is None or self._source.isNull():
            return
        w = max(self.width(), 120)
        pm = self._source.scaledToWidth(min(w, self._source.width()), QtCore.Qt.SmoothTransformation)
        self.setPixmap(pm)
        self.setFixedHeight(pm.height())

    def resizeEvent(self, event):  # noqa: N802 - Qt API
        super().resizeEvent(event)
        if self._source is not None and (self.pixmap() is None or self.pixmap().width() != min(self.width(), self._source.width())):
            self._fit()


#: Scale slider: factor 10**(value / SCALE_STEPS) on the automatic scale, value in -2..+2 decades.
SCALE_STEPS = 50


def selected_edges(links) -> list:
    """Edges of the selection (sub-elements, or every edge of whole objects)."""
    from sketchwb_core.bspline import CurveError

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
    OVERLAYS = ("overlay",)

    def __init__(self, links):
        from sketchwb_core.curvature import auto_scale, extent

        from .curvature_comb import edge_curves

        self.links = links
        edges = selected_edges(links)
        self.curves = edge_curves(edges)  # raises CurveError before anything is shown
        self.auto = auto_scale(self.curves)
        self.size = extent(self.curves)
        super().__init__(links[0][0].Document)
        try:
            self._build()
        except BaseException:
            self.abandon()
            raise

    def _build(self) -> None:
        from sketchwb_core.curvature import AUTO_PERCENTILE, AUTO_TOOTH_FRACTION

        from .curvature_comb import CombOverlay

        self.overlay = CombOverlay()
        self.last_update_ms = float("nan")
        head = QtGui.QLabel(f"{len(self.curves)} edges. Tooth length = curvature \u00d7 scale; at \u00d71 the "
                            f"longest teeth are {AUTO_TOOTH_FRACTION:.0%} of the selection's size "
                            f"({self.size:.3g} mm; the top {100 - AUTO_PERCENTILE:g} % of the length, where "
                            "curvature spikes, is not counted).")
        head.setObjectName("sketchwbCombInfo")
        head.setWordWrap(True)
        self.layout.addWidget(head)
        self.scale = QtGui.QSlider(QtCore.Qt.Horizontal)
        self.scale.setObjectName("sketchwbCombScale")
        self.scale.setRange(-2 * SCALE_STEPS, 2 * SCALE_STEPS)
        self.scale.setValue(0)
        self.scale.setToolTip("Tooth length per curvature: x0.01 .. x100 of the automatic scale")
        self.scale_label = QtGui.QLabel("")
        self.scale_label.setObjectName("sketchwbCombScaleLabel")
        self.scale_label.setWordWrap(True)
        self.layout.addWidget(self.scale_label)
        self.layout.addWidget(self.scale)
        self.density = QtGui.QSpinBox()
        self.density.setObjectName("sketchwbCombDensity")
        self.density.setRange(2, 2000)
        self.density.setValue(100)
        self.layout.addLayout(spin_row("Teeth per edge:", self.density))
        self.plot = FitPixmapLabel()
        self.plot.setObjectName("sketchwbCurvaturePlot")
        self.layout.addWidget(self.plot)
        self.finish_layout()
        self.scale.valueChanged.connect(lambda _v: self.refresh())
        self.density.valueChanged.connect(lambda _v: self.refresh())
        self.combs = []
        self.plot_png = None
        self.comb_job = self.worker("comb")
        self.plot_job = self.worker("plot")
        self.refresh()
        self._plot()

    @property
    def factor(self) -> float:
        return 10.0 ** (self.scale.value() / SCALE_STEPS)

    def _key(self):
        return (int(self.density.value()), int(self.scale.value()))

    def compute(self) -> None:
        from sketchwb_core.curvature import AUTO_TOOTH_FRACTION, comb

        self._t_request = time.perf_counter()
        s = self.auto * self.factor
        f = self.factor
        self.scale_label.setText(f"Scale \u00d7{f:.3g}: longest teeth {f * AUTO_TOOTH_FRACTION:.0%} of the size "
                                 f"(tooth = curvature \u00d7 {s:.3g} mm\u00b2)")
        curves, n = self.curves, int(self.density.value())
        self.comb_job.submit(self._key(), lambda _r: [comb(c, n, s) for c in curves], self._on_combs)

    def _on_combs(self, key, combs, err, ms) -> None:
        if self.closed or key != self._key():
            return
        if err is not None:
            self.error_label.setText(f"{type(err).__name__}: {err}")
            return
        self.combs = combs
        self.overlay.set_combs(combs)
        self.last_update_ms = (time.perf_counter() - self._t_request) * 1e3

    def _plot(self) -> None:
        from .curvature_plot import plot_png

        curves = self.curves
        self.plot.setText("plotting the curvature...")
        self.plot_job.submit("plot", lambda _r: plot_png(curves, "curvature along the selection", width_px=320,
                                                         height_px=220), self._on_plot)

    def _on_plot(self, _key, png, err, _ms) -> None:
        if self.closed:
            return
        if err is not None:  # matplotlib missing (ImportError): the comb still works
            self.plot.setText(f"No plot: {err}")
            return
        pm = QtGui.QPixmap()
        pm.loadFromData(png, "PNG")
        self.plot.setText("")
        self.plot.set_source(pm)
        self.plot_png = png

    def getStandardButtons(self) -> int:
        return int(QtGui.QDialogButtonBox.Close)

    def accept(self) -> bool:
        self.close()
        return True

    def commands(self) -> list[str]:
        return []
