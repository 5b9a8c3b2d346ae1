"""Event-loop gaps of the GUI run, per step, and the Smooth panel's live readout times.

Prints tables, asserts nothing.  Either runs the GUI test (FreeCAD under Xvfb,
``tests/gui/run_gui_tests.sh``) into a fresh screenshots folder and reads the
log it writes, or reads the log of a run made before::

    python3 benchmarks/bench_gui_gaps.py                      # runs the whole GUI test (~5 min)
    python3 benchmarks/bench_gui_gaps.py --only steps_live    # start-up + those step modules
    python3 benchmarks/bench_gui_gaps.py --log /tmp/sketchwb-screens/gui_test.log

The GUI test's heartbeat (a 10 ms ``QTimer``) records, for each step, the
longest time between two passes of the event loop per kind of action (input:
widget changes, clicks, Cancel and what the panel does after them; open: a
command building its panel; commit: OK and the recompute; stroke; setup), in
wall-clock time and in CPU time of the GUI thread; the log has them as
``loop gap`` lines.  The first table lists them: the CPU figure is what the
code run from the loop cost (the GUI test fails an input over 250 ms of it),
the wall figure also holds the time the machine gave to other processes and
the waits for the GIL while a worker computes.

The second table reads the ``measured: live Smooth slider step`` lines of
``tests/gui/steps_live.py`` (a 1027-pole and a 10^4-pole curve): per pole
count, the time from a slider move to the new curve and a deviation bound on
screen (wall clock, with the 3D redraw, and the GUI thread's CPU time), and
to the certified Hausdorff distance; then the panel's opening (panel shown,
slider usable, model complete).

Without ``freecad`` or ``xvfb-run`` (and without ``--log``) the benchmark
says so and exits 0.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import print_table  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
KINDS = ("input", "open", "commit", "stroke", "setup")
#: The GUI test fails an input that kept the GUI thread computing longer than this.
MAX_GAP_MS = 250.0

_GAP_LINE = re.compile(r"^loop gap (?P<step>\S+): (?P<rest>.*)$")
_GAP_PART = re.compile(r"^(?P<kind>\w+) (?P<wall>\d+) ms wall \((?P<wall_what>.*)\), "
                       r"(?P<cpu>\d+) ms GUI CPU \((?P<cpu_what>.*)\)$")
_PART_SPLIT = re.compile(r"; (?=(?:%s) \d+ ms wall)" % "|".join(KINDS))
_STEP_LINE = re.compile(
    r"^measured: live Smooth slider step, (?P<poles>\d+) poles, level (?P<level>[\d.]+): curve and bound shown "
    r"(?P<shown>[\d.]+) ms \(GUI CPU (?P<cpu>[\d.]+) ms; step compute (?P<compute>[\d.na]+) ms, "
    r"bound (?P<bound_ms>[\d.na]+) ms\), Hausdorff (?P<final>[\d.]+) ms after the move \(worker (?P<worker>[\d.]+) ms\)")
_OPEN_LINE = re.compile(
    r"^measured: live Smooth panel, (?P<poles>\d+) poles: panel shown (?P<shown>\d+) ms after the command, "
    r"slider usable (?P<usable>\d+) ms, model ready (?P<ready>\d+) ms after it \(worker (?P<worker>\d+) ms\)")


def parse_gaps(lines):
    """``[(step, kind, wall_ms, wall_what, cpu_ms, cpu_what)]`` from the ``loop gap`` lines."""
    out = []
    for line in lines:
        m = _GAP_LINE.match(line.rstrip("\n"))
        if not m:
            continue
        for part in _PART_SPLIT.split(m.group("rest")):
            g = _GAP_PART.match(part.strip())
            if g:
                out.append((m.group("step"), g.group("kind"), float(g.group("wall")), g.group("wall_what"),
                            float(g.group("cpu")), g.group("cpu_what")))
    return out


def parse_live(lines):
    """Slider-step rows and opening rows of the live Smooth steps."""
    steps, opens = [], []
    for line in lines:
        line = line.rstrip("\n")
        m = _STEP_LINE.match(line)
        if m:
            steps.append({k: (float(v) if v not in ("nan",) else float("nan")) for k, v in m.groupdict().items()})
            continue
        m = _OPEN_LINE.match(line)
        if m:
            opens.append({k: float(v) for k, v in m.groupdict().items()})
    return steps, opens


def run_gui_test(only: str | None) -> Path | None:
    """Run tests/gui/run_gui_tests.sh into a temporary screenshots folder; its log, or None."""
    for tool in ("freecad", "freecadcmd", "xvfb-run"):
        if shutil.which(tool) is None:
            print(f"bench_gui_gaps: {tool} is not installed, skipped (Debian: apt-get install freecad xvfb xauth); "
                  "or give --log of an earlier GUI run")
            return None
    shots = Path(tempfile.mkdtemp(prefix="sketchwb-gaps-"))
    env = dict(os.environ, SKETCHWB_SCREENSHOTS=str(shots))
    if only:
        env["SKETCHWB_GUI_ONLY"] = only
    print(f"running the GUI test{' (' + only + ')' if only else ''}; screenshots and log in {shots} ...", flush=True)
    proc = subprocess.run(["bash", str(ROOT / "tests" / "gui" / "run_gui_tests.sh")], env=env,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    tail = [line for line in proc.stdout.splitlines() if line.startswith(("gui test", "FAIL", "  -"))]
    print("\n".join(tail[-12:]))
    log = shots / "gui_test.log"
    return log if log.is_file() else None


def _median(values):
    return statistics.median(values) if values else float("nan")


def print_gaps(gaps) -> None:
    rows = []
    for step, kind, wall, wall_what, cpu, cpu_what in gaps:
        flag = " !" if kind == "input" and cpu > MAX_GAP_MS else ""
        rows.append([step, kind, f"{wall:.0f}", f"{cpu:.0f}{flag}", cpu_what if cpu_what == wall_what
                     else f"{cpu_what} (wall: {wall_what})"])
    notes = ["wall: between two heartbeat ticks; GUI CPU: the GUI thread's CPU time over that gap"]
    if any(r[3].endswith("!") for r in rows):
        notes.insert(0, f"! an input kept the GUI thread computing over {MAX_GAP_MS:g} ms (the GUI test fails it)")
    print_table("Longest event-loop gap per step and kind of action (ms)",
                ["step", "kind", "wall", "GUI CPU", "during"], rows, notes)
    worst = {}
    for step, kind, wall, _ww, cpu, _cw in gaps:
        w = worst.setdefault(kind, [0.0, "", 0.0, ""])
        if wall > w[0]:
            w[0], w[1] = wall, step
        if cpu > w[2]:
            w[2], w[3] = cpu, step
    print_table("Longest gap over the whole run, per kind (ms)", ["kind", "wall", "in step", "GUI CPU", "in step"],
                [[k, f"{v[0]:.0f}", v[1], f"{v[2]:.0f}", v[3]] for k, v in sorted(worst.items())])


def print_live(steps, opens) -> None:
    if not steps:
        print("\nno live Smooth slider steps in the log (tests/gui/steps_live.py did not run or was skipped)")
        return
    rows = []
    for poles in sorted({int(s["poles"]) for s in steps}):
        mine = [s for s in steps if int(s["poles"]) == poles]
        shown, cpu, final = ([s[k] for s in mine] for k in ("shown", "cpu", "final"))
        rows.append([f"{poles}", f"{len(mine)}", f"{_median(shown):.1f} / {max(shown):.1f}",
                     f"{_median(cpu):.1f} / {max(cpu):.1f}", f"{_median(final):.0f} / {max(final):.0f}",
                     f"{_median([s['worker'] for s in mine]):.0f}"])
    print_table("Smooth panel: slider move to readout (ms, median / max)",
                ["poles", "moves", "curve + bound shown (wall)", "GUI CPU", "Hausdorff shown (wall)",
                 "worker (median)"], rows,
                ["shown: the move, the new preview, the certified bound and the 3D redraw (target 100 ms)",
                 "Hausdorff: from the move to the certified distance on screen (debounce + worker + poll)"])
    if opens:
        print_table("Smooth panel opening (ms after the command)",
                    ["poles", "panel shown", "slider usable", "model complete", "worker"],
                    [[f"{int(o['poles'])}", f"{o['shown']:.0f}", f"{o['usable']:.0f}", f"{o['ready']:.0f}",
                      f"{o['worker']:.0f}"] for o in opens],
                    ["usable: the model handed over (the slider and the preview work); complete: also the "
                     "refit's certified distance from the source (the per-step bound needs it)"])


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--log", type=Path, help="read this gui_test.log instead of running the GUI test")
    p.add_argument("--only", help="SKETCHWB_GUI_ONLY for the run (e.g. steps_live,steps_workbench)")
    args = p.parse_args(argv)
    log = args.log
    if log is None:
        log = run_gui_test(args.only)
        if log is None:
            return 0
    elif not log.is_file():
        print(f"bench_gui_gaps: {log} does not exist (run bash tests/gui/run_gui_tests.sh first)")
        return 0
    lines = log.read_text(errors="replace").splitlines()
    gaps = parse_gaps(lines)
    if not gaps:
        print(f"bench_gui_gaps: no 'loop gap' lines in {log}")
        return 0
    print(f"from {log}")
    print_gaps(gaps)
    print_live(*parse_live(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
