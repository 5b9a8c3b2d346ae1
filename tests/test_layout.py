"""The layering, checked from the source: who may import what, no import loops, no history notes.

* ``core/`` imports numpy, scipy and the standard library only (no FreeCAD, no OCP),
  and each of its modules relatively: it works under any package name.
* Nothing outside ``core/`` imports it as ``core``: only as ``sketchwb_core``, the
  unique name (``sketchwb_core.py``), so a foreign ``core`` on ``sys.path`` (another
  addon's, another distribution's) can never be picked up.
* No import loop: none among module-level imports of the project's modules, and
  none at all inside ``core/`` (function-level imports included: a loop hidden in a
  function is still a loop); and every module that needs no FreeCAD imports on its
  own in a fresh interpreter (``importlib``), which is where a loop would break.
* No comments that tell the build history ("issue 5", "not yet") in code.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from test_packaging import ROOT, headless_modules, imported_names, source_modules

CORE_ALLOWED = {"numpy", "scipy", "__future__"} | set(sys.stdlib_module_names)


def _project_py_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files", "-co", "--exclude-standard", "*.py"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout.split()
    return [ROOT / p for p in out if (ROOT / p).is_file()]


def test_core_imports_only_numpy_scipy_and_the_standard_library():
    for mod, path in source_modules().items():
        if not mod.startswith("sketchwb_core"):
            continue
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                tops = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                tops = [node.module.split(".")[0]]
            else:
                continue
            bad = [t for t in tops if t not in CORE_ALLOWED]
            assert not bad, f"{path.relative_to(ROOT)}:{node.lineno} imports {bad}: core/ is numpy and scipy only"


def test_nothing_imports_the_core_by_its_folder_name():
    pattern = re.compile(r"^\s*(from\s+core(\.|\s)|import\s+core\b)", re.M)
    for path in _project_py_files():
        if path.parent == ROOT / "core":
            continue
        for m in pattern.finditer(path.read_text()):
            line = path.read_text()[: m.start()].count("\n") + 1
            pytest.fail(f"{path.relative_to(ROOT)}:{line} imports 'core': use 'sketchwb_core' (see sketchwb_core.py)")


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module, or a self-import (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1 or v in graph.get(v, ()):
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _graph(top_level_only: bool, prefix: str = "") -> dict[str, set[str]]:
    mods = source_modules()
    graph: dict[str, set[str]] = {}
    for mod, path in mods.items():
        if not mod.startswith(prefix):
            continue
        deps = set()
        for name, _ in imported_names(path, mod, top_level_only):
            # a package's import of its own sub-modules is how packages re-export: not a loop
            if name in mods and name != mod and not name.startswith(mod + "."):
                deps.add(name)
        graph[mod] = deps
    return graph


def test_no_import_loop_among_module_level_imports():
    assert _cycles(_graph(top_level_only=True)) == []


def test_no_import_loop_in_the_core_not_even_inside_functions():
    assert _cycles(_graph(top_level_only=False, prefix="sketchwb_core")) == []


@pytest.mark.slow
def test_every_headless_module_imports_alone_in_a_fresh_interpreter():
    mods = headless_modules()
    assert len(mods) > 40
    probe = "import importlib, sys; importlib.import_module(sys.argv[1])"
    failed = {}
    for m in mods:
        r = subprocess.run([sys.executable, "-c", probe, m], cwd=ROOT, capture_output=True, text=True, timeout=120)
        if r.returncode:
            failed[m] = r.stderr.strip().splitlines()[-1:]
    assert not failed, failed


#: What a note about the build history looks like: "(issue 5)", "not available yet",
#: "until core.x exists", "later commands slot in" (a loop "not yet converged" is fine).
HISTORY = re.compile(r"\b[Ii]ssues?\s*#?\d+|\bnot (available|there|implemented) yet\b|\bdoes not exist yet\b"
                     r"|\buntil [\w.`]+ exists?\b|\bslot in as\b|\blater (commands|modules|features) \w+ in\b")


def test_no_comments_telling_the_build_history():
    hits = []
    for path in _project_py_files():
        if path == Path(__file__):
            continue
        for k, line in enumerate(path.read_text().splitlines(), 1):
            if HISTORY.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert not hits, "\n".join(hits)


def test_the_thesis_map_names_what_exists():
    """docs/thesis_map.md: every module and function it names can be imported."""
    import importlib

    rows = [ln for ln in (ROOT / "docs" / "thesis_map.md").read_text().splitlines() if ln.startswith("| ")]
    checked = 0
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        modules = [m for m in re.findall(r"`(sketchwb_core\.\w+)", " ".join(cells)) if m]
        if not modules:
            continue
        mods = [importlib.import_module(m) for m in dict.fromkeys(modules)]
        names = re.findall(r"`([A-Za-z_][\w.]*)(?:\([^`]*\))?`", cells[-1])
        for name in names:
            if name.startswith("sketchwb_core."):
                continue
            head, *rest = name.split(".")
            owner = next((m for m in mods if hasattr(m, head)), None)
            assert owner is not None, f"thesis map: {name} is in none of {[m.__name__ for m in mods]}"
            obj = getattr(owner, head)
            for part in rest:
                assert hasattr(obj, part), f"thesis map: {name}: {head} has no {part}"
                obj = getattr(obj, part)
            checked += 1
    assert checked > 40
