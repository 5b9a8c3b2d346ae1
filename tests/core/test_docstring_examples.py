"""The Examples sections of the numeric core's public entry points run as written (doctest)."""

from __future__ import annotations

import doctest
import importlib

import pytest

#: Modules whose docstring examples are checked here (the CAD edge API's are in tests/cad).
MODULES = [
    "sketchwb_core.curvature",
    "sketchwb_core.distance_estimate",
    "sketchwb_core.end_conditions",
    "sketchwb_core.fit_tolerance",
    "sketchwb_core.fitting",
    "sketchwb_core.multires",
    "sketchwb_core.periodic",
    "sketchwb_core.periodic_fitting",
    "sketchwb_core.periodic_smoothing",
    "sketchwb_core.segment_tolerance",
    "sketchwb_core.segmentation",
    "sketchwb_core.smoothing",
    "sketchwb_core.splitting",
]

#: Entry points that must carry a runnable example.
WITH_EXAMPLES = [
    "sketchwb_core.fitting.fit_stroke",
    "sketchwb_core.smoothing.smooth",
    "sketchwb_core.smoothing.smooth_to_tolerance",
    "sketchwb_core.smoothing.default_tolerance",
    "sketchwb_core.end_conditions.match_end",
    "sketchwb_core.smoothing.tremor_filter",
    "sketchwb_core.smoothing.resolve_level",
    "sketchwb_core.multires.to_uniform_level",
    "sketchwb_core.multires.Multiresolution",
    "sketchwb_core.multires.Multiresolution.of_curve",
    "sketchwb_core.segmentation.segment",
    "sketchwb_core.splitting.split_curve",
    "sketchwb_core.splitting.smooth_segment",
    "sketchwb_core.curvature.curvature_vector",
    "sketchwb_core.curvature.curvature",
    "sketchwb_core.curvature.signed_curvature",
    "sketchwb_core.curvature.arc_length",
    "sketchwb_core.curvature.comb",
    "sketchwb_core.curvature.extent",
    "sketchwb_core.curvature.auto_scale",
    "sketchwb_core.distance_estimate.GridDistanceEstimate",
]


def run_doctests(module) -> doctest.TestResults:
    """Run every example of ``module``; failures are reported in the assertion message."""
    finder = doctest.DocTestFinder()
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    out: list[str] = []
    for test in finder.find(module, module.__name__):
        runner.run(test, out=out.append)
    failed, attempted = runner.summarize(verbose=False)
    assert failed == 0, "".join(out)
    return doctest.TestResults(failed, attempted)


@pytest.mark.parametrize("name", MODULES)
def test_examples_run(name):
    assert run_doctests(importlib.import_module(name)).attempted > 0


@pytest.mark.parametrize("qualname", WITH_EXAMPLES)
def test_entry_point_has_numpydoc_sections_and_an_example(qualname):
    module, _, attr = qualname.rpartition(".")
    try:
        obj = getattr(importlib.import_module(module), attr)
    except ModuleNotFoundError:  # a method: module.Class.method
        module, _, cls = module.rpartition(".")
        obj = getattr(getattr(importlib.import_module(module), cls), attr)
    doc = obj.__doc__ or ""
    assert "Examples\n" in doc and ">>>" in doc, qualname
    assert "Parameters\n" in doc, qualname
    if not isinstance(obj, type):
        for section in ("Returns\n", "Raises\n", "Notes\n"):
            assert section in doc, f"{qualname}: no {section.strip()} section"
        assert "thesis" in doc, f"{qualname} cites no thesis section"
