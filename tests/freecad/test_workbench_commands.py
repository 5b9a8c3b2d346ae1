"""FreeCAD tests of the Segment, Smooth segment and Remove knots objects (pytest inside freecadcmd).

The test classes live in :mod:`freecad_sketchwb.fc_tests_workbench` (so
``freecadcmd -t freecad_sketchwb.fc_tests`` runs them too); skipped without FreeCAD.
"""

import pytest

pytest.importorskip("FreeCAD", reason="FreeCAD is not importable here; scripts/test.sh runs this inside freecadcmd")

from freecad_sketchwb.fc_tests_workbench import (  # noqa: E402,F401
    TestGuiPackageDoc,
    TestInfoOnResults,
    TestNewFeatureViewProvider,
    TestRemovalCache,
    TestRemoveKnotsFeature,
    TestSavedBeforeViewProviderChange,
    TestSegmentFeature,
    TestSegmentUserPoints,
    TestSmoothSegmentFeature,
)
