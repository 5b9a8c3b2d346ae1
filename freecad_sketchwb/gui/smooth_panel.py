"""The Smooth task panel: a slider over the real level, continuity, live preview.

The slider runs over the real levels ``0 .. FinestLevel`` of the source in
steps of ``1 / STEPS_PER_LEVEL``; the spin box shows the same value.  Each
change redraws the preview from the :class:`SmoothSession` built when the
panel opened (a sparse product and a Coin field update: see ``last_step_ms``).
The deviation from the source follows once the slider rests
(:data:`DEVIATION_DELAY_MS`), computed in a worker thread: first the parametric
upper bound (:func:`sketchwb_core.distance_certified.parametric_bound`, shown
as "<= ... (bound)"), then the Hausdorff distance the object reports.  OK commits ``make_smooth(...)`` (or, in edit
mode, the object's new Level and Continuity) as one undo step; Cancel leaves
the document untouched.
"""

from __future__ import annotations

import math
import time
from .level_controls import DEVIATION_DELAY_MS, STEPS_PER_LEVEL, LevelPanel
from .panel_base import add_label

__all__ = ["SmoothTaskPanel", "STEPS_PER_LEVEL", "DEVIATION_DELAY_MS", "default_level"]


def default_level(source_poles: int, finest: int) -> float:
    """One level below the source's own resolution: visibly smoother, same shape."""
    own = math.ceil(math.log2(max(source_poles - 3, 1)))
    return float(min(finest, max(0, own - 1)))


class SmoothTaskPanel(LevelPanel):
    TITLE = "Smooth"
    ICON = "smooth"
    TRANSACTION = "Smooth"

    def make_session(self, links):
        from freecad_sketchwb.features.smooth import SmoothSession

        return SmoothSession(links)

    def _build(self, level: float | None, continuity: str | None) -> None:
        from freecad_sketchwb.features.smooth import CONTINUITIES, DEFAULT_CONTINUITY

        s = self.session
        add_label(
            self.layout,
            f"Source: {s.description}\n{s.source.n_poles} poles ({s.conversion.describe()}); "
            f"finest level {s.finest} ({2 ** s.finest + 3} poles)"
            + (f", refit deviation {s.refit_deviation:.3g} mm" if s.refit_deviation > 0 else ""),
        )
        self.add_level_controls(
            s.finest, "Level (coarse - fine):", ("sketchwbLevelSlider", "sketchwbLevelSpin", "sketchwbContinuity"),
            CONTINUITIES, "Continuity at the ends:",
            "Kept at both ends: none, C0 end points, C1 also tangents, C2 also curvature",
            tooltip="Real level: 0 = one cubic Bezier segment, right end = the source")
        lv = default_level(s.source.n_poles, s.finest) if level is None else float(level)
        self.start(lv, continuity, DEFAULT_CONTINUITY)

    # ----------------------------------------------------------- preview
    def compute(self) -> None:
        t0 = time.perf_counter()
        L, c = self.level, self.continuity
        k, poles = self.session.poles(L, c)
        self.preview.set_points(self.session.points_of(k, poles))
        self.result_label.setText(f"Level {L:.2f}: {poles.shape[0]} poles (knots of level {k}), {c} ends")
        self.last_step_ms = (time.perf_counter() - t0) * 1e3
        self.deviation_pending("the source")

    def deviation_work(self):
        s, L, c = self.session, self.level, self.continuity

        def work(report):
            from sketchwb_core.distance_certified import parametric_bound

            bound = parametric_bound(s.source, s.curve(L, c)).value  # Hausdorff <= parametric
            report(f"Deviation from the source: \u2264 {bound:.4g} mm (bound; Hausdorff distance computing...)")
            return s.deviation(L, c)

        return work

    def deviation_done(self, d) -> str:
        return f"Deviation from the source: {d:.4g} mm (Hausdorff)"

    # ----------------------------------------------------------- commit
    def commands(self) -> list[str]:
        L, c = self.level, self.continuity
        if self.edit_object is not None:
            return self.edit_commands(Level=L, Continuity=c)
        return self.make_commands("smooth", "make_smooth", f"level={L!r}, continuity={c!r}")
