"""The Smooth task panel: tolerance or level, continuity, matched ends, live preview.

``Smooth by`` chooses the mode.  In ``tolerance`` mode (the default of a new
Smooth) the panel asks for the largest two-sided distance from the source
(the spin box in mm, by default :func:`sketchwb_core.smoothing.default_tolerance`
of the source) and shows the fewest poles within it
(:func:`sketchwb_core.smoothing.smooth_to_tolerance`, computed in a worker
thread: "computing..." meanwhile) with the level found, its certified
Hausdorff distance and the preview; the slider follows that level.  Moving the
slider (or its spin box) switches to ``level`` mode: the slider runs over the
real levels ``0 .. FinestLevel`` of the source in steps of
``1 / STEPS_PER_LEVEL``, each step redraws the preview from the
:class:`SmoothSession` (a sparse product and a Coin field update) and shows at
once a certified upper bound of the deviation
(:meth:`SmoothSession.deviation_bound`, "<= ... (bound)"); the Hausdorff
distance follows once the slider rests (:data:`DEVIATION_DELAY_MS`), in a
worker.  ``Continuity`` takes none, C0, C1, C2, G1, G2; the two ``Match``
boxes make an end take the point, tangent and curvature of the edge of the
source's own shape that meets it (:func:`~freecad_sketchwb.features.smooth.adjacent_edges`;
greyed when there is none).

The :class:`SmoothSession` (the refit, the multiresolution, the display
matrices) is built in a worker when the panel opens: the source line and a
busy bar show meanwhile, and an OK pressed then commits once it is there (in
tolerance mode, once the result for the current settings is).  OK commits
``make_smooth(...)`` (or, in edit mode, the object's new settings) as one undo
step; Cancel leaves the document untouched.
"""

from __future__ import annotations

import math
import time

from PySide import QtGui

from .level_controls import DEVIATION_DELAY_MS, STEPS_PER_LEVEL, LevelPanel
from .panel_base import add_label, combo_row, select_text, spin_row

__all__ = ["SmoothTaskPanel", "STEPS_PER_LEVEL", "DEVIATION_DELAY_MS", "default_level"]

COMPUTING = "computing..."


def default_level(source_poles: int, finest: int) -> float:
    """One level below the source's own resolution: visibly smoother, same shape."""
    own = math.ceil(math.log2(max(source_poles - 3, 1)))
    return float(min(finest, max(0, own - 1)))


