#!/usr/bin/env bash
# Create or reuse ./.venv and install vertexlight into it (editable), with the extras given
# as arguments (e.g. "dev"). Idempotent: reinstalls only when pyproject.toml changed.
set -euo pipefail
cd "$(dirname "$0")/.."
py=${PYTHON:-python3}
if ! "$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
  echo "vertexlight needs Python 3.11 or newer as '$py' (set PYTHON=/path/to/python3.11)." >&2
  exit 2
fi
if [ ! -x .venv/bin/python ]; then
  "$py" -m venv .venv || { echo "Could not create .venv: install the venv module (Debian: apt-get install python3-venv)." >&2; exit 2; }
fi
extras=$(IFS=,; echo "$*")
spec="."
[ -n "$extras" ] && spec=".[$extras]"
stamp=".venv/.vertexlight-installed-${extras:-base}"  # one per extras set: run and test don't undo each other
want=$(sha256sum pyproject.toml | cut -d' ' -f1)
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  .venv/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip
  # setuptools' "Editable installation ... folders with the same name as your package" banner
  # (a BuildBackendWarning from the isolated build) says nothing a user of this script can act on
  PYTHONWARNINGS="ignore:Editable installation" \
    .venv/bin/python -m pip install --quiet --disable-pip-version-check -e "$spec"
  # numba compiles the lighting kernels and immediate mode's loop once per machine: now, not at the viewer's first start
  echo "Compiling the lighting kernels (once per install)..." >&2
  .venv/bin/python -m app.warm
  echo "$want" > "$stamp"
fi
