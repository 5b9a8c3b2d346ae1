"""View providers of the sketchwb objects: icon, line style, double-click to edit.

Saved documents name these classes by module path
(``freecad_sketchwb.gui.view_providers.ViewProviderSmooth``); keep them here.
"""

from __future__ import annotations

import FreeCAD as App
import FreeCADGui as Gui

from .resources import icon_path

__all__ = ["ViewProviderSketchwb", "ViewProviderLevel", "ViewProviderSmooth", "ViewProviderFit"]

#: Result curves: dark blue, a little wider than FreeCAD's default edges.
RESULT_COLOR = (0.0, 0.2, 0.7)
RESULT_WIDTH = 3.0


class ViewProviderSketchwb:
    ICON = "workbench"

    def __init__(self, vobj):
        vobj.Proxy = self
        for prop, value in (("LineColor", RESULT_COLOR), ("LineWidth", RESULT_WIDTH)):
            if hasattr(vobj, prop):
                setattr(vobj, prop, value)

    def attach(self, vobj) -> None:
        self.Object = vobj.Object

    def getIcon(self) -> str:
        return icon_path(self.ICON)

    def panel(self, obj):  # pragma: no cover - overridden
        return None

    def setEdit(self, vobj, mode: int = 0):
        if mode != 0:
            return None  # other modes (transform, ...): FreeCAD's default
        from sketchwb_core.bspline import CurveError

        if Gui.Control.activeDialog():
            App.Console.PrintWarning("sketchwb: close the open task panel first\n")
            return False
        try:
            panel = self.panel(vobj.Object)
        except CurveError as err:
            App.Console.PrintError(f"sketchwb: cannot edit {vobj.Object.Label}: {err}\n")
            return False
        Gui.Control.showDialog(panel)
        return True

    def unsetEdit(self, vobj, mode: int = 0):
        if mode != 0:
            return None
        Gui.Control.closeDialog()
        return True

    def doubleClicked(self, vobj) -> bool:
        Gui.ActiveDocument.setEdit(vobj.Object, 0)
        return True

    def __getstate__(self):
        return None

    def __setstate__(self, state) -> None:
        return None

    def dumps(self):
        return None

    def loads(self, state) -> None:
        return None


class ViewProviderLevel(ViewProviderSketchwb):
    """An object with Source, Level and Continuity, edited in the level panel
    :meth:`panel_class` returns (a :class:`.level_controls.LevelPanel`)."""

    def panel_class(self):  # pragma: no cover - overridden
        raise NotImplementedError

    def panel(self, obj):
        return self.panel_class()(obj.Source, level=obj.Level, continuity=obj.Continuity, edit_object=obj)


class ViewProviderSmooth(ViewProviderLevel):
    ICON = "smooth"

    def panel_class(self):
        from .smooth_panel import SmoothTaskPanel

        return SmoothTaskPanel


class ViewProviderFit(ViewProviderSketchwb):
    ICON = "fit"

    def panel(self, obj):
        from .fit_panel import FitTaskPanel

        if not obj.Source:
            from sketchwb_core.bspline import CurveError

            raise CurveError("this Fit holds its points itself; change Level or TremorFilter in the property editor")
        return FitTaskPanel(
            obj.Source,
            level=None if obj.Level < 0 else obj.Level,
            tremor_filter=obj.TremorFilter,
            strength=None if obj.FilterStrength < 0 else obj.FilterStrength,
            edit_object=obj,
        )
