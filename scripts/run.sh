#!/usr/bin/env bash
# Set everything up (a local virtual environment) and open the viewer; with no argument,
# on the bundled scene and its red, blue and white lights. Arguments go to `vertexlight`.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup_venv.sh
exec .venv/bin/vertexlight "$@"
