"""The knot-removal comparison report runs (``--quick``) and meets its targets."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "benchmarks" / "report_knot_removal.py"
VENV = ROOT / ".venv" / "bin" / "python"
PYTHON = str(VENV) if VENV.exists() else sys.executable


@pytest.mark.slow
@pytest.mark.cad
def test_quick_report(shared_data, tmp_path):
    pytest.importorskip("OCP")
    if not (shared_data / "cad" / "ec_soapbox-A.stp").exists():
        pytest.skip("the soapbox car STEP file is not in the shared data")
    out = tmp_path / "report.json"
    proc = subprocess.run(
        [PYTHON, str(SCRIPT), "--quick", "--data", str(shared_data), "--json", str(out)],
        capture_output=True, text=True, timeout=900, cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "One knot removed" in proc.stdout and "soapbox car" in proc.stdout
    s = json.loads(out.read_text())
    soap = s["ec_soapbox-A.stp"]
    # the project's reduction never leaves the tolerance (true two-sided deviation)
    for name, f in s.items():
        if isinstance(f, dict) and "worst_over_tol" in f:
            assert f["over_tol"]["a"] == 0 and f["worst_over_tol"]["a"] <= 1.0, name
            assert f["over_tol"]["c"] == 0, name
            assert f["poles"]["a"] <= f["poles"]["poles"]
    # at most 0.6 times the poles greedy RemoveKnot keeps at the same tolerance
    assert soap["edges"] > 0 and soap["poles"]["a"] <= 0.6 * soap["poles"]["b"]
    assert s["soapbox_ratio"] == pytest.approx(soap["poles"]["a"] / soap["poles"]["b"])
    # one knot: the least-squares refit beats Tiller on random cubic plane curves
    for k in ("one_knot_6", "one_knot_9"):
        assert s[k]["median_lsq_over_standard"] < 0.8


def test_clear_message_without_data(tmp_path):
    pytest.importorskip("OCP")
    proc = subprocess.run(
        [PYTHON, str(SCRIPT), "--quick", "--data", str(tmp_path / "nowhere")],
        capture_output=True, text=True, timeout=120, cwd=ROOT,
    )
    assert proc.returncode == 1 and "real data not found" in proc.stderr
