"""The workbench's operations, headless: usable from freecadcmd, macros and tests.

Per feature (after FreeCAD's Draft): a ``make_x()`` function that creates the
document object, and the object's proxy class.  View providers, commands and
task panels live in :mod:`freecad_sketchwb.gui`, imported only with the GUI.

Modules
-------
base     property helpers, the version stamp, the proxy base class
sources  selected edges, wires, vertices -> one core curve or points
fit      ``make_fit``: points, a polyline or a wire -> one B-spline (FitFeature)
smooth   ``make_smooth``: a curve at a real multiresolution level (SmoothFeature)
info     poles, knots, degree and deviation of a curve, as text
segment  ``make_segment``: a curve cut at its accepted feature points, one edge a segment (SegmentFeature)
smooth_segment  ``make_smooth_segment``: one segment of a chain smoothed, joins C0/C1 (SmoothSegmentFeature)
remove_knots    ``make_remove_knots``: fewer knots by count or tolerance (RemoveKnotsFeature)
comb            ``make_comb``: the curvature comb of edges, teeth and envelope, curvature numbers (CombFeature)
replace_edge    ``make_replace_edge``: a shape with one edge on a new curve, checked (ReplaceEdgeFeature)
import_points   ``make_imported_points``: stroke and point files as polylines or vertices
import_points   ``make_imported_points``, ``import_file``: stroke and point files as polylines or vertices (Part::Feature)

Saved documents name the proxy classes by module path
(``freecad_sketchwb.features.smooth.SmoothFeature``,
``freecad_sketchwb.features.fit.FitFeature``, ``...segment.SegmentFeature``,
``...smooth_segment.SmoothSegmentFeature``, ``...remove_knots.RemoveKnotsFeature``,
``...comb.CombFeature``, ``...replace_edge.ReplaceEdgeFeature``): keep these paths, or leave an
alias behind when a class moves.  Nothing here imports numpy at package import.
"""
