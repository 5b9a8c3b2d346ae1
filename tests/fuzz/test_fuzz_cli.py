"""Fuzz the ``sketchwb`` command line: random inputs, option values and output paths.

In-process (``main([...])``, output captured) for the drawn command lines; a
few cases in a subprocess where the process itself is what is tested (closed
or full standard output, a broken pipe, a device as input or output, a file
without line breaks).  Every run must end in exit 0 with outputs that read back
(and a JSON summary that parses, with ``--json``), or exit 2 with one
``sketchwb: error:`` line, nothing written and no temporary file left
(``fuzzkit.check_cli``).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given

import fuzzkit as fk
from fuzzkit import fuzz_settings

fk.warm_up()

ROOT = Path(__file__).resolve().parents[2]
GOOD_INPUTS = ["points_csv", "points_json", "strokes_jsonl", "curve", "curve_rational"]


@fuzz_settings(15)
@given(spec=fk.command_lines("fit"))
def test_cli_fit(spec):
    fk.isolated(fk.case_cli, spec)


@fuzz_settings(15)
@given(spec=fk.command_lines("smooth"))
def test_cli_smooth(spec):
    fk.isolated(fk.case_cli, spec)


@fuzz_settings(12)
@given(spec=fk.command_lines("segment"))
def test_cli_segment(spec):
    fk.isolated(fk.case_cli, spec)


@fuzz_settings(10)
@given(spec=fk.command_lines("remove-knots"))
def test_cli_remove_knots(spec):
    fk.isolated(fk.case_cli, spec)


@fuzz_settings(12)
@given(spec=fk.command_lines("optimal-knots"))
def test_cli_optimal_knots(spec):
    fk.isolated(fk.case_cli, spec)


@fuzz_settings(8)
@given(spec=fk.command_lines(inputs=GOOD_INPUTS))
def test_cli_good_input_any_options_and_outputs(spec):
    """Good input files, so that the options and the output paths are what is tried."""
    fk.isolated(fk.case_cli, spec)


# ------------------------------------------------------------- in a subprocess
def _limit_memory() -> None:  # runs in the child before exec
    resource.setrlimit(resource.RLIMIT_AS, (3 * 2**30, 3 * 2**30))


def sketchwb(args, *, stdout=subprocess.PIPE, shell_redirect: str = "", timeout: float = 120, cwd=None):
    """Run ``python -m freecad_sketchwb.cli ARGS`` (memory capped); ``shell_redirect`` is applied by ``sh``."""
    cmd = [sys.executable, "-m", "freecad_sketchwb.cli", *map(str, args)]
    if shell_redirect:
        cmd = ["sh", "-c", f'exec "$@" {shell_redirect}', "sh", *cmd]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(cmd, stdout=stdout, stderr=subprocess.PIPE, text=True, timeout=timeout, cwd=cwd or ROOT,
                          env=env, preexec_fn=_limit_memory)


def one_error_line(proc) -> None:
    lines = proc.stderr.splitlines()
    assert "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert proc.returncode == 2 and len(lines) == 1 and lines[0].startswith("sketchwb: error: "), \
        (proc.returncode, proc.stderr[-2000:])


@pytest.fixture
def good_files(tmp_path):
    inp = tmp_path / "in"
    inp.mkdir()
    pts = inp / "v.csv"
    pts.write_text("x,y\n" + "\n".join(f"{x!r},{y!r}" for x, y in fk.v_points().tolist()) + "\n")
    curve = inp / "c.json"
    curve.write_text(fk.good_curve().to_json())
    return pts, curve


@pytest.mark.parametrize("cmd", [["fit", "{zero}", "-o", "{out}"], ["smooth", "{zero}", "--level", "2", "-o", "{out}"]])
def test_reading_a_device_without_end_is_bounded(tmp_path, cmd):
    """``/dev/zero`` as input: one error line, exit 2, within the memory cap and the timeout."""
    args = [a.format(zero="/dev/zero", out=tmp_path / "o.json") for a in cmd]
    proc = sketchwb(args)
    one_error_line(proc)
    assert list(tmp_path.iterdir()) == []


def test_output_onto_a_device_is_refused_and_the_device_stays(tmp_path, good_files):
    pts, curve = good_files
    dev = tmp_path / "null"
    if not fk.make_device(dev):
        pytest.skip("cannot create a device node here (needs root)")
    for args in (["fit", pts, "-o", dev], ["remove-knots", curve, "--count", "1", "--method", "standard", "-o", dev]):
        proc = sketchwb(args)
        one_error_line(proc)
        assert dev.is_char_device(), args
    assert sorted(p.name for p in tmp_path.iterdir()) == ["in", "null"]


@pytest.mark.parametrize("redirect", [">&-", ">/dev/full"])
def test_closed_or_full_stdout_is_one_error_line(tmp_path, good_files, redirect):
    pts, _ = good_files
    out = tmp_path / "o.json"
    proc = sketchwb(["fit", pts, "-o", out, "--json"], stdout=None, shell_redirect=redirect)
    one_error_line(proc)
    assert sorted(p.name for p in tmp_path.iterdir()) in (["in"], ["in", "o.json"])


def test_broken_pipe_ends_quietly(tmp_path):
    """``sketchwb segment --jsonl ... | head -n 1``: no traceback, no error line."""
    f = tmp_path / "many.jsonl"
    line = json.dumps({"points": fk.v_points().tolist()})
    f.write_text("\n".join([line] * 400) + "\n")
    cmd = [sys.executable, "-m", "freecad_sketchwb.cli", "segment", "--jsonl", str(f)]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    producer = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT, env=env)
    first = producer.stdout.readline()
    producer.stdout.close()
    try:
        err = producer.stderr.read().decode()
        code = producer.wait(timeout=120)
    finally:
        producer.kill()
    assert json.loads(first)["line"] == 1
    assert "Traceback" not in err and "error" not in err, err[-2000:]
    assert code in (0, 1, 141, -13), code


def test_plot_paths():
    """``--plot`` into a missing folder, a folder, or with an unknown extension: one error line, nothing written."""
    for plot in ("missing_folder", "folder", "unknown_ext"):
        spec = {"cmd": "segment", "input": "points_csv", "data": None, "options": [], "json": False, "plot": plot,
                "output": None}
        fk.isolated(fk.case_cli, spec)
        fk.isolated(_plot_refused, plot)


def _plot_refused(plot):
    with fk.workspace() as ws:
        src = fk.place_input(ws, "points_csv", None)
        target = {"missing_folder": ws.outputs / "nope" / "p.png", "folder": ws.outputs,
                  "unknown_ext": ws.outputs / "p.xyz"}[plot]
        run = fk.run_cli(["segment", src, "--plot", target])
        if run.code != 2:
            raise fk.CaseFailure(f"{run.argv}: exit {run.code}, expected a refusal")
        fk.check_error_lines(run)
