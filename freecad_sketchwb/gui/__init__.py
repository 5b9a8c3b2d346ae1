"""The FreeCAD GUI of sketchwb: commands, task panels, view providers, the preview.

Used with the GUI up (the FreeCAD-side tests also import its modules in
freecadcmd, where FreeCADGui and PySide load).  Module import stays light
(FreeCAD, FreeCADGui, PySide): numpy, scipy and :mod:`sketchwb_core` are
imported when a command runs.

Modules
-------
resources             icon paths (``icons/`` at the addon root)
commands              every command, one declarative class each, and the toolbar order (``COMMANDS``,
                      ``register_commands``)
panel_base            task panel base: preview life cycle, OK/Cancel, the undo transaction, small widget rows
worker                readouts off the GUI thread (``LatestJob``: newest request wins, stale results dropped)
level_controls        a linked slider and spin box; the level panel base (Smooth, Smooth segment)
smooth_panel          the Smooth task panel (tolerance or level, continuity, matched ends, live preview)
fit_panel             the Fit task panel (level, tremor filter, live preview)
segment_panel         the Segment task panel (proposed points, accept/remove/add, live threshold)
smooth_segment_panel  the Smooth segment task panel (level slider for one segment, C0/C1 joins)
remove_knots_panel    the Remove knots task panel (count or tolerance, method, readout in a worker)
sketch_panel          the Sketch stroke task panel (draw strokes, levels per segment, commit)
recognise_controls    the Sketch stroke panel's lines-and-arcs output: inference tolerances, the constraint list, its worker
stroke_recorder       pen strokes in the 3D view (a Qt event filter on the viewport: every mouse and tablet sample; live line on a timer)
import_command        the Import strokes command's import: file dialog, one undo step, one line for a bad file
comb_panel            the Curvature comb task panel (preview, numbers, plot; creates / edits the comb object)
curvature_comb        the curvature comb overlay in the 3D view
curvature_plot        curvature against arc length (matplotlib, PNG bytes)
preview               the temporary curve in the 3D view (a Coin node, not in the document); overlay helpers
view_providers        view providers of the Smooth and Fit objects (icons, double-click to edit)
view_providers_more   view providers of the Segment, Smooth segment, Remove knots and Curvature comb objects
replace_edge_command  Replace edge: a Smooth / Remove knots result put back into its solid (the command's work, the view provider)
import_command        Import strokes: stroke and point files (CSV, JSON, JSON lines, .scap) as polylines or points

Saved documents name the view provider classes by module path
(``freecad_sketchwb.gui.view_providers.ViewProviderSmooth`` / ``ViewProviderFit``,
``freecad_sketchwb.gui.view_providers_more.ViewProviderSegment`` /
``ViewProviderSmoothSegment`` / ``ViewProviderRemoveKnots``): keep each class
importable at its path (a re-export left behind when one moves).
"""
