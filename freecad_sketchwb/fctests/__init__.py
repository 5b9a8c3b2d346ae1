"""The FreeCAD-side tests of sketchwb, registered in ``Init.py``.

Run inside FreeCAD with the addon installed (a ``Mod/sketchwb`` link to the
repository, as ``tests/gui/fc_env.sh`` makes one)::

    freecadcmd -t freecad_sketchwb.fctests

or through pytest inside freecadcmd (``scripts/test.sh``, with
``tests/freecad_pytest.py``): ``tests/freecad/test_registered.py`` binds every class of ``__all__``.
This module is the registry (as FreeCAD's Draft keeps ``TestDraft.py`` over
``drafttests/``): every test class is imported here by name, so adding a test
module means adding it below.

Modules
-------
common                test curves, oracles (OCC's evaluation, ``distToShape``), a document per test
test_features         the Part bridge, the sources, Fit, Smooth and Info, the addon face
test_sketch           Sketcher output, Part Design, curvature combs of edges
test_sketch_primitives  recognised strokes in Sketcher: lines, arcs, circles, constraints, Pad
test_periodic         periodic curves as periodic Part B-splines, closed wires smoothed without a seam
test_workbench        Segment, Smooth segment, Remove knots, Info on results, the knot-removal cache
test_comb             the Curvature comb object, its numbers, Info's fairness lines
test_properties_import  bad property values (one line, object kept), Segment in degrees, stroke import
test_rebuild_feature  Remove knots by rebuild: fewest poles on equal spans, its Degree, old documents
test_replace_edge     Replace edge: a new curve put back into its solid (Part level, document object)
test_saved_documents  documents saved by earlier versions (``tests/freecad/data``) open and recompute
test_smooth_tolerance  Smooth in tolerance mode, G1 / G2 ends, matched neighbour edges
test_tolerance_fit    Fit and Smooth segment in tolerance mode (fewest poles within the tolerance), degree

Oracles are independent of the code under test: OpenCASCADE's own evaluation
(``Part.BSplineCurve.value``, ``distToShape``) against the core's scipy
evaluation, exact identities, and geometry known in closed form.
"""

import sys

#: Modules loaded when FreeCAD had started (this package is imported after
#: start-up by ``freecadcmd -t``): the addon must not have pulled in its numerics there.
STARTUP_MODULES = frozenset(sys.modules)

from .test_features import (  # noqa: E402
    TestAddon,
    TestFitFeature,
    TestInfo,
    TestPartBridge,
    TestSmoothFeature,
    TestSmoothSession,
    TestSources,
)
from .test_sketch import (  # noqa: E402
    TestCurvatureCombEdges,
    TestPartDesign,
    TestSketcherOutput,
)
from .test_sketch_primitives import TestPrimitiveSketch  # noqa: E402
from .test_periodic import TestClosedFit, TestClosedSmooth, TestPeriodicBridge  # noqa: E402
from .test_workbench import (  # noqa: E402
    TestGuiCommands,
    TestGuiPackageDoc,
    TestInfoOnResults,
    TestNewFeatureViewProvider,
    TestRemovalCache,
    TestRemoveKnotsFeature,
    TestSegmentFeature,
    TestSegmentUserPoints,
    TestSmoothSegmentFeature,
)
from .test_comb import TestCombInfo, TestCombObject  # noqa: E402
from .test_properties_import import (  # noqa: E402
    TestBadPropertyValues,
    TestImportPoints,
    TestRemoveKnotsMode,
    TestSegmentCornerAngle,
)
from .test_rebuild_feature import TestRebuildFeature, TestRebuildOldDocument  # noqa: E402
from .test_replace_edge import TestReplaceEdgeFeature, TestReplaceEdgePart  # noqa: E402
from .test_saved_documents import (  # noqa: E402
    TestSavedBeforeViewProviderChange,
    TestSavedV010AllFeatures,
)
from .test_smooth_tolerance import TestSmoothTolerance  # noqa: E402
from .test_tolerance_fit import TestFitToleranceMode, TestSmoothSegmentToleranceMode  # noqa: E402

__all__ = [
    "TestAddon",
    "TestBadPropertyValues",
    "TestCombInfo",
    "TestCombObject",
    "TestCurvatureCombEdges",
    "TestFitFeature",
    "TestFitToleranceMode",
    "TestGuiCommands",
    "TestGuiPackageDoc",
    "TestImportPoints",
    "TestInfo",
    "TestInfoOnResults",
    "TestNewFeatureViewProvider",
    "TestPartBridge",
    "TestPartDesign",
    "TestPeriodicBridge",
    "TestClosedFit",
    "TestClosedSmooth",
    "TestPrimitiveSketch",
    "TestRebuildFeature",
    "TestRebuildOldDocument",
    "TestRemovalCache",
    "TestRemoveKnotsFeature",
    "TestRemoveKnotsMode",
    "TestReplaceEdgeFeature",
    "TestReplaceEdgePart",
    "TestSavedBeforeViewProviderChange",
    "TestSavedV010AllFeatures",
    "TestSegmentCornerAngle",
    "TestSegmentFeature",
    "TestSegmentUserPoints",
    "TestSketcherOutput",
    "TestSmoothFeature",
    "TestSmoothSegmentFeature",
    "TestSmoothSegmentToleranceMode",
    "TestSmoothSession",
    "TestSmoothTolerance",
    "TestSources",
]
