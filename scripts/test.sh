#!/usr/bin/env bash
# Run every test:
#   1. the whole pytest suite in .venv (numpy 2.x, build123d, cadquery);
#   2. the core tests again under FreeCAD's own Python (Debian's numpy and scipy),
#      inside freecadcmd (beside step 1: one core each), and the FreeCAD tests (headless,
#      then the GUI under Xvfb).
# Where FreeCAD is not installed, part 2 is skipped with a message, except in CI
# (CI=true), where it must run.
set -uo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
bash scripts/setup.sh || exit 1
status=0

run_in_freecad() {  # run_in_freecad LABEL PYTEST-ARGS...
    # in a throw-away FreeCAD user folder (HOME in a temp dir, sketchwb linked
    # in as an addon), so the user's own FreeCAD settings are never touched
    local label="$1"; shift
    local tmp; tmp="$(mktemp -d /tmp/sketchwb-fc.XXXXXX)"
    echo "== $label"
    (
        export SKETCHWB_ROOT="$root"
        . "$root/tests/gui/fc_env.sh" "$tmp/env" || exit 99
        SKETCHWB_PYTEST_ARGS="$*" SKETCHWB_RESULT="$tmp/result" \
            timeout 900 freecadcmd "$root/tests/freecad_pytest.py" 2>&1 \
            | grep -v -E '^(FreeCAD [0-9]|\(c\) Juergen|FreeCAD is free|FreeCAD wouldn|  #)'
    )
    local rc; rc="$(cat "$tmp/result" 2>/dev/null || echo 99)"; rm -rf "$tmp"
    if [ "$rc" != 0 ]; then echo "$label: failed (exit $rc)"; status=1; fi
}

# The core tests under FreeCAD's Python run beside the venv suite (each keeps one core
# busy); their report is printed when both are done.
core_log="$(mktemp /tmp/sketchwb-core-log.XXXXXX)"
core_pid=""
if command -v freecadcmd >/dev/null 2>&1; then
    ( status=0; run_in_freecad "core tests under FreeCAD's Python" tests/core; exit "$status" ) \
        > "$core_log" 2>&1 &
    core_pid=$!
fi
echo "== pytest in .venv"
.venv/bin/python -m pytest -q -p no:cacheprovider tests || status=1
if [ -n "$core_pid" ]; then
    wait "$core_pid" || status=1
    cat "$core_log"
fi
rm -f "$core_log"

if command -v freecadcmd >/dev/null 2>&1; then
    run_in_freecad "FreeCAD tests (headless)" tests/freecad
    bash tests/gui/run_gui_tests.sh || status=1
elif [ "${CI:-}" = "true" ]; then
    echo "FreeCAD (freecadcmd) is not installed; in CI the FreeCAD tests must run" >&2
    status=1
else
    echo "== FreeCAD not installed: skipping the core tests under FreeCAD's Python and the FreeCAD tests"
    echo "   (Debian: apt-get install -y freecad python3-pytest python3-hypothesis)"
fi
[ "$status" = 0 ] && echo "== all test runs passed" || echo "== some test runs FAILED"
exit "$status"
