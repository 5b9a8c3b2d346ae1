<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>sketchwb</name>
  <description>Turn rough curves into clean CAD curves: fit strokes, points and polylines with one B-spline, smooth any curve at a real multiresolution level with C0/C1 ends and a live preview (after L. Chieppa's thesis, 2009).</description>
  <version>0.1.0</version>
  <maintainer email="sketchwb@users.noreply.invalid">sketchwb developers</maintainer>
  <license>LGPL-2.1-or-later</license>
  <icon>icons/workbench.svg</icon>
  <freecadmin>0.20.0</freecadmin>
  <depend type="python">numpy</depend>
  <depend type="python">scipy</depend>
  <tag>curves</tag>
  <tag>B-spline</tag>
  <tag>smoothing</tag>
  <tag>sketching</tag>
  <content>
    <workbench>
      <name>Sketchwb</name>
      <description>Fit, smooth and inspect B-spline curves.</description>
      <classname>SketchwbWorkbench</classname>
      <subdirectory>./</subdirectory>
      <icon>icons/workbench.svg</icon>
      <freecadmin>0.20.0</freecadmin>
    </workbench>
  </content>
</package>
