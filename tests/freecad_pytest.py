"""Run pytest inside FreeCAD's own interpreter (``freecadcmd tests/freecad_pytest.py``).

freecadcmd passes no arguments to a script and does not return its exit
status, so the pytest arguments come in ``$SKETCHWB_PYTEST_ARGS`` (split on
spaces) and the exit code goes to the file named by ``$SKETCHWB_RESULT``.
"""

import os
import sys

root = os.environ.get("SKETCHWB_ROOT") or os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
os.chdir(root)
if root not in sys.path:
    sys.path.insert(0, root)
code = 99
try:
    import pytest

    args = os.environ.get("SKETCHWB_PYTEST_ARGS", "tests/core").split()
    code = int(pytest.main(["-q", "-p", "no:cacheprovider", "--rootdir", root] + args))
except ImportError as err:
    print(f"cannot run pytest under FreeCAD's Python: {err} (Debian: apt-get install python3-pytest python3-hypothesis)")
    code = 98
finally:
    result = os.environ.get("SKETCHWB_RESULT")
    if result:
        with open(result, "w") as f:
            f.write(f"{code}\n")
