#!/usr/bin/env bash
# The private virtual environment with OpenSim 4.6 from PyPI (tools/opensim/requirements.txt):
# prints the path of its python. The folder is $HANDWHEEL_OPENSIM_VENV, by default
# ~/.cache/handwheel/opensim-venv (tools/venv.sh).
exec "$(dirname "${BASH_SOURCE[0]}")/../venv.sh" opensim "opensim numpy"
