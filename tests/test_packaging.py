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
