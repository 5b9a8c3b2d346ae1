"""Curvature comb overlay: teeth along the normal, scaled by curvature, in the 3D view.

:func:`edge_combs` is headless (Part edges -> :class:`sketchwb_core.curvature.Comb` in
global coordinates, through the exact Part bridge; the default scale is
:func:`sketchwb_core.fairness.robust_comb_scale`); :class:`CombOverlay` draws
combs as a Coin sub-graph that is not part of the document (like
:mod:`.preview`): one line per tooth and the envelope through the tooth tips,
unpickable, removed when its panel closes.  The comb that stays in the document
is the Curvature comb object, :mod:`freecad_sketchwb.features.comb`.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .preview import SceneOverlay, add_layer, set_lines, set_polylines

__all__ = ["edge_combs", "edge_curves", "CombOverlay", "TOOTH_COLOR", "ENVELOPE_COLOR"]

TOOTH_COLOR = (0.55, 0.35, 0.85)
ENVELOPE_COLOR = (0.85, 0.1, 0.45)


def edge_curves(edges: Sequence) -> list:
    """Core curves (3-D poles, global coordinates) of Part edges, converted exactly
    where OCC's data allows (:func:`freecad_sketchwb.features.comb.edge_curves`)."""
    from freecad_sketchwb.features.comb import edge_curves as curves_of

    return curves_of(edges)


def edge_combs(edges: Sequence, n_teeth: int = 200, scale: float | None = None) -> list:
    """Combs of Part edges; ``scale=None``: :func:`sketchwb_core.fairness.robust_comb_scale` over all of them."""
    from sketchwb_core.curvature import comb
    from sketchwb_core.fairness import robust_comb_scale

    curves = edge_curves(edges)
    s = robust_comb_scale(curves) if scale is None else float(scale)
    return [comb(c, n_teeth, s) for c in curves]


class CombOverlay(SceneOverlay):
    """Combs drawn in a 3D view (teeth and tip envelope), outside the document."""

    def __init__(self, view=None):
        super().__init__(view, "SketchwbComb")
        self.teeth_coords, self.teeth_lines = add_layer(self.root, TOOTH_COLOR, 1.0)
        self.env_coords, self.env_lines = add_layer(self.root, ENVELOPE_COLOR, 2.0)
        self.attach()

    @property
    def n_teeth(self) -> int:
        return int(self.teeth_lines.numVertices.getNum()) if self.teeth_coords.point.getNum() else 0

    def set_combs(self, combs: Sequence) -> None:
        """Show ``combs`` (:class:`sketchwb_core.curvature.Comb`, 3-D points): a line per tooth, an envelope per comb."""
        if not combs:
            self.clear()
            return
        teeth = np.vstack([np.stack([c.base, c.tips], axis=1).reshape(-1, 3) for c in combs])
        set_lines(self.teeth_coords, self.teeth_lines, teeth, [2] * (teeth.shape[0] // 2))
        set_polylines(self.env_coords, self.env_lines, [c.tips for c in combs])

    def clear(self) -> None:
        for coords, lines in ((self.teeth_coords, self.teeth_lines), (self.env_coords, self.env_lines)):
            lines.numVertices.setValue(0)
            coords.point.setNum(0)
