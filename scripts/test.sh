#!/usr/bin/env bash
# Set everything up and run the whole test suite: system packages (Xvfb, Mesa) when root,
# a local virtual environment, ruff, then pytest with the windowed tests under Xvfb.
# Extra arguments go to pytest (e.g. scripts/test.sh -k camera).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/system_packages.sh
scripts/setup_venv.sh dev
.venv/bin/ruff check .
.venv/bin/ruff format --check .
exec xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX -noreset" .venv/bin/python -m pytest "$@"
