"""The Examples sections of the knot modules run, and say what they show.

Each module's docstrings are run by :mod:`doctest` (under numpy 1 and 2 alike:
the examples print Python numbers, not numpy scalars), and the public entry
points must carry an Examples section with at least one example.
"""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = [
    "sketchwb_core.knot_removal",
    "sketchwb_core.refit",
    "sketchwb_core.optimal_knots",
    "sketchwb_core.distance_certified",
    "sketchwb_core.knot_insertion",
    "sketchwb_core.tiller",
    "sketchwb_core.l1_error",
    "sketchwb_core.l1_linear",
    "sketchwb_core.real_function",
    "sketchwb_core.expr",
]

ENTRY_POINTS = {
    "sketchwb_core.knot_removal": ["remove_knots", "remove_knot"],
    "sketchwb_core.refit": ["lsq_refit", "minimax_refit", "move_knots"],
    "sketchwb_core.tiller": [
        "interior_knots", "rational_tolerance", "removal_step", "removal_bound", "removal_bounds",
        "remove_knot", "remove_knots_bounded",
    ],
    "sketchwb_core.optimal_knots": [
        "optimal_knots", "curve_knots", "optimal_cubic", "optimal_removal", "remove_knot_optimal",
    ],
    "sketchwb_core.distance_certified": ["parametric_bound", "refined_hausdorff_distance", "certified_deviation"],
    "sketchwb_core.knot_insertion": ["insert_knot"],
}


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name, globs=dict(vars(module))):
        runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"


@pytest.mark.parametrize("name, function", [(m, f) for m, fs in ENTRY_POINTS.items() for f in fs])
def test_entry_points_have_numpydoc_sections_and_examples(name, function):
    obj = getattr(importlib.import_module(name), function)
    doc = obj.__doc__ or ""
    for section in ("Parameters", "Returns", "Examples"):
        assert f"\n    {section}\n    {'-' * len(section)}\n" in doc, f"{name}.{function} has no {section} section"
    assert "thesis" in doc.lower(), f"{name}.{function} does not cite the thesis section"
    tests = doctest.DocTestFinder().find(obj, function, globs={})
    assert tests and tests[0].examples, f"{name}.{function} has no runnable example"
