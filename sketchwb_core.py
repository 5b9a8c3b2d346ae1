"""The numerical core (the ``core/`` folder) under its unique import name.

Code outside ``core/`` imports it only as :mod:`sketchwb_core`, never as ``core``:
other packages and FreeCAD addons use that short name too, and whichever comes
first on ``sys.path`` would win.  An installed sketchwb (a wheel) ships the
folder as the package ``sketchwb_core`` itself; in a checkout (the FreeCAD
addon folder, the tests, ``pip install -e``) this module stands in for it: it
loads ``core/__init__.py`` as the package ``sketchwb_core``, whose submodules
(``sketchwb_core.fitting``, ...) then come from ``core/`` too.  The core's own
modules import each other relatively, so they work under either name.
"""

import importlib.util
import os
import sys

_folder = os.path.join(os.path.dirname(os.path.abspath(__file__)), "core")
_spec = importlib.util.spec_from_file_location(
    __name__, os.path.join(_folder, "__init__.py"), submodule_search_locations=[_folder]
)
_package = importlib.util.module_from_spec(_spec)
sys.modules[__name__] = _package
_spec.loader.exec_module(_package)
