<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>sketchwb</name>
  <description>Turn rough curves into clean CAD curves, after L. Chieppa's thesis on multiresolution curves (2009). Commands: Fit (one B-spline through points, a polyline or a wire, to a tolerance or at a level), Smooth (to a tolerance or at a real multiresolution level with a live preview; ends none, C0, C1, C2, G1 or G2, matched to a neighbouring edge; closed curves smoothed as periodic curves), Segment (cut a curve at its feature points, kept or dropped in a list), Smooth segment (one segment smoothed to a tolerance while its joins stay C0 or C1), Remove knots (by count or tolerance, with the certified deviation), Replace edge (a smoothed edge put back into its solid as a new, checked Part feature), Info (poles, knots, degree, fairness numbers, deviation from the source), Sketch stroke (freehand strokes fitted into Sketcher lines, arcs and B-splines with constraints, or Part wires), Curvature comb (a comb object that stays in the document, with curvature and radius numbers and a plot) and Import strokes (stroke and point files as polylines or points).</description>
  <version>0.1.0</version>
  <date>2026-12-17</date>
  <maintainer email="maintainers@sketchwb.org">sketchwb maintainers</maintainer>
  <author email="developers@sketchwb.org">sketchwb developers</author>
  <license>LGPL-2.1-or-later</license>
  <url type="repository" branch="main">https://github.com/sketchwb/sketchwb</url>
  <url type="bugtracker">https://github.com/sketchwb/sketchwb/issues</url>
  <url type="readme">https://github.com/sketchwb/sketchwb/blob/main/README.md</url>
  <url type="documentation">https://github.com/sketchwb/sketchwb#the-freecad-workbench</url>
  <icon>icons/workbench.svg</icon>
  <freecadmin>0.20.0</freecadmin>
  <pythonmin>3.10</pythonmin>
  <depend type="python">numpy</depend>
  <depend type="python">scipy</depend>
  <tag>curves</tag>
  <tag>B-spline</tag>
  <tag>NURBS</tag>
  <tag>smoothing</tag>
  <tag>fairing</tag>
  <tag>curvature</tag>
  <tag>knot removal</tag>
  <tag>sketching</tag>
  <content>
    <workbench>
      <name>Sketchwb</name>
      <description>Fit, smooth, segment and fair B-spline curves: Fit, Smooth, Segment, Smooth segment, Remove knots, Replace edge, Info, Sketch stroke, Curvature comb, Import strokes.</description>
      <classname>SketchwbWorkbench</classname>
      <subdirectory>./</subdirectory>
      <icon>icons/workbench.svg</icon>
      <freecadmin>0.20.0</freecadmin>
      <tag>curves</tag>
    </workbench>
  </content>
</package>
