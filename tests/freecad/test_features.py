"""FreeCAD tests of the Part bridge, sources and feature objects (pytest inside freecadcmd).

The test classes live in :mod:`freecad_sketchwb.fc_tests`, so that
``freecadcmd -t freecad_sketchwb.fc_tests`` runs the same tests; pytest
collects the unittest classes imported here.  Under the venv's Python (no
FreeCAD) the module is skipped.
"""

import pytest

pytest.importorskip("FreeCAD", reason="FreeCAD is not importable here; scripts/test.sh runs this inside freecadcmd")

from freecad_sketchwb.fc_tests import (  # noqa: E402,F401
    TestFitFeature,
    TestInfo,
    TestPartBridge,
    TestSmoothFeature,
    TestSmoothSession,
    TestSources,
)
