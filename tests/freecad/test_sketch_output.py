"""FreeCAD tests of the sketching output and the curvature comb (pytest inside freecadcmd).

The test classes live in :mod:`freecad_sketchwb.fc_tests_sketch`; under the venv's
Python (no FreeCAD) the module is skipped.
"""

import pytest

pytest.importorskip("FreeCAD", reason="FreeCAD is not importable here; scripts/test.sh runs this inside freecadcmd")

from freecad_sketchwb.fc_tests_sketch import TestCurvatureCombEdges, TestPartDesign, TestSketcherOutput  # noqa: E402,F401
