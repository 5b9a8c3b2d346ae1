"""The Smooth task panel: a slider over the real level, continuity, live preview.

The slider runs over the real levels ``0 .. FinestLevel`` of the source in
steps of ``1 / STEPS_PER_LEVEL``; the spin box shows the same value.  The
:class:`SmoothSession` (the refit, the multiresolution, the display matrices)
is built in a worker when the panel opens: the source line and a busy bar show
meanwhile, and an OK pressed then commits once it is there.  Each change
redraws the preview from it (a sparse product and a Coin field update) and
shows at once a certified upper bound of the deviation from the source
(:meth:`SmoothSession.deviation_bound`, linear in the poles: "<= ... (bound)";
see ``last_step_ms``); the Hausdorff distance the object reports follows once
the slider rests (:data:`DEVIATION_DELAY_MS`), computed in a worker thread.
OK commits ``make_smooth(...)`` (or, in edit mode, the object's new Level and
Continuity) as one undo step; Cancel leaves the document untouched.
"""

from __future__ import annotations

import math
import time

from .level_controls import DEVIATION_DELAY_MS, STEPS_PER_LEVEL, LevelPanel

__all__ = ["SmoothTaskPanel", "STEPS_PER_LEVEL", "DEVIATION_DELAY_MS", "default_level"]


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
        from freecad_sketchwb.features.sources import resolve_curve

        return resolve_curve(normalise_links(links), what="Smooth")

    def make_session(self, resolved, report):
        from freecad_sketchwb.features.smooth import SmoothSession

        s = SmoothSession(resolved=resolved)
        if s.fine is not s.source:  # the panel is usable now; the per-step bound needs the refit's distance
            report(s)
            report(f"certifying the refit's distance from the source ({s.fine.n_poles} poles)...")
        s.refit_bound()
        return s

    def session_complete(self) -> None:
        """The refit's distance is certified: the bound can be shown while the Hausdorff distance computes."""
        if self.valid and not self.deviation_final:
            L, c = self.level, self.continuity
            self.show_bound(self.session.deviation_bound(L, c))

    def opening_text(self) -> str:
        return f"building the multiresolution of {self.prepared.curve.n_poles} poles..."

    def source_text(self, s) -> str:
        r = self.prepared
        text = f"Source: {r.description}\n{r.curve.n_poles} poles ({r.conversion.describe()})"
        if s is None:
            return text
        return (text + f"; finest level {s.finest} ({2 ** s.finest + 3} poles)"
                + (f", refit deviation {s.refit_deviation:.3g} mm" if s.refit_deviation > 0 else ""))

    def _build(self, level: float | None, continuity: str | None) -> None:
        from freecad_sketchwb.features.smooth import CONTINUITIES, DEFAULT_CONTINUITY

        s = self.session
        self.last_bound_ms = float("nan")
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
        t1 = time.perf_counter()
        # None while the opening job still certifies the refit's distance from the source
        bound = self.session.deviation_bound(L, c, (k, poles)) if self.session.refit_bound_known else None
        self.last_bound_ms = (time.perf_counter() - t1) * 1e3
        self.last_step_ms = (time.perf_counter() - t0) * 1e3
        self.deviation_pending("the source", bound)

    def deviation_work(self):
        s, L, c = self.session, self.level, self.continuity
        return lambda _report: s.deviation(L, c)

    def deviation_done(self, d) -> str:
        return f"Deviation from the source: {d:.4g} mm (Hausdorff)"

    # ----------------------------------------------------------- commit
    def commands(self) -> list[str]:
        L, c = self.level, self.continuity
        if self.edit_object is not None:
            return self.edit_commands(Level=L, Continuity=c)
        return self.make_commands("smooth", "make_smooth", f"level={L!r}, continuity={c!r}")
