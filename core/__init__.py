"""sketchwb's numerical core: numpy and scipy only (no FreeCAD, no OCP).

Modules
-------
bspline     the curve value type :class:`BSplineCurve` and its JSON form
fitting     least-squares stroke fitting onto a multiresolution level (any degree 3 to 7)
fit_tolerance, segment_tolerance  the fewest poles within a tolerance: stroke fits, one segment of a chain
filterbank  the endpoint-interpolating cubic B-spline wavelet filter bank
multires    every level, fractional levels, C0/C1/C2 end constraints, sweep edits
end_conditions  G1/G2 ends (tangent lengths free) and ends matched to a neighbour curve
periodic, periodic_smoothing, periodic_fitting  periodic cubic curves, their multiresolution, closed smoothing and closed-stroke fitting
smoothing   smoothing of any curve, the tremor filter
slider      display points at any real level, for interactive sliders
segmentation feature points (thesis 4.6 and a multiscale default)
splitting   exact splitting at feature points, per-segment smoothing with C0/C1 joins
knot_insertion, tiller, knot_removal, knot_removal_local  knot insertion, Tiller's removal, tolerance-driven reduction (its near-linear local form)
refit       poles on given knots: L2 and minimax (Lawson) refits, knot moving, the in-loop deviation check
rebuild     rebuild to a tolerance: the fewest poles on equal knot spans (degree 3 to 7) within it, certified
distance_estimate   sampled estimates of the distance between curves (fast, may fall short)
distance_certified  certified upper bounds and refined values of that distance
expr, real_function, l1_error, l1_linear, optimal_knots  safe formulas; L1-best linear splines with optimal knots (thesis 2.2-2.5)
points_io   reading points, strokes and curves
primitives, sketch_constraints, stroke_sketch  lines, arcs, circles and free curves of a stroke, their constraints
primitive_maps  rigid maps of those primitives into another plane frame
curvature, curvature_polynomials, fairness  curvature, combs, and the fairness report (extrema, joins, jumps)
checks      checked numbers (levels, tolerances, thresholds) with one wording of their errors
budget      time budgets and progress reports of long computations (best result so far when time runs out)
atomic_write safe output files: refused special files, unique temp file, fsync, atomic rename
"""

from .bspline import BSplineCurve, CurveError

__all__ = ["BSplineCurve", "CurveError"]
