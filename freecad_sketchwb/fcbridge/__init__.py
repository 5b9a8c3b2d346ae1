"""The FreeCAD bridge: core curves into and out of FreeCAD's Part and Sketcher.

Importing this package imports nothing; each module imports FreeCAD itself,
so import the module you need:

* :mod:`.curves` - Part curves <-> core
  :class:`~sketchwb_core.bspline.BSplineCurve`: ``Part.BSplineCurve`` both
  ways exactly (:func:`~.curves.to_geometry`, :func:`~.curves.from_geometry`,
  :func:`~.curves.to_edge`), the core curve of any ``Part.Edge``
  (:func:`~.curves.convert_edge` -> :class:`~.curves.EdgeConversion`: exact
  for B-splines, Bezier curves, lines and conics, approximated within a stated
  tolerance otherwise), and chains of edges joined into one curve
  (:func:`~.curves.convert_edges`).  The only module that converts curves
  between the core and Part.
* :mod:`.sketcher` - Sketcher output: sketched strokes into a Sketcher sketch
  (one B-spline geometry per segment, coincident and tangent constraints at
  the joins, attachment to a planar face, Part Design bodies) or into Part
  wires (:func:`~.sketcher.make_sketch`, :func:`~.sketcher.make_part_wires`).
* :mod:`.sketch_primitives` - recognised lines, arcs, circles and free curves
  of a stroke as Sketcher geometry with their constraints.
* :mod:`.periodic` - periodic core curves <-> periodic ``Part.BSplineCurve``
  (exact both ways), closed edge chains as closed sources.
* :mod:`.replace_edge` - an edge of a shape put back on a new curve with
  Part's API: curves on the faces, tolerances, checks naming the face.
"""

__all__ = []
