# sketchwb: FreeCAD start-up, console and GUI alike.
#
# FreeCAD executes this file in a namespace of its own at every start, so it
# stays light: no numpy, scipy or sketchwb core imports here.  It registers
# the FreeCAD-side tests: `freecadcmd -t freecad_sketchwb.fctests` runs them
# (and the Test workbench lists them).
import FreeCAD

if "freecad_sketchwb.fctests" not in getattr(FreeCAD, "__unit_test__", []):
    FreeCAD.__unit_test__ = list(getattr(FreeCAD, "__unit_test__", [])) + ["freecad_sketchwb.fctests"]

# File > Import / Open of pen stroke files (the module is imported only when such a file is opened).
FreeCAD.addImportType("Sketchwb pen strokes (*.jsonl *.scap)", "freecad_sketchwb.features.import_points")
