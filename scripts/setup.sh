#!/usr/bin/env bash
# Create .venv/ in the repository root and install sketchwb into it (editable),
# with the pinned dependency set of constraints.txt (build123d and cadquery
# sharing one OCP).  Safe to run again: it does nothing when up to date.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
py="${SKETCHWB_PYTHON:-python3}"
if ! command -v "$py" >/dev/null 2>&1; then
    echo "setup: no '$py' on PATH; install Python 3.10 or newer" >&2
    exit 1
fi
if ! "$py" -c 'import sys; sys.exit(sys.version_info < (3, 10))'; then
    echo "setup: $("$py" --version) is too old; sketchwb needs Python 3.10 or newer" >&2
    exit 1
fi
if [ ! -x .venv/bin/python ]; then
    if ! "$py" -m venv .venv 2>/dev/null; then
        rm -rf .venv
        if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
            echo "setup: installing python3-venv" >&2
            apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
            "$py" -m venv .venv
        else
            echo "setup: '$py -m venv' failed; install the venv module (Debian: apt-get install python3-venv)" >&2
            exit 1
        fi
    fi
fi
stamp=".venv/.sketchwb-installed"
want="$(cat constraints.txt pyproject.toml setup.py | sha256sum | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    exit 0
fi
echo "setup: installing sketchwb and its pinned dependencies into .venv (a few minutes the first time)"
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -c constraints.txt -e ".[cad,test]"
.venv/bin/python -m pip check
.venv/bin/python -c "import build123d, cadquery, OCP, sketchwb_core, freecad_sketchwb" 2>/dev/null \
    || { echo "setup: build123d, cadquery or OCP does not import in .venv" >&2; exit 1; }
echo "$want" > "$stamp"
echo "setup: done (.venv/bin/sketchwb)"