class SmoothTaskPanel(LevelPanel):
    TITLE = "Smooth"
    ICON = "smooth"
    TRANSACTION = "Smooth"
    BUSY_NAME = "sketchwbSmooth"
    EXACT_NAME = "Hausdorff distance"

    def prepare(self, links):
        from freecad_sketchwb.features.base import normalise_links
        from freecad_sketchwb.features.smooth import adjacent_edges
        from freecad_sketchwb.features.sources import resolve_curve

        resolved = resolve_curve(normalise_links(links), what="Smooth")
        try:
            self.neighbours = adjacent_edges(links, resolved.curve)
        except Exception:  # no neighbour found is no reason to refuse the source
            self.neighbours = (None, None)
        self.neighbour_curves = [None, None]
        for i, nb in enumerate(self.neighbours):
            if nb is not None:
                try:
                    self.neighbour_curves[i] = resolve_curve([(nb[0], (nb[1],))], what="Smooth").curve
                except Exception:
                    self.neighbours = tuple(None if k == i else n for k, n in enumerate(self.neighbours))
        return resolved

    def make_session(self, resolved, report):
        from freecad_sketchwb.features.smooth import session_for

        closed = "auto" if self.edit_object is None else str(getattr(self.edit_object, "Closed", "open"))
        s = session_for(resolved, closed)
        if s.fine is not s.source:  # the panel is usable now; the per-step bound needs the refit's distance
            report(s)
            report(f"certifying the refit's distance from the source ({s.fine.n_poles} poles)...")
        s.refit_bound()
        return s

    def session_complete(self) -> None:
        """The refit's distance is certified: the bound can be shown while the Hausdorff distance computes."""
        if self.valid and not self.deviation_final and self.mode == "level":
            L, c = self.level, self.continuity
            self.show_bound(self.session.deviation_bound(L, c))

    def opening_text(self) -> str:
        return f"building the multiresolution of {self.prepared.curve.n_poles} poles..."

    def source_text(self, s) -> str:
        r = self.prepared
        text = f"Source: {r.description}\n{r.curve.n_poles} poles ({r.conversion.describe()})"
        if s is None:
            return text
        if getattr(s, "periodic", False):
            return (text + f"; closed with a smooth seam: periodic, finest level {s.finest} ({s.pole_count(s.finest)} "
                    "poles)" + (f", refit deviation {s.refit_deviation:.3g} mm" if s.refit_deviation > 0 else ""))
        return (text + f"; finest level {s.finest} ({2 ** s.finest + 3} poles)"
                + (f", refit deviation {s.refit_deviation:.3g} mm" if s.refit_deviation > 0 else ""))

    # ----------------------------------------------------------- widgets
    def _edit_value(self, name: str, default):
        eo = self.edit_object
        return getattr(eo, name) if eo is not None and name in eo.PropertiesList else default

    def _build(self, level: float | None, continuity: str | None) -> None:
        from sketchwb_core.smoothing import default_tolerance

        from freecad_sketchwb.features.smooth import CONTINUITIES, DEFAULT_CONTINUITY, MODES

        s = self.session
        self.last_bound_ms = float("nan")
        self.tolerance_ms = float("nan")
        self.tolerance_result = None
        self._shown_tolerance_key = None
        self.tolerance_job = self.worker("tolerance")
        self.default_tolerance = default_tolerance(s.source)
        mode = self._edit_value("Mode", "tolerance" if self.edit_object is None else "level")
        tol = float(self._edit_value("Tolerance", self.default_tolerance)) or self.default_tolerance
        self.mode_combo = combo_row(self.body_layout, "Smooth by:", "sketchwbSmoothMode", MODES,
                                    "tolerance: the fewest poles within the tolerance; level: the curve at the "
                                    "level of the slider")
        size = float(self.default_tolerance * 1e3) or 1.0
        self.tol_spin = QtGui.QDoubleSpinBox()
        self.tol_spin.setObjectName("sketchwbSmoothTolerance")
        decimals = max(3, min(8, 2 - int(math.floor(math.log10(self.default_tolerance)))))
        self.tol_spin.setDecimals(decimals)
        self.tol_spin.setRange(10.0 ** -decimals, max(size, tol))
        self.tol_spin.setSingleStep(self.default_tolerance)
        self.tol_spin.setSuffix(" mm")
        self.tol_spin.setToolTip("Largest two-sided distance from the source; default a thousandth of its size")
        self.body_layout.addLayout(spin_row("Tolerance:", self.tol_spin))
        self.match_boxes = []
        links = (self._edit_value("MatchStart", None), self._edit_value("MatchEnd", None))
        for i, (name, where) in enumerate((("sketchwbMatchStart", "start"), ("sketchwbMatchEnd", "end"))):
            nb = self.neighbours[i]
            box = QtGui.QCheckBox(f"Match the edge meeting the {where}"
                                  + (f" ({nb[0].Label}.{nb[1]})" if nb is not None else " (none found)"))
            box.setObjectName(name)
            box.setEnabled((nb is not None or bool(links[i] and links[i][0])) and not getattr(s, "periodic", False))
            box.setChecked(bool(links[i] and links[i][0]))
            box.setToolTip(f"The {where} takes the point, tangent and curvature of the edge of the same shape "
                           "that meets it (G1/G2: tangent direction and curvature vector)")
            self.body_layout.addWidget(box)
            self.match_boxes.append(box)
        self.add_level_controls(
            s.finest, "Level (coarse - fine):", ("sketchwbLevelSlider", "sketchwbLevelSpin", "sketchwbContinuity"),
            CONTINUITIES, "Continuity at the ends:",
            "Kept at both ends: none, C0 end points, C1 also tangents, C2 also curvature; "
            "G1 tangent directions, G2 also curvature (tangent lengths free)",
            tooltip="Real level: 0 = one cubic Bezier segment, right end = the source; moving it smooths by level")
        self.level_control.on_change = self._on_level_moved
        if getattr(s, "periodic", False):
            self.combo.setEnabled(False)
            self.combo.setToolTip("A closed curve with a smooth seam is smoothed as a periodic curve: it has no ends")
        select_text(self.mode_combo, mode)
        self.tol_spin.setValue(tol)
        self._apply_match()
        self.mode_combo.currentIndexChanged.connect(lambda _i: self.refresh())
        self.tol_spin.valueChanged.connect(lambda _v: self._on_tolerance_edited())
        for box in self.match_boxes:
            box.toggled.connect(lambda _on: self._on_match())
        lv = default_level(s.source.n_poles, s.finest) if level is None else float(level)
        if self.edit_object is not None and mode == "tolerance":
            lv = max(0.0, float(self._edit_value("ResultLevel", lv)))
        self.start(lv, continuity, DEFAULT_CONTINUITY)

    # ----------------------------------------------------------- inputs
    @property
    def mode(self) -> str:
        return str(self.mode_combo.currentText())

    @property
    def tolerance(self) -> float:
        return round(float(self.tol_spin.value()), 9)

    @property
    def matched(self) -> tuple[bool, bool]:
        return tuple(bool(b.isChecked()) for b in self.match_boxes)

    def set_mode(self, mode: str) -> None:
        """Select ``mode`` without a refresh of its own."""
        self.mode_combo.blockSignals(True)
        select_text(self.mode_combo, mode)
        self.mode_combo.blockSignals(False)

    def _on_level_moved(self) -> None:
        if self.mode != "level":
            self.tolerance_job.cancel()
            self.set_mode("level")
        self.refresh()

    def _on_tolerance_edited(self) -> None:
        self.set_mode("tolerance")
        self.refresh()

    def _targets(self):
        from sketchwb_core.end_conditions import match_end

        out = []
        for i, on in enumerate(self.matched):
            nb = self.neighbour_curves[i]
            if not on:
                out.append(None)
            elif nb is not None:
                out.append(match_end(self.session.source, nb, end=("start", "end")[i])[1])
            else:  # the edited object's own link (not adjacent in the source's shape)
                from freecad_sketchwb.features.smooth import _link_curve, _prop_link

                link = _prop_link(self._edit_value(("MatchStart", "MatchEnd")[i], None))
                out.append(None if link is None else match_end(self.session.source,
                                                               _link_curve(link[0], link[1], "Match"),
                                                               end=("start", "end")[i])[1])
        return tuple(out)

    def _apply_match(self) -> None:
        from sketchwb_core.bspline import CurveError

        try:
            self.session.set_match(*self._targets())
        except CurveError as err:
            self.session.set_match(None, None)
            self.error_label.setText(str(err))

    def _on_match(self) -> None:
        self._apply_match()
        self.refresh()

    def _deviation_key(self):
        return (self.mode, self.level, self.continuity, self.matched)

    def _tolerance_key(self):
        return (self.tolerance, self.continuity, self.matched)

    @property
    def idle(self) -> bool:
        """As the base panel's, and in tolerance mode the result for the current settings shown."""
        if self.closed or not super().idle:
            return super().idle
        if self.session is None or not hasattr(self, "mode_combo"):
            return True
        return self.mode != "tolerance" or self._shown_tolerance_key == self._tolerance_key()

    # ----------------------------------------------------------- preview
    def compute(self) -> None:
        if self.mode == "tolerance":
            self._compute_tolerance()
            return
        self.tolerance_job.cancel()
        t0 = time.perf_counter()
        L, c = self.level, self.continuity
        k, poles = self.session.poles(L, c)
        self.preview.set_points(self.session.points_of(k, poles))
        ends = "closed: periodic, C2 at the seam" if getattr(self.session, "periodic", False) else f"{c} ends"
        self.result_label.setText(f"Level {L:.2f}: {poles.shape[0]} poles (knots of level {k}), {ends}")
        t1 = time.perf_counter()
        # None while the opening job still certifies the refit's distance from the source
        bound = self.session.deviation_bound(L, c, (k, poles)) if self.session.refit_bound_known else None
        self.last_bound_ms = (time.perf_counter() - t1) * 1e3
        self.last_step_ms = (time.perf_counter() - t0) * 1e3
        self.deviation_pending("the source", bound)

    def _compute_tolerance(self) -> None:
        from sketchwb_core.periodic_smoothing import smooth_within

        self._deviation_timer.stop()
        self.deviation_job.cancel()
        self.deviation_final = False
        key = self._tolerance_key()
        tol, cont = key[0], key[1]
        self.result_label.setText(f"Tolerance {tol:g} mm: {COMPUTING}")
        self.deviation_label.setText("Deviation from the source: ...")
        src, match = self.session.source, self.session.match
        closed = "auto" if self.edit_object is None else str(getattr(self.edit_object, "Closed", "open"))
        self.tolerance_job.submit(key, lambda _report: smooth_within(src, tol, cont, match=match, closed=closed),
                                  self._on_tolerance)

    def _on_tolerance(self, key, res, err, ms) -> None:
        from sketchwb_core.bspline import CurveError

        if self.closed or self.mode != "tolerance" or key != self._tolerance_key():
            return  # stale
        self._shown_tolerance_key = key
        self.tolerance_ms = ms
        if err is not None:
            self.valid = False
            self.tolerance_result = None
            self.error_label.setText(str(err) if isinstance(err, CurveError) else f"{type(err).__name__}: {err}")
            self.result_label.setText(f"Tolerance {key[0]:g} mm: no result")
            self.deviation_label.setText("")
            self.preview.clear()
        else:
            self.valid = True
            if not self.ok_pending:
                self.error_label.setText("")
            self.tolerance_result = res
            self.preview.set_points(self.session.points_of_curve(res.curve))
            exact = isinstance(res.level, str)
            periodic = res.continuity == "periodic"
            if not exact and not periodic:
                self.level_control.set_value(float(res.level))
            where = "an exact conic, kept as it is" if exact else f"level {float(res.level):.2f}"
            ends = "closed: periodic, C2 at the seam" if periodic else f"{res.continuity} ends"
            self.result_label.setText(f"Tolerance {key[0]:g} mm: {res.curve.n_poles} poles ({where}; the source "
                                      f"has {self.session.source.n_poles}), {ends}")
            self.deviation_label.setText(f"Deviation from the source: {res.deviation:.4g} mm "
                                         f"(Hausdorff, certified; computed in {ms:.0f} ms)")
        self.deviation_final = True
        self.result_arrived()

    def deviation_work(self):
        s, L, c = self.session, self.level, self.continuity
        curve = s.curve(L, c)  # with this panel's match, read in the GUI thread

        def work(_report):
            from sketchwb_core.distance_certified import hausdorff_bound
            from sketchwb_core.smoothing import DEVIATION_RTOL

            return hausdorff_bound(curve, s.source, DEVIATION_RTOL).value

        return work

    def deviation_done(self, d) -> str:
        return f"Deviation from the source: {d:.4g} mm (Hausdorff)"

    # ----------------------------------------------------------- commit
    def commit_ready(self) -> bool:
        """OK needs the model, and in tolerance mode the result for the current settings (or its error)."""
        if not super().commit_ready():
            return False
        if self.session is None or not hasattr(self, "mode_combo") or self.mode != "tolerance":
            return True
        return self._shown_tolerance_key == self._tolerance_key()

    def hurry(self) -> None:
        if self.session is not None and self.mode != "tolerance":
            super().hurry()

    def _match_links(self) -> list:
        """``(start, end)`` as Python source: a link, or None."""
        from .panel_base import links_code

        out = []
        for i, on in enumerate(self.matched):
            if not on:
                out.append("None")
                continue
            nb = self.neighbours[i]
            if nb is None:
                from freecad_sketchwb.features.smooth import _prop_link

                nb = _prop_link(self._edit_value(("MatchStart", "MatchEnd")[i], None))
            out.append("None" if nb is None else links_code(self.doc, [(nb[0], (nb[1],))])[1:-1])
        return out

    def commands(self) -> list[str]:
        mode, L, c, tol = self.mode, self.level, self.continuity, self.tolerance
        start, end = self._match_links()
        if self.edit_object is not None:
            values = {"Mode": mode, "Continuity": c}
            values.update({"Tolerance": tol} if mode == "tolerance" else {"Level": L})
            lines = self.edit_commands(**values)
            ref = f"{self.doc_code()}.getObject({self.edit_object.Name!r})"
            extra = []
            for name, link in (("MatchStart", start), ("MatchEnd", end)):
                extra.append(f"{ref}.{name} = None" if link == "None" else
                             f"{ref}.{name} = ({link}[0], [{link}[1][0]])" if link.startswith("(") else
                             f"{ref}.{name} = {link}")
            return lines[:-1] + extra + lines[-1:]
        amount = f"tolerance={tol!r}" if mode == "tolerance" else f"level={L!r}"
        match = "".join(f", {k}={v}" for k, v in (("match_start", start), ("match_end", end)) if v != "None")
        return self.make_commands("smooth", "make_smooth", f"{amount}, continuity={c!r}{match}")
