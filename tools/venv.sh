#!/usr/bin/env bash
# Create (once) the private virtual environment NAME from tools/NAME/requirements.txt, and
# print the path of its python. The folder is $HANDWHEEL_<NAME>_VENV, by default outside
# the clone: ~/.cache/handwheel/NAME-venv. It is made again when the requirements change;
# MODULES (space-separated) must import afterwards. Safe to run from several processes at
# once (flock).
#   usage: tools/venv.sh NAME "MODULE ..."
set -euo pipefail
name="$1"
modules="$2"
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$name"
var="HANDWHEEL_$(echo "$name" | tr '[:lower:]' '[:upper:]')_VENV"
venv="${!var:-$HOME/.cache/handwheel/$name-venv}"
mkdir -p "$(dirname "$venv")"
python="${HANDWHEEL_PYTHON:-python3}"
exec 9>"$venv.lock"
flock 9
stamp="$venv/.handwheel-requirements"
if ! cmp -s "$here/requirements.txt" "$stamp" 2>/dev/null; then
    rm -rf "$venv"
    "$python" -m venv "$venv" >&2
    "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r "$here/requirements.txt" >&2
    for m in $modules; do
        "$venv/bin/python" -c "import $m" >&2
    done
    cp "$here/requirements.txt" "$stamp"
fi
echo "$venv/bin/python"
