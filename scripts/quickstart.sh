#!/usr/bin/env bash
# Set up .venv/ (see setup.sh) and run the main job: `sketchwb demo`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bash "$root/scripts/setup.sh"
cd "$root"
exec .venv/bin/sketchwb demo "$@"
