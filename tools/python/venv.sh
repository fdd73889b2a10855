#!/usr/bin/env bash
# The private virtual environment that builds and tests the Python package
# (tools/python/requirements.txt: maturin, pytest, numpy, pandas, matplotlib, mypy, fmpy):
# prints the path of its python. The folder is $HANDWHEEL_PYTHON_VENV, by default
# ~/.cache/handwheel/python-venv (tools/venv.sh).
exec "$(dirname "${BASH_SOURCE[0]}")/../venv.sh" python "pytest numpy pandas matplotlib mypy fmpy"
