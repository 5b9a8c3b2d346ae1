"""A wheel holds every module: build it, install it in a fresh venv, import everything.

Editable installs hide a package list that forgets a sub-package (the checkout
is on ``sys.path`` anyway), so this builds a real wheel with the venv's own
setuptools (no download), installs it without dependencies into a new venv
whose only other entry is the current venv's site-packages (numpy, scipy,
matplotlib, OCP), and imports every module that does not need FreeCAD from a
folder outside the checkout, checking that each one came from the fresh venv.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Modules that need FreeCAD (or its GUI) to import: every module that imports
#: FreeCAD, FreeCADGui, Part, Sketcher or PySide at module level, and the
#: packages whose ``__init__`` does.  Found from the source, not listed by hand.
FREECAD_NAMES = {"FreeCAD", "FreeCADGui", "Part", "Sketcher", "PySide", "pivy", "Draft"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[0] == "core":
        parts[0] = "sketchwb_core"
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imported_names(path: Path, module: str, top_level_only: bool) -> list[tuple[str, int]]:
    """Absolute names of what ``module`` (at ``path``) imports, with line numbers
    (``from pkg import name`` gives ``pkg`` and ``pkg.name``: it may be a module)."""
    tree = ast.parse(path.read_text())
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    found = []
    for node in nodes:
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                stem = ".".join(base + ([node.module] if node.module else []))
            else:
                stem = node.module or ""
            found.append((stem, node.lineno))
            found += [(f"{stem}.{a.name}", node.lineno) for a in node.names]
    return found


def source_modules() -> dict[str, Path]:
    """Every module of the two packages, by import name."""
    files = sorted((ROOT / "core").glob("**/*.py")) + sorted((ROOT / "freecad_sketchwb").glob("**/*.py"))
    return {_module_name(p): p for p in files if "__pycache__" not in p.parts}


def headless_modules() -> list[str]:
    """The modules that import without FreeCAD: those that import none of
    FREECAD_NAMES at module level, directly or through a project module (or a
    package above them) that does."""
    mods = source_modules()
    deps = {m: {n for n, _ in imported_names(p, m, top_level_only=True)} for m, p in mods.items()}
    needs = {m for m, names in deps.items() if {n.split(".")[0] for n in names} & FREECAD_NAMES}
    while True:
        more = {m for m in mods if m not in needs and (
            any(n in needs for n in deps[m]) or any(m.startswith(n + ".") for n in needs))}
        if not more:
            break
        needs |= more
    return sorted(set(mods) - needs)


def test_every_package_is_listed_for_the_wheel():
    """The static side: setup.py finds the packages; a folder without __init__ would be missed."""
    for folder in (ROOT / "freecad_sketchwb").glob("**/"):
        if folder.name == "__pycache__" or not any(folder.glob("*.py")):
            continue
        assert (folder / "__init__.py").is_file(), f"{folder} has modules but no __init__.py: the wheel would skip it"


@pytest.mark.slow
def test_wheel_in_a_fresh_venv_imports_every_headless_module(tmp_path):
    pytest.importorskip("setuptools", minversion="77", reason="the wheel build needs setuptools >= 77 in this venv")
    # build from a copy of the tracked files: setuptools writes build/ and *.egg-info
    # into the folder it builds, and a test leaves the checkout as it found it
    src = tmp_path / "src"
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.split()
    for rel in listed:
        if (ROOT / rel).is_file():
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, src / rel)
    dist = tmp_path / "dist"
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(dist), str(src)],
        capture_output=True, text=True, cwd=tmp_path, timeout=600,
    )
    assert build.returncode == 0, build.stderr[-3000:]
    (wheel,) = dist.glob("sketchwb-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    assert not any(n.startswith("core/") for n in names), "the wheel must not install a top-level 'core'"
    for mod, path in source_modules().items():
        member = mod.replace(".", "/") + ("/__init__.py" if path.name == "__init__.py" else ".py")
        assert member in names, f"{member} (from {path.relative_to(ROOT)}) is missing from the wheel"

    env = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env)
    py = env / "bin" / "python"
    site = Path(subprocess.check_output([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                        text=True).strip())
    # the wheel unpacked by pip of this venv into the fresh one (no index, no dependencies)
    inst = subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-index", "--target", str(site), str(wheel)],
        capture_output=True, text=True, timeout=600,
    )
    assert inst.returncode == 0, inst.stderr[-3000:]
    # dependencies (numpy, scipy, matplotlib, OCP) from this venv; its .pth files
    # (the editable sketchwb among them) are not processed from a path entry
    (site / "zz_dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")

    mods = headless_modules()
    probe = (
        "import importlib, json, sys\n"
        f"mods = {mods!r}\n"
        "out = {}\n"
        "for m in mods:\n"
        "    try:\n"
        "        out[m] = importlib.import_module(m).__file__\n"
        "    except ImportError as err:\n"
        "        out[m] = 'ImportError: ' + str(err)\n"
        "print(json.dumps(out))\n"
    )
    run = subprocess.run([str(py), "-c", probe], capture_output=True, text=True, cwd=tmp_path, timeout=300,
                         env={k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")})
    assert run.returncode == 0, run.stderr[-3000:]
    import json

    where = json.loads(run.stdout)
    bad = {m: f for m, f in where.items() if not str(f).startswith(str(site))}
    assert not bad, f"not imported from the fresh venv: {bad}"
    assert "sketchwb_core.smoothing" in where and "freecad_sketchwb.cli.main" in where

    # the console script: written by pip into --target/bin
    script = site / "bin" / "sketchwb"
    assert script.is_file(), "pip did not write the sketchwb console script"
    helped = subprocess.run([str(py), str(script), "--help"], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert helped.returncode == 0, helped.stderr[-3000:]
    for command in ("fit", "smooth", "segment", "remove-knots", "optimal-knots", "batch", "demo"):
        assert command in helped.stdout


# ------------------------------------------------------------ package.xml (the FreeCAD addon's metadata)
PKG_NS = {"p": "https://wiki.freecad.org/Package_Metadata"}
#: What a placeholder address or a stand-in domain looks like.
PLACEHOLDER = ("example", "invalid", "noreply", "localhost", "todo", "changeme", "your", "@test")


def _package_xml():
    import xml.etree.ElementTree as ET

    return ET.parse(ROOT / "package.xml").getroot()


def _command_menus() -> list[str]:
    """The MENU text of every class in gui/commands.py's COMMANDS tuple, read from the source (no FreeCAD)."""
    tree = ast.parse((ROOT / "freecad_sketchwb" / "gui" / "commands.py").read_text())
    menus: dict[str, str] = {}
    listed: list[str] = []
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            for stmt in node.body:
                if (isinstance(stmt, ast.Assign) and any(getattr(t, "id", "") == "MENU" for t in stmt.targets)
                        and isinstance(stmt.value, ast.Constant)):
                    menus[node.name] = stmt.value.value
        elif isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "COMMANDS" for t in node.targets):
            listed = [e.id for e in node.value.elts]
    assert listed, "gui/commands.py has no COMMANDS tuple"
    return [menus[name] for name in listed]


