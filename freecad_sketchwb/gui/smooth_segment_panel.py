"""The Smooth segment task panel: a level slider for one segment, joins C0 or C1, live preview.

The chain around the selected edge is resolved once when the panel opens
(:class:`~freecad_sketchwb.features.smooth_segment.SmoothSegmentSession`,
with the segment's uniform refit); the slider runs over the segment's real
levels ``0 .. FinestLevel`` in steps of ``1 / STEPS_PER_LEVEL``, each change
recomputes :func:`sketchwb_core.splitting.smooth_segment` of the refit and redraws the
smoothed segment (orange) in the 3D view, the neighbours staying as they are.
The deviation from the original segment (the exact computation) follows once
the slider rests (:data:`DEVIATION_DELAY_MS`), in a worker thread, preceded by
the parametric upper bound of the preview (shown as a bound).  OK commits
``make_smooth_segment(...)`` (edit mode: the object's Level and Continuity) as
one undo step; Cancel leaves the document untouched.
"""

from __future__ import annotations

import time

from .level_controls import DEVIATION_DELAY_MS, STEPS_PER_LEVEL, LevelPanel

__all__ = ["SmoothSegmentTaskPanel", "STEPS_PER_LEVEL", "DEVIATION_DELAY_MS"]


class SmoothSegmentTaskPanel(LevelPanel):
    TITLE = "Smooth segment"
    ICON = "smooth_segment"
    TRANSACTION = "Smooth segment"

    MARKERS = True
    #: The session reads the chain's edges from the document (segment_chain), so it is built
    #: in the GUI thread; a segment is a piece of a curve, its refit small.
    OPEN_IN_WORKER = False
    BUSY_NAME = "sketchwbSegLevel"

    def prepare(self, links):
        return links

    def make_session(self, links, report):
        from freecad_sketchwb.features.smooth_segment import SmoothSegmentSession

        return SmoothSegmentSession(links)

    def source_text(self, s) -> str:
        if s is None:
            return ""
        return (f"Source: {s.description}\nsegment {s.chain.index + 1} of {len(s.chain.segments)}: "
                f"{s.segment.n_poles} poles, degree {s.segment.degree}; finest level {s.finest} "
                f"({2 ** s.finest + 3} poles after the refit)")

    def _build(self, level: float | None, continuity: str | None) -> None:
        from freecad_sketchwb.features.smooth_segment import CONTINUITIES

        s = self.session
        self.result = None
        self.add_level_controls(
            s.finest, "Level of the segment (coarse - fine):",
            ("sketchwbSegLevelSlider", "sketchwbSegLevelSpin", "sketchwbSegContinuity"), CONTINUITIES,
            "Continuity at the joins:",
            "Kept at the joins with the neighbouring segments: C0 points, C1 also derivatives")
        self.start(max(0.0, s.finest - 2.0) if level is None else float(level), continuity, "C1")

    def compute(self) -> None:
        import numpy as np

        t0 = time.perf_counter()
        new = self.session.preview(self.level, self.continuity)
        self.preview_curve = new
        self.preview.set_points(self.session.points_of(new))
        self.preview.set_markers(self.session.points_of(new, np.array(new.domain)))
        self.result_label.setText(f"Level {self.level:.2f}: {new.n_poles} poles, {self.continuity} joins")
        self.last_step_ms = (time.perf_counter() - t0) * 1e3
        self.deviation_pending("the segment")

    def deviation_work(self):
        s, L, c, new = self.session, self.level, self.continuity, self.preview_curve

        def work(report):
            from sketchwb_core.distance_certified import parametric_bound

            bound = parametric_bound(s.segment, new).value
            report(f"Deviation from the segment: \u2264 {bound:.4g} mm (bound; exact value computing...)")
            return s.smooth(L, c)

        return work

    def deviation_done(self, res) -> str:
        self.result = res
        return f"Deviation from the segment: {res.deviation:.4g} mm (at equal parameters)"

    def commands(self) -> list[str]:
        L, c = self.level, self.continuity
        if self.edit_object is not None:
            return self.edit_commands(Level=L, Continuity=c)
        return self.make_commands("smooth_segment", "make_smooth_segment", f"level={L!r}, continuity={c!r}")
