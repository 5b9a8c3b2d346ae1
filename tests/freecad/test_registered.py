"""Every FreeCAD test class of the registry, for pytest inside freecadcmd.

The classes live in :mod:`freecad_sketchwb.fctests` (the registry ``Init.py``
hands to ``freecadcmd -t``); pytest collects the unittest classes bound here,
all of them, by the registry's ``__all__``, so that nothing is listed twice.
Skipped under the venv's Python (no FreeCAD).
"""

import pytest

pytest.importorskip("FreeCAD", reason="FreeCAD is not importable here; scripts/test.sh runs this inside freecadcmd")

from freecad_sketchwb import fctests  # noqa: E402

globals().update({name: getattr(fctests, name) for name in fctests.__all__})
