"""View providers of the Segment, Smooth segment and Remove knots objects.

Same behaviour as :mod:`.view_providers` (icon, line style, double-click opens
the task panel in edit mode); saved documents name these classes by module
path (``freecad_sketchwb.gui.view_providers_more.ViewProviderSegment``): keep
them here.  The feature classes name them in their ``VIEW_PROVIDER``
attribute, which :func:`freecad_sketchwb.features.base.new_feature` reads.
"""

from __future__ import annotations

from .view_providers import ViewProviderLevel, ViewProviderSketchwb

__all__ = ["ViewProviderSegment", "ViewProviderSmoothSegment", "ViewProviderRemoveKnots"]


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
