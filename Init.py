# sketchwb: FreeCAD start-up, console and GUI alike.
#
# FreeCAD executes this file in a namespace of its own at every start, so it
# stays light: no numpy, scipy or sketchwb core imports here.  It registers
# the FreeCAD-side tests: `freecadcmd -t freecad_sketchwb.fc_tests` runs them
# (and the Test workbench lists them).
import FreeCAD

if hasattr(FreeCAD, "__unit_test__"):
    if "freecad_sketchwb.fc_tests" not in FreeCAD.__unit_test__:
        FreeCAD.__unit_test__ += ["freecad_sketchwb.fc_tests"]
else:  # pragma: no cover - FreeCAD always defines it
    FreeCAD.__unit_test__ = ["freecad_sketchwb.fc_tests"]