def test_package_xml_names_urls_people_and_every_command():
    import re

    root = _package_xml()
    get = lambda path: root.find(path, PKG_NS)  # noqa: E731
    urls = {u.get("type"): u for u in root.findall("p:url", PKG_NS)}
    assert {"repository", "bugtracker"} <= set(urls)
    repo = urls["repository"].text.strip()
    assert re.fullmatch(r"https://github\.com/[\w.-]+/[\w.-]+", repo), repo
    assert urls["repository"].get("branch")
    assert urls["bugtracker"].text.strip() == repo + "/issues"
    assert all(u.text.strip().startswith(repo) for u in urls.values())
    people = root.findall("p:maintainer", PKG_NS) + root.findall("p:author", PKG_NS)
    assert {p.tag.split("}")[1] for p in people} == {"maintainer", "author"}
    domains = set()
    for p in people:
        email = p.get("email", "")
        assert re.fullmatch(r"[\w.+-]+@[\w-]+(\.[\w-]+)+", email), email
        assert not any(word in email.lower() for word in PLACEHOLDER), email
        assert p.text and p.text.strip()
        domains.add(email.split("@")[1])
    assert len(domains) == 1, domains
    # the description names every command of the workbench, in toolbar order
    text = get("p:description").text
    menus = _command_menus()
    at = [text.find(m) for m in menus]
    assert all(i >= 0 for i in at), [m for m, i in zip(menus, at) if i < 0]
    assert at == sorted(at)
    wb = get("p:content/p:workbench")
    assert all(m in wb.find("p:description", PKG_NS).text for m in menus)
    # the rest of the record agrees with the project's other files
    version = re.search(r'^version\s*=\s*"([^"]+)"', (ROOT / "pyproject.toml").read_text(), re.M).group(1)
    pymin = re.search(r'^requires-python\s*=\s*">=([\d.]+)"', (ROOT / "pyproject.toml").read_text(), re.M).group(1)
    assert get("p:version").text == version and get("p:pythonmin").text == pymin
    assert get("p:license").text == "LGPL-2.1-or-later"
    assert get("p:freecadmin").text
    assert (ROOT / get("p:icon").text).is_file() and (ROOT / wb.find("p:icon", PKG_NS).text).is_file()
    assert wb.find("p:subdirectory", PKG_NS).text == "./"
    assert f"class {wb.find('p:classname', PKG_NS).text}(" in (ROOT / "InitGui.py").read_text()
    assert root.findall("p:tag", PKG_NS)


