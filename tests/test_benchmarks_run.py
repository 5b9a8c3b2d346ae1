"""The benchmark scripts still run: ``bench_multires.py --quick`` and ``bench_tolerance.py --quick``
exit 0 and print their tables.

This checks that the script works, not how fast anything is (benchmarks never
assert on time).  It runs in a subprocess with the project's venv Python; it is
skipped when OCP (needed by the OpenCASCADE comparison) is not installed.
"""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "bench_multires.py"
VENV_PYTHON = ROOT / ".venv" / "bin" / "python"

#: Written out here (not imported from the script) so that a renamed or
#: missing section makes this test fail.
EXPECTED_TITLES = [
    "1. Decomposition + reconstruction (all levels)",
    "2. Slider step: 2^10 + 3 poles, C1 ends, 1000 display points",
    "3. Fitting noisy points: fit_stroke vs OCC GeomAPI_PointsToBSpline",
    "4. Smoothing 2^10 + 3 poles to level L, C0 ends: multires vs scipy make_lsq_spline",
]
EXPECTED_HEADERS = [
    ["poles", "cold", "analysis", "synthesis", "ns/pole"],
    ["path", "median", "vs 1 ms", "max diff"],
    ["our time", "OCC time", "OCC poles", "OCC max dist", "ratio"],
    ["multires", "scipy user", "ratio", "max diff (mm)"],
]


def _python() -> str:
    return str(VENV_PYTHON) if VENV_PYTHON.exists() else sys.executable


@pytest.mark.slow
@pytest.mark.cad
def test_bench_multires_quick_runs_and_prints_tables():
    if importlib.util.find_spec("OCP") is None:
        pytest.skip("OCP (cadquery-ocp) is not installed: the benchmark's OCC comparison cannot run")
    proc = subprocess.run(
        [_python(), str(SCRIPT), "--quick"],
        cwd=str(ROOT),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert proc.returncode == 0, f"benchmark failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}"
    lines = proc.stdout.splitlines()
    for title, headers in zip(EXPECTED_TITLES, EXPECTED_HEADERS):
        assert title in lines, f"section {title!r} not printed:\n{proc.stdout}"
        i = lines.index(title)
        # title, '=' rule, then the header line of the table
        assert set(lines[i + 1]) == {"="}, lines[i + 1]
        header = lines[i + 2]
        for h in headers:
            assert h in header, f"column {h!r} missing from {header!r}"
        # at least one data row after the '-' rule
        assert set(lines[i + 3]) <= {"-", " "}, lines[i + 3]
        assert lines[i + 4].strip() and not lines[i + 4].startswith("  "), lines[i + 4]
    # the OCC comparison actually ran (a time, not an error or 'OCP missing')
    fit = lines[lines.index(EXPECTED_TITLES[2]) + 4]
    assert "error" not in fit and "missing" not in fit and "not done" not in fit, fit


TOLERANCE_SCRIPT = ROOT / "benchmarks" / "bench_tolerance.py"
#: Written out here (not imported from the script), as above.
TOLERANCE_HEADERS = ["method", "tolerance", "within", "over", "poles (within)", "ratio to", "dev/tol max"]


@pytest.mark.slow
@pytest.mark.cad
def test_bench_tolerance_quick_runs_and_prints_both_tables(shared_data):
    if importlib.util.find_spec("OCP") is None:
        pytest.skip("OCP (cadquery-ocp) is not installed: the benchmark's OpenCASCADE rows cannot run")
    proc = subprocess.run(
        [_python(), str(TOLERANCE_SCRIPT), "--quick", "--data", str(shared_data)],
        cwd=str(ROOT), capture_output=True, text=True, timeout=900,
    )
    assert proc.returncode == 0, f"benchmark failed (exit {proc.returncode}):\n{proc.stderr[-3000:]}"
    lines = proc.stdout.splitlines()
    for prefix, methods in (("STEP edges (", ["sketchwb knots", "OCC ApproxCurve", "FITPACK splprep"]),
                            ("Strokes (", ["sketchwb fit+knots", "OCC PointsToBSpline", "level default"])):
        i = next((k for k, line in enumerate(lines) if line.startswith(prefix)), None)
        assert i is not None, f"table {prefix!r}... not printed:\n{proc.stdout}"
        assert set(lines[i + 1]) == {"="}, lines[i + 1]
        for h in TOLERANCE_HEADERS:
            assert h in lines[i + 2], f"column {h!r} missing from {lines[i + 2]!r}"
        body = lines[i + 4 : lines.index("", i) if "" in lines[i:] else None]
        for m in methods:
            row = next((r for r in body if r.startswith(m)), None)
            assert row is not None, f"no row of {m!r} in:\n" + "\n".join(body)
            within, cases = row.split()[len(m.split()) + 2].split("/")
            assert int(cases) > 0 and 0 <= int(within) <= int(cases), row
