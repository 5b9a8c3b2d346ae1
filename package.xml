<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>sketchwb</name>
  <description>Turn rough curves into clean CAD curves, after L. Chieppa's thesis on multiresolution curves (2009). Commands: Fit (one B-spline through points, a polyline or a wire), Smooth (a real multiresolution level with a live preview, ends kept as chosen), Segment (cut a curve at its feature points, kept or dropped in a list), Smooth segment (one segment smoothed while its joins stay C0 or C1), Remove knots (by count or tolerance, with the certified deviation), Info (poles, knots, degree, deviation from the source), Sketch stroke (freehand strokes fitted into Sketcher B-splines or Part wires) and Curvature comb (a comb and a curvature plot of the selected edges).</description>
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
      <description>Fit, smooth, segment and fair B-spline curves: Fit, Smooth, Segment, Smooth segment, Remove knots, Info, Sketch stroke, Curvature comb.</description>
      <classname>SketchwbWorkbench</classname>
      <subdirectory>./</subdirectory>
      <icon>icons/workbench.svg</icon>
      <freecadmin>0.20.0</freecadmin>
      <tag>curves</tag>
    </workbench>
  </content>
</package>