FREECAD_PROBE = """
import json
import FreeCAD as App
m = App.Metadata({path!r})
wb = m.Content["workbench"][0]
out = {{"name": m.Name, "version": m.Version, "urls": m.Urls, "maintainer": m.Maintainer, "author": m.Author,
       "license": m.License, "description": m.Description, "icon": m.Icon, "freecadmin": m.FreeCADMin,
       "supported": m.supportsCurrentFreeCAD(), "depend": [d["package"] for d in m.Depend],
       "workbench": {{"name": wb.Name, "classname": wb.Classname, "subdirectory": wb.Subdirectory, "icon": wb.Icon}}}}
try:  # the Addon Manager's own reading of the record, where FreeCAD ships it
    import Addon
    a = Addon.Addon("sketchwb", "", Addon.Addon.Status.NOT_INSTALLED, "main")
    a.load_metadata_file({path!r})
    out["addon_manager"] = {{"url": a.url, "branch": a.branch, "workbench": a.contains_workbench(),
                            "requires": sorted(a.requires), "version_ok": a.version_is_ok(a.metadata)}}
except ImportError:
    out["addon_manager"] = None
print("METADATA " + json.dumps(out))
"""


def test_freecad_reads_package_xml(tmp_path):
    """FreeCAD's own parser (``App.Metadata``) and the Addon Manager read the record without error."""
    import json

    freecadcmd = shutil.which("freecadcmd") or shutil.which("FreeCADCmd")
    if freecadcmd is None:
        pytest.skip("freecadcmd is not installed: FreeCAD's reading of package.xml is not checked here")
    script = tmp_path / "probe.py"
    script.write_text(FREECAD_PROBE.format(path=str(ROOT / "package.xml")))
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("XDG_", "FREECAD_", "PYTHON"))}
    env.update(HOME=str(home), XDG_DATA_HOME=str(home / ".local/share"), XDG_CONFIG_HOME=str(home / ".config"))
    run = subprocess.run([freecadcmd, str(script)], capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path)
    lines = [ln for ln in (run.stdout + run.stderr).splitlines() if ln.startswith("METADATA ")]
    assert lines, (run.stdout + run.stderr)[-3000:]
    meta = json.loads(lines[-1][len("METADATA "):])
    root = _package_xml()
    urls = {u.get("type"): u.text.strip() for u in root.findall("p:url", PKG_NS)}
    assert meta["name"] == "sketchwb" and meta["version"] == root.find("p:version", PKG_NS).text
    assert {u["type"]: u["location"] for u in meta["urls"]} == urls
    assert [m["email"] for m in meta["maintainer"]] == [root.find("p:maintainer", PKG_NS).get("email")]
    assert [a["email"] for a in meta["author"]] == [root.find("p:author", PKG_NS).get("email")]
    assert all(m in meta["description"] for m in _command_menus())
    assert meta["supported"] and meta["license"][0]["name"] == "LGPL-2.1-or-later"
    assert sorted(meta["depend"]) == ["numpy", "scipy"]
    assert meta["workbench"] == {"name": "Sketchwb", "classname": "SketchwbWorkbench", "subdirectory": "./",
                                 "icon": "icons/workbench.svg"}
    am = meta["addon_manager"]
    if am is not None:
        assert am["url"] == urls["repository"] and am["branch"] == "main"
        assert am["workbench"] and am["version_ok"] and {"numpy", "scipy"} <= set(am["requires"])
