#!/usr/bin/env bash
# GUI test of the workbench: FreeCAD under Xvfb runs tests/gui/gui_test.py.
#
#   bash tests/gui/run_gui_tests.sh
#
# sketchwb is installed as an addon in a temporary user folder
# (tests/gui/fc_env.sh: HOME in a temp dir, Mod/sketchwb -> this repository).
# Screenshots and the log go to $SKETCHWB_SCREENSHOTS (default
# /tmp/sketchwb-screens).  FreeCAD's exit status says nothing about the
# script, so the test writes a JSON result file and this script checks it.
# Without freecad or xvfb-run the test is skipped (exit 0), except in CI
# (CI=true), where it must run.
# SKETCHWB_GUI_ONLY=steps_x[,steps_y] runs start-up plus those tests/gui/steps_*.py modules only.
# SKETCHWB_SHARED_DATA=DIR: the shared data (default ../shared/data beside the checkout); the steps
# needing it skip with a message when it is absent.  Each step prints its longest event-loop gap
# ("loop gap" lines: wall clock and the GUI thread's CPU time); an input keeping the GUI thread
# computing over 250 ms fails; SKETCHWB_GUI_WALL_GAPS=1 checks the wall-clock gaps too (unloaded
# machine), SKETCHWB_GUI_STRICT_GAPS=1 also panel opening, OK and strokes.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
shots="${SKETCHWB_SCREENSHOTS:-/tmp/sketchwb-screens}"
for tool in freecad freecadcmd xvfb-run; do
    if ! command -v "$tool" >/dev/null 2>&1; then
        if [ "${CI:-}" = "true" ]; then
            echo "gui test: $tool is not installed; in CI the GUI test must run" >&2
            exit 1
        fi
        echo "gui test: $tool not installed, skipped (Debian: apt-get install freecad xvfb xauth)"
        exit 0
    fi
done
# a script FreeCAD cannot load would leave the GUI waiting until the timeout
for script in "$root"/tests/gui/gui_test.py "$root"/tests/gui/steps_*.py; do
    [ -e "$script" ] || continue
    python3 -m py_compile "$script" || { echo "gui test: $script does not compile" >&2; exit 1; }
done
tmp="$(mktemp -d /tmp/sketchwb-gui.XXXXXX)"
trap 'rm -rf "$tmp"' EXIT
export SKETCHWB_ROOT="$root"
# shellcheck source=fc_env.sh
. "$root/tests/gui/fc_env.sh" "$tmp" || exit 1
mkdir -p "$shots"
rm -f "$shots"/*.png "$shots/gui_test.log" "$shots/result.json"
result="$shots/result.json"
echo "== GUI test (FreeCAD under Xvfb; screenshots in $shots)"
SKETCHWB_SCREENSHOTS="$shots" SKETCHWB_GUI_RESULT="$result" QTWEBENGINE_DISABLE_SANDBOX=1 \
    timeout 900 xvfb-run -a -s "-screen 0 1400x1000x24" freecad "$root/tests/gui/gui_test.py" \
    >"$tmp/freecad.log" 2>&1
rc=$?
grep -E '^(FAIL|SKIP|loop gap|slider step|Smooth panel opened|measured:|waits:|[0-9]+ checks)' "$shots/gui_test.log" 2>/dev/null || true
if [ ! -s "$result" ]; then
    echo "gui test: no result file (freecad exit status $rc); the end of FreeCAD's output:" >&2
    tail -40 "$tmp/freecad.log" >&2
    exit 1
fi
if python3 -c 'import json, sys; r = json.load(open(sys.argv[1])); sys.exit(0 if r.get("ok") else 1)' "$result"; then
    echo "gui test: passed (log: $shots/gui_test.log)"
    exit 0
fi
echo "gui test: FAILED; failures:" >&2
python3 -c 'import json, sys; [print("  -", f) for f in json.load(open(sys.argv[1]))["failures"]]' "$result" >&2
exit 1
