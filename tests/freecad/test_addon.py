"""The addon as FreeCAD loads it: package.xml, icons, Init.py's test registration.

``freecadcmd -t`` is run in a subprocess with a temporary user folder whose
``Mod/sketchwb`` is a symbolic link to this repository (tests/gui/fc_env.sh,
the same set-up as the GUI test), so the real ~/.local/share/FreeCAD is not
touched.  Runs inside freecadcmd (scripts/test.sh); skipped under the venv.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

App = pytest.importorskip("FreeCAD", reason="FreeCAD is not importable here; scripts/test.sh runs this inside freecadcmd")

ROOT = Path(__file__).resolve().parents[2]
NS = {"p": "https://wiki.freecad.org/Package_Metadata"}
ICONS = ("workbench", "fit", "smooth", "info", "segment", "remove_knots")


def _version_of_pyproject() -> str:
    text = (ROOT / "pyproject.toml").read_text()
    m = re.search(r'^version\s*=\s*"([^"]+)"', text, re.M)
    assert m, "pyproject.toml has no version"
    return m.group(1)


def test_package_xml_is_complete_and_parsed_by_freecad():
    from freecad_sketchwb import __version__

    root = ET.parse(ROOT / "package.xml").getroot()
    get = lambda path: root.find(path, NS)  # noqa: E731
    assert get("p:name").text == "sketchwb"
    assert get("p:version").text == __version__ == _version_of_pyproject()
    assert get("p:license").text == "LGPL-2.1-or-later"
    assert get("p:description").text.strip()
    assert get("p:freecadmin").text == "0.20.0"
    deps = sorted(d.text for d in root.findall("p:depend", NS) if d.get("type") == "python")
    assert deps == ["numpy", "scipy"]
    wb = get("p:content/p:workbench")
    assert wb.find("p:classname", NS).text == "SketchwbWorkbench"
    assert wb.find("p:subdirectory", NS).text == "./"
    assert (ROOT / get("p:icon").text).is_file()
    meta = App.Metadata(str(ROOT / "package.xml"))  # FreeCAD's own parser
    assert meta.Name == "sketchwb" and meta.Version == __version__
    assert meta.supportsCurrentFreeCAD()
    assert meta.Content["workbench"][0].Classname == "SketchwbWorkbench"


@pytest.mark.parametrize("name", ICONS)
def test_icons_are_svg(name):
    from freecad_sketchwb.gui.resources import icon_path

    path = icon_path(name)
    root = ET.parse(path).getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    assert root.get("viewBox") == "0 0 64 64"


def test_workbench_class_is_the_one_package_xml_names():
    text = (ROOT / "InitGui.py").read_text()
    assert "class SketchwbWorkbench(FreeCADGui.Workbench)" in text
    assert "FreeCADGui.addWorkbench(SketchwbWorkbench())" in text
    # start-up stays light: nothing numeric imported at the top level of either file
    for f in ("Init.py", "InitGui.py"):
        top = [ln for ln in (ROOT / f).read_text().splitlines() if ln.startswith(("import ", "from "))]
        assert all(not re.search(r"numpy|scipy|core|freecad_sketchwb", ln) for ln in top), (f, top)


@pytest.mark.slow
def test_freecadcmd_t_runs_the_registered_tests(tmp_path):
    """Install the addon in a temporary user folder and run ``freecadcmd -t``."""
    env_script = ROOT / "tests" / "gui" / "fc_env.sh"
    cmd = f'. "{env_script}" "{tmp_path}" && freecadcmd -t freecad_sketchwb.fctests.TestAddon'
    env = {k: v for k, v in os.environ.items() if not k.startswith(("XDG_", "FREECAD_"))}
    env["SKETCHWB_ROOT"] = str(ROOT)
    proc = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=300, env=env)
    out = proc.stdout + proc.stderr
    sys.stdout.write(out[-3000:])
    assert proc.returncode == 0, out[-3000:]
    assert re.search(r"Ran 4 tests", out), out[-3000:]
    assert re.search(r"^OK", out, re.M), out[-3000:]
