"""View providers of the Segment, Smooth segment, Remove knots and Curvature comb objects.

Same behaviour as :mod:`.view_providers` (icon, line style, double-click opens
the task panel in edit mode); saved documents name these classes by module
path (``freecad_sketchwb.gui.view_providers_more.ViewProviderSegment``): keep
them here.  The feature classes name them in their ``VIEW_PROVIDER``
attribute, which :func:`freecad_sketchwb.features.base.new_feature` reads.
"""

from __future__ import annotations

from .view_providers import ViewProviderLevel, ViewProviderSketchwb

__all__ = ["ViewProviderSegment", "ViewProviderSmoothSegment", "ViewProviderRemoveKnots", "ViewProviderComb"]

#: The comb's lines: the colours of the comb overlay (teeth, envelope), thin.
COMB_COLOR = (0.55, 0.35, 0.85)
ENVELOPE_COLOR = (0.85, 0.1, 0.45)
COMB_WIDTH = 1.0


class ViewProviderSegment(ViewProviderSketchwb):
    ICON = "segment"

    def __init__(self, vobj):
        super().__init__(vobj)
        if hasattr(vobj, "PointSize"):
            vobj.PointSize = 6.0  # the split vertices stand out

    def panel(self, obj):
        from .segment_panel import SegmentTaskPanel

        return SegmentTaskPanel(obj.Source, method=obj.Method,
                                threshold=None if obj.Threshold < 0 else obj.Threshold,
                                accepted=list(obj.AcceptedParameters), edit_object=obj)


class ViewProviderSmoothSegment(ViewProviderLevel):
    ICON = "smooth_segment"

    def panel_class(self):
        from .smooth_segment_panel import SmoothSegmentTaskPanel

        return SmoothSegmentTaskPanel


class ViewProviderRemoveKnots(ViewProviderSketchwb):
    ICON = "remove_knots"

    def panel(self, obj):
        from .remove_knots_panel import RemoveKnotsTaskPanel

        return RemoveKnotsTaskPanel(obj.Source, mode=obj.Mode, count=obj.Count, tolerance=float(obj.Tolerance),
                                    method=obj.Method, continuity=obj.Continuity, edit_object=obj)


class ViewProviderComb(ViewProviderSketchwb):
    """A Curvature comb: thin violet lines, not selectable as a curve to work on; double-click edits it."""

    ICON = "curvature_comb"

    def __init__(self, vobj):
        super().__init__(vobj)
        for prop, value in (("LineColor", COMB_COLOR), ("LineWidth", COMB_WIDTH), ("PointSize", 1.0)):
            if hasattr(vobj, prop):
                setattr(vobj, prop, value)

    def updateData(self, obj, prop) -> None:
        """A new shape: teeth in the tooth colour, the envelope in its own (per-edge line colours)."""
        if prop != "Shape" or obj.Shape.isNull() or len(obj.Shape.SubShapes) != 2:
            return
        vobj = obj.ViewObject
        if vobj is None or not hasattr(vobj, "LineColorArray"):
            return
        n_teeth = len(obj.Shape.SubShapes[0].Edges)
        n_env = len(obj.Shape.Edges) - n_teeth
        colors = [COMB_COLOR] * n_teeth + [ENVELOPE_COLOR] * n_env
        if len(vobj.LineColorArray) != len(colors) or tuple(vobj.LineColorArray[-1][:3]) != ENVELOPE_COLOR:
            vobj.LineColorArray = colors

    def panel(self, obj):
        from .comb_panel import CombPanel

        return CombPanel(list(obj.Source), edit_object=obj)
