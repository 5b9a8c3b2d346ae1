"""sketchwb's numerical core: numpy and scipy only (no FreeCAD, no OCP).

Modules
-------
bspline     the curve value type :class:`BSplineCurve` and its JSON form
fitting     least-squares stroke fitting onto a multiresolution level
filterbank  the endpoint-interpolating cubic B-spline wavelet filter bank
multires    every level, fractional levels, C0/C1/C2 end constraints, sweep edits
smoothing   smoothing of any curve, the tremor filter
slider      display points at any real level, for interactive sliders
segmentation feature points (thesis 4.6 and a multiscale default)
splitting   exact splitting at feature points, per-segment smoothing with C0/C1 joins
knot_insertion, tiller, knot_removal  knot insertion, Tiller's removal, tolerance-driven reduction
deviation, curve_distance  sampled and refined distances between curves
expr, real_function, l1_error, l1_linear, optimal_knots  safe formulas; L1-best linear splines with optimal knots (thesis 2.2-2.5)
points_io   reading points, strokes and curves
"""

from .bspline import BSplineCurve, CurveError

__all__ = ["BSplineCurve", "CurveError"]
