#!/usr/bin/env bash
# Create (once) the private virtual environment with OpenSim from PyPI, and print the path
# of its python. The folder is $HANDWHEEL_OPENSIM_VENV, by default outside the clone:
# ~/.cache/handwheel/opensim-venv. Safe to run from several processes at once (flock).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="${HANDWHEEL_OPENSIM_VENV:-$HOME/.cache/handwheel/opensim-venv}"
mkdir -p "$(dirname "$venv")"
python="${HANDWHEEL_PYTHON:-python3}"
exec 9>"$venv.lock"
flock 9
stamp="$venv/.handwheel-requirements"
if ! cmp -s "$here/requirements.txt" "$stamp" 2>/dev/null; then
    rm -rf "$venv"
    "$python" -m venv "$venv" >&2
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$here/requirements.txt" >&2
    "$venv/bin/python" -c "import opensim" >&2
    cp "$here/requirements.txt" "$stamp"
fi
echo "$venv/bin/python"
