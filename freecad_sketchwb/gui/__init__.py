"""The FreeCAD GUI of sketchwb: commands, task panels, view providers, the preview.

Imported only with the GUI up.  Module import stays light (FreeCAD, FreeCADGui,
PySide): numpy, scipy and :mod:`core` are imported when a command runs.

Modules
-------
resources       icon paths
commands        the GUI commands and their registration (``register_commands``)
panel_base      task panel base: preview life cycle, OK/Cancel, the undo transaction
smooth_panel    the Smooth task panel (level slider, continuity, live preview)
fit_panel       the Fit task panel
preview         the temporary curve in the 3D view (a Coin node, not in the document)
view_providers  view providers of the sketchwb objects (icons, double-click to edit)
"""
