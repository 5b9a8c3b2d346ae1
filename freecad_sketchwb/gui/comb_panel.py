"""The Curvature comb task panel: creates or edits a Curvature comb object.

While the panel is open the comb is a preview (:mod:`.curvature_comb`, not in
the document): scale (a factor on the automatic, robust scale, logarithmic
slider) and density (teeth per edge) update it live, a readout gives the
curvature as numbers (:func:`sketchwb_core.fairness.fairness_report` of every
edge: curvature and radius extremes, extrema, inflections, the largest knot
jump), and the plot (:mod:`.curvature_plot`) shows curvature against arc
length of the selected edges in selection order.  Combs, numbers and plot are
computed in worker threads (:mod:`.worker`; the newest scale / density wins)
and drawn in the GUI thread.  OK commits one
:func:`freecad_sketchwb.features.comb.make_comb` in one undo transaction (or,
opened on an existing comb by a double click, sets its Scale, ScaleFactor and
Density); Cancel leaves the document as it was.  Opened by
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
    """Edges of the selection (sub-elements, or every edge of whole objects), global coordinates."""
    from freecad_sketchwb.features.comb import source_edges

    return source_edges(links)


def _preview_combs(curves, n: int, factor: float, auto: float, size: float, limit: float) -> list:
    """The combs the object would have (teeth over the limit shortened, as its shape draws them)."""
    import dataclasses

    from freecad_sketchwb.features.comb import comb_data

    data = comb_data(curves, 0.0, factor, n, limit, reports=False, automatic=auto, size=size)
    return [dataclasses.replace(c, tips=t) for c, t in zip(data.combs, data.tips)]


class CombPanel(PreviewPanel):
    TITLE = "Curvature comb"
    ICON = "curvature_comb"
    TRANSACTION = "Curvature comb"
    OVERLAYS = ("overlay",)

    def __init__(self, links, edit_object=None):
        from sketchwb_core.curvature import extent
        from sketchwb_core.fairness import robust_comb_scale

        from freecad_sketchwb.features.base import normalise_links

        from .curvature_comb import edge_curves

        self.links = normalise_links(links)
        edges = selected_edges(self.links)
        self.curves = edge_curves(edges)  # raises CurveError before anything is shown
        self.auto = robust_comb_scale(self.curves)
        self.size = extent(self.curves)
        doc = edit_object.Document if edit_object is not None else self.links[0][0].Document
        super().__init__(doc, edit_object=edit_object)
        try:
            self._build()
        except BaseException:
            self.abandon()
            raise

    def _initial(self) -> tuple[int, int]:
        """(slider value, density) of a new comb, or of the edited one."""
        import math

        from freecad_sketchwb.features.comb import DEFAULT_DENSITY

        obj = self.edit_object
        if obj is None:
            return 0, DEFAULT_DENSITY
        f = float(obj.Scale) / self.auto if float(obj.Scale) > 0 else float(obj.ScaleFactor)
        v = int(round(SCALE_STEPS * math.log10(f))) if f > 0 else 0
        return max(-2 * SCALE_STEPS, min(2 * SCALE_STEPS, v)), int(obj.Density)

    def _build(self) -> None:
        from sketchwb_core.curvature import AUTO_TOOTH_FRACTION
        from sketchwb_core.fairness import ROBUST_PERCENTILE, ROBUST_SPREAD

        from freecad_sketchwb.features.comb import DEFAULT_TOOTH_LIMIT, MAX_DENSITY

        from .curvature_comb import CombOverlay

        obj = self.edit_object
        self.limit = float(obj.ToothLimit) if obj is not None else DEFAULT_TOOTH_LIMIT
        self.overlay = CombOverlay()
        self.last_update_ms = float("nan")
        n = len(self.curves)
        head = QtGui.QLabel(f"{n} edge{'' if n == 1 else 's'}. Tooth length = curvature \u00d7 scale; at \u00d71 the "
                            f"teeth at the {ROBUST_PERCENTILE:g}th-percentile curvature are "
                            f"{AUTO_TOOTH_FRACTION:.0%} of the selection's size ({self.size:.3g} mm), but the "
                            f"median tooth at least {AUTO_TOOTH_FRACTION / ROBUST_SPREAD:.0%}: corners and "
                            "curvature spikes do not shrink the comb. OK keeps the comb in the document.")
        head.setObjectName("sketchwbCombInfo")
        head.setWordWrap(True)
        self.layout.addWidget(head)
        value, density = self._initial()
        self.scale = QtGui.QSlider(QtCore.Qt.Horizontal)
        self.scale.setObjectName("sketchwbCombScale")
        self.scale.setRange(-2 * SCALE_STEPS, 2 * SCALE_STEPS)
        self.scale.setValue(value)
        self.scale.setToolTip("Tooth length per curvature: x0.01 .. x100 of the automatic scale")
        self.scale_label = QtGui.QLabel("")
        self.scale_label.setObjectName("sketchwbCombScaleLabel")
        self.scale_label.setWordWrap(True)
        self.layout.addWidget(self.scale_label)
        self.layout.addWidget(self.scale)
        self.density = QtGui.QSpinBox()
        self.density.setObjectName("sketchwbCombDensity")
        self.density.setRange(2, MAX_DENSITY)
        self.density.setValue(density)
        self.layout.addLayout(spin_row("Teeth per edge:", self.density))
        self.numbers = QtGui.QLabel("measuring the curvature...")
        self.numbers.setObjectName("sketchwbCombNumbers")
        self.numbers.setWordWrap(True)
        self.numbers.setTextInteractionFlags(QtCore.Qt.TextSelectableByMouse)
        self.layout.addWidget(self.numbers)
        self.plot = FitPixmapLabel()
        self.plot.setObjectName("sketchwbCurvaturePlot")
        self.layout.addWidget(self.plot)
        self.finish_layout()
        self.scale.valueChanged.connect(lambda _v: self.refresh())
        self.density.valueChanged.connect(lambda _v: self.refresh())
        self.combs = []
        self.plot_png = None
        self.reports = None
        self.comb_job = self.worker("comb")
        self.plot_job = self.worker("plot")
        self.numbers_job = self.worker("numbers")
        self.refresh()
        self._plot()
        self._measure()

    @property
    def factor(self) -> float:
        return 10.0 ** (self.scale.value() / SCALE_STEPS)

    def _key(self):
        return (int(self.density.value()), int(self.scale.value()))

    def compute(self) -> None:
        from sketchwb_core.curvature import AUTO_TOOTH_FRACTION

        self._t_request = time.perf_counter()
        s = self.auto * self.factor
        f = self.factor
        self.scale_label.setText(f"Scale \u00d7{f:.3g}: reference teeth {f * AUTO_TOOTH_FRACTION:.0%} of the size "
                                 f"(tooth = curvature \u00d7 {s:.3g} mm\u00b2)")
        curves, n, auto, size, limit = self.curves, int(self.density.value()), self.auto, self.size, self.limit
        self.comb_job.submit(self._key(), lambda _r: _preview_combs(curves, n, f, auto, size, limit),
                             self._on_combs)

    def _on_combs(self, key, combs, err, ms) -> None:
        if self.closed or key != self._key():
            return
        if err is not None:
            self.error_label.setText(f"{type(err).__name__}: {err}")
            return
        self.combs = combs
        self.overlay.set_combs(combs)
        self.last_update_ms = (time.perf_counter() - self._t_request) * 1e3

    def _measure(self) -> None:
        from sketchwb_core.fairness import fairness_report

        curves = self.curves
        self.numbers_job.submit("numbers", lambda _r: [fairness_report(c) for c in curves], self._on_numbers)

    def _on_numbers(self, _key, reports, err, _ms) -> None:
        if self.closed:
            return
        if err is not None:
            self.numbers.setText(f"No curvature numbers: {err}")
            return
        from freecad_sketchwb.features.comb import CombData

        self.reports = reports
        n = CombData(self.curves, [], [], self.auto, self.auto, self.size, 0, reports).numbers()
        radius_max = f"{n['RadiusMax']:.4g} mm".replace("inf mm", "infinite (straight)")
        radius_min = f"{n['RadiusMin']:.4g} mm".replace("inf mm", "infinite (straight)")
        infl = "" if n["Inflections"] < 0 else f", {n['Inflections']} inflections"
        self.numbers.setText(
            f"Curvature {n['CurvatureMin']:.4g} .. {n['CurvatureMax']:.4g} /mm (radius {radius_min} .. "
            f"{radius_max}); {n['CurvatureExtrema']} curvature extrema{infl}; largest jump at a knot "
            f"{n['LargestJump']:.4g} /mm (relative {n['LargestRelativeJump']:.3g}).")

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

    def commands(self) -> list[str]:
        f, n = float(self.factor), int(self.density.value())
        if self.edit_object is not None:
            return self.edit_commands(Scale=0.0, ScaleFactor=f, Density=n)
        return self.make_commands("comb", "make_comb", f"density={n}, factor={f!r}")
